//! `cargo xtask reproduce`: every method of [`Method::ALL`] on the same
//! trials, then the files; its figures are drawn in [`figure`].

mod figure;

use crate::figures::{Band, Difference, Fig3, Fig4, Gain, GainEstimate, Paired};
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialDigest, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, PlanFailures, RunOptions};
use qosnav::output::Inputs;
use qosnav::scene::Scene;
use qosnav::shard::{MANIFEST_FORMAT, Manifest, Shard, fnv1a64};
use qosnav::{Method, Scenario, World, output, progress};
use serde::Serialize;
use std::path::{Path, PathBuf};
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

#[derive(clap::Args, Debug, Clone)]
pub struct ReproduceArgs {
    /// The scenario file [default: scenarios/paper.json of the workspace].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// How the fleet is coordinated, for every method (none is the
    /// paper's); the scenario's `fleet.coordination` by default.
    #[arg(long, value_enum)]
    pub coordination: Option<qosnav::Coordination>,
    #[command(flatten)]
    pub run: experiment::RunArgs,
    #[command(flatten)]
    pub shard: qosnav::shard::ShardArgs,
    /// Output directory [default: results/ of the workspace]; with
    /// `--shard`, where the shard's records and manifest go.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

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
    /// Every method, in [`Method::ALL`]'s order.
    methods: Vec<MethodSummary>,
    /// Mean SE of the first method over the benchmark's
    /// ([`Method::pair_in`]), from the paired per-trial differences.
    se_gain_percent: GainEstimate,
    /// Median normalised task time of the first method over the benchmark's.
    median_normalised_time_ratio: Option<f64>,
    /// With a `qos` section, the paired differences of the fleet's QoS
    /// figures per trial, the first method's less the benchmark's.
    #[serde(skip_serializing_if = "Option::is_none")]
    qos_difference: Option<QosDifference>,
}

/// The paired per-trial differences of the fleet's outage fraction and 5th
/// percentile rate (docs/model.md §5, "QoS").
#[derive(Serialize)]
struct QosDifference {
    outage_fraction: Difference,
    rate_p5_mbps: Difference,
    how: &'static str,
}

/// What a reproduce adds up as the trials come, in trial order: per method
/// its totals and Fig. 4's band, and the paired gain. Its size does not grow
/// with the trials but for the normalised task times (docs/model.md §6,
/// "Flat memory").
pub struct Totals {
    summaries: Vec<RunSummary>,
    bands: Vec<Band>,
    /// The compared pair: indices of the method and of the benchmark.
    pair: (usize, usize),
    gain: Gain,
    /// The pair's per-trial outage fractions and 5th-percentile rates, with
    /// a `qos` section.
    outage: Paired,
    p5: Paired,
    dt: Option<f64>,
    pub plan_failures: Vec<PlanFailures>,
}

impl Totals {
    pub fn new(study: &Study<'_>) -> Self {
        let methods = &study.methods;
        Self {
            summaries: methods.iter().map(|_| RunSummary::new()).collect(),
            bands: methods.iter().map(|_| Band::default()).collect(),
            pair: study.pair,
            gain: Gain::default(),
            outage: Paired::default(),
            p5: Paired::default(),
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
        let (m, b) = self.pair;
        if let (Some(m), Some(b)) = (digests.get(m), digests.get(b)) {
            self.dt.get_or_insert(m.sampling_time_s);
            self.gain.push(m.mean_se(), b.mean_se());
            if let (Some(qm), Some(qb)) = (&m.qos, &b.qos) {
                let (fm, fb) = (qm.fleet(), qb.fleet());
                let share = |t: &qos::ClassTally| {
                    t.runs.outage_samples as f64 / t.runs.samples.max(1) as f64
                };
                self.outage.push(share(&fm), share(&fb));
                if let (Some(pm), Some(pb)) = (fm.p5_mbps(), fb.p5_mbps()) {
                    self.p5.push(pm, pb);
                }
            }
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
    pub methods: Vec<Method>,
    /// The compared pair of [`Method::pair_in`].
    pub pair: (usize, usize),
    pub options: RunOptions,
}

impl<'a> Study<'a> {
    pub fn new(args: &'a ReproduceArgs, scenario: Scenario) -> Result<Self, Error> {
        let world = World::new(scenario)?;
        let coordination = args.coordination.unwrap_or(world.coordination());
        let methods: Vec<Method> = Method::ALL
            .iter()
            .map(|m| m.with_coordination(coordination))
            .collect();
        let pair = Method::pair_in(&methods).ok_or("no method to compare with the benchmark")?;
        let options = args.run.options(&world, methods.len(), false)?;
        Ok(Self {
            args,
            world,
            methods,
            pair,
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
    let text = scenario::read_text(&scenario_path)?;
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
    let staging =
        Staging::new(&out_dir, &OUTPUTS)?.refuse_inputs(&Inputs::of_scenario(&scenario_path))?;
    let started = Instant::now();
    let bar = progress::trials_bar(study.options.trials, "reproduce");
    let mut totals = Totals::new(&study);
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
    let methods = &study.methods;
    let fig3 = Fig3::new(
        methods
            .iter()
            .zip(&totals.summaries)
            .map(|(&m, s)| (m, &s.normalised_times[..])),
    );
    let fig4 = Fig4::new(
        totals.dt.unwrap_or(1.0),
        methods.iter().copied().zip(&totals.bands),
    );
    let gain = totals.gain.estimate();

    // The layout picture shows trial 0's radio map and the first tasks of
    // every method, driven from the trace.
    let radio = world.radio_map(options.seed, 0, true)?;
    let first = RunOptions {
        trials: 1,
        record_trace: true,
        shard: Shard::WHOLE,
        ..options.clone()
    };
    let traces: Vec<TrialOutcome> = experiment::run(world, methods, &first, |_, o| o, || ())?
        .per_trial
        .into_iter()
        .flatten()
        .collect();

    let agvs = options.agvs;
    let summaries: Vec<MethodSummary> = methods
        .iter()
        .zip(&totals.summaries)
        .map(|(&m, s)| MethodSummary::new(m, options, s))
        .collect();
    let (m, b) = study.pair;
    let median_ratio = match (&summaries[m].normalised_time, &summaries[b].normalised_time) {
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
        qos_difference: options.qos.as_ref().map(|_| QosDifference {
            outage_fraction: totals.outage.estimate(),
            rate_p5_mbps: totals.p5.estimate(),
            how: "per trial, the fleet's figure of the method less the benchmark's; mean(d) +- 1.96 sd(d)/sqrt(n)",
        }),
    };

    staging.write("fig3.csv", &fig3.csv())?;
    staging.write("fig4.csv", &fig4.csv())?;
    staging.write(
        "summary.json",
        &(serde_json::to_string_pretty(&summary)? + "\n"),
    )?;
    staging.write("trial0-tasks.csv", &first_tasks_csv(methods, &traces))?;
    figure::fig3(&staging, &fig3)?;
    figure::fig4(&staging, &fig4, options.duration_s)?;
    figure::layout(&staging, world, &radio, methods, &traces)?;
    // Trial 0 of the compared method (the proposal) as an MCAP log
    // (docs/model.md §7), from the traced run the layout comes from.
    let scene = Scene::new(world, methods[m], options.seed, &traces[m])?;
    let mcap = staging.path("trial0-proposed.mcap")?;
    let file = std::io::BufWriter::new(std::fs::File::create(mcap)?);
    qosnav::mcap_log::write(&scene, file)?;
    staging.write("README.txt", &readme(&summary))?;

    staging.commit()?;
    let s = &summary;
    let out_dir = args.out.clone().unwrap_or_else(|| root.join("results"));
    output::stderr_line(format_args!(
        "{} trials x {} s x {} AGVs x {} methods simulated in {:.1} s; files in {}",
        s.trials,
        s.duration_s,
        agvs,
        methods.len(),
        simulated.as_secs_f64(),
        out_dir.display()
    ));
    let means: Vec<String> = s
        .methods
        .iter()
        .map(|m| format!("{} {:.4}", m.method, m.mean_se_bps_hz))
        .collect();
    output::stderr_line(format_args!(
        "mean SE: {} bit/s/Hz; gain of {} over {} {:+.2} % (95 % CI {:+.2} .. {:+.2} %)",
        means.join(", "),
        methods[m].name,
        methods[b].name,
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

/// Trial 0's first task of every AGV, per method: where it went and how long
/// it took; `traces[k]` is `methods[k]`'s.
fn first_tasks_csv(methods: &[Method], traces: &[TrialOutcome]) -> String {
    let mut s = String::from(
        "method,agv,start_x_m,start_y_m,destination,t0_s,planned_travel_s,end_s,status\n",
    );
    for (o, m) in traces.iter().zip(methods) {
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
