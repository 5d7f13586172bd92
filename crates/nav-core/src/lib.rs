//! The vocabulary that every qosnav crate shares, and nothing more.
//!
//! Planners and maps are engines behind the traits defined here, in the way
//! ripgrep's `grep-matcher` defines `Matcher` for several regex engines:
//!
//! * [`RadioMap`]: link quality (SNR, spectral efficiency) per cell and at any point.
//! * [`PlanningMap`]: which cells the global planner may use, the discrete position
//!   g(u), and the distance to the nearest obstacle.
//! * [`GlobalPlanner`]: start, goal and maps to a time-indexed [`Trajectory`].
//! * [`LocalPlanner`]: the shared fleet snapshot and a target to one [`Control`].
//! * [`Shape`]: an obstacle as plain geometry, the one form every crate
//!   derives its view of an obstacle from.
//! * [`Reservations`]: which cells the other agents hold when (space-time
//!   planning); [`NoReservations`] when every agent plans alone.
//! * [`Learner`]: a radio map the fleet learns as it drives, for the
//!   planners.
//!
//! The crate does no I/O, allocates only in [`Trajectory`], and every function
//! is deterministic.

// Modules in layers, each using only those above it, so that no two import
// each other: plain values (geometry, motion, num, shape, seed), the map
// traits (map, raster, local, learn), the reservations' read side (reserve), the
// planner types and trait (plan), then what needs both of the last two: the
// conflicts of one plan (conflicts) and the reservations' write side (book).
mod book;
mod conflicts;
mod geometry;
mod learn;
mod local;
mod map;
mod motion;
mod num;
mod plan;
mod reserve;
mod shape;

pub use book::{ReservationBook, ReserveError};
pub use conflicts::{Conflicts, SlotClock};
pub use geometry::{Cell, GeometryError, GridGeometry};
pub use glam::DVec2;
pub use learn::{LearnError, Learner};
pub use local::LocalPlanner;
pub use map::{MapError, PlanningMap, RadioMap, se_from_snr_db};
pub use motion::{AgvState, Control, MotionLimits, Pose};
pub use num::Num;
pub use plan::{GlobalPlanner, Peer, PlanError, PlanRequest, Trajectory, retime, zone_slots};
pub use reserve::{AgentId, HoldRule, HoldRuleError, NoReservations, Reservations};
pub use shape::Shape;
pub mod raster;
pub mod seed;
