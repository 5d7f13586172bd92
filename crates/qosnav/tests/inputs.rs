#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Input files as users get them wrong (docs/model.md §8, "Input files"):
//! a FIFO, a device, a directory or an oversized file named as the
//! scenario, a map's YAML or image, a radio import or a shard's files is
//! refused in one line naming the file, exit code 2, before anything is read
//! and with nothing left behind; deep nesting fails at once; a byte-order
//! mark is read as map_server reads it.

mod common;

use common::*;
use qosnav_fixtures::process::entries;
use std::path::{Path, PathBuf};
use std::process::Command;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A FIFO at `path`, or None (the FIFO cases skipped) without mkfifo.
fn fifo(path: &Path) -> Option<PathBuf> {
    let made = Command::new("mkfifo").arg(path).status();
    if made.is_ok_and(|s| s.success()) {
        Some(path.to_path_buf())
    } else {
        eprintln!("skipped a FIFO case: no mkfifo");
        None
    }
}

/// A sparse file of `bytes` at `path`: no disk, and never read.
fn sparse(path: &Path, bytes: u64) -> PathBuf {
    std::fs::File::create(path).unwrap().set_len(bytes).unwrap();
    path.to_path_buf()
}

/// `qosnav simulate` of one short trial of `scenario`, and `more` flags.
fn simulate<'a>(scenario: &'a Path, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "simulate",
        "--scenario",
        s(scenario),
        "--method",
        "proposed",
        "--trials",
        "1",
        "--duration-s",
        "60",
    ];
    args.extend_from_slice(more);
    args
}

/// `qosnav validate` and `qosnav simulate --out` on `scenario` are both
/// refused with `needle`, and the simulation's output folder stays empty.
fn refused_by_validate_and_simulate(scenario: &Path, needle: &str) {
    assert_refused(&qosnav(&["validate", "--scenario", s(scenario)]), needle);
    let out = tempfile::tempdir().unwrap();
    let o = qosnav(&simulate(
        scenario,
        &["--out", s(&out.path().join("run/summary.json"))],
    ));
    assert_refused(&o, needle);
    assert!(entries(out.path()).is_empty(), "{:?}", entries(out.path()));
}

#[test]
fn scenario_files_that_are_no_regular_file_or_too_large_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let big = sparse(
        &dir.path().join("big.json"),
        scenario::limits::MAX_SCENARIO_BYTES + 1,
    );
    let mut cases = vec![
        (
            PathBuf::from("/dev/zero"),
            "cannot read /dev/zero: not a regular file (a character device)".to_string(),
        ),
        (
            dir.path().to_path_buf(),
            format!(
                "cannot read {}: not a regular file (a directory)",
                s(dir.path())
            ),
        ),
        (
            big.clone(),
            format!(
                "cannot read {}: 67108865 bytes, more than the limit of 64 MiB",
                s(&big)
            ),
        ),
    ];
    if let Some(f) = fifo(&dir.path().join("fifo.json")) {
        let needle = format!("cannot read {}: not a regular file (a FIFO)", s(&f));
        cases.push((f, needle));
    }
    for (path, needle) in cases {
        refused_by_validate_and_simulate(&path, &needle);
    }
    // A shard reads the scenario's text for its manifest, by the same rule.
    if let Some(f) = fifo(&dir.path().join("shard-input.json")) {
        let out = tempfile::tempdir().unwrap();
        let o = qosnav(&simulate(&f, &["--shard", "0/2", "--out", s(out.path())]));
        assert_refused(&o, "shard-input.json: not a regular file (a FIFO)");
        assert!(entries(out.path()).is_empty());
    }
}

/// `scenarios/ros-hall.json` and its map copied into a fresh folder, the
/// scenario's `layout.ros_map` set to `yaml`.
fn ros_hall(yaml: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let maps = workspace_root().join("scenarios/maps");
    for f in ["hall.yaml", "hall.pgm"] {
        std::fs::copy(maps.join(f), dir.path().join(f)).unwrap();
    }
    let text = std::fs::read_to_string(workspace_root().join("scenarios/ros-hall.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["layout"]["ros_map"] = yaml.into();
    let path = write(dir.path(), "hall.json", &v.to_string());
    (dir, path)
}

/// The hall's YAML with its image replaced by `image`, as `name` in `dir`.
fn yaml_naming(dir: &Path, name: &str, image: &str) -> String {
    let text = std::fs::read_to_string(dir.join("hall.yaml")).unwrap();
    write(dir, name, &text.replace("hall.pgm", image));
    name.to_string()
}

#[test]
fn map_files_that_are_no_regular_file_or_too_large_are_refused() {
    let (dir, _) = ros_hall("hall.yaml");
    let d = dir.path();
    let big_yaml = sparse(&d.join("big.yaml"), ros_map::MAX_YAML_BYTES + 1);
    let image_limit = ros_map::max_image_bytes(scenario::limits::MAX_MAP_PIXELS);
    sparse(&d.join("big.pgm"), image_limit + 1);
    let mut cases = vec![
        // The YAML itself.
        (
            "/dev/zero".to_string(),
            "layout.ros_map: /dev/zero: not a regular file (a character device)".to_string(),
        ),
        (".".into(), "not a regular file (a directory)".into()),
        (
            s(&big_yaml).into(),
            "big.yaml: 1048577 bytes, more than the limit of 1 MiB".into(),
        ),
        // The image it names.
        (
            yaml_naming(d, "zero.yaml", "/dev/zero"),
            "layout.ros_map: /dev/zero: not a regular file (a character device)".into(),
        ),
        (
            yaml_naming(d, "big-image.yaml", "big.pgm"),
            "big.pgm: 135266305 bytes, more than the limit of 129 MiB".into(),
        ),
    ];
    if fifo(&d.join("fifo.yaml")).is_some() {
        cases.push((
            "fifo.yaml".into(),
            "fifo.yaml: not a regular file (a FIFO)".into(),
        ));
        fifo(&d.join("fifo.pgm")).unwrap();
        cases.push((
            yaml_naming(d, "fifo-image.yaml", "fifo.pgm"),
            "fifo.pgm: not a regular file (a FIFO)".into(),
        ));
    }
    for (yaml, needle) in cases {
        let (case_dir, scenario) = ros_hall("hall.yaml");
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&scenario).unwrap()).unwrap();
        // Relative names are the folder of the files above.
        let yaml = if Path::new(&yaml).is_absolute() {
            yaml
        } else {
            s(&d.join(&yaml)).to_string()
        };
        v["layout"]["ros_map"] = yaml.into();
        let scenario = write(case_dir.path(), "case.json", &v.to_string());
        refused_by_validate_and_simulate(&scenario, &needle);
    }
}

/// The paper with `radio.import` reading `path` as `format`, in `dir`.
fn importing(dir: &Path, format: &str, path: &Path) -> PathBuf {
    let text = std::fs::read_to_string(paper()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["radio"]["import"] = match format {
        "csv" => serde_json::json!({"format": "csv", "path": s(path)}),
        _ => serde_json::json!({
            "format": "npy", "path": s(path),
            "center_m": [25.0, 25.0], "size_m": [52.0, 52.0], "cell_size_m": [1.0, 1.0],
        }),
    };
    write(dir, &format!("{format}.json"), &v.to_string())
}

#[test]
fn radio_imports_that_are_no_regular_file_or_too_large_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let big = sparse(&d.join("big.npy"), scenario::limits::MAX_IMPORT_BYTES + 1);
    let mut cases = vec![
        (
            "npy",
            PathBuf::from("/dev/zero"),
            "not a regular file (a character device)",
        ),
        ("csv", d.to_path_buf(), "not a regular file (a directory)"),
        (
            "npy",
            big,
            "1073741825 bytes, more than the limit of 1024 MiB",
        ),
    ];
    for format in ["npy", "csv"] {
        if let Some(f) = fifo(&d.join(format!("fifo.{format}"))) {
            cases.push((format, f, "not a regular file (a FIFO)"));
        }
    }
    for (format, path, reason) in cases {
        let scenario = importing(d, format, &path);
        let needle = format!("radio.import.path: {}: {reason}", s(&path));
        refused_by_validate_and_simulate(&scenario, &needle);
    }
}

#[test]
fn nesting_a_hundred_thousand_deep_fails_at_once_naming_the_file_and_the_limit() {
    let n = 100_000;
    // The scenario: an array where the obstacles' list belongs.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(paper()).unwrap().replacen(
        "\"obstacles\": [",
        &format!("\"obstacles\": {}[", "[".repeat(n)),
        1,
    );
    let deep = write(dir.path(), "deep.json", &text);
    let line = refused_by_validate(
        &deep,
        "deep.json: nested deeper than the limit of 64 levels",
    );
    assert!(line.ends_with("at line 56, column 79"), "{line}");
    // The map YAML: flow mappings, which took the YAML parser 33 s.
    let (dir, scenario) = ros_hall("deep.yaml");
    let text = std::fs::read_to_string(dir.path().join("hall.yaml")).unwrap();
    let text = format!("{text}extra: {}1{}\n", "{a: ".repeat(n), "}".repeat(n));
    write(dir.path(), "deep.yaml", &text);
    refused_by_validate(
        &scenario,
        "deep.yaml: nested deeper than the limit of 64 levels at line 8, column 264",
    );
}

fn refused_by_validate(scenario: &Path, needle: &str) -> String {
    assert_refused(&qosnav(&["validate", "--scenario", s(scenario)]), needle)
}

#[test]
fn a_byte_order_mark_is_read_past() {
    let validate = |scenario: &Path| qosnav_ok(&["validate", "--scenario", s(scenario)]).stdout;
    // A map YAML (map_server's yaml-cpp reads it; the YAML parser alone took
    // the mark for a first document).
    let (dir, scenario) = ros_hall("hall.yaml");
    let plain = validate(&scenario);
    let yaml = std::fs::read_to_string(dir.path().join("hall.yaml")).unwrap();
    write(dir.path(), "hall.yaml", &format!("\u{feff}{yaml}"));
    assert_eq!(validate(&scenario), plain);
    // The scenario file, as RFC 8259 lets a parser.
    let json = std::fs::read_to_string(&scenario).unwrap();
    write(dir.path(), "hall.json", &format!("\u{feff}{json}"));
    assert_eq!(validate(&scenario), plain);
    // A CSV import, as spreadsheets save them: the same map as without.
    let export = qosnav_ok(&["radio-map", "--scenario", s(&paper())]).stdout;
    let export = String::from_utf8(export).unwrap();
    let d = tempfile::tempdir().unwrap();
    let map = |csv: &str| {
        let path = write(d.path(), "map.csv", csv);
        let scenario = importing(d.path(), "csv", &path);
        qosnav_ok(&["radio-map", "--scenario", s(&scenario)]).stdout
    };
    assert_eq!(map(&format!("\u{feff}{export}")), map(&export));
}

#[test]
fn shard_files_that_are_no_regular_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let shards = dir.path().join("shards");
    let paper = paper();
    qosnav_ok(&simulate(&paper, &["--shard", "0/1", "--out", s(&shards)]));
    let out = dir.path().join("merged");
    let merge = || qosnav(&["merge", s(&shards), "--out", s(&out.join("m.json"))]);
    // A shard count the merge would keep a slot for each of: it aborted on
    // allocation.
    let manifest = shards.join("shard-0-of-1.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["shard_count"] = 1_000_000_000_000_000u64.into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    assert_refused(
        &merge(),
        "shard-0-of-1.json: the shard count 1000000000000000 is not in 1..=4096",
    );
    assert!(!out.exists());
    std::fs::write(&manifest, text).unwrap();
    // The records: a FIFO would block the merge's open.
    let records = shards.join("shard-0-of-1.records");
    std::fs::remove_file(&records).unwrap();
    if fifo(&records).is_none() {
        return;
    }
    assert_refused(
        &merge(),
        "shard-0-of-1.records: not a regular file (a FIFO)",
    );
    assert!(!out.exists());
    // The manifest.
    std::fs::remove_file(&manifest).unwrap();
    fifo(&manifest).unwrap();
    assert_refused(&merge(), "shard-0-of-1.json: not a regular file (a FIFO)");
    assert!(!out.exists());
}
