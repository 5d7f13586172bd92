//! Imported radio maps (docs/model.md §1, "Imported maps") through the
//! binary: a .npy the test writes, a CSV export imported back to the last
//! bit, and malformed files refused in one line.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use std::path::Path;

/// The paper scenario with `radio.import` set, written into `dir`.
fn with_import(dir: &Path, name: &str, import: serde_json::Value) -> String {
    let text = std::fs::read_to_string(paper()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["radio"]["import"] = import;
    write(dir, name, &v.to_string())
        .to_str()
        .unwrap()
        .to_string()
}

fn radio_map(scenario: &str, extra: &[&str]) -> String {
    let mut args = vec!["radio-map", "--scenario", scenario];
    args.extend_from_slice(extra);
    let o = qosnav(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn a_csv_export_imports_back_to_the_last_bit() {
    let dir = tempfile::tempdir().unwrap();
    let paper = paper();
    let paper = paper.to_str().unwrap();
    let exported = radio_map(paper, &["--seed", "1", "--trial", "0"]);
    write(dir.path(), "map.csv", &exported);
    let scenario = with_import(
        dir.path(),
        "s.json",
        serde_json::json!({"format": "csv", "path": "map.csv"}),
    );
    // Any seed and trial: the imported map is the whole link.
    let imported = radio_map(&scenario, &["--seed", "9", "--trial", "4"]);
    assert_eq!(imported, exported);
}

#[test]
fn a_npy_of_a_known_gain_is_read_at_the_cell_centres() {
    // Path gain -40 dB - 0.3 dB/m along x - 0.1 dB/m along y, over 50 x 50 m
    // at 2 m x 1 m cells (rows growing with +y, Sionna's convention): the
    // planning centres lie between the map's, where bilinear resampling of a
    // gain linear in dB is exact.
    let dir = tempfile::tempdir().unwrap();
    let (nx, ny) = (25usize, 50usize);
    let mut values = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64 * 2.0 + 1.0, j as f64 + 0.5);
            values.push(10f64.powf((-40.0 - 0.3 * x - 0.1 * y) / 10.0) as f32);
        }
    }
    std::fs::write(
        dir.path().join("gain.npy"),
        radio::npy_f32(&[ny as u64, nx as u64], &values),
    )
    .unwrap();
    let scenario = with_import(
        dir.path(),
        "s.json",
        serde_json::json!({"format": "npy", "path": "gain.npy", "quantity": "path_gain",
            "center_m": [25, 25], "size_m": [50, 50], "cell_size_m": [2, 1]}),
    );
    let rows = csv_rows(&radio_map(&scenario, &[]));
    assert_eq!(rows.len(), 10_000);
    for r in rows.iter().step_by(41) {
        // Clamped beyond the outermost centres (x < 1 m, x > 49 m).
        let x = r[0].clamp(1.0, 49.0);
        let y = r[1].clamp(0.5, 49.5);
        let snr = 10.0 * 20f64.log10() + (-40.0 - 0.3 * x - 0.1 * y) + 94.0;
        assert!((r[2] - snr).abs() < 1e-5, "{r:?}: {snr}");
    }
}

#[test]
fn the_shipped_example_map_runs() {
    let root = workspace_root();
    let s = root.join("scenarios/imported.json");
    let rows = csv_rows(&radio_map(s.to_str().unwrap(), &[]));
    assert_eq!(rows.len(), 10_000);
    assert!(rows.iter().all(|r| r[3].is_finite() && r[3] > 0.0));
}

#[test]
fn malformed_mis_shaped_and_missing_files_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.npy"), b"\x93NUMPY garbage").unwrap();
    std::fs::write(
        dir.path().join("small.npy"),
        radio::npy_f32(&[2, 3], &[1.0; 6]),
    )
    .unwrap();
    let npy = |path: &str| {
        serde_json::json!({"format": "npy", "path": path,
            "center_m": [25, 25], "size_m": [50, 50], "cell_size_m": [1, 1]})
    };
    let out = dir.path().join("never.csv");
    let out = out.to_str().unwrap();
    for (file, needle) in [
        ("bad.npy", "radio.import.path: "),
        (
            "small.npy",
            "the array has shape [2, 3], expected [cells_y, cells_x] = [50, 50]",
        ),
        ("none.npy", "none.npy: no such file"),
    ] {
        let s = with_import(dir.path(), "s.json", npy(file));
        let o = qosnav(&["radio-map", "--scenario", &s, "--out", out]);
        let line = assert_refused(&o, needle);
        assert!(line.contains("radio.import.path"), "{line}");
        assert!(!Path::new(out).exists());
        let o = qosnav(&["validate", "--scenario", &s]);
        assert_refused(&o, needle);
    }
    // The area beyond the map: both extents named.
    std::fs::write(
        dir.path().join("part.npy"),
        radio::npy_f32(&[50, 40], &[1e-6; 2000]),
    )
    .unwrap();
    let s = with_import(
        dir.path(),
        "s.json",
        serde_json::json!({"format": "npy", "path": "part.npy",
            "center_m": [20, 25], "size_m": [40, 50], "cell_size_m": [1, 1]}),
    );
    assert_refused(&qosnav(&["validate", "--scenario", &s]), "radio.import: ");
    let line = assert_refused(
        &qosnav(&["validate", "--scenario", &s]),
        "the planning area [0, 50] x [0, 50] m reaches outside the imported map's extent [0, 40] x [0, 50] m",
    );
    assert!(line.contains("part.npy"), "{line}");
    // A tilted plane is no floor map.
    let mut tilted = npy("small.npy");
    tilted["orientation_deg"] = serde_json::json!([0, 90, 0]);
    let s = with_import(dir.path(), "s.json", tilted);
    assert_refused(
        &qosnav(&["validate", "--scenario", &s]),
        "radio.import.orientation_deg: only the horizontal plane",
    );
}

#[test]
fn cells_no_ray_reached_import_plan_and_simulate_with_the_floor() {
    // A path gain of -60 dB over the paper hall at 1 m cells, but 0 (no ray
    // reached) in the 10 x 10 m square at x, y in [20, 30): the map as a
    // ray tracer writes it.
    let dir = tempfile::tempdir().unwrap();
    let mut values = vec![1e-6f32; 2500];
    for j in 20..30 {
        for i in 20..30 {
            values[j * 50 + i] = 0.0;
        }
    }
    std::fs::write(
        dir.path().join("gain.npy"),
        radio::npy_f32(&[50, 50], &values),
    )
    .unwrap();
    let import = serde_json::json!({"format": "npy", "path": "gain.npy",
        "center_m": [25, 25], "size_m": [50, 50], "cell_size_m": [1, 1]});
    let s = with_import(dir.path(), "s.json", import.clone());
    let o = qosnav_ok(&["validate", "--scenario", &s]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains(
            "radio map: imported from gain.npy; 100 of its cells without coverage, floored at -250 dB path gain"
        ),
        "{text}"
    );
    // SE ≈ 0 where no ray reached (between the floor and the covered
    // centres at the square's edge, bilinear in dB), the covered SNR away
    // from it.
    let rows = csv_rows(&radio_map(&s, &[]));
    let snr_covered = 10.0 * 20f64.log10() + 10.0 * f64::from(1e-6f32).log10() + 94.0;
    for r in &rows {
        let (x, y) = (r[0], r[1]);
        if (20.5..29.5).contains(&x) && (20.5..29.5).contains(&y) {
            assert!(r[3] < 1e-9, "{r:?}");
        }
        if !(19.0..31.0).contains(&x) || !(19.0..31.0).contains(&y) {
            assert!((r[2] - snr_covered).abs() < 1e-9, "{r:?}");
        }
    }
    // The DP steers round the square where A* drives through it.
    let inside = |planner: &str| {
        let o = qosnav_ok(&[
            "plan",
            "--scenario",
            &s,
            "--planner",
            planner,
            "--from",
            "17,25",
            "--to",
            "33,25",
        ]);
        let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let cells = plan["cells"].as_array().unwrap();
        cells
            .iter()
            .filter(|c| {
                let (x, y) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
                (20.5..29.5).contains(&x) && (20.5..29.5).contains(&y)
            })
            .count()
    };
    assert_eq!(inside("dp"), 0);
    assert!(inside("astar") > 10);
    // It simulates.
    let out = dir.path().join("sim.json");
    simulate_ok(&s, "proposed", 1, 120.0, &["--out", out.to_str().unwrap()]);
    assert!(out.exists());
    // A floor outside its range is refused by name.
    for bad in [1.0, -500.0] {
        let mut im = import.clone();
        im["floor_db"] = serde_json::json!(bad);
        let s = with_import(dir.path(), "bad.json", im);
        assert_refused(
            &qosnav(&["validate", "--scenario", &s]),
            "radio.import.floor_db: must be a path gain between -400 and 0 dB",
        );
    }
    // Negative gains stay errors.
    values[0] = -1.0;
    std::fs::write(
        dir.path().join("gain.npy"),
        radio::npy_f32(&[50, 50], &values),
    )
    .unwrap();
    assert_refused(
        &qosnav(&["validate", "--scenario", &s]),
        "cell (0, 0) of the imported map holds -1, which is no path gain",
    );
}

/// An array held in memory (`World::with_radio_array`, what the Python
/// package calls) gives the world a file of the same bytes gives, map for
/// map and in its variants; a list of files or a CSV cannot be one array.
#[test]
fn an_array_in_memory_is_the_file_of_its_bytes() {
    use qosnav::{Scenario, World};
    let dir = tempfile::tempdir().unwrap();
    let values: Vec<f32> = (0..2500)
        .map(|k| 10f32.powf((-45.0 - 0.02 * k as f32 % 30.0) / 10.0))
        .collect();
    let bytes = radio::npy_f32(&[50, 50], &values);
    std::fs::write(dir.path().join("gain.npy"), &bytes).unwrap();
    let import = serde_json::json!({"format": "npy", "path": "gain.npy",
        "center_m": [25, 25], "size_m": [50, 50], "cell_size_m": [1, 1]});
    let file = with_import(dir.path(), "s.json", import.clone());
    let from_file = World::new(Scenario::load(Path::new(&file)).unwrap()).unwrap();
    // The path names nothing on disk: only the bytes are read.
    let mut s = Scenario::load(Path::new(&file)).unwrap();
    s.radio.import.as_mut().unwrap().path = scenario::OneOrEach::One("elsewhere.npy".into());
    let in_memory = World::with_radio_array(s.clone(), bytes.clone().into()).unwrap();
    for (seed, trial) in [(0, 0), (3, 5)] {
        let (a, b) = (
            from_file.radio_map(seed, trial, true).unwrap(),
            in_memory.radio_map(seed, trial, true).unwrap(),
        );
        use nav_core::RadioMap;
        assert_eq!(a.snr_db_cells(), b.snr_db_cells());
        assert_eq!(a.se_cells(), b.se_cells());
    }
    let varied = in_memory
        .variant("--slack", |s| s.planning.slot_slack = 1.6)
        .unwrap();
    let a = from_file.radio_map(1, 1, true).unwrap();
    let b = varied.radio_map(1, 1, true).unwrap();
    use nav_core::RadioMap;
    assert_eq!(a.snr_db_cells(), b.snr_db_cells());
    // Without the bytes the path is read, and is not there.
    assert!(World::new(s.clone()).is_err());
    s.radio.import.as_mut().unwrap().path =
        scenario::OneOrEach::Each(vec!["a.npy".into(), "b.npy".into()]);
    let e = World::with_radio_array(s, bytes.into()).unwrap_err();
    assert!(e.to_string().contains("radio.import"), "{e}");
}
