//! `cargo xtask sweep`: beyond the paper. The paper fixes the DP's slot slack
//! at 1.3 (N = ceil(1.3 P)); the sweep shows what each slack buys in SE and
//! costs in tasks per hour, on the same trials for every slack and for A*.

use crate::figures::GainEstimate;
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, RunArgs, RunOptions};
use qosnav::{Method, Scenario, World, output, progress};
use std::fmt::Write;
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

pub const OUTPUTS: [&str; 3] = ["sweep.csv", "sweep.svg", "sweep.png"];

/// Trials of a sweep unless `--trials` says otherwise: a sweep runs the
/// proposed method once per slack, so it takes fewer trials than the paper's
/// 1000 to stay within minutes; the paired comparison keeps the intervals
/// narrow.
pub const DEFAULT_TRIALS: u64 = 200;

#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// The scenario file [default: scenarios/paper.json of the workspace].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// The slot slacks to try (N = ceil(slack · P)), comma-separated.
    // A list may start with a minus (`-1,2`): it reaches the slack check,
    // which names the flag, instead of clap taking it for a flag.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1.0,1.1,1.2,1.3,1.5,1.8,2.2",
        allow_hyphen_values = true
    )]
    pub slacks: Vec<f64>,
    /// How the fleet is coordinated, for every method: none (the paper) or
    /// reservations; the scenario's `fleet.coordination` by default.
    #[arg(long, value_parser = qosnav::Coordination::parse_flag)]
    pub coordination: Option<qosnav::Coordination>,
    /// Trials per slack [default: 200].
    #[command(flatten)]
    pub run: RunArgs,
    /// Output directory [default: results/sweep of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One point of the sweep.
pub struct Point {
    pub slack: f64,
    pub proposed: MethodSummary,
    pub gain: GainEstimate,
}

pub struct Sweep {
    pub astar: MethodSummary,
    pub points: Vec<Point>,
}

fn run_method(
    world: &World,
    method: Method,
    options: &RunOptions,
    what: &str,
) -> Result<Vec<TrialOutcome>, Error> {
    let bar = progress::trials_bar(options.trials, what);
    let run = experiment::run(world, &[method], options, |_, o| o, || bar.inc(1));
    bar.finish_and_clear();
    let run = run?;
    for warning in run.plan_failures.iter().filter_map(|f| f.warning()) {
        output::stderr_line(format_args!("xtask: warning: {what}: {warning}"));
    }
    Ok(run.per_trial.into_iter().flatten().collect())
}

fn summary(method: Method, options: &RunOptions, outcomes: &[TrialOutcome]) -> MethodSummary {
    let s: RunSummary = outcomes.iter().collect();
    MethodSummary::new(method, options, &s)
}

pub fn run(root: &Path, args: &SweepArgs) -> Result<(), Error> {
    let path = args
        .scenario
        .clone()
        .unwrap_or_else(|| root.join("scenarios/paper.json"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("results/sweep"));
    let base = World::new(Scenario::load(&path)?)?;
    if args.slacks.is_empty() {
        return Err("--slacks: give at least one slack".into());
    }
    // Every slack is checked before any work, so a typo fails at once; the
    // variants share the base world's grid and radio model.
    let mut worlds = Vec::with_capacity(args.slacks.len());
    for &slack in &args.slacks {
        worlds.push(base.variant("--slacks", |s| s.planning.slot_slack = slack)?);
    }
    let run = RunArgs {
        trials: args.run.trials.or(Some(DEFAULT_TRIALS)),
        ..args.run.clone()
    };
    let options = run.options(&base, 1, false)?;
    // Staged before the trials, as `reproduce` does.
    let staging = Staging::new(&out, &OUTPUTS)?;

    let coordination = args.coordination.unwrap_or(base.coordination());
    let (astar_method, proposed_method) = (
        Method::ASTAR.with_coordination(coordination),
        Method::PROPOSED.with_coordination(coordination),
    );
    let astar = run_method(&base, astar_method, &options, "A*")?;
    let astar_refs: Vec<&TrialOutcome> = astar.iter().collect();
    let mut points = Vec::with_capacity(worlds.len());
    for (world, &slack) in worlds.iter().zip(&args.slacks) {
        let proposed = run_method(world, proposed_method, &options, &format!("slack {slack}"))?;
        let refs: Vec<&TrialOutcome> = proposed.iter().collect();
        points.push(Point {
            slack,
            proposed: summary(proposed_method, &options, &proposed),
            gain: GainEstimate::paired(&refs, &astar_refs),
        });
    }
    let sweep = Sweep {
        astar: summary(astar_method, &options, &astar),
        points,
    };
    staging.write("sweep.csv", &sweep.csv())?;
    crate::plot::sweep(&staging, &sweep)?;
    staging.commit()?;
    output::stderr_line(format_args!(
        "{} slacks x {} trials x {} s; files in {}",
        args.slacks.len(),
        options.trials,
        options.duration_s,
        out.display()
    ));
    for p in &sweep.points {
        output::stderr_line(format_args!(
            "slack {:>4}: SE {:.4} ({:+.2} %), {:.1} tasks per AGV-hour (A*: {:.4}, {:.1})",
            p.slack,
            p.proposed.mean_se_bps_hz,
            p.gain.estimate,
            p.proposed.tasks_finished_per_agv_hour,
            sweep.astar.mean_se_bps_hz,
            sweep.astar.tasks_finished_per_agv_hour
        ));
    }
    Ok(())
}

impl Sweep {
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "slack,mean_se_proposed,mean_se_astar,se_gain_percent,se_gain_ci95_low,se_gain_ci95_high,\
             tasks_per_agv_hour_proposed,tasks_per_agv_hour_astar,median_normalised_time_proposed,\
             obstacle_violations_per_agv_hour,agv_violations_per_agv_hour\n",
        );
        for p in &self.points {
            let median = p
                .proposed
                .normalised_time
                .as_ref()
                .map_or(f64::NAN, |t| t.median);
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{}",
                p.slack,
                p.proposed.mean_se_bps_hz,
                self.astar.mean_se_bps_hz,
                p.gain.estimate,
                p.gain.ci95_low,
                p.gain.ci95_high,
                p.proposed.tasks_finished_per_agv_hour,
                self.astar.tasks_finished_per_agv_hour,
                median,
                p.proposed.obstacle_violations_per_agv_hour,
                p.proposed.agv_violations_per_agv_hour
            );
        }
        s
    }
}
