//! The floor of a world: the scenario's obstacles as the grid's shapes, a
//! Nav2 map's pixels (docs/model.md §2, "Maps from Nav2"), the shift from
//! the map frame to the engines' frame (corner at (0, 0)), and the checks
//! that every transport point is free and reachable (docs/model.md §2).

use super::WorldError;
use super::errors::grid_error;
use grid::{OccupancyGrid, PixelObstacles, Shape};
use nav_core::{Cell, DVec2, GridGeometry, Num, PlanningMap};
use scenario::{Scenario, UnknownPixels, limits};
use std::collections::VecDeque;
use std::sync::Arc;

/// Whether two scenarios name the same Nav2 map (or both none): then the
/// floor, and with the same obstacles and clearance the grid, is shared.
pub(super) fn same_map(a: &Scenario, b: &Scenario) -> bool {
    a.layout == b.layout && a.base_dir == b.base_dir
}

/// The obstacle pixels of `scenario`'s Nav2 map, if it has one, with the
/// scenario's area set to the map's extent and origin; the origin is (0, 0)
/// without a map (docs/model.md §2). The map is read once: a variant's
/// `base` (its scenario and grid) of the same map lends its floor.
pub(super) fn floor(
    scenario: &mut Scenario,
    base: Option<(&Scenario, &OccupancyGrid)>,
) -> Result<Option<PixelObstacles>, WorldError> {
    let map_base = base.filter(|(b, _)| same_map(b, scenario));
    let layout = scenario.layout.clone();
    let pixels = match (layout, map_base) {
        (None, _) => None,
        (Some(_), Some((b, grid))) => {
            let a = &b.area;
            (scenario.area.width_m, scenario.area.height_m) = (a.width_m, a.height_m);
            scenario.area.origin_m = a.origin_m;
            grid.pixels().cloned()
        }
        (Some(layout), None) => read_map(scenario, layout)?,
    };
    if scenario.area.origin_m.is_none() {
        scenario.area.origin_m = Some([0.0, 0.0]);
    }
    Ok(pixels)
}

/// The grid of `scenario` (or `shared`, a variant's base grid that is the
/// same), with its transport points checked.
pub(super) fn grid_of(
    scenario: &Scenario,
    geometry: GridGeometry,
    clearance: f64,
    pixels: Option<PixelObstacles>,
    shared: Option<Arc<OccupancyGrid>>,
) -> Result<Arc<OccupancyGrid>, WorldError> {
    let grid = match shared {
        Some(grid) => grid,
        None => {
            let origin = scenario.origin();
            let mut shapes: Vec<Shape> = scenario
                .obstacles
                .iter()
                // The engines' frame has the area's corner at (0, 0)
                // (docs/model.md §2).
                .map(|o| o.shape().relative_to(origin))
                .collect();
            // Beyond a map's image the floor is unknown.
            let blocks = scenario
                .layout
                .as_ref()
                .is_some_and(|l| l.unknown == UnknownPixels::Obstacle);
            if let (Some(p), true) = (&pixels, blocks) {
                shapes.extend(beyond_the_image(&geometry, p.extent_m()));
            }
            Arc::new(
                match pixels {
                    Some(pixels) => {
                        OccupancyGrid::with_pixels(geometry, &shapes, pixels, clearance)
                    }
                    None => OccupancyGrid::new(geometry, &shapes, clearance),
                }
                .map_err(grid_error)?,
            )
        }
    };
    check_transport_points(scenario, &grid, clearance)?;
    Ok(grid)
}

/// Every transport point must be free for global planning (eq. 5f), or no
/// task could end there, and reachable from every other, or some task could
/// never be planned (docs/model.md §2).
fn check_transport_points(
    scenario: &Scenario,
    grid: &OccupancyGrid,
    clearance: f64,
) -> Result<(), WorldError> {
    let g = *grid.geometry();
    let origin = scenario.origin();
    let mut cells = Vec::with_capacity(scenario.transport_points.len());
    for (index, t) in scenario.transport_points.iter().enumerate() {
        let p = DVec2::new(t.x_m, t.y_m) - origin;
        let distance = grid.exact_obstacle_distance(p);
        let not_free = WorldError::TransportPointNotFree {
            index,
            x: t.x_m,
            y: t.y_m,
            distance,
            clearance,
        };
        if distance.is_nan() || distance < clearance {
            return Err(not_free);
        }
        match g.cell_containing(p) {
            Some(c) if grid.is_free(c) => cells.push(c),
            Some(c) => {
                let centre = g.centre(c);
                let shown = if origin == DVec2::ZERO {
                    centre
                } else {
                    centre + origin
                };
                return Err(WorldError::TransportPointCellNotFree {
                    index,
                    x: t.x_m,
                    y: t.y_m,
                    centre_x: shown.x,
                    centre_y: shown.y,
                    distance: grid.exact_obstacle_distance(centre),
                    clearance,
                });
            }
            None => return Err(not_free),
        }
    }
    let Some(&first) = cells.first() else {
        return Ok(());
    };
    let reached = free_component(grid, first);
    for (index, (c, t)) in cells.iter().zip(&scenario.transport_points).enumerate() {
        if !reached[g.index(*c)] {
            return Err(WorldError::TransportPointUnreachable {
                index,
                x: t.x_m,
                y: t.y_m,
            });
        }
    }
    Ok(())
}

/// The free cells reachable from `from` by the planners' moves (the eight
/// neighbours, through free cells only; docs/model.md §3).
fn free_component(map: &dyn PlanningMap, from: Cell) -> Vec<bool> {
    let g = *map.geometry();
    let free = map.free_mask();
    let mut seen = vec![false; g.len()];
    let mut queue = VecDeque::from([from]);
    seen[g.index(from)] = true;
    while let Some(c) = queue.pop_front() {
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
                let (i, j) = (i64::from(c.i) + di, i64::from(c.j) + dj);
                if i < 0 || j < 0 || i >= i64::from(g.nx()) || j >= i64::from(g.ny()) {
                    continue;
                }
                // In range of the lattice's u32 sizes by the check above.
                let n = Cell::new(i as u32, j as u32);
                let k = g.index(n);
                if free[k] && !seen[k] {
                    seen[k] = true;
                    queue.push_back(n);
                }
            }
        }
    }
    seen
}

/// `length` rounded up to whole cells of `step`: a length that is a whole
/// number of cells up to a relative 1e-9 (as `GridGeometry` accepts) stays
/// as it is, bit for bit.
fn covering(length: f64, step: f64) -> f64 {
    let cells = length / step;
    let whole = cells.round();
    if (whole * step - length).abs() <= 1e-9 * length.max(1.0) {
        length
    } else {
        cells.ceil() * step
    }
}

/// The strip of the area beyond a map's image, in the engines' frame, as
/// rectangles (none when the image covers the area).
pub(super) fn beyond_the_image(geometry: &GridGeometry, image_m: DVec2) -> Vec<Shape> {
    let (w, h) = (geometry.width_m(), geometry.height_m());
    let mut strips = Vec::new();
    if image_m.x < w {
        strips.push(Shape::Rectangle {
            min: DVec2::new(image_m.x, 0.0),
            max: DVec2::new(w, h),
        });
    }
    if image_m.y < h {
        strips.push(Shape::Rectangle {
            min: DVec2::new(0.0, image_m.y),
            max: DVec2::new(image_m.x.min(w), h),
        });
    }
    strips
}

/// Reads the Nav2 map of `layout` (docs/model.md §2, "Maps from Nav2"),
/// sets the scenario's area to its extent and origin, and gives its
/// obstacle pixels: occupied ones, and unknown ones unless `layout.unknown`
/// is `free`.
fn read_map(
    scenario: &mut Scenario,
    layout: scenario::Layout,
) -> Result<Option<PixelObstacles>, WorldError> {
    let folder = scenario.base_dir.clone().unwrap_or_default();
    let path = folder.join(&layout.ros_map);
    let map = ros_map::load(&path, limits::MAX_MAP_PIXELS)
        .map_err(|e| WorldError::parameter("layout.ros_map", e))?;
    // Every position of the map frame within the coordinate limit, pixels no
    // finer than the finest lattice (docs/model.md §8).
    map.check_bounds(&path, limits::MAX_COORDINATE_M, limits::MIN_GRID_STEP_M)
        .map_err(|e| WorldError::parameter("layout.ros_map", e))?;
    let [w, h] = map.extent_m();
    let step = scenario.area.grid_step_m;
    // The grid covers the map's extent rounded up to whole cells (docs/model.md
    // §2, "Maps from Nav2"); the strip beyond the image is unknown, and
    // `grid_of` blocks it unless unknown pixels are free.
    let (w, h) = (covering(w, step), covering(h, step));
    if GridGeometry::new(w, h, step).is_err() {
        return Err(WorldError::parameter(
            "area.grid_step_m",
            format!(
                "the map is {} m x {} m ({} x {} pixels of {} m): {} m cells over it are too many or too few",
                Num(map.width as f64 * map.resolution_m),
                Num(map.height as f64 * map.resolution_m),
                map.width,
                map.height,
                Num(map.resolution_m),
                Num(step)
            ),
        ));
    }
    let unknown_blocks = layout.unknown == UnknownPixels::Obstacle;
    let blocked: Vec<bool> = map
        .values
        .iter()
        .map(|&v| v == ros_map::OCCUPIED || (v == ros_map::UNKNOWN && unknown_blocks))
        .collect();
    let pixels = PixelObstacles::new(
        map.width as usize,
        map.height as usize,
        map.resolution_m,
        &blocked,
    )
    .map_err(|e| WorldError::parameter("layout.ros_map", e))?;
    scenario.area.width_m = w;
    scenario.area.height_m = h;
    scenario.area.origin_m = Some(map.origin_m);
    Ok(Some(pixels))
}
