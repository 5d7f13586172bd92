#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! `qosnav simulate --shard` run as the job files run shards (`--shard auto`
//! under Kubernetes' and Slurm's variables), merged by `qosnav merge`, gives
//! the one-machine JSON byte for byte (docs/model.md §6, "Shards").

mod common;

use common::*;
use qosnav::shard::{Manifest, RecordReader, RecordWriter};
use qosnav::simulate::Report;
use qosnav::{Method, Scenario, World};
use qosnav_fixtures::process::{entries, run_as_job};
use std::path::Path;
use std::process::Output;

fn qosnav_env(args: &[&str], env: &[(&str, String)]) -> Output {
    run_as_job(env!("CARGO_BIN_EXE_qosnav"), &workspace_root(), args, env)
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Five trials over three shards: shard 0 owns 0 and 3, shard 1 owns 1 and
/// 4, shard 2 owns 2, so every shard holds half of some pair of trials.
const RUN: [&str; 12] = [
    "simulate",
    "--scenario",
    "scenarios/paper.json",
    "--method",
    "proposed",
    "--trials",
    "5",
    "--duration-s",
    "120",
    "--seed",
    "4",
    "--coordination",
];

fn run(more: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = RUN.iter().map(|a| a.to_string()).collect();
    v.push("reservations".into());
    v.extend(more.iter().map(|a| a.to_string()));
    v
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn three_kubernetes_shards_merged_equal_the_one_machine_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let (single, shards, merged) = (
        dir.path().join("single.json"),
        dir.path().join("shards"),
        dir.path().join("merged.json"),
    );
    ok(&qosnav_env(&strs(&run(&["--out", s(&single)])), &[]));
    // An Indexed Job of 3 completions, as `deploy/k8s` runs its shards.
    for index in 0..3 {
        let env = [("JOB_COMPLETION_INDEX", index.to_string())];
        let args = run(&["--shard", "auto", "--shard-count", "3", "--out", s(&shards)]);
        let o = qosnav_env(&strs(&args), &env);
        ok(&o);
        assert!(o.stdout.is_empty(), "a shard prints no summary");
    }
    assert_eq!(
        entries(&shards),
        [
            "shard-0-of-3.json",
            "shard-0-of-3.records",
            "shard-1-of-3.json",
            "shard-1-of-3.records",
            "shard-2-of-3.json",
            "shard-2-of-3.records"
        ]
    );
    // The same shard under Slurm's variables (--array=10-12) is the same
    // shard, complete already: skipped.
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "11".to_string()),
        ("SLURM_ARRAY_TASK_MIN", "10".into()),
        ("SLURM_ARRAY_TASK_COUNT", "3".into()),
    ];
    let records = shards.join("shard-1-of-3.records");
    let before = std::fs::metadata(&records).unwrap().modified().unwrap();
    let again = qosnav_env(
        &strs(&run(&["--shard", "auto", "--out", s(&shards)])),
        &slurm,
    );
    ok(&again);
    let said = String::from_utf8_lossy(&again.stderr);
    assert!(said.contains("shard 1/3: already complete"), "{said}");
    assert_eq!(
        std::fs::metadata(&records).unwrap().modified().unwrap(),
        before
    );

    ok(&qosnav_env(
        &["merge", s(&shards), "--out", s(&merged)],
        &[],
    ));
    let want = std::fs::read(&single).unwrap();
    assert!(
        std::fs::read(&merged).unwrap() == want,
        "merged != one machine"
    );
    let json: serde_json::Value = serde_json::from_slice(&want).unwrap();
    let trials: Vec<u64> = json["per_trial"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["trial"].as_u64().unwrap())
        .collect();
    assert_eq!(trials, [0, 1, 2, 3, 4]);
    assert_eq!(json["summary"]["coordination"], "reservations");

    // The order is what makes the bytes: the same records added shard by
    // shard (trials 0, 3, 1, 4, 2) give another file.
    let world = World::new(Scenario::load(&paper()).unwrap()).unwrap();
    let method = Method::PROPOSED.with_coordination(qosnav::Coordination::Reservations);
    let options = qosnav::experiment::RunArgs {
        trials: Some(5),
        seed: 4,
        duration_s: Some(120.0),
    }
    .options(&world, 1, false)
    .unwrap();
    let mut by_shard = Report::new();
    for i in 0..3 {
        let file = std::fs::File::open(shards.join(format!("shard-{i}-of-3.records"))).unwrap();
        let mut r = RecordReader::new(std::io::BufReader::new(file), vec!["proposed"]).unwrap();
        while let Some(record) = r.next_record().unwrap() {
            by_shard.add(&record.digests[0]);
        }
    }
    let mut wrong = Vec::new();
    let summary = by_shard.summary(method, &options);
    by_shard
        .write_json(&mut wrong, &world.scenario().name, 4, &summary)
        .unwrap();
    assert!(wrong != want, "a merge in shard order would differ");
    let wrong: serde_json::Value = serde_json::from_slice(&wrong).unwrap();
    assert_eq!(wrong["per_trial"][1]["trial"], 3);

    // The folders may come in any order and split any way.
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    for ext in ["json", "records"] {
        let name = format!("shard-0-of-3.{ext}");
        std::fs::rename(shards.join(&name), other.join(&name)).unwrap();
    }
    std::fs::remove_file(&merged).unwrap();
    ok(&qosnav_env(
        &["merge", s(&shards), s(&other), "--out", s(&merged)],
        &[],
    ));
    assert!(std::fs::read(&merged).unwrap() == want);

    // Without shard 0 the merge names it and writes nothing.
    let never = dir.path().join("never.json");
    let o = qosnav_env(&["merge", s(&shards), "--out", s(&never)], &[]);
    assert_refused(&o, "shards 0 of 3 are missing");
    assert!(!never.exists());

    // The shards of another task are `cargo xtask merge`'s. The records
    // are written again with the manifests they now go with, as that task
    // would have written them.
    let manifest = other.join("shard-0-of-3.json");
    let mut m: Manifest =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    m.task = "reproduce".into();
    for i in 0..3 {
        m.shard_index = i;
        let folder = if i == 0 { &other } else { &shards };
        let path = folder.join(format!("shard-{i}-of-3.json"));
        std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
        rewrite_records(&folder.join(format!("shard-{i}-of-3.records")), &m);
    }
    let o = qosnav_env(&["merge", s(&shards), s(&other), "--out", s(&never)], &[]);
    assert_refused(&o, "cargo xtask merge");
    assert!(!never.exists());
}

/// Writes the records at `path` again, for the manifest `m`.
fn rewrite_records(path: &Path, m: &Manifest) {
    let file = std::fs::File::open(path).unwrap();
    let mut r = RecordReader::new(std::io::BufReader::new(file), vec!["proposed"]).unwrap();
    let mut w = RecordWriter::new(Vec::new(), m.fingerprint().unwrap()).unwrap();
    while let Some(record) = r.next_record().unwrap() {
        let (p, t) = (record.point, record.trial);
        w.write(p, t, &record.digests, &record.failures).unwrap();
    }
    std::fs::write(path, w.finish().unwrap()).unwrap();
}

#[test]
fn bad_shard_flags_are_one_line_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let k8s = vec![("JOB_COMPLETION_INDEX", "1".to_string())];
    let slurm_step = vec![
        ("SLURM_ARRAY_TASK_ID", "2".to_string()),
        ("SLURM_ARRAY_TASK_COUNT", "4".into()),
        ("SLURM_ARRAY_TASK_STEP", "2".into()),
    ];
    let trace = dir.path().join("t.csv");
    let mcap = dir.path().join("t.mcap");
    for (more, env, needle) in [
        (
            vec!["--shard", "3/3"],
            vec![],
            "--shard: shard 3 does not exist",
        ),
        (vec!["--shard", "1/0"], vec![], "--shard: the shard count 0"),
        (
            vec!["--shard", "x"],
            vec![],
            "--shard: `x` is not I/N or auto",
        ),
        (vec!["--shard", "-1/3"], vec![], "--shard: "),
        (vec!["--shard", "auto"], vec![], "--shard: auto: neither"),
        (vec!["--shard", "auto"], k8s.clone(), "--shard-count: "),
        (
            vec!["--shard", "auto"],
            slurm_step,
            "--shard: auto: a Slurm array with step 2",
        ),
        (
            vec!["--shard-count", "3"],
            vec![],
            "--shard-count: only with --shard auto",
        ),
        (
            vec!["--shard", "0/3", "--shard-count", "3"],
            vec![],
            "--shard-count: ",
        ),
        (
            vec!["--shard", "0/3", "--trace", s(&trace)],
            vec![],
            "--trace: not with --shard",
        ),
        (
            vec!["--shard", "auto", "--shard-count", "3", "--mcap", s(&mcap)],
            k8s,
            "--mcap: not with --shard",
        ),
    ] {
        let args = run(&[&more[..], &["--out", s(&out)]].concat());
        let o = qosnav_env(&strs(&args), &env);
        assert_refused(&o, needle);
        assert!(
            entries(dir.path()).is_empty(),
            "{more:?} wrote {:?}",
            entries(dir.path())
        );
    }
    // Without --out a shard has nowhere to go.
    let o = qosnav_env(&strs(&run(&["--shard", "0/3"])), &[]);
    assert_refused(&o, "--shard: give --out");
    // A folder that cannot be made fails before any trial, leaving nothing.
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let o = qosnav_env(&strs(&run(&["--shard", "0/3", "--out", s(&file)])), &[]);
    assert_refused(&o, "not a directory");
    assert_eq!(entries(dir.path()), ["file"]);
}

/// Shard `i` of two of a short run into `sh`; what it says on stderr.
fn shard_of_two(sh: &Path, i: u64) -> String {
    let shard = format!("{i}/2");
    let o = qosnav_env(
        &[
            "simulate",
            "--scenario",
            "scenarios/paper.json",
            "--method",
            "astar",
            "--trials",
            "3",
            "--duration-s",
            "30",
            "--shard",
            &shard,
            "--out",
            s(sh),
        ],
        &[],
    );
    ok(&o);
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Two shards of a short run in `dir/sh`, and the merge of them as it
/// should be.
fn two_shards(dir: &Path) -> (std::path::PathBuf, Vec<u8>) {
    let sh = dir.join("sh");
    for i in 0..2 {
        shard_of_two(&sh, i);
    }
    let good = dir.join("good.json");
    ok(&qosnav_env(&["merge", s(&sh), "--out", s(&good)], &[]));
    (sh, std::fs::read(&good).unwrap())
}

/// The names and bytes of every file in `dir`.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    entries(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            (n, bytes)
        })
        .collect()
}

#[test]
fn a_merge_onto_its_own_shards_is_refused_and_leaves_them_whole() {
    let dir = tempfile::tempdir().unwrap();
    let (sh, _) = two_shards(dir.path());
    let before = contents(&sh);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(sh.join("shard-0-of-2.json"), dir.path().join("link.json"))
            .unwrap();
        std::fs::hard_link(sh.join("shard-1-of-2.json"), dir.path().join("hard.json")).unwrap();
    }
    let mut outs = vec![
        sh.join("shard-0-of-2.json"),
        sh.join("shard-1-of-2.records"),
        sh.join("../sh/shard-1-of-2.json"),
    ];
    if cfg!(unix) {
        outs.extend([dir.path().join("link.json"), dir.path().join("hard.json")]);
    }
    for out in &outs {
        let o = qosnav_env(&["merge", s(&sh), "--out", s(out)], &[]);
        let line = assert_refused(&o, "--out would overwrite");
        assert!(line.contains("which the command reads"), "{line}");
        assert_eq!(contents(&sh), before, "--out {}", out.display());
    }
    assert_eq!(entries(&sh).len(), 4, "nothing staged is left");
    // The other path in: a run whose --out or --trace is its own scenario.
    let scenario = dir.path().join("p.json");
    std::fs::copy(paper(), &scenario).unwrap();
    for flag in ["--out", "--trace"] {
        let o = qosnav_env(
            &[
                "simulate",
                "--scenario",
                s(&scenario),
                "--method",
                "astar",
                "--trials",
                "1",
                flag,
                s(&dir.path().join("./p.json")),
            ],
            &[],
        );
        assert_refused(&o, &format!("{flag} would overwrite"));
        assert!(std::fs::read(&scenario).unwrap() == std::fs::read(paper()).unwrap());
    }
}

#[test]
fn a_merge_refuses_edited_corrupt_and_cut_shards_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (sh, good) = two_shards(dir.path());
    let pristine = contents(&sh);
    let restore = || {
        for (name, bytes) in &pristine {
            std::fs::write(sh.join(name), bytes).unwrap();
        }
    };
    let out = dir.path().join("merged.json");
    let refused = |file: &str, needle: &str| {
        let o = qosnav_env(&["merge", s(&sh), "--out", s(&out)], &[]);
        let line = assert_refused(&o, needle);
        assert!(line.contains(file), "{file} in {line}");
        assert!(!out.exists(), "{needle}: wrote {}", out.display());
    };
    let edit = |i: u64, change: &dyn Fn(&mut Manifest)| {
        let path = sh.join(format!("shard-{i}-of-2.json"));
        let mut m: Manifest =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        change(&mut m);
        std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    };
    // The scenario's text edited in every manifest, its hash left stale:
    // the merge would build another world.
    for i in 0..2 {
        edit(i, &|m| {
            m.scenario_text = m.scenario_text.replacen("paper", "edited", 1)
        });
    }
    refused(
        "shard-0-of-2.json",
        "scenario_text does not hash to scenario_fnv1a64",
    );
    restore();
    // A field edited in both manifests, so that they agree: the records were
    // written with the manifests as they were.
    for i in 0..2 {
        edit(i, &|m| m.seed = 5);
    }
    refused("shard-0-of-2.records", "written with another manifest");
    restore();
    // Shards of the format before checksums are refused, and running the
    // shard again replaces them rather than skipping them as complete.
    edit(1, &|m| m.format = 1);
    refused("shard-1-of-2.json", "manifest format 1 is another qosnav's");
    let said = shard_of_two(&sh, 1);
    assert!(!said.contains("already complete"), "{said}");
    assert_eq!(contents(&sh), pristine);
    // A flipped bit anywhere in a records file: the magic, a part's length,
    // a digest's numbers, the end mark's count.
    let records = sh.join("shard-1-of-2.records");
    let bytes = std::fs::read(&records).unwrap();
    let n = bytes.len();
    for (at, needle) in [
        (3, "not a qosnav records file"),
        (10, "corrupt"),
        (45, "corrupt"),
        (n / 2, "corrupt"),
        (n - 30, "corrupt"),
        (n - 2, "corrupt"),
    ] {
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x04;
        std::fs::write(&records, &flipped).unwrap();
        refused("shard-1-of-2.records", needle);
    }
    // Cut short, at the end mark or inside a record.
    for len in [n - 1, n - 33, n / 2] {
        std::fs::write(&records, &bytes[..len]).unwrap();
        refused("shard-1-of-2.records", "cut short");
    }
    restore();
    ok(&qosnav_env(&["merge", s(&sh), "--out", s(&out)], &[]));
    assert!(std::fs::read(&out).unwrap() == good);
}
