#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! `cargo xtask knowledge` run as a user runs it, at a tiny size: the exact
//! map's gain is `reproduce`'s on the same trials, and each level's SE lost
//! is the paired difference of `qosnav simulate` runs with and without the
//! estimate (docs/model.md §1, "Maps learned from measurements"), the
//! online fleet's too.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn xtask(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Per-trial mean SE of `qosnav simulate` of the paper with `estimate`.
fn per_trial_se(dir: &Path, method: &str, estimate: Option<serde_json::Value>) -> Vec<f64> {
    let text = std::fs::read_to_string(root().join("scenarios/paper.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    if let Some(e) = estimate {
        v["radio"]["estimate"] = e;
    }
    let scenario = dir.join(format!("{method}.json"));
    std::fs::write(&scenario, v.to_string()).unwrap();
    let out = dir.join(format!("{method}-out.json"));
    let flags: Vec<String> = [
        "--scenario",
        scenario.to_str().unwrap(),
        "--method",
        method,
        "--trials",
        "3",
        "--duration-s",
        "300",
        "--seed",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let args: qosnav::simulate::Args = qosnav::cli::parse_again("simulate", &flags).unwrap();
    qosnav::simulate::run(&args).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    s["per_trial"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["mean_se_bps_hz"].as_f64().unwrap())
        .collect()
}

#[test]
fn the_levels_are_the_runs_they_stand_for() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("knowledge");
    let run = ["--trials", "3", "--duration-s", "300", "--seed", "2"];
    let mut args = vec![
        "knowledge",
        "--samples",
        "20",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(run);
    xtask(&args);
    for name in ["knowledge.csv", "knowledge.svg", "knowledge.png"] {
        assert!(out.join(name).metadata().unwrap().len() > 0, "{name}");
    }
    let text = std::fs::read_to_string(out.join("knowledge.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let levels: Vec<&str> = rows.iter().map(|r| r[col("level")]).collect();
    assert_eq!(levels, ["exact", "prior", "N=20", "online every 60 s"]);

    // The exact map's gain is reproduce's on the same trials.
    let rep = dir.path().join("reproduce");
    let mut args = vec!["reproduce", "--out", rep.to_str().unwrap()];
    args.extend(run);
    xtask(&args);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("summary.json")).unwrap()).unwrap();
    let gain = summary["se_gain_percent"]["estimate"].as_f64().unwrap();
    let exact: f64 = rows[0][col("gain_percent")].parse().unwrap();
    assert!((gain - exact).abs() < 1e-9, "{gain} vs {exact}");

    // A level's SE lost: the estimate's runs less the exact map's, per trial.
    let known = per_trial_se(dir.path(), "proposed", None);
    let learned = per_trial_se(
        dir.path(),
        "proposed",
        Some(serde_json::json!({"samples": 20, "noise_std_db": 1.0})),
    );
    let lost: f64 = known.iter().zip(&learned).map(|(k, l)| l - k).sum::<f64>() / 3.0;
    let got: f64 = rows[2][col("se_lost_mean")].parse().unwrap();
    assert!((got - lost).abs() < 1e-9, "{got} vs {lost}");
    // The online fleet's, likewise.
    let learned = per_trial_se(
        dir.path(),
        "proposed",
        Some(serde_json::json!({"online": {"every_s": 60}, "noise_std_db": 1.0})),
    );
    let lost: f64 = known.iter().zip(&learned).map(|(k, l)| l - k).sum::<f64>() / 3.0;
    let got: f64 = rows[3][col("se_lost_mean")].parse().unwrap();
    assert!((got - lost).abs() < 1e-9, "{got} vs {lost}");
    let cells: f64 = rows[3][col("measured_cells")].parse().unwrap();
    assert!(cells > 20.0, "{cells}");
    // The estimates are calibrated-looking numbers, the prior's RMSE near σ.
    for r in &rows[1..] {
        let c: f64 = r[col("coverage_2sigma")].parse().unwrap();
        assert!((0.8..=1.0).contains(&c), "{r:?}");
    }
    let prior: f64 = rows[1][col("rmse_over_sigma")].parse().unwrap();
    assert!((0.8..1.2).contains(&prior), "{prior}");
}
