use nav_core::{Control, MotionLimits};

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
        let (v_min, v_max) = range(
            current.v,
            limits.max_accel_mps2 * dt_s,
            limits.max_speed_mps,
        );
        let (omega_min, omega_max) = range(
            current.omega,
            limits.max_yaw_accel_radps2 * dt_s,
            limits.max_yaw_rate_radps,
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
}
