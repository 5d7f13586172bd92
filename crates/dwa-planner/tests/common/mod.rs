//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dwa_planner::{Dwa, DwaConfig};
use nav_core::raster::RasterPlanningMap;
use nav_core::{AgvState, Cell, Control, DVec2, GridGeometry, MotionLimits, Pose};

pub fn agv(x: f64, y: f64, theta: f64, v: f64, omega: f64) -> AgvState {
    AgvState {
        pose: Pose::new(x, y, theta),
        control: Control { v, omega },
    }
}

/// A raster map of `w` x `h` m, 1 m cells, with the given cells blocked.
pub fn raster(w: f64, h: f64, blocked: &[(u32, u32)]) -> RasterPlanningMap {
    let g = GridGeometry::new(w, h, 1.0).expect("valid test geometry");
    let mut mask = vec![false; g.len()];
    for &(i, j) in blocked {
        mask[g.index(Cell::new(i, j))] = true;
    }
    RasterPlanningMap::new(g, mask, 3.0)
}

/// A map with no obstacle: every obstacle distance is infinite.
pub fn open_map() -> RasterPlanningMap {
    raster(20.0, 20.0, &[])
}

/// The paper's limits with no turning at all: ω is 0 in every window, which
/// makes the terms easy to compute by hand.
pub fn straight_only(v_samples: usize) -> Dwa {
    Dwa::new(DwaConfig {
        limits: MotionLimits {
            max_yaw_rate_radps: 0.0,
            ..MotionLimits::PAPER
        },
        v_samples,
        omega_samples: 2,
        ..DwaConfig::default()
    })
    .expect("valid test configuration")
}

/// Eq. (1) at constant (v, ω), integrated with classical Runge-Kutta at
/// `per_dt` steps per `dt`: an independent check of the closed form of eq. (9).
/// Returns the positions at dt, 2·dt, ..., k·dt.
pub fn path(pose: Pose, c: Control, dt: f64, k: usize, per_dt: usize) -> Vec<DVec2> {
    let f = |s: [f64; 3]| [c.v * s[2].cos(), c.v * s[2].sin(), c.omega];
    let add =
        |s: [f64; 3], d: [f64; 3], a: f64| [s[0] + a * d[0], s[1] + a * d[1], s[2] + a * d[2]];
    let h = dt / per_dt as f64;
    let mut s = [pose.position.x, pose.position.y, pose.theta];
    let mut out = Vec::with_capacity(k);
    for _ in 0..k {
        for _ in 0..per_dt {
            let k1 = f(s);
            let k2 = f(add(s, k1, h / 2.0));
            let k3 = f(add(s, k2, h / 2.0));
            let k4 = f(add(s, k3, h));
            for i in 0..3 {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        out.push(DVec2::new(s[0], s[1]));
    }
    out
}
