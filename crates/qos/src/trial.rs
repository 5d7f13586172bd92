//! A fleet's QoS through a trial, one sampling time at a time, and what a run
//! keeps of it (docs/model.md §5, "QoS"): per class of AGVs, the outage runs,
//! the rates' sum, minimum and histogram to the kbit/s, and Jain's index of
//! the AGVs' mean rates. Every total adds up over trials exactly, so shards
//! merge to the bits of one run.

use std::collections::BTreeMap;
use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::{QosError, RunTally, Runs, Scheduler, jain, rank, rates};

/// A class of AGVs: a contiguous range of AGV indices (classes take the
/// AGVs in index order) with one requirement.
#[derive(Clone, Debug, PartialEq)]
pub struct Class {
    pub agvs: Range<usize>,
    /// R, bit/s.
    pub required_bps: f64,
    /// TS 22.104's survival time, s.
    pub survival_s: f64,
}

/// What a fleet requires and how its stations share their bandwidth.
#[derive(Clone, Debug, PartialEq)]
pub struct Requirement {
    pub scheduler: Scheduler,
    /// B of every station, Hz.
    pub bandwidth_hz: f64,
    /// The classes, which cover the AGVs 0..n between them, in order.
    pub classes: Vec<Class>,
}

impl Requirement {
    /// The number of AGVs the classes cover.
    pub fn agvs(&self) -> usize {
        self.classes.last().map_or(0, |c| c.agvs.end)
    }
}

/// One class's QoS over some trials: every figure of the summary's `qos`
/// block is a function of it ([`ClassTally::p5_mbps`] and the fields).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassTally {
    /// Outage runs (samples are AGV-sampling-times).
    pub runs: RunTally,
    /// Σ r_i(t) in Mbit/s, per trial in time then AGV order, trials added in
    /// trial order.
    pub rate_sum_mbps: f64,
    /// min r_i(t), Mbit/s (+∞ for no samples).
    pub rate_min_mbps: f64,
    /// The rates rounded to the kbit/s, as (kbit/s, count) in increasing
    /// order: the 5th percentile exactly without every sample.
    pub histogram: Vec<(u64, u64)>,
    /// Σ over trials of Jain's index of the class's AGVs' mean rates in the
    /// trial, and the trials counted (a trial whose AGVs all had rate 0 has
    /// no index and is not counted).
    pub jain_sum: f64,
    pub jain_trials: u64,
}

impl Default for ClassTally {
    fn default() -> Self {
        Self {
            runs: RunTally::default(),
            rate_sum_mbps: 0.0,
            rate_min_mbps: f64::INFINITY,
            histogram: Vec::new(),
            jain_sum: 0.0,
            jain_trials: 0,
        }
    }
}

impl ClassTally {
    /// The tally of both sets of trials, `other`'s after this one's.
    pub fn add(&mut self, other: &ClassTally) {
        self.runs.add(&other.runs);
        self.rate_sum_mbps += other.rate_sum_mbps;
        self.rate_min_mbps = self.rate_min_mbps.min(other.rate_min_mbps);
        self.histogram = merge(&self.histogram, &other.histogram);
        self.jain_sum += other.jain_sum;
        self.jain_trials += other.jain_trials;
    }

    /// The nearest-rank 5th percentile of the rates rounded to the kbit/s,
    /// Mbit/s: the rounding of the exact rates' 5th percentile, rounding
    /// being monotone. `None` without samples.
    pub fn p5_mbps(&self) -> Option<f64> {
        let n: u64 = self.histogram.iter().map(|&(_, c)| c).sum();
        if n == 0 {
            return None;
        }
        let r = rank(n, 0.05);
        let mut seen = 0;
        self.histogram.iter().find_map(|&(kbps, c)| {
            seen += c;
            (seen >= r).then_some(kbps as f64 / 1000.0)
        })
    }

    /// The mean rate, Mbit/s (`None` without samples).
    pub fn mean_mbps(&self) -> Option<f64> {
        (self.runs.samples > 0).then(|| self.rate_sum_mbps / self.runs.samples as f64)
    }

    /// The mean of the trials' Jain indices (`None` when no trial had one).
    pub fn jain(&self) -> Option<f64> {
        (self.jain_trials > 0).then(|| self.jain_sum / self.jain_trials as f64)
    }
}

/// A fleet's QoS over some trials: per class its tally, and Jain's index of
/// all the fleet's AGVs, which the classes' tallies do not give.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Δt of the trials, s (runs are counted in sampling times).
    pub sampling_time_s: f64,
    pub classes: Vec<ClassTally>,
    /// Σ over trials of Jain's index of every AGV's mean rate in the trial,
    /// and the trials counted.
    pub fleet_jain_sum: f64,
    pub fleet_jain_trials: u64,
}

impl Tally {
    /// The tally of both sets of trials, `other`'s after this one's.
    pub fn add(&mut self, other: &Tally) {
        if self.classes.is_empty() {
            self.classes = vec![ClassTally::default(); other.classes.len()];
            self.sampling_time_s = other.sampling_time_s;
        }
        for (a, b) in self.classes.iter_mut().zip(&other.classes) {
            a.add(b);
        }
        self.fleet_jain_sum += other.fleet_jain_sum;
        self.fleet_jain_trials += other.fleet_jain_trials;
    }

    /// The whole fleet as one class: the classes' tallies added in class
    /// order, with the fleet's own Jain index.
    pub fn fleet(&self) -> ClassTally {
        let mut all = ClassTally::default();
        for c in &self.classes {
            all.add(c);
        }
        all.jain_sum = self.fleet_jain_sum;
        all.jain_trials = self.fleet_jain_trials;
        all
    }
}

/// Two sorted histograms as one.
fn merge(a: &[(u64, u64)], b: &[(u64, u64)]) -> Vec<(u64, u64)> {
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(&(ka, ca)), Some(&(kb, cb))) if ka == kb => {
                out.push((ka, ca + cb));
                i += 1;
                j += 1;
            }
            (Some(&x), Some(&(kb, _))) if x.0 < kb => {
                out.push(x);
                i += 1;
            }
            (Some(_), Some(&y)) | (None, Some(&y)) => {
                out.push(y);
                j += 1;
            }
            (Some(&x), None) => {
                out.push(x);
                i += 1;
            }
            (None, None) => break,
        }
    }
    out
}

/// A rate in Mbit/s to the kbit/s (rates are finite and not negative).
fn kbps(rate_mbps: f64) -> u64 {
    (rate_mbps * 1000.0).round() as u64
}

/// One class's running sums in a trial.
#[derive(Clone, Debug)]
struct Running {
    runs: Runs,
    rate_sum_mbps: f64,
    rate_min_mbps: f64,
    histogram: BTreeMap<u64, u64>,
}

/// The QoS of one trial, fed one sampling time at a time.
#[derive(Clone, Debug)]
pub struct TrialQos<'a> {
    requirement: &'a Requirement,
    /// R_i per AGV, bit/s.
    required: Vec<f64>,
    classes: Vec<Running>,
    /// Per AGV, Σ_t r_i(t) in Mbit/s, for its mean rate in Jain's index.
    agv_sum_mbps: Vec<f64>,
    order: Vec<usize>,
    rates_bps: Vec<f64>,
    rates_mbps: Vec<f64>,
    outage: Vec<bool>,
    dt_s: f64,
    /// Sampling times stepped.
    steps: u64,
}

impl<'a> TrialQos<'a> {
    /// A trial of `requirement`'s AGVs sampled every `dt_s`.
    pub fn new(requirement: &'a Requirement, dt_s: f64) -> Self {
        let n = requirement.agvs();
        let mut required = vec![0.0; n];
        let classes = (requirement.classes.iter())
            .map(|c| {
                required[c.agvs.clone()].fill(c.required_bps);
                Running {
                    runs: Runs::new(&vec![c.survival_s; c.agvs.len()], dt_s),
                    rate_sum_mbps: 0.0,
                    rate_min_mbps: f64::INFINITY,
                    histogram: BTreeMap::new(),
                }
            })
            .collect();
        Self {
            requirement,
            required,
            classes,
            agv_sum_mbps: vec![0.0; n],
            order: Vec::with_capacity(n),
            rates_bps: vec![0.0; n],
            rates_mbps: vec![0.0; n],
            outage: vec![false; n],
            dt_s,
            steps: 0,
        }
    }

    /// One sampling time: `se[i]` and `serving[i]` are AGV i's SE and
    /// station. Returns each AGV's rate in Mbit/s and whether it is in
    /// outage (r_i < R_i), for the trace.
    ///
    /// # Errors
    /// What [`rates`] refuses.
    pub fn step(&mut self, se: &[f64], serving: &[u32]) -> Result<(&[f64], &[bool]), QosError> {
        let r = self.requirement;
        rates(
            r.scheduler,
            r.bandwidth_hz,
            se,
            serving,
            &self.required,
            &mut self.order,
            &mut self.rates_bps,
        )?;
        self.steps += 1;
        for i in 0..self.rates_bps.len() {
            self.rates_mbps[i] = self.rates_bps[i] / 1e6;
            self.outage[i] = self.rates_bps[i] < self.required[i];
            self.agv_sum_mbps[i] += self.rates_mbps[i];
        }
        for (class, running) in r.classes.iter().zip(&mut self.classes) {
            let range = class.agvs.clone();
            running.runs.step(&self.outage[range.clone()]);
            for &rate in &self.rates_mbps[range] {
                running.rate_sum_mbps += rate;
                running.rate_min_mbps = running.rate_min_mbps.min(rate);
                *running.histogram.entry(kbps(rate)).or_default() += 1;
            }
        }
        Ok((&self.rates_mbps, &self.outage))
    }

    /// The trial's tally.
    pub fn finish(self) -> Tally {
        let r = self.requirement;
        // Each AGV's mean rate over the trial.
        let steps = self.steps.max(1) as f64;
        let means: Vec<f64> = self.agv_sum_mbps.iter().map(|s| s / steps).collect();
        let fleet_jain = jain(&means);
        let classes = (r.classes.iter().zip(self.classes))
            .map(|(class, running)| {
                let jain = jain(&means[class.agvs.clone()]);
                ClassTally {
                    runs: running.runs.finish(),
                    rate_sum_mbps: running.rate_sum_mbps,
                    rate_min_mbps: running.rate_min_mbps,
                    histogram: running.histogram.into_iter().collect(),
                    jain_sum: jain.unwrap_or(0.0),
                    jain_trials: u64::from(jain.is_some()),
                }
            })
            .collect();
        Tally {
            sampling_time_s: self.dt_s,
            classes,
            fleet_jain_sum: fleet_jain.unwrap_or(0.0),
            fleet_jain_trials: u64::from(fleet_jain.is_some()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_classes() -> Requirement {
        Requirement {
            scheduler: Scheduler::EqualShare,
            bandwidth_hz: 100e6,
            classes: vec![
                Class {
                    agvs: 0..2,
                    required_bps: 300e6,
                    survival_s: 1.0,
                },
                Class {
                    agvs: 2..3,
                    required_bps: 100e6,
                    survival_s: 0.0,
                },
            ],
        }
    }

    #[test]
    fn a_trial_by_hand() {
        // Three AGVs on one station (N = 3), SE 6, 9, 3 then 12, 3, 3:
        // rates B/3·SE = 200, 300, 100 then 400, 100, 100 Mbit/s.
        let req = two_classes();
        let mut t = TrialQos::new(&req, 1.0);
        let (rates, outage) = t.step(&[6.0, 9.0, 3.0], &[0, 0, 0]).unwrap();
        assert_eq!(rates, &[200.0, 300.0, 100.0]);
        assert_eq!(outage, &[true, false, false]);
        let (_, outage) = t.step(&[12.0, 3.0, 3.0], &[0, 0, 0]).unwrap();
        assert_eq!(outage, &[false, true, false]);
        let tally = t.finish();
        let tallies = &tally.classes;
        let a = &tallies[0];
        assert_eq!(
            a.runs,
            RunTally {
                samples: 4,
                outage_samples: 2,
                events: 2,
                longest: 1,
                beyond_survival: 0,
            }
        );
        assert_eq!(a.rate_sum_mbps, 200.0 + 300.0 + 400.0 + 100.0);
        assert_eq!(a.rate_min_mbps, 100.0);
        assert_eq!(
            a.histogram,
            vec![(100_000, 1), (200_000, 1), (300_000, 1), (400_000, 1)]
        );
        // Mean rates 300 and 200: (500)² / (2·(300² + 200²)).
        assert_eq!(a.jain_sum, 250_000.0 / 260_000.0);
        // rank ceil(0.05·4) = 1: the smallest.
        assert_eq!(a.p5_mbps(), Some(100.0));
        let b = &tallies[1];
        assert_eq!(b.runs.outage_samples, 0);
        assert_eq!(b.jain_sum, 1.0);
        // The fleet: means 300, 200, 100 over all three AGVs.
        let fleet = tally.fleet();
        assert_eq!(fleet.runs.samples, 6);
        assert_eq!(fleet.jain(), Some(600.0 * 600.0 / (3.0 * 140_000.0)));
        assert_eq!(fleet.rate_min_mbps, 100.0);
    }

    #[test]
    fn tallies_add_up_to_the_pooled_percentile() {
        // Two "trials" whose low rates all sit in the second: a pooled rank
        // reaches into it, as merging the histograms must.
        let req = Requirement {
            classes: vec![Class {
                agvs: 0..1,
                required_bps: 0.0,
                survival_s: 0.0,
            }],
            ..two_classes()
        };
        let mut all = Vec::new();
        let mut total = ClassTally::default();
        for low in [false, true] {
            let mut t = TrialQos::new(&req, 1.0);
            for k in 0..20 {
                let se = if low {
                    0.001 * f64::from(k)
                } else {
                    5.0 + f64::from(k)
                };
                let (r, _) = t.step(&[se], &[0]).unwrap();
                all.push(r[0]);
            }
            total.add(&t.finish().classes[0]);
        }
        let mut rounded: Vec<f64> = all.iter().map(|&r| kbps(r) as f64 / 1000.0).collect();
        assert_eq!(total.p5_mbps(), crate::nearest_rank(&mut rounded, 0.05));
        // rank ceil(0.05·40) = 2: the second smallest of the low trial,
        // 0.001 · 100 Mbit/s = 0.1 Mbit/s.
        assert_eq!(total.p5_mbps(), Some(0.1));
        assert_eq!(total.runs.samples, 40);
        assert_eq!(total.jain_trials, 2);
    }

    #[test]
    fn histograms_merge_in_order() {
        let a = [(1, 2), (5, 1), (9, 1)];
        let b = [(0, 1), (5, 3), (10, 2)];
        assert_eq!(merge(&a, &b), vec![(0, 1), (1, 2), (5, 4), (9, 1), (10, 2)]);
        assert_eq!(merge(&[], &b), b.to_vec());
        assert_eq!(merge(&a, &[]), a.to_vec());
    }
}

#[cfg(test)]
mod merge_props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn merging_is_adding_counts(
            a in proptest::collection::btree_map(0u64..40, 1u64..5, 0..20),
            b in proptest::collection::btree_map(0u64..40, 1u64..5, 0..20),
        ) {
            let mut sum = a.clone();
            for (k, c) in &b {
                *sum.entry(*k).or_default() += c;
            }
            let va: Vec<(u64, u64)> = a.into_iter().collect();
            let vb: Vec<(u64, u64)> = b.into_iter().collect();
            prop_assert_eq!(merge(&va, &vb), sum.into_iter().collect::<Vec<_>>());
        }
    }
}
