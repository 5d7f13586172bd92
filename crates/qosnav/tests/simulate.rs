#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The end-to-end check of `qosnav simulate`: the trace obeys the
//! motion model, the limits and the radio map, and the summary agrees with it.

mod common;

use common::*;
use nav_core::{Control, DVec2, Pose, RadioMap};
use qosnav::{Method, Scenario, World};
use std::path::Path;

struct Row {
    trial: u64,
    t_s: f64,
    agv: usize,
    pose: Pose,
    control: Control,
    se: f64,
    task: u32,
}

fn read_trace(path: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("trial,t_s,agv,x_m,y_m,theta_rad,v_mps,omega_radps,se_bps_hz,task")
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |k: usize| f[k].parse::<f64>().unwrap();
            Row {
                trial: f[0].parse().unwrap(),
                t_s: n(1),
                agv: f[2].parse().unwrap(),
                pose: Pose::new(n(3), n(4), n(5)),
                control: Control {
                    v: n(6),
                    omega: n(7),
                },
                se: n(8),
                task: f[9].parse().unwrap(),
            }
        })
        .collect()
}

fn simulate(
    dir: &Path,
    method: &str,
    tag: &str,
    threads: &str,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let (out, trace) = (
        dir.join(format!("{tag}.json")),
        dir.join(format!("{tag}.csv")),
    );
    let flags = [
        "simulate",
        "--scenario",
        "scenarios/paper.json",
        "--method",
        method,
        "--trials",
        "2",
        "--duration-s",
        "600",
        "--seed",
        "7",
    ];
    let files = [("--out", &out), ("--trace", &trace)];
    let args = flags.iter().map(std::ffi::OsString::from).chain(
        files
            .iter()
            .flat_map(|(flag, path)| [flag.into(), path.as_os_str().to_owned()]),
    );
    qosnav_on_threads(args, threads);
    (out, trace)
}

fn check_method(method: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (out, trace) = simulate(dir.path(), method, "a", "2");
    let world = World::new(Scenario::load(&paper()).unwrap()).unwrap();
    let agvs = &world.scenario().agvs;
    let limits = nav_core::MotionLimits {
        max_speed_mps: agvs.max_speed_mps,
        max_yaw_rate_radps: agvs.max_yaw_rate_degps.to_radians(),
        max_accel_mps2: agvs.max_accel_mps2,
        max_yaw_accel_radps2: agvs.max_yaw_accel_degps2.to_radians(),
    };
    let dt = world.scenario().dwa.sampling_time_s;
    let rows = read_trace(&trace);
    // 2 trials x 601 sampling times x 3 AGVs.
    assert_eq!(rows.len(), 2 * 601 * 3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();

    let eps = 1e-9;
    let mut task_changes = 0u64;
    for trial in 0..2u64 {
        let radio = world.radio_map(7, trial, true).unwrap();
        for agv in 0..3 {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| r.trial == trial && r.agv == agv)
                .collect();
            assert_eq!(mine.len(), 601);
            assert_eq!(mine[0].task, 0);
            // At a task's start v = ω = 0, so the first control is within one
            // acceleration step of rest.
            let mut previous = Control::default();
            for (k, r) in mine.iter().enumerate() {
                assert!((r.t_s - k as f64 * dt).abs() < eps);
                assert!(
                    r.control.v.abs() <= limits.max_speed_mps + eps,
                    "{}",
                    r.control.v
                );
                assert!(
                    r.control.omega.abs() <= limits.max_yaw_rate_radps + eps,
                    "{}",
                    r.control.omega
                );
                let new_task = k > 0 && r.task != mine[k - 1].task;
                if new_task {
                    assert_eq!(r.task, mine[k - 1].task + 1, "tasks count up by one");
                    task_changes += 1;
                    previous = Control::default();
                }
                assert!((r.control.v - previous.v).abs() <= limits.max_accel_mps2 * dt + eps);
                assert!(
                    (r.control.omega - previous.omega).abs()
                        <= limits.max_yaw_accel_radps2 * dt + eps
                );
                previous = r.control;
                if k > 0 {
                    let before = mine[k - 1];
                    let predicted = before.pose.advance(before.control, dt);
                    assert!(
                        (predicted.position - r.pose.position).length() < 1e-9,
                        "eq. 9 at t = {}",
                        r.t_s
                    );
                    if !new_task {
                        assert!((predicted.theta - r.pose.theta).abs() < 1e-9);
                    }
                }
                let se = radio.se_at(DVec2::new(r.pose.position.x, r.pose.position.y));
                assert!(
                    (se - r.se).abs() <= 1e-12 * se,
                    "SE at t = {}: {se} vs {}",
                    r.t_s,
                    r.se
                );
            }
        }
    }
    let s = &summary["summary"];
    let count = |k: &str| s[k].as_u64().unwrap();
    assert!(count("tasks_finished") >= 6, "tasks get finished: {s}");
    // Every task change ends a task; the 6 tasks open at the end are unfinished.
    assert_eq!(
        count("tasks_finished") + count("tasks_abandoned") + count("plan_failures"),
        task_changes
    );
    assert_eq!(count("tasks_unfinished"), 6);
    assert_eq!(
        summary["normalised_times"].as_array().unwrap().len() as u64,
        count("tasks_finished")
    );
    let mean_se: f64 = rows.iter().map(|r| r.se).sum::<f64>() / rows.len() as f64;
    assert!((mean_se - s["mean_se_bps_hz"].as_f64().unwrap()).abs() < 1e-9);
}

#[test]
fn proposed_trace_obeys_the_model() {
    check_method("proposed");
}

#[test]
fn astar_trace_obeys_the_model() {
    check_method("astar");
}

#[test]
fn repeated_runs_and_thread_counts_give_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let (o1, t1) = simulate(dir.path(), "proposed", "one", "1");
    let (o2, t2) = simulate(dir.path(), "proposed", "two", "2");
    let (o3, t3) = simulate(dir.path(), "proposed", "again", "2");
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(read(&o1), read(&o2));
    assert_eq!(read(&t1), read(&t2));
    assert_eq!(read(&o2), read(&o3));
    assert_eq!(read(&t2), read(&t3));
}

#[test]
fn bad_flags_are_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    let o = out.to_str().unwrap();
    let base = [
        "simulate",
        "--scenario",
        "scenarios/paper.json",
        "--method",
        "proposed",
        "--out",
        o,
    ];
    let run = |extra: &[&str]| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        qosnav(&v)
    };
    assert_refused(&run(&["--duration-s", "10.5"]), "--duration-s");
    assert_refused(&run(&["--duration-s=-5"]), "--duration-s");
    assert_refused(&run(&["--trials", "0"]), "--trials");
    assert_refused(&run(&["--trials", "many"]), "--trials");
    assert_refused(
        &qosnav(&[
            "simulate",
            "--scenario",
            "scenarios/paper.json",
            "--method",
            "rrt",
        ]),
        "rrt",
    );
    assert!(!out.exists());
}

/// The summary reports the separation at sub-steps along the exact arcs
/// (docs/model.md §5): counts at least the sampling-time ones, and the
/// smallest distances of every trial.
#[test]
fn the_summary_reports_separation_at_sub_steps() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _) = simulate(dir.path(), "astar", "s", "2");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let s = &v["summary"];
    let n = |key: &str| s[key].as_f64().unwrap_or_else(|| panic!("{key}: {s}"));
    assert!(n("agv_violations_substep") >= n("agv_violations"));
    assert!(n("obstacle_violations_substep") >= n("obstacle_violations"));
    let per_trial = v["per_trial"].as_array().unwrap();
    let min_of = |key: &str| {
        per_trial
            .iter()
            .map(|t| t[key].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min)
    };
    assert_eq!(n("min_agv_distance_m"), min_of("min_agv_distance_m"));
    assert_eq!(
        n("min_obstacle_distance_m"),
        min_of("min_obstacle_distance_m")
    );
    assert!(n("min_agv_distance_m") > 0.0);
}

/// Coordinated fleets keep their distance (docs/model.md §5, "Coordinated
/// fleets"): with reservations and the safety filter no AGV comes nearer
/// than D_hit = 1 m to another or to an obstacle, at any sub-step of any
/// sampling time, for either method. Without coordination the same trials
/// come far closer, which is what makes this a test of the coordination.
#[test]
fn coordinated_fleets_keep_d_hit_at_every_sub_step() {
    let dir = tempfile::tempdir().unwrap();
    let run = |method: &str, coordination: &str| {
        let out = dir.path().join(format!("{method}-{coordination}.json"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_qosnav"))
            .args([
                "simulate",
                "--scenario",
                paper().to_str().unwrap(),
                "--method",
                method,
                "--coordination",
                coordination,
                "--trials",
                "2",
                "--seed",
                "7",
                "--duration-s",
                "1800",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        v["summary"].clone()
    };
    for method in ["proposed", "astar"] {
        let s = run(method, "reservations");
        assert_eq!(s["coordination"], "reservations");
        for key in [
            "agv_violations",
            "obstacle_violations",
            "agv_violations_substep",
            "obstacle_violations_substep",
        ] {
            assert_eq!(s[key], 0, "{method}: {key}: {s}");
        }
        assert!(
            s["min_agv_distance_m"].as_f64().unwrap() >= 1.0,
            "{method}: {s}"
        );
        assert!(
            s["min_obstacle_distance_m"].as_f64().unwrap() >= 1.0,
            "{method}: {s}"
        );
        assert!(s["tasks_finished"].as_u64().unwrap() > 0, "{method}: {s}");
        let alone = run(method, "none");
        assert!(
            alone["agv_violations_substep"].as_u64().unwrap() > 0,
            "{method}: {alone}"
        );
        assert!(
            alone["min_agv_distance_m"].as_f64().unwrap() < 1.0,
            "{method}: {alone}"
        );
    }
}

/// A run in memory writes what `--out` writes, byte for byte; a raised stop
/// ends it with `Error::Interrupted` before any trial (what the Python
/// package's Ctrl-C does).
#[test]
fn a_run_in_memory_is_the_out_file_and_stops_when_asked() {
    use qosnav::experiment::RunArgs;
    use std::sync::atomic::AtomicBool;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    simulate_ok(
        paper().to_str().unwrap(),
        "astar",
        4,
        120.0,
        &["--seed", "3", "--out", out.to_str().unwrap()],
    );
    let world = World::new(Scenario::load(&paper()).unwrap()).unwrap();
    let run = RunArgs {
        trials: Some(4),
        seed: 3,
        duration_s: Some(120.0),
    };
    let options = run.options(&world, 1, false).unwrap();
    let go = AtomicBool::new(false);
    let ran = qosnav::simulate::run_in_memory(&world, Method::ASTAR, &options, &go, || {}).unwrap();
    assert_eq!(ran.json, std::fs::read_to_string(&out).unwrap());
    assert!(ran.trace.is_none());
    let stop = AtomicBool::new(true);
    let e = qosnav::simulate::run_in_memory(&world, Method::ASTAR, &options, &stop, || {});
    assert!(matches!(e, Err(qosnav::Error::Interrupted)), "{e:?}");
}
