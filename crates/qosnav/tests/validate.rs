#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use serde_json::json;

#[test]
fn paper_scenario_validates() {
    let out = qosnav(&["validate", "--scenario", "scenarios/paper.json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("100 x 100 cells of 0.5 m"), "{stdout}");
    assert!(
        stdout.contains("obstacles: 16 (12 rectangles, 4 circles, 0 polygons)"),
        "{stdout}"
    );
    assert!(stdout.contains("transport points: 8"), "{stdout}");
    let free: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("free cells: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("a free-cell count");
    // The hall interior at 3.2 m from the walls is 88 x 88 cells; shelves and
    // pillars with their 3 m clearance take more than half of it.
    assert!(free > 3000 && free < 7744, "{free}");
    assert!(out.stderr.is_empty());
}

#[test]
fn open_hall_validates() {
    let out = qosnav(&["validate", "--scenario", "scenarios/open-hall.json"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("free cells: 7744 of 10000"));
}

#[test]
fn every_bad_scenario_gets_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(paper()).unwrap();
    let cases: Vec<(std::path::PathBuf, &str)> = vec![
        (
            write(
                d,
                "unknown.json",
                &text.replacen("\"count\": 3", "\"count\": 3, \"colour\": \"red\"", 1),
            ),
            "agvs.colour: unknown field `colour`",
        ),
        (
            write(
                d,
                "unit.json",
                &text.replacen("\"height_m\": 15.0", "\"height_ft\": 49.2", 1),
            ),
            "base_station.height_ft: unknown field `height_ft` (wrong unit? this field is `height_m`)",
        ),
        (
            paper_with(d, "type.json", "/agvs/count", json!("three")),
            "agvs.count: invalid type: string \"three\"",
        ),
        (
            paper_with(d, "step.json", "/area/grid_step_m", json!(0)),
            "area.grid_step_m: must be positive, got 0",
        ),
        (
            paper_with(d, "bs.json", "/base_station/y_m", json!(51)),
            "base_station: (25, 51) m is outside the area",
        ),
        (
            paper_with(d, "tp-out.json", "/transport_points/0/x_m", json!(-5)),
            "transport_points[0]: (-5, 5) m is outside the area",
        ),
        (
            paper_with(d, "tp-few.json", "/agvs/count", json!(9)),
            "transport_points: 8 transport points are too few for 9 AGVs",
        ),
        (
            paper_with(
                d,
                "tp-dup.json",
                "/transport_points/7",
                json!({"x_m": 5, "y_m": 45}),
            ),
            "transport_points[7]: (5, 45) m duplicates transport_points[1]",
        ),
        (
            paper_with(
                d,
                "tp-busy.json",
                "/transport_points/4",
                json!({"x_m": 10, "y_m": 15}),
            ),
            "transport_points[4]: (10, 15) m is not free: the nearest obstacle is 1.000 m away, planning needs 3 m",
        ),
        (
            paper_with(
                d,
                "tp-inside.json",
                "/transport_points/4",
                json!({"x_m": 8.5, "y_m": 15}),
            ),
            "transport_points[4]: (8.5, 15) m is not free: the nearest obstacle is 0.000 m away",
        ),
        (
            write(d, "syntax.json", "{\n  \"area\": {\"width_m\": 50,}\n}"),
            "malformed JSON at line 2, column 26: trailing comma",
        ),
        (
            write(d, "empty.json", ""),
            "malformed JSON at line 1, column 0",
        ),
        (d.join("missing.json"), "missing.json: no such file"),
    ];
    for (path, needle) in cases {
        let out = qosnav(&["validate", "--scenario", path.to_str().unwrap()]);
        assert_refused(&out, needle);
    }
}

#[test]
fn bad_flags_get_one_line_and_exit_2() {
    assert_refused(&qosnav(&["validate"]), "--scenario");
    assert_refused(&qosnav(&["validate", "--scenario"]), "--scenario");
    assert_refused(&qosnav(&["validate", "--scenery", "x.json"]), "--scenery");
    assert_refused(&qosnav(&["frobnicate"]), "frobnicate");
}

#[test]
fn help_is_not_an_error() {
    let out = qosnav(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("validate"));
}
