//! The floor of a world: the scenario's obstacles as the grid's shapes, a
//! Nav2 map's pixels (docs/model.md §2, "Maps from Nav2"), the shift from
//! the map frame to the engines' frame (corner at (0, 0)), and the checks
//! that every transport point is free and reachable (docs/model.md §2).

use super::WorldError;
use super::errors::grid_error;
use grid::{OccupancyGrid, PixelObstacles, Shape, SpeedZones};
use nav_core::{Cell, DVec2, GridGeometry, Num, PlanningMap};
use scenario::{Scenario, SpeedLimitKind, UnknownPixels, limits};
use std::collections::VecDeque;
use std::sync::Arc;

/// Whether two scenarios name the same Nav2 map (or both none): then the
/// floor, and with the same obstacles and clearance the grid, is shared.
pub(super) fn same_map(a: &Scenario, b: &Scenario) -> bool {
    // Absolute speed limits are factors of the AGVs' own limit.
    let absolute = a
        .layout
        .as_ref()
        .is_some_and(|l| l.speed.is_some() && l.speed_filter.kind == SpeedLimitKind::Absolute);
    a.layout == b.layout
        && a.base_dir == b.base_dir
        && (!absolute || a.agvs.max_speed_mps == b.agvs.max_speed_mps)
}

/// What a Nav2 map lays on the floor: its obstacle pixels (the keepout
/// mask's included) and its speed zones.
pub(super) struct Floor {
    pub(super) pixels: Option<PixelObstacles>,
    pub(super) zones: Option<SpeedZones>,
}

/// The floor of `scenario`'s Nav2 map, if it has one, with the scenario's
/// area set to the map's extent and origin; the origin is (0, 0) without a
/// map (docs/model.md §2). The map is read once: a variant's `base` (its
/// scenario and grid) of the same map lends its floor.
pub(super) fn floor(
    scenario: &mut Scenario,
    base: Option<(&Scenario, &OccupancyGrid)>,
) -> Result<Floor, WorldError> {
    let map_base = base.filter(|(b, _)| same_map(b, scenario));
    let layout = scenario.layout.clone();
    let floor = match (layout, map_base) {
        (None, _) => Floor {
            pixels: None,
            zones: None,
        },
        (Some(_), Some((b, grid))) => {
            let a = &b.area;
            (scenario.area.width_m, scenario.area.height_m) = (a.width_m, a.height_m);
            scenario.area.origin_m = a.origin_m;
            Floor {
                pixels: grid.pixels().cloned(),
                zones: grid.speed_zones().cloned(),
            }
        }
        (Some(layout), None) => read_map(scenario, layout)?,
    };
    if scenario.area.origin_m.is_none() {
        scenario.area.origin_m = Some([0.0, 0.0]);
    }
    Ok(floor)
}

/// The grid of `scenario` (or `shared`, a variant's base grid that is the
/// same), with its transport points checked.
pub(super) fn grid_of(
    scenario: &Scenario,
    geometry: GridGeometry,
    clearance: f64,
    floor: Floor,
    shared: Option<Arc<OccupancyGrid>>,
) -> Result<Arc<OccupancyGrid>, WorldError> {
    let Floor { pixels, zones } = floor;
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
                shapes.extend(around_the_area(&geometry));
            }
            let mut grid = match pixels {
                Some(pixels) => OccupancyGrid::with_pixels(geometry, &shapes, pixels, clearance),
                None => OccupancyGrid::new(geometry, &shapes, clearance),
            }
            .map_err(grid_error)?;
            if let Some(zones) = zones {
                grid = grid
                    .with_speed_zones(zones)
                    .map_err(|e| WorldError::parameter("layout.speed", e))?;
            }
            Arc::new(grid)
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

/// Everything around the area, where a map's image does not reach either:
/// unknown, so an obstacle when unknown pixels are (docs/model.md §2, "Maps
/// from Nav2"). Without it an opening at the image's edge (a door) would
/// lead the AGVs off the area. Four rectangles as wide as the area is, in
/// the engines' frame.
pub(super) fn around_the_area(geometry: &GridGeometry) -> Vec<Shape> {
    let (w, h) = (geometry.width_m(), geometry.height_m());
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| Shape::Rectangle {
        min: DVec2::new(x0, y0),
        max: DVec2::new(x1, y1),
    };
    vec![
        rect(-w, -h, 0.0, 2.0 * h),
        rect(w, -h, 2.0 * w, 2.0 * h),
        rect(0.0, -h, w, 0.0),
        rect(0.0, h, w, 2.0 * h),
    ]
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

/// Reads the Nav2 map of `layout` and its masks (docs/model.md §2, "Maps
/// from Nav2", "Keepout and speed zones"), sets the scenario's area to the
/// map's extent and origin, and gives its floor: obstacle pixels (occupied
/// ones, unknown ones unless `layout.unknown` is `free`, and the keepout
/// mask's occupied ones) and speed zones.
fn read_map(scenario: &mut Scenario, layout: scenario::Layout) -> Result<Floor, WorldError> {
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
    let mut blocked: Vec<bool> = map
        .values
        .iter()
        .map(|&v| v == ros_map::OCCUPIED || (v == ros_map::UNKNOWN && unknown_blocks))
        .collect();
    if let Some(keepout) = &layout.keepout {
        let mask = read_mask(&folder, keepout, "layout.keepout", &map)?;
        // Nav2's keepout filter turns a mask value v into the cost
        // round(v · 254 / 100); only v = 100 reaches the lethal costs
        // (253, 254) a planner never enters. Lower values are costs, and
        // unknown pixels leave the map as it is.
        for (b, &v) in blocked.iter_mut().zip(&mask.values) {
            *b |= v == ros_map::OCCUPIED;
        }
    }
    let zones = match &layout.speed {
        Some(speed) => {
            let mask = read_mask(&folder, speed, "layout.speed", &map)?;
            let (filter, v_max) = (layout.speed_filter, scenario.agvs.max_speed_mps);
            let factors = mask
                .values
                .iter()
                .map(|&v| speed_factor(v, &filter, v_max))
                .collect();
            let zones = SpeedZones::new(
                map.width as usize,
                map.height as usize,
                map.resolution_m,
                factors,
            )
            .map_err(|e| WorldError::parameter("layout.speed", e))?;
            Some(zones)
        }
        None => None,
    };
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
    Ok(Floor {
        pixels: Some(pixels),
        zones,
    })
}

/// A filter mask of `map` (docs/model.md §2, "Keepout and speed zones"):
/// read like the map, and laid on it pixel for pixel, so it must have the
/// map's size, resolution and origin, as a mask drawn over a copy of the
/// map's image has.
fn read_mask(
    folder: &std::path::Path,
    file: &str,
    field: &'static str,
    map: &ros_map::RosMap,
) -> Result<ros_map::RosMap, WorldError> {
    let path = folder.join(file);
    let mask = ros_map::load(&path, limits::MAX_MAP_PIXELS)
        .map_err(|e| WorldError::parameter(field, e))?;
    // The map's own bounds, checked on the mask first so that a mask far off
    // is refused as that (docs/model.md §8).
    mask.check_bounds(&path, limits::MAX_COORDINATE_M, limits::MIN_GRID_STEP_M)
        .map_err(|e| WorldError::parameter(field, e))?;
    let frame = |m: &ros_map::RosMap| {
        format!(
            "{} x {} pixels of {} m at ({}, {})",
            m.width,
            m.height,
            Num(m.resolution_m),
            Num(m.origin_m[0]),
            Num(m.origin_m[1])
        )
    };
    let same = mask.width == map.width
        && mask.height == map.height
        && mask.resolution_m == map.resolution_m
        && mask.origin_m == map.origin_m;
    if !same {
        return Err(WorldError::parameter(
            field,
            format!(
                "the mask is {}, the map {}: a mask must lie on the map pixel for pixel",
                frame(&mask),
                frame(map)
            ),
        ));
    }
    Ok(mask)
}

/// The speed factor of a speed-mask value `v` under `filter`, the AGVs'
/// speed limit being `v_max` (docs/model.md §2, "Keepout and speed zones"),
/// as Nav2's speed filter and controllers read it: 0 and unknown are no
/// limit; else the limit `base + multiplier · v` in percent (no limit
/// outside [0, 100]) or m/s (no limit below 0, none either at or above the
/// AGVs' own), and a limit of exactly 0 is Nav2's code for no limit.
pub(super) fn speed_factor(v: i8, filter: &scenario::SpeedFilter, v_max: f64) -> f64 {
    if v == ros_map::FREE || v == ros_map::UNKNOWN {
        return 1.0;
    }
    let limit = filter.base + filter.multiplier * f64::from(v);
    let factor = match filter.kind {
        SpeedLimitKind::Percent if (0.0..=100.0).contains(&limit) => limit / 100.0,
        SpeedLimitKind::Absolute if limit >= 0.0 => (limit / v_max).min(1.0),
        _ => 1.0,
    };
    if factor > 0.0 { factor } else { 1.0 }
}
