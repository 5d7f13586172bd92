#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Layouts from a Nav2 map (docs/model.md §2, "Maps from Nav2"): the sample
//! hall against brute force, the map frame in every output, and each kind
//! of broken map refused in one line with exit code 2.

mod common;

use common::*;
use nav_core::DVec2;
use qosnav::{Scenario, World};
use std::path::{Path, PathBuf};

fn ros_hall() -> PathBuf {
    workspace_root().join("scenarios/ros-hall.json")
}

#[test]
fn sample_hall_free_cells_match_brute_force_over_every_pixel_square() {
    let world = World::new(Scenario::load(&ros_hall()).unwrap()).unwrap();
    assert_eq!(world.origin(), DVec2::new(-12.3, -7.6));
    let grid = world.planning_map_grid();
    let pixels = grid.pixels().unwrap();
    // The blocked pixels straight from the image's bytes: black (occupied)
    // and map_saver's grey 205 (unknown, an obstacle by default).
    let pgm = std::fs::read(workspace_root().join("scenarios/maps/hall.pgm")).unwrap();
    let (w, h) = (400usize, 340usize);
    let body = &pgm[pgm.len() - w * h..];
    let blocked: Vec<(usize, usize)> = (0..w * h)
        .filter(|&k| body[k] == 0 || body[k] == 205)
        .map(|k| (k % w, h - 1 - k / w))
        .collect();
    assert_eq!(blocked.len(), pixels.blocked_count());
    for &(a, b) in &blocked {
        assert!(pixels.is_blocked(a, b));
    }
    // The circle of the scenario, in the engines' frame.
    let circle = DVec2::new(24.7, 2.4) - world.origin();
    let s = 0.1;
    let g = world.geometry();
    let mut free = 0;
    for k in 0..g.len() {
        let c = g.centre(g.cell(k));
        let mut best = (c.distance(circle) - 0.3).max(0.0);
        for &(a, b) in &blocked {
            let (a, b) = (a as f64, b as f64);
            let dx = (a * s - c.x).max(c.x - (a + 1.0) * s).max(0.0);
            let dy = (b * s - c.y).max(c.y - (b + 1.0) * s).max(0.0);
            best = best.min((dx * dx + dy * dy).sqrt());
        }
        let is_free = best >= 3.0;
        assert_eq!(
            world.planning_map().free_mask()[k],
            is_free,
            "cell {k} at {c}: {best}"
        );
        free += usize::from(is_free);
    }
    assert_eq!(free, grid.free_count());
    assert_eq!(free, 1176);
}

#[test]
fn validate_and_simulate_the_sample_hall() {
    let out = qosnav(&["validate", "--scenario", ros_hall().to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("origin (-12.3, -7.6) m"), "{text}");
    assert!(text.contains("free cells: 1176 of 5440"), "{text}");
}

/// Beside a Nav2 map a scenario needs no `obstacles`: the map is the layout
/// (docs/model.md §7). The sample hall without its extra column validates,
/// with more free cells than with it.
#[test]
fn a_map_scenario_needs_no_obstacles() {
    let dir = tempfile::tempdir().unwrap();
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ros_hall()).unwrap()).unwrap();
    json.as_object_mut().unwrap().remove("obstacles");
    let maps = workspace_root().join("scenarios/maps/hall.yaml");
    json["layout"]["ros_map"] = serde_json::json!(maps.to_str().unwrap());
    let path = dir.path().join("bare.json");
    std::fs::write(&path, json.to_string()).unwrap();
    let out = qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    let free = |t: &str| -> u64 {
        let at = t.find("free cells: ").unwrap() + "free cells: ".len();
        t[at..].split(' ').next().unwrap().parse().unwrap()
    };
    let with = qosnav_ok(&["validate", "--scenario", ros_hall().to_str().unwrap()]);
    assert!(
        free(&text) > free(&String::from_utf8(with.stdout).unwrap()),
        "{text}"
    );
}

/// A 4 x 2 pixel map of 1 m pixels at `origin`, one occupied pixel, and a
/// scenario on it; `yaml_extra` replaces or adds YAML lines.
fn tiny(dir: &Path, origin: &str, yaml: Option<&str>) -> PathBuf {
    let mut pgm = b"P5\n8 4\n255\n".to_vec();
    // Top row first: the occupied pixel is at the top right.
    let mut body = vec![254u8; 32];
    body[7] = 0;
    pgm.extend_from_slice(&body);
    std::fs::create_dir_all(dir.join("m")).unwrap();
    std::fs::write(dir.join("m/tiny.pgm"), pgm).unwrap();
    let default = format!(
        "image: tiny.pgm\nresolution: 1.0\norigin: [{origin}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
    write(dir, "m/tiny.yaml", yaml.unwrap_or(&default));
    write(
        dir,
        "s.json",
        &serde_json::json!({
            "layout": {"ros_map": "m/tiny.yaml"},
            "area": {"grid_step_m": 1.0},
            "planning": {"hit_distance_m": 0.25, "safety_margin_m": 0.25},
            "radio": {"shadowing": {"decorrelation_m": 2.0}},
            "base_station": {"x_m": 10.5, "y_m": -4.5},
            "agvs": {"count": 2},
            "obstacles": [],
            "transport_points": [{"x_m": 10.5, "y_m": -4.5}, {"x_m": 13.5, "y_m": -3.5}]
        })
        .to_string(),
    )
}

#[test]
fn outputs_are_in_the_map_frame() {
    let dir = tempfile::tempdir().unwrap();
    let s = tiny(dir.path(), "10.0, -5.0", None);
    let s = s.to_str().unwrap();
    let out = qosnav(&["radio-map", "--scenario", s]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 32);
    // Cell (0, 0) is centred half a cell from the origin; the occupied
    // pixel, the image's top right, is the map's last cell (17.5, -1.5).
    assert!(rows[0].starts_with("10.5,-4.5,"), "{}", rows[0]);
    assert!(
        rows[31].starts_with("17.5,-1.5,") && rows[31].ends_with(",0"),
        "{}",
        rows[31]
    );
    assert!(rows[0].ends_with(",1"));
    let out = qosnav(&[
        "plan",
        "--scenario",
        s,
        "--planner",
        "astar",
        "--from",
        "10.5,-4.5",
        "--to",
        "13.5,-3.5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["cells"][0], serde_json::json!([10.5, -4.5]));
    let out = qosnav(&[
        "plan",
        "--scenario",
        s,
        "--planner",
        "astar",
        "--from",
        "17.5,-1.5",
        "--to",
        "13.5,-3.5",
    ]);
    assert_refused(&out, "--from (17.5, -1.5) m is inside an obstacle");
    // A point outside the shifted area is named in the map frame.
    let text = std::fs::read_to_string(dir.path().join("s.json")).unwrap();
    write(dir.path(), "s.json", &text.replace("13.5", "3.5"));
    assert_refused(
        &qosnav(&["validate", "--scenario", s]),
        "transport_points[1]: (3.5, -3.5) m is outside the area",
    );
}

#[test]
fn broken_maps_are_one_line_and_exit_2() {
    let good = "image: tiny.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let cases = [
        (good.replace("0.0, 0.0]", "0.0, 0.5]"), "layout.ros_map: "),
        (
            good.replace("tiny.pgm", "missing.pgm"),
            "missing.pgm: no such file",
        ),
        (
            good.replace("tiny.pgm", "tiny.yaml"),
            "tiny.yaml: not a PNG or PGM/PPM/PBM image",
        ),
        (
            good.replace("negate: 0\n", ""),
            "tiny.yaml: missing key `negate`",
        ),
        (
            good.replace("resolution: 1.0\n", ""),
            "tiny.yaml: missing key `resolution`",
        ),
    ];
    for (yaml, needle) in cases {
        let dir = tempfile::tempdir().unwrap();
        let s = tiny(dir.path(), "0.0, 0.0", Some(&yaml));
        let out = qosnav(&["validate", "--scenario", s.to_str().unwrap()]);
        let line = assert_refused(&out, needle);
        assert!(line.contains("layout.ros_map"), "{line}");
    }
    let dir = tempfile::tempdir().unwrap();
    let s = tiny(
        dir.path(),
        "0.0, 0.0",
        Some(&good.replace("0.0, 0.0]", "0.0, 0.5]")),
    );
    assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "a yaw of 0.5 rad",
    );
    // An area size beside a map.
    let s = tiny(
        dir.path(),
        "0.0, 0.0",
        Some(&good.replace("resolution: 1.0", "resolution: 0.3")),
    );
    let text = std::fs::read_to_string(&s).unwrap();
    write(
        dir.path(),
        "s.json",
        &text.replace("\"grid_step_m\"", "\"width_m\":8,\"grid_step_m\""),
    );
    assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "area.width_m: not allowed with layout.ros_map",
    );
}

/// Nav2's own warehouse and depot maps, as nav2_bringup ships them, validate
/// and run with no `obstacles` and no area size: 30.18 m x 50.22 m and
/// 30.2 m x 15.35 m, covered by 0.5 m cells rounded up.
#[test]
fn nav2_s_shipped_maps_validate_and_run() {
    for (file, area, free) in [
        (
            "nav2-warehouse",
            "area: 30.5 m x 50.5 m, 61 x 101 cells of 0.5 m",
            "free cells: 3507 of 6161",
        ),
        (
            "nav2-depot",
            "area: 30.5 m x 15.5 m, 61 x 31 cells of 0.5 m",
            "free cells: 969 of 1891",
        ),
    ] {
        let path = workspace_root().join(format!("scenarios/{file}.json"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            !text.contains("\"obstacles\"") && !text.contains("width_m"),
            "{file}"
        );
        let out = qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]);
        let summary = String::from_utf8(out.stdout).unwrap();
        assert!(
            summary.contains(area) && summary.contains(free),
            "{file}: {summary}"
        );
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("s.json");
        qosnav_ok(&[
            "simulate",
            "--scenario",
            path.to_str().unwrap(),
            "--method",
            "astar",
            "--trials",
            "1",
            "--duration-s",
            "120",
            "--out",
            json.to_str().unwrap(),
        ]);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert!(
            s["summary"]["tasks_finished"].as_u64().unwrap() > 0,
            "{file}: {s}"
        );
    }
}

/// A map whose extent is not a whole number of cells: the grid covers it
/// rounded up, and the strip beyond the image is unknown, an obstacle unless
/// unknown pixels are free (docs/model.md §2, "Maps from Nav2").
#[test]
fn a_map_of_any_size_is_covered_to_whole_cells() {
    let dir = tempfile::tempdir().unwrap();
    // 8 x 4 pixels of 1.1 m at (10, -5): 8.8 m x 4.4 m under 9 x 5 cells.
    let yaml = "image: tiny.pgm\nresolution: 1.1\norigin: [10.0, -5.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let s = tiny(dir.path(), "10.0, -5.0", Some(yaml));
    let out = qosnav_ok(&["validate", "--scenario", s.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("area: 9 m x 5 m, 9 x 5 cells of 1 m"),
        "{text}"
    );
    assert!(
        text.contains("grid over the map: 0.200 m beyond the image in x and 0.600 m in y, to whole cells, count as unknown pixels (obstacles)"),
        "{text}"
    );
    // A point in the strip beyond the image is in an obstacle ...
    let json = std::fs::read_to_string(&s).unwrap();
    let beyond = json.replace("{\"x_m\":13.5,\"y_m\":-3.5}", "{\"x_m\":18.9,\"y_m\":-4.5}");
    assert_ne!(beyond, json);
    write(dir.path(), "s.json", &beyond);
    assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "transport_points[1]",
    );
    // ... and free where unknown pixels are.
    let free = beyond.replace(
        "\"ros_map\":\"m/tiny.yaml\"",
        "\"ros_map\":\"m/tiny.yaml\",\"unknown\":\"free\"",
    );
    assert_ne!(free, beyond);
    write(dir.path(), "s.json", &free);
    let out = qosnav_ok(&["validate", "--scenario", s.to_str().unwrap()]);
    assert!(
        String::from_utf8(out.stdout)
            .unwrap()
            .contains("count as unknown pixels (free)")
    );
}

#[test]
fn a_2000_by_2000_map_builds_its_world() {
    let dir = tempfile::tempdir().unwrap();
    let n = 2000usize;
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    // Walls, shelves every 5 m, unknown outside: 100 m x 100 m at 5 cm.
    for row in 0..n {
        for col in 0..n {
            let v = if row < 10 || col < 10 || row >= n - 10 || col >= n - 10 {
                205
            } else if row < 20
                || col < 20
                || row >= n - 20
                || col >= n - 20
                || (col % 100 < 20 && (200..1800).contains(&row))
            {
                0
            } else {
                254
            };
            pgm.push(v);
        }
    }
    std::fs::create_dir_all(dir.path().join("m")).unwrap();
    std::fs::write(dir.path().join("m/big.pgm"), pgm).unwrap();
    write(
        dir.path(),
        "m/big.yaml",
        "image: big.pgm\nresolution: 0.05\norigin: [-50.0, -50.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    let s = write(
        dir.path(),
        "s.json",
        &serde_json::json!({
            "layout": {"ros_map": "m/big.yaml"},
            "radio": {"shadowing": {"enabled": false}},
            "base_station": {"x_m": 0.0, "y_m": 0.0},
            "obstacles": [],
            "transport_points": [{"x_m": -45.75, "y_m": -44.75}, {"x_m": 45.75, "y_m": -44.75}, {"x_m": 0.25, "y_m": -44.75}]
        })
        .to_string(),
    );
    let scenario = Scenario::load(&s).unwrap();
    let start = std::time::Instant::now();
    let world = World::new(scenario).unwrap_or_else(|e| panic!("{e}"));
    let elapsed = start.elapsed().as_secs_f64();
    eprintln!("2000 x 2000 map: World::new took {elapsed:.3} s");
    assert_eq!(world.geometry().nx(), 200);
    // The time is printed for docs/performance.md, not checked: speed is
    // measured on a quiet machine, never asserted by a test.
}
