use qosnav::experiment::RunArgs;
use qosnav::scene::Scene;
use qosnav::{Coordination, Error, Method, Scenario, World, output, replay};
use std::path::PathBuf;

/// `qosnav replay`: runs one trial with a trace and writes its replay page
/// (docs/model.md §7, "The replay page").
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (JSON).
    #[arg(long)]
    pub scenario: PathBuf,
    /// The method (proposed is DP + DWA, astar A* + DWA).
    #[arg(long, value_enum, default_value = "proposed")]
    pub method: Method,
    /// How the fleet is coordinated (none is the paper's); the scenario's
    /// `fleet.coordination` by default.
    #[arg(long, value_enum)]
    pub coordination: Option<Coordination>,
    /// The run seed S.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The trial K: the page shows trial K of a run seeded S.
    #[arg(long, default_value_t = 0)]
    pub trial: u64,
    /// Simulated time, s; the scenario's by default.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Write the page here.
    #[arg(long, value_parser = qosnav::cli::file_path)]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), Error> {
    let world = World::new(Scenario::load(&args.scenario)?)?;
    let method = args
        .method
        .with_coordination(args.coordination.unwrap_or(world.coordination()));
    // One trial is run, so the run's size is checked as one traced trial.
    let run = RunArgs {
        trials: Some(1),
        seed: args.seed,
        duration_s: args.duration_s,
    };
    let options = run.options(&world, 1, true)?;
    output::Inputs::of_scenario(&args.scenario).check("--out", &args.out)?;
    let mut outputs = output::Outputs::new();
    let out = outputs.stage(&args.out)?;
    let scene = Scene::of_trial(&world, method, &options, args.trial)?;
    let page = replay::page(&scene).map_err(|e| Error::Usage(format!("--out: {e}")))?;
    out.write(|w| w.write_all(page.as_bytes()))?;
    outputs.commit().map_err(Error::from)
}
