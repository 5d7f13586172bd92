//! Broken scenarios that once hung, panicked, gave non-finite results or
//! misleading messages: each is now refused with one short line naming the
//! field (docs/model.md §8).

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.

use scenario::{Scenario, ScenarioError, limits};
use serde_json::{Value, json};

const PAPER: &str = include_str!("../../../scenarios/paper.json");

fn paper() -> Value {
    serde_json::from_str(PAPER).unwrap()
}

/// The paper scenario with the value at each JSON pointer replaced.
fn with(changes: &[(&str, Value)]) -> String {
    let mut v = paper();
    for (pointer, value) in changes {
        *v.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("{pointer}")) = value.clone();
    }
    v.to_string()
}

/// The error of a refused scenario, checked to be one short line at `path`.
fn refused(text: &str, path: &str) -> ScenarioError {
    let e = Scenario::from_json(text).expect_err(path);
    let message = e.to_string();
    assert_eq!(e.path, path, "{message}");
    assert!(
        !message.contains('\n') && message.len() < 200,
        "{} chars: {message}",
        message.len()
    );
    e
}

fn message(changes: &[(&str, Value)], path: &str) -> String {
    refused(&with(changes), path).to_string()
}

#[test]
fn durations_that_hung_or_overflowed_are_too_long() {
    for d in [1e308, 1e39, 3.5e38, 2e38] {
        let m = message(
            &[("/simulation/duration_s", json!(d))],
            "simulation.duration_s",
        );
        assert!(m.contains("more than the limit of 268435455"), "{m}");
    }
    assert_eq!(
        message(
            &[("/simulation/duration_s", json!(1e308))],
            "simulation.duration_s"
        ),
        "simulation.duration_s: 1e308 s is 1e308 sampling times of 1 s, more than the limit of 268435455"
    );
    // Within the step limit but beyond the samples of a trial with 3 AGVs.
    assert_eq!(
        message(
            &[("/simulation/duration_s", json!(1e8))],
            "simulation.duration_s"
        ),
        "simulation.duration_s: 3 AGVs over 100000001 sampling times are 300000003 SE samples per trial, more than the limit of 268435456"
    );
}

#[test]
fn trial_counts_that_panicked_or_aborted_are_refused() {
    assert_eq!(
        message(
            &[("/simulation/trials", json!(u64::MAX))],
            "simulation.trials"
        ),
        "simulation.trials: must be at most 1000000, got 18446744073709551615"
    );
    message(
        &[("/simulation/trials", json!(1_000_000_000))],
        "simulation.trials",
    );
    // Within the trial limit, but the kept SE series would take 161 GiB.
    let m = message(
        &[("/simulation/trials", json!(1_000_000))],
        "simulation.trials",
    );
    assert!(
        m.ends_with("take 161.0 GiB, more than the budget of 8 GiB"),
        "{m}"
    );
    assert!(Scenario::from_json(&with(&[("/simulation/trials", json!(49_696))])).is_ok());
    message(
        &[("/simulation/trials", json!(49_697))],
        "simulation.trials",
    );
}

#[test]
fn values_that_made_the_link_non_finite_are_out_of_range() {
    assert_eq!(
        message(
            &[("/radio/shadowing/std_db", json!(1e6))],
            "radio.shadowing.std_db"
        ),
        "radio.shadowing.std_db: must be at most 20, got 1000000"
    );
    assert_eq!(
        message(&[("/radio/tx_power_mw", json!(1e308))], "radio.tx_power_mw"),
        "radio.tx_power_mw: 1e308 mW is 3080.0 dBm, outside -60 to 60 dBm"
    );
    assert_eq!(
        message(
            &[("/radio/carrier_ghz", json!(1e-308))],
            "radio.carrier_ghz"
        ),
        "radio.carrier_ghz: must be between 0.5 and 100, got 1e-308"
    );
    message(&[("/radio/noise_dbm", json!(-1e300))], "radio.noise_dbm");
    let custom = |a: f64, b: f64, c: f64| {
        vec![
            (
                "/radio/path_loss",
                json!({"model": "custom", "a": a, "b_db": b, "c": c}),
            ),
            ("/radio/shadowing/std_db", json!(4.0)),
        ]
    };
    message(&custom(0.0, 30.0, 2.0), "radio.path_loss.a");
    message(&custom(-2.0, 30.0, 2.0), "radio.path_loss.a");
    message(&custom(2.0, -1e300, 2.0), "radio.path_loss.b_db");
    message(&custom(2.0, 30.0, 1e300), "radio.path_loss.c");
    assert!(Scenario::from_json(&with(&custom(2.3, 32.4, 2.0))).is_ok());
    message(
        &[("/base_station/height_m", json!(1e300))],
        "base_station.height_m",
    );
    message(
        &[("/agvs/antenna_height_m", json!(1e300))],
        "agvs.antenna_height_m",
    );
}

#[test]
fn the_slot_slack_has_a_maximum() {
    assert_eq!(
        message(
            &[("/planning/slot_slack", json!(1e20))],
            "planning.slot_slack"
        ),
        "planning.slot_slack: must be at most 10, got 1e20"
    );
    assert!(Scenario::from_json(&with(&[("/planning/slot_slack", json!(10.0))])).is_ok());
}

#[test]
fn unknown_fields_of_every_path_loss_model_are_refused() {
    assert_eq!(
        message(
            &[(
                "/radio/path_loss",
                json!({"model": "inf-los", "a": 2.3, "anything": "x"})
            )],
            "radio.path_loss.a"
        ),
        "radio.path_loss.a: unknown field `a`"
    );
    for model in [
        "inf-sh-nlos",
        "inf-sl-nlos",
        "inf-dl-nlos",
        "inf-dh-nlos",
        "inf-los",
    ] {
        let pl = json!({"model": model, "anything": "x"});
        message(&[("/radio/path_loss", pl)], "radio.path_loss.anything");
    }
    let custom = json!({"model": "custom", "a": 2.3, "b_db": 32.4, "c": 2.0, "d": 1});
    let m = message(
        &[
            ("/radio/path_loss", custom),
            ("/radio/shadowing/std_db", json!(4.0)),
        ],
        "radio.path_loss.d",
    );
    assert!(m.contains("expected one of: a, b_db, c"), "{m}");
}

#[test]
fn every_struct_must_be_an_object() {
    let paper = paper();
    let pointers = [
        ("/area", "area"),
        ("/base_station", "base_station"),
        ("/agvs", "agvs"),
        ("/radio", "radio"),
        ("/radio/path_loss", "radio.path_loss"),
        ("/radio/shadowing", "radio.shadowing"),
        ("/planning", "planning"),
        ("/dwa", "dwa"),
        ("/simulation", "simulation"),
        ("/obstacles/0", "obstacles[0]"),
        ("/obstacles/12", "obstacles[12]"),
        ("/transport_points/0", "transport_points[0]"),
    ];
    for (pointer, path) in pointers {
        let Value::Object(fields) = paper.pointer(pointer).unwrap() else {
            panic!("{pointer} is an object in the paper scenario");
        };
        let positional: Vec<Value> = fields.values().cloned().collect();
        for array in [Value::Array(positional), json!([])] {
            let e = refused(&with(&[(pointer, array)]), path);
            let m = e.to_string();
            assert!(
                m.starts_with(&format!(
                    "{path}: expected an object with named fields, got an array"
                )),
                "{m}"
            );
        }
    }
    // The defect's own example, read positionally before.
    let e = refused(&with(&[("/area", json!([60, 60, 0.5]))]), "area");
    assert!(e.to_string().starts_with("area: expected an object"), "{e}");
    let e = Scenario::from_json("[[], [], []]").unwrap_err();
    assert!(
        e.to_string()
            .ends_with("a scenario is one JSON object, got an array"),
        "{e}"
    );
}

#[test]
fn halls_too_large_name_the_real_cause() {
    let hall = |w: f64, h: f64| vec![("/area/width_m", json!(w)), ("/area/height_m", json!(h))];
    assert_eq!(
        message(&hall(50_000.0, 50_000.0), "area"),
        "area: 50000 m x 50000 m in 0.5 m cells is 1e10 cells, more than the limit of 33554432"
    );
    assert_eq!(
        message(&hall(600.0, 600.0), "area"),
        "area: 600 m x 600 m needs an obstacle-distance raster of 36012001 nodes at 0.1 m, more than the limit of 33554432"
    );
    // The 400 m x 400 m hall of the big-hall benchmarks is admitted.
    assert!(Scenario::from_json(&with(&hall(400.0, 400.0))).is_ok());
    // A whole number of cells is still checked, after the size.
    message(&hall(50.3, 50.0), "area.grid_step_m");
    message(&[("/area/grid_step_m", json!(1e-6))], "area.grid_step_m");
    message(&hall(1e300, 50.0), "area.width_m");
}

#[test]
fn numbers_in_messages_are_compact() {
    let m = message(
        &[("/agvs/max_speed_mps", json!(1e308))],
        "agvs.max_speed_mps",
    );
    assert_eq!(m, "agvs.max_speed_mps: must be at most 100, got 1e308");
    let m = message(&[("/base_station/x_m", json!(1e308))], "base_station");
    assert_eq!(m, "base_station: (1e308, 25) m is outside the area");
    let m = message(
        &[("/obstacles/12/centre_x_m", json!(-1e308))],
        "obstacles[12].centre_x_m",
    );
    assert_eq!(
        m,
        "obstacles[12].centre_x_m: must be between -10000000 and 10000000, got -1e308"
    );
}

#[test]
fn engine_constraints_are_refused_with_the_scenario_field() {
    assert_eq!(
        message(
            &[("/planning/safety_margin_m", json!(0))],
            "planning.safety_margin_m"
        ),
        "planning.safety_margin_m: must be positive, got 0"
    );
    assert_eq!(
        message(&[("/dwa/v_samples", json!(1000))], "dwa.v_samples"),
        "dwa.v_samples: must be at most 64, got 1000"
    );
    message(&[("/dwa/omega_samples", json!(65))], "dwa.omega_samples");
    message(&[("/dwa/horizon_steps", json!(33))], "dwa.horizon_steps");
    message(&[("/dwa/alpha", json!(1e300))], "dwa.alpha");
    message(
        &[("/dwa/sampling_time_s", json!(1e300))],
        "dwa.sampling_time_s",
    );
    message(
        &[("/planning/dp_slot_s", json!(1e300))],
        "planning.dp_slot_s",
    );
    message(
        &[("/planning/hit_distance_m", json!(1e300))],
        "planning.hit_distance_m",
    );
    message(&[("/agvs/count", json!(2000))], "agvs.count");
    message(
        &[("/obstacles/12/radius_m", json!(1e8))],
        "obstacles[12].radius_m",
    );
    let thin = json!({"kind": "polygon", "vertices_m": [[0, 0], [1, -1e-12], [2, 0], [1, 1]]});
    let m = message(&[("/obstacles/0", thin)], "obstacles[0].vertices_m");
    assert!(
        m.ends_with("too thin to stay convex in single precision"),
        "{m}"
    );
}

#[test]
fn transport_points_closer_than_the_arrival_radius_name_both() {
    assert_eq!(
        message(
            &[("/transport_points/6", json!({"x_m": 12.5, "y_m": 15.25}))],
            "transport_points[6]"
        ),
        "transport_points[6]: (12.5, 15.25) m is 0.25 m from transport_points[4], not farther than agvs.arrival_radius_m (0.5 m)"
    );
    // Exactly the radius apart is too close for the fleet, too.
    message(
        &[("/transport_points/6", json!({"x_m": 12.5, "y_m": 15.5}))],
        "transport_points[6]",
    );
    let radius = [("/agvs/arrival_radius_m", json!(1e6))];
    message(&radius, "transport_points[1]");
}

#[test]
fn too_many_transport_points_are_refused_before_the_pairwise_check() {
    let points: Vec<Value> = (0..=limits::MAX_TRANSPORT_POINTS)
        .map(|k| json!({"x_m": 1.0 + (k % 64) as f64 * 0.75, "y_m": 1.0 + (k / 64) as f64 * 0.75}))
        .collect();
    let m = message(
        &[("/transport_points", Value::Array(points))],
        "transport_points",
    );
    assert_eq!(m, "transport_points: must be at most 4096, got 4097");
}

#[test]
fn trailing_content_is_refused() {
    for tail in [" {}", " x", "]", " 1"] {
        let e = Scenario::from_json(&format!("{PAPER}{tail}")).unwrap_err();
        assert_eq!(e.to_string(), "trailing content after the scenario object");
    }
    assert!(Scenario::from_json(&format!("{PAPER} \n\t ")).is_ok());
}

#[test]
fn fleet_margins_out_of_range_name_their_field() {
    for (field, value) in [
        ("replan_deviation_m", json!(0.0)),
        ("replan_deviation_m", json!(-1.0)),
        ("replan_deviation_m", json!(1e7)),
        ("tracking_margin_m", json!(-0.5)),
        ("hold_after_s", json!(1e5)),
        ("plan_wait_limit_s", json!(-1.0)),
        ("lookahead_m", json!(-0.1)),
        ("lookahead_m", json!(1e4)),
        ("against_lane_factor", json!(0.5)),
        ("against_lane_factor", json!(1e4)),
        ("off_route_factor", json!(0.99)),
        ("off_route_factor", json!(1e4)),
        ("contraflow_factor", json!(-0.5)),
        ("contraflow_factor", json!(1e4)),
        ("roadmap_pitch_m", json!(0.0)),
        ("roadmap_pitch_m", json!(0.1)),
        ("admission_stuck_share", json!(0.0)),
        ("admission_stuck_share", json!(1.5)),
        ("max_active_agvs", json!(0)),
    ] {
        let mut v = paper();
        v["fleet"] = json!({ field: value });
        refused(&v.to_string(), &format!("fleet.{field}"));
    }
    let mut v = paper();
    v["fleet"] = json!({"replan_deviation_m": 4.0});
    let s = Scenario::from_json(&v.to_string()).unwrap();
    assert_eq!(s.fleet.replan_deviation_m, 4.0);
}
