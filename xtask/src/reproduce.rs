//! `cargo xtask reproduce`: both methods on the same trials, then the files.

use crate::ReproduceArgs;
use crate::figures::{Fig3, Fig4, GainEstimate};
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, RunOptions};
use qosnav::scene::Scene;
use qosnav::{Method, Scenario, World, output, progress};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

type Error = Box<dyn std::error::Error>;

const DEFAULT_SCENARIO: &str = "scenarios/paper.json";

/// The files a run writes, in the order they are listed to the user.
pub const OUTPUTS: [&str; 12] = [
    "fig3.csv",
    "fig4.csv",
    "summary.json",
    "fig3.svg",
    "fig3.png",
    "fig4.svg",
    "fig4.png",
    "layout.svg",
    "layout.png",
    "trial0-tasks.csv",
    "trial0-proposed.mcap",
    "README.txt",
];

#[derive(Serialize)]
struct Summary<'a> {
    command: String,
    code_version: String,
    scenario: &'a str,
    scenario_file: String,
    seed: u64,
    trials: u64,
    duration_s: f64,
    agvs: usize,
    methods: [MethodSummary; 2],
    /// Mean SE of proposed over A*, from the paired per-trial differences.
    se_gain_percent: GainEstimate,
    /// Median normalised task time of proposed over A*'s.
    median_normalised_time_ratio: Option<f64>,
}

pub fn run(root: &Path, args: &ReproduceArgs) -> Result<(), Error> {
    let scenario_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| root.join(DEFAULT_SCENARIO));
    let out_dir = args.out.clone().unwrap_or_else(|| root.join("results"));
    let world = World::new(Scenario::load(&scenario_path)?)?;
    let coordination = args.coordination.unwrap_or(world.coordination());
    let methods = Method::ALL.map(|m| m.with_coordination(coordination));
    let options = args.run.options(&world, methods.len(), false)?;
    // Every file is staged before the trials run, so a folder that cannot be
    // written fails at once, and none is replaced unless all are written.
    let staging = Staging::new(&out_dir, &OUTPUTS)?;

    let started = Instant::now();
    let bar = progress::trials_bar(options.trials, "reproduce");
    let agvs = options.agvs;
    // Whole outcomes are kept (without traces): 1000 trials x 2 methods hold
    // about 170 MB of SE samples, which this machine affords, and every
    // figure is then computed from the same data.
    let run = experiment::run(&world, &methods, &options, |_, o| o, || bar.inc(1));
    bar.finish_and_clear();
    let run = run?;
    for warning in run.plan_failures.iter().filter_map(|f| f.warning()) {
        output::stderr_line(format_args!("xtask: warning: {warning}"));
    }
    let per_trial = run.per_trial;
    let simulated = started.elapsed();

    let per_method = |m: usize| per_trial.iter().map(|t| &t[m]).collect::<Vec<_>>();
    let (proposed, astar) = (per_method(0), per_method(1));
    let summaries: Vec<RunSummary> = [&proposed, &astar]
        .iter()
        .map(|trials| {
            let mut s = RunSummary::new();
            for t in trials.iter() {
                s.add(t);
            }
            s
        })
        .collect();
    let fig3 = Fig3::new(
        &summaries[0].normalised_times,
        &summaries[1].normalised_times,
    );
    let fig4 = Fig4::new(&proposed, &astar);
    let gain = GainEstimate::paired(&proposed, &astar);

    // The layout picture shows trial 0's radio map and the first tasks of
    // both methods, driven from the trace.
    let radio = world.radio_map(options.seed, 0, true)?;
    let first = RunOptions {
        trials: 1,
        record_trace: true,
        ..options.clone()
    };
    let traces: Vec<TrialOutcome> = experiment::run(&world, &methods, &first, |_, o| o, || ())?
        .per_trial
        .into_iter()
        .flatten()
        .collect();

    let first_methods = methods;
    let methods = [
        MethodSummary::new(methods[0], &options, &summaries[0]),
        MethodSummary::new(methods[1], &options, &summaries[1]),
    ];
    let median_ratio = match (&methods[0].normalised_time, &methods[1].normalised_time) {
        (Some(p), Some(a)) => Some(p.median / a.median),
        _ => None,
    };
    let summary = Summary {
        command: command_line(args),
        code_version: code_version(root),
        scenario: &world.scenario().name,
        scenario_file: args
            .scenario
            .as_ref()
            .map_or(DEFAULT_SCENARIO.to_string(), |p| p.display().to_string()),
        seed: options.seed,
        trials: options.trials,
        duration_s: options.duration_s,
        agvs,
        methods,
        se_gain_percent: gain,
        median_normalised_time_ratio: median_ratio,
    };

    staging.write("fig3.csv", &fig3.csv())?;
    staging.write("fig4.csv", &fig4.csv())?;
    staging.write(
        "summary.json",
        &(serde_json::to_string_pretty(&summary)? + "\n"),
    )?;
    staging.write("trial0-tasks.csv", &first_tasks_csv(&traces))?;
    crate::plot::fig3(&staging, &fig3)?;
    crate::plot::fig4(&staging, &fig4, options.duration_s)?;
    crate::plot::layout(&staging, &world, &radio, &traces)?;
    // Trial 0 of the proposed method (the first of the methods) as an MCAP
    // log (docs/model.md §7), from the traced run the layout comes from.
    let scene = Scene::new(&world, first_methods[0], options.seed, &traces[0])?;
    let mcap = staging.path("trial0-proposed.mcap")?;
    let file = std::io::BufWriter::new(std::fs::File::create(mcap)?);
    qosnav::mcap_log::write(&scene, file)?;
    staging.write("README.txt", &readme(&summary))?;

    staging.commit()?;
    let s = &summary;
    output::stderr_line(format_args!(
        "{} trials x {} s x {} AGVs x 2 methods simulated in {:.1} s; files in {}",
        s.trials,
        s.duration_s,
        agvs,
        simulated.as_secs_f64(),
        out_dir.display()
    ));
    output::stderr_line(format_args!(
        "mean SE: proposed {:.4}, A* {:.4} bit/s/Hz; gain {:+.2} % (95 % CI {:+.2} .. {:+.2} %)",
        s.methods[0].mean_se_bps_hz,
        s.methods[1].mean_se_bps_hz,
        s.se_gain_percent.estimate,
        s.se_gain_percent.ci95_low,
        s.se_gain_percent.ci95_high
    ));
    Ok(())
}

fn command_line(args: &ReproduceArgs) -> String {
    let mut c = String::from("cargo xtask reproduce");
    if let Some(t) = args.run.trials {
        c += &format!(" --trials {t}");
    }
    if args.run.seed != 0 {
        c += &format!(" --seed {}", args.run.seed);
    }
    if let Some(coordination) = args.coordination {
        c += &format!(" --coordination {}", coordination.name());
    }
    if let Some(d) = args.run.duration_s {
        c += &format!(" --duration-s {d}");
    }
    if let Some(s) = &args.scenario {
        c += &format!(" --scenario {}", s.display());
    }
    if let Some(o) = &args.out {
        c += &format!(" --out {}", o.display());
    }
    c
}

/// The commit the results come from, if git can tell; the crate version otherwise.
fn code_version(root: &Path) -> String {
    let git = std::process::Command::new("git")
        .args(["describe", "--always", "--dirty", "--tags"])
        .current_dir(root)
        .output();
    match git {
        Ok(o) if o.status.success() => {
            format!(
                "{} ({})",
                String::from_utf8_lossy(&o.stdout).trim(),
                env!("CARGO_PKG_VERSION")
            )
        }
        _ => env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// Trial 0's first task of every AGV, per method: where it went and how long it took.
fn first_tasks_csv(traces: &[TrialOutcome]) -> String {
    let mut s = String::from(
        "method,agv,start_x_m,start_y_m,destination,t0_s,planned_travel_s,end_s,status\n",
    );
    for (o, m) in traces.iter().zip(Method::ALL) {
        for t in o.tasks.iter().filter(|t| t.index == 0) {
            s += &format!(
                "{},{},{},{},{},{},{},{},{:?}\n",
                m.name,
                t.agv,
                t.start.x,
                t.start.y,
                t.destination,
                t.t0_s,
                t.planned_travel_s,
                t.end_s,
                t.status
            );
        }
    }
    s
}

fn readme(s: &Summary<'_>) -> String {
    format!(
        "qosnav reproduce: {trials} trials x {dur} s, seed {seed}, {cmd}\n\
         code: {code}\n\n\
         fig3.csv      normalised task time (arrival - t0)/tau_t0 against its CDF, per method (Fig. 3)\n\
         fig4.csv      running average SE per AGV against time, mean and 95 % band over trials (Fig. 4)\n\
         summary.json  per-method totals, the paired SE gain with its 95 % CI, the command and code version\n\
         fig3.svg/png, fig4.svg/png  the figures\n\
         layout.svg/png  trial 0's SE map, obstacles, BS, transport points and the first tasks driven\n\
         trial0-tasks.csv  those first tasks\n\
         trial0-proposed.mcap  trial 0 of the proposed method as an MCAP log (Foxglove: File > Open local file)\n",
        trials = s.trials,
        dur = s.duration_s,
        seed = s.seed,
        cmd = s.command,
        code = s.code_version
    )
}
