#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! `cargo xtask qos` run as a user runs it, at a tiny size: its table's
//! paired differences are recomputed from `qosnav simulate` traces of the
//! same trials, each trial's outage fraction and 5th-percentile rate from
//! the trace's rows alone (docs/model.md §6, "The QoS study").

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const METHODS: [&str; 4] = ["proposed", "astar", "dp-outage", "dp-load"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(bin: &str, args: &[&str]) {
    let o = Command::new(bin)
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

/// Per trial of a trace: (outage fraction, nearest-rank 5th percentile of
/// the rates rounded to the kbit/s).
fn per_trial(trace: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(trace).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (trial, rate, outage) = (col("trial"), col("rate_mbps"), col("outage"));
    let mut trials: BTreeMap<u64, (u64, Vec<i64>)> = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let t = trials.entry(f[trial].parse().unwrap()).or_default();
        t.0 += f[outage].parse::<u64>().unwrap();
        t.1.push((1000.0 * f[rate].parse::<f64>().unwrap()).round() as i64);
    }
    trials
        .into_values()
        .map(|(out, mut rates)| {
            rates.sort_unstable();
            let n = rates.len();
            let rank = (0.05 * n as f64).ceil().max(1.0) as usize;
            (out as f64 / n as f64, rates[rank - 1] as f64 / 1000.0)
        })
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

#[test]
fn the_study_s_paired_differences_are_the_traces() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/paper-aisles-qos.json");
    let scenario = scenario.to_str().unwrap();
    let out = dir.path().join("qos");
    let flags = ["--trials", "3", "--duration-s", "240", "--seed", "4"];
    let mut args = vec!["qos", "--scenario", scenario, "--sizes", "6", "--out"];
    args.push(out.to_str().unwrap());
    args.extend(flags);
    run(env!("CARGO_BIN_EXE_xtask"), &args);
    for name in ["qos.csv", "qos.svg", "qos.png"] {
        assert!(out.join(name).metadata().unwrap().len() > 0, "{name}");
    }

    // The same trials, method by method, through the binary, traced.
    // The scenario has no relative paths: a copy anywhere reads the same.
    let edited = dir.path().join("six.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scenario).unwrap()).unwrap();
    v["agvs"]["count"] = 6.into();
    std::fs::write(&edited, v.to_string()).unwrap();
    let mut traces = BTreeMap::new();
    for method in METHODS {
        let trace = dir.path().join(format!("{method}.csv"));
        let mut a = vec!["--scenario", edited.to_str().unwrap(), "--method", method];
        a.extend(["--trace", trace.to_str().unwrap()]);
        a.extend(flags);
        let a: Vec<String> = a.into_iter().map(String::from).collect();
        let args: qosnav::simulate::Args = qosnav::cli::parse_again("simulate", &a).unwrap();
        qosnav::simulate::run(&args).unwrap();
        traces.insert(method, per_trial(&trace));
    }

    let text = std::fs::read_to_string(out.join("qos.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), METHODS.len());
    for (row, method) in rows.iter().zip(METHODS) {
        assert_eq!(row[col("method")], method);
        assert_eq!(row[col("agvs")], "6");
        let mine = &traces[method];
        let outage: Vec<f64> = mine.iter().map(|t| t.0).collect();
        // The pooled outage fraction: every trial has as many samples.
        let pooled: f64 = row[col("outage_fraction")].parse().unwrap();
        assert!((pooled - mean(&outage)).abs() < 1e-12, "{method}: {pooled}");
        for base in ["proposed", "astar"] {
            let cell = |q: &str, part: &str| row[col(&format!("d_{q}_vs_{base}_{part}"))];
            if base == method {
                assert_eq!(cell("outage", "mean"), "", "{method}");
                continue;
            }
            let theirs = &traces[base];
            let d_outage: Vec<f64> = mine.iter().zip(theirs).map(|(m, b)| m.0 - b.0).collect();
            let d_p5: Vec<f64> = mine.iter().zip(theirs).map(|(m, b)| m.1 - b.1).collect();
            for (q, d) in [("outage", d_outage), ("p5_mbps", d_p5)] {
                let got: f64 = cell(q, "mean").parse().unwrap();
                assert!(
                    (got - mean(&d)).abs() < 1e-9,
                    "{method} vs {base} {q}: {got} vs {}",
                    mean(&d)
                );
                let (lo, hi): (f64, f64) = (
                    cell(q, "ci95_low").parse().unwrap(),
                    cell(q, "ci95_high").parse().unwrap(),
                );
                assert!(lo <= got && got <= hi, "{method} vs {base} {q}");
            }
        }
    }
}

#[test]
fn a_scenario_without_a_requirement_or_an_unknown_layout_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("qos");
    for (args, needle) in [
        (
            vec!["qos", "--scenario", "scenarios/paper.json"],
            "--scenario: the scenario has no qos section",
        ),
        (vec!["qos", "--layouts", "nope"], "unknown layout `nope`"),
        (vec!["qos", "--sizes", ""], "--sizes"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(&args)
            .arg("--out")
            .arg(&out)
            .current_dir(root())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left files");
    }
}
