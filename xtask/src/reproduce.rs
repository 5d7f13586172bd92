//! `cargo xtask reproduce`: both methods on the same trials, then the files.

use crate::ReproduceArgs;
use crate::figures::{Band, Fig3, Fig4, Gain, GainEstimate};
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialDigest, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, PlanFailures, RunOptions};
use qosnav::scene::Scene;
use qosnav::shard::{MANIFEST_FORMAT, Manifest, Shard, fnv1a64};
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

/// What a reproduce adds up as the trials come, in trial order: per method
/// its totals and Fig. 4's band, and the paired gain. Its size does not grow
/// with the trials but for the normalised task times (docs/model.md §6,
/// "Flat memory").
pub struct Totals {
    summaries: [RunSummary; 2],
    bands: [Band; 2],
    gain: Gain,
    dt: Option<f64>,
    pub plan_failures: Vec<PlanFailures>,
}

impl Totals {
    pub fn new(methods: &[Method; 2]) -> Self {
        Self {
            summaries: Default::default(),
            bands: Default::default(),
            gain: Gain::default(),
            dt: None,
            plan_failures: methods.iter().map(|m| PlanFailures::new(m.name)).collect(),
        }
    }

    /// Adds the next trial: each method's digest and failed plans.
    pub fn add(&mut self, digests: &[TrialDigest], failures: &[PlanFailures]) {
        for ((s, b), d) in self.summaries.iter_mut().zip(&mut self.bands).zip(digests) {
            s.add_digest(d);
            b.push(&d.running_average_se);
        }
        if let [p, a] = digests {
            self.dt.get_or_insert(p.sampling_time_s);
            self.gain.push(p.mean_se(), a.mean_se());
        }
        for (total, f) in self.plan_failures.iter_mut().zip(failures) {
            total.merge(f);
        }
    }
}

/// What a reproduce is, whether it runs on one machine or is merged from
/// shards: the world, the run and the names its summary gives.
pub struct Study<'a> {
    pub args: &'a ReproduceArgs,
    pub world: World,
    pub methods: [Method; 2],
    pub options: RunOptions,
}

impl<'a> Study<'a> {
    pub fn new(args: &'a ReproduceArgs, scenario: Scenario) -> Result<Self, Error> {
        let world = World::new(scenario)?;
        let coordination = args.coordination.unwrap_or(world.coordination());
        let methods = Method::ALL.map(|m| m.with_coordination(coordination));
        let options = args.run.options(&world, methods.len(), false)?;
        Ok(Self {
            args,
            world,
            methods,
            options,
        })
    }
}

pub fn run(root: &Path, args: &ReproduceArgs) -> Result<(), Error> {
    let shard = args.shard.resolve()?;
    let scenario_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| root.join(DEFAULT_SCENARIO));
    let text = std::fs::read_to_string(&scenario_path)
        .map_err(|e| scenario::ScenarioError::io(&scenario_path, &e))?;
    let mut study = Study::new(args, Scenario::from_json_at(&text, &scenario_path)?)?;
    let out_dir = args.out.clone().unwrap_or_else(|| root.join("results"));
    if let Some(shard) = shard {
        study.options.shard = shard;
        let manifest = Manifest {
            format: MANIFEST_FORMAT,
            task: "reproduce".into(),
            args: canonical_args(args),
            code_version: qosnav::study::code_version(),
            scenario_fnv1a64: fnv1a64(text.as_bytes()),
            scenario_text: text,
            seed: study.options.seed,
            trials: study.options.trials,
            points: 1,
            methods: study.methods.iter().map(|m| m.name.to_string()).collect(),
            shard_index: shard.index,
            shard_count: shard.count,
        };
        let s = &study;
        let done = qosnav::study::run_shard(&out_dir, &manifest, |write| {
            let bar = progress::trials_bar(shard.trials_of(s.options.trials), "reproduce");
            let run = experiment::run_each(
                &s.world,
                &s.methods,
                &s.options,
                |_, o| TrialDigest::of(&o),
                || bar.inc(1),
                |trial, digests, failures| write(0, trial, &digests, &failures),
            );
            bar.finish_and_clear();
            warn(&run?);
            Ok(())
        })?;
        output::stderr_line(done);
        return Ok(());
    }
    // Every file is staged before the trials run, so a folder that cannot be
    // written fails at once, and none is replaced unless all are written.
    let staging = Staging::new(&out_dir, &OUTPUTS)?;
    let started = Instant::now();
    let bar = progress::trials_bar(study.options.trials, "reproduce");
    let mut totals = Totals::new(&study.methods);
    // Each trial is reduced to its digest on the worker and added up here in
    // trial order, so memory stays flat in the number of trials.
    let run = experiment::run_each(
        &study.world,
        &study.methods,
        &study.options,
        |_, o| TrialDigest::of(&o),
        || bar.inc(1),
        |_, digests, failures| {
            totals.add(&digests, &failures);
            Ok(())
        },
    );
    bar.finish_and_clear();
    warn(&run?);
    let simulated = started.elapsed();
    finish(
        root,
        &study,
        totals,
        staging,
        &qosnav::study::code_version(),
        simulated,
    )
}

pub fn warn(failures: &[PlanFailures]) {
    for warning in failures.iter().filter_map(PlanFailures::warning) {
        output::stderr_line(format_args!("xtask: warning: {warning}"));
    }
}

/// The outputs of a reproduce from its totals: what the one-machine run and
/// a merge of its shards both end with, so their files are the same.
pub fn finish(
    root: &Path,
    study: &Study<'_>,
    totals: Totals,
    staging: Staging,
    code_version: &str,
    simulated: std::time::Duration,
) -> Result<(), Error> {
    let (world, options, args) = (&study.world, &study.options, study.args);
    let methods = study.methods;
    let [proposed, astar] = &totals.summaries;
    let fig3 = Fig3::new(&proposed.normalised_times, &astar.normalised_times);
    let fig4 = Fig4::new(totals.dt.unwrap_or(1.0), &totals.bands[0], &totals.bands[1]);
    let gain = totals.gain.estimate();

    // The layout picture shows trial 0's radio map and the first tasks of
    // both methods, driven from the trace.
    let radio = world.radio_map(options.seed, 0, true)?;
    let first = RunOptions {
        trials: 1,
        record_trace: true,
        shard: Shard::WHOLE,
        ..options.clone()
    };
    let traces: Vec<TrialOutcome> = experiment::run(world, &methods, &first, |_, o| o, || ())?
        .per_trial
        .into_iter()
        .flatten()
        .collect();

    let agvs = options.agvs;
    let summaries = [
        MethodSummary::new(methods[0], options, proposed),
        MethodSummary::new(methods[1], options, astar),
    ];
    let median_ratio = match (&summaries[0].normalised_time, &summaries[1].normalised_time) {
        (Some(p), Some(a)) => Some(p.median / a.median),
        _ => None,
    };
    let summary = Summary {
        command: command_line(args),
        code_version: code_version.to_string(),
        scenario: &world.scenario().name,
        scenario_file: args
            .scenario
            .as_ref()
            .map_or(DEFAULT_SCENARIO.to_string(), |p| p.display().to_string()),
        seed: options.seed,
        trials: options.trials,
        duration_s: options.duration_s,
        agvs,
        methods: summaries,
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
    crate::plot::layout(&staging, world, &radio, &traces)?;
    // Trial 0 of the proposed method (the first of the methods) as an MCAP
    // log (docs/model.md §7), from the traced run the layout comes from.
    let scene = Scene::new(world, methods[0], options.seed, &traces[0])?;
    let mcap = staging.path("trial0-proposed.mcap")?;
    let file = std::io::BufWriter::new(std::fs::File::create(mcap)?);
    qosnav::mcap_log::write(&scene, file)?;
    staging.write("README.txt", &readme(&summary))?;

    staging.commit()?;
    let s = &summary;
    let out_dir = args.out.clone().unwrap_or_else(|| root.join("results"));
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

/// The flags of the run as the one-machine command takes them, without
/// `--out` and the shard flags: what a shard's manifest records and a merge
/// parses again.
pub fn canonical_args(args: &ReproduceArgs) -> Vec<String> {
    let mut c = Vec::new();
    let mut flag = |name: &str, value: String| {
        c.push(name.to_string());
        c.push(value);
    };
    if let Some(t) = args.run.trials {
        flag("--trials", t.to_string());
    }
    if args.run.seed != 0 {
        flag("--seed", args.run.seed.to_string());
    }
    if let Some(coordination) = args.coordination {
        flag("--coordination", coordination.name().to_string());
    }
    if let Some(d) = args.run.duration_s {
        flag("--duration-s", d.to_string());
    }
    if let Some(s) = &args.scenario {
        flag("--scenario", s.display().to_string());
    }
    c
}

fn command_line(args: &ReproduceArgs) -> String {
    let mut c = String::from("cargo xtask reproduce");
    for a in canonical_args(args) {
        c += " ";
        c += &a;
    }
    if let Some(o) = &args.out {
        c += &format!(" --out {}", o.display());
    }
    c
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
