//! QoS as a scenario's `qos` section states it (docs/model.md §5, "QoS"),
//! through the binary: every figure of the summary's `qos` block is
//! recomputed here from the trace alone, exactly, and every trace row's rate
//! from its SE and station by the scheduler's formula, written out anew.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use serde_json::{Value, json};

/// One trace row's columns that QoS reads.
#[derive(Clone, Copy, Debug)]
struct Row {
    trial: u64,
    t_s: f64,
    agv: usize,
    se: f64,
    serving: u32,
    rate: f64,
    outage: bool,
}

fn rows(trace: &str) -> Vec<Row> {
    let mut lines = trace.lines();
    assert_eq!(
        lines.next(),
        Some(
            "trial,t_s,agv,x_m,y_m,theta_rad,v_mps,omega_radps,se_bps_hz,task,serving_bs,rate_mbps,outage"
        )
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                trial: f[0].parse().unwrap(),
                t_s: f[1].parse().unwrap(),
                agv: f[2].parse().unwrap(),
                se: f[8].parse().unwrap(),
                serving: f[10].parse().unwrap(),
                rate: f[11].parse().unwrap(),
                outage: match f[12] {
                    "0" => false,
                    "1" => true,
                    other => panic!("outage {other}"),
                },
            }
        })
        .collect()
}

/// A class as the test applies it.
struct Class {
    agvs: std::ops::Range<usize>,
    required_mbps: f64,
    survival_s: f64,
}

/// The rates of one sampling time's rows by docs/model.md §5's formulas, in
/// bit/s.
fn expected_rates(rows: &[Row], classes: &[Class], guaranteed: bool) -> Vec<f64> {
    let b = 100e6;
    let required = |agv: usize| {
        let c = classes.iter().find(|c| c.agvs.contains(&agv)).unwrap();
        c.required_mbps * 1e6
    };
    let mut out = vec![0.0; rows.len()];
    let mut stations: Vec<u32> = rows.iter().map(|r| r.serving).collect();
    stations.sort_unstable();
    stations.dedup();
    for s in stations {
        let group: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].serving == s).collect();
        let n = group.len() as f64;
        if !guaranteed {
            for &i in &group {
                out[i] = b / n * rows[i].se;
            }
            continue;
        }
        let need = |i: usize| {
            let r = required(rows[i].agv);
            if r == 0.0 { 0.0 } else { r / (b * rows[i].se) }
        };
        let mut by_need = group.clone();
        by_need.sort_by(|&x, &y| need(x).total_cmp(&need(y)).then(x.cmp(&y)));
        let (mut used, mut admitted) = (0.0, Vec::new());
        for &i in &by_need {
            if used + need(i) > 1.0 {
                break;
            }
            used += need(i);
            admitted.push(i);
        }
        let leftover = (1.0f64 - used).max(0.0);
        for &i in &group {
            let shared = leftover / n * b * rows[i].se;
            out[i] = if admitted.contains(&i) {
                required(rows[i].agv) + shared
            } else {
                shared
            };
        }
    }
    out
}

/// The figures of the AGVs `agvs` recomputed from the rows, in the orders
/// docs/model.md §5 states (sums per trial in row order, trials in order),
/// and the rates' sum.
fn figures(rows: &[Row], agvs: &[usize], survival_s: f64, dt: f64) -> (Value, f64) {
    let trials: Vec<u64> = {
        let mut t: Vec<u64> = rows.iter().map(|r| r.trial).collect();
        t.dedup();
        t
    };
    let tolerated = (survival_s / dt * (1.0 + 1e-9)).floor() as u64;
    let (mut samples, mut outages, mut events, mut longest, mut beyond) = (0u64, 0u64, 0, 0, 0);
    let (mut sum, mut min, mut jain_sum, mut jain_trials) = (0.0, f64::INFINITY, 0.0, 0u64);
    let mut rounded = Vec::new();
    for &t in &trials {
        let mine: Vec<&Row> = rows
            .iter()
            .filter(|r| r.trial == t && agvs.contains(&r.agv))
            .collect();
        let mut trial_sum = 0.0;
        for r in &mine {
            samples += 1;
            outages += u64::from(r.outage);
            trial_sum += r.rate;
            min = f64::min(min, r.rate);
            rounded.push((r.rate * 1000.0).round() / 1000.0);
        }
        sum += trial_sum;
        let mut means = Vec::new();
        for &a in agvs {
            let series: Vec<&&Row> = mine.iter().filter(|r| r.agv == a).collect();
            let mut run = 0u64;
            for r in series.iter().map(|r| Some(r.outage)).chain([None]) {
                if r == Some(true) {
                    run += 1;
                } else if run > 0 {
                    events += 1;
                    longest = longest.max(run);
                    beyond += u64::from(run > tolerated);
                    run = 0;
                }
            }
            let total = series.iter().fold(0.0, |s, r| s + r.rate);
            means.push(total / series.len() as f64);
        }
        let (s, q) = means
            .iter()
            .fold((0.0, 0.0), |(s, q), v| (s + v, q + v * v));
        if q > 0.0 {
            jain_sum += s * s / (means.len() as f64 * q);
            jain_trials += 1;
        }
    }
    rounded.sort_by(f64::total_cmp);
    let rank = ((0.05 * samples as f64).ceil() as usize).max(1);
    let figures = json!({
        "outage_fraction": outages as f64 / samples as f64,
        "outage_events": events,
        "longest_outage_s": longest as f64 * dt,
        "outages_beyond_survival": beyond,
        "rate_p5_mbps": rounded[rank - 1],
        "rate_mean_mbps": sum / samples as f64,
        "rate_min_mbps": min,
        "jain_fairness": jain_sum / jain_trials as f64,
    });
    (figures, sum)
}

/// `two-bs.json` with 6 AGVs and a `qos` section of two classes.
fn scenario(dir: &std::path::Path, scheduler: &str) -> String {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/two-bs.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["agvs"]["count"] = json!(6);
    v["qos"] = json!({"required_rate_mbps": 60, "survival_time_s": 2, "scheduler": scheduler,
        "classes": [{"name": "fast", "agvs": 2, "required_rate_mbps": 150, "survival_time_s": 5}]});
    write(dir, &format!("{scheduler}.json"), &v.to_string())
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn the_trace_recomputes_every_qos_figure_of_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let classes = [
        Class {
            agvs: 0..2,
            required_mbps: 150.0,
            survival_s: 5.0,
        },
        Class {
            agvs: 2..6,
            required_mbps: 60.0,
            survival_s: 2.0,
        },
    ];
    for scheduler in ["equal_share", "guaranteed"] {
        let s = scenario(dir.path(), scheduler);
        let (out, trace) = (dir.path().join("s.json"), dir.path().join("t.csv"));
        simulate_ok(
            &s,
            "proposed",
            2,
            300.0,
            &[
                "--out",
                out.to_str().unwrap(),
                "--trace",
                trace.to_str().unwrap(),
            ],
        );
        let rows = rows(&std::fs::read_to_string(&trace).unwrap());
        assert_eq!(rows.len(), 2 * 301 * 6);
        // Each sampling time's rates by the formula, and outage against R.
        let mut served = [0usize; 2];
        for group in rows.chunks(6) {
            assert!(group.iter().all(|r| r.t_s == group[0].t_s));
            let want = expected_rates(group, &classes, scheduler == "guaranteed");
            for (r, w) in group.iter().zip(want) {
                assert_eq!(r.rate, w / 1e6, "{r:?}");
                let c = classes.iter().find(|c| c.agvs.contains(&r.agv)).unwrap();
                assert_eq!(r.outage, w < c.required_mbps * 1e6, "{r:?}");
                served[r.serving as usize] += 1;
            }
        }
        assert!(served.iter().all(|&n| n > 0), "{served:?}");
        let summary: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let q = &summary["summary"]["qos"];
        let (mut fleet, _) = figures(&rows, &(0..6).collect::<Vec<_>>(), f64::NAN, 1.0);
        // The fleet's own figures: survival is each class's, so the runs
        // beyond it are the classes' added; its rates' sum is the classes'
        // sums added in class order.
        let per_class: Vec<(Value, f64)> = (classes.iter())
            .map(|c| {
                figures(
                    &rows,
                    &c.agvs.clone().collect::<Vec<_>>(),
                    c.survival_s,
                    1.0,
                )
            })
            .collect();
        let beyond: u64 = (per_class.iter())
            .map(|(f, _)| f["outages_beyond_survival"].as_u64().unwrap())
            .sum();
        fleet["outages_beyond_survival"] = json!(beyond);
        let sum = per_class.iter().fold(0.0, |s, (_, c)| s + c);
        fleet["rate_mean_mbps"] = json!(sum / (2.0 * 301.0 * 6.0));
        for key in [
            "outage_fraction",
            "outage_events",
            "longest_outage_s",
            "outages_beyond_survival",
            "rate_p5_mbps",
            "rate_mean_mbps",
            "rate_min_mbps",
            "jain_fairness",
        ] {
            assert_eq!(q[key], fleet[key], "{scheduler}: fleet {key}");
        }
        for (k, (c, _)) in per_class.iter().enumerate() {
            let got = &q["classes"][k];
            for (key, value) in c.as_object().unwrap() {
                assert_eq!(&got[key], value, "{scheduler}: class {k} {key}");
            }
        }
        assert_eq!(q["classes"][0]["name"], "fast");
        assert_eq!(q["classes"][1]["name"], "default");
        assert_eq!(q["classes"][1]["agvs"], 4);
        // Somebody was in outage, and not always.
        let f = q["outage_fraction"].as_f64().unwrap();
        assert!(f > 0.0 && f < 1.0, "{f}");
    }
}

#[test]
fn without_qos_the_trace_and_summary_have_none_of_it() {
    let dir = tempfile::tempdir().unwrap();
    let (out, trace) = (dir.path().join("s.json"), dir.path().join("t.csv"));
    simulate_ok(
        workspace_root()
            .join("scenarios/two-bs.json")
            .to_str()
            .unwrap(),
        "astar",
        1,
        60.0,
        &[
            "--out",
            out.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
        ],
    );
    let text = std::fs::read_to_string(&trace).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("trial,t_s,agv,x_m,y_m,theta_rad,v_mps,omega_radps,se_bps_hz,task")
    );
    let summary = std::fs::read_to_string(&out).unwrap();
    assert!(!summary.contains("qos"), "{summary}");
}

/// `simulate --method` of a QoS method on `scenario`, with `threads` rayon
/// threads and `more` flags: its summary file's bytes.
fn qos_run(
    dir: &std::path::Path,
    scenario: &str,
    method: &str,
    threads: &str,
    more: &[&str],
) -> Vec<u8> {
    let out = dir.join(format!("{method}-{threads}.json"));
    let mut args: Vec<std::ffi::OsString> =
        ["simulate", "--scenario", scenario, "--method", method]
            .iter()
            .chain(&["--trials", "2", "--duration-s", "300", "--out"])
            .map(Into::into)
            .collect();
    args.push(out.clone().into());
    args.extend(more.iter().map(Into::into));
    qosnav_on_threads(args, threads);
    std::fs::read(&out).unwrap()
}

/// The methods aimed at QoS run as every method does: their summary names
/// them and has its `qos` block, the same bytes on one thread and two, and
/// under priority coordination too (docs/model.md §3, "Objectives for QoS").
#[test]
fn the_qos_methods_run_on_any_thread_count_and_under_priority() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "guaranteed");
    for method in ["dp-outage", "dp-load"] {
        let one = qos_run(dir.path(), &s, method, "1", &[]);
        assert_eq!(one, qos_run(dir.path(), &s, method, "2", &[]), "{method}");
        let v: Value = serde_json::from_slice(&one).unwrap();
        assert_eq!(v["summary"]["method"], method);
        assert!(v["summary"]["qos"]["outage_fraction"].is_f64(), "{v}");
        assert_eq!(v["summary"]["plan_failures"], 0, "{method}");
        let priority = qos_run(dir.path(), &s, method, "2", &["--coordination", "priority"]);
        let v: Value = serde_json::from_slice(&priority).unwrap();
        assert_eq!(v["summary"]["coordination"], "priority", "{v}");
        assert_eq!(v["summary"]["agv_violations"], 0, "{method}");
    }
}

#[test]
fn a_qos_method_without_a_requirement_or_under_reservations_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let two_bs = workspace_root().join("scenarios/two-bs.json");
    let out = qosnav(&[
        "simulate",
        "--scenario",
        two_bs.to_str().unwrap(),
        "--method",
        "dp-load",
        "--trials",
        "1",
    ]);
    assert_refused(
        &out,
        "--method: dp-load aims at a required rate, and the scenario has no qos section",
    );
    let s = scenario(dir.path(), "equal_share");
    let out = qosnav(&[
        "simulate",
        "--scenario",
        &s,
        "--method",
        "dp-outage",
        "--coordination",
        "reservations",
        "--trials",
        "1",
    ]);
    assert_refused(
        &out,
        "--coordination: dp-outage cannot keep clear of reservations",
    );
    // Nothing was written beside the scenario.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
