//! Runs the real `qosnav` binary, the way a user does.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn paper() -> PathBuf {
    workspace_root().join("scenarios/paper.json")
}

pub fn qosnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qosnav"))
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("the qosnav binary runs")
}

/// Runs the binary as [`qosnav_ok`] does, on `threads` rayon threads: what
/// the tests of results independent of the thread count compare.
pub fn qosnav_on_threads(
    args: impl IntoIterator<Item = impl AsRef<std::ffi::OsStr>>,
    threads: &str,
) -> Output {
    let args: Vec<std::ffi::OsString> = args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    let out = Command::new(env!("CARGO_BIN_EXE_qosnav"))
        .args(&args)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(workspace_root())
        .output()
        .expect("the qosnav binary runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "qosnav {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs the binary as [`qosnav`] does and asserts that it succeeded, with
/// its stderr in the message if not.
pub fn qosnav_ok(args: &[&str]) -> Output {
    let out = qosnav(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "qosnav {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Asserts the contract for bad input: exit code 2, nothing on stdout, one
/// line on stderr that contains `needle`, and no panic. Returns the line.
pub fn assert_refused(out: &Output, needle: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "stdout must be empty: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(stderr.lines().count(), 1, "one line on stderr: {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.starts_with("qosnav: error: "), "{stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in {stderr:?}");
    stderr.trim_end().to_string()
}

/// The paper scenario with one JSON pointer replaced, written to a file in `dir`.
pub fn paper_with(dir: &Path, name: &str, pointer: &str, value: serde_json::Value) -> PathBuf {
    let text = std::fs::read_to_string(paper()).expect("paper.json is readable");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("paper.json parses");
    *v.pointer_mut(pointer).expect("pointer exists") = value;
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).expect("temp file is writable");
    path
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temp file is writable");
    path
}

/// The numbers of a CSV's rows, its header skipped.
pub fn csv_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// `qosnav simulate` of `scenario` with `method`, `trials` trials of
/// `duration_s`, and `more` flags; it must succeed.
pub fn simulate_ok(
    scenario: &str,
    method: &str,
    trials: u64,
    duration_s: f64,
    more: &[&str],
) -> Output {
    let (trials, duration) = (trials.to_string(), duration_s.to_string());
    let mut args = vec![
        "simulate",
        "--scenario",
        scenario,
        "--method",
        method,
        "--trials",
        &trials,
        "--duration-s",
        &duration,
    ];
    args.extend_from_slice(more);
    qosnav_ok(&args)
}
