#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Bad input to the studies (docs/model.md §6, "Sweeps"; §8, "Input files"):
//! a sweep grid beyond its point limit is refused from the axes' sizes
//! before any point is built, and a scenario that is no regular file is
//! refused before it is read; one line, exit code 2, nothing written.

use std::path::Path;
use std::process::{Command, Output};

/// `cargo xtask` with `args` and `--out out`.
fn xtask(args: &[&str], out: &Path) -> Output {
    let out = ["--out", out.to_str().unwrap()];
    let args = [args, &out].concat();
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .unwrap()
}

/// Exit code 2, one line on stderr that contains `needle`, and no `out`.
fn assert_refused(o: &Output, out: &Path, needle: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains(needle), "{needle:?} in {stderr:?}");
    assert!(!out.exists(), "no output on error");
}

/// `--set PATH=` with `n` values, each the text `v`.
fn set(path: &str, v: &str, n: usize) -> String {
    format!("{path}={}", vec![v; n].join(","))
}

/// `cargo xtask sweep` with a `--set` per axis.
fn sweep(axes: &[String], out: &Path) -> Output {
    let mut args = vec!["sweep"];
    for a in axes {
        args.extend(["--set", a]);
    }
    xtask(&args, out)
}

#[test]
fn a_sweep_grid_beyond_the_point_limit_is_refused_before_it_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    // 10^6 points aborted on allocation; the limit is 1000.
    let axes = [
        set("agvs.count", "3", 100),
        set("planning.slot_slack", "1.3", 100),
        set("radio.noise_dbm", "-90", 100),
    ];
    assert_refused(
        &sweep(&axes, &out),
        &out,
        "--set agvs.count, --set planning.slot_slack, --set radio.noise_dbm: 100 x 100 x 100 values make 1000000 grid points, more than the limit of 1000",
    );
    // One point past the limit, the slacks' shorthand among the axes.
    let (a, slacks) = (set("agvs.count", "3", 77), vec!["1.3"; 13].join(","));
    assert_refused(
        &xtask(&["sweep", "--set", &a, "--slacks", &slacks], &out),
        &out,
        "--set agvs.count, --slacks: 77 x 13 values make 1001 grid points, more than the limit of 1000",
    );
    // A product beyond 2^64 does not wrap into a small one.
    let axes: Vec<String> = (0..5)
        .map(|k| set(&format!("field{k}.x"), "1", 60_000))
        .collect();
    assert_refused(
        &sweep(&axes, &out),
        &out,
        "60000 x 60000 x 60000 x 60000 x 60000 values make more than 2^64 grid points",
    );
}

/// The merge rebuilds the grid from the flags a manifest stores, so a
/// manifest edited to hold a grid beyond the limit must not get that far:
/// its records were written with the manifest as it was, and the merge
/// refuses the pair before it rebuilds anything (docs/model.md §6, "What a
/// merge checks"); the grid's own check stays behind it.
#[test]
fn a_merge_whose_manifest_was_edited_to_a_grid_beyond_the_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let shards = dir.path().join("shards");
    let run = [
        "sweep",
        "--slacks",
        "1.0",
        "--trials",
        "1",
        "--duration-s",
        "60",
    ];
    let o = xtask(&[&run[..], &["--shard", "0/1"]].concat(), &shards);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = shards.join("shard-0-of-1.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    let args = m["args"].as_array_mut().unwrap();
    let k = args.iter().position(|a| a == "--slacks").unwrap();
    args[k + 1] = vec!["1.3"; 1001].join(",").into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    let out = dir.path().join("merged");
    let o = xtask(&["merge", shards.to_str().unwrap()], &out);
    assert_refused(
        &o,
        &out,
        "shard-0-of-1.records: written with another manifest than shard-0-of-1.json",
    );
}

#[cfg(unix)]
#[test]
fn a_scenario_that_is_no_regular_file_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let fifo = dir.path().join("fifo.json");
    let made = Command::new("mkfifo").arg(&fifo).status();
    let mut cases = vec![(
        "/dev/zero".to_string(),
        "cannot read /dev/zero: not a regular file (a character device)".to_string(),
    )];
    if made.is_ok_and(|s| s.success()) {
        cases.push((
            fifo.to_str().unwrap().to_string(),
            format!(
                "cannot read {}: not a regular file (a FIFO)",
                fifo.display()
            ),
        ));
    } else {
        eprintln!("skipped the FIFO: no mkfifo");
    }
    for (scenario, needle) in &cases {
        for task in ["sweep", "reproduce", "fleet"] {
            let o = xtask(&[task, "--scenario", scenario, "--trials", "1"], &out);
            assert_refused(&o, &out, needle);
        }
    }
}
