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
}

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
        }
    }

    /// K, the index of the last sampling time: the trial records t_k = k·Δt
    /// for k = 0..=K. Fails unless D is a positive whole number of Δt.
    pub fn last_step(&self, dt_s: f64) -> Result<usize, SimError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::BadSamplingTime(dt_s));
        }
        positive("duration_s", self.duration_s)?;
        let k = (self.duration_s / dt_s).round();
        // Relative slack, as for the grid: 3600 / 0.1 is not exact in binary.
        if (k * dt_s - self.duration_s).abs() > 1e-9 * self.duration_s.max(1.0) || k < 1.0 {
            return Err(SimError::DurationNotWhole {
                duration_s: self.duration_s,
                dt_s,
            });
        }
        let samples = (k as u128 + 1) * self.agv_count as u128;
        if samples > MAX_SAMPLES {
            return Err(SimError::TooLong {
                samples,
                limit: MAX_SAMPLES,
            });
        }
        Ok(k as usize)
    }

    /// Checks everything but the time line against the area of the maps.
    pub(crate) fn validate(&self, geometry: &GridGeometry) -> Result<(), SimError> {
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
