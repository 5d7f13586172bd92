//! `qosnav simulate` (docs/model.md §7): its flags, its run on one machine or
//! as one shard of a study (§6, "Shards"), and its JSON summary.
//!
//! The summary is made from the trials' digests, added in trial order as the
//! trials finish (§6, "Flat memory"): a one-machine run adds them as its
//! trials come, a merge as it reads them back from the shards' records, and
//! both write the same bytes because they run this one code on the same
//! numbers in the same order.

use crate::experiment::{self, MethodSummary, PlanFailures, RunArgs, RunOptions};
use crate::output::{Inputs, Outputs};
use crate::scene::{AgvSample, Scene};
use crate::shard::{MANIFEST_FORMAT, Manifest, Shard, ShardArgs, ShardError, fnv1a64};
use crate::study::{self, ShardDone, Study};
use crate::{Coordination, Error, Method, Scenario, World, cli, mcap_log, progress};
use fleet_sim::{RunSummary, TrialDigest, TrialOutcome};
use serde::Serialize;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The task name a simulate shard's manifest carries.
pub const TASK: &str = "simulate";

#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct Args {
    /// The scenario file (JSON).
    #[arg(long)]
    pub scenario: PathBuf,
    /// The method (proposed is DP + DWA, astar A* + DWA).
    #[arg(long, value_enum)]
    pub method: Method,
    /// How the fleet is coordinated (none is the paper's); the scenario's
    /// `fleet.coordination` by default.
    #[arg(long, value_enum)]
    pub coordination: Option<Coordination>,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub shard: ShardArgs,
    /// Write the JSON summary here; with `--shard`, the folder that receives
    /// the shard's records and manifest (`qosnav merge` or `cargo xtask
    /// merge` then writes the summary).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write one CSV row per AGV per sampling time here.
    #[arg(long, value_parser = crate::cli::file_path)]
    pub trace: Option<PathBuf>,
    /// Write an MCAP log of one trial here, for Foxglove, Lichtblick or Rerun.
    #[arg(long, value_parser = crate::cli::file_path)]
    pub mcap: Option<PathBuf>,
    /// The trial the MCAP log shows (0 by default).
    #[arg(long, requires = "mcap")]
    pub mcap_trial: Option<u64>,
}

impl Args {
    /// The flags that choose the run, as the one-machine command takes them
    /// (without `--out`, the outputs and the shard flags): what a shard's
    /// manifest stores and a merge parses again.
    pub fn canonical_args(&self) -> Vec<String> {
        let mut c = vec![
            "--scenario".to_string(),
            self.scenario.display().to_string(),
            "--method".to_string(),
            self.method.name.to_string(),
        ];
        if let Some(co) = self.coordination {
            c.extend(["--coordination".to_string(), co.name().to_string()]);
        }
        c.extend(self.run.canonical_args());
        c
    }

    /// The method with its coordination, in `world`.
    fn method_in(&self, world: &World) -> Method {
        self.method
            .with_coordination(self.coordination.unwrap_or(world.coordination()))
    }
}

#[derive(Serialize)]
struct SimulateJson<'a> {
    scenario: &'a str,
    seed: u64,
    summary: &'a MethodSummary,
    per_trial: &'a [TrialJson],
    /// Every finished task's (arrival - t0)/τ_t0, trial by trial.
    normalised_times: &'a [f64],
}

/// Makes [`TrialJson`], a trial's row, from the `per_trial` reports of
/// [`fleet_sim::with_trial_metrics!`], in list order after the trial number
/// and its mean SE.
macro_rules! trial_json {
    ($($section:ident {
        $($(#[$doc:meta])* $name:ident: $ty:ty = $combine:ident $take:tt => {
            $(total: $total:ident,)? $(per_agv_hour: $rate:ident,)? $(per_trial: $row:ident,)?
        };)*
    })*) => {
        #[derive(Clone, Debug, PartialEq, Serialize)]
        struct TrialJson {
            trial: u64,
            mean_se_bps_hz: f64,
            $($($($row: $ty,)?)*)*
        }

        impl TrialJson {
            /// The row of one trial: every number is the digest's, which are
            /// the outcome's bit for bit (`TrialDigest::mean_se`, the
            /// distance summed in AGV order).
            fn of(d: &TrialDigest) -> Self {
                Self {
                    trial: d.trial,
                    mean_se_bps_hz: d.mean_se(),
                    $($($($row: d.metrics.$name,)?)*)*
                }
            }
        }
    };
}

fleet_sim::with_trial_metrics!(trial_json);

/// The JSON summary of a run, added up one trial at a time in trial order.
/// It keeps a row of numbers per trial (the JSON lists every trial) and
/// the finished tasks' normalised times, nothing that grows with AGVs x
/// duration.
#[derive(Debug, Default)]
pub struct Report {
    totals: RunSummary,
    per_trial: Vec<TrialJson>,
}

impl Report {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the next trial.
    pub fn add(&mut self, d: &TrialDigest) {
        self.totals.add_digest(d);
        self.per_trial.push(TrialJson::of(d));
    }

    /// The summary of `method` over the trials added.
    pub fn summary(&self, method: Method, options: &RunOptions) -> MethodSummary {
        MethodSummary::new(method, options, &self.totals)
    }

    /// The JSON file: the scenario's name, the seed, `summary`, a row per
    /// trial and the normalised times, pretty-printed, with a final newline.
    pub fn write_json(
        &self,
        w: &mut dyn Write,
        scenario: &str,
        seed: u64,
        summary: &MethodSummary,
    ) -> io::Result<()> {
        let json = SimulateJson {
            scenario,
            seed,
            summary,
            per_trial: &self.per_trial,
            normalised_times: &self.totals.normalised_times,
        };
        let text = serde_json::to_string_pretty(&json).map_err(io::Error::other)?;
        writeln!(w, "{text}")
    }
}

/// What a `qosnav simulate` did, for the binary to report.
#[derive(Debug)]
pub enum Done {
    /// The whole run: its summary, and whether it wrote any file (without
    /// one the binary prints the summary).
    Whole {
        summary: Box<MethodSummary>,
        wrote: bool,
    },
    /// One shard of a study, run or skipped.
    Shard(ShardDone),
}

/// [`run`]'s result: what it did, and the plans that failed in it (for
/// warnings; a run in which all failed is an error instead).
#[derive(Debug)]
pub struct Simulated {
    pub done: Done,
    pub plan_failures: Vec<PlanFailures>,
}

/// Runs `qosnav simulate`: the whole run into its files, or with `--shard`
/// one shard's records and manifest into the `--out` folder.
///
/// # Errors
/// A bad flag (naming it), the scenario's or the world's error, an output
/// that cannot be written, or the run's error; nothing is written then.
pub fn run(args: &Args) -> Result<Simulated, Error> {
    match args.shard.resolve()? {
        Some(shard) => run_shard(args, shard),
        None => run_whole(args),
    }
}

fn run_whole(args: &Args) -> Result<Simulated, Error> {
    let world = World::new(Scenario::load(&args.scenario)?)?;
    let method = args.method_in(&world);
    let options = args.run.options(&world, 1, args.trace.is_some())?;
    let mcap_trial = args.mcap_trial.unwrap_or(0);
    if args.mcap.is_some() && mcap_trial >= options.trials {
        return Err(Error::Usage(format!(
            "--mcap-trial: trial {mcap_trial} is beyond the run's {} trials (0 to {})",
            options.trials,
            options.trials - 1
        )));
    }
    // Without --shard, --out is the summary's file; spelt as a folder it is
    // refused by the flag's name (with --shard it is the shard's folder).
    if let Some(out) = args
        .out
        .as_deref()
        .filter(|p| crate::output::names_folder(p))
    {
        return Err(Error::Usage(format!(
            "--out: `{}` {}; a folder takes the shard's files with --shard",
            out.display(),
            crate::output::FOLDER_NOT_FILE
        )));
    }
    // No output may replace the scenario it runs (docs/model.md §7, Outputs).
    let inputs = Inputs::of_scenario(&args.scenario);
    for (flag, path) in [
        ("--out", &args.out),
        ("--trace", &args.trace),
        ("--mcap", &args.mcap),
    ] {
        if let Some(path) = path {
            inputs.check(flag, path)?;
        }
    }
    // Every file is staged before the trials run: an unwritable one fails
    // in milliseconds, and no target changes unless all are written.
    let mut outputs = Outputs::new();
    let out = args.out.as_deref().map(|p| outputs.stage(p)).transpose()?;
    let trace = args
        .trace
        .as_deref()
        .map(|p| outputs.stage(p))
        .transpose()?;
    let mcap = args.mcap.as_deref().map(|p| outputs.stage(p)).transpose()?;
    // The trace is written into its staged file as the trials are added, so
    // a traced trial is held only while it is in flight; the one the MCAP
    // log shows is kept whole when the run traces it anyway.
    let mut trace_w = match &trace {
        Some(t) => {
            let mut w = t.create()?;
            let qos = if world.scenario().qos.is_some() {
                TRACE_QOS
            } else {
                ""
            };
            writeln!(w, "{TRACE_HEADER}{qos}").map_err(|e| t.error(e))?;
            Some((t, w))
        }
        None => None,
    };
    let keep_whole = mcap.is_some() && options.record_trace;
    let mut kept: Option<TrialOutcome> = None;
    let mut report = Report::new();
    let bar = progress::trials_bar(options.trials, method.name);
    let run = experiment::run_each(
        &world,
        &[method],
        &options,
        |_, o| {
            let digest = TrialDigest::of(&o);
            (digest, options.record_trace.then_some(o))
        },
        || bar.inc(1),
        |trial, per_method, _| {
            for (digest, outcome) in per_method {
                report.add(&digest);
                if let (Some((t, w)), Some(o)) = (&mut trace_w, &outcome) {
                    write_trace(w, &world, o).map_err(|e| t.error(e))?;
                }
                if keep_whole && trial == mcap_trial {
                    kept = outcome;
                }
            }
            Ok(())
        },
    );
    bar.finish_and_clear();
    let plan_failures = run?;
    if let Some((t, mut w)) = trace_w {
        w.flush().map_err(|e| t.error(e))?;
    }
    let summary = report.summary(method, &options);
    if let Some(out) = &out {
        out.write(|w| report.write_json(w, &world.scenario().name, options.seed, &summary))?;
    }
    if let Some(mcap) = &mcap {
        // The trial of the run itself when it was traced; otherwise run
        // again alone, with a trace, which gives the same trial bit for bit
        // (docs/model.md §6) and leaves the run's other outputs untouched.
        let scene = match &kept {
            Some(o) => Scene::new(&world, method, options.seed, o)?,
            None => Scene::of_trial(&world, method, &options, mcap_trial)?,
        };
        mcap.write_seekable(|w| mcap_log::write(&scene, w).map_err(io::Error::other))?;
    }
    outputs.commit()?;
    Ok(Simulated {
        done: Done::Whole {
            summary: Box::new(summary),
            wrote: out.is_some() || trace.is_some() || mcap.is_some(),
        },
        plan_failures,
    })
}

const TRACE_HEADER: &str = "trial,t_s,agv,x_m,y_m,theta_rad,v_mps,omega_radps,se_bps_hz,task";
/// The columns a scenario with `qos` adds (docs/model.md §5, "QoS").
const TRACE_QOS: &str = ",serving_bs,rate_mbps,outage";

/// One row of the trace, in the map frame (docs/model.md §2): what a line
/// of `--trace` holds, and the Python package's columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceLine {
    pub trial: u64,
    pub t_s: f64,
    pub agv: usize,
    /// Pose, control, SE and task, as the replay page shows them.
    pub sample: AgvSample,
    /// `serving_bs`, `rate_mbps` and `outage` with a `qos` section.
    pub qos: Option<(u32, f64, bool)>,
}

/// The rows of a traced trial, in trace order.
pub fn trace_lines<'a>(
    world: &'a World,
    o: &'a TrialOutcome,
) -> impl Iterator<Item = TraceLine> + 'a {
    o.trace.iter().enumerate().map(move |(k, r)| TraceLine {
        trial: o.trial,
        t_s: r.t_s,
        agv: r.agv,
        sample: AgvSample::of(world, r),
        qos: o
            .trace_qos
            .get(k)
            .map(|q| (q.serving_bs, q.rate_mbps, q.outage)),
    })
}

/// A traced trial's rows of the trace CSV.
fn write_trace(w: &mut impl Write, world: &World, o: &TrialOutcome) -> io::Result<()> {
    for r in trace_lines(world, o) {
        let a = &r.sample;
        write!(
            w,
            "{},{},{},{},{},{},{},{},{},{}",
            r.trial,
            r.t_s,
            r.agv,
            a.x_m,
            a.y_m,
            a.theta_rad,
            a.v_mps,
            a.omega_radps,
            a.se_bps_hz,
            a.task
        )?;
        if let Some((serving, rate, outage)) = r.qos {
            write!(w, ",{serving},{rate},{}", u8::from(outage))?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// What `qosnav simulate --out F --trace T` writes, held in memory: F's
/// text, byte for byte, and T's rows when asked for.
#[derive(Debug)]
pub struct InMemory {
    pub json: String,
    pub trace: Option<Vec<TraceLine>>,
    pub plan_failures: Vec<PlanFailures>,
}

/// `qosnav simulate` of `method` with `options` into memory
/// ([`InMemory`]): the same trials, added in the same order, as the
/// command's run; `options.record_trace` asks for the trace. `on_trial` is
/// called as each trial ends; once `stop` is raised the run ends with
/// [`Error::Interrupted`] (see [`experiment::run_each_until`]).
///
/// # Errors
/// As the command's run, and [`Error::Interrupted`].
pub fn run_in_memory(
    world: &World,
    method: Method,
    options: &RunOptions,
    stop: &AtomicBool,
    on_trial: impl Fn() + Sync + Send,
) -> Result<InMemory, Error> {
    let mut report = Report::new();
    let mut trace = options.record_trace.then(Vec::new);
    let plan_failures = experiment::run_each_until(
        world,
        &[method],
        options,
        stop,
        |_, o| {
            let digest = TrialDigest::of(&o);
            (digest, options.record_trace.then_some(o))
        },
        on_trial,
        |_, per_method, _| {
            for (digest, outcome) in per_method {
                report.add(&digest);
                if let (Some(rows), Some(o)) = (&mut trace, &outcome) {
                    rows.extend(trace_lines(world, o));
                }
            }
            Ok(())
        },
    )?;
    let summary = report.summary(method, options);
    let mut json = Vec::new();
    report
        .write_json(&mut json, &world.scenario().name, options.seed, &summary)
        .map_err(|e| Error::Usage(e.to_string()))?;
    let json = String::from_utf8(json).map_err(|e| Error::Usage(e.to_string()))?;
    Ok(InMemory {
        json,
        trace,
        plan_failures,
    })
}

/// One shard of a study (docs/model.md §6, "Shards"): the trials k with
/// k mod N = I, as digests into `--out`'s `shard-I-of-N.records` beside its
/// manifest. The trace and the MCAP log are refused: a merge could not make
/// them from digests, and one trial's log is had from one machine
/// (`--mcap-trial`, `qosnav replay`).
fn run_shard(args: &Args, shard: Shard) -> Result<Simulated, Error> {
    for (flag, given) in [
        ("--trace", args.trace.is_some()),
        ("--mcap", args.mcap.is_some()),
    ] {
        if given {
            return Err(Error::Usage(format!(
                "{flag}: not with --shard: a merge writes the JSON summary only; run the trials you want traced on one machine"
            )));
        }
    }
    let dir = args.out.as_deref().ok_or_else(|| {
        ShardError::Flag("give --out, the folder for the shard's records and manifest".into())
    })?;
    // The manifest keeps the scenario's text, so that the merge needs no file.
    let text = scenario::read_text(&args.scenario)?;
    let world = World::new(Scenario::from_json_at(&text, &args.scenario)?)?;
    let method = args.method_in(&world);
    let options = RunOptions {
        shard,
        ..args.run.options(&world, 1, false)?
    };
    let manifest = Manifest {
        format: MANIFEST_FORMAT,
        task: TASK.into(),
        args: args.canonical_args(),
        code_version: study::code_version(),
        scenario_fnv1a64: fnv1a64(text.as_bytes()),
        scenario_text: text,
        seed: options.seed,
        trials: options.trials,
        points: 1,
        methods: vec![method.name.to_string()],
        shard_index: shard.index,
        shard_count: shard.count,
    };
    let mut plan_failures = Vec::new();
    let done = study::run_shard(dir, &manifest, |write| {
        let bar = progress::trials_bar(shard.trials_of(options.trials), method.name);
        let run = experiment::run_each(
            &world,
            &[method],
            &options,
            |_, o| TrialDigest::of(&o),
            || bar.inc(1),
            |trial, digests, failures| write(0, trial, &digests, &failures),
        );
        bar.finish_and_clear();
        plan_failures = run?;
        Ok(())
    })?;
    Ok(Simulated {
        done: Done::Shard(done),
        plan_failures,
    })
}

/// Merges the shards of a `qosnav simulate --shard` study into `out`: the
/// JSON summary the one-machine command with `--out out` writes, byte for
/// byte (docs/model.md §6, "Shards"). Returns the run's failed plans.
///
/// # Errors
/// Shards of another task, a manifest whose flags disagree with its run, a
/// record out of place (naming its file), an output that cannot be written;
/// nothing is written then.
pub fn merge(study: Study, out: &Path) -> Result<Vec<PlanFailures>, Error> {
    let m = study.manifest.clone();
    if m.task != TASK {
        return Err(ShardError::Merge(format!(
            "these are shards of `{}`, which `cargo xtask merge` merges",
            m.task
        ))
        .into());
    }
    let args: Args = cli::parse_again(TASK, &m.args)?;
    let world = World::new(Scenario::from_json_at(&m.scenario_text, &args.scenario)?)?;
    let method = args.method_in(&world);
    let options = args.run.options(&world, 1, false)?;
    if (options.trials, options.seed, m.points) != (m.trials, m.seed, 1)
        || m.methods != [method.name]
    {
        return Err(ShardError::Merge(
            "the manifest's trials, seed or method disagree with its flags".into(),
        )
        .into());
    }
    // The shards' own files must survive their merge (docs/model.md §6).
    study.inputs().check("--out", out)?;
    let mut outputs = Outputs::new();
    let staged = outputs.stage(out)?;
    let mut report = Report::new();
    let mut failures = PlanFailures::new(method.name);
    study.replay(|r| {
        let ([d], [f]) = (&r.digests[..], &r.failures[..]) else {
            return Err(ShardError::Merge(format!(
                "trial {}: a record of {} methods where 1 belongs",
                r.trial,
                r.digests.len()
            )));
        };
        report.add(d);
        failures.merge(f);
        Ok(())
    })?;
    let plan_failures = vec![failures];
    experiment::refuse_all_failed(&plan_failures)?;
    let summary = report.summary(method, &options);
    staged.write(|w| report.write_json(w, &world.scenario().name, options.seed, &summary))?;
    outputs.commit()?;
    Ok(plan_failures)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;

    #[test]
    fn the_stored_flags_parse_again_to_the_same_run() {
        let given = [
            "--scenario",
            "a dir/s.json",
            "--method",
            "astar",
            "--coordination",
            "reservations",
            "--seed",
            "7",
            "--duration-s",
            "0.30000000000000004",
            "--trials",
            "9",
            "--shard",
            "1/3",
            "--out",
            "shards",
        ];
        let args: Args = cli::parse_again(TASK, &given.map(String::from)).unwrap();
        let again: Args = cli::parse_again(TASK, &args.canonical_args()).unwrap();
        // Everything but where the outputs go and which shard ran.
        let run = Args {
            shard: ShardArgs::default(),
            out: None,
            ..args
        };
        assert_eq!(again, run);
        assert_eq!(again.run.duration_s, Some(0.1 + 0.2));
        let bare: Args = cli::parse_again(
            TASK,
            &["--scenario", "s", "--method", "proposed"].map(String::from),
        )
        .unwrap();
        assert_eq!(
            bare.canonical_args(),
            ["--scenario", "s", "--method", "proposed"]
        );
    }
}
