//! The façade of qosnav: it turns a [`Scenario`] into the concrete maps and
//! planners (the only place besides the binaries that names them), and holds
//! the output helpers the binaries share.
//!
//! Everything here is deterministic; the only I/O is in [`output`], which
//! writes a file whole or not at all.

pub mod cli;
pub mod experiment;
pub mod output;
pub mod progress;
mod world;

pub use scenario::Scenario;
pub use world::{Method, World, WorldError};

/// Every error a qosnav command can end with. Binaries print it on one line
/// and exit with code 2.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0}")]
    Scenario(#[from] scenario::ScenarioError),
    #[error("{0}")]
    World(#[from] WorldError),
    #[error("{0}")]
    Plan(#[from] nav_core::PlanError),
    #[error("{0}")]
    Output(#[from] output::OutputError),
    #[error("{0}")]
    Usage(String),
}
