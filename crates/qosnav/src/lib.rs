//! The façade of qosnav: it turns a [`Scenario`] into the concrete maps and
//! planners (the only place besides the binaries that names them), and holds
//! the output helpers the binaries share.
//!
//! Everything here is deterministic; the only I/O is in [`output`], which
//! writes a file whole or not at all.

pub mod cli;
mod error;
pub mod experiment;
mod failures;
pub mod guarantee;
pub mod mcap_log;
mod method;
pub mod output;
pub mod planning;
pub mod progress;
mod record_codec;
pub mod replay;
pub mod scene;
pub mod shard;
pub mod simulate;
pub mod study;
mod world;

pub use error::Error;
pub use method::{Coordination, GlobalKind, LocalKind, Method, PlannerField};
pub use scenario::Scenario;
pub use world::{Estimated, Measurements, Online, ROADMAP_PITCHES_M, World, WorldError};
