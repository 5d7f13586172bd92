//! `qosnav validate` runs exactly the checks a run makes (docs/model.md §7):
//! what only the built world can show is refused by validate too, with the
//! field named.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.

mod common;

use common::{assert_refused, paper_with, qosnav, write};
use serde_json::json;

fn validate(path: &std::path::Path) -> std::process::Output {
    qosnav(&["validate", "--scenario", path.to_str().unwrap()])
}

fn simulate(path: &std::path::Path) -> std::process::Output {
    qosnav(&[
        "simulate",
        "--scenario",
        path.to_str().unwrap(),
        "--method",
        "astar",
        "--trials",
        "1",
        "--duration-s",
        "60",
    ])
}

#[test]
fn a_walled_in_transport_point_is_refused_by_validate_and_simulate() {
    let dir = tempfile::tempdir().unwrap();
    // A closed box of 1 m walls around (45, 45): its centre is 5 m from every
    // wall, so it is free, but no free cell leads out.
    let wall = |x0: f64, y0: f64, x1: f64, y1: f64| json!({"kind": "rectangle", "min_x_m": x0, "min_y_m": y0, "max_x_m": x1, "max_y_m": y1});
    let scenario = json!({
        "area": {"width_m": 60.0, "height_m": 60.0},
        "base_station": {"x_m": 30.0, "y_m": 30.0},
        "obstacles": [
            wall(39.0, 39.0, 51.0, 40.0),
            wall(39.0, 50.0, 51.0, 51.0),
            wall(39.0, 40.0, 40.0, 50.0),
            wall(50.0, 40.0, 51.0, 50.0),
        ],
        "transport_points": [
            {"x_m": 10.0, "y_m": 10.0},
            {"x_m": 20.0, "y_m": 10.0},
            {"x_m": 10.0, "y_m": 20.0},
            {"x_m": 45.0, "y_m": 45.0},
        ],
    });
    let path = write(dir.path(), "walled.json", &scenario.to_string());
    let needle = "transport_points[3]: (45, 45) m cannot be reached";
    assert_refused(&validate(&path), needle);
    assert_refused(&simulate(&path), needle);
}

#[test]
fn a_shadowing_without_torus_is_refused_by_validate() {
    let dir = tempfile::tempdir().unwrap();
    let path = paper_with(
        dir.path(),
        "far.json",
        "/radio/shadowing",
        json!({"decorrelation_m": 1e6}),
    );
    let line = assert_refused(&validate(&path), "radio.shadowing");
    assert_eq!(line, assert_refused(&simulate(&path), "radio.shadowing"));
}
