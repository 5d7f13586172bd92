#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! A small reproduce, run as a user runs it: every output is there and parses.

use std::process::Command;

fn numbers(csv: &str, columns: usize) -> Vec<Vec<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), columns, "{l}");
            v
        })
        .collect()
}

#[test]
fn small_reproduce_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let run = |out: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args([
                "reproduce",
                "--trials",
                "3",
                "--duration-s",
                "120",
                "--seed",
                "5",
                "--out",
            ])
            .arg(out)
            .output()
            .unwrap()
    };
    let o = run(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    let fig3 = numbers(&read("fig3.csv"), 3);
    assert_eq!(fig3.len(), 601);
    for w in fig3.windows(2) {
        assert!(
            w[1][0] > w[0][0] && w[1][1] >= w[0][1] && w[1][2] >= w[0][2],
            "a CDF never falls"
        );
    }
    let fig4 = numbers(&read("fig4.csv"), 7);
    assert_eq!(fig4.len(), 121, "t = 0..=120 s");
    for r in &fig4 {
        assert!(
            r[2] <= r[1] && r[1] <= r[3] && r[5] <= r[4] && r[4] <= r[6],
            "the mean lies in its band: {r:?}"
        );
    }
    let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    assert_eq!(summary["trials"], 3);
    assert_eq!(summary["seed"], 5);
    assert_eq!(summary["methods"][0]["method"], "proposed");
    assert_eq!(summary["methods"][1]["method"], "astar");
    assert_eq!(summary["se_gain_percent"]["paired_trials"], 3);
    assert!(
        summary["se_gain_percent"]["estimate"]
            .as_f64()
            .unwrap()
            .is_finite()
    );
    assert!(
        summary["command"]
            .as_str()
            .unwrap()
            .starts_with("cargo xtask reproduce --trials 3")
    );
    // Fig. 4's last point is the mean SE over the run, per method.
    let last = fig4.last().unwrap();
    for (m, col) in [(0, 1), (1, 4)] {
        let mean = summary["methods"][m]["mean_se_bps_hz"].as_f64().unwrap();
        assert!(
            (last[col] - mean).abs() < 1e-9 * mean,
            "{} vs {mean}",
            last[col]
        );
    }
    for name in ["fig3", "fig4", "layout"] {
        let png = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png is a PNG");
        assert!(
            read(&format!("{name}.svg")).contains("<svg"),
            "{name}.svg is an SVG"
        );
    }
    assert!(read("trial0-tasks.csv").starts_with("method,agv,"));
    // Trial 0 of the proposed method as an MCAP log (docs/model.md §7).
    let mcap = std::fs::read(out.join("trial0-proposed.mcap")).unwrap();
    assert_eq!(&mcap[..8], b"\x89MCAP0\r\n", "an MCAP file");
    assert!(read("README.txt").contains("trial0-proposed.mcap"));
    // Nothing is left of the staging directory.
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 12, "{names:?}");

    // Same seed, same files (the summary names the command, which differs only by --out).
    let again = dir.path().join("again");
    assert!(run(&again).status.success());
    for name in [
        "fig3.csv",
        "fig4.csv",
        "trial0-tasks.csv",
        "fig3.svg",
        "fig4.svg",
        "layout.svg",
    ] {
        assert_eq!(
            read(name),
            std::fs::read_to_string(again.join(name)).unwrap(),
            "{name}"
        );
    }
    let bytes = |d: &std::path::Path| std::fs::read(d.join("trial0-proposed.mcap")).unwrap();
    assert_eq!(bytes(&out), bytes(&again), "trial0-proposed.mcap");
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    for (args, needle) in [
        (vec!["reproduce", "--trials", "zero"], "--trials"),
        (
            vec!["reproduce", "--trials", "0"],
            "--trials: must be at least 1",
        ),
        (
            vec!["reproduce", "--duration-s", "10.5", "--trials", "1"],
            "--duration-s",
        ),
        (
            vec!["reproduce", "--scenario", "no/such.json"],
            "no/such.json: no such file",
        ),
        // These hung, panicked or aborted before the limits (docs/model.md §8).
        (vec!["reproduce", "--duration-s", "1e39"], "--duration-s: "),
        (
            vec!["reproduce", "--trials", "18446744073709551615"],
            "--trials: ",
        ),
        (vec!["reproduce", "--trials", "1000000000"], "--trials: "),
        (
            vec!["sweep", "--slacks", "1e300"],
            "--slacks: planning.slot_slack: must be at most 10",
        ),
        (vec!["fleet", "--sizes", "0"], "--sizes 0: agvs.count"),
        (
            vec!["fleet", "--sizes", "200"],
            "--sizes 200: transport_points",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{needle:?} in {stderr:?}");
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().count() == 0,
            "no output on error"
        );
    }
}

#[test]
fn small_sweep_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "sweep",
            "--slacks",
            "1.0,1.3",
            "--trials",
            "2",
            "--duration-s",
            "120",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // One row per point and method: the slack, the method, ..., the gain.
    assert_eq!(rows.len(), 4);
    let col = |r: &Vec<&str>, k: usize| -> f64 { r[k].parse().unwrap() };
    assert_eq!((rows[0][0], rows[2][0]), ("1.0", "1.3"));
    assert_eq!((rows[0][1], rows[1][1]), ("proposed", "astar"));
    // The same A* trials serve every slack.
    assert_eq!(rows[1][6], rows[3][6]);
    for r in [&rows[0], &rows[2]] {
        assert!(
            col(r, 14) <= col(r, 13) && col(r, 13) <= col(r, 15),
            "the gain lies in its interval: {r:?}"
        );
    }
    assert_eq!(
        &std::fs::read(out.join("sweep.png")).unwrap()[..4],
        b"\x89PNG"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["sweep", "--slacks", "1.0,0.8", "--out"])
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("--slacks: planning.slot_slack: must be at least 1, got 0.8")
    );
}

/// A scenario's own files (a Nav2 map, an imported radio map) are found
/// relative to the scenario file, from any working directory, and the
/// layout picture is drawn in the map's frame: its axes start at the map's
/// origin, not at 0.
#[test]
fn scenarios_with_files_of_their_own_reproduce_from_anywhere() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (name, axis_start) in [("ros-hall.json", Some("-10.0")), ("imported.json", None)] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("results");
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .current_dir(dir.path())
            .args([
                "reproduce",
                "--trials",
                "1",
                "--duration-s",
                "60",
                "--scenario",
            ])
            .arg(root.join("scenarios").join(name))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        if let Some(label) = axis_start {
            let svg = std::fs::read_to_string(out.join("layout.svg")).unwrap();
            // plotters writes a label on a line of its own.
            assert!(
                svg.contains(&format!(">\n{label}\n<")),
                "{name}: no axis label {label}"
            );
        }
    }
}

#[test]
fn a_reproduce_with_qos_pairs_the_fleets_outage_and_p5_rate() {
    // The shipped QoS scenario, 4 short trials: each method's summary has
    // its qos block, and the paired differences recompute from them where
    // they can (the mean of the differences of a pair of trials is the
    // difference of the means only for the outage fraction, whose trials
    // all have the same number of samples).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "reproduce",
            "--trials",
            "4",
            "--duration-s",
            "120",
            "--scenario",
        ])
        .arg(root.join("scenarios/paper-aisles-qos.json"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let d = &summary["qos_difference"];
    assert_eq!(d["outage_fraction"]["paired_trials"], 4);
    assert_eq!(d["rate_p5_mbps"]["paired_trials"], 4);
    let fraction = |m: usize| {
        summary["methods"][m]["qos"]["outage_fraction"]
            .as_f64()
            .unwrap()
    };
    let mean = d["outage_fraction"]["mean"].as_f64().unwrap();
    assert!((mean - (fraction(0) - fraction(1))).abs() < 1e-12, "{mean}");
    let (lo, hi) = (
        d["outage_fraction"]["ci95_low"].as_f64().unwrap(),
        d["outage_fraction"]["ci95_high"].as_f64().unwrap(),
    );
    assert!(lo <= mean && mean <= hi);
    // Without qos there is no such key.
    let plain = dir.path().join("plain");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reproduce", "--trials", "2", "--duration-s", "60", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(plain.join("summary.json")).unwrap();
    assert!(!text.contains("qos"), "{text}");
}
