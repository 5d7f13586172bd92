//! A radio map Sionna RT computed (`scenarios/maps/sionna/`, made by its
//! `make_street_canyon.py`): two transmitters in one [num_tx, cells_y,
//! cells_x] array, cells no ray reached included, imported for two
//! co-channel stations (docs/model.md §1, "Imported maps"). The reference is
//! built here from Sionna's own files: its `path_gain` and its
//! `cell_centers`, not the import's formula for them.

#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::*;

/// The floor of `radio.import.floor_db` by default.
const FLOOR_DB: f64 = -250.0;

fn npy_f32(name: &str) -> (Vec<u64>, Vec<f32>) {
    let path = workspace_root().join("scenarios/maps/sionna").join(name);
    let bytes = std::fs::read(path).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec::<f32>().unwrap())
}

/// Sionna's path gain per transmitter, and its cell centres along x and y
/// (read off `cell_centers`, [cells_y, cells_x, 3]).
struct Sionna {
    nx: usize,
    ny: usize,
    gain: Vec<Vec<f64>>,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

fn sionna() -> Sionna {
    let (shape, gain) = npy_f32("street-canyon-2tx.npy");
    let (t, ny, nx) = (shape[0] as usize, shape[1] as usize, shape[2] as usize);
    let (cshape, centres) = npy_f32("street-canyon-cell-centers.npy");
    assert_eq!(cshape, vec![ny as u64, nx as u64, 3]);
    let at = |j: usize, i: usize, c: usize| f64::from(centres[(j * nx + i) * 3 + c]);
    Sionna {
        nx,
        ny,
        gain: (0..t)
            .map(|k| {
                gain[k * nx * ny..(k + 1) * nx * ny]
                    .iter()
                    .map(|&g| f64::from(g))
                    .collect()
            })
            .collect(),
        xs: (0..nx).map(|i| at(0, i, 0)).collect(),
        ys: (0..ny).map(|j| at(j, 0, 1)).collect(),
    }
}

/// The bracketing centres' indices and the weight of the upper one, clamped
/// beyond the outermost centres.
fn bracket(centres: &[f64], v: f64) -> (usize, usize, f64) {
    let last = centres.len() - 1;
    if v <= centres[0] {
        return (0, 1, 0.0);
    }
    if v >= centres[last] {
        return (last - 1, last, 1.0);
    }
    let i = centres.iter().rposition(|&c| c <= v).unwrap().min(last - 1);
    (i, i + 1, (v - centres[i]) / (centres[i + 1] - centres[i]))
}

impl Sionna {
    /// Station `k`'s SNR, dB, at (x, y): its path gain floored, then
    /// bilinear in dB between Sionna's centres.
    fn snr_db(&self, k: usize, x: f64, y: f64) -> f64 {
        let budget = 10.0 * 20f64.log10() + 94.0;
        let snr = |i: usize, j: usize| {
            let g = self.gain[k][j * self.nx + i];
            let db = if g > 0.0 {
                10.0 * g.log10()
            } else {
                f64::NEG_INFINITY
            };
            budget + db.max(FLOOR_DB)
        };
        let (i0, i1, tx) = bracket(&self.xs, x);
        let (j0, j1, ty) = bracket(&self.ys, y);
        let bottom = snr(i0, j0) * (1.0 - tx) + snr(i1, j0) * tx;
        let top = snr(i0, j1) * (1.0 - tx) + snr(i1, j1) * tx;
        bottom * (1.0 - ty) + top * ty
    }
}

#[test]
fn the_files_are_sionnas_with_cells_no_ray_reached() {
    let s = sionna();
    assert_eq!((s.gain.len(), s.ny, s.nx), (2, 60, 100));
    let zeros: Vec<usize> = (s.gain.iter())
        .map(|g| g.iter().filter(|&&v| v == 0.0).count())
        .collect();
    assert_eq!(zeros, vec![12, 201]);
    // Its centres are where the import puts them: (i + ½)·1 m from (0, 0).
    for (i, &x) in s.xs.iter().enumerate() {
        assert_eq!(x, i as f64 + 0.5);
    }
    for (j, &y) in s.ys.iter().enumerate() {
        assert_eq!(y, j as f64 + 0.5);
    }
}

#[test]
fn two_transmitters_give_the_co_channel_sinr_and_serving_station_of_the_reference() {
    let s = sionna();
    let scenario = workspace_root().join("scenarios/sionna-street.json");
    let out = qosnav_ok(&["radio-map", "--scenario", scenario.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("x_m,y_m,snr_db,se_bps_hz,free,serving_bs")
    );
    let rows = csv_rows(&text);
    assert_eq!(rows.len(), 200 * 120);
    let mut served = [0usize; 2];
    for r in &rows {
        let (x, y) = (r[0], r[1]);
        let each = [s.snr_db(0, x, y), s.snr_db(1, x, y)];
        // The strongest serves (the first of equals); the other interferes.
        let b = usize::from(each[1] > each[0]);
        let other = each[1 - b];
        let sinr = each[b] - 10.0 * (10f64.powf(other / 10.0)).ln_1p() / std::f64::consts::LN_10;
        assert_eq!(r[5] as usize, b, "{r:?}");
        assert!((r[2] - sinr).abs() < 1e-9, "{r:?}: {sinr}");
        served[b] += 1;
    }
    // Both stations serve a part of the street.
    assert!(served.iter().all(|&n| n > 5000), "{served:?}");
}

#[test]
fn one_station_on_its_transmitter_has_se_near_0_where_no_ray_reached() {
    // Transmitter 1 alone, at the second station's place.
    let dir = tempfile::tempdir().unwrap();
    let file = workspace_root().join("scenarios/sionna-street.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let stations = v["base_stations"].as_array().unwrap().clone();
    v.as_object_mut().unwrap().remove("base_stations");
    v["base_station"] = stations[1].clone();
    v["radio"]["import"]["tx"] = serde_json::json!(1);
    let folder = workspace_root().join("scenarios/maps/sionna/street-canyon-2tx.npy");
    v["radio"]["import"]["path"] = serde_json::json!(folder.to_str().unwrap());
    let scenario = write(dir.path(), "one.json", &v.to_string());
    let scenario = scenario.to_str().unwrap();
    let validate =
        String::from_utf8(qosnav_ok(&["validate", "--scenario", scenario]).stdout).unwrap();
    assert!(
        validate.contains("201 of its cells without coverage, floored at -250 dB path gain"),
        "{validate}"
    );
    let s = sionna();
    let text = String::from_utf8(qosnav_ok(&["radio-map", "--scenario", scenario]).stdout).unwrap();
    let rows = csv_rows(&text);
    let mut near_zero = 0;
    for r in &rows {
        let snr = s.snr_db(1, r[0], r[1]);
        assert!((r[2] - snr).abs() < 1e-9, "{r:?}: {snr}");
        // A planning centre whose four Sionna neighbours no ray reached.
        let (i0, i1, _) = bracket(&s.xs, r[0]);
        let (j0, j1, _) = bracket(&s.ys, r[1]);
        let dark = [(i0, j0), (i1, j0), (i0, j1), (i1, j1)]
            .iter()
            .all(|&(i, j)| s.gain[1][j * s.nx + i] == 0.0);
        if dark {
            assert!(r[3] < 1e-12, "{r:?}");
            near_zero += 1;
        }
    }
    assert!(near_zero > 50, "{near_zero}");
}

#[test]
fn one_file_per_station_and_a_transmitter_list_read_the_same_links() {
    // The array split into one 2-D file per transmitter, and the one file
    // with its transmitters named per station: the same map to the byte.
    let dir = tempfile::tempdir().unwrap();
    let file = workspace_root().join("scenarios/sionna-street.json");
    let original = std::fs::read_to_string(&file).unwrap();
    let whole = qosnav_ok(&["radio-map", "--scenario", file.to_str().unwrap()]).stdout;
    let (_, gain) = npy_f32("street-canyon-2tx.npy");
    let mut names = Vec::new();
    for k in 0..2 {
        let name = format!("tx{k}.npy");
        std::fs::write(
            dir.path().join(&name),
            radio::npy_f32(&[60, 100], &gain[k * 6000..(k + 1) * 6000]),
        )
        .unwrap();
        names.push(name);
    }
    let array = workspace_root().join("scenarios/maps/sionna/street-canyon-2tx.npy");
    let array = array.to_str().unwrap();
    for (path, tx) in [
        (serde_json::json!(names), serde_json::Value::Null),
        (serde_json::json!(array), serde_json::json!([0, 1])),
        (serde_json::json!([array, array]), serde_json::json!([0, 1])),
    ] {
        let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
        v["radio"]["import"]["path"] = path.clone();
        v["radio"]["import"]["tx"] = tx;
        let s = write(dir.path(), "s.json", &v.to_string());
        let map = qosnav_ok(&["radio-map", "--scenario", s.to_str().unwrap()]).stdout;
        assert!(map == whole, "{path}");
    }
    // A 2-D file per station has one transmitter: a list naming another
    // is refused under the file's entry.
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["radio"]["import"]["path"] = serde_json::json!(names);
    v["radio"]["import"]["tx"] = serde_json::json!([0, 1]);
    let s = write(dir.path(), "bad.json", &v.to_string());
    assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "radio.import.path[1]: ",
    );
    // One 2-D file for two stations: the second has no transmitter.
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v["radio"]["import"]["path"] = serde_json::json!(names[0]);
    let s = write(dir.path(), "bad.json", &v.to_string());
    let line = assert_refused(
        &qosnav(&["validate", "--scenario", s.to_str().unwrap()]),
        "radio.import.path: ",
    );
    assert!(
        line.contains("tx 1 is not among the transmitters"),
        "{line}"
    );
}

#[test]
fn the_street_canyon_plans_and_simulates() {
    let scenario = workspace_root().join("scenarios/sionna-street.json");
    let scenario = scenario.to_str().unwrap();
    for planner in ["dp", "astar"] {
        let o = qosnav_ok(&[
            "plan",
            "--scenario",
            scenario,
            "--planner",
            planner,
            "--from",
            "6,5",
            "--to",
            "94,50",
        ]);
        let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(plan["cells"].as_array().unwrap().len() > 100, "{planner}");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.json");
    simulate_ok(
        scenario,
        "proposed",
        2,
        300.0,
        &["--out", out.to_str().unwrap()],
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(summary["summary"]["tasks_finished"].as_u64().unwrap() > 0);
    assert_eq!(summary["summary"]["plan_failures"].as_u64(), Some(0));
}
