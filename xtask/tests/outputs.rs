#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The output folders of `reproduce`, `sweep` and `fleet` are all or nothing
//! (docs/model.md §7, Outputs): signals, links in the folder, a folder that
//! cannot be made, negative flag values and a failed stdout.

use qosnav_fixtures::process::*;
use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn xtask(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.args(args);
    c
}

/// Exit code 2 and one line on stderr that contains `needle`.
fn assert_refused(o: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains(needle), "{needle:?} in {stderr:?}");
}

/// Starts `args` writing into `out`, stops it with `signal` once its files
/// are staged in `out`, and returns its exit code.
fn interrupted(args: &[&str], out: &Path, signal: &str) -> Option<i32> {
    let mut child = xtask(args)
        .arg("--out")
        .arg(out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until(&mut child, "the outputs are staged", || {
        out.is_dir() && staging_in(out)
    });
    send(&child, signal);
    wait_for_exit(&mut child).code()
}

#[test]
fn sigterm_during_reproduce_leaves_no_folder_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/results");
    let code = interrupted(&["reproduce", "--trials", "20000"], &out, "TERM");
    assert_eq!(code, Some(143));
    // The run made both folders; with nothing committed both go again.
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// Closing the terminal of a shard's run leaves nothing of it.
#[test]
fn sighup_during_a_shard_leaves_no_folder_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shards");
    let args = ["reproduce", "--shard", "0/2", "--trials", "20000"];
    assert_eq!(interrupted(&args, &out, "HUP"), Some(129));
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// Stops `args`, run into a folder that holds an old `name`, with `signal`:
/// the exit code is `code` and the old file is all the folder holds.
fn only_the_old_file_is_left(args: &[&str], name: &str, signal: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join(name), "old").unwrap();
    assert_eq!(interrupted(args, dir.path(), signal), Some(code));
    assert_eq!(entries(dir.path()), [name]);
    assert_eq!(fs::read_to_string(dir.path().join(name)).unwrap(), "old");
}

/// The layout study stages a folder per layout: a signal removes them with
/// the rest, and the old summary stays.
#[test]
fn sigterm_during_the_layout_study_leaves_no_new_folder() {
    let args = ["fleet", "--sizes", "3", "--trials", "20000"];
    only_the_old_file_is_left(&args, "summary.csv", "TERM", 143);
}

#[test]
fn sigint_during_sweep_leaves_the_old_files() {
    let args = ["sweep", "--slacks", "1.0", "--trials", "20000"];
    only_the_old_file_is_left(&args, "sweep.csv", "INT", 130);
}

#[cfg(unix)]
#[test]
fn links_in_the_folder_are_followed() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let (out, elsewhere) = (dir.path().join("results"), dir.path().join("elsewhere"));
    fs::create_dir(&out).unwrap();
    fs::create_dir(&elsewhere).unwrap();
    fs::write(elsewhere.join("summary.json"), "old").unwrap();
    symlink("../elsewhere/summary.json", out.join("summary.json")).unwrap();
    // A dangling one, to a PNG: the staged file keeps the name, so the
    // encoder still picks PNG by the extension.
    symlink("../elsewhere/fig3.png", out.join("fig3.png")).unwrap();
    let o = xtask(&["reproduce", "--trials", "2", "--duration-s", "60", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["summary.json", "fig3.png"] {
        assert_eq!(
            fs::read_link(out.join(name)).unwrap(),
            Path::new("../elsewhere").join(name)
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&fs::read(elsewhere.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["trials"], 2);
    assert_eq!(
        &fs::read(elsewhere.join("fig3.png")).unwrap()[..8],
        b"\x89PNG\r\n\x1a\n"
    );
    assert_eq!(entries(&out).len(), 12, "{:?}", entries(&out));
    assert_eq!(entries(&elsewhere), ["fig3.png", "summary.json"]);
}

#[test]
fn a_folder_that_cannot_be_made_fails_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    fs::write(&file, "").unwrap();
    let mut run = xtask(&["reproduce", "--trials", "20000", "--out"]);
    refused_before_the_run(run.arg(file.join("results")), "cannot write");
    assert_eq!(entries(dir.path()), ["file"]);
}

/// Runs `command`, a run of hours (20 000 trials), which only a check
/// before the run ends within the wait, and asserts it is refused.
fn refused_before_the_run(command: &mut Command, needle: &str) {
    let mut child = command.stderr(Stdio::piped()).spawn().unwrap();
    wait_for_exit(&mut child);
    assert_refused(&child.wait_with_output().unwrap(), needle);
}

#[test]
fn a_folder_whose_file_is_the_scenario_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("sweep.csv");
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.json");
    fs::copy(&paper, &scenario).unwrap();
    let mut run = xtask(&["sweep", "--slacks", "1.0", "--trials", "20000"]);
    run.arg("--scenario")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.path());
    refused_before_the_run(&mut run, "--out would overwrite");
    assert_eq!(entries(dir.path()), ["sweep.csv"]);
    assert!(fs::read(&scenario).unwrap() == fs::read(&paper).unwrap());
}

#[test]
fn negative_flag_values_reach_their_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let run = |args: &[&str]| xtask(args).arg("--out").arg(&out).output().unwrap();
    assert_refused(&run(&["reproduce", "--seed", "-1"]), "'--seed <SEED>'");
    assert_refused(
        &run(&["reproduce", "--trials", "-4"]),
        "'--trials <TRIALS>'",
    );
    assert_refused(
        &run(&["sweep", "--slacks", "-1,2"]),
        "--slacks: planning.slot_slack: must be at least 1, got -1",
    );
    assert!(!out.exists());
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_one_line_and_exit_2() {
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = xtask(&["--help"])
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    assert_refused(&o, "cannot write <stdout>");
}

/// The bench figure reads criterion's estimates: a folder without them is
/// one line naming the missing file and the benches to run, and writes
/// nothing; with them, the CSV holds every bench's median and the figure
/// both formats.
#[test]
fn the_bench_figure_needs_the_benches_and_draws_what_they_measured() {
    let dir = tempfile::tempdir().unwrap();
    let (criterion, out) = (dir.path().join("criterion"), dir.path().join("figures"));
    let o = xtask(&["bench-figure", "--criterion"])
        .arg(&criterion)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_refused(&o, "estimates.json");
    assert!(!out.exists());

    for (group, scale) in [("dp_big_hall", 7.0), ("astar_big_hall", 1.0)] {
        for side in [50, 100, 200, 400] {
            let at = criterion.join(group).join(format!("{side}m/new"));
            fs::create_dir_all(&at).unwrap();
            let ns = scale * f64::from(side) * 1e3;
            let estimate = format!(
                r#"{{"median": {{"point_estimate": {ns}, "standard_error": 1.0,
                "confidence_interval": {{"confidence_level": 0.95,
                "lower_bound": {}, "upper_bound": {}}}}}}}"#,
                ns - 1.0,
                ns + 1.0
            );
            fs::write(at.join("estimates.json"), estimate).unwrap();
        }
    }
    let o = xtask(&["bench-figure", "--criterion"])
        .arg(&criterion)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = fs::read_to_string(out.join("big_halls.csv")).unwrap();
    assert_eq!(csv.lines().count(), 9, "{csv}");
    assert!(csv.contains("400,DP,2.8,"), "{csv}");
    assert!(csv.contains("50,A*,0.05,"), "{csv}");
    for figure in ["big_halls.svg", "big_halls.png"] {
        assert!(fs::metadata(out.join(figure)).unwrap().len() > 1000);
    }
}
