//! The planning map of qosnav, built from obstacle shapes with parry2d.
//!
//! [`OccupancyGrid`] implements [`nav_core::PlanningMap`] (SPEC §2):
//!
//! * **Obstacles** are [`Shape`]s (rectangles, circles, strictly convex
//!   polygons) in metres; the hall's walls are obstacles like any other. The
//!   distance to an obstacle is 0 inside it.
//! * **Free cells**: a cell is free for global planning when the exact
//!   distance from its centre to every obstacle is at least the clearance
//!   (D_hit + D_safe = 3 m in the paper). With a clearance of 0 a centre in or
//!   on an obstacle is still not free, as in `nav_core::raster`.
//! * **g(u)** ([`PlanningMap::discretize`]): the cell containing u if free,
//!   else the free cell whose centre is nearest to u, ties to the smaller j,
//!   then the smaller i. A search over square rings around u's cell stops at
//!   the first ring that cannot hold a nearer centre, so its cost grows with
//!   the distance to free space, not with the size of the map.
//! * **Exact distance** ([`PlanningMap::exact_obstacle_distance`]): the
//!   minimum over obstacles of parry2d's distance. Rectangles and circles are
//!   parry2d's `Cuboid` and `Ball`; a polygon is queried edge by edge as
//!   parry2d `Segment`s plus a half-plane test for its inside, because
//!   parry2d's `ConvexPolygon` goes through GJK, whose stopping tolerance is
//!   about 1e-3 of the distance (up to 9 cm were measured at 30 m). Each
//!   shape is queried in a frame centred on it, subtracting in f64 before
//!   rounding to parry2d's f32. A block index over the area keeps, for each
//!   0.8 m square, the few shapes that can be nearest anywhere in it, so a
//!   query looks at those only and still returns the same minimum.
//! * **Fast distance** ([`PlanningMap::obstacle_distance`]): exact distances
//!   on a raster of step h (0.1 m for the paper's 0.5 m grid, see
//!   [`default_field_step`]), read back bilinearly: a few nanoseconds. Its
//!   error is at most h/√2 plus a rounding term, proved in
//!   [`OccupancyGrid::distance_error_bound_m`](PlanningMap::distance_error_bound_m)
//!   from the distance being 1-Lipschitz; the bound is attained up to the
//!   rounding term by a point obstacle at the centre of a raster square.
//!   Points off the raster get the exact distance.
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
mod shape;
#[cfg(test)]
mod testing;

pub use nav_core::PlanningMap;
pub use occupancy::{
    GridError, MAX_FIELD_NODES, OccupancyGrid, TARGET_FIELD_STEP_M, default_field_step,
};
pub use shape::{MAX_COORDINATE_M, Shape, ShapeError};
