//! The planning map of qosnav, built from obstacle shapes with parry2d.
//!
//! [`OccupancyGrid`] implements [`nav_core::PlanningMap`] (docs/model.md §2):
//!
//! * **Obstacles** are [`Shape`]s (rectangles, circles, strictly convex
//!   polygons in either orientation) in metres; the hall's walls are
//!   obstacles like any other. The distance to an obstacle is 0 inside it.
//! * **Free cells**: a cell is free for global planning when the exact
//!   distance from its centre to every obstacle is at least the clearance
//!   (D_hit + D_safe = 3 m in the paper). With a clearance of 0 a centre in or
//!   on an obstacle is still not free, as in `nav_core::raster`.
//! * **g(u)** ([`PlanningMap::discretize`]): the cell containing u if free,
//!   else the free cell whose centre is nearest to u, ties to the smaller j,
//!   then the smaller i (compared on the same floating-point squared
//!   distance as the brute-force reference). A search over square rings
//!   around u's cell stops at the first ring that cannot hold a nearer
//!   centre, so its cost grows with the distance to free space, not with the
//!   size of the map.
//! * **Exact distance** ([`PlanningMap::exact_obstacle_distance`]): the
//!   minimum over obstacles of parry2d's distance. Rectangles and circles are
//!   parry2d's `Cuboid` and `Ball`; a polygon is queried edge by edge as
//!   parry2d `Segment`s plus a half-plane test for its inside, because
//!   parry2d's `ConvexPolygon` goes through GJK, whose stopping tolerance is
//!   about 1e-3 of the distance (errors up to 9 cm were measured at 30 m).
//!   Each shape is queried in a frame centred on it, subtracting in f64
//!   before rounding to parry2d's f32. A block index keeps, for each square
//!   of 8 x 8 raster intervals (0.8 m by default), the shapes that can be
//!   nearest anywhere in it (about 1.2 of the paper's 16), so a query looks
//!   at those only and still returns the same minimum.
//! * **Fast distance** ([`PlanningMap::obstacle_distance`]): exact distances
//!   on a raster of step h (0.1 m for the paper's 0.5 m grid, see
//!   [`default_field_step`]), read back bilinearly. Points off the raster
//!   (outside the area) get the exact distance.
//!
//! # Error bound of the fast distance
//!
//! [`PlanningMap::distance_error_bound_m`] is h/√2 + 3ε. Let f be the true
//! distance to the nearest obstacle, which is 1-Lipschitz, and p a point of a
//! raster square with corners v_k, at relative position (s, t) in it. The
//! bilinear weights w_k are non-negative, sum to 1 and reproduce affine
//! functions, so Σ w_k v_k = p and Σ w_k |v_k|² interpolates |x|² to
//! |p|² + h²·(s(1-s) + t(1-t)). Hence, by the Lipschitz bound and then
//! Jensen's inequality,
//!
//! |Σ w_k f(v_k) - f(p)| <= Σ w_k |v_k - p| <= (Σ w_k |v_k - p|²)^½
//! = h·(s(1-s) + t(1-t))^½ <= h/√2,
//!
//! with equality at the centre of a square for a point obstacle there (a
//! unit test gets within 1 % of it with a 0.1 mm disc). parry2d computes
//! f + e in f32 with |e| <= ε, ε = 2^-20·L, L the largest reach from a
//! shape's centre to a raster corner plus the shape's radius: sixteen units
//! of f32 rounding of L, four times the largest error the tests observe
//! against f64 references. (A shape far outside the area inflates L.) The nodes hold f + e (one ε) and the reference
//! [`PlanningMap::exact_obstacle_distance`] is f + e too (another ε); the
//! third ε covers the f64 interpolation arithmetic, orders of magnitude
//! smaller. For the paper's hall L is about 81 m and ε about 0.08 mm, so the
//! bound is 0.0709 m.
//!
//! ```
//! use grid::{OccupancyGrid, Shape};
//! use nav_core::{Cell, DVec2, GridGeometry, PlanningMap};
//!
//! let geometry = GridGeometry::new(10.0, 10.0, 0.5)?;
//! let shelf = Shape::Rectangle { min: DVec2::new(4.0, 2.0), max: DVec2::new(5.0, 8.0) };
//! let map = OccupancyGrid::new(geometry, &[shelf], 1.0)?;
//! assert_eq!(map.exact_obstacle_distance(DVec2::new(2.0, 5.0)), 2.0);
//! assert!((map.obstacle_distance(DVec2::new(2.0, 5.0)) - 2.0).abs() <= map.distance_error_bound_m());
//! // Inside the shelf: the nearest free centre is 1.25 m left of its edge.
//! assert_eq!(map.discretize(DVec2::new(4.1, 5.1))?, Cell::new(5, 10));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// The paper layout helper of the integration tests names this crate `grid`;
// the unit tests include it too.
#[cfg(test)]
extern crate self as grid;

mod field;
mod index;
mod occupancy;
mod pixels;
mod shape;
#[cfg(test)]
mod testing;
mod zones;

pub use nav_core::PlanningMap;
pub use occupancy::{
    GridError, MAX_FIELD_NODES, OccupancyGrid, TARGET_FIELD_STEP_M, default_field_step,
};
pub use pixels::{PixelError, PixelObstacles};
pub use shape::{MAX_COORDINATE_M, Shape, ShapeError, validate_shape};
pub use zones::{SpeedZones, ZoneError};
