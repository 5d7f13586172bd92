//! The per-trial metrics, declared once (docs/model.md §6, "Flat memory"):
//! each with its type, how it is taken from a [`TrialOutcome`], how the
//! trials of a run combine it, and where the summaries report it.
//!
//! [`with_trial_metrics!`] hands the list to a macro of its caller. Here it
//! makes [`TrialMetrics`], which a [`crate::TrialDigest`] keeps of a trial
//! and a [`crate::RunSummary`] adds up; the qosnav façade makes its summary
//! JSON from the same list, and a shard's records store the digest through
//! serde, so a new metric is one line below and nothing else.

use crate::outcome::TrialOutcome;
use serde::{Deserialize, Serialize};

/// Calls `$then! { ... }` with the list of per-trial metrics.
///
/// The list is in sections, always these four and in this order: `se`,
/// `tasks`, `violations` (at sampling times), `separation` (at sub-step
/// instants, docs/model.md §5). A metric is
///
/// ```text
/// /// docs
/// name: type = combine(|o: &TrialOutcome| value) => { reports };
/// ```
///
/// * `combine` is `sum` (trials add up in trial order, which fixes the float
///   sums) or `min` (the smallest over the trials, +∞ before any);
/// * `reports` are any of, in this order, each with a trailing comma:
///   `total: field,` (the run's total in the method summary),
///   `per_agv_hour: field,` (the total per AGV-hour of the run, in the
///   method summary after the section's totals), `per_trial: field,` (the
///   trial's value in the per-trial rows of `qosnav simulate`).
///
/// The summaries list their fields in list order, so a metric added at the
/// end of its section appears after the ones before it.
#[macro_export]
macro_rules! with_trial_metrics {
    ($then:ident) => {
        $then! {
            se {
                /// Σ of SE over every AGV and sampling time (AGV outer, time
                /// inner): the numerator of the mean SE.
                se_sum: f64 = sum(|o| o.se.iter().flatten().sum::<f64>()) => {};
                /// AGV-sampling times: the denominator of the mean SE.
                se_samples: u64 = sum(|o| o.se.iter().map(|s| s.len() as u64).sum::<u64>()) => {};
            }
            tasks {
                /// Tasks that arrived.
                tasks_finished: u64 = sum(|o| o.tasks_finished()) => {
                    total: tasks_finished,
                    per_agv_hour: tasks_finished_per_agv_hour,
                    per_trial: tasks_finished,
                };
                /// Tasks abandoned after `abandon_factor`·τ_t0.
                tasks_abandoned: u64 = sum(|o| o.tasks_abandoned()) => {
                    total: tasks_abandoned,
                    per_trial: tasks_abandoned,
                };
                /// Tasks still open at the end of the trial.
                tasks_unfinished: u64 = sum(|o| o.tasks_unfinished()) => {
                    total: tasks_unfinished,
                    per_trial: tasks_unfinished,
                };
                /// Tasks the global planner refused.
                plan_failures: u64 = sum(|o| o.plan_failures()) => {
                    total: plan_failures,
                    per_trial: plan_failures,
                };
                /// AGV-sampling times a coordinated AGV waited for a
                /// conflict-free plan.
                plan_waits: u64 = sum(|o| o.plan_waits) => { total: plan_waits, };
                /// Plans a coordinated AGV made again after leaving its plan.
                replans: u64 = sum(|o| o.replans) => { total: replans, };
                /// AGV-seconds held back by admission before a task
                /// (docs/model.md §5, "Admission").
                held_s: f64 = sum(|o| o.held_s) => {
                    total: held_s,
                    per_agv_hour: held_s_per_agv_hour,
                    per_trial: held_s,
                };
            }
            violations {
                /// Sampling times at which an AGV was nearer than D_hit to an
                /// obstacle (4f).
                obstacle_violations: u64 = sum(|o| o.obstacle_violations) => {
                    total: obstacle_violations,
                    per_agv_hour: obstacle_violations_per_agv_hour,
                    per_trial: obstacle_violations,
                };
                /// Sampling times at which an AGV was nearer than D_hit to
                /// another (4g), counted per AGV.
                agv_violations: u64 = sum(|o| o.agv_violations) => {
                    total: agv_violations,
                    per_agv_hour: agv_violations_per_agv_hour,
                    per_trial: agv_violations,
                };
            }
            separation {
                /// The (4f) count at every sub-step instant along the exact
                /// arcs (docs/model.md §5, "Separation between sampling times").
                obstacle_violations_substep: u64 =
                    sum(|o| o.separation.obstacle_violations_substep) => {
                    total: obstacle_violations_substep,
                    per_trial: obstacle_violations_substep,
                };
                /// The (4g) count at every sub-step instant.
                agv_violations_substep: u64 = sum(|o| o.separation.agv_violations_substep) => {
                    total: agv_violations_substep,
                    per_trial: agv_violations_substep,
                };
                /// The smallest AGV-AGV distance over every sub-step instant;
                /// +∞ (`null` in JSON) without a pair.
                min_agv_distance_m: f64 = min(|o| o.separation.min_agv_distance_m) => {
                    total: min_agv_distance_m,
                    per_trial: min_agv_distance_m,
                };
                /// The smallest AGV-obstacle distance over every sub-step
                /// instant; +∞ (`null` in JSON) without an obstacle.
                min_obstacle_distance_m: f64 = min(|o| o.separation.min_obstacle_distance_m) => {
                    total: min_obstacle_distance_m,
                    per_trial: min_obstacle_distance_m,
                };
                /// Path length of every AGV, summed in AGV order.
                distance_m: f64 = sum(|o| o.distance_m.iter().sum::<f64>()) => {
                    per_agv_hour: distance_m_per_agv_hour,
                    per_trial: distance_m,
                };
            }
        }
    };
}

/// A metric's value as the float its per-AGV-hour rate divides.
pub trait MetricValue: Copy {
    /// The sum before any trial.
    const ZERO: Self;
    fn as_f64(self) -> f64;
}

impl MetricValue for u64 {
    const ZERO: Self = 0;
    fn as_f64(self) -> f64 {
        self as f64
    }
}

impl MetricValue for f64 {
    const ZERO: Self = 0.0;
    fn as_f64(self) -> f64 {
        self
    }
}

/// How trials combine a metric: its value before any trial, and the step.
macro_rules! combine {
    (empty sum $ty:ty) => {
        <$ty as MetricValue>::ZERO
    };
    (empty min $ty:ty) => {
        f64::INFINITY
    };
    (sum $total:expr, $x:expr) => {
        $total += $x
    };
    (min $total:expr, $x:expr) => {
        $total = $total.min($x)
    };
}

macro_rules! trial_metrics {
    ($($section:ident {
        $($(#[$doc:meta])* $name:ident: $ty:ty = $combine:ident($take:expr) => $reports:tt;)*
    })*) => {
        /// Every metric of [`with_trial_metrics!`] of one trial, or combined
        /// over the trials of a run.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub struct TrialMetrics {
            $($($(#[$doc])* pub $name: $ty,)*)*
        }

        impl TrialMetrics {
            /// Nothing seen yet: sums at 0, minima at +∞.
            pub const EMPTY: TrialMetrics = TrialMetrics {
                $($($name: combine!(empty $combine $ty),)*)*
            };

            /// The metrics of one trial.
            pub fn of(o: &TrialOutcome) -> Self {
                Self {
                    $($($name: {
                        let take: fn(&TrialOutcome) -> $ty = $take;
                        take(o)
                    },)*)*
                }
            }

            /// Adds a later trial: sums grow, minima take the smaller.
            pub fn add(&mut self, later: &TrialMetrics) {
                $($(combine!($combine self.$name, later.$name);)*)*
            }
        }
    };
}

with_trial_metrics!(trial_metrics);

impl Default for TrialMetrics {
    fn default() -> Self {
        Self::EMPTY
    }
}
