//! The paper's layout (`scenarios/paper.json`) as a planning map.

use grid::{OccupancyGrid, Shape};
use nav_core::{Cell, DVec2, PlanningMap};
use qosnav_fixtures::paper;

fn map() -> OccupancyGrid {
    let shapes = paper::shapes(
        |min, max| Shape::Rectangle { min, max },
        |centre, radius_m| Shape::Circle { centre, radius_m },
    );
    OccupancyGrid::new(paper::geometry(), &shapes, paper::clearance_m())
        .expect("the paper layout is valid")
}

#[test]
fn free_cell_count() {
    // Counted by hand, centres at odd multiples of 0.25 m:
    // * the walls (0.2 m) leave centres 3.25..=46.75 m on each axis: 88² = 7744;
    // * a shelf blocks the 14 x 32 centres within 3 m of its box, less 8 free
    //   ones at each rounded corner (offsets a/4, b/4 m, a and b odd, with
    //   a² + b² >= 144): 448 - 32 = 416, eight shelves 3328, disjoint;
    // * a pillar blocks centres nearer than 3.4 m, a² + b² < 184.96:
    //   37 per quadrant, 148 each, 592 for four;
    // * the pillars at x = 12.5 and 37.5 m share one blocked centre with each
    //   of the four shelf corners facing them, 8 counted twice.
    // 7744 - 3328 - 592 + 8 = 3832.
    let map = map();
    assert_eq!(map.free_count(), 3832);
}

#[test]
fn transport_points_are_free() {
    let map = map();
    for p in paper::transport_points() {
        let c = map.discretize(p).unwrap();
        assert_eq!(Some(c), map.geometry().cell_containing(p), "{p}");
        assert!(map.is_free(c), "{p}");
        assert!(
            map.exact_obstacle_distance(p) >= paper::clearance_m(),
            "{p}"
        );
    }
}

#[test]
fn fast_distance_is_within_seven_centimetres() {
    // 0.1 m raster: h/√2 = 0.0707 m, plus the f32 rounding allowance.
    let bound = map().distance_error_bound_m();
    assert!((0.0707..0.071).contains(&bound), "{bound}");
}

#[test]
fn known_distances_and_cells() {
    let map = map();
    // Midway between two shelves (x in [8, 9] and [16, 17]).
    assert_eq!(map.exact_obstacle_distance(DVec2::new(12.5, 15.0)), 3.5);
    // On a pillar and inside a shelf.
    assert_eq!(map.exact_obstacle_distance(DVec2::new(25.0, 12.0)), 0.0);
    assert_eq!(map.obstacle_distance(DVec2::new(8.5, 15.0)), 0.0);
    // The hall's corner is inside two walls.
    assert_eq!(map.obstacle_distance(DVec2::new(50.0, 50.0)), 0.0);
    // From inside the shelf at x in [8, 9], the nearest free centres are 3.25 m
    // beyond either face: x = 4.75 (cell 9) is nearer to x = 8.4 than 12.25.
    assert_eq!(
        map.discretize(DVec2::new(8.4, 15.1)).unwrap(),
        Cell::new(9, 30)
    );
}
