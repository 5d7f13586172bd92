//! One module per subcommand; each parses nothing itself (clap does) and
//! returns [`qosnav::Error`] for the binary to print.

pub mod estimate;
pub mod merge;
pub mod plan;
pub mod radio_map;
pub mod replay;
pub mod simulate;
pub mod validate;

use qosnav::experiment::PlanFailures;
use qosnav::{Error, Scenario, World, output};
use radio::RadioGrid;
use std::path::PathBuf;

/// The flags that pick a scenario and one trial's radio map, shared by
/// `radio-map` and `plan`.
#[derive(clap::Args, Debug)]
pub struct MapArgs {
    /// The scenario file (JSON).
    #[arg(long)]
    pub scenario: PathBuf,
    /// The run seed S: the map is trial K's of a run seeded S.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The trial K.
    #[arg(long, default_value_t = 0)]
    pub trial: u64,
    /// Path loss only, no shadowing.
    #[arg(long)]
    pub no_shadowing: bool,
}

impl MapArgs {
    /// The scenario's world and the radio map asked for.
    pub fn load(&self) -> Result<(World, RadioGrid), Error> {
        let world = World::new(Scenario::load(&self.scenario)?)?;
        let map = world.radio_map(self.seed, self.trial, !self.no_shadowing)?;
        Ok((world, map))
    }
}

/// One warning line per method some of whose plans failed.
pub fn warn(failures: &[PlanFailures]) {
    for warning in failures.iter().filter_map(PlanFailures::warning) {
        output::stderr_line(format_args!("qosnav: warning: {warning}"));
    }
}
