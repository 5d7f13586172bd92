#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The MCAP log and the replay page (docs/model.md §7): the log read back
//! with the mcap crate, the page opened in a real headless Chromium.

mod common;

use common::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

const HALL: &str = "scenarios/ros-hall.json";

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the binary and asserts it succeeded.
fn run_ok(args: &[&str]) {
    let out = qosnav(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `simulate` of the sample hall, 60 s, seed 3, with `extra` flags.
fn simulate(extra: &[&str]) {
    let mut args = vec![
        "simulate",
        "--scenario",
        HALL,
        "--method",
        "proposed",
        "--seed",
        "3",
        "--duration-s",
        "60",
    ];
    args.extend_from_slice(extra);
    run_ok(&args);
}

#[test]
fn the_mcap_log_reads_back_with_foxglove_schemas_and_simulation_times() {
    let dir = tempfile::tempdir().unwrap();
    let (log, trace) = (dir.path().join("run.mcap"), dir.path().join("t.csv"));
    simulate(&[
        "--trials",
        "2",
        "--mcap",
        path(&log),
        "--mcap-trial",
        "1",
        "--trace",
        path(&trace),
    ]);
    let bytes = std::fs::read(&log).unwrap();

    let required: BTreeMap<&str, &[&str]> = qosnav::mcap_log::SCHEMAS.into_iter().collect();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut last_time = 0u64;
    let mut agv0 = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        assert!(m.log_time >= last_time, "log times never go back");
        last_time = m.log_time;
        let json: Value = serde_json::from_slice(&m.data).unwrap();
        for field in required[schema.name.as_str()] {
            assert!(
                json.get(field).is_some(),
                "{} lacks {field}",
                m.channel.topic
            );
        }
        // The schema text itself is JSON Schema listing the same fields.
        let text: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(
            text["required"].as_array().unwrap().len(),
            required[schema.name.as_str()].len()
        );
        if m.channel.topic == "/map/se" {
            let data = json["data"].as_str().unwrap();
            let rows = 68; // 34 m at 0.5 m
            let stride = json["row_stride"].as_u64().unwrap() as usize;
            assert_eq!(data.len(), (rows * stride).div_ceil(3) * 4);
            // The grid's corner is the map's origin (docs/model.md §2).
            assert_eq!(json["pose"]["position"]["x"], -12.3);
        }
        if m.channel.topic == "/agv/0" {
            assert_eq!(
                m.log_time,
                qosnav::mcap_log::log_time_ns(json["t_s"].as_f64().unwrap())
            );
            agv0.push(json);
        }
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
    }
    let names: Vec<String> = {
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut n: Vec<String> = summary.schemas.values().map(|s| s.name.clone()).collect();
        n.sort();
        n
    };
    assert_eq!(
        names,
        ["foxglove.Grid", "foxglove.SceneUpdate", "qosnav.AgvSample"]
    );
    // 60 s at Δt = 1 s: 61 sampling times.
    for topic in ["/agvs", "/agv/0", "/agv/1", "/agv/2"] {
        assert_eq!(counts[topic], 61, "{topic}");
    }
    for topic in ["/map/se", "/map/free", "/obstacles"] {
        assert_eq!(counts[topic], 1, "{topic}");
    }
    assert!(counts["/plans"] >= 1);

    // The log shows trial 1 in the map frame, as the trace does.
    let csv = std::fs::read_to_string(&trace).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .filter(|r: &Vec<&str>| r[0] == "1" && r[2] == "0")
        .collect();
    assert_eq!(rows.len(), agv0.len());
    // serde_json's parser may miss the last bit of a float (the writer's
    // text is exact), hence the tolerance.
    let same = |text: &str, json: &Value| {
        let (a, b) = (text.parse::<f64>().unwrap(), json.as_f64().unwrap());
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
    };
    for (r, j) in rows.iter().zip(&agv0) {
        same(r[3], &j["x_m"]);
        same(r[4], &j["y_m"]);
        same(r[8], &j["se_bps_hz"]);
    }

    // Without a trace the trial is run again alone: the same log, byte for
    // byte, and the summary is the same as without any log.
    let (again, s1, s2) = (
        dir.path().join("again.mcap"),
        dir.path().join("s1.json"),
        dir.path().join("s2.json"),
    );
    simulate(&[
        "--trials",
        "2",
        "--mcap",
        path(&again),
        "--mcap-trial",
        "1",
        "--out",
        path(&s1),
    ]);
    simulate(&["--trials", "2", "--out", path(&s2)]);
    assert_eq!(std::fs::read(&again).unwrap(), bytes);
    assert_eq!(std::fs::read(&s1).unwrap(), std::fs::read(&s2).unwrap());
}

#[test]
fn an_mcap_trial_beyond_the_run_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.mcap");
    let out = qosnav(&[
        "simulate",
        "--scenario",
        HALL,
        "--method",
        "proposed",
        "--trials",
        "2",
        "--duration-s",
        "10",
        "--mcap",
        path(&log),
        "--mcap-trial",
        "2",
    ]);
    assert_refused(&out, "--mcap-trial");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no stray file"
    );
}

/// Chromium, if it is installed; with `QOSNAV_REQUIRE_BROWSER=1` (CI) it
/// must be.
fn chromium() -> Option<&'static str> {
    let found = Command::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        return Some("chromium");
    }
    assert!(
        std::env::var("QOSNAV_REQUIRE_BROWSER").as_deref() != Ok("1"),
        "QOSNAV_REQUIRE_BROWSER=1 but no `chromium` on the PATH"
    );
    None
}

fn headless(browser: &str, profile: &Path, what: &[&str], url: &str) -> Vec<u8> {
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--window-size=1100,760",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(what)
        .arg(url)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn the_replay_page_draws_two_times_differently_without_a_script_error() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("replay.html");
    run_ok(&[
        "replay",
        "--scenario",
        HALL,
        "--seed",
        "0",
        "--trial",
        "1",
        "--method",
        "proposed",
        "--duration-s",
        "120",
        "--out",
        path(&page),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing to fetch.
    for outside in ["http:", "https:", "src=", "href="] {
        assert!(!html.contains(outside), "{outside}");
    }
    let Some(browser) = chromium() else {
        eprintln!("notice: no `chromium` on the PATH; the replay page was not opened in a browser");
        return;
    };
    let profile = dir.path().join("profile");
    let url = |t: u32| format!("file://{}#t={t}", page.display());
    let shot = |t: u32| {
        let png = dir.path().join(format!("t{t}.png"));
        headless(
            browser,
            &profile,
            &[&format!("--screenshot={}", png.display())],
            &url(t),
        );
        image::open(&png).unwrap().to_rgb8()
    };
    let (a, b) = (shot(10), shot(100));
    assert_eq!(a.dimensions(), b.dimensions());
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    // The AGVs, their plans, the clock and the table moved.
    assert!(differing > 200, "{differing} pixels differ");

    let dom = String::from_utf8(headless(browser, &profile, &["--dump-dom"], &url(100))).unwrap();
    assert!(
        dom.contains("id=\"replay-ready\""),
        "the page says it is drawn"
    );
    assert!(dom.contains("drawn at step 100"), "the hash picks the time");
    assert!(!dom.contains("id=\"script-error\""), "no script error");

    // The error marker itself works: a page whose script fails shows it.
    let broken = dir.path().join("broken.html");
    std::fs::write(
        &broken,
        html.replacen("JSON.parse(", "JSON.parse(\"{\" + ", 1),
    )
    .unwrap();
    let dom = headless(
        browser,
        &profile,
        &["--dump-dom"],
        &format!("file://{}", broken.display()),
    );
    let dom = String::from_utf8(dom).unwrap();
    assert!(dom.contains("id=\"script-error\""), "{dom}");
    assert!(!dom.contains("id=\"replay-ready\""));
}
