//! The safety filter decision by decision: what `best` and `decide` return
//! with it on, its agreement with the rule written out from its definition,
//! the obstacle map's error bound, recovery from a breach, configuration.

mod common;

use std::cell::Cell;

use common::reference::{self, Query, Variant};
use common::{advance, agv, filtered, open_map, raster};
use dwa_planner::{Candidate, Dwa, DwaConfig, DwaError, MAX_STOP_STEPS};
use nav_core::raster::RasterPlanningMap;
use nav_core::{
    AgvState, Cell as GridCell, Control, DVec2, LocalPlanner, MotionLimits, PlanningMap,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// [`common::config`] with the filter on, random filter parameters, and
/// A^v raised where needed to stop from full speed within 32 sampling
/// times (the filter refuses limits that cannot stop).
fn config() -> impl Strategy<Value = DwaConfig> {
    (common::config(), (0.3..1.5f64, 0.0..0.3f64, 1..12usize)).prop_map(
        |(c, (hit, margin, substeps))| {
            let l = c.limits;
            let stops = l.max_speed_mps / (32.0 * c.sampling_time_s);
            DwaConfig {
                limits: MotionLimits {
                    max_accel_mps2: l.max_accel_mps2.max(stops),
                    ..l
                },
                safety_filter: true,
                hit_distance_m: hit,
                safety_margin_m: margin,
                safety_substeps: substeps,
                ..c
            }
        },
    )
}

/// AGVs within a 6 m square (crowded: the constraints bind) or a 16 m one
/// (some AGVs far enough apart for the filter to skip), at speeds within
/// the limits, with a few blocked cells among them.
#[derive(Clone, Debug)]
struct Scene {
    config: DwaConfig,
    fleet: Vec<AgvState>,
    blocked: Vec<(u32, u32)>,
    target: DVec2,
}

fn scene(agvs: std::ops::Range<usize>) -> impl Strategy<Value = Scene> {
    (
        config(),
        prop::collection::vec(prop::array::uniform5(0.0..1.0f64), agvs),
        prop::collection::vec((6..14u32, 6..14u32), 0..4),
        prop::array::uniform2(0.0..20.0f64),
        prop::bool::ANY,
    )
        .prop_map(|(config, fractions, blocked, target, crowded)| {
            let l = config.limits;
            let (corner, side) = if crowded { (7.0, 6.0) } else { (2.0, 16.0) };
            let fleet = fractions
                .iter()
                .map(|f| {
                    agv(
                        corner + side * f[0],
                        corner + side * f[1],
                        7.0 * (f[2] - 0.5),
                        l.max_speed_mps * (2.0 * f[3] - 1.0),
                        l.max_yaw_rate_radps * (2.0 * f[4] - 1.0),
                    )
                })
                .collect();
            Scene {
                config,
                fleet,
                blocked,
                target: DVec2::from(target),
            }
        })
}

fn best_of<'a>(all: impl Iterator<Item = &'a Candidate>) -> Option<Candidate> {
    all.max_by(|a, b| a.preference(b)).copied()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn the_choice_is_the_best_admitted_candidate_or_else_the_brake(
        s in scene(1..5),
        me_pick in 0..4usize,
    ) {
        let dwa = Dwa::new(s.config).unwrap();
        let map = raster(20.0, 20.0, &s.blocked);
        let (fleet, target) = (&s.fleet, s.target);
        let me = me_pick % fleet.len();
        let u = dwa.decide(me, fleet, target, &map);
        let window = dwa.window(fleet[me].control);
        prop_assert!(window.contains(u), "{:?} outside {:?}", u, window);

        let all = dwa.evaluate(me, fleet, target, &map).unwrap();
        let mut admitted = Vec::new();
        for c in &all {
            if dwa.admissible(me, fleet, c.control, &map).unwrap() {
                admitted.push(*c);
            }
        }
        let best = dwa.best(me, fleet, target, &map).unwrap();
        let filtered = dwa.best_admissible(me, fleet, target, &map).unwrap();
        match best_of(admitted.iter()) {
            Some(top) => {
                // The pruned search finds the maximum over the admitted set.
                prop_assert_eq!(best, top);
                prop_assert_eq!(u, top.control);
                prop_assert_eq!(filtered, Some(top));
            }
            None => {
                prop_assert_eq!(u, window.brake());
                prop_assert_eq!(best.control, window.brake());
                prop_assert_eq!(filtered, None);
            }
        }
        // `best_admissible` filters whatever the flag says.
        let off = Dwa::new(DwaConfig { safety_filter: false, ..s.config }).unwrap();
        prop_assert_eq!(off.best_admissible(me, fleet, target, &map).unwrap(), filtered);
        // Without the filter, the maximum over every candidate as before.
        prop_assert_eq!(off.best(me, fleet, target, &map).unwrap(), best_of(all.iter()).unwrap());
    }

    #[test]
    fn the_filtered_decision_does_not_depend_on_the_order_of_the_fleet(
        s in scene(2..5),
        rotate in 1..4usize,
    ) {
        let dwa = Dwa::new(s.config).unwrap();
        let map = raster(20.0, 20.0, &s.blocked);
        let mut turned = s.fleet.clone();
        let r = rotate % s.fleet.len();
        turned.rotate_left(r);
        let me = (s.fleet.len() - r) % s.fleet.len();
        prop_assert_eq!(
            dwa.best(0, &s.fleet, s.target, &map).unwrap(),
            dwa.best(me, &turned, s.target, &map).unwrap()
        );
    }
}

/// Production and the rule as defined agree on every control, in the window
/// or a little outside it, wherever the rule is not within rounding of its
/// threshold; and both verdicts occur often, so the agreement means
/// something.
#[test]
fn admissibility_agrees_with_the_definition() {
    let counts = Cell::new((0usize, 0usize));
    let mut runner = TestRunner::new(Config::with_cases(400));
    let case = (
        scene(1..5),
        0..4usize,
        (-0.2..1.2f64, -0.2..1.2f64),
        (-1.0..1.0f64, 0.0..0.3f64),
    );
    runner
        .run(&case, |(s, me_pick, (fv, fw), (bias, bound))| {
            let dwa = Dwa::new(s.config).unwrap();
            // A fast distance anywhere within its bound of the exact one,
            // its error rippling from place to place.
            let map = Skewed {
                inner: raster(20.0, 20.0, &s.blocked),
                error: Box::new(move |p| 0.5 * bound * (bias + (2.1 * p.x + 1.3 * p.y).cos())),
                bound,
            };
            let me = me_pick % s.fleet.len();
            let window = dwa.window(s.fleet[me].control);
            let ((v_lo, v_hi), (w_lo, w_hi)) = (window.v_range(), window.omega_range());
            let u = Control {
                v: v_lo + fv * (v_hi - v_lo),
                omega: w_lo + fw * (w_hi - w_lo),
            };
            let ours = dwa.admissible(me, &s.fleet, u, &map).unwrap();
            let query = Query {
                config: &s.config,
                me,
                fleet: &s.fleet,
                map: &map,
            };
            let rule = reference::judge(&query, u, Variant::Full);
            // The two compute the same arcs in another order: 1e-9 m apart
            // at most (the filter's own rounding allowance).
            if rule.slack.abs() > 1e-9 {
                prop_assert_eq!(ours, rule.admitted, "slack {}", rule.slack);
            }
            let (yes, no) = counts.get();
            counts.set(if ours { (yes + 1, no) } else { (yes, no + 1) });
            Ok(())
        })
        .unwrap();
    let (yes, no) = counts.get();
    assert!(yes >= 80 && no >= 80, "admitted {yes}, refused {no}");
}

/// A map whose fast distance is the exact one plus `error(p)`, and which
/// says its error may be `bound`: any error the trait allows.
struct Skewed {
    inner: RasterPlanningMap,
    error: Box<dyn Fn(DVec2) -> f64 + Send + Sync>,
    bound: f64,
}

impl PlanningMap for Skewed {
    fn geometry(&self) -> &nav_core::GridGeometry {
        self.inner.geometry()
    }
    fn free_mask(&self) -> &[bool] {
        self.inner.free_mask()
    }
    fn nearest_free(&self, p: DVec2) -> Result<GridCell, nav_core::MapError> {
        self.inner.nearest_free(p)
    }
    fn obstacle_distance(&self, p: DVec2) -> f64 {
        self.inner.exact_obstacle_distance(p) + (self.error)(p)
    }
    fn distance_error_bound_m(&self) -> f64 {
        self.bound
    }
    fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
        self.inner.exact_obstacle_distance(p)
    }
}

#[test]
fn the_fast_distance_counts_only_less_its_error_bound() {
    // Heading +x at 0.5 m/s toward the blocked square [10, 11] x [5, 6]:
    // braking covers 0.5 + 0.3 + 0.1 = 0.9 m, so from 2.0 m short of it the
    // nearest approach is 1.1 m at the stop.
    let dwa = filtered();
    let fleet = [agv(8.0, 5.5, 0.0, 0.5, 0.0)];
    let keep = Control { v: 0.5, omega: 0.0 };
    let map = |bias: f64, bound: f64| Skewed {
        inner: raster(20.0, 12.0, &[(10, 5)]),
        error: Box::new(move |_| bias),
        bound,
    };
    let admits = |m: &Skewed| dwa.admissible(0, &fleet, keep, m).unwrap();
    assert!(admits(&map(0.0, 0.0)));
    // An error bound of 0.15 m leaves 0.95 m: refused.
    assert!(!admits(&map(0.0, 0.15)));
    // A fast distance that overstates by its bound is trusted down to it;
    // one that understates loses what it understates, and its bound too.
    assert!(admits(&map(0.15, 0.15)));
    assert!(!admits(&map(-0.05, 0.1)));
    // One step slower the stop is 0.5 m nearer the start: 1.6 m away.
    let slower = Control { v: 0.3, omega: 0.0 };
    assert!(dwa.admissible(0, &fleet, slower, &map(0.0, 0.15)).unwrap());
}

#[test]
fn an_error_that_varies_within_its_bound_is_still_covered() {
    // 2.75 m short of the square [10, 11] x [5, 6] at 0.5 m/s: at 0.7 m/s
    // the stop is 1.6 m on, 1.15 m from it, which a fast distance 0.2 m low
    // there puts at 0.95 m. Where the AGV is and at its first sub-step the
    // map overstates by 0.2 m: the filter may not conclude from there that
    // the whole path is clear, as it could if the error were the same
    // everywhere.
    let dwa = filtered();
    let fleet = [agv(7.25, 5.5, 0.0, 0.5, 0.0)];
    let flattered = [DVec2::new(7.25, 5.5), DVec2::new(7.25 + 0.07, 5.5)];
    let map = Skewed {
        inner: raster(20.0, 12.0, &[(10, 5)]),
        error: Box::new(move |p| {
            if flattered.iter().any(|q| q.distance(p) < 1e-6) {
                0.2
            } else {
                -0.2
            }
        }),
        bound: 0.2,
    };
    let fast = Control { v: 0.7, omega: 0.0 };
    assert!(!dwa.admissible(0, &fleet, fast, &map).unwrap());
    let query = Query {
        config: dwa.config(),
        me: 0,
        fleet: &fleet,
        map: &map,
    };
    assert!(!reference::judge(&query, fast, Variant::Full).admitted);
    // At 0.3 m/s the stop is 0.4 m on: 1.95 m even so.
    let slow = Control { v: 0.3, omega: 0.0 };
    assert!(dwa.admissible(0, &fleet, slow, &map).unwrap());
}

#[test]
fn without_the_filter_the_best_may_be_refused_and_with_it_is_not() {
    // Head-on at full speed: each would need 3 m to stop, and the other may
    // turn toward it.
    let head_on = |gap: f64| {
        [
            agv(0.0, 10.0, 0.0, 1.0, 0.0),
            agv(gap, 10.0, std::f64::consts::PI, 1.0, 0.0),
        ]
    };
    let target = DVec2::new(19.0, 10.0);
    let map = open_map();
    let off = Dwa::new(DwaConfig::default()).unwrap();
    let on = filtered();
    // 8 m apart the paper's choice is refused; turning away hard is not.
    let fleet = head_on(8.0);
    let unfiltered = off.best(0, &fleet, target, &map).unwrap();
    assert!(!on.admissible(0, &fleet, unfiltered.control, &map).unwrap());
    let filtered = on.best(0, &fleet, target, &map).unwrap();
    assert!(on.admissible(0, &fleet, filtered.control, &map).unwrap());
    assert!(filtered.control.omega < -0.3, "{filtered:?}");
    assert!(filtered.score < unfiltered.score);
    // 6 m apart nothing is admitted: brake as hard as the window allows.
    let fleet = head_on(6.0);
    assert_eq!(on.best_admissible(0, &fleet, target, &map).unwrap(), None);
    let u = on.decide(0, &fleet, target, &map);
    assert!((u.v - 0.8).abs() < 1e-12 && u.omega == 0.0, "{u:?}");
    // 12 m apart, straight on at full speed.
    let fleet = head_on(12.0);
    let u = on.decide(0, &fleet, target, &map);
    assert_eq!(u, Control { v: 1.0, omega: 0.0 });
}

#[test]
fn a_breach_is_left_rather_than_frozen_in() {
    // Two AGVs at rest 0.5 m apart, each with a target away from the other:
    // already nearer than D_hit, which braking keeps; moving apart is no
    // worse, so they part.
    let dwa = filtered();
    let map = open_map();
    let mut fleet = vec![
        agv(9.75, 10.0, 0.0, 0.0, 0.0),
        agv(10.25, 10.0, 0.0, 0.0, 0.0),
    ];
    let targets = [DVec2::new(2.0, 10.0), DVec2::new(18.0, 10.0)];
    // Toward the other is refused, standing still is not.
    let toward = Control { v: 0.2, omega: 0.0 };
    assert!(!dwa.admissible(0, &fleet, toward, &map).unwrap());
    assert!(dwa.admissible(0, &fleet, Control::default(), &map).unwrap());
    for _ in 0..20 {
        let controls: Vec<Control> = (0..2)
            .map(|me| dwa.decide(me, &fleet, targets[me], &map))
            .collect();
        advance(&mut fleet, &controls, 1.0);
    }
    let apart = fleet[0].pose.position.distance(fleet[1].pose.position);
    assert!(apart > 5.0, "{fleet:?}");

    // An AGV 0.8 m from a wall leaves it the same way.
    let walled = raster(20.0, 20.0, &[(5, 9), (5, 10), (5, 11)]);
    let mut me = agv(6.8, 10.5, 0.0, 0.0, 0.0);
    for _ in 0..10 {
        let u = dwa.decide(0, &[me], DVec2::new(15.0, 10.5), &walled);
        me = AgvState {
            pose: me.pose.advance(u, 1.0),
            control: u,
        };
    }
    assert!(
        walled.exact_obstacle_distance(me.pose.position) > 3.0,
        "{me:?}"
    );
}

#[test]
fn configuration_is_checked() {
    let base = DwaConfig {
        safety_filter: true,
        ..DwaConfig::default()
    };
    assert_eq!(base.validate(), Ok(()));
    // A stop from full speed needs V/(A^v·Δt) sampling times.
    let creeping = DwaConfig {
        limits: MotionLimits {
            max_accel_mps2: 1.0 / (MAX_STOP_STEPS as f64 + 2.0),
            ..MotionLimits::PAPER
        },
        ..base
    };
    let err = creeping.validate().unwrap_err();
    assert!(matches!(err, DwaError::NoStop { .. }));
    assert!(
        err.to_string().starts_with("limits.max_accel_mps2"),
        "{err}"
    );
    assert!(
        err.to_string().contains(&MAX_STOP_STEPS.to_string()),
        "{err}"
    );
    // The filter off, the same limits are fine, but the filter's own
    // queries still refuse them.
    let off = DwaConfig {
        safety_filter: false,
        ..creeping
    };
    let dwa = Dwa::new(off).unwrap();
    let fleet = [agv(5.0, 5.0, 0.0, 0.0, 0.0)];
    assert!(matches!(
        dwa.admissible(0, &fleet, Control::default(), &open_map()),
        Err(DwaError::NoStop { .. })
    ));
    let bad = [
        (
            "hit_distance_m",
            DwaConfig {
                hit_distance_m: f64::NAN,
                ..base
            },
        ),
        (
            "safety_margin_m",
            DwaConfig {
                safety_margin_m: -0.1,
                ..base
            },
        ),
        (
            "safety_substeps",
            DwaConfig {
                safety_substeps: 0,
                ..base
            },
        ),
    ];
    for (field, config) in bad {
        let err = config.validate().expect_err(field);
        assert!(err.to_string().starts_with(field), "{field}: {err}");
    }
    // Bad queries are errors for the filter's queries too.
    let dwa = Dwa::new(base).unwrap();
    assert_eq!(
        dwa.admissible(3, &fleet, Control::default(), &open_map()),
        Err(DwaError::NoSuchAgv { me: 3, len: 1 })
    );
    let nan = Control {
        v: f64::NAN,
        omega: 0.0,
    };
    assert_eq!(dwa.admissible(0, &fleet, nan, &open_map()), Ok(false));
}
