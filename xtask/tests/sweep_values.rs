#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! A sweep's `--set` values as JSON (docs/model.md §6, "Sweeps"): a list is
//! split outside strings, arrays and objects, the CSV quotes what needs it
//! (RFC 4180), a flag wrong at every point is blamed on the flag, and an
//! output folder may be spelt with a trailing slash (§7, Outputs).

use std::path::Path;
use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .unwrap()
}

fn paper() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.join("scenarios/paper.json").display().to_string()
}

/// Exit code 2 and one line on stderr, which is returned.
fn refused(o: &Output) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// The records of an RFC 4180 text: fields split at commas outside quotes,
/// `""` inside quotes one quote.
fn records(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let (mut row, mut field, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => row.push(std::mem::take(&mut field)),
            ('\n', false) => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (c, _) => field.push(c),
        }
    }
    rows
}

fn sweep_csv(set: &str, out: &str) -> Vec<Vec<String>> {
    let paper = paper();
    let o = xtask(&[
        "sweep",
        "--scenario",
        &paper,
        "--set",
        set,
        "--trials",
        "1",
        "--duration-s",
        "10",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(Path::new(out).join("sweep.csv")).unwrap();
    let rows = records(&text);
    for r in &rows {
        assert_eq!(r.len(), rows[0].len(), "{r:?} in {text}");
    }
    rows
}

#[test]
fn a_json_string_with_a_comma_is_one_value_and_one_quoted_field() {
    let dir = tempfile::tempdir().unwrap();
    // A trailing slash names the output folder, as it does for any folder.
    let out = format!("{}/results/", dir.path().display());
    let rows = sweep_csv(r#"name="a,b","c""#, &out);
    assert_eq!(rows[0][0], "name");
    // Two points of two methods each, the values as written.
    let names: Vec<&str> = rows[1..].iter().map(|r| r[0].as_str()).collect();
    assert_eq!(names, [r#""a,b""#, r#""a,b""#, r#""c""#, r#""c""#]);
    assert!(dir.path().join("results/sweep.csv").is_file());
}

#[test]
fn a_json_object_with_commas_is_one_value_too() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("objects").display().to_string();
    let set = r#"base_station={"x_m": 20, "y_m": 25},{"x_m": 30, "y_m": 25}"#;
    let rows = sweep_csv(set, &out);
    assert_eq!(rows[1][0], r#"{"x_m": 20, "y_m": 25}"#);
    assert_eq!(rows[3][0], r#"{"x_m": 30, "y_m": 25}"#);
    // An unclosed string is the flag's error.
    let paper = paper();
    let e = refused(&xtask(&[
        "sweep",
        "--scenario",
        &paper,
        "--set",
        r#"name="a,b"#,
        "--out",
        &out,
    ]));
    assert!(
        e.contains("--set name: `\"a,b` has an unclosed string, array or object"),
        "{e}"
    );
    // A null where a name belongs names the field after the flag, as in a file.
    let set = ["--set", "radio.interference=null", "--out", &out];
    let e = refused(&xtask(
        &[&["sweep", "--scenario", &paper][..], &set].concat(),
    ));
    assert!(
        e.contains("--set radio.interference=null: radio.interference: expected one of `none`, `co-channel`, got null"),
        "{e}"
    );
}

#[test]
fn a_flag_wrong_at_every_point_is_blamed_on_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never").display().to_string();
    let paper = paper();
    // The one line names `flag` and nothing of `not_blamed`.
    let blames = |args: &[&str], flag: &str, not_blamed: &str| {
        let e = refused(&xtask(&[args, &["--out", &out]].concat()));
        assert!(e.contains(&format!("error: {flag}: ")), "{e}");
        assert!(!e.contains(not_blamed), "{e}");
    };
    let sweep = ["sweep", "--scenario", &paper];
    let points = [&sweep[..], &["--set", "agvs.count=2,3", "--trials", "0"]].concat();
    blames(&points, "--trials", "--set");
    let slacks = [&sweep[..], &["--duration-s", "0"]].concat();
    blames(&slacks, "--duration-s", "--slacks");
    // The layout study over several layouts, the same way.
    blames(&["fleet", "--trials", "0"], "--trials", "warehouse");
    assert!(!Path::new(&out).exists());
}
