use super::*;
use crate::testing::{points, reference_distance, shapes};
use nav_core::raster::RasterPlanningMap;
use proptest::prelude::*;
use qosnav_fixtures::paper;

const SIDE: f64 = 20.0;

fn area() -> GridGeometry {
    GridGeometry::new(SIDE, SIDE, 0.5).unwrap()
}

fn d(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// g(u) by a full scan: the first of the nearest free centres in index
/// order.
fn brute_force_discretize(map: &OccupancyGrid, p: DVec2) -> Option<Cell> {
    let g = map.geometry();
    let c = g.cell_containing(p)?;
    if map.is_free(c) {
        return Some(c);
    }
    let mut best: Option<(f64, usize)> = None;
    for k in (0..g.len()).filter(|&k| map.free_mask()[k]) {
        let d2 = g.centre(g.cell(k)).distance_squared(p);
        if best.is_none_or(|(b, _)| d2 < b) {
            best = Some((d2, k));
        }
    }
    best.map(|(_, k)| g.cell(k))
}

#[test]
fn without_obstacles_everything_is_free_and_far() {
    let map = OccupancyGrid::new(area(), &[], 3.0).unwrap();
    assert_eq!(map.free_count(), area().len());
    assert_eq!(map.obstacle_distance(d(3.0, 4.0)), f64::INFINITY);
    assert_eq!(map.exact_obstacle_distance(d(-3.0, 4.0)), f64::INFINITY);
    assert_eq!(map.discretize(d(0.1, 0.1)), Ok(Cell::new(0, 0)));
}

#[test]
fn degenerate_positions() {
    let map = OccupancyGrid::new(
        area(),
        &[Shape::Circle {
            centre: d(5.0, 5.0),
            radius_m: 1.0,
        }],
        1.0,
    )
    .unwrap();
    assert!(map.obstacle_distance(d(f64::NAN, 1.0)).is_nan());
    assert!(map.exact_obstacle_distance(d(1.0, f64::NAN)).is_nan());
    assert_eq!(
        map.exact_obstacle_distance(d(f64::INFINITY, 1.0)),
        f64::INFINITY
    );
    // Off the raster the exact distance is used: 100 - 5 - 1.
    assert!((map.obstacle_distance(d(100.0, 5.0)) - 94.0).abs() < 1e-4);
    assert!(matches!(
        map.discretize(d(SIDE + 0.01, 3.0)),
        Err(MapError::Outside(_))
    ));
    assert!(matches!(
        map.discretize(d(f64::NAN, 3.0)),
        Err(MapError::Outside(_))
    ));
}

#[test]
fn no_free_cell_is_an_error() {
    let wall = Shape::Rectangle {
        min: d(-1.0, -1.0),
        max: d(SIDE + 1.0, SIDE + 1.0),
    };
    let map = OccupancyGrid::new(area(), &[wall], 0.0).unwrap();
    assert_eq!(map.free_count(), 0);
    assert_eq!(map.discretize(d(3.0, 3.0)), Err(MapError::NoFreeCell));
    assert_eq!(map.obstacle_distance(d(3.0, 3.0)), 0.0);
}

#[test]
fn refuses_bad_input_naming_the_obstacle() {
    let ok = Shape::Circle {
        centre: d(1.0, 1.0),
        radius_m: 1.0,
    };
    let bad = Shape::Circle {
        centre: d(1.0, 1.0),
        radius_m: -1.0,
    };
    let err = OccupancyGrid::new(area(), &[ok.clone(), bad], 1.0).unwrap_err();
    assert_eq!(
        err,
        GridError::Obstacle {
            index: 1,
            reason: ShapeError::NonPositiveRadius(-1.0)
        }
    );
    assert_eq!(
        err.to_string(),
        "obstacle 1: circle radius -1 m is not positive"
    );
    let one = std::slice::from_ref(&ok);
    assert_eq!(
        OccupancyGrid::new(area(), one, -0.5).unwrap_err(),
        GridError::BadClearance(-0.5)
    );
    assert_eq!(
        OccupancyGrid::new(area(), one, f64::INFINITY).unwrap_err(),
        GridError::BadClearance(f64::INFINITY)
    );
    assert_eq!(
        OccupancyGrid::with_field_step(area(), one, 1.0, 0.0).unwrap_err(),
        GridError::BadFieldStep(0.0)
    );
    assert!(matches!(
        OccupancyGrid::with_field_step(area(), one, 1.0, 1e-4),
        Err(GridError::FieldTooLarge { .. })
    ));
}

#[test]
fn default_field_step_divides_the_grid_step() {
    let step = |s: f64| default_field_step(&GridGeometry::new(10.0, 10.0, s).unwrap());
    assert!((step(0.5) - 0.1).abs() < 1e-15);
    assert_eq!(step(1.0), 0.1);
    assert_eq!(step(0.25), 0.25 / 3.0);
    assert_eq!(step(0.05), 0.05);
}

#[test]
fn zero_clearance_still_excludes_obstacle_cells() {
    let geometry = GridGeometry::new(5.0, 5.0, 1.0).unwrap();
    let shelf = Shape::Rectangle {
        min: d(1.0, 1.0),
        max: d(2.0, 4.0),
    };
    let map = OccupancyGrid::new(geometry, &[shelf], 0.0).unwrap();
    assert_eq!(map.free_count(), 25 - 3);
    assert!(!map.is_free(Cell::new(1, 2)));
    assert!(map.is_free(Cell::new(2, 2)));
}

#[test]
fn error_bound_is_nearly_attained_by_a_point_obstacle() {
    // A tiny disc at the centre of the raster square [2.0, 2.1]²: the
    // interpolant there averages four corners 0.0707 m away, the exact
    // distance is 0, so the proved h/√2 cannot be lowered much.
    let geometry = GridGeometry::new(5.0, 5.0, 0.5).unwrap();
    let dot = Shape::Circle {
        centre: d(2.05, 2.05),
        radius_m: 1e-4,
    };
    let map = OccupancyGrid::new(geometry, &[dot], 1.0).unwrap();
    let p = d(2.05, 2.05);
    let error = (map.obstacle_distance(p) - map.exact_obstacle_distance(p)).abs();
    assert!(error <= map.distance_error_bound_m());
    assert!(error > 0.99 * map.distance_error_bound_m(), "{error}");
}

#[test]
fn paper_layout_index_prunes_to_a_few_shapes() {
    // The fixtures give plain data: a grid type of theirs would be another
    // copy of this crate, not the one under test here.
    let shapes = paper::shapes(
        |min, max| Shape::Rectangle { min, max },
        |centre, radius_m| Shape::Circle { centre, radius_m },
    );
    let map = OccupancyGrid::new(paper::geometry(), &shapes, paper::clearance_m()).unwrap();
    let mean = map.index.as_ref().unwrap().mean_candidates();
    // Of 16 shapes, mostly the one nearest wall, shelf or pillar remains.
    assert!(mean < 2.0, "{mean} candidates per block");
}

/// A layout and query points over and around it.
fn layout_and_points(
    max_shapes: usize,
    n: usize,
) -> impl Strategy<Value = (Vec<Shape>, Vec<DVec2>)> {
    shapes(SIDE, max_shapes).prop_flat_map(move |s| {
        let p = points(&s, SIDE, n);
        (Just(s), p)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn parry_distances_match_f64_references_within_the_roundoff_bound(
        (shapes, pts) in layout_and_points(6, 100)
    ) {
        let map = OccupancyGrid::new(area(), &shapes, 1.0).unwrap();
        for (s, o) in shapes.iter().zip(&map.obstacles) {
            for &p in &pts {
                let (got, want) = (f64::from(o.distance(p)), reference_distance(s, p));
                prop_assert!((got - want).abs() <= map.roundoff_m,
                    "{s:?} at {p}: parry {got}, f64 {want}, bound {}", map.roundoff_m);
            }
        }
    }

    /// The raster's block-by-block pass (candidates nearest first, stopped
    /// at the first floor above the block's largest value, rectangles by
    /// rows and columns) gives every node exactly the minimum over all
    /// shapes of their own distance queries.
    #[test]
    fn raster_nodes_are_the_minimum_over_all_shapes(
        shapes in shapes(SIDE, 12),
        step in prop::sample::select(vec![0.1, 0.13, 0.25, 0.5]),
    ) {
        let map = OccupancyGrid::with_field_step(area(), &shapes, 1.0, step).unwrap();
        let intervals = |len: f64| ((len / step) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let (nx, ny) = (intervals(SIDE), intervals(SIDE));
        let values = map.node_distances(nx, ny);
        let stride = DistanceField::stride(nx);
        prop_assert_eq!(values.len(), stride * (ny + 2));
        for b in 0..=ny {
            for a in 0..=nx {
                let p = DVec2::new(a as f64 * step, b as f64 * step);
                let want = map.brute_force_distance(p);
                prop_assert_eq!(values[b * stride + a].to_bits(), want.to_bits(), "node {} {}", a, b);
            }
        }
    }

    /// A rectangle's distance from its two per-axis shifts is parry2d's
    /// query bit for bit, inside, on and off the box.
    #[test]
    fn box_distance_splits_by_axis(
        (x0, y0) in (-5.0..5.0f64, -5.0..5.0f64),
        (w, h) in (0.01..8.0f64, 0.01..8.0f64),
        pts in prop::collection::vec((-12.0..12.0f64, -12.0..12.0f64), 64),
    ) {
        let shape = Shape::Rectangle { min: d(x0, y0), max: d(x0 + w, y0 + h) };
        let o = Obstacle::new(&shape).unwrap();
        let half = o.box_half_extents().unwrap();
        let c = o.centre();
        // Points on the box's edges and corners as well as around it.
        let edges = [d(x0, y0), d(x0 + w, y0 + h), d(x0, y0 + 0.5 * h), d(x0 + 0.5 * w, y0 + h)];
        for p in pts.into_iter().map(|(x, y)| d(x, y)).chain(edges) {
            let q = p - c;
            let split = (box_shift_squared(q.x as f32, half.x)
                + box_shift_squared(q.y as f32, half.y))
            .sqrt();
            prop_assert_eq!(split.to_bits(), o.distance(p).to_bits(), "at {}", p);
        }
    }

    #[test]
    fn indexed_exact_distance_is_the_minimum_over_all_shapes(
        (shapes, pts) in layout_and_points(12, 200)
    ) {
        let map = OccupancyGrid::new(area(), &shapes, 1.0).unwrap();
        for &p in &pts {
            let all = f64::from(map.brute_force_distance(p));
            prop_assert_eq!(map.exact_obstacle_distance(p), all, "at {}", p);
        }
    }

    #[test]
    fn field_error_is_within_the_bound(
        (shapes, pts) in layout_and_points(12, 300),
        step in prop::sample::select(vec![0.05, 0.1, 0.125, 0.3]),
    ) {
        let map = OccupancyGrid::with_field_step(area(), &shapes, 1.0, step).unwrap();
        let bound = map.distance_error_bound_m();
        for &p in &pts {
            let (fast, exact) = (map.obstacle_distance(p), map.exact_obstacle_distance(p));
            prop_assert!((fast - exact).abs() <= bound,
                "at {p}: field {fast}, exact {exact}, bound {bound}");
        }
    }

    #[test]
    fn a_cell_is_free_exactly_when_its_centre_is_clear(
        shapes in shapes(SIDE, 10),
        clearance in 0.0..4.0f64,
    ) {
        let map = OccupancyGrid::new(area(), &shapes, clearance).unwrap();
        let g = area();
        let mut count = 0;
        for k in 0..g.len() {
            let centre = g.centre(g.cell(k));
            let d = f64::from(map.brute_force_distance(centre));
            prop_assert_eq!(map.free_mask()[k], d >= clearance && d > 0.0, "cell {:?}", g.cell(k));
            count += usize::from(map.free_mask()[k]);
        }
        prop_assert_eq!(map.free_count(), count);
    }

    #[test]
    fn discretize_finds_the_nearest_free_centre_with_the_tie_rule(
        (shapes, pts) in layout_and_points(10, 60),
        clearance in 0.5..3.0f64,
    ) {
        let map = OccupancyGrid::new(area(), &shapes, clearance).unwrap();
        for &p in &pts {
            match (map.discretize(p), brute_force_discretize(&map, p)) {
                (Ok(c), Some(want)) => {
                    prop_assert!(map.is_free(c));
                    prop_assert_eq!(c, want, "at {}", p);
                }
                (Err(MapError::Outside(_)), None) => prop_assert!(!area().contains(p)),
                (Err(MapError::NoFreeCell), None) => prop_assert_eq!(map.free_count(), 0),
                (got, want) => prop_assert!(false, "at {p}: {got:?} vs {want:?}"),
            }
        }
    }

    #[test]
    fn discretize_breaks_exact_ties_by_j_then_i(
        seed_cells in prop::collection::vec((0u32..20, 0u32..20), 1..6),
    ) {
        // Symmetric layouts make exact ties: a query at a cell corner is
        // equally near the four centres around it.
        let geometry = GridGeometry::new(10.0, 10.0, 0.5).unwrap();
        let shapes: Vec<Shape> = seed_cells.iter().map(|&(i, j)| {
            let lo = d(f64::from(i), f64::from(j)) * 0.5;
            Shape::Rectangle { min: lo - 0.75, max: lo + 1.25 }
        }).collect();
        let map = OccupancyGrid::new(geometry, &shapes, 0.5).unwrap();
        for &(i, j) in &seed_cells {
            let corner = d(f64::from(i), f64::from(j)) * 0.5;
            for p in [corner, corner + d(0.25, 0.0), corner + d(0.0, 0.25)] {
                prop_assert_eq!(map.discretize(p).ok(), brute_force_discretize(&map, p), "at {}", p);
            }
        }
    }

    #[test]
    fn agrees_with_the_raster_reference_map(
        blocked in prop::collection::vec(prop::bool::weighted(0.15), 400),
        clearance in prop::sample::select(vec![0.0, 0.6, 1.1, 1.6, 2.3]),
        pts in prop::collection::vec((-0.5..10.5f64, -0.5..10.5f64), 50),
    ) {
        // Clearances where no centre-to-square distance of a 0.5 m grid
        // (√(a² + b²) with a, b multiples of 0.25) lies within f32 rounding.
        let geometry = GridGeometry::new(10.0, 10.0, 0.5).unwrap();
        let squares: Vec<Shape> = (0..geometry.len()).filter(|&k| blocked[k]).map(|k| {
            let c = geometry.cell(k);
            let lo = d(f64::from(c.i), f64::from(c.j)) * 0.5;
            Shape::Rectangle { min: lo, max: lo + 0.5 }
        }).collect();
        let reference = RasterPlanningMap::new(geometry, blocked, clearance);
        let map = OccupancyGrid::new(geometry, &squares, clearance).unwrap();
        prop_assert_eq!(map.free_mask(), reference.free_mask());
        for (x, y) in pts {
            let p = d(x, y);
            prop_assert_eq!(map.discretize(p), reference.discretize(p), "at {}", p);
            let (ours, theirs) = (map.exact_obstacle_distance(p), reference.exact_obstacle_distance(p));
            // Both are infinite when nothing is blocked.
            prop_assert!(ours == theirs || (ours - theirs).abs() <= map.roundoff_m,
                "at {p}: {ours} vs {theirs}");
        }
    }
}

/// A 10 m x 6 m area at 0.5 m over a raster of 0.05 m pixels: a wall of
/// pixels along the bottom, a block in the middle, plus one circle.
fn pixel_map() -> (OccupancyGrid, PixelObstacles, Vec<bool>) {
    let (nx, ny) = (200, 120);
    let blocked: Vec<bool> = (0..nx * ny)
        .map(|k| {
            let (a, b) = (k % nx, k / nx);
            b < 4 || ((90..110).contains(&a) && (50..70).contains(&b))
        })
        .collect();
    let pixels = PixelObstacles::new(nx, ny, 0.05, &blocked).expect("pixels");
    let circle = Shape::Circle {
        centre: d(8.0, 4.0),
        radius_m: 0.3,
    };
    let geometry = GridGeometry::new(10.0, 6.0, 0.5).expect("geometry");
    let map = OccupancyGrid::with_pixels(geometry, &[circle], pixels.clone(), 1.0).expect("map");
    (map, pixels, blocked)
}

#[test]
fn pixel_obstacles_join_the_shapes() {
    let (map, pixels, _) = pixel_map();
    // Beside the block (x 4.5..5.5, y 2.5..3.5) and above the wall (y < 0.2).
    assert_eq!(map.exact_obstacle_distance(d(4.0, 3.0)), 0.5);
    assert_eq!(map.exact_obstacle_distance(d(5.0, 3.0)), 0.0);
    assert!((map.exact_obstacle_distance(d(1.0, 1.2)) - 1.0).abs() < 1e-12);
    // The circle still counts: 0.2 m from its rim.
    assert!((map.exact_obstacle_distance(d(8.5, 4.0)) - 0.2).abs() < 1e-6);
    assert_eq!(
        map.pixels().map(|p| p.blocked_count()),
        Some(pixels.blocked_count())
    );
    // Free cells: centre at least the clearance from every pixel and shape.
    for k in 0..map.geometry().len() {
        let c = map.geometry().centre(map.geometry().cell(k));
        assert_eq!(
            map.free_mask()[k],
            map.exact_obstacle_distance(c) >= 1.0,
            "{c}"
        );
    }
    assert!(map.free_count() > 0 && map.free_count() < map.geometry().len());
    // A raster larger than the area is refused.
    let small = GridGeometry::new(5.0, 6.0, 0.5).expect("geometry");
    assert!(OccupancyGrid::with_pixels(small, &[], pixels, 1.0).is_err());
}

#[test]
fn pixel_field_error_is_within_the_bound() {
    let (map, _, _) = pixel_map();
    let bound = map.distance_error_bound_m();
    let mut worst = 0.0f64;
    for k in 0..20_000u32 {
        let p = d(
            f64::from(k * 7919 % 10_007) / 10_007.0 * 10.0,
            f64::from(k * 104_729 % 10_009) / 10_009.0 * 6.0,
        );
        let err = (map.obstacle_distance(p) - map.exact_obstacle_distance(p)).abs();
        worst = worst.max(err);
        assert!(err <= bound, "{p}: {err} > {bound}");
    }
    // The bound is h/√2 + 3ε; the worst seen is a good part of it.
    assert!(worst > 0.2 * bound, "{worst} vs {bound}");
}
