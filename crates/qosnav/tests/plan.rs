#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use std::collections::HashMap;

fn plan(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["plan", "--scenario", "scenarios/paper.json"];
    all.extend_from_slice(args);
    let o = qosnav(&all);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn se_by_cell(seed: &str) -> HashMap<(u64, u64), f64> {
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        seed,
    ]);
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            ((v[0].to_bits(), v[1].to_bits()), v[3])
        })
        .collect()
}

fn cells(p: &serde_json::Value) -> Vec<(f64, f64)> {
    p["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn dp_objective_is_the_sum_of_the_radio_map_along_its_cells() {
    let p = plan(&[
        "--planner",
        "dp",
        "--from",
        "5,5",
        "--to",
        "45,45",
        "--seed",
        "1",
    ]);
    assert_eq!(p["planner"], "dp");
    assert_eq!(
        p["slot_s"].as_f64().unwrap(),
        std::f64::consts::FRAC_1_SQRT_2
    );
    let cells = cells(&p);
    assert_eq!(cells.len() as u64, p["slots"].as_u64().unwrap());
    assert_eq!(cells[0], (5.25, 5.25));
    assert_eq!(*cells.last().unwrap(), (45.25, 45.25));
    let se = se_by_cell("1");
    // The planners add from the last slot back, as the Bellman recursion
    // does; in that order the sum is the same to the last bit.
    let sum = cells
        .iter()
        .rev()
        .fold(0.0, |acc, (x, y)| se[&(x.to_bits(), y.to_bits())] + acc);
    assert_eq!(sum, p["objective"].as_f64().unwrap());
    // Moves are to one of the 8 neighbours or stay.
    for w in cells.windows(2) {
        assert!(
            (w[0].0 - w[1].0).abs() <= 0.5 && (w[0].1 - w[1].1).abs() <= 0.5,
            "{w:?}"
        );
    }
}

#[test]
fn dp_beats_astar_on_the_same_map_with_more_slots() {
    let a = plan(&[
        "--planner",
        "astar",
        "--from",
        "5,5",
        "--to",
        "45,45",
        "--seed",
        "1",
    ]);
    let d = plan(&[
        "--planner",
        "dp",
        "--from",
        "5,5",
        "--to",
        "45,45",
        "--seed",
        "1",
    ]);
    let (na, nd) = (a["slots"].as_u64().unwrap(), d["slots"].as_u64().unwrap());
    assert_eq!(nd, (1.3 * na as f64).ceil() as u64);
    // Per slot, the DP trajectory sees a better link than the shortest path.
    let per_slot = |p: &serde_json::Value, n: u64| p["objective"].as_f64().unwrap() / n as f64;
    assert!(per_slot(&d, nd) > per_slot(&a, na));
    let tight = plan(&[
        "--planner",
        "dp",
        "--from",
        "5,5",
        "--to",
        "45,45",
        "--seed",
        "1",
        "--slack",
        "1",
    ]);
    assert_eq!(tight["slots"].as_u64().unwrap(), na);
}

#[test]
fn bad_requests_are_refused() {
    let base = [
        "plan",
        "--scenario",
        "scenarios/paper.json",
        "--planner",
        "dp",
    ];
    let run = |extra: &[&str]| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        qosnav(&v)
    };
    assert_refused(
        &run(&["--from", "5,5", "--to", "8.5,15"]),
        "--to (8.5, 15) m is inside an obstacle",
    );
    assert_refused(
        &run(&["--from", "25,12", "--to", "45,45"]),
        "--from (25, 12) m is inside an obstacle",
    );
    assert_refused(
        &run(&["--from", "5,5", "--to", "45,145"]),
        "--to (45, 145) m is outside the area [0, 50] x [0, 50] m",
    );
    assert_refused(
        &run(&["--from=-1,5", "--to", "45,45"]),
        "--from (-1, 5) m is outside the area [0, 50] x [0, 50] m",
    );
    assert_refused(
        &run(&["--from", "5,5", "--to", "45,45", "--slack", "0.5"]),
        "--slack: planning.slot_slack: must be at least 1, got 0.5",
    );
    // A slack the scenario would accept but whose DP table does not fit is
    // reported as that, not as a bad slack (`plan --slack 100` once was).
    let huge = run(&["--from", "5,5", "--to", "45,45", "--slack", "9"]);
    assert!(
        huge.status.success(),
        "{}",
        String::from_utf8_lossy(&huge.stderr)
    );
    assert_refused(&run(&["--from", "5;5", "--to", "45,45"]), "--from");
    assert_refused(
        &run(&["--from", "5,nan", "--to", "45,45"]),
        "not a finite number",
    );
    assert_refused(
        &qosnav(&[
            "plan",
            "--scenario",
            "scenarios/paper.json",
            "--planner",
            "rrt",
            "--from",
            "5,5",
            "--to",
            "45,45",
        ]),
        "rrt",
    );
}

#[test]
fn unreachable_goal_is_refused() {
    // A wall across the hall at x in [24, 26] cuts the west from the east.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(paper()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["obstacles"].as_array_mut().unwrap().push(serde_json::json!(
        {"kind": "rectangle", "name": "divider", "min_x_m": 24, "min_y_m": 0, "max_x_m": 26, "max_y_m": 50}
    ));
    let path = write(dir.path(), "split.json", &v.to_string());
    let o = qosnav(&[
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--planner",
        "astar",
        "--from",
        "5,5",
        "--to",
        "45,45",
    ]);
    assert_refused(&o, "cannot be reached");
    let o = qosnav(&[
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--planner",
        "dp",
        "--from",
        "5,5",
        "--to",
        "45,45",
    ]);
    assert_refused(&o, "cannot be reached");
}

/// A planner aimed at QoS plans as AGV 0 alone: with every cell's rate
/// B · SE above the requirement on `paper-aisles-qos.json` (35 Mbit/s at
/// 100 MHz needs SE 0.35), no slot is short and `dp-outage` plans the Σ SE
/// DP's trajectory; without a `qos` section it is refused, naming the flag.
#[test]
fn the_qos_planners_plan_alone_and_need_a_requirement() {
    let plan = |scenario: &str, planner: &str| {
        qosnav(&[
            "plan",
            "--scenario",
            scenario,
            "--planner",
            planner,
            "--from",
            "5,5",
            "--to",
            "45,45",
        ])
    };
    let qos = "scenarios/paper-aisles-qos.json";
    let dp: serde_json::Value = serde_json::from_slice(&plan(qos, "dp").stdout).unwrap();
    let outage = plan(qos, "dp-outage");
    assert_eq!(
        outage.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&outage.stderr)
    );
    let outage: serde_json::Value = serde_json::from_slice(&outage.stdout).unwrap();
    assert_eq!(outage["planner"], "dp-outage");
    assert_eq!(outage["cells"], dp["cells"]);
    assert_eq!(outage["objective"], dp["objective"]);
    assert_refused(
        &plan("scenarios/paper.json", "dp-load"),
        "--planner: dp-load aims at a required rate, and the scenario has no qos section",
    );
}
