#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Nav2's keepout and speed masks (docs/model.md §2, "Keepout and speed
//! zones"; §3 and §4, "Speed zones"): what they block, how fast the AGVs
//! go, and the bad masks a user may bring.

mod common;

use common::*;
use nav_core::DVec2;
use qosnav::{Scenario, World};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    workspace_root().join(format!("scenarios/{name}.json"))
}

fn validate(path: &Path) -> String {
    String::from_utf8(qosnav_ok(&["validate", "--scenario", path.to_str().unwrap()]).stdout)
        .unwrap()
}

/// Nav2's shipped masks: the keepout zones take free cells away, the speed
/// zones count the pixels nav2_params.yaml's filter limits.
#[test]
fn nav2_s_masks_validate() {
    for (name, free_without, free_with, zones) in [
        (
            "nav2-depot",
            "free cells: 969 of 1891",
            "free cells: 842 of 1891",
            "speed zones: maps/nav2/depot_speed.yaml (type percent, base 100, multiplier -1): 57947 pixels limited, the slowest to 50 % of the AGVs' speed and yaw-rate limits",
        ),
        (
            "nav2-warehouse",
            "free cells: 3507 of 6161",
            "free cells: 3393 of 6161",
            "speed zones: maps/nav2/warehouse_speed.yaml (type percent, base 100, multiplier -1): 299780 pixels limited, the slowest to 80 % of the AGVs' speed and yaw-rate limits",
        ),
    ] {
        let plain = validate(&scenario(name));
        assert!(plain.contains(free_without), "{plain}");
        assert!(!plain.contains("keepout") && !plain.contains("speed zones"));
        let masked = validate(&scenario(&format!("{name}-zones")));
        assert!(masked.contains(free_with), "{masked}");
        assert!(masked.contains(zones), "{masked}");
        assert!(masked.contains("keepout: maps/nav2/"), "{masked}");
    }
}

/// An 8 x 4 pixel map of 1 m pixels with origin (10, -5), a keepout mask
/// and a speed mask beside it; `keepout` and `speed` are the masks' images
/// (top row first).
fn tiny(dir: &Path, keepout: &[u8; 32], speed: &[u8; 32], extra: serde_json::Value) -> PathBuf {
    std::fs::create_dir_all(dir.join("m")).unwrap();
    let pgm = |name: &str, body: &[u8]| {
        let mut bytes = b"P5\n8 4\n255\n".to_vec();
        bytes.extend_from_slice(body);
        std::fs::write(dir.join("m").join(name), bytes).unwrap();
    };
    pgm("map.pgm", &[254u8; 32]);
    pgm("keepout.pgm", keepout);
    pgm("speed.pgm", speed);
    let yaml = |image: &str, mode: &str, occupied: f64, free: f64| {
        format!(
            "image: {image}\nmode: {mode}\nresolution: 1.0\norigin: [10.0, -5.0, 0.0]\nnegate: 0\noccupied_thresh: {occupied}\nfree_thresh: {free}\n"
        )
    };
    write(dir, "m/map.yaml", &yaml("map.pgm", "trinary", 0.65, 0.196));
    write(
        dir,
        "m/keepout.yaml",
        &yaml("keepout.pgm", "trinary", 0.65, 0.196),
    );
    write(dir, "m/speed.yaml", &yaml("speed.pgm", "scale", 1.0, 0.0));
    let mut s = serde_json::json!({
        "layout": {"ros_map": "m/map.yaml", "keepout": "m/keepout.yaml", "speed": "m/speed.yaml"},
        "area": {"grid_step_m": 1.0},
        "planning": {"hit_distance_m": 0.25, "safety_margin_m": 0.25},
        "radio": {"shadowing": {"decorrelation_m": 2.0}},
        "base_station": {"x_m": 10.5, "y_m": -4.5},
        "agvs": {"count": 2},
        "transport_points": [{"x_m": 10.5, "y_m": -4.5}, {"x_m": 17.5, "y_m": -4.5}]
    });
    for (pointer, value) in extra.as_object().unwrap() {
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        s.pointer_mut(parent).unwrap()[key] = value.clone();
    }
    write(dir, "s.json", &s.to_string())
}

/// Black pixels of a mask image at the given (column, row from the top).
fn image(black: &[(usize, usize)], grey: u8) -> [u8; 32] {
    let mut body = [grey; 32];
    for &(c, r) in black {
        body[r * 8 + c] = 0;
    }
    body
}

#[test]
fn a_keepout_zone_blocks_planning_not_the_radio() {
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    // The keepout's column 4, top to bottom but the bottom row: the AGVs
    // pass below it.
    let wall = image(&[(4, 0), (4, 1), (4, 2)], 254);
    let open = tiny(dir.path(), &none, &none, serde_json::json!({}));
    let open_world = World::new(Scenario::load(&open).unwrap()).unwrap();
    let csv = |path: &Path| {
        let out = qosnav_ok(&["radio-map", "--scenario", path.to_str().unwrap()]);
        String::from_utf8(out.stdout).unwrap()
    };
    let open_csv = csv(&open);
    let kept = tiny(dir.path(), &wall, &none, serde_json::json!({}));
    let kept_world = World::new(Scenario::load(&kept).unwrap()).unwrap();
    let free = |w: &World| w.planning_map().free_mask().iter().filter(|f| **f).count();
    // Three pixels of 1 m kept out; with 0.5 m clearance their neighbours'
    // centres, 0.5 m from them, stay free.
    assert_eq!(free(&open_world), 32);
    assert_eq!(free(&kept_world), 32 - 3);
    let g = *kept_world.planning_map().geometry();
    for r in 0..3 {
        let cell = nav_core::Cell::new(4, 3 - r);
        assert!(!kept_world.planning_map().is_free(cell), "row {r}");
        assert!(open_world.planning_map().is_free(cell));
    }
    assert!(kept_world.planning_map().is_free(nav_core::Cell::new(4, 0)));
    assert_eq!(g.nx(), 8);
    // The radio does not see keepout zones: the same SNR everywhere, only
    // the free column differs.
    let without_free = |text: &str| {
        text.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    let kept_csv = csv(&kept);
    assert_ne!(open_csv, kept_csv);
    assert_eq!(without_free(&open_csv), without_free(&kept_csv));
}

#[test]
fn speed_mask_values_are_read_as_nav2_s_speed_filter_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    // Greys of the scale mode with occupied 1, free 0: value
    // rint(100 (255 - p) / 255). 127 gives 50, 191 gives 25, 0 gives 100
    // (limit 0: Nav2's "no limit"), 254 gives 0 (no limit).
    let mut speed = [254u8; 32];
    speed[24] = 127; // column 0 of the bottom row
    speed[25] = 191;
    speed[26] = 0;
    // The factors at the bottom row's first four pixels, under a filter.
    let factors = |filter: serde_json::Value| {
        let s = tiny(dir.path(), &none, &speed, filter);
        let w = World::new(Scenario::load(&s).unwrap()).unwrap();
        [0.5, 1.5, 2.5, 3.5].map(|x| w.planning_map().speed_factor(DVec2::new(x, 0.5)))
    };
    assert_eq!(factors(serde_json::json!({})), [0.5, 0.75, 1.0, 1.0]);
    // Absolute limits in m/s, against the AGVs' 1 m/s: base 0, multiplier
    // 0.01 makes 50 into 0.5 m/s, 25 into 0.25 m/s, 100 into 1 m/s (no
    // limit at the AGVs' own speed).
    let absolute = serde_json::json!({"type": "absolute", "base": 0.0, "multiplier": 0.01});
    assert_eq!(
        factors(serde_json::json!({"/layout/speed_filter": absolute})),
        [0.5, 0.25, 1.0, 1.0]
    );
    // Percent limits beyond [0, 100] are no limit.
    let shifted = serde_json::json!({"type": "percent", "base": 120.0, "multiplier": -1.0});
    assert_eq!(
        factors(serde_json::json!({"/layout/speed_filter": shifted})),
        [0.7, 0.95, 0.2, 1.0]
    );
}

/// The trace's rows by (trial, AGV), in time order.
fn rows_by_agv(trace: &str) -> HashMap<(u64, u64), Vec<HashMap<String, f64>>> {
    let mut lines = trace.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut by: HashMap<(u64, u64), Vec<HashMap<String, f64>>> = HashMap::new();
    for line in lines {
        let row: HashMap<String, f64> = header
            .iter()
            .cloned()
            .zip(line.split(',').map(|v| v.parse::<f64>().unwrap()))
            .collect();
        by.entry((row["trial"] as u64, row["agv"] as u64))
            .or_default()
            .push(row);
    }
    by
}

/// In Nav2's depot with its speed mask, every control an AGV applies keeps
/// to the speed and yaw-rate limits of the zone it is in, or brakes towards
/// them at the full acceleration limits (docs/model.md §4, "Speed zones").
#[test]
fn agvs_keep_to_their_zone_s_limits() {
    let path = scenario("nav2-depot-zones");
    let world = World::new(Scenario::load(&path).unwrap()).unwrap();
    let origin = world.origin();
    let a = &world.scenario().agvs;
    let (v_max, w_max) = (a.max_speed_mps, a.max_yaw_rate_degps.to_radians());
    let dt = world.scenario().dwa.sampling_time_s;
    let (dv, dw) = (
        a.max_accel_mps2 * dt,
        a.max_yaw_accel_degps2.to_radians() * dt,
    );
    for (method, coordination) in [
        ("astar", "none"),
        ("proposed", "none"),
        ("proposed", "priority"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let trace = dir.path().join("trace.csv");
        let out = dir.path().join("s.json");
        qosnav_ok(&[
            "simulate",
            "--scenario",
            path.to_str().unwrap(),
            "--method",
            method,
            "--coordination",
            coordination,
            "--trials",
            "2",
            "--duration-s",
            "1500",
            "--trace",
            trace.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let text = std::fs::read_to_string(&trace).unwrap();
        let mut in_zones = 0;
        for rows in rows_by_agv(&text).values() {
            for pair in rows.windows(2) {
                let (before, now) = (&pair[0], &pair[1]);
                let p = DVec2::new(now["x_m"], now["y_m"]) - origin;
                let f = world.planning_map().speed_factor(p);
                if f < 1.0 {
                    in_zones += 1;
                }
                let within = |x: f64, cap: f64, step: f64, prev: f64| {
                    x.abs() <= cap + 1e-12 || (x.abs() - (prev.abs() - step)).abs() <= 1e-12
                };
                assert!(
                    within(now["v_mps"], f * v_max, dv, before["v_mps"]),
                    "{method}/{coordination}: v {} at {p} in a zone of {f}",
                    now["v_mps"]
                );
                assert!(
                    within(now["omega_radps"], f * w_max, dw, before["omega_radps"]),
                    "{method}/{coordination}: ω {} at {p} in a zone of {f}",
                    now["omega_radps"]
                );
            }
        }
        // Not a vacuous check: hundreds of controls of every run were
        // applied in zones.
        assert!(in_zones > 200, "{method}/{coordination}: {in_zones}");
    }
}

#[test]
fn reservations_are_refused_on_a_map_with_speed_zones() {
    let path = scenario("nav2-depot-zones");
    let out = qosnav(&[
        "simulate",
        "--scenario",
        path.to_str().unwrap(),
        "--method",
        "proposed",
        "--coordination",
        "reservations",
        "--trials",
        "1",
        "--duration-s",
        "10",
    ]);
    assert_refused(
        &out,
        "--coordination: reservations cannot plan around the speed zones",
    );
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    let s = tiny(
        dir.path(),
        &none,
        &none,
        serde_json::json!({"/agvs/count": 1}),
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
    v["fleet"] = serde_json::json!({"coordination": "reservations"});
    let s = write(dir.path(), "r.json", &v.to_string());
    assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "layout.speed: speed zones cannot be planned against reservations",
    );
}

#[test]
fn bad_masks_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    let s = tiny(dir.path(), &none, &none, serde_json::json!({}));
    let run = |edit: serde_json::Value| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
        for (k, value) in edit.as_object().unwrap() {
            v["layout"][k] = value.clone();
        }
        let bad = write(dir.path(), "bad.json", &v.to_string());
        qosnav(&["validate", "--scenario", bad.to_str().unwrap()])
    };
    assert_refused(
        &run(serde_json::json!({"keepout": ""})),
        "layout.keepout: must name",
    );
    assert_refused(
        &run(serde_json::json!({"speed": "m/none.yaml"})),
        "layout.speed: ",
    );
    assert_refused(
        &run(serde_json::json!({"speed_filter": {"type": "percent", "base": null}})),
        "layout.speed_filter.base",
    );
    assert_refused(
        &run(serde_json::json!({"speed_filter": {"type": "fast"}})),
        "layout.speed_filter.type",
    );
    // A mask on another frame than the map's.
    write(
        dir.path(),
        "m/shifted.yaml",
        "image: keepout.pgm\nresolution: 1.0\norigin: [10.5, -5.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    // A mask's own place and pixels are checked as the map's are.
    write(
        dir.path(),
        "m/fine.yaml",
        "image: speed.pgm\nmode: scale\nresolution: 0.0001\norigin: [10.0, -5.0, 0.0]\nnegate: 0\noccupied_thresh: 1.0\nfree_thresh: 0.0\n",
    );
    assert_refused(
        &run(serde_json::json!({"speed": "m/fine.yaml"})),
        "`resolution` 0.0001 m is below the smallest pixel",
    );
    let line = assert_refused(
        &run(serde_json::json!({"keepout": "m/shifted.yaml"})),
        "layout.keepout: the mask is 8 x 4 pixels of 1 m at (10.5, -5), the map 8 x 4 pixels of 1 m at (10, -5): a mask must lie on the map pixel for pixel",
    );
    assert!(!line.contains("panicked"));
}

/// What the layout picture and the MCAP scene draw of a map's obstacle
/// pixels, the keepout mask's among them, is in the map frame: on a map
/// whose origin is (10, -5), the keepout's column 4 (rows 0 to 2 from the
/// top) is the square [14, 15] x [-4, -1].
#[test]
fn drawn_pixel_obstacles_are_in_the_map_frame() {
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    let wall = image(&[(4, 0), (4, 1), (4, 2)], 254);
    let s = tiny(dir.path(), &wall, &none, serde_json::json!({}));
    let world = World::new(Scenario::load(&s).unwrap()).unwrap();
    let runs: Vec<_> = qosnav::scene::pixel_runs(&world)
        .iter()
        .map(|o| match o.shape() {
            nav_core::Shape::Rectangle { min, max } => (min.x, min.y, max.x, max.y),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(
        runs,
        vec![
            (14.0, -4.0, 15.0, -3.0),
            (14.0, -3.0, 15.0, -2.0),
            (14.0, -2.0, 15.0, -1.0)
        ]
    );
}

/// No output may replace a file the scenario names: the map's YAML and
/// image, a mask's, the imported radio map (docs/model.md §7, Outputs).
#[test]
fn an_output_onto_a_file_the_scenario_names_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let none = image(&[], 254);
    let s = tiny(dir.path(), &none, &none, serde_json::json!({}));
    let m = dir.path().join("m");
    let contents =
        || ["map.pgm", "keepout.yaml", "speed.pgm"].map(|f| std::fs::read(m.join(f)).unwrap());
    let before = contents();
    let scenario = s.to_str().unwrap();
    let simulate = |flag| {
        let run = ["simulate", "--scenario", scenario, "--method", "astar"];
        [&run[..], &["--trials", "1", "--duration-s", "5", flag]].concat()
    };
    for (args, file) in [
        (simulate("--out"), "map.pgm"),
        (
            vec!["radio-map", "--scenario", scenario, "--out"],
            "keepout.yaml",
        ),
        (simulate("--trace"), "speed.pgm"),
    ] {
        let target = m.join(file);
        let mut args = args.clone();
        args.push(target.to_str().unwrap());
        let line = assert_refused(&qosnav(&args), "which the command reads");
        assert!(line.contains(file), "{line}");
    }
    assert_eq!(before, contents());
}
