#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Local kriging against exact kriging (docs/model.md §1, "Maps learned from
//! measurements", "Above 4096"): equal where every tile takes every
//! measurement, within 0.05 dB RMS of an independent dense solve on 10⁴
//! measurements, and a neighbourhood too small fails that bound.

use glam::DVec2;
use kriging::{Estimate, Gudmundson, Kriging, Local, LocalConfig};
use nav_core::GridGeometry;
use proptest::prelude::*;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

const COV: Gudmundson = Gudmundson {
    std_db: 5.9,
    decorrelation_m: 20.0,
};

fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn normal(rng: &mut Pcg64Mcg) -> f64 {
    // Box-Muller on two uniforms in (0, 1].
    let u = |rng: &mut Pcg64Mcg| ((rng.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

fn random_points(rng: &mut Pcg64Mcg, n: usize, w: f64, h: f64) -> Vec<DVec2> {
    (0..n)
        .map(|_| DVec2::new(w * uniform(rng), h * uniform(rng)))
        .collect()
}

/// The paper's lattice: 100 x 100 cells of 0.5 m.
fn paper_cells() -> Vec<DVec2> {
    let g = GridGeometry::new(50.0, 50.0, 0.5).unwrap();
    (0..g.len()).map(|k| g.centre(g.cell(k))).collect()
}

/// Measurements of one field of the exact covariance (the simulator's
/// generator on the paper's lattice, read at the cell under each point)
/// with noise `noise` dB, at `n` random points.
fn measured(seed: u64, n: usize, noise: f64) -> (Vec<DVec2>, Vec<f64>) {
    let g = GridGeometry::new(50.0, 50.0, 0.5).unwrap();
    let field = radio::ShadowingGenerator::new(g, COV.std_db, COV.decorrelation_m)
        .unwrap()
        .field(seed, 0);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let points = random_points(&mut rng, n, 50.0, 50.0);
    let values = points
        .iter()
        .map(|&p| {
            field.values_db()[g.index(g.cell_containing(p).unwrap())] + noise * normal(&mut rng)
        })
        .collect();
    (points, values)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// With no more measurements than neighbours every tile conditions on
    /// all of them: exact kriging's posterior to rounding, with noise of
    /// its own per measurement.
    #[test]
    fn a_neighbourhood_of_all_is_exact(
        seed in any::<u64>(),
        n in 1usize..60,
        tile in 0.5f64..20.0,
    ) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let points = random_points(&mut rng, n, 50.0, 40.0);
        let r: Vec<f64> = (0..n).map(|_| 6.0 * normal(&mut rng)).collect();
        let var: Vec<f64> = (0..n).map(|_| 0.1 + 4.0 * uniform(&mut rng)).collect();
        let queries = random_points(&mut rng, 40, 50.0, 40.0);
        let exact = Kriging::heteroscedastic(COV, &var, &points, &r).unwrap();
        let config = LocalConfig { neighbours: 60, tile_m: tile };
        let local = Local::new(COV, &var, &points, &r, config).unwrap();
        let got = local.at_all(&queries, true).unwrap();
        let means = local.at_all(&queries, false).unwrap();
        for ((g, m), q) in got.iter().zip(&means).zip(&queries) {
            let want = exact.at(*q);
            prop_assert!((g.mean_db - want.mean_db).abs() < 1e-9, "{g:?} {want:?}");
            prop_assert!((g.std_db - want.std_db).abs() < 1e-9, "{g:?} {want:?}");
            prop_assert_eq!(m.mean_db, g.mean_db);
        }
    }
}

/// m measurements at one place with noise τ² are one measurement of their
/// mean with noise τ²/m: the rule that lets a fleet's reports be binned
/// (docs/model.md §1, "The online fleet").
#[test]
fn repeated_measurements_are_their_mean_with_less_noise() {
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    let others = random_points(&mut rng, 20, 50.0, 40.0);
    let at = DVec2::new(12.3, 7.7);
    let repeats: Vec<f64> = (0..7).map(|_| 1.5 + normal(&mut rng)).collect();
    let rest: Vec<f64> = (0..20).map(|_| 6.0 * normal(&mut rng)).collect();
    let (mut points, mut values) = (others.clone(), rest.clone());
    points.extend(std::iter::repeat_n(at, 7));
    values.extend(&repeats);
    let all = Kriging::new(COV, 1.2, &points, &values).unwrap();
    let (mut points, mut values) = (others, rest);
    points.push(at);
    values.push(repeats.iter().sum::<f64>() / 7.0);
    let mut var = vec![1.44; 20];
    var.push(1.44 / 7.0);
    let binned = Kriging::heteroscedastic(COV, &var, &points, &values).unwrap();
    for q in random_points(&mut rng, 30, 50.0, 40.0) {
        let (a, b) = (all.at(q), binned.at(q));
        assert!((a.mean_db - b.mean_db).abs() < 1e-9, "{a:?} {b:?}");
        assert!((a.std_db - b.std_db).abs() < 1e-9, "{a:?} {b:?}");
    }
}

/// The Cholesky factor of the dense n x n matrix `a` (row-major, lower
/// triangle read and overwritten), right-looking by blocks of 64 columns
/// with the panels and the trailing updates spread over rayon's threads: an
/// algorithm of its own, not the crate's row-by-row one.
fn blocked_cholesky(a: &mut [f64], n: usize) {
    const B: usize = 64;
    for k0 in (0..n).step_by(B) {
        let k1 = (k0 + B).min(n);
        // The diagonal block and the panel below it, column by column.
        for c in k0..k1 {
            let d = a[c * n + c] - (k0..c).map(|t| a[c * n + t].powi(2)).sum::<f64>();
            assert!(d > 0.0, "not positive definite at {c}");
            let d = d.sqrt();
            a[c * n + c] = d;
            let (head, tail) = a.split_at_mut((c + 1) * n);
            let lc = &head[c * n + k0..c * n + c];
            tail.par_chunks_mut(n).for_each(|row| {
                let s: f64 = (k0..c).map(|t| row[t] * lc[t - k0]).sum();
                row[c] = (row[c] - s) / d;
            });
        }
        // The trailing matrix less the panel's outer product, the panel
        // copied out so that every row reads it while writing its own.
        let panel: Vec<f64> = (k1..n)
            .flat_map(|i| a[i * n + k0..i * n + k1].iter().copied())
            .collect();
        let w = k1 - k0;
        a[k1 * n..]
            .par_chunks_mut(n)
            .enumerate()
            .for_each(|(r, row)| {
                let pi = &panel[r * w..(r + 1) * w];
                for (rj, x) in row[k1..=k1 + r].iter_mut().enumerate() {
                    let pj = &panel[rj * w..(rj + 1) * w];
                    *x -= pi.iter().zip(pj).map(|(a, b)| a * b).sum::<f64>();
                }
            });
    }
}

/// x ← L⁻¹ x for the dense factor of [`blocked_cholesky`].
fn solve_lower(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let s: f64 = (0..i).map(|t| l[i * n + t] * x[t]).sum();
        x[i] = (x[i] - s) / l[i * n + i];
    }
}

/// x ← L⁻ᵀ x.
fn solve_upper(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|t| l[t * n + i] * x[t]).sum();
        x[i] = (x[i] - s) / l[i * n + i];
    }
}

/// The exact posterior at `queries` by the dense factor: means at all,
/// standard deviations at those with `with_std[k]`.
fn dense_posterior(
    noise: f64,
    points: &[DVec2],
    r: &[f64],
    queries: &[DVec2],
    with_std: impl Fn(usize) -> bool + Sync,
) -> Vec<(f64, Option<f64>)> {
    let n = points.len();
    let mut a = vec![0.0; n * n];
    a.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
        for (j, x) in row[..=i].iter_mut().enumerate() {
            *x = COV.at(points[i].distance(points[j])) + if i == j { noise * noise } else { 0.0 };
        }
    });
    blocked_cholesky(&mut a, n);
    let mut alpha = r.to_vec();
    solve_lower(&a, n, &mut alpha);
    solve_upper(&a, n, &mut alpha);
    queries
        .par_iter()
        .enumerate()
        .map(|(k, q)| {
            let mut kq: Vec<f64> = points.iter().map(|p| COV.at(q.distance(*p))).collect();
            let mean: f64 = kq.iter().zip(&alpha).map(|(a, b)| a * b).sum();
            let std = with_std(k).then(|| {
                solve_lower(&a, n, &mut kq);
                (COV.at(0.0) - kq.iter().map(|x| x * x).sum::<f64>())
                    .max(0.0)
                    .sqrt()
            });
            (mean, std)
        })
        .collect()
}

fn rms(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut s, mut m) = (0.0, 0usize);
    for (a, b) in pairs {
        s += (a - b).powi(2);
        m += 1;
    }
    (s / m as f64).sqrt()
}

/// 10⁴ measurements over the paper's hall, of a field of the exact
/// covariance with 1 dB of noise: local kriging's mean at every cell centre
/// and its std at one in 25 within 0.05 dB RMS of the dense solve; a
/// neighbourhood of 8 measurements is not.
#[test]
fn ten_thousand_measurements_within_five_hundredths_of_a_db() {
    let (points, values) = measured(17, 10_000, 1.0);
    let cells = paper_cells();
    let sampled = |k: usize| k.is_multiple_of(25);
    let exact = dense_posterior(1.0, &points, &values, &cells, sampled);
    let var = vec![1.0; points.len()];
    let check = |config: LocalConfig| {
        let local = Local::new(COV, &var, &points, &values, config).unwrap();
        let got = local.at_all(&cells, true).unwrap();
        let mean = rms(got.iter().zip(&exact).map(|(g, e)| (g.mean_db, e.0)));
        let std = rms(got
            .iter()
            .zip(&exact)
            .filter_map(|(g, e)| e.1.map(|s| (g.std_db, s))));
        eprintln!("{config:?}: RMS against exact, mean {mean:.4} dB, std {std:.4} dB");
        (mean, std)
    };
    let (mean, std) = check(LocalConfig::DEFAULT);
    assert!(mean <= 0.05 && std <= 0.05, "{mean} {std}");
    let (mean, _) = check(LocalConfig {
        neighbours: 8,
        ..LocalConfig::DEFAULT
    });
    assert!(mean > 0.05, "a neighbourhood of 8: {mean}");
}

/// The same estimate on one thread as on several, bit for bit.
#[test]
fn independent_of_the_thread_count() {
    let (points, values) = measured(5, 3000, 1.0);
    let var = vec![1.0; points.len()];
    let local = Local::new(COV, &var, &points, &values, LocalConfig::DEFAULT).unwrap();
    let cells = paper_cells();
    let on = |threads: usize| -> Vec<Estimate> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| local.at_all(&cells, true).unwrap())
    };
    let one = on(1);
    assert!(
        one.iter()
            .zip(on(3))
            .all(|(a, b)| a.mean_db.to_bits() == b.mean_db.to_bits()
                && a.std_db.to_bits() == b.std_db.to_bits())
    );
}

#[test]
fn bad_inputs_are_typed_errors() {
    use kriging::KrigingError;
    let p = [DVec2::ZERO, DVec2::ZERO];
    let bad = |config| Local::new(COV, &[1.0, 1.0], &p, &[1.0, 2.0], config);
    assert!(matches!(
        bad(LocalConfig {
            neighbours: 0,
            tile_m: 1.0
        }),
        Err(KrigingError::Parameter { .. })
    ));
    assert!(matches!(
        bad(LocalConfig {
            neighbours: 4,
            tile_m: f64::NAN
        }),
        Err(KrigingError::Parameter { .. })
    ));
    assert!(matches!(
        Local::new(COV, &[1.0, -1.0], &p, &[1.0, 2.0], LocalConfig::DEFAULT),
        Err(KrigingError::Noise(_))
    ));
    // Without noise a repeated point is singular, in whichever tile it falls.
    let local = Local::new(COV, &[0.0, 0.0], &p, &[1.0, 2.0], LocalConfig::DEFAULT).unwrap();
    assert!(matches!(
        local.at_all(&[DVec2::new(3.0, 3.0)], false),
        Err(KrigingError::Singular { index: 1 })
    ));
}
