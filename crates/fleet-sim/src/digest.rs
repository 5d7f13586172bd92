//! What a run keeps of its trials: each trial's digest, and their totals in
//! trial order (docs/model.md §6, "Flat memory"). Built on the metric list
//! ([`crate::with_trial_metrics!`]), which is built on [`TrialOutcome`].

use crate::metrics::TrialMetrics;
use crate::outcome::TrialOutcome;
use serde::{Deserialize, Serialize};

/// What a run keeps of one trial once it is over: every total its summaries
/// and figures need, without the per-AGV series, so that a run's memory does
/// not grow with AGVs x duration x trials (docs/model.md §6, "Flat memory").
/// Its size is the trial's sampling times plus its finished tasks, in f64.
/// A shard's records store it through serde (§6, "Shards"), so every field
/// is there without a list of its own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialDigest {
    pub trial: u64,
    /// Δt of the trial.
    pub sampling_time_s: f64,
    /// Every metric of [`crate::with_trial_metrics!`] for this trial.
    pub metrics: TrialMetrics,
    /// [`TrialOutcome::normalised_times`], in task order.
    pub normalised_times: Vec<f64>,
    /// [`TrialOutcome::running_average_se`].
    pub running_average_se: Vec<f64>,
    /// [`TrialOutcome::qos`]: per class, of the size of its rates' distinct
    /// kbit/s values, not of the samples.
    pub qos: Option<qos::Tally>,
}

impl TrialDigest {
    pub fn of(o: &TrialOutcome) -> Self {
        Self {
            trial: o.trial,
            sampling_time_s: o.sampling_time_s,
            metrics: TrialMetrics::of(o),
            normalised_times: o.normalised_times().collect(),
            running_average_se: o.running_average_se(),
            qos: o.qos.clone(),
        }
    }

    /// [`TrialOutcome::mean_se`], bit for bit.
    pub fn mean_se(&self) -> f64 {
        self.metrics.se_sum / self.metrics.se_samples as f64
    }
}

/// Totals over the trials of a run, added one trial at a time in trial order
/// (the order fixes the float sums, so a run's summary is reproducible).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// Trials added.
    pub trials: u64,
    /// Every metric of [`crate::with_trial_metrics!`] combined over the
    /// trials: counts and distances summed, separation minima the smallest.
    pub metrics: TrialMetrics,
    /// Normalised times of every finished task, trial by trial (Fig. 3).
    pub normalised_times: Vec<f64>,
    /// The QoS tallies of the trials added, in trial order (docs/model.md
    /// §5, "QoS"); `None` without a requirement.
    pub qos: Option<qos::Tally>,
    running_sum: Vec<f64>,
    running_trials: Vec<u64>,
}

impl RunSummary {
    /// An empty summary.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the next trial.
    pub fn add(&mut self, outcome: &TrialOutcome) {
        self.add_digest(&TrialDigest::of(outcome));
    }

    /// Adds the next trial from what a run keeps of it: the same sums in the
    /// same order as [`RunSummary::add`], so both give bit-identical totals.
    pub fn add_digest(&mut self, d: &TrialDigest) {
        self.trials += 1;
        self.metrics.add(&d.metrics);
        self.normalised_times.extend_from_slice(&d.normalised_times);
        if let Some(trial) = &d.qos {
            self.qos.get_or_insert_with(qos::Tally::default).add(trial);
        }
        let series = &d.running_average_se;
        if self.running_sum.len() < series.len() {
            self.running_sum.resize(series.len(), 0.0);
            self.running_trials.resize(series.len(), 0);
        }
        for ((sum, n), x) in self
            .running_sum
            .iter_mut()
            .zip(&mut self.running_trials)
            .zip(series)
        {
            *sum += x;
            *n += 1;
        }
    }

    /// Mean SE over every AGV, sampling time and trial.
    pub fn mean_se(&self) -> f64 {
        self.metrics.se_sum / self.metrics.se_samples as f64
    }

    /// Fig. 4: per step, the mean over trials of each trial's
    /// [`TrialOutcome::running_average_se`] (over the trials that reach it).
    pub fn running_average_se(&self) -> Vec<f64> {
        self.running_sum
            .iter()
            .zip(&self.running_trials)
            .map(|(s, &n)| s / n as f64)
            .collect()
    }
}

impl FromIterator<TrialOutcome> for RunSummary {
    fn from_iter<I: IntoIterator<Item = TrialOutcome>>(iter: I) -> Self {
        let mut summary = Self::new();
        for outcome in iter {
            summary.add(&outcome);
        }
        summary
    }
}

impl<'a> FromIterator<&'a TrialOutcome> for RunSummary {
    fn from_iter<I: IntoIterator<Item = &'a TrialOutcome>>(iter: I) -> Self {
        let mut summary = Self::new();
        for outcome in iter {
            summary.add(outcome);
        }
        summary
    }
}
