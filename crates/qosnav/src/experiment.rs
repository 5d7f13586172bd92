//! Runs of many trials: both methods of a trial share one radio map, so their
//! difference is paired, and trials run in parallel with results in trial
//! order (bit-identical for any number of threads).

pub use crate::failures::{PlanFailure, PlanFailures, refuse_all_failed};
use crate::shard::Shard;
use crate::{Coordination, Error, Method, World, guarantee};
use fleet_sim::{FleetConfig, MetricValue, Mode, RunSummary, TrialOutcome};
use reservations::ReservationTable;
use scenario::limits::{self, RunParameter, RunSize};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    pub seed: u64,
    pub trials: u64,
    pub duration_s: f64,
    /// AGVs of the fleet (the scenario's), carried so that summaries need
    /// nothing but the run.
    pub agvs: usize,
    pub record_trace: bool,
    /// The trials of 0..trials this run does (docs/model.md §6, "Shards").
    pub shard: Shard,
    /// The scenario's `qos` classes over its AGVs, for the summaries' `qos`
    /// block (docs/model.md §5, "QoS"); `None` without a `qos` section.
    pub qos: Option<Vec<scenario::QosClassOf>>,
}

impl RunOptions {
    /// The scenario's run: its trials and duration, seed 0.
    pub fn from_world(world: &World) -> Self {
        let s = world.scenario();
        Self {
            seed: 0,
            trials: s.simulation.trials,
            duration_s: s.simulation.duration_s,
            agvs: s.agvs.count,
            record_trace: false,
            shard: Shard::WHOLE,
            qos: s.qos.as_ref().map(|q| q.classes_of(s.agvs.count)),
        }
    }
}

/// The flags of a run that `qosnav simulate` and `cargo xtask reproduce`
/// share; unset ones take the scenario's values.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct RunArgs {
    /// Number of trials; the scenario's by default (1000 for the paper).
    #[arg(long)]
    pub trials: Option<u64>,
    /// The run seed S.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated time per trial, s; the scenario's by default (3600 for the paper).
    #[arg(long)]
    pub duration_s: Option<f64>,
}

impl RunArgs {
    /// The flags that were given, as the command takes them, in a fixed
    /// order: what a shard's manifest stores of the run, for a merge to
    /// parse again (docs/model.md §6, "Shards").
    pub fn canonical_args(&self) -> Vec<String> {
        let mut c = Vec::new();
        if let Some(t) = self.trials {
            c.extend(["--trials".to_string(), t.to_string()]);
        }
        if self.seed != 0 {
            c.extend(["--seed".to_string(), self.seed.to_string()]);
        }
        if let Some(d) = self.duration_s {
            c.extend(["--duration-s".to_string(), d.to_string()]);
        }
        c
    }

    /// The checks these flags fail whatever the scenario (docs/model.md §8):
    /// `--trials` within 1..=[`limits::MAX_TRIALS`], `--duration-s` positive
    /// and finite, in [`limits::check_run`]'s words. A task that runs them on
    /// many scenarios (a sweep's points, a study's layouts) checks them first,
    /// so that a wrong flag is not blamed on the first scenario.
    pub fn check_alone(&self) -> Result<(), Error> {
        if let Some(t) = self.trials {
            limits::at_least(t, 1)
                .and_then(|()| limits::at_most(t, limits::MAX_TRIALS))
                .map_err(|e| Error::Usage(format!("--trials: {e}")))?;
        }
        if let Some(d) = self.duration_s
            && !(d.is_finite() && d > 0.0)
        {
            return Err(Error::Usage(format!(
                "--duration-s: {}",
                limits::LimitError::BadDuration(d)
            )));
        }
        Ok(())
    }

    /// The run these flags ask for in `world` with `methods` methods on every
    /// trial, or the flag that is wrong. The run is checked against every
    /// limit of docs/model.md §8 before anything of its size is allocated.
    pub fn options(
        &self,
        world: &World,
        methods: usize,
        record_trace: bool,
    ) -> Result<RunOptions, Error> {
        let defaults = RunOptions::from_world(world);
        let options = RunOptions {
            seed: self.seed,
            trials: self.trials.unwrap_or(defaults.trials),
            duration_s: self.duration_s.unwrap_or(defaults.duration_s),
            record_trace,
            ..defaults
        };
        let size = RunSize {
            trials: options.trials,
            duration_s: options.duration_s,
            ..world.scenario().run_size(methods as u64)
        };
        limits::check_run(&size).map_err(|e| {
            // The flag when the user gave one, else the scenario's field.
            let (flag, given, field) = match e.parameter {
                RunParameter::Trials => ("--trials", self.trials.is_some(), "simulation.trials"),
                RunParameter::Duration => (
                    "--duration-s",
                    self.duration_s.is_some(),
                    "simulation.duration_s",
                ),
            };
            Error::Usage(format!("{}: {e}", if given { flag } else { field }))
        })?;
        if record_trace {
            // A trace has a row per AGV per sampling time of every trial. It
            // is written as the trials finish, but a batch of traced trials
            // is held in flight and the file grows with every row, so the
            // rows of the whole run are held to the budget of kept outcomes
            // (docs/model.md §8).
            let rows = options.trials as f64
                * options.agvs as f64
                * (options.duration_s / size.sampling_time_s + 1.0);
            // With `qos`, each row has its link's columns beside it.
            let qos = if options.qos.is_some() {
                size_of::<fleet_sim::QosRow>()
            } else {
                0
            };
            let bytes = rows * (size_of::<fleet_sim::TraceRow>() + qos) as f64;
            if bytes > limits::KEPT_OUTCOME_BUDGET_BYTES as f64 {
                return Err(Error::Usage(format!(
                    "--trace: the trace of {} trials is {:.1} GiB of rows, more than the budget of {} GiB: trace fewer trials",
                    options.trials,
                    bytes / f64::from(1u32 << 30),
                    limits::KEPT_OUTCOME_BUDGET_BYTES >> 30
                )));
            }
        }
        Ok(options)
    }
}

/// What [`run`] returns: per trial in trial order, what `digest` made of each
/// method's outcome (in the order of the methods), and each method's failed
/// plans.
#[derive(Debug)]
pub struct Run<T> {
    pub per_trial: Vec<Vec<T>>,
    pub plan_failures: Vec<PlanFailures>,
}

/// Pairs of trials handed to the pool at a time, per thread. Results of a
/// batch are passed on in trial order before the next batch starts, so at
/// most this many pairs' digests are held at once (docs/model.md §6, "Flat
/// memory"); large enough that the wait for a batch's slowest pair costs
/// little.
const BATCH_PAIRS_PER_THREAD: u64 = 32;

/// Runs `methods` on trials 0..T and keeps them all: [`run_each`] with a
/// sink that collects. For runs whose trials fit in memory (tests, the
/// fleet study's few trials, one trial's trace).
///
/// # Errors
/// As [`run_each`].
pub fn run<T: Send>(
    world: &World,
    methods: &[Method],
    options: &RunOptions,
    digest: impl Fn(Method, TrialOutcome) -> T + Sync + Send,
    on_trial: impl Fn() + Sync + Send,
) -> Result<Run<T>, Error> {
    let mut per_trial = Vec::new();
    let plan_failures = run_each(world, methods, options, digest, on_trial, |_, d, _| {
        per_trial.push(d);
        Ok(())
    })?;
    Ok(Run {
        per_trial,
        plan_failures,
    })
}

/// Runs `methods` on the trials of `options` (those of its shard) and hands
/// each trial to `sink` as it is done, in trial order: its number, what
/// `digest` made of each method's outcome (in the order of the methods), and
/// each method's failed plans in it. Returns the failed plans of the run.
///
/// Work is split in pairs of trials (2m, 2m+1), whose shadowing fields come
/// from one complex FFT, run on rayon in batches; `digest` runs on the
/// worker, so a trial's full outcome lives only while it is in flight.
/// `on_trial` is called once per finished trial.
///
/// # Errors
/// Besides a bad option or the sink's error, [`Error::AllPlansFailed`] when
/// every plan of some method failed: such a run measures nothing.
pub fn run_each<T: Send>(
    world: &World,
    methods: &[Method],
    options: &RunOptions,
    digest: impl Fn(Method, TrialOutcome) -> T + Sync + Send,
    on_trial: impl Fn() + Sync + Send,
    sink: impl FnMut(u64, Vec<T>, Vec<PlanFailures>) -> Result<(), Error>,
) -> Result<Vec<PlanFailures>, Error> {
    let never = AtomicBool::new(false);
    run_each_until(world, methods, options, &never, digest, on_trial, sink)
}

/// [`run_each`] that ends early, with [`Error::Interrupted`], once `stop` is
/// raised: no trial starts after that, and the trials in flight (a pair per
/// thread) end first. For callers that must give control back on request
/// (Ctrl-C in the Python package), without a signal handler of the
/// library's own.
///
/// # Errors
/// As [`run_each`], and [`Error::Interrupted`].
pub fn run_each_until<T: Send>(
    world: &World,
    methods: &[Method],
    options: &RunOptions,
    stop: &AtomicBool,
    digest: impl Fn(Method, TrialOutcome) -> T + Sync + Send,
    on_trial: impl Fn() + Sync + Send,
    mut sink: impl FnMut(u64, Vec<T>, Vec<PlanFailures>) -> Result<(), Error>,
) -> Result<Vec<PlanFailures>, Error> {
    let fleet = FleetConfig {
        duration_s: options.duration_s,
        ..world.fleet_config(options.record_trace)
    };
    let dts = methods
        .iter()
        .map(|&m| world.local_planner(m).sampling_time_s());
    for dt in dts {
        // Refuse a bad duration before any work, with the flag's name.
        fleet
            .last_step(dt)
            .map_err(|e| Error::Usage(format!("--duration-s: {e}")))?;
    }
    refuse_unfit(world, methods)?;
    // Said once, before the first trial, never per trial.
    guarantee::warn_if_not_guaranteed(world, methods)?;
    let shard = options.shard;
    let owned = |trial: u64| trial < options.trials && shard.owns(trial);
    // A pair's finished trials: number, digests, failed plans.
    type Finished<T> = Vec<(u64, Vec<T>, Vec<PlanFailures>)>;
    let trial_of_pair = |pair: u64| -> Result<Finished<T>, Error> {
        let mut out = Vec::with_capacity(2);
        if !owned(2 * pair) && !owned(2 * pair + 1) {
            return Ok(out);
        }
        // Both halves of the pair's FFT, even when the shard owns one: a
        // trial's field never depends on the shard.
        let maps = world.radio_map_pair(options.seed, pair)?;
        for (half, radio) in maps.iter().enumerate() {
            let trial = 2 * pair + half as u64;
            if !owned(trial) {
                continue;
            }
            let mut per_method = Vec::with_capacity(methods.len());
            let mut failures = Vec::with_capacity(methods.len());
            // What the planners know, once for every method of the trial.
            let estimate = fixed_estimate(world, options.seed, trial, radio)?;
            let known = estimate.as_ref().map(|e| &e.map);
            for &method in methods {
                if stop.load(Ordering::Relaxed) {
                    return Err(Error::Interrupted);
                }
                let outcome =
                    one_trial(world, &fleet, method, (radio, known), options.seed, trial)?;
                let mut tally = PlanFailures::new(method.name);
                tally.add(&outcome, world.origin());
                failures.push(tally);
                per_method.push(digest(method, outcome));
            }
            out.push((trial, per_method, failures));
            on_trial();
        }
        Ok(out)
    };
    let mut plan_failures: Vec<PlanFailures> =
        methods.iter().map(|m| PlanFailures::new(m.name)).collect();
    let pairs = options.trials.div_ceil(2);
    let threads = fleet_sim::current_threads().max(1) as u64;
    let batch = BATCH_PAIRS_PER_THREAD.saturating_mul(threads);
    let mut first = 0;
    while first < pairs {
        let last = first.saturating_add(batch).min(pairs);
        for pair in fleet_sim::run_trials(first..last, trial_of_pair) {
            for (trial, digests, failures) in pair? {
                for (total, trial) in plan_failures.iter_mut().zip(&failures) {
                    total.merge(trial);
                }
                sink(trial, digests, failures)?;
            }
        }
        first = last;
    }
    refuse_all_failed(&plan_failures)?;
    Ok(plan_failures)
}

/// Trial `trial` of `method` alone, exactly as [`run`] runs it in a run of
/// more trials (the same radio map, from the same pair of fields), with a
/// trace and its plans: what the MCAP log and the replay page show
/// (docs/model.md §7) without running the trials before it.
///
/// # Errors
/// As [`run`], for this one trial.
pub fn run_one(
    world: &World,
    method: Method,
    options: &RunOptions,
    trial: u64,
) -> Result<TrialOutcome, Error> {
    let (fleet, radio) = alone(world, method, options, trial, true)?;
    guarantee::warn_if_not_guaranteed(world, &[method])?;
    let estimate = fixed_estimate(world, options.seed, trial, &radio)?;
    let known = estimate.as_ref().map(|e| &e.map);
    let outcome = one_trial(world, &fleet, method, (&radio, known), options.seed, trial)?;
    let mut tally = PlanFailures::new(method.name);
    tally.add(&outcome, world.origin());
    refuse_all_failed(&[tally])?;
    Ok(outcome)
}

/// What one trial run alone needs: the fleet's configuration for the
/// run's duration (with or without a trace), checked, and the trial's own
/// map, from the same pair of fields as in a run of more trials.
fn alone(
    world: &World,
    method: Method,
    options: &RunOptions,
    trial: u64,
    record_trace: bool,
) -> Result<(FleetConfig, radio::RadioGrid), Error> {
    let fleet = FleetConfig {
        duration_s: options.duration_s,
        ..world.fleet_config(record_trace)
    };
    fleet
        .last_step(world.local_planner(method).sampling_time_s())
        .map_err(|e| Error::Usage(format!("--duration-s: {e}")))?;
    refuse_unfit(world, &[method])?;
    let [even, odd] = world.radio_map_pair(options.seed, trial / 2)?;
    let radio = if trial.is_multiple_of(2) { even } else { odd };
    Ok((fleet, radio))
}

/// Trial `trial` of `method` as [`run_one`] runs it, for a scenario whose
/// fleet learns its map online (`radio.estimate.online`), with what the
/// fleet knows at the trial's end: the posterior of all its reports at
/// every cell (docs/model.md §1, "The online fleet").
///
/// # Errors
/// As [`run_one`], and a scenario without `radio.estimate.online`.
pub fn learn_one(
    world: &World,
    method: Method,
    options: &RunOptions,
    trial: u64,
) -> Result<(TrialOutcome, crate::Estimated), Error> {
    let (fleet, radio) = alone(world, method, options, trial, false)?;
    let (outcome, online) =
        learning_trial(world, &fleet, method, (&radio, None), options.seed, trial)?;
    let online = online.ok_or_else(|| {
        Error::Usage("--scenario: the scenario's radio.estimate has no online section".into())
    })?;
    let estimated = online.estimated()?;
    Ok((outcome, estimated))
}

/// What `qosnav estimate` shows of trial `trial` of a run seeded `seed`
/// (docs/model.md §1): the posterior of the scenario's measurements, or
/// with `radio.estimate.online` what the proposed method's fleet learned by
/// the end of the trial ([`learn_one`], the scenario's duration).
#[derive(Clone, Debug)]
pub struct TrialEstimate {
    pub estimate: crate::Estimated,
    /// The seconds the fleet learned over, with `online`.
    pub learned_over_s: Option<f64>,
}

/// [`TrialEstimate`] of trial `trial`, the command line's and the Python
/// module's one source.
///
/// # Errors
/// A scenario without `radio.estimate`, and those of [`learn_one`].
pub fn estimate(world: &World, seed: u64, trial: u64) -> Result<TrialEstimate, Error> {
    if world.learns_online() {
        let options = RunOptions {
            seed,
            ..RunOptions::from_world(world)
        };
        let (outcome, estimate) = learn_one(world, Method::PROPOSED, &options, trial)?;
        let steps = outcome.se.first().map_or(0, |s| s.len().saturating_sub(1));
        return Ok(TrialEstimate {
            estimate,
            learned_over_s: Some(steps as f64 * outcome.sampling_time_s),
        });
    }
    let estimate = world.estimate(seed, trial, true)?.ok_or_else(|| {
        Error::Usage("--scenario: the scenario has no radio.estimate section".into())
    })?;
    Ok(TrialEstimate {
        estimate,
        learned_over_s: None,
    })
}

/// Methods the world cannot run, refused before any work:
/// * speed zones retime plans once they are found, and reservations hold
///   them at full speed (docs/model.md §3, "Speed zones"): a method
///   coordinated by reservations on a map with zones (the scenario's own
///   `fleet.coordination` is refused when read);
/// * a method aimed at QoS needs the scenario's `qos` requirement, and its
///   DP cannot keep clear of reservations (docs/model.md §3, "Objectives
///   for QoS").
fn refuse_unfit(world: &World, methods: &[Method]) -> Result<(), Error> {
    for m in methods.iter().filter(|m| m.global.aims_at_qos()) {
        if world.scenario().qos.is_none() {
            return Err(Error::Usage(format!(
                "--method: {} aims at a required rate, and the scenario has no qos section",
                m.name
            )));
        }
        if m.coordination == Coordination::Reservations {
            return Err(Error::Usage(format!(
                "--coordination: {} cannot keep clear of reservations; use none or priority",
                m.name
            )));
        }
    }
    let booked = methods
        .iter()
        .any(|m| m.coordination == Coordination::Reservations);
    if booked && world.planning_map().has_speed_zones() {
        return Err(Error::Usage(
            "--coordination: reservations cannot plan around the speed zones of layout.speed; use none or priority".into(),
        ));
    }
    Ok(())
}

/// The estimate every method of a trial plans on: `radio.estimate`'s from
/// its measurements, none without one, and none for the online fleet,
/// whose every method's trial learns its own ([`learning_trial`]).
fn fixed_estimate(
    world: &World,
    seed: u64,
    trial: u64,
    radio: &radio::RadioGrid,
) -> Result<Option<crate::Estimated>, Error> {
    if world.learns_online() {
        return Ok(None);
    }
    Ok(world.estimate_given(seed, trial, radio, false)?)
}

/// One trial of one method on its radio map.
fn one_trial(
    world: &World,
    fleet: &FleetConfig,
    method: Method,
    maps: (&radio::RadioGrid, Option<&radio::RadioGrid>),
    seed: u64,
    trial: u64,
) -> Result<TrialOutcome, Error> {
    Ok(learning_trial(world, fleet, method, maps, seed, trial)?.0)
}

/// [`one_trial`], with the fleet's learner as the trial left it (`None`
/// without `radio.estimate.online`).
fn learning_trial<'w>(
    world: &'w World,
    fleet: &FleetConfig,
    method: Method,
    (radio, known): (&'w radio::RadioGrid, Option<&radio::RadioGrid>),
    seed: u64,
    trial: u64,
) -> Result<(TrialOutcome, Option<crate::world::Online<'w>>), Error> {
    let (map, global) = (world.planning_map(), world.global_planner(method.global));
    let local = world.local_planner(method);
    // With `radio.estimate` the planners plan on the trial's estimate
    // (`known`) and the simulation scores the true map (docs/model.md §1,
    // "Maps learned from measurements"); with its `online`, on what the
    // fleet has learned so far as it drives ("The online fleet").
    let mut online = crate::world::Online::new(world, seed, trial, radio)?;
    let knowing = known.map(|known| crate::world::Knowing {
        planner: global,
        known,
    });
    let global: &dyn nav_core::GlobalPlanner = match &knowing {
        Some(k) => k,
        None => global,
    };
    // A fresh table per trial: trials share nothing.
    let mut table;
    let mode = match method.coordination {
        Coordination::None => Mode::Alone,
        Coordination::Reservations => {
            table = ReservationTable::new(world.geometry(), world.hold_rule());
            Mode::Book(&mut table)
        }
        Coordination::Priority => Mode::Priority(world.roadmap()?, world.priority_config()),
    };
    let learner = online.as_mut().map(|l| l as &mut dyn nav_core::Learner);
    let outcome =
        fleet_sim::run_trial_with(fleet, map, radio, global, local, mode, learner, seed, trial)?;
    Ok((outcome, online))
}

/// The `qos` block of a method's summary: the fleet's figures over every
/// AGV, then each class's (docs/model.md §5, "QoS").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QosSummary {
    #[serde(flatten)]
    pub fleet: QosFigures,
    pub classes: Vec<QosClassSummary>,
}

/// One class's requirement and figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QosClassSummary {
    pub name: String,
    pub agvs: usize,
    pub required_rate_mbps: f64,
    pub survival_time_s: f64,
    #[serde(flatten)]
    pub figures: QosFigures,
}

/// The figures of a set of AGVs over a run, each recomputable from the trace
/// (docs/model.md §5, "QoS"). `None` (JSON `null`) where there is no sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QosFigures {
    /// Outage AGV-sampling-times over all.
    pub outage_fraction: Option<f64>,
    /// Maximal runs of one AGV's consecutive outage sampling times.
    pub outage_events: u64,
    /// The longest run's length x Δt.
    pub longest_outage_s: f64,
    /// Runs longer than the survival time.
    pub outages_beyond_survival: u64,
    /// Nearest-rank 5th percentile of every rate, to the kbit/s.
    pub rate_p5_mbps: Option<f64>,
    pub rate_mean_mbps: Option<f64>,
    pub rate_min_mbps: Option<f64>,
    /// Jain's index of the AGVs' mean rates per trial, averaged over trials.
    pub jain_fairness: Option<f64>,
}

impl QosFigures {
    fn of(t: &qos::ClassTally, dt_s: f64) -> Self {
        let r = &t.runs;
        Self {
            outage_fraction: (r.samples > 0).then(|| r.outage_samples as f64 / r.samples as f64),
            outage_events: r.events,
            longest_outage_s: r.longest as f64 * dt_s,
            outages_beyond_survival: r.beyond_survival,
            rate_p5_mbps: t.p5_mbps(),
            rate_mean_mbps: t.mean_mbps(),
            rate_min_mbps: (r.samples > 0).then_some(t.rate_min_mbps),
            jain_fairness: t.jain(),
        }
    }
}

impl QosSummary {
    /// The block of the trials `s` adds up, `None` without a `qos` section
    /// (or before any trial).
    fn new(options: &RunOptions, s: &RunSummary) -> Option<Self> {
        let (classes, tally) = (options.qos.as_ref()?, s.qos.as_ref()?);
        let dt = tally.sampling_time_s;
        Some(Self {
            fleet: QosFigures::of(&tally.fleet(), dt),
            classes: classes
                .iter()
                .zip(&tally.classes)
                .map(|(c, t)| QosClassSummary {
                    name: c.name.clone(),
                    agvs: c.agvs.len(),
                    required_rate_mbps: c.required_rate_mbps,
                    survival_time_s: c.survival_time_s,
                    figures: QosFigures::of(t, dt),
                })
                .collect(),
        })
    }
}

/// Order statistics of a sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub count: usize,
    pub mean: f64,
    pub median: f64,
    pub p10: f64,
    pub p90: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    /// `None` for an empty sample.
    pub fn of(values: &[f64]) -> Option<Stats> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Stats {
            count: v.len(),
            mean: v.iter().sum::<f64>() / v.len() as f64,
            median: quantile(&v, 0.5),
            p10: quantile(&v, 0.1),
            p90: quantile(&v, 0.9),
            min: v[0],
            max: v[v.len() - 1],
        })
    }
}

/// The q-quantile of sorted values, interpolated linearly between order
/// statistics (type 7 of Hyndman and Fan, the default of R and NumPy).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Makes [`MethodSummary`] from the list of [`fleet_sim::with_trial_metrics!`]:
/// the run's fixed fields and mean SE, then per section its metrics'
/// totals followed by their per-AGV-hour rates, with the Fig. 3 statistics
/// after the task section. The field order is the JSON's, which summaries
/// written before must keep byte for byte.
macro_rules! method_summary {
    (
        se { $($se:tt)* }
        tasks { $($(#[$td:meta])* $tn:ident: $tt:ty = $tc:ident $tx:tt => {
            $(total: $tt_total:ident,)? $(per_agv_hour: $tt_rate:ident,)? $(per_trial: $tt_trial:ident,)?
        };)* }
        violations { $($(#[$vd:meta])* $vn:ident: $vt:ty = $vc:ident $vx:tt => {
            $(total: $vt_total:ident,)? $(per_agv_hour: $vt_rate:ident,)? $(per_trial: $vt_trial:ident,)?
        };)* }
        separation { $($(#[$sd:meta])* $sn:ident: $st:ty = $sc:ident $sx:tt => {
            $(total: $st_total:ident,)? $(per_agv_hour: $st_rate:ident,)? $(per_trial: $st_trial:ident,)?
        };)* }
    ) => {
        /// One method's totals over a run, in the units a reader compares.
        #[derive(Clone, Debug, PartialEq, Serialize)]
        pub struct MethodSummary {
            pub method: &'static str,
            pub coordination: &'static str,
            pub trials: u64,
            pub agvs: usize,
            pub duration_s: f64,
            pub mean_se_bps_hz: f64,
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($tn), "`].")]
                pub $tt_total: $tt,
            )?)*
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($tn), "`] per AGV-hour.")]
                pub $tt_rate: f64,
            )?)*
            /// (arrival - t0)/τ_t0 over finished tasks (Fig. 3).
            pub normalised_time: Option<Stats>,
            /// The fleet's QoS against the scenario's `qos` (docs/model.md
            /// §5, "QoS"); absent without one.
            #[serde(skip_serializing_if = "Option::is_none")]
            pub qos: Option<QosSummary>,
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($vn), "`].")]
                pub $vt_total: $vt,
            )?)*
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($vn), "`] per AGV-hour.")]
                pub $vt_rate: f64,
            )?)*
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($sn), "`].")]
                pub $st_total: $st,
            )?)*
            $($(
                #[doc = concat!("The run's [`fleet_sim::TrialMetrics::", stringify!($sn), "`] per AGV-hour.")]
                pub $st_rate: f64,
            )?)*
        }

        impl MethodSummary {
            /// The summary of `method` over the trials of `options` that `s`
            /// adds up.
            pub fn new(method: Method, options: &RunOptions, s: &RunSummary) -> Self {
                let agv_hours = s.trials as f64 * options.agvs as f64 * options.duration_s / 3600.0;
                let m = &s.metrics;
                Self {
                    method: method.name,
                    coordination: method.coordination.name(),
                    trials: s.trials,
                    agvs: options.agvs,
                    duration_s: options.duration_s,
                    mean_se_bps_hz: s.mean_se(),
                    normalised_time: Stats::of(&s.normalised_times),
                    qos: QosSummary::new(options, s),
                    $($($tt_total: m.$tn,)?)*
                    $($($tt_rate: m.$tn.as_f64() / agv_hours,)?)*
                    $($($vt_total: m.$vn,)?)*
                    $($($vt_rate: m.$vn.as_f64() / agv_hours,)?)*
                    $($($st_total: m.$sn,)?)*
                    $($($st_rate: m.$sn.as_f64() / agv_hours,)?)*
                }
            }
        }
    };
}

fleet_sim::with_trial_metrics!(method_summary);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        let s = Stats::of(&[3.0, 1.0, 2.0]).unwrap();
        assert_eq!((s.median, s.mean, s.min, s.max), (2.0, 2.0, 1.0, 3.0));
        assert!(Stats::of(&[]).is_none());
    }
}
