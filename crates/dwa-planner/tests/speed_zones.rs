#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Speed zones (docs/model.md §4, "Speed zones"): the window keeps within
//! the zone's share of V and Ω, reached at the acceleration limits, and an
//! AGV slows before it enters a zone ahead.

mod common;

use common::{advance, agv};
use dwa_planner::{Dwa, DwaConfig};
use nav_core::raster::RasterPlanningMap;
use nav_core::{DVec2, GridGeometry, LocalPlanner, MotionLimits};

/// A 40 m x 4 m corridor of 1 m cells, x in [20, 30) at `factor`.
fn corridor(factor: f64) -> RasterPlanningMap {
    let g = GridGeometry::new(40.0, 4.0, 1.0).unwrap();
    let factors = (0..g.len())
        .map(|k| {
            let c = g.cell(k);
            if (20..30).contains(&c.i) { factor } else { 1.0 }
        })
        .collect();
    RasterPlanningMap::new(g, vec![false; g.len()], 0.0).with_speed_factors(factors)
}

#[test]
fn the_window_keeps_to_the_zone_and_brakes_into_it() {
    let map = corridor(0.5);
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let l = MotionLimits::PAPER;
    let dt = dwa.config().sampling_time_s;
    // At rest inside the zone: up to A·Δt, as anywhere.
    let w = dwa.window_on(&agv(25.0, 2.0, 0.0, 0.0, 0.0), &map);
    assert_eq!(w.v_range().1, l.max_accel_mps2 * dt);
    // At the zone's limit inside it: never above it, and Ω halved too.
    let w = dwa.window_on(&agv(25.0, 2.0, 0.0, 0.5, 0.0), &map);
    assert_eq!(w.v_range().1, 0.5);
    let turning = agv(25.0, 2.0, 0.0, 0.5, 0.5 * l.max_yaw_rate_radps);
    assert_eq!(
        dwa.window_on(&turning, &map).omega_range().1,
        0.5 * l.max_yaw_rate_radps
    );
    // At full speed inside it: the one control of braking fully.
    let w = dwa.window_on(&agv(25.0, 2.0, 0.0, 1.0, 0.0), &map);
    let braked = 1.0 - l.max_accel_mps2 * dt;
    assert_eq!(w.v_range(), (braked, braked));
    // Outside, far from it, heading away: the plain window.
    let far = agv(5.0, 2.0, std::f64::consts::PI, 1.0, 0.0);
    assert_eq!(dwa.window_on(&far, &map), dwa.window(far.control));
    // Without zones: the plain window everywhere.
    let plain = corridor(1.0);
    let inside = agv(25.0, 2.0, 0.0, 1.0, 0.0);
    assert_eq!(dwa.window_on(&inside, &plain), dwa.window(inside.control));
}

#[test]
fn an_agv_crosses_a_zone_at_its_limit() {
    // Along the corridor from x = 2 to x = 38 through the 50 % zone.
    let map = corridor(0.5);
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let dt = dwa.config().sampling_time_s;
    let target = DVec2::new(38.0, 2.0);
    let mut fleet = [agv(2.0, 2.0, 0.0, 0.0, 0.0)];
    let (mut fastest_inside, mut fastest_outside) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        let c = dwa.decide(0, &fleet, target, &map);
        advance(&mut fleet, &[c], dt);
        let x = fleet[0].pose.position.x;
        if (20.0..30.0).contains(&x) {
            fastest_inside = fastest_inside.max(fleet[0].control.v);
        } else {
            fastest_outside = fastest_outside.max(fleet[0].control.v);
        }
        if (fleet[0].pose.position - target).length() < 0.5 {
            break;
        }
    }
    assert!(
        (fleet[0].pose.position - target).length() < 0.5,
        "it arrives"
    );
    // It looked ahead and braked before the zone: never above 0.5 m/s in it.
    assert!(
        fastest_inside <= 0.5,
        "{fastest_inside} m/s in a 0.5 m/s zone"
    );
    assert!(
        fastest_inside > 0.4,
        "it keeps moving in the zone: {fastest_inside}"
    );
    // And outside it drives at full speed.
    assert!(fastest_outside > 0.95, "{fastest_outside}");
}
