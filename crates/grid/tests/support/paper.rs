//! The paper's layout (SPEC §5), shared by the tests and the benchmarks.

use grid::Shape;
use nav_core::{DVec2, GridGeometry};

/// D_hit + D_safe.
pub const CLEARANCE_M: f64 = 3.0;

/// The 50 m x 50 m hall on its 0.5 m grid.
pub fn geometry() -> GridGeometry {
    GridGeometry::new(50.0, 50.0, 0.5).expect("the paper's grid is valid")
}

fn rect(x0: f64, x1: f64, y0: f64, y1: f64) -> Shape {
    Shape::Rectangle {
        min: DVec2::new(x0, y0),
        max: DVec2::new(x1, y1),
    }
}

/// The four walls, eight shelves and four pillars of SPEC §5: 16 obstacles.
pub fn shapes() -> Vec<Shape> {
    let mut shapes = vec![
        rect(0.0, 50.0, 0.0, 0.2),
        rect(0.0, 50.0, 49.8, 50.0),
        rect(0.0, 0.2, 0.0, 50.0),
        rect(49.8, 50.0, 0.0, 50.0),
    ];
    for x0 in [8.0, 16.0, 33.0, 41.0] {
        for y0 in [10.0, 30.0] {
            shapes.push(rect(x0, x0 + 1.0, y0, y0 + 10.0));
        }
    }
    for (x, y) in [(25.0, 12.0), (25.0, 38.0), (12.5, 25.0), (37.5, 25.0)] {
        shapes.push(Shape::Circle {
            centre: DVec2::new(x, y),
            radius_m: 0.4,
        });
    }
    shapes
}

/// The eight transport points.
pub fn transport_points() -> Vec<DVec2> {
    [
        (5.0, 5.0),
        (5.0, 45.0),
        (45.0, 5.0),
        (45.0, 45.0),
        (12.5, 15.0),
        (12.5, 35.0),
        (37.5, 15.0),
        (37.5, 35.0),
    ]
    .into_iter()
    .map(|(x, y)| DVec2::new(x, y))
    .collect()
}
