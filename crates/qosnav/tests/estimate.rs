//! Radio maps learned from measurements (docs/model.md §1, "Maps learned
//! from measurements") through the binary and the façade: the estimate's
//! CSV against a kriging solve of its own measurements, a file of
//! measurements, what the planners see, and every refusal in one line.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;
use nav_core::{DVec2, RadioMap};
use qosnav::{Scenario, World};
use serde_json::json;
use std::path::Path;

/// The paper scenario with `radio.estimate` set, written into `dir`.
fn with_estimate(dir: &Path, name: &str, estimate: serde_json::Value) -> String {
    let path = paper_with(
        dir,
        name,
        "/radio/shadowing",
        json!({"enabled": true, "std_db": 5.9, "decorrelation_m": 20.0}),
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["radio"]["estimate"] = estimate;
    write(dir, name, &v.to_string())
        .to_str()
        .unwrap()
        .to_string()
}

fn world(path: &str) -> World {
    World::new(Scenario::load(Path::new(path)).unwrap()).unwrap()
}

/// The CSV is the posterior of the world's own measurements: mean and std
/// from an independent use of the kriging crate on them, to 1e-9 dB; the
/// SE column is Shannon's of the mean; samples are distinct free cells,
/// the same for the same seed and trial and others for another trial.
#[test]
fn the_csv_is_the_posterior_of_the_trial_s_measurements() {
    let dir = tempfile::tempdir().unwrap();
    let s = with_estimate(
        dir.path(),
        "s.json",
        json!({"samples": 60, "noise_std_db": 1.5}),
    );
    let out = dir.path().join("est.csv");
    let o = qosnav_ok(&[
        "estimate",
        "--scenario",
        &s,
        "--seed",
        "4",
        "--trial",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = String::from_utf8(o.stdout).unwrap();
    assert!(
        line.starts_with("estimate: 60 measurements; over "),
        "{line}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("x_m,y_m,snr_db,snr_std_db,se_bps_hz,free\n"));
    let rows = csv_rows(&text);
    let w = world(&s);
    let truth = w.radio_map(4, 3, true).unwrap();
    let m = w.measurements(4, 3, &truth).unwrap().unwrap();
    assert_eq!(m.points.len(), 60);
    let g = w.geometry();
    let free = nav_core::PlanningMap::free_mask(w.planning_map());
    let mut cells: Vec<usize> = m
        .points
        .iter()
        .map(|&p| g.index(g.cell_containing(p).unwrap()))
        .collect();
    assert!(cells.iter().all(|&k| free[k]));
    cells.sort_unstable();
    cells.dedup();
    assert_eq!(cells.len(), 60, "distinct cells");
    let other = w
        .measurements(4, 4, &w.radio_map(4, 4, true).unwrap())
        .unwrap()
        .unwrap();
    assert_ne!(other.points, m.points);
    assert_eq!(w.measurements(4, 3, &truth).unwrap().unwrap(), m);
    // The posterior by hand.
    let prior = w.radio_map(4, 3, false).unwrap();
    let residuals: Vec<f64> = m
        .points
        .iter()
        .zip(&m.snr_db)
        .map(|(p, y)| y - prior.snr_db_at(*p))
        .collect();
    let cov = kriging::Gudmundson {
        std_db: 5.9,
        decorrelation_m: 20.0,
    };
    let k = kriging::Kriging::new(cov, 1.5, &m.points, &residuals).unwrap();
    for (idx, r) in rows.iter().enumerate().step_by(37) {
        let e = k.at(g.centre(g.cell(idx)));
        let mean = prior.snr_db_cells()[idx] + e.mean_db;
        assert!((r[2] - mean).abs() < 1e-9, "{r:?} {mean}");
        assert!((r[3] - e.std_db).abs() < 1e-9, "{r:?} {e:?}");
        assert_eq!(r[4], nav_core::se_from_snr_db(r[2]));
    }
}

/// A file of measurements is read in the map frame and used for every
/// trial; planning sees the estimate, not the truth: the DP's plan on the
/// estimate from measurements of a hall's one strong spot goes there.
#[test]
fn measurements_from_a_file_and_plans_on_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    // Twenty measurements of a 25 dB bump around (25, 10) on top of the prior.
    let base = with_estimate(dir.path(), "base.json", json!({"samples": 0}));
    let w = world(&base);
    let prior = w.radio_map(0, 0, false).unwrap();
    let mut csv = String::from("x_m,y_m,snr_db\n");
    for k in 0..20 {
        let p = DVec2::new(20.0 + 0.5 * k as f64, 10.0);
        csv += &format!("{},{},{}\n", p.x, p.y, prior.snr_db_at(p) + 25.0);
    }
    std::fs::write(dir.path().join("m.csv"), csv).unwrap();
    let s = with_estimate(
        dir.path(),
        "file.json",
        json!({"measurements": "m.csv", "noise_std_db": 0.5}),
    );
    let said = String::from_utf8(qosnav_ok(&["validate", "--scenario", &s]).stdout).unwrap();
    assert!(
        said.contains("radio estimate: the planners plan on the kriging estimate from the 20 measurements of m.csv, noise 0.5 dB"),
        "{said}"
    );
    let w = world(&s);
    for trial in [0, 5] {
        let truth = w.radio_map(0, trial, true).unwrap();
        let m = w.measurements(0, trial, &truth).unwrap().unwrap();
        assert_eq!(m.points.len(), 20);
        assert_eq!(m.points[0], DVec2::new(20.0, 10.0));
    }
    let e = w.estimate(0, 0, true).unwrap().unwrap();
    let g = w.geometry();
    let near = g.index(g.cell_containing(DVec2::new(24.0, 10.0)).unwrap());
    assert!(e.snr_db[near] - prior.snr_db_cells()[near] > 20.0);
    // The planners' map is the estimate's: a plan through the bump.
    let plan = qosnav_ok(&[
        "plan",
        "--scenario",
        &s,
        "--planner",
        "dp",
        "--from",
        "5,5",
        "--to",
        "45,5",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&plan.stdout).unwrap();
    let through = v["cells"].as_array().unwrap().iter().any(|c| {
        let (x, y) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        (20.0..=30.0).contains(&x) && (y - 10.0).abs() < 2.0
    });
    assert!(through, "{v}");
    // Without measurements the prior is the estimate: std σ everywhere.
    let e0 = world(&base).estimate(0, 0, true).unwrap().unwrap();
    assert!(e0.std_db.unwrap().iter().all(|s| (s - 5.9).abs() < 1e-12));
    assert_eq!(e0.snr_db, prior.snr_db_cells());
}

/// A run with an estimate plans on it and scores the truth: the same for
/// any thread count, and the paper's DP still gains over A* from 100
/// measurements.
#[test]
fn a_run_plans_on_the_estimate_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let s = with_estimate(dir.path(), "s.json", json!({"samples": 100}));
    let run = |threads: &str, method: &str| {
        let out = dir.path().join(format!("{method}-{threads}.json"));
        let args = [
            "simulate",
            "--scenario",
            &s,
            "--method",
            method,
            "--trials",
            "4",
            "--duration-s",
            "900",
            "--out",
            out.to_str().unwrap(),
        ];
        qosnav_on_threads(args, threads);
        std::fs::read(&out).unwrap()
    };
    let one = run("1", "proposed");
    assert_eq!(one, run("2", "proposed"));
    let astar = run("2", "astar");
    let se = |b: &[u8]| {
        serde_json::from_slice::<serde_json::Value>(b).unwrap()["summary"]["mean_se_bps_hz"]
            .as_f64()
            .unwrap()
    };
    assert!(se(&one) > se(&astar), "{} vs {}", se(&one), se(&astar));
}

#[test]
fn bad_estimates_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    for (estimate, needle) in [
        (json!({}), "radio.estimate: give one of measurements"),
        (
            json!({"samples": 3, "measurements": "m.csv"}),
            "radio.estimate: give one of",
        ),
        (
            json!({"online": {"every_s": 0}}),
            "radio.estimate.online.every_s: must be a finite time above 0 s, got 0",
        ),
        (
            json!({"online": {"every_s": 60}, "noise_std_db": 0}),
            "radio.estimate.noise_std_db: must be above 0 with online",
        ),
        (
            json!({"online": {"every_s": 60}, "samples": 3}),
            "radio.estimate: give one of",
        ),
        (json!({"online": {"every": 60}}), "unknown field `every`"),
        (
            json!({"samples": 2_000_000}),
            "radio.estimate.samples: must be at most 1048576",
        ),
        (
            json!({"samples": 3, "noise_std_db": -1}),
            "radio.estimate.noise_std_db",
        ),
        (
            json!({"samples": 3, "confidence_k": 9}),
            "radio.estimate.confidence_k",
        ),
        (json!({"samples": 3, "every": 1}), "unknown field `every`"),
        (
            json!({"measurements": "missing.csv"}),
            "radio.estimate.measurements",
        ),
    ] {
        let s = with_estimate(dir.path(), "bad.json", estimate);
        assert_refused(&qosnav(&["validate", "--scenario", &s]), needle);
    }
    for (csv, needle) in [
        ("x,y,snr\n1,1,3\n", "the header must be x_m,y_m,snr_db"),
        ("x_m,y_m,snr_db\n1,1\n", "line 2: expected 3 finite numbers"),
        (
            "x_m,y_m,snr_db\n1,1,NaN\n",
            "line 2: expected 3 finite numbers",
        ),
        (
            "x_m,y_m,snr_db\n100,1,3\n",
            "line 2: (100, 1) m is outside the area",
        ),
        ("x_m,y_m,snr_db\n", "no measurement in the file"),
        (
            "x_m,y_m,snr_db,bs\n1,1,3,1\n",
            "line 2: bs 1 is not a station (0 to 0)",
        ),
    ] {
        std::fs::write(dir.path().join("m.csv"), csv).unwrap();
        let s = with_estimate(dir.path(), "file.json", json!({"measurements": "m.csv"}));
        assert_refused(&qosnav(&["validate", "--scenario", &s]), needle);
    }
    // Without shadowing there is nothing to learn; estimate needs the
    // section.
    let flat = paper_with(
        dir.path(),
        "flat.json",
        "/radio/shadowing/enabled",
        json!(false),
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&flat).unwrap()).unwrap();
    v["radio"]["estimate"] = json!({"samples": 3});
    let flat = write(dir.path(), "flat.json", &v.to_string());
    assert_refused(
        &qosnav(&["validate", "--scenario", flat.to_str().unwrap()]),
        "nothing to learn",
    );
    assert_refused(
        &qosnav(&["estimate", "--scenario", paper().to_str().unwrap()]),
        "--scenario: the scenario has no radio.estimate section",
    );
    // More samples than free cells: named when the trial is formed.
    let s = with_estimate(dir.path(), "many.json", json!({"samples": 10_000}));
    assert_refused(
        &qosnav(&["estimate", "--scenario", &s]),
        "radio.estimate.samples: 10000 measurements at distinct free cells, but the map has",
    );
}

/// Above exact kriging's limit the CSV is local kriging's posterior of the
/// world's own measurements (docs/model.md §1, "Above 4096"): each cell's
/// mean and std are the kriging crate's local kriging to 1e-9 dB (whose
/// error against exact kriging the crate's tests bound).
#[test]
fn above_4096_measurements_the_csv_is_local_kriging() {
    let dir = tempfile::tempdir().unwrap();
    // 5000 rows on a quasi-random sequence over the hall (Roberts' R2, of
    // the plastic number).
    let mut csv = String::from("x_m,y_m,snr_db\n");
    for k in 0..5000 {
        let (u, v) = (
            (k as f64 * 0.618_034) % 1.0,
            (k as f64 * 0.381_966 + 0.5) % 1.0,
        );
        let snr = 20.0 + 5.0 * (7.0 * u).sin() + 3.0 * (11.0 * v).cos();
        csv.push_str(&format!("{},{},{snr}\n", 50.0 * u, 50.0 * v));
    }
    write(dir.path(), "m.csv", &csv);
    let s = with_estimate(dir.path(), "s.json", json!({"measurements": "m.csv"}));
    let out = dir.path().join("est.csv");
    let o = qosnav_ok(&["estimate", "--scenario", &s, "--out", out.to_str().unwrap()]);
    let line = String::from_utf8(o.stdout).unwrap();
    assert!(
        line.starts_with("estimate: 5000 measurements; over "),
        "{line}"
    );
    let rows = csv_rows(&std::fs::read_to_string(&out).unwrap());
    let w = world(&s);
    let truth = w.radio_map(0, 0, true).unwrap();
    let m = w.measurements(0, 0, &truth).unwrap().unwrap();
    let prior = w.radio_map(0, 0, false).unwrap();
    let residuals: Vec<f64> = (m.points.iter().zip(&m.snr_db))
        .map(|(p, y)| y - prior.snr_db_at(*p))
        .collect();
    let cov = kriging::Gudmundson {
        std_db: 5.9,
        decorrelation_m: 20.0,
    };
    let g = w.geometry();
    let centres: Vec<DVec2> = (0..g.len()).map(|k| g.centre(g.cell(k))).collect();
    let var = vec![1.0; m.points.len()];
    let local = kriging::Local::new(
        cov,
        &var,
        &m.points,
        &residuals,
        kriging::LocalConfig::DEFAULT,
    )
    .unwrap()
    .at_all(&centres, true)
    .unwrap();
    for (idx, r) in rows.iter().enumerate().step_by(13) {
        let mean = prior.snr_db_cells()[idx] + local[idx].mean_db;
        assert!((r[2] - mean).abs() < 1e-9, "{r:?} {mean}");
        assert!((r[3] - local[idx].std_db).abs() < 1e-9, "{r:?}");
    }
}

/// With several stations each link is estimated on its own, from the rows
/// of its station, and the planners see their SINR: two co-channel
/// stations, measurements of each link from a file with a `bs` column; the
/// samples measure every link at each cell.
#[test]
fn several_stations_are_estimated_link_by_link() {
    let dir = tempfile::tempdir().unwrap();
    let two = std::fs::read_to_string(workspace_root().join("scenarios/two-bs.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&two).unwrap();
    v["radio"]["estimate"] = json!({"samples": 40, "noise_std_db": 1.0});
    let s = write(dir.path(), "two.json", &v.to_string());
    let w = world(s.to_str().unwrap());
    let truth = w.radio_map(1, 0, true).unwrap();
    let m = w.measurements(1, 0, &truth).unwrap().unwrap();
    assert_eq!(m.points.len(), 80);
    assert_eq!(&m.station[..4], &[0, 1, 0, 1]);
    assert_eq!(m.points[0], m.points[1]);
    // Each link by hand: its own rows, its own prior.
    let prior = w.radio_map(1, 0, false).unwrap();
    let cov = kriging::Gudmundson {
        std_db: w.radio_config().shadowing_std_db,
        decorrelation_m: w.radio_config().decorrelation_m,
    };
    let e = w.estimate(1, 0, true).unwrap().unwrap();
    let g = w.geometry();
    let links: Vec<Vec<f64>> = (0..2)
        .map(|b| {
            let rows: Vec<usize> = (0..80).filter(|&j| m.station[j] == b).collect();
            let points: Vec<DVec2> = rows.iter().map(|&j| m.points[j]).collect();
            let r: Vec<f64> = rows
                .iter()
                .map(|&j| m.snr_db[j] - prior.link_snr_db_at(b as usize, m.points[j]).unwrap())
                .collect();
            let k = kriging::Kriging::new(cov, 1.0, &points, &r).unwrap();
            let base = prior.link_snr_db_cells(b as usize).unwrap();
            (0..g.len())
                .map(|c| base[c] + k.at(g.centre(g.cell(c))).mean_db)
                .collect()
        })
        .collect();
    // The planners' map is those links combined as the scenario combines
    // them: co-channel SINR, association to the strongest.
    let serving = e.map.serving_cells();
    for c in (0..g.len()).step_by(53) {
        let strongest = usize::from(links[1][c] > links[0][c]);
        assert_eq!(serving[c] as usize, strongest, "cell {c}");
        let (s, i) = (links[strongest][c], links[1 - strongest][c]);
        let noise = 0.0; // SNRs are over the noise: SINR = S / (1 + I).
        let sinr = 10.0 * ((10f64.powf(s / 10.0)) / (1.0 + 10f64.powf((i - noise) / 10.0))).log10();
        assert!(
            (e.snr_db[c] - sinr).abs() < 1e-9,
            "cell {c}: {} vs {sinr}",
            e.snr_db[c]
        );
    }
    // A file needs the bs column with two stations.
    std::fs::write(dir.path().join("m.csv"), "x_m,y_m,snr_db\n1,1,3\n").unwrap();
    v["radio"]["estimate"] = json!({"measurements": "m.csv"});
    let f = write(dir.path(), "file.json", &v.to_string());
    assert_refused(
        &qosnav(&["validate", "--scenario", f.to_str().unwrap()]),
        "with 2 stations the header must be x_m,y_m,snr_db,bs",
    );
    std::fs::write(
        dir.path().join("m.csv"),
        "x_m,y_m,snr_db,bs\n1,1,3,0\n5,5,9,1\n",
    )
    .unwrap();
    let w = world(f.to_str().unwrap());
    assert_eq!(w.measurements_in_file(), 2);
    assert!(w.estimate(0, 0, false).unwrap().is_some());
}

/// The online fleet (docs/model.md §1, "The online fleet"): the learner
/// updates the planners' map at the first sampling time at or after each
/// multiple of `every_s`, and only then; before the first it is the prior.
#[test]
fn the_online_learner_updates_every_every_s() {
    use nav_core::Learner;
    let dir = tempfile::tempdir().unwrap();
    let s = with_estimate(
        dir.path(),
        "s.json",
        json!({"online": {"every_s": 60}, "noise_std_db": 1.0}),
    );
    let w = world(&s);
    let truth = w.radio_map(0, 2, true).unwrap();
    let prior = w.radio_map(0, 2, false).unwrap();
    let mut online = qosnav::Online::new(&w, 0, 2, &truth).unwrap().unwrap();
    assert_eq!(online.known().snr_db_cells(), prior.snr_db_cells());
    // Two free cells, off their centres.
    let g = w.geometry();
    let free = nav_core::PlanningMap::free_mask(w.planning_map());
    let frees: Vec<usize> = (0..g.len()).filter(|&k| free[k]).collect();
    let positions =
        [frees[0], frees[frees.len() / 2]].map(|k| g.centre(g.cell(k)) + DVec2::new(0.1, -0.05));
    let mut updated = Vec::new();
    for k in 0..=250u32 {
        let t = f64::from(k) * 0.75;
        if online.observe(t, &positions).unwrap() {
            updated.push(t);
        }
    }
    // 60 s is 80 steps of 0.75 s; 120 s is 160; 180 s is 240.
    assert_eq!(updated, vec![60.0, 120.0, 180.0]);
    assert_eq!(online.updates, 3);
    assert_eq!(online.reports, 2 * 251);
    // Two cells measured: the map moved towards the truth there.
    for p in positions {
        let k = g.index(g.cell_containing(p).unwrap());
        let (known, t, pr) = (
            online.known().snr_db_cells()[k],
            truth.snr_db_cells()[k],
            prior.snr_db_cells()[k],
        );
        assert!(
            (known - t).abs() < (pr - t).abs().max(0.3),
            "{known} {t} {pr}"
        );
    }
}

/// What a fleet learns in an hour: better than the prior, and calibrated
/// (the truth within ±2σ* at 90-98 % of the free cells, pooled over four
/// trials), from `qosnav estimate`; the proposed method that learns keeps
/// SE above the one that knows only the prior, paired over 6 trials with
/// the CI of the difference above 0; and runs are the same on any thread
/// count.
#[test]
fn an_online_fleet_learns_its_hall() {
    let dir = tempfile::tempdir().unwrap();
    let s = with_estimate(
        dir.path(),
        "s.json",
        json!({"online": {"every_s": 60}, "noise_std_db": 1.0}),
    );
    let (mut inside, mut cells) = (0.0, 0.0);
    for trial in 0..4 {
        let out = dir.path().join(format!("est-{trial}.csv"));
        let o = qosnav_ok(&[
            "estimate",
            "--scenario",
            &s,
            "--trial",
            &trial.to_string(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let line = String::from_utf8(o.stdout).unwrap();
        assert!(
            line.starts_with("estimate: learned online by the proposed method's fleet over 3600 s, its reports in "),
            "{line}"
        );
        let number = |after: &str| -> f64 {
            let rest = &line[line.find(after).unwrap() + after.len()..];
            rest.split(|c: char| !(c.is_ascii_digit() || c == '.'))
                .next()
                .unwrap()
                .parse()
                .unwrap()
        };
        let (rmse, prior) = (number("RMSE "), number("shadowing: "));
        assert!(rmse < 0.6 * prior, "{line}");
        let share = number("±2σ* in ") / 100.0;
        let n = number("over ");
        inside += share * n;
        cells += n;
    }
    let coverage = inside / cells;
    assert!((0.90..=0.98).contains(&coverage), "{coverage}");
    let prior = with_estimate(dir.path(), "p.json", json!({"samples": 0}));
    let run = |scenario: &str, threads: &str| {
        let out = dir.path().join(format!("run-{threads}.json"));
        let args = [
            "simulate",
            "--scenario",
            scenario,
            "--method",
            "proposed",
            "--trials",
            "6",
            "--duration-s",
            "1800",
            "--out",
            out.to_str().unwrap(),
        ];
        qosnav_on_threads(args, threads);
        std::fs::read(&out).unwrap()
    };
    let online = run(&s, "1");
    assert_eq!(online, run(&s, "2"));
    let per_trial = |b: &[u8]| -> Vec<f64> {
        let v: serde_json::Value = serde_json::from_slice(b).unwrap();
        v["per_trial"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["mean_se_bps_hz"].as_f64().unwrap())
            .collect()
    };
    let d: Vec<f64> = (per_trial(&online).iter().zip(per_trial(&run(&prior, "2"))))
        .map(|(a, b)| a - b)
        .collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // Student's t at 5 degrees of freedom, two-sided 95 %.
    assert!(mean - 2.571 * sd / n.sqrt() > 0.0, "{d:?}");
}
