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

/// A decorrelation distance long against the hall would make the exact
/// embedding's torus search run for seconds and fail (docs/model.md §8): it
/// is refused by the file's checks instead, by both commands alike.
#[test]
fn a_decorrelation_too_long_for_the_hall_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = paper_with(
        dir.path(),
        "far.json",
        "/radio/shadowing",
        json!({"decorrelation_m": 26.0}),
    );
    let line = assert_refused(
        &validate(&path),
        "radio.shadowing.decorrelation_m: must be at most 25 m, half the area's longer side (beyond it the field is nearly constant over the hall), got 26",
    );
    assert_eq!(
        line,
        assert_refused(&simulate(&path), "radio.shadowing.decorrelation_m")
    );
}

/// Huge counts and durations are refused against the limits of
/// docs/model.md §8 before anything of their size is allocated (they used to
/// hang, panic with "capacity overflow" or abort on allocation).
#[test]
fn runs_beyond_the_limits_are_refused_before_allocating() {
    let run = |flags: &[&str]| {
        let mut args = vec![
            "simulate",
            "--scenario",
            "scenarios/paper.json",
            "--method",
            "astar",
        ];
        args.extend_from_slice(flags);
        qosnav(&args)
    };
    for (flags, needle) in [
        (&["--trials", "18446744073709551615"][..], "--trials: "),
        (&["--trials", "1000000000"][..], "--trials: "),
        (
            &["--trials", "1", "--duration-s", "1e39"][..],
            "--duration-s: ",
        ),
        (
            &["--trials", "1", "--duration-s", "3.5e38"][..],
            "--duration-s: ",
        ),
        (
            &["--trials", "1", "--duration-s", "2e38"][..],
            "--duration-s: ",
        ),
        (
            &["--trials", "100000", "--duration-s", "3600"][..],
            "--trials: ",
        ),
    ] {
        let line = assert_refused(&run(flags), needle);
        assert!(line.len() < 200, "{line}");
    }
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.csv");
    let line = assert_refused(
        &run(&["--trials", "20000", "--trace", trace.to_str().unwrap()]),
        "--trace: ",
    );
    assert!(line.contains("budget"), "{line}");
    assert!(!trace.exists());
}

/// A lattice so fine that the decorrelation spans too many cells would make
/// the torus search run for seconds (and fail): refused at once.
#[test]
fn a_decorrelation_of_too_many_cells_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = paper_with(dir.path(), "fine.json", "/area/grid_step_m", json!(0.1));
    let line = assert_refused(
        &validate(&path),
        "radio.shadowing.decorrelation_m: must be at most 10 m, 100 cells of 0.1 m (the exact shadowing embedding's torus grows with the distance in cells; a coarser area.grid_step_m allows more), got 20",
    );
    assert_eq!(line, assert_refused(&simulate(&path), "radio.shadowing"));
}
