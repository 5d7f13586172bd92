//! Runs of many trials: both methods of a trial share one radio map, so their
//! difference is paired, and trials run in parallel with results in trial
//! order (bit-identical for any number of threads).

use crate::{Error, Method, World};
use fleet_sim::{FleetConfig, RunSummary, TrialOutcome};
use nav_core::LocalPlanner;
use serde::Serialize;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    pub seed: u64,
    pub trials: u64,
    pub duration_s: f64,
    pub record_trace: bool,
}

impl RunOptions {
    /// The scenario's run: its trials and duration, seed 0.
    pub fn from_world(world: &World) -> Self {
        Self {
            seed: 0,
            trials: world.scenario.simulation.trials,
            duration_s: world.scenario.simulation.duration_s,
            record_trace: false,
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
    /// The run these flags ask for in `world`, or the flag that is wrong.
    pub fn options(&self, world: &World, record_trace: bool) -> Result<RunOptions, Error> {
        let defaults = RunOptions::from_world(world);
        let options = RunOptions {
            seed: self.seed,
            trials: self.trials.unwrap_or(defaults.trials),
            duration_s: self.duration_s.unwrap_or(defaults.duration_s),
            record_trace,
        };
        if options.trials == 0 {
            return Err(Error::Usage("--trials: must be at least 1".into()));
        }
        if !(options.duration_s.is_finite() && options.duration_s > 0.0) {
            return Err(Error::Usage(format!(
                "--duration-s: must be a positive number of seconds, got {}",
                options.duration_s
            )));
        }
        Ok(options)
    }
}

/// Runs `methods` on trials 0..T and returns, per trial in trial order, what
/// `digest` made of each method's outcome (in the order of `methods`).
/// `digest` lets a large run keep only what it needs of each trial.
///
/// Work is split in pairs of trials (2m, 2m+1), whose shadowing fields come
/// from one complex FFT; `on_trial` is called once per finished trial.
pub fn run<T: Send>(
    world: &World,
    methods: &[Method],
    options: &RunOptions,
    digest: impl Fn(Method, TrialOutcome) -> T + Sync + Send,
    on_trial: impl Fn() + Sync + Send,
) -> Result<Vec<Vec<T>>, Error> {
    let fleet = FleetConfig {
        duration_s: options.duration_s,
        ..world.fleet_config(options.record_trace)
    };
    // Refuse a bad duration before any work, with the flag's name.
    fleet
        .last_step(world.local_planner().sampling_time_s())
        .map_err(|e| Error::Usage(format!("--duration-s: {e}")))?;
    let pairs = options.trials.div_ceil(2);
    let per_pair = fleet_sim::run_trials(0..pairs, |pair| -> Result<Vec<Vec<T>>, Error> {
        let maps = world.radio_map_pair(options.seed, pair)?;
        let mut out = Vec::with_capacity(2);
        for (half, radio) in maps.iter().enumerate() {
            let trial = 2 * pair + half as u64;
            if trial >= options.trials {
                break;
            }
            let mut per_method = Vec::with_capacity(methods.len());
            for &method in methods {
                let outcome = fleet_sim::run_trial(
                    &fleet,
                    &world.grid,
                    radio,
                    world.global_planner(method),
                    world.local_planner(),
                    options.seed,
                    trial,
                )
                .map_err(|e| Error::Usage(e.to_string()))?;
                per_method.push(digest(method, outcome));
            }
            out.push(per_method);
            on_trial();
        }
        Ok(out)
    });
    let mut trials = Vec::with_capacity(options.trials as usize);
    for pair in per_pair {
        trials.extend(pair?);
    }
    Ok(trials)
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

/// One method's totals over a run, in the units a reader compares.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodSummary {
    pub method: &'static str,
    pub trials: u64,
    pub agvs: usize,
    pub duration_s: f64,
    pub mean_se_bps_hz: f64,
    pub tasks_finished: u64,
    pub tasks_abandoned: u64,
    pub tasks_unfinished: u64,
    pub plan_failures: u64,
    pub tasks_finished_per_agv_hour: f64,
    /// (arrival - t0)/τ_t0 over finished tasks (Fig. 3).
    pub normalised_time: Option<Stats>,
    /// Sampling times at which an AGV was nearer than D_hit to an obstacle (4f).
    pub obstacle_violations: u64,
    /// Sampling times at which an AGV was nearer than D_hit to another (4g),
    /// counted per AGV.
    pub agv_violations: u64,
    pub obstacle_violations_per_agv_hour: f64,
    pub agv_violations_per_agv_hour: f64,
    pub distance_m_per_agv_hour: f64,
}

impl MethodSummary {
    pub fn new(method: Method, agvs: usize, duration_s: f64, s: &RunSummary) -> Self {
        let agv_hours = s.trials as f64 * agvs as f64 * duration_s / 3600.0;
        Self {
            method: method.name(),
            trials: s.trials,
            agvs,
            duration_s,
            mean_se_bps_hz: s.mean_se(),
            tasks_finished: s.tasks_finished,
            tasks_abandoned: s.tasks_abandoned,
            tasks_unfinished: s.tasks_unfinished,
            plan_failures: s.plan_failures,
            tasks_finished_per_agv_hour: s.tasks_finished as f64 / agv_hours,
            normalised_time: Stats::of(&s.normalised_times),
            obstacle_violations: s.obstacle_violations,
            agv_violations: s.agv_violations,
            obstacle_violations_per_agv_hour: s.obstacle_violations as f64 / agv_hours,
            agv_violations_per_agv_hour: s.agv_violations as f64 / agv_hours,
            distance_m_per_agv_hour: s.distance_m / agv_hours,
        }
    }
}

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
