#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The outputs of a command are all or nothing (docs/model.md §7, Outputs),
//! checked through the real binary: a failed stdout, special targets,
//! symbolic links, a bad second target and signals.

mod common;

use common::*;
use qosnav_fixtures::process::*;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// `simulate` of the proposed method on the paper scenario, then `more`.
fn simulate<'a>(more: &[&'a str]) -> Vec<&'a str> {
    let base = [
        "simulate",
        "--scenario",
        "scenarios/paper.json",
        "--method",
        "proposed",
    ];
    base.iter().chain(more).copied().collect()
}

/// `plan` with the DP on the paper scenario.
fn plan<'a>(from: &'a str, to: &'a str, seed: &'a str) -> [&'a str; 11] {
    [
        "plan",
        "--scenario",
        "scenarios/paper.json",
        "--planner",
        "dp",
        "--from",
        from,
        "--to",
        to,
        "--seed",
        seed,
    ]
}

/// A run of a few seconds.
const SHORT: [&str; 4] = ["--trials", "1", "--duration-s", "60"];

fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_qosnav"));
    c.args(args).current_dir(workspace_root());
    c
}

/// A short simulation writing its summary to `out` (and more flags).
fn simulate_to(out: &Path, more: &[&str]) -> std::process::Output {
    command(&simulate(&SHORT))
        .arg("--out")
        .arg(out)
        .args(more)
        .output()
        .unwrap()
}

fn assert_ok(o: &std::process::Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// What the short simulation writes into a plain new file.
fn reference_summary(dir: &Path) -> Vec<u8> {
    let path = dir.join("reference.json");
    assert_ok(&simulate_to(&path, &[]));
    let bytes = fs::read(&path).unwrap();
    fs::remove_file(&path).unwrap();
    bytes
}

/// A run of minutes (10 000 trials, within the memory budget even with the
/// trace) into `out` and `trace`: only what
/// happens before the trials, or a signal, ends it within a test's wait.
fn endless(out: &Path, trace: &Path) -> Command {
    let mut c = command(&simulate(&["--trials", "10000"]));
    c.arg("--out").arg(out).arg("--trace").arg(trace);
    c
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_one_line_and_exit_2() {
    let runs: [&[&str]; 4] = [
        &["validate", "--scenario", "scenarios/paper.json"],
        &plan("5,5", "45,45", "1"),
        &simulate(&SHORT),
        &["--help"],
    ];
    for args in runs {
        let full = fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = command(args)
            .stdout(Stdio::from(full))
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert_refused(&o, "cannot write <stdout>: No space left on device");
    }
}

#[cfg(unix)]
#[test]
fn dev_null_is_written_into_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let o = simulate_to(Path::new("/dev/null"), &["--trace", "/dev/null"]);
    assert_ok(&o);
    assert!(o.stdout.is_empty(), "nothing on stdout with --out");
    let o = command(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--out",
        "/dev/null",
    ])
    .output()
    .unwrap();
    assert_ok(&o);
    assert!(
        fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
}

#[cfg(unix)]
#[test]
fn a_fifo_is_written_last_and_stays_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let expected = reference_summary(dir.path());
    let fifo = mkfifo(&dir.path().join("summary.json"));
    let trace = dir.path().join("t.csv");
    let reader = {
        let (fifo, trace) = (fifo.clone(), trace.clone());
        std::thread::spawn(move || {
            // Opening blocks until the writer opens its end: the trace must
            // be in place by then, since the FIFO is written last.
            let mut f = fs::File::open(&fifo).unwrap();
            let trace_there = trace.exists();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut bytes).unwrap();
            (trace_there, bytes)
        })
    };
    let mut child = command(&simulate(&SHORT))
        .arg("--out")
        .arg(&fifo)
        .arg("--trace")
        .arg(&trace)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_exit(&mut child);
    let o = child.wait_with_output().unwrap();
    assert_ok(&o);
    // Checked before joining: a reader left waiting on a replaced FIFO
    // would never return.
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
    let (trace_there, bytes) = reader.join().unwrap();
    assert!(
        trace_there,
        "the regular file is in place before the FIFO is written"
    );
    assert_eq!(bytes, expected);
    assert_eq!(entries(dir.path()), ["summary.json", "t.csv"]);
}

#[cfg(unix)]
#[test]
fn links_are_followed_and_left_as_they_are() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let expected = reference_summary(dir.path());
    let (links, files) = (dir.path().join("links"), dir.path().join("files"));
    fs::create_dir(&links).unwrap();
    fs::create_dir(&files).unwrap();
    fs::write(files.join("real.json"), "old").unwrap();
    // Relative to the link's directory, not to the command's (the
    // workspace root), where the same text names nothing.
    symlink("../files/real.json", links.join("s.json")).unwrap();
    symlink("../files/new.csv", links.join("t.csv")).unwrap();
    let o = simulate_to(
        &links.join("s.json"),
        &["--trace", links.join("t.csv").to_str().unwrap()],
    );
    assert_ok(&o);
    assert_eq!(
        fs::read_link(links.join("s.json")).unwrap(),
        Path::new("../files/real.json")
    );
    assert_eq!(
        fs::read_link(links.join("t.csv")).unwrap(),
        Path::new("../files/new.csv")
    );
    assert_eq!(fs::read(files.join("real.json")).unwrap(), expected);
    assert!(
        fs::read_to_string(files.join("new.csv"))
            .unwrap()
            .starts_with("trial,t_s,agv,")
    );
    assert_eq!(entries(&links), ["s.json", "t.csv"]);
    assert_eq!(entries(&files), ["new.csv", "real.json"]);
}

#[test]
fn an_unwritable_trace_fails_before_the_run_and_leaves_out_alone() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    fs::write(&out, "the old summary").unwrap();
    let old = fs::File::options().write(true).open(&out).unwrap();
    let mtime = std::time::SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000_000);
    old.set_modified(mtime).unwrap();
    drop(old);
    let trace = dir.path().join("no/such/dir/t.csv");
    let mut child = endless(&out, &trace)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_exit(&mut child);
    let o = child.wait_with_output().unwrap();
    let line = assert_refused(&o, "no/such/dir/t.csv");
    assert!(line.contains("cannot write"), "{line}");
    assert_eq!(fs::read_to_string(&out).unwrap(), "the old summary");
    assert_eq!(fs::metadata(&out).unwrap().modified().unwrap(), mtime);
    assert_eq!(entries(dir.path()), ["s.json"]);
}

/// Starts a long simulation into `dir`, stops it with `signal` once its
/// outputs are staged, and returns its exit code.
#[cfg(unix)]
fn interrupted_simulation(dir: &Path, signal: &str) -> Option<i32> {
    let mut child = endless(&dir.join("s.json"), &dir.join("t.csv"))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until(&mut child, "the outputs are staged", || staging_in(dir));
    send(&child, signal);
    wait_for_exit(&mut child).code()
}

#[cfg(unix)]
#[test]
fn sigterm_sigint_and_sighup_leave_nothing_staged() {
    // SIGHUP is what closing the terminal sends.
    for (signal, code) in [("TERM", 143), ("INT", 130), ("HUP", 129)] {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("s.json"), "old").unwrap();
        assert_eq!(interrupted_simulation(dir.path(), signal), Some(code));
        assert_eq!(entries(dir.path()), ["s.json"], "SIG{signal}");
        assert_eq!(
            fs::read_to_string(dir.path().join("s.json")).unwrap(),
            "old"
        );
    }
}

/// Under `nohup`, which starts its command with SIGHUP ignored, a hangup
/// does not end the run: the SIGTERM sent after it does (exit 143, where a
/// handled SIGHUP, the lower number and so delivered first, would give 129).
#[cfg(target_os = "linux")]
#[test]
fn under_nohup_sighup_stays_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let endless = endless(&dir.path().join("s.json"), &dir.path().join("t.csv"));
    let mut child = Command::new("nohup")
        .arg(endless.get_program())
        .args(endless.get_args())
        .current_dir(workspace_root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until(&mut child, "the outputs are staged", || {
        staging_in(dir.path())
    });
    send(&child, "HUP");
    send(&child, "TERM");
    assert_eq!(wait_for_exit(&mut child).code(), Some(143));
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

#[cfg(unix)]
#[test]
fn a_signal_removes_the_spool_of_a_device_too() {
    // The spool is made in the temporary directory the child is given.
    let tmp = tempfile::tempdir().unwrap();
    let mut child = endless(Path::new("/dev/null"), Path::new("/dev/null"))
        .env("TMPDIR", tmp.path())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until(&mut child, "the spool is made", || {
        entries(tmp.path())
            .iter()
            .any(|n| n.starts_with("qosnav-spool-"))
    });
    send(&child, "TERM");
    assert_eq!(wait_for_exit(&mut child).code(), Some(143));
    assert!(entries(tmp.path()).is_empty(), "{:?}", entries(tmp.path()));
}

#[test]
fn negative_flag_values_reach_their_flag() {
    let plan = |from, to, seed| qosnav(&plan(from, to, seed));
    // Parsed as points, then refused by the area check.
    assert_refused(&plan("-5,5", "45,45", "1"), "(-5, 5) m is outside the area");
    assert_refused(&plan("5,5", "-1,2", "1"), "(-1, 2) m is outside the area");
    assert_refused(&plan("5,5", "45,45", "-1"), "'--seed <SEED>'");
    assert_refused(&plan("--to", "45,45", "1"), "'--from <X,Y>'");
    assert_refused(
        &qosnav(&[
            "radio-map",
            "--scenario",
            "scenarios/paper.json",
            "--trial",
            "-2",
        ]),
        "'--trial <TRIAL>'",
    );
    for (flag, value, needle) in [
        ("--trials", "-3", "'--trials <TRIALS>'"),
        ("--seed", "-7", "'--seed <SEED>'"),
        (
            "--duration-s",
            "-5",
            "--duration-s: must be a positive number",
        ),
    ] {
        assert_refused(&qosnav(&simulate(&[flag, value])), needle);
    }
}
