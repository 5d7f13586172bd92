#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Kriging against an independent dense solve (Gauss-Jordan inverse of K,
//! written here), and its calibration on fields of the exact covariance
//! drawn by the simulator's own generator (docs/model.md §1, "Maps learned
//! from measurements").

use glam::DVec2;
use kriging::{Gudmundson, Kriging};
use nav_core::GridGeometry;
use proptest::prelude::*;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// K⁻¹ by Gauss-Jordan elimination with partial pivoting.
fn inverse(mut a: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap();
        a.swap(c, p);
        inv.swap(c, p);
        let d = a[c][c];
        for j in 0..n {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                if f != 0.0 {
                    for j in 0..n {
                        a[r][j] -= f * a[c][j];
                        inv[r][j] -= f * inv[c][j];
                    }
                }
            }
        }
    }
    inv
}

/// The posterior (mean, std) at every query, from K⁻¹ formed explicitly.
fn dense(
    cov: Gudmundson,
    noise: f64,
    points: &[DVec2],
    r: &[f64],
    queries: &[DVec2],
) -> Vec<(f64, f64)> {
    let n = points.len();
    let k: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    cov.at(points[i].distance(points[j])) + if i == j { noise * noise } else { 0.0 }
                })
                .collect()
        })
        .collect();
    let inv = inverse(k);
    queries
        .iter()
        .map(|q| {
            let kq: Vec<f64> = points.iter().map(|p| cov.at(q.distance(*p))).collect();
            let w: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| inv[i][j] * kq[j]).sum())
                .collect();
            let mean: f64 = w.iter().zip(r).map(|(a, b)| a * b).sum();
            let var = cov.at(0.0) - w.iter().zip(&kq).map(|(a, b)| a * b).sum::<f64>();
            (mean, var.max(0.0).sqrt())
        })
        .collect()
}

fn random_points(rng: &mut Pcg64Mcg, n: usize, w: f64, h: f64) -> Vec<DVec2> {
    let u = |rng: &mut Pcg64Mcg| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (0..n).map(|_| DVec2::new(w * u(rng), h * u(rng))).collect()
}

fn normal(rng: &mut Pcg64Mcg) -> f64 {
    // Box-Muller on two uniforms in (0, 1].
    let u = |rng: &mut Pcg64Mcg| ((rng.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Mean and std equal the dense solve's to 1e-6 dB, for any layout of
    /// up to 80 measurements, noise from 0.3 to 3 dB and d_c from 2 to 60 m.
    #[test]
    fn equals_the_dense_solve(
        seed in any::<u64>(),
        n in 1usize..80,
        noise in 0.3f64..3.0,
        dc in 2.0f64..60.0,
    ) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let cov = Gudmundson { std_db: 5.9, decorrelation_m: dc };
        let points = random_points(&mut rng, n, 50.0, 40.0);
        let r: Vec<f64> = (0..n).map(|_| 6.0 * normal(&mut rng)).collect();
        let queries = random_points(&mut rng, 25, 50.0, 40.0);
        let k = Kriging::new(cov, noise, &points, &r).unwrap();
        for (got, want) in k.at_all(&queries).iter().zip(dense(cov, noise, &points, &r, &queries)) {
            prop_assert!((got.mean_db - want.0).abs() < 1e-6, "{got:?} {want:?}");
            prop_assert!((got.std_db - want.1).abs() < 1e-6, "{got:?} {want:?}");
        }
    }
}

/// 1500 measurements over a 100 m x 60 m hall, clustered along aisles as a
/// fleet would take them: still the dense solve's to 1e-6 dB.
#[test]
fn many_measurements_equal_the_dense_solve() {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let cov = Gudmundson {
        std_db: 5.9,
        decorrelation_m: 20.0,
    };
    let mut points = random_points(&mut rng, 1000, 100.0, 60.0);
    // Half a thousand more along three aisles, 0.5 m apart.
    for a in 0..3 {
        for k in 0..167 {
            points.push(DVec2::new(0.5 + 0.6 * k as f64, 10.0 + 20.0 * a as f64));
        }
    }
    let n = points.len();
    let r: Vec<f64> = (0..n).map(|_| 6.0 * normal(&mut rng)).collect();
    let queries = random_points(&mut rng, 40, 100.0, 60.0);
    let k = Kriging::new(cov, 1.0, &points, &r).unwrap();
    for (got, want) in k
        .at_all(&queries)
        .iter()
        .zip(dense(cov, 1.0, &points, &r, &queries))
    {
        assert!((got.mean_db - want.0).abs() < 1e-6, "{got:?} {want:?}");
        assert!((got.std_db - want.1).abs() < 1e-6, "{got:?} {want:?}");
    }
}

/// The share of cells whose true shadowing lies within ±2σ* of the
/// posterior mean, pooled over `fields` fields of the exact covariance
/// (σ 5.9 dB, d_c 20 m, 50 m x 40 m at 1 m), each measured at `n` random
/// cells with 1 dB of noise, estimated with `model`.
fn coverage(model: Gudmundson, noise_model: f64, fields: u64, n: usize) -> f64 {
    let g = GridGeometry::new(50.0, 40.0, 1.0).unwrap();
    let generator = radio::ShadowingGenerator::new(g, 5.9, 20.0).unwrap();
    let cells: Vec<DVec2> = (0..g.len()).map(|k| g.centre(g.cell(k))).collect();
    let (mut inside, mut all) = (0u64, 0u64);
    for f in 0..fields {
        let truth = generator.field(3, f);
        let truth = truth.values_db();
        let mut rng = Pcg64Mcg::seed_from_u64(1000 + f);
        let picks: Vec<usize> = (0..n)
            .map(|_| (rng.next_u64() % g.len() as u64) as usize)
            .collect();
        let points: Vec<DVec2> = picks.iter().map(|&k| cells[k]).collect();
        let y: Vec<f64> = picks.iter().map(|&k| truth[k] + normal(&mut rng)).collect();
        let k = Kriging::new(model, noise_model, &points, &y).unwrap();
        for (e, t) in k.at_all(&cells).iter().zip(truth) {
            all += 1;
            inside += u64::from((t - e.mean_db).abs() <= 2.0 * e.std_db);
        }
    }
    inside as f64 / all as f64
}

#[test]
fn the_posterior_is_calibrated_and_a_wrong_model_is_not() {
    let right = Gudmundson {
        std_db: 5.9,
        decorrelation_m: 20.0,
    };
    // 60 fields x 2000 cells; about 95.4 % for a Gaussian posterior.
    let c = coverage(right, 1.0, 60, 40);
    eprintln!("coverage of ±2σ*: right model {c:.4}");
    assert!((0.90..=0.98).contains(&c), "calibrated model: {c}");
    // Too confident a prior (σ a third of the truth): far too narrow.
    let narrow = Gudmundson {
        std_db: 2.0,
        ..right
    };
    let c = coverage(narrow, 1.0, 60, 40);
    eprintln!("coverage of ±2σ*: σ 2 dB {c:.4}");
    assert!(c < 0.90, "σ too small: {c}");
    // A decorrelation distance five times too long believes the
    // measurements reach far: narrow intervals far from them.
    let long = Gudmundson {
        decorrelation_m: 100.0,
        ..right
    };
    let c = coverage(long, 1.0, 60, 40);
    eprintln!("coverage of ±2σ*: d_c 100 m {c:.4}");
    assert!(c < 0.90, "d_c too long: {c}");
}

/// Solves A X = B for the columns of B by LU decomposition with partial
/// pivoting, A dense and row-major: an algorithm of its own, not the
/// crate's Cholesky.
fn lu_solve(mut a: Vec<f64>, n: usize, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x * n + c].abs().total_cmp(&a[y * n + c].abs()))
            .unwrap();
        if p != c {
            for j in 0..n {
                a.swap(c * n + j, p * n + j);
            }
            for col in &mut b {
                col.swap(c, p);
            }
        }
        let d = a[c * n + c];
        let (top, rest) = a.split_at_mut((c + 1) * n);
        let pivot_row = &top[c * n..];
        for r in 0..n - c - 1 {
            let row = &mut rest[r * n..(r + 1) * n];
            let f = row[c] / d;
            if f != 0.0 {
                for j in c..n {
                    row[j] -= f * pivot_row[j];
                }
                for col in &mut b {
                    col[c + 1 + r] -= f * col[c];
                }
            }
        }
    }
    for col in &mut b {
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| a[i * n + j] * col[j]).sum();
            col[i] = (col[i] - s) / a[i * n + i];
        }
    }
    b
}

/// The limit itself: 4096 measurements over the warehouse's 100 m x 60 m,
/// noise 1 dB, against an LU solve of K for α and for five queries' k.
#[test]
fn the_limit_of_4096_measurements_equals_an_lu_solve() {
    let mut rng = Pcg64Mcg::seed_from_u64(23);
    let cov = Gudmundson {
        std_db: 5.9,
        decorrelation_m: 20.0,
    };
    let n = kriging::MAX_EXACT;
    let points = random_points(&mut rng, n, 100.0, 60.0);
    let r: Vec<f64> = (0..n).map(|_| 6.0 * normal(&mut rng)).collect();
    let queries = random_points(&mut rng, 5, 100.0, 60.0);
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = cov.at(points[i].distance(points[j])) + if i == j { 1.0 } else { 0.0 };
        }
    }
    let ks: Vec<Vec<f64>> = queries
        .iter()
        .map(|q| points.iter().map(|p| cov.at(q.distance(*p))).collect())
        .collect();
    let mut rhs = vec![r.clone()];
    rhs.extend(ks.iter().cloned());
    let solved = lu_solve(a, n, rhs);
    let alpha = &solved[0];
    let k = Kriging::new(cov, 1.0, &points, &r).unwrap();
    for (q, (kq, w)) in queries.iter().zip(ks.iter().zip(&solved[1..])) {
        let mean: f64 = kq.iter().zip(alpha).map(|(a, b)| a * b).sum();
        let var = cov.at(0.0) - kq.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
        let got = k.at(*q);
        assert!((got.mean_db - mean).abs() < 1e-6, "{got:?} {mean}");
        assert!(
            (got.std_db - var.max(0.0).sqrt()).abs() < 1e-6,
            "{got:?} {var}"
        );
    }
}
