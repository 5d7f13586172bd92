//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dwa_planner::{Dwa, DwaConfig};
use nav_core::raster::RasterPlanningMap;
use nav_core::{AgvState, Cell, Control, DVec2, GridGeometry, MotionLimits, Pose};
use proptest::prelude::*;

/// Random limits, sampling time, weights and counts; the filter's own
/// parameters at their defaults.
pub fn config() -> impl Strategy<Value = DwaConfig> {
    (
        (0.1..2.0f64, 0.0..1.5f64, 0.0..1.0f64, 0.0..1.5f64),
        0.2..2.0f64,
        (0.0..1.0f64, 0.0..2.0f64, 0.0..1.0f64, 0.5..3.0f64),
        (1..6usize, 2..12usize, 2..12usize),
    )
        .prop_map(
            |((vm, wm, av, aw), dt, (alpha, beta, epsilon, d), (k, nv, nw))| DwaConfig {
                limits: MotionLimits {
                    max_speed_mps: vm,
                    max_yaw_rate_radps: wm,
                    max_accel_mps2: av,
                    max_yaw_accel_radps2: aw,
                },
                sampling_time_s: dt,
                alpha,
                beta,
                epsilon,
                safe_distance_m: d,
                horizon_steps: k,
                v_samples: nv,
                omega_samples: nw,
                ..DwaConfig::default()
            },
        )
}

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

/// The default planner with the safety filter on.
pub fn filtered() -> Dwa {
    Dwa::new(DwaConfig {
        safety_filter: true,
        ..DwaConfig::default()
    })
    .expect("valid test configuration")
}

/// Every AGV of `fleet` after holding its control of `controls` for `dt`.
pub fn advance(fleet: &mut [AgvState], controls: &[Control], dt: f64) {
    for (s, &u) in fleet.iter_mut().zip(controls) {
        *s = AgvState {
            pose: s.pose.advance(u, dt),
            control: u,
        };
    }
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

pub mod reference;

/// Sub-steps per Δt at which the closed-loop tests measure distances: more
/// than the filter's own 10, so that the tests look between its checks.
pub const MEASURED_SUBSTEPS: usize = 20;

/// What a closed-loop run saw.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// The least distance between two AGVs at any measured sub-step.
    pub min_gap: f64,
    /// The least exact obstacle distance of an AGV at any measured sub-step.
    pub min_clearance: f64,
    /// How many AGVs came within 0.5 m of their target.
    pub arrived: usize,
}

/// Drives every AGV of `starts` toward its target for `steps` sampling times
/// of `dt`, each deciding by `pick(me, snapshot, target)` from the same
/// snapshot, and measures every pair and every obstacle distance at
/// [`MEASURED_SUBSTEPS`] points of every arc (eq. 9 over fractions of Δt).
pub fn closed_loop(
    dt: f64,
    starts: &[AgvState],
    targets: &[DVec2],
    steps: usize,
    map: &dyn nav_core::PlanningMap,
    mut pick: impl FnMut(usize, &[AgvState], DVec2) -> Control,
) -> Outcome {
    let mut fleet = starts.to_vec();
    let mut out = Outcome {
        min_gap: f64::INFINITY,
        min_clearance: f64::INFINITY,
        arrived: 0,
    };
    let mut arrived = vec![false; fleet.len()];
    for _ in 0..steps {
        let controls: Vec<Control> = (0..fleet.len())
            .map(|me| pick(me, &fleet, targets[me]))
            .collect();
        for k in 1..=MEASURED_SUBSTEPS {
            let tau = dt * k as f64 / MEASURED_SUBSTEPS as f64;
            let at: Vec<DVec2> = fleet
                .iter()
                .zip(&controls)
                .map(|(s, &u)| s.pose.advance(u, tau).position)
                .collect();
            for (i, p) in at.iter().enumerate() {
                out.min_clearance = out.min_clearance.min(map.exact_obstacle_distance(*p));
                for q in &at[i + 1..] {
                    out.min_gap = out.min_gap.min(p.distance(*q));
                }
            }
        }
        advance(&mut fleet, &controls, dt);
        for (me, s) in fleet.iter().enumerate() {
            arrived[me] |= s.pose.position.distance(targets[me]) <= 0.5;
        }
    }
    out.arrived = arrived.iter().filter(|&&a| a).count();
    out
}

/// The reference rule's choice: the most preferred candidate of the window
/// that `variant` admits, else the window's brake.
pub fn reference_pick(
    dwa: &Dwa,
    me: usize,
    fleet: &[AgvState],
    target: DVec2,
    map: &dyn nav_core::PlanningMap,
    variant: reference::Variant,
) -> Control {
    let all = dwa.evaluate(me, fleet, target, map).expect("a valid query");
    let query = reference::Query {
        config: dwa.config(),
        me,
        fleet,
        map,
    };
    all.iter()
        .filter(|c| reference::judge(&query, c.control, variant).admitted)
        .max_by(|a, b| a.preference(b))
        .map_or_else(|| dwa.window(fleet[me].control).brake(), |c| c.control)
}

/// Whether every AGV of `fleet`, braking as hard as it can from now on,
/// keeps at least `apart` from every other, measured at 100 points of every
/// sampling time: the brake-safe start the filter's guarantee assumes (with
/// `apart` a little above D_hit for what lies between the points).
pub fn brake_safe(config: &DwaConfig, fleet: &[AgvState], apart: f64) -> bool {
    let (limits, dt) = (&config.limits, config.sampling_time_s);
    let mut states = fleet.to_vec();
    while states
        .iter()
        .any(|s| reference::brake(limits, dt, s.control).v != 0.0)
    {
        let controls: Vec<Control> = states
            .iter()
            .map(|s| reference::brake(limits, dt, s.control))
            .collect();
        for k in 1..=100 {
            let at: Vec<DVec2> = states
                .iter()
                .zip(&controls)
                .map(|(s, &u)| s.pose.advance(u, dt * k as f64 / 100.0).position)
                .collect();
            for (i, p) in at.iter().enumerate() {
                if at[i + 1..].iter().any(|q| p.distance(*q) < apart) {
                    return false;
                }
            }
        }
        advance(&mut states, &controls, dt);
    }
    states.iter().enumerate().all(|(i, s)| {
        states[i + 1..]
            .iter()
            .all(|o| o.pose.position.distance(s.pose.position) >= apart)
    })
}
