use glam::DVec2;

/// Position and heading of an AGV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub position: DVec2,
    /// Heading in radians, counter-clockwise from +x. Not wrapped: eq. (9c)
    /// integrates it, and wrapping would only add a discontinuity.
    pub theta: f64,
}

/// A unicycle control: linear and angular velocity held over one sampling time.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Control {
    pub v: f64,
    pub omega: f64,
}

/// What every AGV knows of every other at a sampling time: the shared snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvState {
    pub pose: Pose,
    /// The control applied over the previous sampling time (the current velocity).
    pub control: Control,
}

/// Velocity and acceleration limits of eqs. (2a)-(2d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// V, m/s.
    pub max_speed_mps: f64,
    /// Ω, rad/s.
    pub max_yaw_rate_radps: f64,
    /// A^v, m/s².
    pub max_accel_mps2: f64,
    /// A^ω, rad/s².
    pub max_yaw_accel_radps2: f64,
}

impl MotionLimits {
    /// The paper's values (docs/model.md §4): PythonRobotics' DWA defaults.
    pub const PAPER: MotionLimits = MotionLimits {
        max_speed_mps: 1.0,
        max_yaw_rate_radps: 40.0 * std::f64::consts::PI / 180.0,
        max_accel_mps2: 0.2,
        max_yaw_accel_radps2: 40.0 * std::f64::consts::PI / 180.0,
    };
}

/// sin(h)/h, smooth through h = 0.
fn sinc(h: f64) -> f64 {
    if h.abs() < 1e-4 {
        // The Taylor series to h⁴ is exact to f64 precision in this range.
        let h2 = h * h;
        1.0 - h2 / 6.0 + h2 * h2 / 120.0
    } else {
        h.sin() / h
    }
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            position: DVec2::new(x, y),
            theta,
        }
    }

    /// The pose after holding `control` for `dt` seconds: eqs. (9a)-(9c).
    ///
    /// Eq. (9) divides by ω; it is rewritten with
    /// sin(θ+a) - sin θ = 2·cos(θ + a/2)·sin(a/2) (and the same for cos) into
    /// `v·dt·sinc(a/2)·(cos, sin)(θ + a/2)`, which equals (9a)-(9b) for ω ≠ 0
    /// and is the straight line v·dt·(cos θ, sin θ) at ω = 0, with no jump
    /// between.
    pub fn advance(self, control: Control, dt: f64) -> Pose {
        let a = control.omega * dt;
        let mid = self.theta + 0.5 * a;
        let chord = control.v * dt * sinc(0.5 * a);
        let (s, c) = mid.sin_cos();
        Pose {
            position: self.position + chord * DVec2::new(c, s),
            theta: self.theta + a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn eq9(p: Pose, u: Control, dt: f64) -> Pose {
        let (v, w, th) = (u.v, u.omega, p.theta);
        Pose::new(
            p.position.x + v * ((th + w * dt).sin() - th.sin()) / w,
            p.position.y - v * ((th + w * dt).cos() - th.cos()) / w,
            th + w * dt,
        )
    }

    #[test]
    fn straight_line_at_zero_yaw_rate() {
        let p = Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let q = p.advance(Control { v: 0.5, omega: 0.0 }, 2.0);
        assert!((q.position - DVec2::new(1.0, 3.0)).length() < 1e-12);
        assert_eq!(q.theta, p.theta);
    }

    proptest! {
        #[test]
        fn matches_eq9_away_from_zero(
            x in -10.0..10.0f64, y in -10.0..10.0f64, th in -7.0..7.0f64,
            v in -1.0..1.0f64, w in prop_oneof![-0.7..-0.01f64, 0.01..0.7f64], dt in 0.1..2.0f64,
        ) {
            let p = Pose::new(x, y, th);
            let u = Control { v, omega: w };
            let a = p.advance(u, dt);
            let b = eq9(p, u, dt);
            prop_assert!((a.position - b.position).length() < 1e-9);
            prop_assert!((a.theta - b.theta).abs() < 1e-12);
        }

        #[test]
        fn continuous_through_zero(th in -7.0..7.0f64, v in -1.0..1.0f64, w in -1e-3..1e-3f64) {
            let p = Pose::new(0.0, 0.0, th);
            let a = p.advance(Control { v, omega: w }, 1.0);
            let b = p.advance(Control { v, omega: 0.0 }, 1.0);
            prop_assert!(a.position.is_finite());
            // |Δ| ≤ |v|·|ω|·dt²/2: the chord turns by at most half the heading change.
            prop_assert!((a.position - b.position).length() <= v.abs() * w.abs() * 0.5 + 1e-12);
        }
    }
}
