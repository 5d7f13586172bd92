#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use serde_json::json;

#[test]
fn paper_scenario_validates() {
    let out = qosnav_ok(&["validate", "--scenario", "scenarios/paper.json"]);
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

/// The numbers of validate's roadmap line: vertices, edges and its verdict.
fn roadmap_line(stdout: &str) -> (usize, usize, &str) {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("roadmap (priority coordination, pitch "))
        .and_then(|l| l.split_once(" m): ").map(|(_, rest)| rest))
        .unwrap_or_else(|| panic!("no roadmap line in {stdout}"));
    let mut words = line.split_whitespace();
    let vertices = words.next().unwrap().parse().unwrap();
    assert_eq!(words.next(), Some("vertices,"), "{line}");
    let edges = words.next().unwrap().parse().unwrap();
    (vertices, edges, line)
}

/// Validate reports the roadmap priority coordination would move on
/// (docs/model.md §5, "Priority coordination"; §7), the one the library
/// builds, and the warehouse's 30 AGVs have their guarantee.
#[test]
fn validate_reports_the_warehouse_roadmap() {
    let out = qosnav_ok(&["validate", "--scenario", "scenarios/warehouse.json"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let (vertices, edges, line) = roadmap_line(&stdout);
    let path = workspace_root().join("scenarios/warehouse.json");
    let world = qosnav::World::new(qosnav::Scenario::load(&path).unwrap()).unwrap();
    let conditions = world.roadmap().unwrap().conditions();
    assert_eq!((vertices, edges), (conditions.vertices, conditions.edges));
    assert!(conditions.hold_for(30) && vertices > 30);
    assert!(
        line.ends_with(&format!(
            "edges; biconnected: yes; edges D_hit apart: yes; 30 AGVs < {vertices} vertices: the guarantee holds"
        )),
        "{line}"
    );
    // The lines before it are kept.
    let transport = stdout.find("transport points: 126").unwrap();
    assert!(transport < stdout.find("roadmap (").unwrap(), "{stdout}");
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The open hall with a block beside its middle into which a single-lane
/// dead end runs from the west, with transport point 4 at its end: every
/// roadmap vertex along the lane is a cut vertex.
fn dead_end(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/open-hall.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rectangle = |name: &str, [x0, y0, x1, y1]: [f64; 4]| json!({"kind": "rectangle", "name": name, "min_x_m": x0, "min_y_m": y0, "max_x_m": x1, "max_y_m": y1});
    // Free cells have their centres at least 3 m from both sides, 22.05
    // and 28.45 m: only the row of y = 25 to 25.5 m, up to x = 25 m before
    // the end wall.
    let obstacles = v["obstacles"].as_array_mut().unwrap();
    obstacles.push(rectangle("lane-south", [20.0, 17.0, 32.0, 22.05]));
    obstacles.push(rectangle("lane-north", [20.0, 28.45, 32.0, 33.0]));
    obstacles.push(rectangle("lane-end", [28.0, 22.05, 32.0, 28.45]));
    v["transport_points"][4] = json!({"name": "lane-end", "x_m": 24.75, "y_m": 25.25});
    // At 2 m the lane's vertices are its cells' centres, each a cut vertex
    // (the pitch rule would take 3 m for 3 AGVs, whose lattice meets the
    // lane at one vertex before its mouth).
    v["fleet"] = json!({"roadmap_pitch_m": 2.0});
    write(dir, "dead-end.json", &v.to_string())
}

#[test]
fn a_single_lane_dead_end_breaks_the_guarantee() {
    let dir = tempfile::tempdir().unwrap();
    let path = dead_end(dir.path());
    let out = qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let (_, _, line) = roadmap_line(&stdout);
    assert!(line.ends_with("the guarantee does not hold"), "{line}");
    assert!(line.contains("biconnected: no, "), "{line}");
    // The cut vertices named are on the lane, where the dead end is.
    let near = line.split("(near ").nth(1).unwrap();
    let named: Vec<(f64, f64)> = near
        .split(" m")
        .filter_map(|p| p.trim_start_matches([',', ' ']).strip_prefix('('))
        .map(|p| {
            let (x, y) = p.trim_end_matches(')').split_once(", ").unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    assert!(!named.is_empty() && named.len() <= 3, "{line}");
    for (x, y) in named {
        assert!(
            (y - 25.25f64).abs() <= 0.25 && x <= 25.0,
            "({x}, {y}) in {line}"
        );
    }
    // The points are all on the roadmap: no warning.
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A priority run on a layout without the guarantee says so once on stderr
/// and runs; one with it, or another coordination, says nothing.
#[test]
fn a_priority_run_warns_once_where_the_guarantee_does_not_hold() {
    let dir = tempfile::tempdir().unwrap();
    let dead_end = dead_end(dir.path());
    let run = |scenario: &str, coordination: &str, mcap: bool| {
        let out = dir.path().join("out.json");
        let mut args = vec![
            "simulate",
            "--scenario",
            scenario,
            "--method",
            "astar",
            "--coordination",
            coordination,
            "--trials",
            "2",
            "--duration-s",
            "30",
            "--out",
            out.to_str().unwrap(),
        ];
        let log = dir.path().join("one.mcap");
        if mcap {
            args.extend(["--mcap", log.to_str().unwrap()]);
        }
        let o = qosnav_ok(&args);
        assert!(out.exists());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let warned = run(dead_end.to_str().unwrap(), "priority", true);
    let lines: Vec<&str> = warned.lines().collect();
    assert_eq!(lines.len(), 1, "{warned}");
    assert!(
        lines[0].starts_with(
            "qosnav: warning: priority coordination's guarantee does not hold on this layout: "
        ) && lines[0].contains(" cut vert")
            && lines[0].ends_with("; running anyway"),
        "{warned}"
    );
    assert_eq!(run(dead_end.to_str().unwrap(), "reservations", false), "");
    assert_eq!(run("scenarios/open-hall.json", "priority", true), "");
}

/// With `fleet.roadmap_pitch_m` unset the roadmap is built at the coarsest
/// pitch of the ladder that connects every transport point and is spaced
/// (docs/model.md §5, "Priority coordination"): Nav2's warehouse map, whose
/// narrow aisles the 2 m and 1.75 m lattices do not reach, gets 1.5 m, and
/// a pitch that is set is kept even where it cuts points off.
#[test]
fn an_unset_pitch_is_the_coarsest_that_serves_every_point() {
    let path = workspace_root().join("scenarios/nav2-warehouse.json");
    let scenario = qosnav::Scenario::load(&path).unwrap();
    assert_eq!(scenario.fleet.roadmap_pitch_m, None);
    let serves = |pitch_m: Option<f64>| {
        let mut s = scenario.clone();
        s.fleet.roadmap_pitch_m = pitch_m;
        let world = qosnav::World::new(s).unwrap();
        let roadmap = world.roadmap().unwrap();
        let c = roadmap.conditions();
        (roadmap.pitch_m(), c.points_connected && c.spaced())
    };
    assert_eq!(serves(Some(2.0)), (2.0, false));
    assert_eq!(serves(Some(1.75)), (1.75, false));
    assert_eq!(serves(None), (1.5, true));
    let out = qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("roadmap (priority coordination, pitch 1.5 m): "),
        "{stdout}"
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A generated hall whose transport points the roadmap does not all connect
/// gets a warning naming the points cut off, besides the roadmap line. Since
/// edges follow lanes round corners every generated hall at the default
/// pitch is connected; a room hall at a 4 m pitch is not (rooms seed 1 was
/// the one case a search over every kind, seeds 0-29 and pitches 3-6 m
/// found).
#[test]
fn a_roadmap_that_does_not_connect_the_points_is_warned_of() {
    let (seed, world) = (0..30)
        .map(|seed| {
            let mut scenario = layouts::generate(layouts::Kind::Rooms, seed);
            scenario.fleet.roadmap_pitch_m = Some(4.0);
            (seed, qosnav::World::new(scenario).unwrap())
        })
        .find(|(_, w)| !w.roadmap().unwrap().conditions().points_connected)
        .expect(
            "a room hall of seeds 0..30 whose roadmap at a 4 m pitch does not connect its points",
        );
    let roadmap = world.roadmap().unwrap();
    let pieces = roadmap.graph().components();
    let points = &world.scenario().transport_points;
    let cut_off: Vec<&str> = (0..points.len())
        .filter(|&k| pieces[k] != pieces[0])
        .map(|k| points[k].name.as_str())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "hall.json", &layouts::to_json(world.scenario()));
    let out = qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let (_, _, line) = roadmap_line(&stdout);
    assert!(
        line.contains("; transport points not connected; ")
            && line.ends_with("the guarantee does not hold"),
        "seed {seed}: {line}"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let named = cut_off
        .iter()
        .take(3)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    let expected = format!(
        "qosnav: warning: the roadmap of priority coordination does not connect transport point{} {named}",
        if cut_off.len() == 1 { "" } else { "s" }
    );
    assert_eq!(stderr.lines().count(), 1, "seed {seed}: {stderr}");
    assert!(
        stderr.starts_with(&expected)
            && stderr.trim_end().ends_with(&format!(
                " with {} (fleet.roadmap_pitch_m 4): priority coordination cannot serve them",
                points[0].name
            )),
        "seed {seed}: {stderr}\nexpected {expected}"
    );
}
