//! Values a user's files and flags can hold that once were accepted wrongly
//! or refused with a misleading message, each through the binary on two
//! input paths (docs/model.md §1, "Imported maps"; §2, "Maps from Nav2"; §7;
//! §8): exit code 2, one line naming the file, the field or the flag.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `qosnav validate` of the scenario `s`, refused in one line holding
/// `needle`.
fn validate_refused(s: &Path, needle: &str) -> String {
    assert_refused(&qosnav(&["validate", "--scenario", arg(s)]), needle)
}

/// The sample Nav2 hall in `dir`: its image, its YAML with `origin` and
/// `resolution` as given, and its scenario with every position moved by
/// `shift` along x, so that only the map's place is wrong.
fn nav2_hall(dir: &Path, origin: &str, resolution: &str, shift: f64) -> PathBuf {
    let maps = workspace_root().join("scenarios/maps");
    std::fs::copy(maps.join("hall.pgm"), dir.join("hall.pgm")).unwrap();
    let yaml = std::fs::read_to_string(maps.join("hall.yaml")).unwrap();
    let yaml: String = yaml
        .lines()
        .map(|l| {
            if l.starts_with("origin:") {
                format!("origin: {origin}\n")
            } else if l.starts_with("resolution:") {
                format!("resolution: {resolution}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    write(dir, "hall.yaml", &yaml);
    let text = std::fs::read_to_string(workspace_root().join("scenarios/ros-hall.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["layout"]["ros_map"] = json!("hall.yaml");
    v.as_object_mut().unwrap().remove("obstacles");
    let x = |p: &mut Value| *p = json!(p.as_f64().unwrap() + shift);
    x(&mut v["base_station"]["x_m"]);
    for t in v["transport_points"].as_array_mut().unwrap() {
        x(&mut t["x_m"]);
    }
    write(dir, "s.json", &v.to_string())
}

#[test]
fn a_nav2_origin_beyond_the_coordinate_limit_is_refused_naming_the_map_and_origin() {
    let dir = tempfile::tempdir().unwrap();
    // The whole scenario moved with the map, so nothing else is wrong: the
    // run was accepted, every position collapsing in the grid's f32.
    let s = nav2_hall(dir.path(), "[1.0e12, -7.6, 0.0]", "0.1", 1e12 + 12.3);
    let line = validate_refused(&s, "`origin`");
    let map = dir.path().join("hall.yaml");
    assert!(
        line.contains(&format!("layout.ros_map: {}: `origin` (1000000000000, -7.6) m is beyond the coordinate limit of 10000000 m", map.display())),
        "{line}"
    );
    // Another command reading the same map, and an origin within the limit
    // whose image reaches beyond it.
    let s = nav2_hall(
        dir.path(),
        "[9999990.0, -7.6, 0.0]",
        "0.1",
        9999990.0 + 12.3,
    );
    let out = qosnav(&[
        "simulate",
        "--scenario",
        arg(&s),
        "--method",
        "astar",
        "--trials",
        "1",
    ]);
    let line = assert_refused(&out, "beyond the coordinate limit of 10000000 m");
    assert!(
        line.contains("`origin` (9999990, -7.6) m and 400 x 340 pixels"),
        "{line}"
    );
    // The same map at its own origin is fine.
    let s = nav2_hall(dir.path(), "[-12.3, -7.6, 0.0]", "0.1", 0.0);
    qosnav_ok(&["validate", "--scenario", arg(&s)]);
}

#[test]
fn a_nav2_resolution_finer_than_a_millimetre_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = nav2_hall(dir.path(), "[0.0, 0.0, 0.0]", "1.0e-9", 0.0);
    let line = validate_refused(&s, "`resolution`");
    assert!(
        line.contains("is below the smallest pixel of 0.001 m"),
        "{line}"
    );
}

/// The paper with `radio.import` set to `import`, in `dir`.
fn paper_importing(dir: &Path, import: Value) -> PathBuf {
    let text = std::fs::read_to_string(paper()).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["radio"]["import"] = import;
    write(dir, "s.json", &v.to_string())
}

#[test]
fn an_import_that_does_not_cover_the_hall_is_refused_however_few_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    // One row 1 km north of the hall: its cells are as tall as they are wide.
    let mut csv = String::from("x_m,y_m,snr_db\n");
    for i in 0..100 {
        csv += &format!("{},1000.25,20\n", 0.25 + 0.5 * f64::from(i));
    }
    write(dir.path(), "row.csv", &csv);
    let s = paper_importing(dir.path(), json!({"format": "csv", "path": "row.csv"}));
    let line = validate_refused(&s, "radio.import: ");
    assert!(
        line.contains("reaches outside the imported map's extent [0, 50] x [1000, 1000.5] m"),
        "{line}"
    );
    // Another input path: a .npy placed 1 km away by its `center_m`.
    let bytes = radio::npy_f32(&[50, 50], &[1e-6; 2500]);
    std::fs::write(dir.path().join("far.npy"), bytes).unwrap();
    let s = paper_importing(
        dir.path(),
        json!({"format": "npy", "path": "far.npy", "center_m": [25.0, 1025.0],
               "size_m": [50.0, 50.0], "cell_size_m": [1.0, 1.0]}),
    );
    let out = qosnav(&["radio-map", "--scenario", arg(&s)]);
    let line = assert_refused(
        &out,
        "reaches outside the imported map's extent [0, 50] x [1000, 1050] m",
    );
    assert!(line.contains("radio.import: "), "{line}");
    // A CSV centre beyond the coordinate limit names its line.
    write(
        dir.path(),
        "huge.csv",
        "x_m,y_m,snr_db\n0.25,0.25,20\n1e300,0.25,20\n",
    );
    let s = paper_importing(dir.path(), json!({"format": "csv", "path": "huge.csv"}));
    validate_refused(
        &s,
        "huge.csv: line 3: (1e300, 0.25) m is beyond the coordinate limit",
    );
}

#[test]
fn a_station_without_its_position_is_refused_by_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(paper()).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("base_station");
    o.insert(
        "base_stations".into(),
        json!([{"x_m": 10.0, "y_m": 25.0}, {"y_m": 25.0}]),
    );
    let s = write(dir.path(), "two.json", &v.to_string());
    validate_refused(&s, "base_stations[1].x_m: missing field: it is required");
    // The single station's form, through another command.
    let s = paper_with(
        dir.path(),
        "one.json",
        "/base_station",
        json!({"x_m": 25.0}),
    );
    let out = qosnav(&["radio-map", "--scenario", arg(&s)]);
    assert_refused(&out, "base_station.y_m: missing field: it is required");
}

/// The example's map with its header replaced by `header` (padded to the
/// same length), in `dir`, and the imported scenario reading it.
fn imported_with_header(dir: &Path, header: &str) -> PathBuf {
    let root = workspace_root().join("scenarios");
    let mut bytes = std::fs::read(root.join("maps/paper-blockage.npy")).unwrap();
    let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let mut padded = format!("{header:<width$}", width = len - 1).into_bytes();
    padded.push(b'\n');
    bytes.splice(10..10 + len, padded);
    std::fs::write(dir.join("map.npy"), bytes).unwrap();
    let text = std::fs::read_to_string(root.join("imported.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["radio"]["import"]["path"] = json!("map.npy");
    write(dir, "s.json", &serde_json::to_string_pretty(&v).unwrap())
}

#[test]
fn a_npy_header_that_is_no_dict_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let s = imported_with_header(dir.path(), "hello");
    let line = validate_refused(&s, "map.npy: not a valid .npy file of floats: ");
    assert!(
        line.contains("at 1:1") && line.contains("expected value"),
        "{line}"
    );
    // A dict cut short, through another command.
    let s = imported_with_header(dir.path(), "{'descr': '<f4'");
    let out = qosnav(&["radio-map", "--scenario", arg(&s)]);
    let line = assert_refused(&out, "not a valid .npy file of floats: ");
    assert!(line.contains("at 1:15"), "{line}");
}

/// The imported scenario reading a copy of its map (one transmitter, 52 x
/// 52 cells), with `edit` made to its `radio.import`, as `name` in `dir`.
fn import_edited(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (52, 52), }";
    let s = imported_with_header(dir, header);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
    edit(&mut v["radio"]["import"]);
    write(dir, name, &serde_json::to_string_pretty(&v).unwrap())
}

#[test]
fn a_tx_beyond_a_one_transmitter_array_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let s = import_edited(dir.path(), "tx.json", |im| im["tx"] = json!(1));
    let line = validate_refused(
        &s,
        "tx 1 is not among the transmitters of the array: of shape [52, 52], it holds one (tx 0)",
    );
    assert!(!line.contains("expected [cells_y"), "{line}");
}

#[test]
fn a_wrong_array_length_or_a_null_name_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let three = import_edited(dir.path(), "three.json", |im| {
        im["size_m"] = json!([52.0, 52.0, 1.0]);
    });
    let line = validate_refused(
        &three,
        "radio.import.size_m: expected 2 items, got 3 (line ",
    );
    assert!(!line.contains("malformed"), "{line}");
    // Another field and another command.
    let null = import_edited(dir.path(), "null.json", |im| im["format"] = Value::Null);
    let out = qosnav(&["simulate", "--scenario", arg(&null), "--method", "astar"]);
    let line = assert_refused(
        &out,
        "radio.import.format: expected one of `npy`, `csv`, got null (line ",
    );
    assert!(!line.contains("malformed"), "{line}");
}

#[test]
fn plan_points_outside_a_nav2_map_are_named_by_flag_in_the_map_frame() {
    let hall = workspace_root().join("scenarios/ros-hall.json");
    let out = qosnav(&[
        "plan",
        "--scenario",
        arg(&hall),
        "--planner",
        "astar",
        "--from",
        "-7.05,-2.85",
        "--to",
        "100,5",
    ]);
    assert_refused(
        &out,
        "--to (100, 5) m is outside the area [-12.3, 27.7] x [-7.6, 26.4] m",
    );
    // --from on the paper, whose frame is the engines'.
    let out = qosnav(&[
        "plan",
        "--scenario",
        arg(&paper()),
        "--planner",
        "dp",
        "--from",
        "-1,5",
        "--to",
        "5,5",
    ]);
    assert_refused(
        &out,
        "--from (-1, 5) m is outside the area [0, 50] x [0, 50] m",
    );
}

#[test]
fn a_file_output_spelt_as_a_folder_is_refused_by_its_flag() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let folder = format!("{}/", results.display());
    let out = qosnav(&["radio-map", "--scenario", arg(&paper()), "--out", &folder]);
    assert_refused(&out, "'--out <OUT>': `");
    assert!(!results.exists(), "a file named results was written");
    // simulate's --out is the summary's file without --shard, and --trace
    // spelt with a final dot is a folder too.
    let paper = paper();
    let base = ["simulate", "--scenario", arg(&paper), "--method", "astar"];
    let out = qosnav(
        &[
            &base[..],
            &["--trials", "1", "--duration-s", "5", "--out", &folder],
        ]
        .concat(),
    );
    assert_refused(&out, "--out: `");
    let dot = format!("{}/.", results.display());
    let out = qosnav(
        &[
            &base[..],
            &["--trials", "1", "--duration-s", "5", "--trace", &dot],
        ]
        .concat(),
    );
    assert_refused(&out, "'--trace <TRACE>': `");
    assert!(fixtures_entries(dir.path()).is_empty());
    // With --shard it is the shard's folder, trailing slash and all.
    let shard = [
        &base[..],
        &["--trials", "2", "--duration-s", "5", "--shard", "0/2"],
    ]
    .concat();
    qosnav_ok(&[&shard[..], &["--out", &folder]].concat());
    assert!(results.join("shard-0-of-2.json").is_file());
}

fn fixtures_entries(dir: &Path) -> Vec<String> {
    qosnav_fixtures::process::entries(dir)
}
