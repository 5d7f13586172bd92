//! Properties of the planner over random configurations, fleets and targets.

mod common;

use std::cmp::Ordering;

use common::{agv, config, open_map, path, raster};
use dwa_planner::{Candidate, Dwa, DwaConfig};
use nav_core::{AgvState, Control, DVec2, LocalPlanner, MotionLimits, PlanningMap};
use proptest::prelude::*;

/// An AGV in a 20 m square with a control within `limits`, drawn from unit
/// fractions so that one strategy serves every configuration.
fn state(limits: MotionLimits, f: [f64; 5]) -> AgvState {
    agv(
        20.0 * f[0],
        20.0 * f[1],
        14.0 * (f[2] - 0.5),
        limits.max_speed_mps * (2.0 * f[3] - 1.0),
        limits.max_yaw_rate_radps * (2.0 * f[4] - 1.0),
    )
}

fn fractions(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<[f64; 5]>> {
    prop::collection::vec(prop::array::uniform5(0.0..1.0f64), n)
}

fn best_of(all: &[Candidate]) -> Candidate {
    *all.iter()
        .max_by(|a, b| a.preference(b))
        .expect("a window is never empty")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn chosen_control_lies_in_the_window_and_the_limits(
        cfg in config(),
        fleet in fractions(1..5),
        target in prop::array::uniform2(-5.0..25.0f64),
        me_pick in 0..4usize,
    ) {
        let dwa = Dwa::new(cfg).unwrap();
        let l = cfg.limits;
        let fleet: Vec<AgvState> = fleet.iter().map(|f| state(l, *f)).collect();
        let me = me_pick % fleet.len();
        let map = raster(20.0, 20.0, &[(5, 5), (6, 5), (12, 14)]);
        let target = DVec2::from(target);
        let u = dwa.decide(me, &fleet, target, &map);
        let u0 = fleet[me].control;
        let w = dwa.window(u0);
        prop_assert!(w.contains(u));
        prop_assert!(u.v.abs() <= l.max_speed_mps && u.omega.abs() <= l.max_yaw_rate_radps);
        let rounding = 1e-12;
        prop_assert!((u.v - u0.v).abs() <= l.max_accel_mps2 * cfg.sampling_time_s + rounding);
        prop_assert!(
            (u.omega - u0.omega).abs() <= l.max_yaw_accel_radps2 * cfg.sampling_time_s + rounding
        );
        // It is a sample of the grid, and the pruned search finds exactly the
        // maximum of the full evaluation.
        let all = dwa.evaluate(me, &fleet, target, &map).unwrap();
        prop_assert_eq!(all.len(), w.len());
        prop_assert!(w.controls().any(|c| c == u));
        let best = best_of(&all);
        prop_assert_eq!(best.control, u);
        prop_assert_eq!(dwa.best(me, &fleet, target, &map).unwrap(), best);
        // Eqs. (11a)-(11b) from each candidate's own predicted position.
        let d_max = all.iter().map(|c| c.position.distance(target)).fold(0.0, f64::max);
        for c in &all {
            let prog = if d_max > 0.0 { -c.position.distance(target) / d_max } else { 0.0 };
            prop_assert!((c.prog - prog).abs() < 1e-12, "{:?} vs prog {}", c, prog);
            let stob = (map.obstacle_distance(c.position) / cfg.safe_distance_m).min(1.0);
            prop_assert_eq!(c.stob, stob);
            prop_assert!((0.0..=1.0).contains(&c.dyob));
        }
    }

    #[test]
    fn predictions_agree_with_integrating_eq1(
        cfg in config(),
        fleet in fractions(1..4),
        target in prop::array::uniform2(0.0..20.0f64),
    ) {
        let dwa = Dwa::new(cfg).unwrap();
        let fleet: Vec<AgvState> = fleet.iter().map(|f| state(cfg.limits, *f)).collect();
        let all = dwa.evaluate(0, &fleet, DVec2::from(target), &open_map()).unwrap();
        let (dt, k) = (cfg.sampling_time_s, cfg.horizon_steps);
        // 400 steps per Δt ≤ 2 s keep the integration error below 1e-10 m.
        let others: Vec<Vec<DVec2>> =
            fleet[1..].iter().map(|s| path(s.pose, s.control, dt, k, 400)).collect();
        for c in &all {
            let mine = path(fleet[0].pose, c.control, dt, k, 400);
            prop_assert!((c.position - mine[0]).length() < 1e-9, "{:?} vs {}", c, mine[0]);
            // dyob from the integrated paths of every AGV over k = 1..K.
            let gap = others
                .iter()
                .flat_map(|theirs| theirs.iter().zip(&mine).map(|(a, b)| a.distance(*b)))
                .fold(f64::INFINITY, f64::min);
            let dyob = (gap / cfg.safe_distance_m).min(1.0);
            prop_assert!((c.dyob - dyob).abs() < 1e-9, "{:?} vs dyob {}", c, dyob);
        }
    }

    #[test]
    fn speeds_up_at_the_acceleration_limit_until_the_maximum(
        x in 0.0..20.0f64, y in 0.0..20.0f64, theta in -7.0..7.0f64,
        half_v in 1..8usize, half_w in 1..8usize,
    ) {
        // Odd sample counts put ω = 0 in the window from ω = 0.
        let dwa = Dwa::new(DwaConfig {
            v_samples: 2 * half_v + 1,
            omega_samples: 2 * half_w + 1,
            ..DwaConfig::default()
        })
        .unwrap();
        let l = MotionLimits::PAPER;
        let start = agv(x, y, theta, 0.0, 0.0);
        let target = start.pose.position + 500.0 * DVec2::from_angle(theta);
        let map = open_map();
        let mut me = start;
        for n in 1..=10 {
            let u = dwa.decide(0, &[me], target, &map);
            let want = (n as f64 * l.max_accel_mps2).min(l.max_speed_mps);
            prop_assert!((u.v - want).abs() < 1e-12, "step {}: {:?}", n, u);
            prop_assert_eq!(u.omega, 0.0);
            me = AgvState { pose: me.pose.advance(u, 1.0), control: u };
        }
        prop_assert_eq!(me.control.v, l.max_speed_mps);
        prop_assert_eq!(me.pose.theta, theta);
    }

    #[test]
    fn an_oncoming_agv_lowers_the_score_of_colliding_controls(
        x in 5.0..15.0f64, y in 5.0..15.0f64, theta in -3.2..3.2f64,
        gap in 2.5..4.5f64, speed in 0.5..1.0f64,
    ) {
        let dwa = Dwa::new(DwaConfig::default()).unwrap();
        let cfg = *dwa.config();
        let me = agv(x, y, theta, 1.0, 0.0);
        let ahead = me.pose.position + gap * DVec2::from_angle(theta);
        let other = agv(ahead.x, ahead.y, theta + std::f64::consts::PI, speed, 0.0);
        let map = open_map();
        let target = me.pose.position + 20.0 * DVec2::from_angle(theta);
        let alone = dwa.evaluate(0, &[me], target, &map).unwrap();
        let met = dwa.evaluate(0, &[me, other], target, &map).unwrap();
        let (dt, k) = (cfg.sampling_time_s, cfg.horizon_steps);
        let theirs = path(other.pose, other.control, dt, k, 200);
        let mut colliding = 0;
        for (a, m) in alone.iter().zip(&met) {
            prop_assert_eq!(a.control, m.control);
            let closest = path(me.pose, a.control, dt, k, 200)
                .iter()
                .zip(&theirs)
                .map(|(a, b)| a.distance(*b))
                .fold(f64::INFINITY, f64::min);
            if closest < cfg.safe_distance_m - 1e-9 {
                colliding += 1;
                prop_assert!(m.score < a.score);
                let drop = cfg.epsilon * (1.0 - closest / cfg.safe_distance_m);
                prop_assert!((a.score - m.score - drop).abs() < 1e-9);
            } else if closest > cfg.safe_distance_m + 1e-9 {
                prop_assert_eq!(m.score, a.score);
            }
        }
        // Full speed straight on meets the other AGV within K steps.
        let straight = |all: &[Candidate]| {
            *all.iter()
                .find(|c| c.control == Control { v: 1.0, omega: 0.0 })
                .unwrap()
        };
        prop_assert!(straight(&met).score < straight(&alone).score);
        prop_assert!(colliding > 0);
    }

    #[test]
    fn the_decision_does_not_depend_on_the_order_of_the_fleet(
        fleet in fractions(2..5),
        target in prop::array::uniform2(0.0..20.0f64),
        rotate in 1..4usize,
    ) {
        let dwa = Dwa::new(DwaConfig::default()).unwrap();
        let fleet: Vec<AgvState> =
            fleet.iter().map(|f| state(MotionLimits::PAPER, *f)).collect();
        let mut turned = fleet.clone();
        let r = rotate % fleet.len();
        turned.rotate_left(r);
        let me = (fleet.len() - r) % fleet.len();
        prop_assert_eq!(turned[me], fleet[0]);
        let map = open_map();
        let target = DVec2::from(target);
        prop_assert_eq!(
            dwa.best(0, &fleet, target, &map).unwrap(),
            dwa.best(me, &turned, target, &map).unwrap()
        );
    }
}

#[test]
fn preference_is_a_total_order_on_distinct_controls() {
    let c = |score: f64, v: f64, omega: f64| Candidate {
        control: Control { v, omega },
        position: DVec2::ZERO,
        prog: 0.0,
        stob: 0.0,
        dyob: 0.0,
        score,
    };
    let ranked = [
        c(1.0, 0.0, 0.0),
        c(0.5, 0.3, 0.2),
        c(0.5, 0.3, -0.2),
        c(0.5, 0.3, 0.1),
        c(0.5, 0.3, 0.0),
        c(0.5, 0.4, 0.7),
    ];
    let mut sorted = ranked;
    sorted.sort_by(|a, b| b.preference(a));
    let order: Vec<usize> = sorted
        .iter()
        .map(|s| ranked.iter().position(|r| r == s).unwrap())
        .collect();
    assert_eq!(order, [0, 5, 4, 3, 2, 1]);
    assert_eq!(ranked[1].preference(&ranked[1]), Ordering::Equal);
}
