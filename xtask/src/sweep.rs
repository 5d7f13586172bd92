//! `cargo xtask sweep`: beyond the paper, any scenario field over a grid of
//! values (docs/model.md §6, "Sweeps"). `--set path=v1,v2` names a field of
//! the scenario file by its dotted path; repeated, the values make a full
//! grid. Every point runs every method of [`Method::ALL`] on the same paired
//! trials, but the benchmark ([`Method::BENCHMARK`]) runs once for all the
//! points whose scenarios differ only in fields it does not read
//! ([`Method::same_trials`]), so the slot-slack sweep (`--slacks`) still runs
//! A* once. Its figure is drawn in [`figure`].

mod figure;
mod table;

use crate::figures::Gain;
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialDigest};
use qosnav::experiment::{
    self, MethodSummary, PlanFailures, RunArgs, RunOptions, refuse_all_failed,
};
use qosnav::output::Inputs;
use qosnav::shard::{MANIFEST_FORMAT, Manifest, ShardArgs, ShardError, fnv1a64};
use qosnav::study::{self, Study};
use qosnav::{Method, Scenario, World, output, progress};
use std::path::{Path, PathBuf};
use table::{Row, Sweep};

type Error = Box<dyn std::error::Error>;

pub const OUTPUTS: [&str; 3] = ["sweep.csv", "sweep.svg", "sweep.png"];

/// Trials of a sweep unless `--trials` says otherwise: a sweep runs the
/// compared methods once per point, so it takes fewer trials than the paper's
/// 1000 to stay within minutes; the paired comparison keeps the intervals
/// narrow.
pub const DEFAULT_TRIALS: u64 = 200;

/// The slacks of a sweep given neither `--set` nor `--slacks`.
pub const DEFAULT_SLACKS: &str = "1.0,1.1,1.2,1.3,1.5,1.8,2.2";

#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// The scenario file [default: scenarios/paper.json of the workspace].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// A scenario field and its values, `PATH=V1,V2,...`: a dotted path into
    /// the scenario file (`planning.slot_slack`, `agvs.count`,
    /// `base_station.x_m`, `transport_points.0.x_m`), values as JSON. Repeat
    /// for a full grid.
    #[arg(
        long = "set",
        value_name = "PATH=V1,V2,...",
        allow_hyphen_values = true
    )]
    pub set: Vec<String>,
    /// Shorthand for `--set planning.slot_slack=...` (N = ceil(slack · P));
    /// the default sweep, 1.0,1.1,1.2,1.3,1.5,1.8,2.2, when no `--set` is given.
    // A list may start with a minus (`-1,2`): it reaches the slack check,
    // which names the flag, instead of clap taking it for a flag.
    #[arg(long, allow_hyphen_values = true)]
    pub slacks: Option<String>,
    /// How the fleet is coordinated, for every method (none is the
    /// paper's); the scenario's `fleet.coordination` by default.
    #[arg(long, value_enum)]
    pub coordination: Option<qosnav::Coordination>,
    /// Trials per point [default: 200].
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub shard: ShardArgs,
    /// Output directory [default: results/sweep of the workspace]; with
    /// `--shard`, where the shard's records and manifest go.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The most points of a sweep's grid (docs/model.md §6, "Sweeps"): every
/// point is built and checked, and holds its world, before the first trial
/// runs, and one whose edit changes the floor or the radio builds its own
/// grid or fields; the paper's slack sweep has 7 points.
pub const MAX_POINTS: u64 = 1000;

/// One field of the grid: its path, the flag that set it (for messages) and
/// its values as written and as JSON.
struct Axis {
    path: String,
    flag: String,
    values: Vec<(String, serde_json::Value)>,
}

fn axis(flag: &str, path: &str, list: &str) -> Result<Axis, Error> {
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(format!("{flag}: `{path}` is not a dotted path into the scenario").into());
    }
    let mut values = Vec::new();
    for v in split_values(flag, list)?.into_iter().map(str::trim) {
        if v.is_empty() {
            return Err(format!("{flag}: an empty value in `{list}`").into());
        }
        // A value that is not JSON is a string (`--set fleet.coordination=reservations`).
        let json = serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.into()));
        values.push((v.to_string(), json));
    }
    Ok(Axis {
        path: path.to_string(),
        flag: flag.to_string(),
        values,
    })
}

/// The values of a list, split at the commas outside JSON strings, arrays
/// and objects: `"a,b"` and `[1,2]` are one value each (docs/model.md §6,
/// "Sweeps").
fn split_values<'a>(flag: &str, list: &'a str) -> Result<Vec<&'a str>, Error> {
    let unbalanced = || format!("{flag}: `{list}` has an unclosed string, array or object");
    let (mut depth, mut in_string, mut escaped) = (0usize, false, false);
    let (mut values, mut start) = (Vec::new(), 0);
    for (k, c) in list.char_indices() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '[' | '{' => depth += 1,
            ']' | '}' => depth = depth.checked_sub(1).ok_or_else(unbalanced)?,
            ',' if depth == 0 => {
                values.push(&list[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    if in_string || depth > 0 {
        return Err(unbalanced().into());
    }
    values.push(&list[start..]);
    Ok(values)
}

fn axes(args: &SweepArgs) -> Result<Vec<Axis>, Error> {
    let mut axes = Vec::new();
    for s in &args.set {
        let Some((path, list)) = s.split_once('=') else {
            return Err(format!("--set: `{s}` is not PATH=V1,V2,...").into());
        };
        axes.push(axis(&format!("--set {}", path.trim()), path, list)?);
    }
    match (&args.slacks, axes.is_empty()) {
        (Some(list), _) => axes.push(axis("--slacks", "planning.slot_slack", list)?),
        (None, true) => axes.push(axis("--slacks", "planning.slot_slack", DEFAULT_SLACKS)?),
        (None, false) => {}
    }
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].iter().any(|b| b.path == a.path) {
            return Err(format!("{}: `{}` is set twice", a.flag, a.path).into());
        }
    }
    check_points(&axes)?;
    Ok(axes)
}

/// Refuses a grid of more than [`MAX_POINTS`] points from the axes' sizes
/// alone, before any point is built; the product is taken with overflow
/// checks, so no size wraps into a small one.
fn check_points(axes: &[Axis]) -> Result<(), Error> {
    let points = axes
        .iter()
        .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64));
    if points.is_some_and(|n| n <= MAX_POINTS) {
        return Ok(());
    }
    let flags: Vec<&str> = axes.iter().map(|a| a.flag.as_str()).collect();
    let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
    let points = points.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string());
    Err(format!(
        "{}: {} values make {points} grid points, more than the limit of {MAX_POINTS}",
        flags.join(", "),
        sizes.join(" x "),
    )
    .into())
}

/// One point of the grid, checked and built.
pub struct Point {
    /// The value of each axis, as written.
    pub values: Vec<String>,
    world: World,
    options: RunOptions,
    /// The point whose benchmark trials this point's gains are paired with:
    /// itself, or an earlier point whose scenario the benchmark cannot tell
    /// from this one's.
    pub benchmark_from: usize,
}

/// The sweep as planned: every point checked before any trial runs.
struct Plan {
    axes: Vec<Axis>,
    points: Vec<Point>,
    /// Every method, under the sweep's coordination, in [`Method::ALL`]'s order.
    methods: Vec<Method>,
    /// The benchmark's index in `methods`.
    benchmark: usize,
}

impl Plan {
    /// The indices into `methods` of those that run at point `me`: all but
    /// the benchmark where it reuses an earlier point's trials.
    fn runs_at(&self, me: usize) -> Vec<usize> {
        let from = self.points[me].benchmark_from;
        (0..self.methods.len())
            .filter(|&k| k != self.benchmark || from == me)
            .collect()
    }

    /// The methods that run at point `me`, in the order of their digests.
    fn methods_at(&self, me: usize) -> Vec<Method> {
        self.runs_at(me).iter().map(|&k| self.methods[k]).collect()
    }
}

fn plan(args: &SweepArgs, base: &World) -> Result<Plan, Error> {
    // A flag wrong at every point is the flag's fault, not the first point's.
    args.run.check_alone()?;
    let axes = axes(args)?;
    let run = RunArgs {
        trials: args.run.trials.or(Some(DEFAULT_TRIALS)),
        ..args.run.clone()
    };
    let coordination = args.coordination.unwrap_or(base.coordination());
    let methods: Vec<Method> = Method::ALL
        .iter()
        .map(|m| m.with_coordination(coordination))
        .collect();
    let benchmark = methods
        .iter()
        .position(Method::is_benchmark)
        .ok_or("the benchmark is not among the methods")?;
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    let mut points: Vec<Point> = Vec::with_capacity(total);
    for n in 0..total {
        // The first axis outermost, the last innermost.
        let mut rest = n;
        let mut picks = vec![0; axes.len()];
        for (k, a) in axes.iter().enumerate().rev() {
            picks[k] = rest % a.values.len();
            rest /= a.values.len();
        }
        let mut scenario = base.scenario().clone();
        let mut values = Vec::with_capacity(axes.len());
        let mut flags = Vec::with_capacity(axes.len());
        for (a, &i) in axes.iter().zip(&picks) {
            let (text, json) = &a.values[i];
            let flag = if a.flag == "--slacks" {
                a.flag.clone()
            } else {
                format!("{}={text}", a.flag)
            };
            scenario = scenario
                .with_field(&a.path, json.clone())
                .map_err(|e| format!("{flag}: {e}"))?;
            values.push(text.clone());
            flags.push(flag);
        }
        // Shares the base world's grid and shadowing when the edit leaves them.
        let flag = flags.join(" ");
        let world = base.variant(&flag, |s| *s = scenario)?;
        let options = run
            .options(&world, methods.len(), false)
            .map_err(|e| format!("{flag}: {e}"))?;
        let benchmark_from = points
            .iter()
            .position(|p| {
                p.options == options
                    && methods[benchmark].same_trials(p.world.scenario(), world.scenario())
            })
            .unwrap_or(n);
        points.push(Point {
            values,
            world,
            options,
            benchmark_from,
        });
    }
    Ok(Plan {
        axes,
        points,
        methods,
        benchmark,
    })
}

/// What a sweep adds up as the trials come, point by point in trial order.
struct Totals {
    points: Vec<PointTotals>,
}

struct PointTotals {
    /// Trials added so far.
    trials: usize,
    /// Per method of the plan, its totals; `None` for the benchmark where it
    /// reuses an earlier point's trials.
    runs: Vec<Option<RunSummary>>,
    /// Each trial's benchmark mean SE, kept at the points that run it (8
    /// bytes a trial) for the points paired with them.
    benchmark_means: Vec<f64>,
    /// Per method of the plan, its paired gain over the benchmark (unused
    /// at the benchmark's own index).
    gains: Vec<Gain>,
    failures: Vec<PlanFailures>,
}

impl Totals {
    fn new(plan: &Plan) -> Self {
        let points = (0..plan.points.len())
            .map(|i| {
                let runs = plan.runs_at(i);
                PointTotals {
                    trials: 0,
                    runs: (0..plan.methods.len())
                        .map(|k| runs.contains(&k).then(RunSummary::new))
                        .collect(),
                    benchmark_means: Vec::new(),
                    gains: plan.methods.iter().map(|_| Gain::default()).collect(),
                    failures: plan
                        .methods_at(i)
                        .iter()
                        .map(|m| PlanFailures::new(m.name))
                        .collect(),
                }
            })
            .collect();
        Self { points }
    }

    fn add(
        &mut self,
        plan: &Plan,
        point: usize,
        digests: &[TrialDigest],
        failures: &[PlanFailures],
    ) -> Result<(), Error> {
        let from = plan.points[point].benchmark_from;
        let runs = plan.runs_at(point);
        let t = &mut self.points[point];
        let expected = t.failures.len();
        if digests.is_empty() || digests.len() != expected {
            return Err(ShardError::Merge(format!(
                "point {point}: a record of {} methods where {expected} belong",
                digests.len()
            ))
            .into());
        }
        let k = t.trials;
        t.trials += 1;
        for (&m, d) in runs.iter().zip(digests) {
            if let Some(s) = t.runs[m].as_mut() {
                s.add_digest(d);
            }
            if m == plan.benchmark {
                t.benchmark_means.push(d.mean_se());
            }
        }
        for (total, f) in t.failures.iter_mut().zip(failures) {
            total.merge(f);
        }
        let b = self.points[from]
            .benchmark_means
            .get(k)
            .copied()
            .ok_or("a benchmark trial is missing")?;
        let t = &mut self.points[point];
        for (&m, d) in runs.iter().zip(digests) {
            if m != plan.benchmark {
                t.gains[m].push(d.mean_se(), b);
            }
        }
        Ok(())
    }
}

fn canonical_args(args: &SweepArgs) -> Vec<String> {
    let mut c = Vec::new();
    if let Some(s) = &args.scenario {
        c.extend(["--scenario".to_string(), s.display().to_string()]);
    }
    for s in &args.set {
        c.extend(["--set".to_string(), s.clone()]);
    }
    if let Some(s) = &args.slacks {
        c.extend(["--slacks".to_string(), s.clone()]);
    }
    if let Some(co) = args.coordination {
        c.extend(["--coordination".to_string(), co.name().to_string()]);
    }
    c.extend(args.run.canonical_args());
    c
}

pub fn run(root: &Path, args: &SweepArgs) -> Result<(), Error> {
    let shard = args.shard.resolve()?;
    let path = args
        .scenario
        .clone()
        .unwrap_or_else(|| root.join("scenarios/paper.json"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("results/sweep"));
    // The flags first: a grid beyond the point limit is refused before the
    // base world is built.
    axes(args)?;
    let text = scenario::read_text(&path)?;
    let base = World::new(Scenario::from_json_at(&text, &path)?)?;
    let plan = plan(args, &base)?;
    let Some(first) = plan.points.first() else {
        return Err("--set: the grid has no point".into());
    };
    if let Some(shard) = shard {
        let manifest = Manifest {
            format: MANIFEST_FORMAT,
            task: "sweep".into(),
            args: canonical_args(args),
            code_version: study::code_version(),
            scenario_fnv1a64: fnv1a64(text.as_bytes()),
            scenario_text: text,
            seed: first.options.seed,
            trials: first.options.trials,
            points: plan.points.len() as u64,
            methods: plan.methods.iter().map(|m| m.name.to_string()).collect(),
            shard_index: shard.index,
            shard_count: shard.count,
        };
        if plan
            .points
            .iter()
            .any(|p| p.options.trials != first.options.trials)
        {
            return Err("--shard: every point of a sharded sweep must run the same trials".into());
        }
        let done = study::run_shard(&out, &manifest, |write| {
            for (i, p) in plan.points.iter().enumerate() {
                let options = RunOptions {
                    shard,
                    ..p.options.clone()
                };
                let methods = plan.methods_at(i);
                let what = label(&plan, p);
                let bar = progress::trials_bar(shard.trials_of(options.trials), &what);
                let run = experiment::run_each(
                    &p.world,
                    &methods,
                    &options,
                    |_, o| TrialDigest::of(&o),
                    || bar.inc(1),
                    |trial, d, f| write(i as u64, trial, &d, &f),
                );
                bar.finish_and_clear();
                warn(&what, &run?);
            }
            Ok(())
        })?;
        output::stderr_line(done);
        return Ok(());
    }
    // Staged before the trials, as `reproduce` does.
    let staging = Staging::new(&out, &OUTPUTS)?.refuse_inputs(&Inputs::of_scenario(&path))?;
    let mut totals = Totals::new(&plan);
    for (i, p) in plan.points.iter().enumerate() {
        let methods = plan.methods_at(i);
        let what = label(&plan, p);
        let bar = progress::trials_bar(p.options.trials, &what);
        let mut result = Ok(());
        let run = experiment::run_each(
            &p.world,
            &methods,
            &p.options,
            |_, o| TrialDigest::of(&o),
            || bar.inc(1),
            |_, d, f| {
                if result.is_ok() {
                    result = totals.add(&plan, i, &d, &f);
                }
                Ok(())
            },
        );
        bar.finish_and_clear();
        result?;
        warn(&what, &run?);
    }
    finish(&plan, totals, staging, &out)
}

fn label(plan: &Plan, p: &Point) -> String {
    plan.axes
        .iter()
        .zip(&p.values)
        .map(|(a, v)| format!("{}={v}", a.path))
        .collect::<Vec<_>>()
        .join(" ")
}

fn warn(what: &str, failures: &[PlanFailures]) {
    for warning in failures.iter().filter_map(PlanFailures::warning) {
        output::stderr_line(format_args!("xtask: warning: {what}: {warning}"));
    }
}

/// The rows, the CSV and the figure from the totals: the end of a
/// one-machine sweep and of a merge alike.
fn finish(plan: &Plan, totals: Totals, staging: Staging, out: &Path) -> Result<(), Error> {
    let mut rows = Vec::with_capacity(plan.methods.len() * plan.points.len());
    for (i, (p, t)) in plan.points.iter().zip(&totals.points).enumerate() {
        let from = p.benchmark_from;
        for (k, &method) in plan.methods.iter().enumerate() {
            let (summary, gain) = if k == plan.benchmark {
                let leader = &totals.points[from];
                let run = leader.runs[k]
                    .as_ref()
                    .ok_or("a benchmark run is missing")?;
                let options = &plan.points[from].options;
                (MethodSummary::new(method, options, run), None)
            } else {
                let run = t.runs[k].as_ref().ok_or("a run is missing")?;
                let gain = Some(t.gains[k].estimate());
                (MethodSummary::new(method, &p.options, run), gain)
            };
            rows.push(Row {
                point: i,
                values: p.values.clone(),
                method,
                summary,
                gain,
                benchmark_from: from,
            });
        }
    }
    let sweep = Sweep {
        paths: plan.axes.iter().map(|a| a.path.clone()).collect(),
        benchmark: plan.methods[plan.benchmark],
        rows,
    };
    staging.write("sweep.csv", &sweep.csv())?;
    figure::sweep(&staging, &sweep)?;
    staging.commit()?;
    let runs = plan
        .points
        .iter()
        .enumerate()
        .filter(|(i, p)| p.benchmark_from == *i)
        .count();
    let first = &plan.points[0].options;
    output::stderr_line(format_args!(
        "{} points x {} trials x {} s ({} run {runs} times); files in {}",
        plan.points.len(),
        first.trials,
        first.duration_s,
        sweep.benchmark.name,
        out.display()
    ));
    let compared = plan.methods.len() > 2;
    for r in sweep.rows.iter().filter(|r| r.gain.is_some()) {
        let g = r.gain.as_ref().map_or(f64::NAN, |g| g.estimate);
        // With more than one compared method, each line names its own.
        let who = if compared {
            format!(" {}", r.method.name)
        } else {
            String::new()
        };
        output::stderr_line(format_args!(
            "{}{who}: SE {:.4} ({:+.2} %), {:.1} tasks per AGV-hour",
            r.values.join(", "),
            r.summary.mean_se_bps_hz,
            g,
            r.summary.tasks_finished_per_agv_hour,
        ));
    }
    Ok(())
}

/// `cargo xtask merge` of a sweep's shards into the folder `out`.
pub fn merge(out: &Path, study: Study, scenario: Scenario) -> Result<(), Error> {
    let m = study.manifest.clone();
    let sweep_args = SweepArgs {
        out: Some(out.to_path_buf()),
        ..qosnav::cli::parse_again::<SweepArgs>("sweep", &m.args)?
    };
    let base = World::new(scenario)?;
    let plan = plan(&sweep_args, &base)?;
    if plan.points.len() as u64 != m.points || plan.points[0].options.trials != m.trials {
        return Err(ShardError::Merge(
            "the manifest's points or trials disagree with its flags".into(),
        )
        .into());
    }
    let staging = Staging::new(out, &OUTPUTS)?.refuse_inputs(&study.inputs())?;
    let mut totals = Totals::new(&plan);
    study.replay(|r| {
        let point = usize::try_from(r.point)?;
        totals.add(&plan, point, &r.digests, &r.failures)
    })?;
    for (p, t) in plan.points.iter().zip(&totals.points) {
        refuse_all_failed(&t.failures)?;
        warn(&label(&plan, p), &t.failures);
    }
    finish(&plan, totals, staging, out)
}
