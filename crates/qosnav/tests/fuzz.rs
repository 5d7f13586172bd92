//! Scenario fuzzing: structured mutations of the shipped scenarios, run
//! through the binary's own path, must end in success or in one line that
//! names a field (docs/model.md §7), never in a panic or a hang, and
//! `validate` and `simulate --trials 1 --duration-s 60` must agree.
//!
//! The cases come from a counter-based SplitMix64 generator
//! (`nav_core::seed::mix64`): case k is a pure function of (seed, k), so any
//! one case reproduces alone, in any order and on any number of threads,
//! without a new dependency. `QOSNAV_FUZZ_SEED` and `QOSNAV_FUZZ_CASES`
//! change the corpus; `QOSNAV_FUZZ_CASE=k` runs case k alone and prints its
//! whole text.

#![allow(clippy::unwrap_used, clippy::expect_used)] // Test code: a panic is a failed test.

mod common;
mod fuzz_contract;
mod fuzz_corpus;

use fuzz_contract::{Class, Outcome, Verdict, case_limit, check};
use fuzz_corpus::{Case, Kind, Source, all_kinds, head, keys_of, make_case, sources};
use qosnav::experiment::{self, RunArgs};
use qosnav::{Error, Method, Scenario, World};
use serde_json::{Value, json};
use std::collections::{BTreeMap, BTreeSet};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The corpus of CI: change it only on purpose, since the skip list and the
/// regression tests below were found with it.
const SEED: u64 = 0x5CE0_A210;
const CASES: usize = 2000;
/// Every this many cases also run through the real binary.
const BINARY_EVERY: usize = 20;
/// A case still running after this is a hang: the test prints it and stops
/// the process, since a hung thread cannot be unwound.
const HANG_LIMIT: Duration = Duration::from_secs(60);

/// Cases of the corpus above that break the contract for a reason that
/// belongs to another crate, by class (what and which crate); they are not
/// run, and the run still counts [`CASES`] without them. Empty a class when
/// its fix arrives. The classes this corpus found first (top-level fields
/// without a path, roots that are not objects, structs read from arrays,
/// 10^5 transport points or obstacles, long decorrelations) are fixed and
/// kept as the regression tests below.
const AWAITING_FIX: &[(&str, &[usize])] = &[];

// ---------------------------------------------------------------------------
// The binary's path, in-process and for real.

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a non-text panic".into())
}

/// `qosnav validate` and `qosnav simulate --method astar --trials 1
/// --duration-s 60` in-process: the same calls the binary makes. The world is
/// built once for both, as `World::new` is deterministic.
fn run_in_process(file: &Path) -> Outcome {
    let start = Instant::now();
    let built = catch_unwind(|| {
        Scenario::load(file)
            .map_err(Error::from)
            .and_then(|s| World::new(s).map_err(Error::from))
    });
    let validate_time = start.elapsed();
    let (validate, simulate) = match built {
        Err(p) => {
            let v = Verdict::Panicked(panic_text(p.as_ref()));
            (v.clone(), v)
        }
        Ok(Err(e)) => {
            let v = Verdict::Refused(e.to_string());
            (v.clone(), v)
        }
        Ok(Ok(world)) => {
            let simulate = catch_unwind(AssertUnwindSafe(|| {
                let args = RunArgs {
                    trials: Some(1),
                    seed: 0,
                    duration_s: Some(60.0),
                };
                let options = args.options(&world, 1, false)?;
                experiment::run(&world, &[Method::ASTAR], &options, |_, _| (), || ()).map(|_| ())
            }));
            let simulate = match simulate {
                Err(p) => Verdict::Panicked(panic_text(p.as_ref())),
                Ok(Err(e)) => Verdict::Refused(e.to_string()),
                Ok(Ok(())) => Verdict::Accepted,
            };
            (Verdict::Accepted, simulate)
        }
    };
    Outcome {
        validate,
        simulate,
        validate_time,
        elapsed: start.elapsed(),
    }
}

/// Runs the real binary with a deadline; the verdict is read from its exit
/// code and stderr, after checking the one-line contract.
fn run_binary(args: &[&str]) -> Result<Verdict, String> {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_qosnav"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start qosnav: {e}"))?;
    // Our outputs are a few lines, far below a pipe's buffer, so waiting
    // before reading cannot deadlock.
    let status = loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            break status;
        }
        if start.elapsed() > HANG_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "`qosnav {}` ran over {HANG_LIMIT:?}",
                args.join(" ")
            ));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = start.elapsed();
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let what = format!("`qosnav {}`", args.first().unwrap_or(&""));
    let limit = case_limit();
    if elapsed > limit {
        return Err(format!("{what} took {elapsed:?}, over {limit:?}"));
    }
    if stderr.contains("panicked") {
        return Err(format!("{what} panicked: {stderr}"));
    }
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("qosnav: error: "))
        .collect();
    match status.code() {
        Some(0) => {
            if !errors.is_empty() || stderr.lines().any(|l| !l.starts_with("qosnav: warning: ")) {
                return Err(format!("{what} succeeded with stderr {stderr:?}"));
            }
            Ok(Verdict::Accepted)
        }
        Some(2) => {
            if stderr.lines().count() != 1 || errors.len() != 1 || !stderr.ends_with('\n') {
                return Err(format!(
                    "{what} exit 2 needs exactly one error line, got {stderr:?}"
                ));
            }
            if !stdout.is_empty() {
                return Err(format!("{what} exit 2 with stdout {stdout:?}"));
            }
            Ok(Verdict::Refused(
                errors[0]["qosnav: error: ".len()..].to_string(),
            ))
        }
        code => Err(format!(
            "{what} exit code {code:?} (signal?), stderr {stderr:?}"
        )),
    }
}

fn binary_outcome(file: &Path) -> Result<(Verdict, Verdict), String> {
    let file = file.to_str().expect("temp paths are UTF-8");
    let validate = run_binary(&["validate", "--scenario", file])?;
    let simulate = run_binary(&[
        "simulate",
        "--scenario",
        file,
        "--method",
        "astar",
        "--trials",
        "1",
        "--duration-s",
        "60",
    ])?;
    Ok((validate, simulate))
}

/// A case for the failure report: where it comes from, what was done to it,
/// and its text (the head of a long one).
fn describe(seed: u64, case: &Case) -> String {
    let text = String::from_utf8_lossy(&case.bytes);
    let shown = if text.len() > 3000 {
        format!(
            "{}\n... ({} bytes in all; QOSNAV_FUZZ_CASE={} prints them)",
            head(&text, 3000),
            case.bytes.len(),
            case.index
        )
    } else {
        text.into_owned()
    };
    format!(
        "seed {seed:#x}, case {} (from {}): {}\n{shown}",
        case.index,
        case.source,
        case.notes.join("; ")
    )
}

// ---------------------------------------------------------------------------
// The run.

/// The fields of the schema: every key of the shipped scenarios with every
/// default spelt out, and those of the variants they do not use (a custom
/// path loss, a polygon).
fn schema_fields(sources: &[Source]) -> BTreeSet<String> {
    let mut known: BTreeSet<String> = ["a", "b_db", "c", "vertices_m"].map(String::from).into();
    for s in sources {
        let scenario: Scenario = serde_json::from_value(s.doc.clone()).unwrap();
        keys_of(
            &serde_json::from_str(&scenario.to_json_pretty()).unwrap(),
            &mut known,
        );
    }
    known
}

struct Report {
    class: Result<Class, String>,
    binary: bool,
    validate_time: Duration,
    elapsed: Duration,
}

/// Runs `bytes` as a scenario file through the library and, when `binary`,
/// through the binary too; returns the outcome and the class it ended in, or
/// how it broke the contract. `known` are the names a refusal may use.
fn run_text(
    file: &Path,
    bytes: &[u8],
    known: &BTreeSet<String>,
    binary: bool,
) -> (Outcome, Result<Class, String>) {
    std::fs::write(file, bytes).unwrap();
    let outcome = run_in_process(file);
    let mut class = check(&outcome, known);
    if binary && class.is_ok() {
        class = match binary_outcome(file) {
            Ok((v, s)) if v == outcome.validate && s == outcome.simulate => class,
            Ok((v, s)) => Err(format!(
                "the binary disagrees with the library: binary ({v:?}, {s:?}), library ({:?}, {:?})",
                outcome.validate, outcome.simulate
            )),
            Err(e) => Err(e),
        };
    }
    let _ = std::fs::remove_file(file);
    (outcome, class)
}

fn run_case(case: &Case, dir: &Path, schema: &BTreeSet<String>, binary: bool) -> Report {
    let mut known = schema.clone();
    keys_of(&case.doc, &mut known);
    let file = dir.join(format!("case-{}.json", case.index));
    let (outcome, class) = run_text(&file, &case.bytes, &known, binary);
    Report {
        class,
        binary,
        validate_time: outcome.validate_time,
        elapsed: outcome.elapsed,
    }
}

/// A number from the environment, decimal or 0x-hexadecimal.
fn env_u64(name: &str, default: u64) -> u64 {
    let Ok(v) = std::env::var(name) else {
        return default;
    };
    let v = v.trim();
    match v.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16).ok(),
        None => v.parse().ok(),
    }
    .unwrap_or_else(|| panic!("{name}={v} is not a number"))
}

/// Watches the cases in flight and ends the process on a hang, after saying
/// which case it was.
struct Watchdog {
    in_flight: Mutex<BTreeMap<usize, (Instant, String)>>,
    done: AtomicBool,
}

impl Watchdog {
    fn watch(&self) {
        while !self.done.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(200));
            let flights = self.in_flight.lock().unwrap();
            if let Some((_, (_, what))) =
                flights.iter().find(|(_, (t, _))| t.elapsed() > HANG_LIMIT)
            {
                eprintln!("HANG: a case ran over {HANG_LIMIT:?}: {what}");
                std::process::exit(1);
            }
        }
    }
}

/// Runs `indices` on every core, each case on its own; results in index
/// order.
fn run_corpus(
    seed: u64,
    indices: &[usize],
    sources: &[Source],
    binary: impl Fn(usize) -> bool + Sync,
) -> Vec<(Case, Report)> {
    let schema = schema_fields(sources);
    let dir = tempfile::tempdir().unwrap();
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(indices.len()));
    let watchdog = Watchdog {
        in_flight: Mutex::new(BTreeMap::new()),
        done: AtomicBool::new(false),
    };
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        s.spawn(|| watchdog.watch());
        let worker = || {
            while let Some(&index) = indices.get(next.fetch_add(1, Ordering::Relaxed)) {
                let case = make_case(seed, index, sources);
                let started = (Instant::now(), describe(seed, &case));
                watchdog.in_flight.lock().unwrap().insert(index, started);
                let report = run_case(&case, dir.path(), &schema, binary(index));
                watchdog.in_flight.lock().unwrap().remove(&index);
                results.lock().unwrap().push((case, report));
            }
        };
        let handles: Vec<_> = (0..workers).map(|_| s.spawn(worker)).collect();
        for h in handles {
            h.join().unwrap();
        }
        watchdog.done.store(true, Ordering::Relaxed);
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(case, _)| case.index);
    results
}

/// What a run came to: the failures, and the classes by mutation kind.
struct Tally {
    failures: Vec<String>,
    classes: BTreeMap<Class, usize>,
    by_kind: BTreeMap<(Kind, Class), usize>,
}

impl Tally {
    fn of(seed: u64, results: &[(Case, Report)]) -> Tally {
        let mut failures = Vec::new();
        let mut classes: BTreeMap<Class, usize> = BTreeMap::new();
        let mut by_kind: BTreeMap<(Kind, Class), usize> = BTreeMap::new();
        for (case, report) in results {
            match &report.class {
                Ok(class) => {
                    *classes.entry(*class).or_default() += 1;
                    for kind in &case.kinds {
                        *by_kind.entry((*kind, *class)).or_default() += 1;
                    }
                }
                // The whole text of the first few; the others reproduce alone.
                Err(e) if failures.len() < 5 => {
                    failures.push(format!("{e}\n  {}", describe(seed, case)))
                }
                Err(e) => failures.push(format!(
                    "{e}\n  seed {seed:#x}, case {} (from {}): {}",
                    case.index,
                    case.source,
                    case.notes.join("; ")
                )),
            }
        }
        Tally {
            failures,
            classes,
            by_kind,
        }
    }

    /// The run in a few lines, with what it cost.
    fn print(&self, seed: u64, results: &[(Case, Report)], wall: Duration, skipped: usize) {
        let binary = results.iter().filter(|(_, r)| r.binary).count();
        eprintln!(
            "fuzz: seed {seed:#x}, {} cases ({binary} also through the binary, {skipped} skipped as AWAITING_FIX) in {wall:.1?} at load {}: {:?}",
            results.len(),
            std::fs::read_to_string("/proc/loadavg")
                .unwrap_or_default()
                .trim(),
            self.classes,
        );
        let accepted: Vec<&Report> = results
            .iter()
            .map(|(_, r)| r)
            .filter(|r| !r.binary && matches!(r.class, Ok(Class::Accepted)))
            .collect();
        if !accepted.is_empty() {
            let mean = |f: fn(&Report) -> Duration| {
                accepted.iter().map(|r| f(r)).sum::<Duration>() / accepted.len() as u32
            };
            eprintln!(
                "fuzz: an accepted case takes {:.1?} on average, {:.1?} of it loading and World::new",
                mean(|r| r.elapsed),
                mean(|r| r.validate_time)
            );
        }
        if let Some((case, r)) = results.iter().max_by_key(|(_, r)| r.elapsed) {
            eprintln!(
                "fuzz: the slowest, case {} ({:.1?}): {}",
                case.index,
                r.elapsed,
                case.notes.join("; ")
            );
        }
        for ((kind, class), n) in &self.by_kind {
            eprintln!("fuzz:   {kind:?} -> {class:?}: {n}");
        }
    }
}

#[test]
fn mutated_scenarios_keep_the_one_line_contract() {
    let seed = env_u64("QOSNAV_FUZZ_SEED", SEED);
    let cases = env_u64("QOSNAV_FUZZ_CASES", CASES as u64) as usize;
    let only = std::env::var("QOSNAV_FUZZ_CASE")
        .is_ok()
        .then(|| env_u64("QOSNAV_FUZZ_CASE", 0) as usize);
    let sources = sources(&common::workspace_root().join("scenarios"));
    // The skip list names cases of the CI corpus only.
    let skipped: BTreeSet<usize> = if seed == SEED && only.is_none() {
        AWAITING_FIX
            .iter()
            .flat_map(|(_, cases)| cases.iter().copied())
            .collect()
    } else {
        BTreeSet::new()
    };
    let indices: Vec<usize> = match only {
        Some(k) => {
            let case = make_case(seed, k, &sources);
            eprintln!(
                "{}\n{}",
                case.notes.join("; "),
                String::from_utf8_lossy(&case.bytes)
            );
            vec![k]
        }
        // `cases` run, whatever the skip list holds.
        None => (0..).filter(|k| !skipped.contains(k)).take(cases).collect(),
    };

    let start = Instant::now();
    let results = run_corpus(seed, &indices, &sources, |k| {
        only.is_some() || k % BINARY_EVERY == 0
    });
    let wall = start.elapsed();

    let tally = Tally::of(seed, &results);
    tally.print(seed, &results, wall, skipped.len());
    let Tally {
        failures,
        classes,
        by_kind,
    } = tally;
    assert!(
        failures.is_empty(),
        "{} of {} cases broke the contract:\n\n{}",
        failures.len(),
        results.len(),
        failures.join("\n\n")
    );
    if only.is_none() && cases >= CASES {
        // A harness that refused everything, or nothing, would test little.
        let of = |c: Class| classes.get(&c).copied().unwrap_or(0);
        assert!(
            of(Class::Accepted) >= cases / 20,
            "too few accepted: {classes:?}"
        );
        assert!(
            of(Class::Refused) >= cases / 3,
            "too few refused: {classes:?}"
        );
        assert!(
            of(Class::FlagRefused) >= 1,
            "none refused for the flag: {classes:?}"
        );
        // A kind that never applied would be a mutation never tested.
        for kind in all_kinds() {
            let n: usize = by_kind
                .iter()
                .filter(|((k, _), _)| *k == kind)
                .map(|(_, n)| n)
                .sum();
            assert!(n >= 20, "{kind:?} in only {n} cases");
        }
    }
}

// ---------------------------------------------------------------------------
// Regression cases: what the corpus found, kept whatever the generator
// becomes.

fn paper_text() -> String {
    std::fs::read_to_string(common::paper()).unwrap()
}

/// `text` with `from` replaced once by `to`; `from` must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} is not in the text");
    text.replacen(from, to, 1)
}

/// Runs one text through the library and the binary and checks the contract.
fn regression(bytes: &[u8]) -> (Outcome, Class) {
    let sources = sources(&common::workspace_root().join("scenarios"));
    let mut known = schema_fields(&sources);
    if let Ok(doc) = serde_json::from_slice(bytes) {
        keys_of(&doc, &mut known);
    }
    let dir = tempfile::tempdir().unwrap();
    let (outcome, class) = run_text(&dir.path().join("case.json"), bytes, &known, true);
    (outcome, class.unwrap_or_else(|e| panic!("{e}")))
}

/// The message of a refusal by validate.
fn refusal(outcome: &Outcome) -> &str {
    match &outcome.validate {
        Verdict::Refused(m) => m,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Runs one text as [`regression`] does; it must be refused by both commands
/// alike. The message.
fn refused(bytes: &[u8]) -> String {
    let (outcome, class) = regression(bytes);
    assert_eq!(class, Class::Refused, "{outcome:?}");
    refusal(&outcome).to_string()
}

#[test]
fn a_sampling_time_that_does_not_divide_sixty_seconds_is_refused_for_the_flag() {
    // 3600 s is 4000 sampling times of 0.9 s, 60 s is not a whole number.
    let text = edit(
        &paper_text(),
        "\"sampling_time_s\": 1.0",
        "\"sampling_time_s\": 0.9",
    );
    let (outcome, class) = regression(text.as_bytes());
    assert_eq!(class, Class::FlagRefused);
    assert_eq!(outcome.validate, Verdict::Accepted);
    let Verdict::Refused(m) = &outcome.simulate else {
        panic!("simulate must refuse: {:?}", outcome.simulate)
    };
    assert!(m.starts_with("--duration-s: "), "{m}");
}

#[test]
fn non_finite_numbers_as_text_are_malformed_json() {
    for token in ["NaN", "Infinity", "-Infinity", "1e400"] {
        let to = format!("\"width_m\": {token}");
        let m = refused(edit(&paper_text(), "\"width_m\": 50.0", &to).as_bytes());
        assert!(
            m.starts_with("malformed JSON at line 4, column "),
            "{token}: {m}"
        );
    }
}

#[test]
fn a_file_cut_inside_a_utf8_sequence_cannot_be_read() {
    let text = edit(&paper_text(), "\"name\": \"paper", "\"name\": \"Süd paper");
    let cut = text.find('ü').unwrap() + 1;
    assert!(!text.is_char_boundary(cut));
    let m = refused(&text.as_bytes()[..cut]);
    assert!(m.starts_with("cannot read ") && m.contains("UTF-8"), "{m}");
}

#[test]
fn a_nested_duplicate_key_names_its_field() {
    let to = "\"alpha\": 0.2, \"alpha\": 0.3,";
    let m = refused(edit(&paper_text(), "\"alpha\": 0.2,", to).as_bytes());
    assert!(m.starts_with("dwa.alpha: duplicate field"), "{m}");
}

#[test]
fn an_agv_count_of_u64_max_is_refused() {
    let to = format!("\"count\": {}", u64::MAX);
    refused(edit(&paper_text(), "\"count\": 3", &to).as_bytes());
}

/// `text` with `field` replaced by `n` elements from `element`.
fn with_many(text: &str, field: &str, n: usize, element: impl Fn(usize) -> Value) -> Vec<u8> {
    let mut doc: Value = serde_json::from_str(text).unwrap();
    doc[field] = (0..n).map(element).collect::<Vec<_>>().into();
    doc.to_string().into_bytes()
}

/// A circle of 1 cm on a 0.5 m lattice, 50 per row.
fn tiny_circle(k: usize) -> Value {
    let (x, y) = (0.25 + (k % 50) as f64 * 0.5, 0.25 + (k / 50) as f64 * 0.5);
    json!({"kind": "circle", "centre_x_m": x, "centre_y_m": y, "radius_m": 0.01})
}

#[test]
fn a_hundred_thousand_obstacles_are_refused_within_the_limit() {
    let m = refused(&with_many(&paper_text(), "obstacles", 100_000, tiny_circle));
    assert!(m.starts_with("obstacles: "), "{m}");
}

#[test]
fn the_most_obstacles_allowed_are_handled_within_the_limit_on_the_largest_hall() {
    // The time is what `regression` checks here; whether the transport
    // points stay free does not matter.
    let text = std::fs::read_to_string(common::workspace_root().join("scenarios/warehouse.json"));
    let n = scenario::limits::MAX_OBSTACLES as usize;
    regression(&with_many(&text.unwrap(), "obstacles", n, tiny_circle));
}

/// The paper's `area`, as the file spells it.
const AREA: &str =
    "\"area\": {\n    \"width_m\": 50.0,\n    \"height_m\": 50.0,\n    \"grid_step_m\": 0.5\n  }";

#[test]
fn a_section_given_as_an_array_is_refused() {
    for area in ["\"area\": []", "\"area\": [60, 60, 0.5]"] {
        let m = refused(edit(&paper_text(), AREA, area).as_bytes());
        assert!(m.starts_with("area: "), "{area}: {m}");
    }
}

#[test]
fn a_hundred_thousand_transport_points_are_refused_within_the_limit() {
    let (side, step) = (317, 0.13);
    let point = |k: usize| json!({"x_m": 3.5 + step * (k % side) as f64, "y_m": 3.5 + step * (k / side) as f64});
    let m = refused(&with_many(
        &paper_text(),
        "transport_points",
        100_000,
        point,
    ));
    assert!(m.starts_with("transport_points: "), "{m}");
}

#[test]
fn a_long_decorrelation_is_refused_within_the_limit() {
    let to = "\"decorrelation_m\": 200.0";
    let m = refused(edit(&paper_text(), "\"decorrelation_m\": 20.0", to).as_bytes());
    assert!(m.starts_with("radio.shadowing.decorrelation_m: "), "{m}");
}

#[test]
fn a_missing_top_level_field_is_named_by_its_path() {
    let mut doc: Value = serde_json::from_str(&paper_text()).unwrap();
    // (`obstacles` may be left out: none by default.)
    doc.as_object_mut().unwrap().remove("transport_points");
    let m = refused(doc.to_string().as_bytes());
    assert!(m.starts_with("transport_points: "), "{m}");
}

#[test]
fn a_duplicate_top_level_key_is_named_by_its_path() {
    let m = refused(edit(&paper_text(), AREA, &format!("{AREA},\n  {AREA}")).as_bytes());
    assert!(m.starts_with("area: "), "{m}");
}

#[test]
fn a_root_that_is_not_an_object_is_refused_as_malformed() {
    for text in ["true", "\"x\"", "[]", "null", "3"] {
        let m = refused(text.as_bytes());
        assert!(
            m.starts_with("malformed JSON at line 1, column "),
            "{text}: {m}"
        );
    }
}
