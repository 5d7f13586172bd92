//! Each term of eqs. (10)-(11), the tie-breaking and the error paths on cases
//! computed by hand.

mod common;

use common::{agv, open_map, raster, straight_only};
use dwa_planner::{Candidate, Dwa, DwaConfig, DwaError};
use nav_core::{Control, DVec2, LocalPlanner, MotionLimits};

const TOL: f64 = 1e-12;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < TOL
}

/// The candidates of the first ω sample (all ω are 0 with `straight_only`).
fn first_row(dwa: &Dwa, all: Vec<Candidate>) -> Vec<Candidate> {
    all.into_iter().take(dwa.config().v_samples).collect()
}

#[test]
fn prog_is_the_distance_over_the_largest_in_the_window() {
    // From rest at the origin, v in {-0.2, 0, 0.2}; the target 1 m ahead is
    // then 1.2, 1.0 and 0.8 m away.
    let dwa = straight_only(3);
    let fleet = [agv(0.0, 0.0, 0.0, 0.0, 0.0)];
    let map = open_map();
    let row = first_row(
        &dwa,
        dwa.evaluate(0, &fleet, DVec2::new(1.0, 0.0), &map).unwrap(),
    );
    let expected = [-1.0, -1.0 / 1.2, -0.8 / 1.2];
    for (c, want) in row.iter().zip(expected) {
        assert!(close(c.prog, want), "{c:?} want prog {want}");
        assert_eq!((c.stob, c.dyob), (1.0, 1.0));
        assert!(close(c.score, 0.2 * want + 1.0 + 0.25));
    }
    assert_eq!(row[2].control, Control { v: 0.2, omega: 0.0 });
    assert!(close(row[2].position.x, 0.2) && row[2].position.y == 0.0);
    let best = dwa.best(0, &fleet, DVec2::new(1.0, 0.0), &map).unwrap();
    assert_eq!(best, row[2]);
}

#[test]
fn prog_is_zero_when_every_sample_reaches_the_target() {
    // With V = 0 every sample stays where the AGV is; standing on the target,
    // the largest distance is 0.
    let dwa = Dwa::new(DwaConfig {
        limits: MotionLimits {
            max_speed_mps: 0.0,
            ..MotionLimits::PAPER
        },
        ..DwaConfig::default()
    })
    .unwrap();
    let fleet = [agv(3.0, 4.0, 1.0, 0.0, 0.0)];
    let all = dwa
        .evaluate(0, &fleet, DVec2::new(3.0, 4.0), &open_map())
        .unwrap();
    assert!(all.iter().all(|c| c.prog == 0.0));
}

#[test]
fn stob_is_the_obstacle_distance_over_d_safe_capped_at_one() {
    // Blocked square [3, 4] x [0, 1]; at v = 1 the window is {0.8, 0.9, 1.0},
    // so from (1, 0.5) heading +x the predicted points are 1.2, 1.1 and 1.0 m
    // from the square.
    let dwa = straight_only(3);
    let map = raster(10.0, 5.0, &[(3, 0)]);
    let target = DVec2::new(9.0, 0.5);
    let row = first_row(
        &dwa,
        dwa.evaluate(0, &[agv(1.0, 0.5, 0.0, 1.0, 0.0)], target, &map)
            .unwrap(),
    );
    for (c, want) in row.iter().zip([0.6, 0.55, 0.5]) {
        assert!(close(c.stob, want), "{c:?} want stob {want}");
    }
    // 2.5 m to the side the distance exceeds D_safe = 2 m everywhere: capped.
    let row = first_row(
        &dwa,
        dwa.evaluate(0, &[agv(1.0, 3.5, 0.0, 1.0, 0.0)], target, &map)
            .unwrap(),
    );
    assert!(row.iter().all(|c| c.stob == 1.0));
    // Inside the obstacle the distance is 0.
    let row = first_row(
        &dwa,
        dwa.evaluate(0, &[agv(2.5, 0.5, 0.0, 1.0, 0.0)], target, &map)
            .unwrap(),
    );
    assert_eq!(row[2].stob, 0.0);
}

#[test]
fn dyob_is_the_closest_approach_over_k_steps() {
    // This AGV at the origin at 1 m/s, v in {0.8, 0.9, 1.0}; the other 4 m
    // ahead coming back at 0.5 m/s. Gaps |4 - k(0.5 + v)| for k = 1, 2, 3:
    // v = 0.8: 2.7, 1.4, 0.1;  v = 0.9: 2.6, 1.2, 0.2;  v = 1.0: 2.5, 1.0, 0.5.
    let fleet = [
        agv(0.0, 0.0, 0.0, 1.0, 0.0),
        agv(4.0, 0.0, std::f64::consts::PI, 0.5, 0.0),
    ];
    let map = open_map();
    let target = DVec2::new(10.0, 0.0);
    let cases: [(usize, [f64; 3]); 3] = [
        (1, [1.0, 1.0, 1.0]),
        (2, [0.7, 0.6, 0.5]),
        (3, [0.05, 0.1, 0.25]),
    ];
    for (k, want) in cases {
        let dwa = Dwa::new(DwaConfig {
            horizon_steps: k,
            ..*straight_only(3).config()
        })
        .unwrap();
        let row = first_row(&dwa, dwa.evaluate(0, &fleet, target, &map).unwrap());
        for (c, w) in row.iter().zip(want) {
            assert!((c.dyob - w).abs() < 1e-9, "K = {k}: {c:?} want dyob {w}");
        }
    }
    // Alone, dyob is 1.
    let dwa = straight_only(3);
    let row = first_row(&dwa, dwa.evaluate(0, &fleet[..1], target, &map).unwrap());
    assert!(row.iter().all(|c| c.dyob == 1.0));
}

#[test]
fn equal_scores_prefer_the_larger_speed() {
    // v in {-0.2, 0.2} from rest, target straight to the side: both samples are
    // equally far from it.
    let dwa = straight_only(2);
    let fleet = [agv(5.0, 5.0, 0.0, 0.0, 0.0)];
    let best = dwa
        .best(0, &fleet, DVec2::new(5.0, 9.0), &open_map())
        .unwrap();
    assert_eq!(best.control, Control { v: 0.2, omega: 0.0 });
}

#[test]
fn equal_scores_prefer_the_smaller_turn_then_the_negative_one() {
    // Standing on the target: every v = 0 sample ties, whatever its ω.
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let map = open_map();
    let fleet = [agv(5.0, 5.0, 0.3, 0.0, 0.0)];
    assert_eq!(
        dwa.decide(0, &fleet, DVec2::new(5.0, 5.0), &map),
        Control::default()
    );
    // With A^v = 0 at V = 0.2 the speed is fixed; for a target straight behind,
    // turning hardest either way gets nearest, and +Ω and -Ω tie exactly.
    let dwa = Dwa::new(DwaConfig {
        limits: MotionLimits {
            max_speed_mps: 0.2,
            max_accel_mps2: 0.0,
            ..MotionLimits::PAPER
        },
        ..DwaConfig::default()
    })
    .unwrap();
    let fleet = [agv(5.0, 5.0, 0.0, 0.2, 0.0)];
    let all = dwa.evaluate(0, &fleet, DVec2::new(0.0, 5.0), &map).unwrap();
    let turn = MotionLimits::PAPER.max_yaw_accel_radps2;
    let score_at = |omega: f64| {
        all.iter()
            .find(|c| c.control.omega == omega)
            .map(|c| c.score)
            .unwrap()
    };
    assert_eq!(score_at(turn), score_at(-turn));
    let best = dwa.decide(0, &fleet, DVec2::new(0.0, 5.0), &map);
    assert_eq!(
        best,
        Control {
            v: 0.2,
            omega: -turn
        }
    );
}

#[test]
fn bad_queries_are_errors_and_decide_brakes() {
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let map = open_map();
    let fleet = [
        agv(1.0, 1.0, 0.0, 0.5, 0.3),
        agv(f64::NAN, 1.0, 0.0, 0.0, 0.0),
    ];
    let target = DVec2::new(5.0, 5.0);
    assert_eq!(
        dwa.best(2, &fleet, target, &map),
        Err(DwaError::NoSuchAgv { me: 2, len: 2 })
    );
    assert_eq!(
        dwa.best(0, &fleet, target, &map),
        Err(DwaError::NonFiniteState { agv: 1 })
    );
    assert!(matches!(
        dwa.best(0, &fleet[..1], DVec2::new(f64::INFINITY, 0.0), &map),
        Err(DwaError::NonFiniteTarget(_))
    ));
    // Braking from (0.5, 0.3): as slow as the window allows, 0.3 m/s, and no turn.
    let brake = dwa.decide(0, &fleet, target, &map);
    assert!(close(brake.v, 0.3));
    assert_eq!(brake.omega, 0.0);
    assert_eq!(dwa.decide(7, &fleet, target, &map), Control::default());
}
