//! The numbers behind the figures: pure functions of the trial outcomes.

use qosnav::Method;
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
    /// Per method, in the experiment's order, its CDF at each `x`.
    pub curves: Vec<(Method, Vec<f64>)>,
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
    /// The figure of each method's normalised task times.
    pub fn new<'a>(times: impl IntoIterator<Item = (Method, &'a [f64])>) -> Self {
        let x: Vec<f64> = (0..=FIG3_STEPS)
            .map(|k| FIG3_MAX * k as f64 / FIG3_STEPS as f64)
            .collect();
        let curves = times
            .into_iter()
            .map(|(m, v)| {
                let mut sorted = v.to_vec();
                sorted.sort_by(f64::total_cmp);
                (m, x.iter().map(|&x| cdf(&sorted, x)).collect())
            })
            .collect();
        Self { x, curves }
    }

    /// One column per method, `cdf_<name>`, after the normalised time.
    pub fn csv(&self) -> String {
        let mut s = String::from("normalised_time");
        for (m, _) in &self.curves {
            let _ = write!(s, ",cdf_{}", m.name);
        }
        s.push('\n');
        for (k, x) in self.x.iter().enumerate() {
            let _ = write!(s, "{x}");
            for (_, c) in &self.curves {
                let _ = write!(s, ",{}", c[k]);
            }
            s.push('\n');
        }
        s
    }
}

/// Fig. 4: per sampling time, the mean over trials of each trial's running
/// average SE per AGV, with a 95 % band across trials.
pub struct Fig4 {
    pub t_s: Vec<f64>,
    /// Per method, in the experiment's order, (mean, half-width of the 95 %
    /// interval) per sampling time.
    pub bands: Vec<(Method, Vec<(f64, f64)>)>,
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
    /// The figure of each method's band, whose trials step by `dt`; the
    /// time axis is the first band's.
    pub fn new<'a>(dt: f64, bands: impl IntoIterator<Item = (Method, &'a Band)>) -> Self {
        let bands: Vec<(Method, Vec<(f64, f64)>)> =
            bands.into_iter().map(|(m, b)| (m, b.get())).collect();
        let steps = bands.first().map_or(0, |(_, b)| b.len());
        Self {
            t_s: (0..steps).map(|k| k as f64 * dt).collect(),
            bands,
        }
    }

    /// Three columns per method after the time: `se_<name>` and its
    /// interval's ends.
    pub fn csv(&self) -> String {
        let mut s = String::from("t_s");
        for (m, _) in &self.bands {
            let n = m.name;
            let _ = write!(s, ",se_{n},se_{n}_ci95_low,se_{n}_ci95_high");
        }
        s.push('\n');
        for (k, t) in self.t_s.iter().enumerate() {
            let _ = write!(s, "{t}");
            for (_, band) in &self.bands {
                let (m, h) = band[k];
                let _ = write!(s, ",{},{},{}", m, m - h, m + h);
            }
            s.push('\n');
        }
        s
    }
}

/// The SE gain of a method over the benchmark ([`Method::BENCHMARK`]), in %:
/// 100·(mean SE_method / mean SE_benchmark - 1), with a 95 % interval from the
/// paired per-trial differences (both methods of a trial share the radio map
/// and the task draws). The field names are the paper's pair's, which the
/// outputs keep.
#[derive(Clone, Debug, Serialize)]
pub struct GainEstimate {
    pub estimate: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    pub paired_trials: usize,
    /// Trials in which the method had the higher mean SE.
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
    /// Adds the next trial's mean SE of the method and of the benchmark.
    pub fn push(&mut self, method: f64, benchmark: f64) {
        self.diff.push(method - benchmark);
        self.base.push(benchmark);
        self.better += usize::from(method > benchmark);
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

/// A paired difference of a per-trial figure, the method's less the
/// benchmark's, with its 95 % interval (docs/model.md §5, "QoS").
#[derive(Clone, Debug, Serialize)]
pub struct Difference {
    pub mean: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    pub paired_trials: usize,
    /// Trials in which the method's figure was the lower.
    pub trials_method_lower: usize,
}

/// [`Difference`] as the trials come.
#[derive(Clone, Debug, Default)]
pub struct Paired {
    diff: MeanCi,
    lower: usize,
}

impl Paired {
    /// Adds the next trial's figure of the method and of the benchmark.
    pub fn push(&mut self, method: f64, benchmark: f64) {
        self.diff.push(method - benchmark);
        self.lower += usize::from(method < benchmark);
    }

    pub fn estimate(&self) -> Difference {
        let (mean, half, n) = self.diff.get();
        Difference {
            mean,
            ci95_low: mean - half,
            ci95_high: mean + half,
            paired_trials: n,
            trials_method_lower: self.lower,
        }
    }
}

impl GainEstimate {
    /// The gain of a method over the benchmark from each trial's mean SE of
    /// both, in trial order.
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
        let f = Fig3::new([
            (Method::PROPOSED, &[1.0, 2.0][..]),
            (Method::ASTAR, &[0.5][..]),
        ]);
        assert_eq!(f.x.len(), FIG3_STEPS + 1);
        assert_eq!(f.curves[0].1[200], 0.5);
        assert_eq!(f.curves[1].1[100], 1.0);
    }

    /// A method more is a column more, in the order given: nothing in the
    /// figures counts the methods.
    #[test]
    fn every_method_gets_its_columns() {
        let third = Method {
            name: "third",
            ..Method::PROPOSED
        };
        let f = Fig3::new([
            (Method::PROPOSED, &[1.0][..]),
            (Method::ASTAR, &[1.0][..]),
            (third, &[1.0][..]),
        ]);
        let csv = f.csv();
        let header = csv.lines().next().unwrap_or_default();
        assert_eq!(header, "normalised_time,cdf_proposed,cdf_astar,cdf_third");
        let mut band = Band::default();
        band.push(&[1.0, 2.0]);
        let f = Fig4::new(0.5, [(Method::ASTAR, &band), (third, &band)]);
        let csv = f.csv();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some(
                "t_s,se_astar,se_astar_ci95_low,se_astar_ci95_high,se_third,se_third_ci95_low,se_third_ci95_high"
            )
        );
        assert_eq!(lines.next(), Some("0,1,NaN,NaN,1,NaN,NaN"));
        assert_eq!(f.t_s, [0.0, 0.5]);
    }

    #[test]
    fn mean_ci_matches_the_textbook() {
        let (m, h, n) = mean_ci([1.0, 2.0, 3.0, 4.0].into_iter());
        assert_eq!((m, n), (2.5, 4));
        // sd = sqrt(5/3); half-width = 1.96 sd / 2.
        assert!((h - Z95 * (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-12);
    }
}
