use nav_core::{Control, MotionLimits};

use crate::limits::MAX_STOP_STEPS;

/// The dynamic window of one sampling time and its regular grid of samples.
///
/// v spans `[v0 - A^v·Δt, v0 + A^v·Δt] ∩ [-V, V]` and ω spans
/// `[ω0 - A^ω·Δt, ω0 + A^ω·Δt] ∩ [-Ω, Ω]`, where (v0, ω0) is the control
/// applied over the previous sampling time. Both ends of each range are
/// samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    v_min: f64,
    v_max: f64,
    omega_min: f64,
    omega_max: f64,
    v_samples: usize,
    omega_samples: usize,
}

/// The `k`-th of `n >= 2` points spaced evenly over `[lo, hi]`.
///
/// The lerp form is exact at both ends; the clamp keeps rounding from putting
/// an inner sample a hair outside the range.
fn grid_point(lo: f64, hi: f64, k: usize, n: usize) -> f64 {
    let t = k as f64 / (n - 1) as f64;
    ((1.0 - t) * lo + t * hi).clamp(lo, hi)
}

/// `[x - reach, x + reach] ∩ [-limit, limit]`, with `x` first clamped into
/// the limits so the intersection is never empty.
fn range(x: f64, reach: f64, limit: f64) -> (f64, f64) {
    let x = if x.is_nan() {
        0.0
    } else {
        x.clamp(-limit, limit)
    };
    ((x - reach).max(-limit), (x + reach).min(limit))
}

/// [`range`] within `[-cap, cap]`, `cap <= limit`; where `x` is beyond the
/// cap by more than `reach`, the one value `reach` nearer.
fn capped_range(x: f64, reach: f64, limit: f64, cap: f64) -> (f64, f64) {
    let (lo, hi) = range(x, reach, limit);
    if lo > cap {
        // Faster than the cap even braking fully: brake fully.
        (lo, lo)
    } else if hi < -cap {
        (hi, hi)
    } else {
        (lo.max(-cap), hi.min(cap))
    }
}

impl Window {
    /// The window reachable from `current` within one sampling time `dt_s`.
    ///
    /// The limits, `dt_s` and the counts are those of a validated
    /// [`crate::DwaConfig`], which is why this is not public: with negative
    /// limits the ranges would be inverted. A current control outside the limits, which a simulator
    /// applying this planner's controls never produces, is first clamped into
    /// them, and a NaN component is taken as 0 (at rest), so the window is
    /// never empty.
    pub(crate) fn new(
        limits: &MotionLimits,
        dt_s: f64,
        current: Control,
        v_samples: usize,
        omega_samples: usize,
    ) -> Self {
        // A cap at the limits caps nothing: `capped_range` is `range` then.
        Self::capped(limits, dt_s, current, 1.0, v_samples, omega_samples)
    }

    /// [`Window::new`] in a speed zone of factor `factor` in (0, 1]
    /// (docs/model.md §4, "Speed zones"): v and ω within `factor` times V and
    /// Ω, as far as one sampling time of full braking gets there. A control
    /// beyond the zone's limits is brought towards them at the full
    /// acceleration limits, never at once: the window is then that one
    /// control.
    pub(crate) fn capped(
        limits: &MotionLimits,
        dt_s: f64,
        current: Control,
        factor: f64,
        v_samples: usize,
        omega_samples: usize,
    ) -> Self {
        let (v_min, v_max) = capped_range(
            current.v,
            limits.max_accel_mps2 * dt_s,
            limits.max_speed_mps,
            factor * limits.max_speed_mps,
        );
        let (omega_min, omega_max) = capped_range(
            current.omega,
            limits.max_yaw_accel_radps2 * dt_s,
            limits.max_yaw_rate_radps,
            factor * limits.max_yaw_rate_radps,
        );
        Self {
            v_min,
            v_max,
            omega_min,
            omega_max,
            v_samples,
            omega_samples,
        }
    }

    /// The lowest and highest v of the window, m/s.
    pub fn v_range(&self) -> (f64, f64) {
        (self.v_min, self.v_max)
    }

    /// The lowest and highest ω of the window, rad/s.
    pub fn omega_range(&self) -> (f64, f64) {
        (self.omega_min, self.omega_max)
    }

    pub fn v_samples(&self) -> usize {
        self.v_samples
    }

    pub fn omega_samples(&self) -> usize {
        self.omega_samples
    }

    /// Number of candidate controls.
    pub fn len(&self) -> usize {
        self.v_samples * self.omega_samples
    }

    /// Always false: a window has at least 2 x 2 samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The `index`-th v sample, `index < v_samples()`, in increasing order.
    pub fn v(&self, index: usize) -> f64 {
        grid_point(self.v_min, self.v_max, index, self.v_samples)
    }

    /// The `index`-th ω sample, `index < omega_samples()`, in increasing order.
    pub fn omega(&self, index: usize) -> f64 {
        grid_point(self.omega_min, self.omega_max, index, self.omega_samples)
    }

    /// Whether `control` lies in the window's ranges.
    pub fn contains(&self, control: Control) -> bool {
        (self.v_min..=self.v_max).contains(&control.v)
            && (self.omega_min..=self.omega_max).contains(&control.omega)
    }

    /// Every sample, ω outer and v inner: the order of
    /// [`crate::Dwa::evaluate`].
    pub fn controls(&self) -> impl Iterator<Item = Control> + '_ {
        (0..self.omega_samples).flat_map(move |a| {
            (0..self.v_samples).map(move |b| Control {
                v: self.v(b),
                omega: self.omega(a),
            })
        })
    }

    /// The control of the window nearest to standing still: what the planner
    /// applies when it cannot plan.
    pub fn brake(&self) -> Control {
        Control {
            v: 0.0f64.clamp(self.v_min, self.v_max),
            omega: 0.0f64.clamp(self.omega_min, self.omega_max),
        }
    }
}

/// [`Window::brake`] of the window reachable from `current`: the control
/// after braking as hard as the limits allow for one sampling time.
pub(crate) fn brake_from(limits: &MotionLimits, dt_s: f64, current: Control) -> Control {
    Control {
        v: toward_zero(
            current.v,
            limits.max_accel_mps2 * dt_s,
            limits.max_speed_mps,
        ),
        omega: toward_zero(
            current.omega,
            limits.max_yaw_accel_radps2 * dt_s,
            limits.max_yaw_rate_radps,
        ),
    }
}

/// 0 clamped into [`range`]`(x, reach, limit)`, without building the range:
/// the filter brakes hundreds of times a decision. Within the limits the
/// range's lower end is x - reach and its upper x + reach whenever either
/// excludes 0, so the same operations give the same bits.
fn toward_zero(x: f64, reach: f64, limit: f64) -> f64 {
    let x = if x.is_nan() {
        0.0
    } else {
        x.clamp(-limit, limit)
    };
    if x - reach > 0.0 {
        x - reach
    } else if x + reach < 0.0 {
        x + reach
    } else {
        0.0
    }
}

/// `control`, then the brake of each control before, up to the first that
/// stands still (excluded): the controls of the sampling times an AGV still
/// moves when it holds `control` and then brakes as hard as it can.
///
/// Braking moves v toward 0 by A^v·Δt, so the sequence ends for any limits
/// with A^v > 0; callers bound its length with [`moving_steps`] first.
pub(crate) fn braking(
    limits: &MotionLimits,
    dt_s: f64,
    control: Control,
) -> impl Iterator<Item = Control> + '_ {
    std::iter::successors(Some(control), move |&c| Some(brake_from(limits, dt_s, c)))
        .take_while(|c| c.v != 0.0)
}

/// How many sampling times an AGV moving at `v` keeps moving while it brakes
/// as hard as it can, or None beyond [`MAX_STOP_STEPS`].
pub(crate) fn moving_steps(limits: &MotionLimits, dt_s: f64, v: f64) -> Option<usize> {
    let control = Control { v, omega: 0.0 };
    let steps = braking(limits, dt_s, control)
        .take(MAX_STOP_STEPS + 1)
        .count();
    (steps <= MAX_STOP_STEPS).then_some(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: MotionLimits = MotionLimits::PAPER;

    #[test]
    fn window_from_rest_is_symmetric_and_includes_zero() {
        let w = Window::new(&L, 1.0, Control::default(), 5, 3);
        assert_eq!(w.v_range(), (-0.2, 0.2));
        let a = L.max_yaw_accel_radps2;
        assert_eq!(w.omega_range(), (-a, a));
        let v: Vec<f64> = (0..5).map(|k| w.v(k)).collect();
        assert_eq!(v[0], -0.2);
        assert_eq!(v[2], 0.0);
        assert_eq!(v[4], 0.2);
        assert!((v[1] + 0.1).abs() < 1e-15 && (v[3] - 0.1).abs() < 1e-15);
        assert_eq!(w.omega(1), 0.0);
        assert_eq!(w.controls().count(), 15);
        assert_eq!(w.brake(), Control::default());
    }

    #[test]
    fn window_is_cut_by_the_limits() {
        let w = Window::new(
            &L,
            1.0,
            Control {
                v: 0.9,
                omega: -0.6,
            },
            3,
            3,
        );
        assert_eq!(w.v_range(), (0.9 - 0.2, 1.0));
        assert_eq!(
            w.omega_range(),
            (-L.max_yaw_rate_radps, -0.6 + L.max_yaw_accel_radps2)
        );
        // A control beyond the limits is clamped first, so the window is not empty.
        let w = Window::new(&L, 1.0, Control { v: 3.0, omega: 0.0 }, 3, 3);
        assert_eq!(w.v_range(), (0.8, 1.0));
        assert_eq!(w.brake().v, 0.8);
        let w = Window::new(
            &L,
            1.0,
            Control {
                v: f64::NAN,
                omega: 0.0,
            },
            3,
            3,
        );
        assert_eq!(w.v_range(), (-0.2, 0.2));
    }

    #[test]
    fn braking_steps_v_toward_zero_at_the_acceleration_limit() {
        let speeds: Vec<f64> = braking(&L, 1.0, Control { v: 0.9, omega: 0.5 })
            .map(|c| c.v)
            .collect();
        assert_eq!(speeds.len(), 5);
        for (got, want) in speeds.iter().zip([0.9, 0.7, 0.5, 0.3, 0.1]) {
            assert!((got - want).abs() < 1e-12, "{speeds:?}");
        }
        // Backwards the same, and ω goes to 0 at A^ω.
        let c = brake_from(
            &L,
            0.5,
            Control {
                v: -0.5,
                omega: 0.6,
            },
        );
        assert!((c.v + 0.4).abs() < 1e-12);
        assert!((c.omega - (0.6 - 0.5 * L.max_yaw_accel_radps2)).abs() < 1e-12);
        assert_eq!(braking(&L, 1.0, Control::default()).count(), 0);
        // From full speed: 1.0, 0.8, 0.6, 0.4, 0.2 and a rounding residue of
        // 1e-16 m/s, which the filter follows as the simulator would.
        assert_eq!(moving_steps(&L, 1.0, 1.0), Some(6));
        let creeping = MotionLimits {
            max_accel_mps2: 1e-3,
            ..L
        };
        assert_eq!(moving_steps(&creeping, 1.0, 1.0), None);
    }

    proptest::proptest! {
        #[test]
        fn brake_from_is_the_windows_brake(
            v in proptest::prop_oneof![-1.5..1.5f64, proptest::num::f64::ANY],
            omega in -1.0..1.0f64,
            dt in 0.1..2.0f64,
            reach in 0.0..0.5f64,
        ) {
            let limits = MotionLimits { max_accel_mps2: reach, ..L };
            let c = Control { v, omega };
            let ours = brake_from(&limits, dt, c);
            let window = Window::new(&limits, dt, c, 2, 2).brake();
            proptest::prop_assert_eq!(ours.v.to_bits(), window.v.to_bits());
            proptest::prop_assert_eq!(ours.omega.to_bits(), window.omega.to_bits());
        }
    }
}
