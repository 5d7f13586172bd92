#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Shards run as the job files run them (`--shard auto` under Slurm's and
//! Kubernetes' variables), merged, give the one-machine files byte for byte
//! (docs/model.md §6, "Shards").

use qosnav_fixtures::process::run_as_job;
use std::path::Path;
use std::process::Output;

fn xtask(args: &[&str], env: &[(&str, String)]) -> Output {
    run_as_job(env!("CARGO_BIN_EXE_xtask"), Path::new("."), args, env)
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Every file of `a` is in `b` with the same bytes, and no other.
fn same_files(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b));
    for n in names(a) {
        assert!(
            std::fs::read(a.join(&n)).unwrap() == std::fs::read(b.join(&n)).unwrap(),
            "{n:?} differs"
        );
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn four_slurm_shards_merged_equal_the_one_machine_reproduce() {
    let dir = tempfile::tempdir().unwrap();
    let (out, shards, single) = (
        dir.path().join("results"),
        dir.path().join("shards"),
        dir.path().join("single"),
    );
    let run = [
        "reproduce",
        "--trials",
        "7",
        "--duration-s",
        "120",
        "--seed",
        "3",
    ];
    ok(&xtask(&[&run[..], &["--out", s(&out)]].concat(), &[]));
    std::fs::rename(&out, &single).unwrap();
    // An array --array=10-13, as `deploy/slurm/reproduce.sbatch` submits it.
    for id in 10..14 {
        let env = [
            ("SLURM_ARRAY_TASK_ID", id.to_string()),
            ("SLURM_ARRAY_TASK_MIN", "10".into()),
            ("SLURM_ARRAY_TASK_COUNT", "4".into()),
        ];
        ok(&xtask(
            &[&run[..], &["--shard", "auto", "--out", s(&shards)]].concat(),
            &env,
        ));
    }
    // A re-run skips the complete shard.
    let env = [
        ("SLURM_ARRAY_TASK_ID", "11".into()),
        ("SLURM_ARRAY_TASK_COUNT", "4".into()),
        ("SLURM_ARRAY_TASK_MIN", "10".into()),
    ];
    let again = xtask(
        &[&run[..], &["--shard", "auto", "--out", s(&shards)]].concat(),
        &env,
    );
    ok(&again);
    assert!(String::from_utf8_lossy(&again.stderr).contains("skipped"));
    ok(&xtask(&["merge", s(&shards), "--out", s(&out)], &[]));
    same_files(&single, &out);

    // A shard missing, or given twice, is named.
    let half = dir.path().join("half");
    std::fs::create_dir(&half).unwrap();
    for ext in ["json", "records"] {
        let name = format!("shard-2-of-4.{ext}");
        std::fs::rename(shards.join(&name), half.join(&name)).unwrap();
    }
    let o = xtask(
        &["merge", s(&shards), "--out", s(&dir.path().join("m"))],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shards 2 of 4 are missing"));
    let o = xtask(
        &[
            "merge",
            s(&shards),
            s(&half),
            s(&half),
            "--out",
            s(&dir.path().join("m")),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 2/4 is given twice"));
    assert!(!dir.path().join("m").exists(), "no output on error");
    // A records file cut short is not complete: the merge says which.
    let records = half.join("shard-2-of-4.records");
    let bytes = std::fs::read(&records).unwrap();
    std::fs::write(&records, &bytes[..bytes.len() - 3]).unwrap();
    let o = xtask(
        &[
            "merge",
            s(&shards),
            s(&half),
            "--out",
            s(&dir.path().join("m")),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shard-2-of-4.records") && err.contains("cut short"),
        "{err}"
    );
    // A flipped bit in the middle of it, and a manifest whose scenario was
    // edited with its hash left stale, are refused the same way, naming the
    // file.
    let merge_fails = |file: &str, needle: &str| {
        let m = dir.path().join("m");
        let o = xtask(&["merge", s(&shards), s(&half), "--out", s(&m)], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(file) && err.contains(needle), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!m.exists(), "no output on error");
    };
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    std::fs::write(&records, &flipped).unwrap();
    merge_fails("shard-2-of-4.records", "corrupt");
    std::fs::write(&records, &bytes).unwrap();
    let manifest = shards.join("shard-0-of-4.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: qosnav::shard::Manifest = serde_json::from_str(&text).unwrap();
    m.scenario_text = m.scenario_text.replacen("paper", "edited", 1);
    std::fs::write(&manifest, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    merge_fails("shard-0-of-4.json", "scenario_text does not hash");
}

#[test]
fn kubernetes_shards_of_a_grid_sweep_merge_to_the_one_machine_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let (out, shards, single) = (
        dir.path().join("sweep"),
        dir.path().join("shards"),
        dir.path().join("single"),
    );
    let run = [
        "sweep",
        "--set",
        "agvs.count=3,4",
        "--set",
        "planning.slot_slack=1.0,1.3",
        "--trials",
        "3",
        "--duration-s",
        "60",
    ];
    ok(&xtask(&[&run[..], &["--out", s(&out)]].concat(), &[]));
    std::fs::rename(&out, &single).unwrap();
    for index in 0..3 {
        let env = [("JOB_COMPLETION_INDEX", index.to_string())];
        let args = ["--shard", "auto", "--shard-count", "3", "--out", s(&shards)];
        ok(&xtask(&[&run[..], &args].concat(), &env));
    }
    ok(&xtask(&["merge", s(&shards), "--out", s(&out)], &[]));
    same_files(&single, &out);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 8, "4 points x 2 methods");
    // A* ran once per fleet size: the slack does not reach it.
    let astar_from: Vec<&str> = rows.iter().map(|r| *r.last().unwrap()).collect();
    assert_eq!(astar_from, ["0", "0", "0", "0", "2", "2", "2", "2"]);
    assert_eq!(rows[1][6], rows[3][6], "the same A* SE at both slacks");
}

#[test]
fn bad_shard_flags_and_sets_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    for (args, env, needle) in [
        (
            vec!["reproduce", "--shard", "auto"],
            vec![],
            "--shard: auto: neither",
        ),
        (
            vec!["reproduce", "--shard", "auto"],
            vec![("JOB_COMPLETION_INDEX", "1".to_string())],
            "--shard-count: ",
        ),
        (vec!["reproduce", "--shard", "4/4"], vec![], "--shard: "),
        (vec!["sweep", "--shard", "1/x"], vec![], "--shard: "),
        (
            vec!["reproduce", "--shard-count", "3"],
            vec![],
            "--shard-count: ",
        ),
        (
            vec!["sweep", "--set", "planning.slot_slack=1,99"],
            vec![],
            "--set planning.slot_slack=99: planning.slot_slack: must be at most 10",
        ),
        (vec!["sweep", "--set", "agvs.nope=1"], vec![], "agvs.nope"),
        (vec!["sweep", "--set", "agvs.count"], vec![], "--set: "),
        (
            vec!["sweep", "--set", "agvs.count=2,1000"],
            vec![],
            "--set agvs.count=1000: ",
        ),
        (vec!["merge", "/no/such/dir"], vec![], "/no/such/dir"),
    ] {
        let o = xtask(&[&args[..], &["--out", s(&out)]].concat(), &env);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{needle:?} in {stderr:?}");
        assert!(!out.exists(), "no output on error: {args:?}");
    }
}

/// `qosnav simulate` as the library runs it: 4 trials of 60 s, seed 2.
fn simulate_with(scenario: &Path, method: &str, more: &[&str]) {
    let flags = [
        "--scenario",
        s(scenario),
        "--method",
        method,
        "--trials",
        "4",
        "--duration-s",
        "60",
        "--seed",
        "2",
    ];
    let flags: Vec<String> = [&flags[..], more]
        .concat()
        .iter()
        .map(|f| f.to_string())
        .collect();
    let args: qosnav::simulate::Args = qosnav::cli::parse_again("simulate", &flags).unwrap();
    qosnav::simulate::run(&args).unwrap();
}

#[test]
fn shards_merge_to_the_one_machine_qos_block() {
    // Two co-channel stations, six AGVs in two classes: the 5th-percentile
    // rate of the merge comes from the shards' histograms (docs/model.md
    // §5, "QoS"), and must be the one machine's to the byte.
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("two-bs.json")).unwrap()).unwrap();
    v["agvs"]["count"] = serde_json::json!(6);
    v["qos"] = serde_json::json!({"required_rate_mbps": 60, "survival_time_s": 2,
        "classes": [{"name": "fast", "agvs": 2, "required_rate_mbps": 150}]});
    let scenario = dir.path().join("qos.json");
    std::fs::write(&scenario, v.to_string()).unwrap();
    let (single, shards, merged) = (
        dir.path().join("single.json"),
        dir.path().join("shards"),
        dir.path().join("merged.json"),
    );
    simulate_with(&scenario, "proposed", &["--out", s(&single)]);
    for i in 0..3 {
        simulate_with(
            &scenario,
            "proposed",
            &["--shard", &format!("{i}/3"), "--out", s(&shards)],
        );
    }
    ok(&xtask(&["merge", s(&shards), "--out", s(&merged)], &[]));
    let text = std::fs::read_to_string(&single).unwrap();
    assert!(text.contains("\"rate_p5_mbps\""), "{text}");
    assert!(std::fs::read_to_string(&merged).unwrap() == text);
}

#[test]
fn cargo_xtask_merge_takes_the_shards_of_qosnav_simulate() {
    // The shards and the one-machine run are made by the library code that
    // `qosnav simulate` runs (its own tests run them through its binary,
    // which this package cannot name).
    let dir = tempfile::tempdir().unwrap();
    let (single, shards, merged) = (
        dir.path().join("single.json"),
        dir.path().join("shards"),
        dir.path().join("merged.json"),
    );
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.json");
    let simulate = |more: &[&str]| simulate_with(&scenario, "astar", more);
    simulate(&["--out", s(&single)]);
    for i in 0..3 {
        simulate(&["--shard", &format!("{i}/3"), "--out", s(&shards)]);
    }
    ok(&xtask(&["merge", s(&shards), "--out", s(&merged)], &[]));
    assert!(std::fs::read(&merged).unwrap() == std::fs::read(&single).unwrap());
    // Its --out may not be one of the shards' files.
    let own = shards.join("shard-0-of-3.json");
    let before = std::fs::read(&own).unwrap();
    let o = xtask(&["merge", s(&shards), "--out", s(&own)], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--out would overwrite"), "{err}");
    assert!(std::fs::read(&own).unwrap() == before);

    std::fs::remove_file(shards.join("shard-1-of-3.records")).unwrap();
    std::fs::remove_file(shards.join("shard-1-of-3.json")).unwrap();
    let never = dir.path().join("never.json");
    let o = xtask(&["merge", s(&shards), "--out", s(&never)], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("shards 1 of 3 are missing"), "{err}");
    assert!(!never.exists());
}
