#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;

#[test]
fn writes_the_spec_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.csv");
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        "3",
        "--trial",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.stdout.is_empty());
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().next(), Some("x_m,y_m,snr_db,se_bps_hz,free"));
    let rows = csv_rows(&text);
    assert_eq!(rows.len(), 10_000);
    // j outer, i inner: x runs fastest.
    assert_eq!(&rows[0][..2], &[0.25, 0.25]);
    assert_eq!(&rows[1][..2], &[0.75, 0.25]);
    assert_eq!(&rows[100][..2], &[0.25, 0.75]);
    assert_eq!(&rows[9999][..2], &[49.75, 49.75]);
    for r in &rows {
        // SE is Shannon's formula of the SNR column.
        let se = (1.0 + 10f64.powf(r[2] / 10.0)).log2();
        assert!((se - r[3]).abs() < 1e-9 * se.max(1.0), "{r:?}");
        assert!(r[4] == 0.0 || r[4] == 1.0);
    }
    let free = rows.iter().filter(|r| r[4] == 1.0).count();
    let validate = String::from_utf8_lossy(
        &qosnav(&["validate", "--scenario", "scenarios/paper.json"]).stdout,
    )
    .to_string();
    assert!(
        validate.contains(&format!("free cells: {free} of 10000")),
        "{validate}"
    );
}

#[test]
fn same_seed_and_trial_same_field_other_trial_other_field() {
    let a = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        "3",
        "--trial",
        "2",
    ]);
    let b = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        "3",
        "--trial",
        "2",
    ]);
    let c = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        "3",
        "--trial",
        "3",
    ]);
    let d = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--seed",
        "4",
        "--trial",
        "2",
    ]);
    assert_eq!(a.status.code(), Some(0));
    assert_eq!(a.stdout, b.stdout);
    assert_ne!(a.stdout, c.stdout);
    assert_ne!(a.stdout, d.stdout);
}

#[test]
fn without_shadowing_matches_the_hand_computed_link_budget() {
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--no-shadowing",
    ]);
    let rows = csv_rows(&String::from_utf8_lossy(&o.stdout));
    // docs/model.md §1: 13.0103 dBm - PL(d) + 94 dB, PL = 32.4 + 23 log10 d + 20 log10 6.
    for r in rows.iter().step_by(97) {
        let d = ((r[0] - 25.0).powi(2) + (r[1] - 25.0).powi(2) + 14.0f64.powi(2)).sqrt();
        let snr = 10.0 * 20f64.log10() - (32.4 + 23.0 * d.log10() + 20.0 * 6f64.log10()) + 94.0;
        assert!((snr - r[2]).abs() < 1e-9, "{r:?}");
    }
    let peak = rows.iter().map(|r| r[3]).fold(f64::MIN, f64::max);
    assert!((peak - 10.8579).abs() < 1e-3, "{peak}");
}

#[test]
fn bad_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.csv");
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/nope.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refused(&o, "nope.json: no such file");
    assert!(!out.exists(), "no output file on error");
    assert_refused(
        &qosnav(&[
            "radio-map",
            "--scenario",
            "scenarios/paper.json",
            "--seed=-1",
        ]),
        "invalid value '-1' for '--seed <SEED>'",
    );
    assert_refused(
        &qosnav(&[
            "radio-map",
            "--scenario",
            "scenarios/paper.json",
            "--trial",
            "x",
        ]),
        "--trial",
    );
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/paper.json",
        "--out",
        dir.path().join("no/dir/m.csv").to_str().unwrap(),
    ]);
    assert_refused(&o, "cannot write");
}

#[test]
fn several_base_stations_add_the_serving_column() {
    let o = qosnav(&[
        "radio-map",
        "--scenario",
        "scenarios/two-bs.json",
        "--no-shadowing",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(
        text.lines().next(),
        Some("x_m,y_m,snr_db,se_bps_hz,free,serving_bs")
    );
    // Stations at (12.5, 25) and (37.5, 25) m on one channel: the nearer
    // serves, the farther interferes (docs/model.md §1):
    // SINR = S / (1 + I) in linear units over the noise.
    let snr = |x: f64, y: f64, bx: f64| {
        let d = ((x - bx).powi(2) + (y - 25.0).powi(2) + 14.0f64.powi(2)).sqrt();
        10.0 * 20f64.log10() - (32.4 + 23.0 * d.log10() + 20.0 * 6f64.log10()) + 94.0
    };
    let rows = csv_rows(&text);
    assert_eq!(rows.len(), 10_000);
    for r in rows.iter().step_by(89) {
        let (w, e) = (snr(r[0], r[1], 12.5), snr(r[0], r[1], 37.5));
        let (s, i, serving) = if w >= e { (w, e, 0.0) } else { (e, w, 1.0) };
        let sinr = s - 10.0 * (1.0 + 10f64.powf(i / 10.0)).log10();
        assert!((sinr - r[2]).abs() < 1e-9, "{r:?} {sinr}");
        assert_eq!(r[5], serving, "{r:?}");
        assert_eq!(serving, f64::from(u8::from(r[0] > 25.0)));
    }
}
