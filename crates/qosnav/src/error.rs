//! Every error a qosnav command can end with, gathered from the modules'
//! own error types: the top of the module graph, so that no module below
//! it has to name it to report its own failures.

use crate::failures::AllPlansFailed;
use crate::world::WorldError;
use crate::{mcap_log, output, shard};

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
    Sim(#[from] fleet_sim::SimError),
    #[error("{0}")]
    Shard(#[from] shard::ShardError),
    /// A run that measured nothing because the global planner refused every
    /// task.
    #[error("{0}")]
    AllPlansFailed(#[from] AllPlansFailed),
    #[error("{0}")]
    Usage(String),
    #[error("{0}")]
    McapLog(#[from] mcap_log::McapLogError),
    /// The caller's stop flag was raised ([`crate::experiment::run_each_until`]):
    /// the run ended early and returns nothing.
    #[error("interrupted")]
    Interrupted,
}
