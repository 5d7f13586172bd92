use crate::SimError;
use nav_core::{DVec2, GridGeometry};

/// At most this many SE samples (AGVs x sampling times) per trial: 2^28
/// samples are 2 GiB of SE alone, far beyond any sensible run, and refusing
/// them turns an absurd duration into an error rather than an abort.
pub const MAX_SAMPLES: u128 = 1 << 28;

/// What one trial simulates: the fleet, the time span and the task rules.
///
/// The planners and maps are passed to [`crate::run_trial`] separately; the
/// sampling time Δt is the local planner's.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetConfig {
    /// Number of AGVs; each starts at its own transport point.
    pub agv_count: usize,
    /// D, the simulated time in seconds; a whole number of Δt.
    pub duration_s: f64,
    /// An AGV arrives when it is within this distance of its destination.
    pub arrival_radius_m: f64,
    /// A task older than `abandon_factor`·τ_t0 is abandoned; `f64::INFINITY`
    /// disables abandonment.
    pub abandon_factor: f64,
    /// D_hit: nearer than this to an obstacle or another AGV is a violation.
    pub hit_distance_m: f64,
    /// The transport points, start points and destinations alike.
    pub transport_points: Vec<DVec2>,
    /// Whether to keep one [`crate::TraceRow`] per AGV per sampling time.
    pub record_trace: bool,
    /// Reuse a global plan for a (g(start), g(goal)) pair already planned in
    /// the trial. Valid only for a global planner that is a pure function of
    /// g(start), g(goal) and the maps (true of the team's A* and DP): for any
    /// other planner it changes the results.
    pub memoize_plans: bool,
    /// S, the sub-steps of every sampling interval at which the separation
    /// metrics look: at least 1 (1 looks at sampling times only), by default
    /// [`crate::DEFAULT_SUBSTEPS`].
    pub substeps: u32,
    /// A coordinated AGV that finds no conflict-free plan waits and plans
    /// again at the next sampling time; a task still without a plan this long
    /// after it was assigned is abandoned (the measure of gridlock).
    pub plan_wait_limit_s: f64,
    /// A coordinated AGV further than this from the centre of the cell its
    /// plan has it on at a sampling time plans its task again from where it
    /// is: its reservations no longer cover it, and the plan's cells ahead
    /// may lie behind an obstacle it cannot steer around. `f64::INFINITY`
    /// never replans.
    pub replan_deviation_m: f64,
    /// What the factory requires of each AGV's link: with it, every
    /// sampling time gets each AGV's serving station, rate and outage, and
    /// the trial its QoS tally (docs/model.md §5, "QoS"). `None` leaves
    /// every output as without it.
    pub qos: Option<qos::Requirement>,
}

/// [`FleetConfig::plan_wait_limit_s`] by default: two minutes, about twice the
/// longest planned task of the paper's hall.
pub const DEFAULT_PLAN_WAIT_LIMIT_S: f64 = 120.0;

/// [`FleetConfig::replan_deviation_m`] by default (docs/model.md §5,
/// "Coordinated fleets").
pub const DEFAULT_REPLAN_DEVIATION_M: f64 = 6.0;

impl FleetConfig {
    /// The paper's fleet: three AGVs for one hour, 0.5 m arrival radius,
    /// abandonment after 5·τ_t0, D_hit = 1 m; no trace, no memoization.
    pub fn paper(transport_points: Vec<DVec2>) -> Self {
        Self {
            agv_count: 3,
            duration_s: 3600.0,
            arrival_radius_m: 0.5,
            abandon_factor: 5.0,
            hit_distance_m: 1.0,
            transport_points,
            record_trace: false,
            memoize_plans: false,
            substeps: crate::DEFAULT_SUBSTEPS,
            plan_wait_limit_s: DEFAULT_PLAN_WAIT_LIMIT_S,
            replan_deviation_m: DEFAULT_REPLAN_DEVIATION_M,
            qos: None,
        }
    }

    /// K, the index of the last sampling time: the trial records t_k = k·Δt
    /// for k = 0..=K. Fails unless D is a positive whole number of Δt and the
    /// trial's (K + 1)·AGVs samples are within [`MAX_SAMPLES`].
    pub fn last_step(&self, dt_s: f64) -> Result<usize, SimError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::BadSamplingTime(dt_s));
        }
        positive("duration_s", self.duration_s)?;
        let k = (self.duration_s / dt_s).round();
        // The limit first, in f64: a cast saturates (1e39 as u128 is
        // u128::MAX, and + 1 wraps to 0), so a huge K must never reach an
        // integer. Below the limit K + 1 and the product are exact in f64.
        // An infinite quotient fails here too, rather than as "not whole";
        // D and Δt are positive and finite, so K is never NaN.
        let agvs = self.agv_count.max(1) as f64;
        if (k + 1.0) * agvs > MAX_SAMPLES as f64 {
            return Err(SimError::TooLong {
                duration_s: self.duration_s,
                dt_s,
                agvs: self.agv_count,
                limit: MAX_SAMPLES,
            });
        }
        // Relative slack, as for the grid: 3600 / 0.1 is not exact in binary.
        if (k * dt_s - self.duration_s).abs() > 1e-9 * self.duration_s.max(1.0) || k < 1.0 {
            return Err(SimError::DurationNotWhole {
                duration_s: self.duration_s,
                dt_s,
            });
        }
        Ok(k as usize)
    }

    /// Everything [`crate::run_trial`] checks before it starts (the time line
    /// for a sampling time `dt_s`, and the fleet against the area of the
    /// maps), for a caller that wants to refuse a configuration before any
    /// work; returns K as [`FleetConfig::last_step`] does.
    pub fn check(&self, geometry: &GridGeometry, dt_s: f64) -> Result<usize, SimError> {
        let last = self.last_step(dt_s)?;
        self.validate(geometry)?;
        Ok(last)
    }

    /// Checks everything but the time line against the area of the maps.
    fn validate(&self, geometry: &GridGeometry) -> Result<(), SimError> {
        if self.plan_wait_limit_s.is_nan() || self.plan_wait_limit_s < 0.0 {
            return Err(SimError::BadParameter {
                name: "plan_wait_limit_s",
                expected: ">= 0 (infinity never abandons a waiting task)",
                value: self.plan_wait_limit_s,
            });
        }
        if self.replan_deviation_m.is_nan() || self.replan_deviation_m <= 0.0 {
            return Err(SimError::BadParameter {
                name: "replan_deviation_m",
                expected: "> 0 (infinity never replans)",
                value: self.replan_deviation_m,
            });
        }
        if self.substeps == 0 {
            return Err(SimError::BadParameter {
                name: "substeps",
                expected: "at least 1",
                value: 0.0,
            });
        }
        if self.agv_count == 0 {
            return Err(SimError::NoAgv);
        }
        if u32::try_from(self.agv_count).is_err() {
            return Err(SimError::TooManyAgvs {
                agvs: self.agv_count,
            });
        }
        let points = self.transport_points.len();
        if points < self.agv_count.max(2) {
            return Err(SimError::TooFewTransportPoints {
                agvs: self.agv_count,
                points,
            });
        }
        positive("arrival_radius_m", self.arrival_radius_m)?;
        if self.abandon_factor.is_nan() || self.abandon_factor <= 0.0 {
            return Err(SimError::BadParameter {
                name: "abandon_factor",
                expected: "positive (infinity disables abandonment)",
                value: self.abandon_factor,
            });
        }
        if !(self.hit_distance_m.is_finite() && self.hit_distance_m >= 0.0) {
            return Err(SimError::BadParameter {
                name: "hit_distance_m",
                expected: "finite and >= 0",
                value: self.hit_distance_m,
            });
        }
        for (index, &point) in self.transport_points.iter().enumerate() {
            if !geometry.contains(point) {
                return Err(SimError::PointOutside { index, point });
            }
        }
        // Points nearer than the arrival radius would make a task that is
        // finished the moment it starts.
        for (first, a) in self.transport_points.iter().enumerate() {
            for (second, b) in self.transport_points.iter().enumerate().skip(first + 1) {
                let distance_m = a.distance(*b);
                if distance_m <= self.arrival_radius_m {
                    return Err(SimError::PointsTooClose {
                        first,
                        second,
                        distance_m,
                        radius_m: self.arrival_radius_m,
                    });
                }
            }
        }
        Ok(())
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::BadParameter {
            name,
            expected: "positive and finite",
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fleet(duration_s: f64) -> FleetConfig {
        FleetConfig {
            duration_s,
            ..FleetConfig::paper(Vec::new())
        }
    }

    #[test]
    fn huge_durations_are_too_long_never_a_wrapped_count() {
        // 3.5e38 and up once saturated to u128::MAX and wrapped to 0 samples
        // (an endless trial); 2e38 overflowed the product into a wrong count.
        for d in [1e39, 3.5e38, 2e38, 1e308, f64::MAX] {
            let e = fleet(d).last_step(1.0).unwrap_err();
            assert!(matches!(e, SimError::TooLong { agvs: 3, .. }), "{d}: {e:?}");
            let message = e.to_string();
            assert!(message.len() < 200 && !message.contains('\n'), "{message}");
        }
        assert_eq!(
            fleet(1e39).last_step(1.0).unwrap_err().to_string(),
            "duration 1e39 s in 1 s sampling times for 3 AGVs exceeds the limit of 268435456 samples (AGVs x sampling times) per trial"
        );
        // A quotient that overflows to infinity is too long, not "not whole".
        assert!(matches!(
            fleet(1e308).last_step(1e-10),
            Err(SimError::TooLong { .. })
        ));
        for d in [f64::INFINITY, f64::NAN, -1.0] {
            assert!(matches!(
                fleet(d).last_step(1.0),
                Err(SimError::BadParameter {
                    name: "duration_s",
                    ..
                })
            ));
        }
    }

    #[test]
    fn the_sample_limit_is_exact() {
        // (K + 1)·3 <= 2^28 allows K = 89 478 484 and no more.
        let last = (MAX_SAMPLES / 3 - 1) as f64;
        assert_eq!(fleet(last).last_step(1.0), Ok(89_478_484));
        assert!(matches!(
            fleet(last + 1.0).last_step(1.0),
            Err(SimError::TooLong { .. })
        ));
        let one = FleetConfig {
            agv_count: 1,
            ..fleet((MAX_SAMPLES - 1) as f64)
        };
        assert_eq!(one.last_step(1.0), Ok((1 << 28) - 1));
        assert_eq!(fleet(3600.0).last_step(0.1), Ok(36_000));
    }
}
