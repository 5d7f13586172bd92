#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Around a Nav2 map's area everything is unknown, an obstacle like the
//! unknown pixels (docs/model.md §2, "Maps from Nav2"): the door at the
//! bottom edge of Nav2's warehouse map leads nowhere, and no AGV leaves the
//! area through it.

mod common;

use common::*;
use qosnav::{Scenario, World};

#[test]
fn no_agv_leaves_a_nav2_map_through_an_opening_at_its_edge() {
    let path = workspace_root().join("scenarios/nav2-warehouse.json");
    let world = World::new(Scenario::load(&path).unwrap()).unwrap();
    let (o, g) = (world.origin(), world.geometry());
    let mut rows = 0;
    for method in ["proposed", "astar"] {
        let dir = tempfile::tempdir().unwrap();
        let trace = dir.path().join("trace.csv");
        let out = qosnav_ok(&[
            "simulate",
            "--scenario",
            path.to_str().unwrap(),
            "--method",
            method,
            "--trials",
            "4",
            "--duration-s",
            "900",
            "--trace",
            trace.to_str().unwrap(),
            "--out",
            dir.path().join("s.json").to_str().unwrap(),
        ]);
        // No plan failed: before the rule, AGVs that drove out of the door
        // could not plan from where they were ("start ... is outside").
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("plans failed"), "{method}: {stderr}");
        let text = std::fs::read_to_string(&trace).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (x, y) = (col("x_m"), col("y_m"));
        for line in lines {
            let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
            assert!(
                (o.x..=o.x + g.width_m()).contains(&v[x])
                    && (o.y..=o.y + g.height_m()).contains(&v[y]),
                "{method}: ({}, {}) is off the area",
                v[x],
                v[y]
            );
            rows += 1;
        }
    }
    assert!(rows > 50_000, "{rows}");
}
