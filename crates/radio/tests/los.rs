//! The LOS state of docs/model.md §1, "LOS probability": over many fields the
//! LOS fraction at each distance from the BS is P_LOS(d) of TR 38.901 Table
//! 7.4.2-1, and the state is spatially consistent: two points at the
//! correlation distance have the state correlation that thresholding a
//! Gaussian field of correlation exp(-1) gives, which a per-cell independent
//! draw does not.

#![allow(clippy::unwrap_used, clippy::expect_used)] // Test code: a panic is a failed test.

use glam::DVec2;
use nav_core::GridGeometry;
use radio::{
    Clutter, LosModel, Network, PathLossModel, RadioConfig, RadioGrid, ShadowingField,
    ShadowingGenerator, is_los, los_probability,
};
use rand_core::{Rng, SeedableRng};

/// 120 m x 120 m at 1 m, the BS in the middle: rings of 10 m out to 60 m.
fn lattice() -> GridGeometry {
    GridGeometry::new(120.0, 120.0, 1.0).unwrap()
}

const FIELDS: u64 = 120;

/// InF-SL with TR 38.901's example clutter (k = 44.8 m, state correlation
/// d_clutter / 2 = 5 m).
fn config() -> RadioConfig {
    let clutter = Clutter::example_for(PathLossModel::InfSlNlos).unwrap();
    RadioConfig {
        bs_position: DVec2::new(60.0, 60.0),
        bs_height_m: 1.5,
        agv_height_m: 1.5,
        path_loss: PathLossModel::InfSlNlos,
        shadowing_std_db: 5.7,
        los: LosModel::Probabilistic(clutter),
        ..RadioConfig::default()
    }
}

/// The LOS fraction of each 10 m ring pooled over the fields is P_LOS
/// averaged over the ring's cells, within 4 standard errors of a binomial
/// count with n = fields x A / (2π·ℓ²) draws per ring (A the ring's area,
/// ℓ = 5 m): the variance of the mean state over an area A is at most
/// p(1 - p)·∫corr/A, and the state's correlation is at most the Gaussian
/// field's exp(-d/ℓ), whose integral over the plane is 2πℓ². The bound is
/// conservative; the fractions lie much closer.
#[test]
fn los_fraction_per_ring_is_the_tr_probability() {
    let geo = lattice();
    let c = config();
    let LosModel::Probabilistic(clutter) = c.los else {
        unreachable!()
    };
    let los_gen = ShadowingGenerator::new(geo, 1.0, clutter.correlation_m).unwrap();
    let net = Network::single(c);
    let zero = ShadowingField::zero(geo);
    let rings = 6;
    let (mut count, mut cells, mut expect) =
        (vec![0u64; rings], vec![0u64; rings], vec![0.0; rings]);
    for k in 0..geo.len() {
        let d = geo.centre(geo.cell(k)).distance(c.bs_position);
        let r = (d / 10.0) as usize;
        if r < rings {
            cells[r] += 1;
            expect[r] += los_probability(c.path_loss, &clutter, 1.5, 1.5, d);
        }
    }
    for pair in 0..FIELDS / 2 {
        for g in los_gen.los_field_pair(7, pair, 0) {
            let map = RadioGrid::with_network_los(
                &net,
                geo,
                std::slice::from_ref(&zero),
                std::slice::from_ref(&g),
            )
            .unwrap();
            for (k, los) in map.los_cells(0).into_iter().enumerate() {
                let d = geo.centre(geo.cell(k)).distance(c.bs_position);
                let r = (d / 10.0) as usize;
                if r < rings && los {
                    count[r] += 1;
                }
            }
        }
    }
    let ell = clutter.correlation_m;
    for r in 0..rings {
        let p = expect[r] / cells[r] as f64;
        let got = count[r] as f64 / (cells[r] * FIELDS) as f64;
        let n = FIELDS as f64 * cells[r] as f64 / (std::f64::consts::TAU * ell * ell);
        let tolerance = 4.0 * (p * (1.0 - p) / n).sqrt();
        assert!(
            (got - p).abs() < tolerance,
            "ring {r}: LOS fraction {got}, P_LOS {p}, tolerance {tolerance}"
        );
    }
}

/// The states of many fields, thresholded at a constant probability `p`.
type States = Vec<Vec<bool>>;

/// The correlation of the indicators at a lag of `lag` cells along x, with
/// the known mean `p` (a field's own mean varies, and subtracting it would
/// bias the estimate down), averaged over the fields, and its standard error
/// from the spread between fields (which are independent).
fn state_correlation(geo: &GridGeometry, states: &States, p: f64, lag: usize) -> (f64, f64) {
    let nx = geo.nx() as usize;
    let per_field: Vec<f64> = states
        .iter()
        .map(|s| {
            let (mut both, mut n) = (0.0, 0.0);
            for (k, &x) in s.iter().enumerate() {
                if k % nx + lag < nx {
                    both += f64::from(u8::from(x && s[k + lag]));
                    n += 1.0;
                }
            }
            (both / n - p * p) / (p * (1.0 - p))
        })
        .collect();
    let m = per_field.len() as f64;
    let mean = per_field.iter().sum::<f64>() / m;
    let var = per_field.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (m - 1.0);
    (mean, (var / m).sqrt())
}

/// The correlation of two indicators 1{X < t}, 1{Y < t} of standard normals
/// with correlation ρ, P(X < t) = p: Plackett's identity
/// ∂Φ₂/∂ρ = φ₂(t, t; ρ) integrated from 0 (Simpson, 2000 steps).
fn indicator_correlation(p: f64, rho: f64, t: f64) -> f64 {
    let density =
        |r: f64| (-t * t / (1.0 + r)).exp() / (std::f64::consts::TAU * (1.0 - r * r).sqrt());
    let n = 2000;
    let h = rho / n as f64;
    let mut sum = density(0.0) + density(rho);
    for k in 1..n {
        sum += density(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    (sum * h / 3.0) / (p * (1.0 - p))
}

/// Checks the state correlation at the correlation distance against the
/// model, within 4 standard errors (and at least 0.01).
fn check_correlation(geo: &GridGeometry, states: &States, p: f64, t: f64) -> Result<(), String> {
    let expect = indicator_correlation(p, (-1.0f64).exp(), t);
    let (got, se) = state_correlation(geo, states, p, 5);
    if (got - expect).abs() < (4.0 * se).max(0.01) {
        Ok(())
    } else {
        Err(format!(
            "state correlation {got} ± {se} at 5 m, the model's {expect}"
        ))
    }
}

#[test]
fn the_state_is_correlated_as_the_model_and_a_per_cell_draw_is_not() {
    let geo = GridGeometry::new(100.0, 100.0, 1.0).unwrap();
    let generator = ShadowingGenerator::new(geo, 1.0, 5.0).unwrap();
    // p = 0.5 has the closed form (2/π)·asin(ρ) = 0.2398 at ρ = exp(-1).
    let closed = 2.0 / std::f64::consts::PI * (-1.0f64).exp().asin();
    assert!((indicator_correlation(0.5, (-1.0f64).exp(), 0.0) - closed).abs() < 1e-9);
    // 400 fields: the spread between fields gives a standard error of 0.010
    // at p = 0.5 and 0.007 at p = 0.2, against correlations of 0.24 and
    // 0.21; the independent draw's is 0.002 around 0.
    for (p, t) in [(0.5, 0.0), (0.2, -0.841_621_233_572_914_3)] {
        let states: States = (0..200)
            .flat_map(|pair| generator.los_field_pair(3, pair, 1))
            .map(|g| g.values_db().iter().map(|&x| is_los(x, p)).collect())
            .collect();
        check_correlation(&geo, &states, p, t).unwrap();
        // The same marginal drawn cell by cell, independently: right on
        // average, and refused for its missing correlation.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let independent: States = (0..80)
            .map(|_| {
                (0..geo.len())
                    .map(|_| ((rng.next_u64() >> 11) as f64) < p * (1u64 << 53) as f64)
                    .collect()
            })
            .collect();
        let e = check_correlation(&geo, &independent, p, t).unwrap_err();
        assert!(e.starts_with("state correlation"), "{e}");
    }
}

#[test]
fn a_trial_state_is_reproducible_and_per_station() {
    let geo = GridGeometry::new(40.0, 30.0, 0.5).unwrap();
    let g = ShadowingGenerator::new(geo, 1.0, 5.0).unwrap();
    assert_eq!(g.los_field(9, 3, 1), g.los_field(9, 3, 1));
    assert_ne!(g.los_field(9, 3, 1), g.los_field(9, 3, 0));
    assert_ne!(g.los_field(9, 3, 1), g.los_field(9, 2, 1));
    // The LOS field of a station is not its shadowing field.
    assert_ne!(g.los_field(9, 3, 0), g.station_field(9, 3, 0));
}
