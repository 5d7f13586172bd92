use fleet_sim::{RunSummary, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, RunArgs};
use qosnav::scene::Scene;
use qosnav::{Coordination, Error, Method, Scenario, World, mcap_log, output, progress};
use serde::Serialize;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (JSON).
    #[arg(long)]
    pub scenario: PathBuf,
    /// The method: proposed (DP + DWA) or astar (A* + DWA).
    #[arg(long, value_parser = parse_method)]
    pub method: Method,
    /// How the fleet is coordinated: none (the paper) or reservations; the
    /// scenario's `fleet.coordination` by default.
    #[arg(long, value_parser = Coordination::parse_flag)]
    pub coordination: Option<Coordination>,
    #[command(flatten)]
    pub run: RunArgs,
    /// Write the JSON summary here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write one CSV row per AGV per sampling time here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Write an MCAP log of one trial here, for Foxglove, Lichtblick or Rerun.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// The trial the MCAP log shows (0 by default).
    #[arg(long, requires = "mcap")]
    pub mcap_trial: Option<u64>,
}

pub fn parse_method(s: &str) -> Result<Method, String> {
    Method::by_name(s)
        .ok_or_else(|| format!("unknown method `{s}`, expected one of: {}", Method::names()))
}

#[derive(Serialize)]
struct SimulateJson<'a> {
    scenario: &'a str,
    seed: u64,
    summary: &'a MethodSummary,
    per_trial: Vec<TrialJson>,
    /// Every finished task's (arrival - t0)/τ_t0, trial by trial.
    normalised_times: &'a [f64],
}

#[derive(Serialize)]
struct TrialJson {
    trial: u64,
    mean_se_bps_hz: f64,
    tasks_finished: u64,
    tasks_abandoned: u64,
    tasks_unfinished: u64,
    plan_failures: u64,
    obstacle_violations: u64,
    agv_violations: u64,
    obstacle_violations_substep: u64,
    agv_violations_substep: u64,
    min_agv_distance_m: f64,
    min_obstacle_distance_m: f64,
    distance_m: f64,
}

impl TrialJson {
    fn of(o: &TrialOutcome) -> Self {
        Self {
            trial: o.trial,
            mean_se_bps_hz: o.mean_se(),
            tasks_finished: o.tasks_finished(),
            tasks_abandoned: o.tasks_abandoned(),
            tasks_unfinished: o.tasks_unfinished(),
            plan_failures: o.plan_failures(),
            obstacle_violations: o.obstacle_violations,
            agv_violations: o.agv_violations,
            obstacle_violations_substep: o.separation.obstacle_violations_substep,
            agv_violations_substep: o.separation.agv_violations_substep,
            min_agv_distance_m: o.separation.min_agv_distance_m,
            min_obstacle_distance_m: o.separation.min_obstacle_distance_m,
            distance_m: o.distance_m.iter().sum(),
        }
    }
}

pub fn run(args: &Args) -> Result<(), Error> {
    let world = World::new(Scenario::load(&args.scenario)?)?;
    let method = args
        .method
        .with_coordination(args.coordination.unwrap_or(world.coordination()));
    let options = args.run.options(&world, 1, args.trace.is_some())?;
    let mcap_trial = args.mcap_trial.unwrap_or(0);
    if args.mcap.is_some() && mcap_trial >= options.trials {
        return Err(Error::Usage(format!(
            "--mcap-trial: trial {mcap_trial} is beyond the run's {} trials (0 to {})",
            options.trials,
            options.trials - 1
        )));
    }
    // Both files are staged before the trials run: an unwritable one fails
    // in milliseconds, and neither target changes unless both are written.
    let mut outputs = output::Outputs::new();
    let out = args.out.as_deref().map(|p| outputs.stage(p)).transpose()?;
    let trace = args
        .trace
        .as_deref()
        .map(|p| outputs.stage(p))
        .transpose()?;
    let mcap = args.mcap.as_deref().map(|p| outputs.stage(p)).transpose()?;
    let bar = progress::trials_bar(options.trials, method.name);
    let run = experiment::run(&world, &[method], &options, |_, o| o, || bar.inc(1));
    bar.finish_and_clear();
    let run = run?;
    for warning in run.plan_failures.iter().filter_map(|f| f.warning()) {
        output::stderr_line(format_args!("qosnav: warning: {warning}"));
    }
    let outcomes: Vec<TrialOutcome> = run.per_trial.into_iter().flatten().collect();

    let summary: RunSummary = outcomes.iter().collect();
    let method_summary = MethodSummary::new(method, &options, &summary);
    if let Some(out) = &out {
        let json = SimulateJson {
            scenario: &world.scenario().name,
            seed: options.seed,
            summary: &method_summary,
            per_trial: outcomes.iter().map(TrialJson::of).collect(),
            normalised_times: &summary.normalised_times,
        };
        let text = serde_json::to_string_pretty(&json).map_err(|e| Error::Usage(e.to_string()))?;
        out.write(|w| writeln!(w, "{text}"))?;
    }
    if let Some(trace) = &trace {
        trace.write(|w| {
            writeln!(
                w,
                "trial,t_s,agv,x_m,y_m,theta_rad,v_mps,omega_radps,se_bps_hz,task"
            )?;
            for o in &outcomes {
                for r in &o.trace {
                    // In the map frame (docs/model.md §2).
                    let at = world.to_map(r.pose.position);
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{}",
                        o.trial,
                        r.t_s,
                        r.agv,
                        at.x,
                        at.y,
                        r.pose.theta,
                        r.control.v,
                        r.control.omega,
                        r.se_bps_hz,
                        r.task
                    )?;
                }
            }
            Ok(())
        })?;
    }
    if let Some(mcap) = &mcap {
        // The trial of the run itself when it was traced; otherwise run
        // again alone, with a trace, which gives the same trial bit for bit
        // (docs/model.md §6) and leaves the run's other outputs untouched.
        let scene = match outcomes.iter().find(|o| o.trial == mcap_trial) {
            Some(o) if options.record_trace => Scene::new(&world, method, options.seed, o)?,
            _ => Scene::of_trial(&world, method, &options, mcap_trial)?,
        };
        mcap.write_seekable(|w| mcap_log::write(&scene, w).map_err(std::io::Error::other))?;
    }
    outputs.commit()?;
    if out.is_none() && trace.is_none() && mcap.is_none() {
        let s = &method_summary;
        output::stdout(|w| {
            writeln!(
                w,
                "{}: {} trials, mean SE {:.4} bit/s/Hz, {} tasks finished, {} abandoned, violations (4f) {} (4g) {}, at sub-steps (4f) {} (4g) {}, closest AGVs {:.3} m",
                s.method,
                s.trials,
                s.mean_se_bps_hz,
                s.tasks_finished,
                s.tasks_abandoned,
                s.obstacle_violations,
                s.agv_violations,
                s.obstacle_violations_substep,
                s.agv_violations_substep,
                s.min_agv_distance_m
            )
        })?;
    }
    Ok(())
}
