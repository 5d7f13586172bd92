#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! `cargo xtask fleet` over its layouts, run as a user runs it, at a tiny
//! size: every layout's files and one summary, which agrees with them.

use std::path::Path;
use std::process::{Command, Output};

const LAYOUTS: [&str; 6] = [
    "warehouse",
    "paper-aisles",
    "ros-hall",
    "single-lane-loop",
    "nav2-warehouse",
    "nav2-depot",
];
const MODES: [&str; 3] = ["none", "reservations", "priority"];

fn xtask(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The CSV as a header and rows of fields.
fn table(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

#[test]
fn the_layouts_run_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fleet");
    let o = xtask(
        &[
            "fleet",
            "--sizes",
            "3",
            "--trials",
            "2",
            "--duration-s",
            "60",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let mut expected: Vec<String> = LAYOUTS.map(String::from).to_vec();
    expected.push("summary.csv".into());
    expected.sort();
    assert_eq!(names, expected, "nothing staged is left");

    let (header, summary) = table(&std::fs::read_to_string(out.join("summary.csv")).unwrap());
    assert_eq!(header.len(), 20, "{header:?}");
    assert_eq!(summary.len(), LAYOUTS.len() * 2 * MODES.len());
    let at = |name: &str| column(&header, name);
    for (k, layout) in LAYOUTS.iter().enumerate() {
        let rows = &summary[6 * k..6 * (k + 1)];
        let dir = out.join(layout);
        assert!(
            std::fs::read_to_string(dir.join("fleet.svg"))
                .unwrap()
                .contains("<svg")
        );
        let png = std::fs::read(dir.join("fleet.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{layout}: fleet.png");
        let (fh, fleet) = table(&std::fs::read_to_string(dir.join("fleet.csv")).unwrap());
        assert_eq!(fleet.len(), 6, "{layout}: one row per method and mode");
        for (r, f) in rows.iter().zip(&fleet) {
            assert_eq!(r[at("layout")], *layout);
            assert_eq!(r[at("agvs")], "3");
            // The summary repeats the layout's own table.
            for name in [
                "method",
                "coordination",
                "trials",
                "mean_se_bps_hz",
                "se_gain_percent",
                "se_gain_ci95_low",
                "tasks_finished_per_agv_hour",
                "abandoned_fraction",
                "held_fraction",
                "agv_violations_substep",
            ] {
                assert_eq!(r[at(name)], f[column(&fh, name)], "{layout}: {name}");
            }
            // Admission holds AGVs back under priority coordination only.
            let held: f64 = r[at("held_fraction")].parse().unwrap();
            assert!((0.0..=1.0).contains(&held), "{layout}: {held}");
            if r[at("coordination")] != "priority" {
                assert_eq!(held, 0.0, "{layout}");
            }
            let wall: f64 = r[at("wall_s_per_trial")].parse().unwrap();
            assert!(wall.is_finite() && wall >= 0.0, "{layout}: {wall}");
            assert!(r[at("roadmap_vertices")].parse::<usize>().unwrap() > 3);
            assert!(["true", "false"].contains(&r[at("priority_guarantee")].as_str()));
        }
        // Every method under every mode, in the study's order; the gain is
        // the proposed method's over A* under the same mode, inside its
        // interval, and none for A* itself.
        for (pair, mode) in rows.chunks(2).zip(MODES) {
            let (proposed, astar) = (&pair[0], &pair[1]);
            assert_eq!(
                (
                    proposed[at("method")].as_str(),
                    astar[at("method")].as_str()
                ),
                ("proposed", "astar")
            );
            assert_eq!(proposed[at("coordination")], mode);
            assert_eq!(astar[at("coordination")], mode);
            let f = |name: &str| -> f64 { proposed[at(name)].parse().unwrap() };
            let (gain, lo, hi) = (
                f("se_gain_percent"),
                f("se_gain_ci95_low"),
                f("se_gain_ci95_high"),
            );
            assert!(
                lo <= gain && gain <= hi,
                "{layout}, {mode}: {lo} {gain} {hi}"
            );
            assert_eq!(astar[at("se_gain_percent")], "NaN");
        }
        // Reservations keep the fleet apart at every sub-step
        // (docs/model.md §5, "Coordinated fleets").
        for r in &rows[2..4] {
            assert_eq!(r[at("agv_violations_substep")], "0", "{layout}: {r:?}");
        }
    }
}

#[test]
fn a_bad_layout_or_size_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    for (args, needle) in [
        (
            vec!["fleet", "--layouts", "warehouse,nope"],
            "invalid value 'nope' for '--layouts <LAYOUTS>': no layout `nope` (one of warehouse, \
             paper-aisles, ros-hall, single-lane-loop, nav2-warehouse, nav2-depot)",
        ),
        (
            vec!["fleet", "--layouts", "ros-hall", "--scenario", "x.json"],
            "'--layouts <LAYOUTS>' cannot be used with '--scenario <SCENARIO>'",
        ),
        // A size the fourth layout cannot hold fails before the first runs.
        (
            vec!["fleet", "--sizes", "3,16", "--trials", "1000"],
            "single-lane-loop: --sizes 16: priority coordination needs more transport points \
             than AGVs, the scenario has 16",
        ),
        (
            vec!["fleet", "--layouts", "paper-aisles", "--sizes", "41"],
            "paper-aisles: --sizes 41: transport_points",
        ),
    ] {
        let o = xtask(&args, &out);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{needle:?} in {stderr:?}");
        assert!(!out.exists(), "no output on error");
    }
}

/// On a layout with speed zones reservations cannot plan (docs/model.md §3,
/// "Speed zones"): the study runs the other modes, says so once, and its
/// table has no reservations rows.
#[test]
fn a_layout_with_speed_zones_runs_without_reservations() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("zones");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = root.join("scenarios/nav2-depot-zones.json");
    let o = xtask(
        &[
            "fleet",
            "--scenario",
            scenario.to_str().unwrap(),
            "--sizes",
            "3,5",
            "--trials",
            "1",
            "--duration-s",
            "30",
        ],
        &out,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert_eq!(
        stderr
            .matches("speed zones, so reservations coordination is left out")
            .count(),
        1,
        "{stderr}"
    );
    assert!(stderr.contains(": 2 sizes x"), "{stderr}");
    let (header, rows) = table(&std::fs::read_to_string(out.join("fleet.csv")).unwrap());
    let mode = column(&header, "coordination");
    let modes: Vec<&str> = rows.iter().map(|r| r[mode].as_str()).collect();
    assert_eq!(modes.len(), 2 * 4, "{modes:?}");
    assert!(
        modes.iter().all(|m| *m == "none" || *m == "priority"),
        "{modes:?}"
    );
}
