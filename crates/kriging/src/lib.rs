//! Radio maps learned from measurements (docs/model.md §1, "Maps learned
//! from measurements"): simple kriging of the shadowing, exactly, and
//! locally above [`MAX_EXACT`] measurements ([`Local`], [`posterior_at`]).
//!
//! The model: SNR_dB(p) = mu(p) + s(p), with mu the path-loss-only SNR (known)
//! and s a zero-mean Gaussian field of covariance σ² exp(−|p − q| / d_c)
//! (Gudmundson's, Euclidean distance); a measurement is y_j = SNR_dB(p_j) + e_j
//! with e_j ~ N(0, τ²) independent. Given the residuals r_j = y_j − mu(p_j),
//! the posterior of s at q is Gaussian with
//!
//! * mean k(q)ᵀ K⁻¹ r,
//! * variance σ² − k(q)ᵀ K⁻¹ k(q),
//!
//! where K_ij = C(|p_i − p_j|) + τ² δ_ij and k(q)_j = C(|q − p_j|). [`Kriging`]
//! factors K once (Cholesky, K = L Lᵀ) and answers each query with one
//! triangular solve: mean = k·α with α = K⁻¹ r, variance = σ² − |L⁻¹ k|².
//! Exact up to [`MAX_EXACT`] measurements; the factor is n² f64 (128 MiB at
//! the limit) and costs n³/3 multiply-adds.
//!
//! Pure functions of their inputs; queries run on rayon's threads, each
//! query's arithmetic in one fixed order, so results do not depend on the
//! thread count.

use glam::DVec2;
use rayon::prelude::*;

mod local;
pub use local::{Local, LocalConfig};

/// The most measurements [`Kriging::new`] takes: the factor of 4096 is
/// 128 MiB and about 2·10¹⁰ multiply-adds.
pub const MAX_EXACT: usize = 4096;

/// The exponential (Gudmundson) covariance of shadowing in dB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gudmundson {
    /// σ, dB.
    pub std_db: f64,
    /// d_c, m: the covariance falls to σ²/e at this distance.
    pub decorrelation_m: f64,
}

impl Gudmundson {
    /// C(d) = σ² exp(−d / d_c).
    #[inline]
    pub fn at(&self, d: f64) -> f64 {
        self.std_db * self.std_db * (-d / self.decorrelation_m).exp()
    }
}

/// Why the posterior cannot be formed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KrigingError {
    #[error("{what} must be finite and positive, got {got}")]
    Parameter { what: &'static str, got: f64 },
    #[error("measurement noise must be finite and not negative, got {0}")]
    Noise(f64),
    #[error("{points} measurement positions and {values} values")]
    Lengths { points: usize, values: usize },
    #[error("measurement {index}: {what} is not a finite number")]
    NonFinite { index: usize, what: &'static str },
    #[error("{got} measurements, more than the {limit} exact kriging takes")]
    TooMany { got: usize, limit: usize },
    /// K is singular to working precision: without noise, two measurements
    /// at one place (or too near) leave it so.
    #[error(
        "measurement {index} repeats another's place: with measurements at one point, give a measurement noise above 0"
    )]
    Singular { index: usize },
}

/// The posterior of the shadowing given measurements, ready for queries.
#[derive(Clone, Debug)]
pub struct Kriging {
    cov: Gudmundson,
    points: Vec<DVec2>,
    /// L of K = L Lᵀ, row-major, lower triangle: row i holds i + 1 values
    /// from i (i + 1) / 2 on.
    factor: Vec<f64>,
    /// α = K⁻¹ r.
    alpha: Vec<f64>,
}

/// The posterior at one place: mean and standard deviation of s, dB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub mean_db: f64,
    pub std_db: f64,
}

impl Kriging {
    /// Conditions the field of covariance `cov` on `residuals[j]` measured
    /// at `points[j]` with noise of standard deviation `noise_std_db`.
    ///
    /// # Errors
    /// A covariance or noise out of range, lengths that differ, a
    /// non-finite input, more than [`MAX_EXACT`] measurements, or K
    /// singular (noise 0 and a repeated point).
    pub fn new(
        cov: Gudmundson,
        noise_std_db: f64,
        points: &[DVec2],
        residuals: &[f64],
    ) -> Result<Kriging, KrigingError> {
        if !(noise_std_db.is_finite() && noise_std_db >= 0.0) {
            return Err(KrigingError::Noise(noise_std_db));
        }
        let nugget = vec![noise_std_db * noise_std_db; points.len()];
        Kriging::heteroscedastic(cov, &nugget, points, residuals)
    }

    /// [`Kriging::new`] with a noise variance of its own for each
    /// measurement (dB²): K_ii = σ² + `noise_var_db2[i]`. The mean of m
    /// measurements at one place is one measurement of variance τ²/m.
    ///
    /// # Errors
    /// As [`Kriging::new`], a negative or non-finite variance included.
    pub fn heteroscedastic(
        cov: Gudmundson,
        noise_var_db2: &[f64],
        points: &[DVec2],
        residuals: &[f64],
    ) -> Result<Kriging, KrigingError> {
        check(cov, noise_var_db2, points, residuals)?;
        if points.len() > MAX_EXACT {
            return Err(KrigingError::TooMany {
                got: points.len(),
                limit: MAX_EXACT,
            });
        }
        Kriging::unchecked(cov, noise_var_db2, points, residuals)
    }

    /// The factor and α of inputs [`check`] has passed, of any size.
    pub(crate) fn unchecked(
        cov: Gudmundson,
        noise_var_db2: &[f64],
        points: &[DVec2],
        residuals: &[f64],
    ) -> Result<Kriging, KrigingError> {
        let n = points.len();
        let mut factor = vec![0.0; n * (n + 1) / 2];
        // Row by row (Cholesky–Banachiewicz): L_ij = (K_ij − Σ_k<j L_ik L_jk) / L_jj
        // and L_ii = sqrt(K_ii − Σ_k<i L_ik²); each sum is a dot product of
        // two row prefixes, contiguous in memory.
        for i in 0..n {
            let (done, row) = factor.split_at_mut(row_start(i));
            let row = &mut row[..=i];
            for j in 0..=i {
                let k_ij = cov.at(points[i].distance(points[j]))
                    + if i == j { noise_var_db2[i] } else { 0.0 };
                let lj = if j == i {
                    &row[..j]
                } else {
                    &done[row_start(j)..row_start(j) + j]
                };
                let dot = dot(&row[..j], lj);
                if j == i {
                    let d = k_ij - dot;
                    // A pivot at rounding level of the variance is a
                    // repeated point without noise.
                    if d.is_nan() || d <= 1e-12 * cov.at(0.0) {
                        return Err(KrigingError::Singular { index: i });
                    }
                    row[i] = d.sqrt();
                } else {
                    row[j] = (k_ij - dot) / done[row_start(j) + j];
                }
            }
        }
        let mut alpha = residuals.to_vec();
        forward(&factor, &mut alpha);
        backward(&factor, &mut alpha);
        Ok(Kriging {
            cov,
            points: points.to_vec(),
            factor,
            alpha,
        })
    }

    /// The measurements conditioned on.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The posterior of s at `q`. Without measurements it is the prior:
    /// mean 0, standard deviation σ.
    pub fn at(&self, q: DVec2) -> Estimate {
        let mut k: Vec<f64> = self
            .points
            .iter()
            .map(|p| self.cov.at(q.distance(*p)))
            .collect();
        let mean_db = dot(&k, &self.alpha);
        forward(&self.factor, &mut k);
        let var = self.cov.at(0.0) - dot(&k, &k);
        // Rounding can take the variance of a measured point a hair below 0.
        Estimate {
            mean_db,
            std_db: var.max(0.0).sqrt(),
        }
    }

    /// [`Kriging::at`] of every point of `qs`, in order, on rayon's threads.
    pub fn at_all(&self, qs: &[DVec2]) -> Vec<Estimate> {
        qs.par_iter().map(|&q| self.at(q)).collect()
    }

    /// The posterior mean alone at `q`, the same number as
    /// [`Kriging::at`]'s, at a cost linear in the measurements (the
    /// standard deviation's triangular solve is quadratic).
    pub fn mean_at(&self, q: DVec2) -> f64 {
        let k = self.points.iter().map(|p| self.cov.at(q.distance(*p)));
        k.zip(&self.alpha).fold(0.0, |s, (x, y)| s + x * y)
    }

    /// [`Kriging::mean_at`] of every point of `qs`, in order.
    pub fn mean_all(&self, qs: &[DVec2]) -> Vec<f64> {
        qs.par_iter().map(|&q| self.mean_at(q)).collect()
    }
}

/// The checks every constructor makes: a covariance and noise in range,
/// lengths that agree, finite inputs.
pub(crate) fn check(
    cov: Gudmundson,
    noise_var_db2: &[f64],
    points: &[DVec2],
    residuals: &[f64],
) -> Result<(), KrigingError> {
    for (what, got) in [
        ("σ", cov.std_db),
        ("the decorrelation distance", cov.decorrelation_m),
    ] {
        if !(got.is_finite() && got > 0.0) {
            return Err(KrigingError::Parameter { what, got });
        }
    }
    if points.len() != residuals.len() || points.len() != noise_var_db2.len() {
        return Err(KrigingError::Lengths {
            points: points.len(),
            values: if points.len() != residuals.len() {
                residuals.len()
            } else {
                noise_var_db2.len()
            },
        });
    }
    if let Some(&v) = noise_var_db2
        .iter()
        .find(|v| !(v.is_finite() && **v >= 0.0))
    {
        return Err(KrigingError::Noise(v));
    }
    for (index, (p, r)) in points.iter().zip(residuals).enumerate() {
        if !p.is_finite() {
            return Err(KrigingError::NonFinite {
                index,
                what: "its position",
            });
        }
        if !r.is_finite() {
            return Err(KrigingError::NonFinite {
                index,
                what: "its value",
            });
        }
    }
    Ok(())
}

/// The posterior at every point of `qs`, in order: exact kriging up to
/// [`MAX_EXACT`] measurements, local kriging ([`LocalConfig::DEFAULT`])
/// above (docs/model.md §1, "Maps learned from measurements"). Without
/// `with_std` only the means are formed (`std_db` 0).
///
/// # Errors
/// As [`Kriging::heteroscedastic`], without its limit on the count.
pub fn posterior_at(
    cov: Gudmundson,
    noise_var_db2: &[f64],
    points: &[DVec2],
    residuals: &[f64],
    qs: &[DVec2],
    with_std: bool,
) -> Result<Vec<Estimate>, KrigingError> {
    if points.len() > MAX_EXACT {
        return Local::new(cov, noise_var_db2, points, residuals, LocalConfig::DEFAULT)?
            .at_all(qs, with_std);
    }
    let exact = Kriging::heteroscedastic(cov, noise_var_db2, points, residuals)?;
    Ok(if with_std {
        exact.at_all(qs)
    } else {
        (exact.mean_all(qs).into_iter())
            .map(|mean_db| Estimate {
                mean_db,
                std_db: 0.0,
            })
            .collect()
    })
}

#[inline]
fn row_start(i: usize) -> usize {
    i * (i + 1) / 2
}

/// Σ a_k b_k in index order.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
}

/// x ← L⁻¹ x.
fn forward(factor: &[f64], x: &mut [f64]) {
    for i in 0..x.len() {
        let row = &factor[row_start(i)..row_start(i) + i + 1];
        x[i] = (x[i] - dot(&row[..i], &x[..i])) / row[i];
    }
}

/// x ← L⁻ᵀ x.
fn backward(factor: &[f64], x: &mut [f64]) {
    for i in (0..x.len()).rev() {
        x[i] /= factor[row_start(i) + i];
        let xi = x[i];
        for (j, xj) in x[..i].iter_mut().enumerate() {
            *xj -= factor[row_start(i) + j] * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;

    const COV: Gudmundson = Gudmundson {
        std_db: 6.0,
        decorrelation_m: 20.0,
    };

    #[test]
    fn one_measurement_by_hand() {
        // One point at the origin, value 3 dB, noise 2 dB: K = 36 + 4.
        let k = Kriging::new(COV, 2.0, &[DVec2::ZERO], &[3.0]).unwrap();
        let q = DVec2::new(20.0, 0.0);
        let c = 36.0 * (-1f64).exp();
        let e = k.at(q);
        assert!((e.mean_db - c / 40.0 * 3.0).abs() < 1e-12);
        assert_eq!(k.mean_at(q), e.mean_db);
        assert!((e.std_db - (36.0 - c * c / 40.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn without_noise_a_measured_point_is_known() {
        let points = [
            DVec2::new(0.0, 0.0),
            DVec2::new(7.0, 3.0),
            DVec2::new(-4.0, 9.0),
        ];
        let k = Kriging::new(COV, 0.0, &points, &[1.5, -2.0, 4.0]).unwrap();
        for (p, v) in points.iter().zip([1.5, -2.0, 4.0]) {
            let e = k.at(*p);
            assert!((e.mean_db - v).abs() < 1e-9, "{e:?}");
            assert!(e.std_db < 1e-6, "{e:?}");
        }
        // Far away: the prior.
        let e = k.at(DVec2::new(1e4, 0.0));
        assert!(e.mean_db.abs() < 1e-12 && (e.std_db - 6.0).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let p = [DVec2::ZERO, DVec2::ZERO];
        assert!(matches!(
            Kriging::new(COV, 0.0, &p, &[1.0, 2.0]),
            Err(KrigingError::Singular { index: 1 })
        ));
        assert!(Kriging::new(COV, 1.0, &p, &[1.0, 2.0]).is_ok());
        assert!(matches!(
            Kriging::new(COV, 1.0, &p, &[1.0]),
            Err(KrigingError::Lengths { .. })
        ));
        assert!(matches!(
            Kriging::new(COV, -1.0, &p, &[1.0, 2.0]),
            Err(KrigingError::Noise(_))
        ));
        let bad = Gudmundson {
            decorrelation_m: 0.0,
            ..COV
        };
        assert!(matches!(
            Kriging::new(bad, 1.0, &p, &[1.0, 2.0]),
            Err(KrigingError::Parameter { .. })
        ));
        assert!(matches!(
            Kriging::new(COV, 1.0, &p, &[1.0, f64::NAN]),
            Err(KrigingError::NonFinite { index: 1, .. })
        ));
        let many = vec![DVec2::ZERO; MAX_EXACT + 1];
        assert!(matches!(
            Kriging::new(COV, 1.0, &many, &vec![0.0; MAX_EXACT + 1]),
            Err(KrigingError::TooMany { .. })
        ));
    }
}
