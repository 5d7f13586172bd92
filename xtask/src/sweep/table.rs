//! What a finished sweep is, one row per point and method, and its CSV:
//! what the sweep writes and its figure draws.

use crate::csv::field;
use crate::figures::GainEstimate;
use qosnav::Method;
use qosnav::experiment::MethodSummary;
use std::fmt::Write;

/// One method at one point of the sweep.
pub struct Row {
    pub point: usize,
    pub values: Vec<String>,
    pub method: Method,
    pub summary: MethodSummary,
    /// The paired gain over the benchmark; `None` on the benchmark's own rows.
    pub gain: Option<GainEstimate>,
    pub benchmark_from: usize,
}

/// The finished sweep: its axes and one row per point and method.
pub struct Sweep {
    pub paths: Vec<String>,
    pub benchmark: Method,
    pub rows: Vec<Row>,
}

impl Sweep {
    pub fn csv(&self) -> String {
        let mut s = String::new();
        for p in &self.paths {
            s += &field(p);
            s += ",";
        }
        s += "method,coordination,trials,duration_s,agvs,mean_se_bps_hz,tasks_finished_per_agv_hour,\
              obstacle_violations_per_agv_hour,agv_violations_per_agv_hour,obstacle_violations_substep,\
              agv_violations_substep,median_normalised_time,se_gain_percent,se_gain_ci95_low,\
              se_gain_ci95_high,";
        let qos = self.rows.iter().any(|r| r.summary.qos.is_some());
        let _ = write!(s, "{}_from_point", self.benchmark.name);
        // The fleet's QoS figures (docs/model.md §5, "QoS") when the
        // scenario states a requirement.
        s += if qos {
            ",qos_outage_fraction,qos_outages_beyond_survival,qos_rate_p5_mbps,qos_rate_mean_mbps,qos_jain_fairness\n"
        } else {
            "\n"
        };
        for r in &self.rows {
            let m = &r.summary;
            let median = m.normalised_time.as_ref().map_or(f64::NAN, |t| t.median);
            let (g, lo, hi) = r.gain.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |g| {
                (g.estimate, g.ci95_low, g.ci95_high)
            });
            for v in &r.values {
                s += &field(v);
                s += ",";
            }
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                m.method,
                m.coordination,
                m.trials,
                m.duration_s,
                m.agvs,
                m.mean_se_bps_hz,
                m.tasks_finished_per_agv_hour,
                m.obstacle_violations_per_agv_hour,
                m.agv_violations_per_agv_hour,
                m.obstacle_violations_substep,
                m.agv_violations_substep,
                median,
                g,
                lo,
                hi,
                r.benchmark_from
            );
            if qos {
                let n = |v: Option<f64>| v.unwrap_or(f64::NAN);
                match &m.qos {
                    Some(q) => {
                        let f = &q.fleet;
                        let _ = write!(
                            s,
                            ",{},{},{},{},{}",
                            n(f.outage_fraction),
                            f.outages_beyond_survival,
                            n(f.rate_p5_mbps),
                            n(f.rate_mean_mbps),
                            n(f.jain_fairness)
                        );
                    }
                    None => s += ",,,,,",
                }
            }
            s += "\n";
        }
        s
    }
}
