//! The numbers behind the figures: pure functions of the trial outcomes.

use serde::Serialize;
use std::fmt::Write;

/// z of a two-sided 95 % normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// A mean and its 95 % normal interval over trials, updated one trial at a
/// time in trial order (Welford's update: one pass, no cancellation in the
/// variance), so a run need not keep the values (docs/model.md §6).
#[derive(Clone, Copy, Debug, Default)]
pub struct MeanCi {
    n: usize,
    mean: f64,
    m2: f64,
}

impl MeanCi {
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Mean, half-width of the interval (NaN below two values), count.
    pub fn get(&self) -> (f64, f64, usize) {
        let n = self.n;
        let half = if n > 1 {
            Z95 * (self.m2 / (n - 1) as f64).sqrt() / (n as f64).sqrt()
        } else {
            f64::NAN
        };
        (self.mean, half, n)
    }
}

/// Mean and the half-width of its 95 % normal interval, over trials.
#[cfg(test)]
fn mean_ci(values: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let mut m = MeanCi::default();
    values.for_each(|x| m.push(x));
    m.get()
}

/// Fig. 3: the empirical CDF of the normalised task times of each method,
/// on a fixed grid of normalised times.
pub struct Fig3 {
    pub x: Vec<f64>,
    pub proposed: Vec<f64>,
    pub astar: Vec<f64>,
}

/// The grid of Fig. 3: 0 to 3 τ in steps of 0.005 τ.
const FIG3_MAX: f64 = 3.0;
const FIG3_STEPS: usize = 600;

fn cdf(sorted: &[f64], x: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted.partition_point(|&v| v <= x) as f64 / sorted.len() as f64
}

impl Fig3 {
    pub fn new(proposed: &[f64], astar: &[f64]) -> Self {
        let sorted = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v
        };
        let (p, a) = (sorted(proposed), sorted(astar));
        let x: Vec<f64> = (0..=FIG3_STEPS)
            .map(|k| FIG3_MAX * k as f64 / FIG3_STEPS as f64)
            .collect();
        Self {
            proposed: x.iter().map(|&x| cdf(&p, x)).collect(),
            astar: x.iter().map(|&x| cdf(&a, x)).collect(),
            x,
        }
    }

    pub fn csv(&self) -> String {
        let mut s = String::from("normalised_time,cdf_proposed,cdf_astar\n");
        for k in 0..self.x.len() {
            let _ = writeln!(s, "{},{},{}", self.x[k], self.proposed[k], self.astar[k]);
        }
        s
    }
}

/// Fig. 4: per sampling time, the mean over trials of each trial's running
/// average SE per AGV, with a 95 % band across trials.
pub struct Fig4 {
    pub t_s: Vec<f64>,
    /// (mean, half-width of the 95 % interval) per sampling time.
    pub proposed: Vec<(f64, f64)>,
    pub astar: Vec<(f64, f64)>,
}

/// Fig. 4 of one method as the trials come: per sampling time, the mean and
/// interval of the trials' running averages. Memory is one [`MeanCi`] per
/// sampling time, whatever the number of trials.
#[derive(Clone, Debug, Default)]
pub struct Band {
    steps: Option<Vec<MeanCi>>,
}

impl Band {
    /// Adds the next trial's running average SE.
    pub fn push(&mut self, series: &[f64]) {
        let steps = self
            .steps
            .get_or_insert_with(|| vec![MeanCi::default(); series.len()]);
        // Only the sampling times every trial reaches are drawn.
        steps.truncate(series.len());
        for (m, &x) in steps.iter_mut().zip(series) {
            m.push(x);
        }
    }

    fn get(&self) -> Vec<(f64, f64)> {
        self.steps
            .iter()
            .flatten()
            .map(|m| {
                let (mean, half, _) = m.get();
                (mean, half)
            })
            .collect()
    }
}

impl Fig4 {
    /// The figure of two bands whose trials step by `dt`.
    pub fn new(dt: f64, proposed: &Band, astar: &Band) -> Self {
        let (p, a) = (proposed.get(), astar.get());
        Self {
            t_s: (0..p.len()).map(|k| k as f64 * dt).collect(),
            proposed: p,
            astar: a,
        }
    }

    pub fn csv(&self) -> String {
        let mut s = String::from(
            "t_s,se_proposed,se_proposed_ci95_low,se_proposed_ci95_high,se_astar,se_astar_ci95_low,se_astar_ci95_high\n",
        );
        for k in 0..self.t_s.len() {
            let (p, ph) = self.proposed[k];
            let (a, ah) = self.astar[k];
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{}",
                self.t_s[k],
                p,
                p - ph,
                p + ph,
                a,
                a - ah,
                a + ah
            );
        }
        s
    }
}

/// The SE gain of proposed over A*, in %: 100·(mean SE_proposed / mean SE_A* - 1),
/// with a 95 % interval from the paired per-trial differences (both methods of
/// a trial share the radio map and the task draws).
#[derive(Clone, Debug, Serialize)]
pub struct GainEstimate {
    pub estimate: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    pub paired_trials: usize,
    /// Trials in which proposed had the higher mean SE.
    pub trials_proposed_better: usize,
    pub how: &'static str,
}

/// The paired gain as the trials come (see [`GainEstimate`]).
#[derive(Clone, Debug, Default)]
pub struct Gain {
    diff: MeanCi,
    base: MeanCi,
    better: usize,
}

impl Gain {
    /// Adds the next trial's mean SE of proposed and of A*.
    pub fn push(&mut self, proposed: f64, astar: f64) {
        self.diff.push(proposed - astar);
        self.base.push(astar);
        self.better += usize::from(proposed > astar);
    }

    pub fn estimate(&self) -> GainEstimate {
        let (diff, half, n) = self.diff.get();
        let (base, _, _) = self.base.get();
        GainEstimate {
            estimate: 100.0 * diff / base,
            ci95_low: 100.0 * (diff - half) / base,
            ci95_high: 100.0 * (diff + half) / base,
            paired_trials: n,
            trials_proposed_better: self.better,
            how: "100 * mean(d) / mean(SE_astar), d = per-trial mean SE difference; CI = mean(d) +- 1.96 sd(d)/sqrt(n), scaled by the same mean",
        }
    }
}

impl GainEstimate {
    /// The gain of proposed over A* from each trial's mean SE of both, in
    /// trial order.
    pub fn paired(pairs: impl IntoIterator<Item = (f64, f64)>) -> Self {
        let mut g = Gain::default();
        for (p, a) in pairs {
            g.push(p, a);
        }
        g.estimate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdf_counts_values_up_to_x() {
        let v = [0.5, 1.0, 1.0, 2.0];
        assert_eq!(cdf(&v, 0.0), 0.0);
        assert_eq!(cdf(&v, 1.0), 0.75);
        assert_eq!(cdf(&v, 5.0), 1.0);
        let f = Fig3::new(&[1.0, 2.0], &[0.5]);
        assert_eq!(f.x.len(), FIG3_STEPS + 1);
        assert_eq!(f.proposed[200], 0.5);
        assert_eq!(f.astar[100], 1.0);
    }

    #[test]
    fn mean_ci_matches_the_textbook() {
        let (m, h, n) = mean_ci([1.0, 2.0, 3.0, 4.0].into_iter());
        assert_eq!((m, n), (2.5, 4));
        // sd = sqrt(5/3); half-width = 1.96 sd / 2.
        assert!((h - Z95 * (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-12);
    }
}
