//! The shadowing fields have the distribution of docs/model.md §1: std 5.9 dB and
//! correlation exp(-d/20 m) between cell centres, along the axes and on the
//! diagonals, with the two halves of a pair and different pairs independent.

use nav_core::GridGeometry;
use radio::{ShadowingField, ShadowingGenerator};

const STD_DB: f64 = 5.9;
const DECORRELATION_M: f64 = 20.0;

/// Second moments pooled over all fields: Σ ξ(a)·ξ(b) over every pair of
/// cells at one lattice offset, and Σ ξ(a)², Σ ξ(b)² over the same pairs.
#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    cross: f64,
    left: f64,
    right: f64,
    count: usize,
}

impl Moments {
    fn add(&mut self, f: &ShadowingField, g: &ShadowingField, (di, dj): (i64, i64)) {
        let geo = f.geometry();
        let (nx, ny) = (i64::from(geo.nx()), i64::from(geo.ny()));
        let (a, b) = (f.values_db(), g.values_db());
        for j in 0.max(-dj)..ny.min(ny - dj) {
            for i in 0.max(-di)..nx.min(nx - di) {
                let x = a[(j * nx + i) as usize];
                let y = b[((j + dj) * nx + i + di) as usize];
                self.cross += x * y;
                self.left += x * x;
                self.right += y * y;
                self.count += 1;
            }
        }
    }

    /// The correlation, with the mean known to be zero: subtracting each
    /// field's own mean would bias it down, since the mean of one field over
    /// the area varies a lot at this decorrelation distance.
    fn correlation(&self) -> f64 {
        self.cross / (self.left * self.right).sqrt()
    }

    fn std(&self) -> f64 {
        (self.left / self.count as f64).sqrt()
    }
}

/// Pools the moments at `offsets` over the pairs `0..pairs` of a run.
fn pooled(
    generator: &ShadowingGenerator,
    run_seed: u64,
    pairs: u64,
    offsets: &[(i64, i64)],
) -> Vec<Moments> {
    let mut m = vec![Moments::default(); offsets.len()];
    for pair in 0..pairs {
        for f in generator.field_pair(run_seed, pair) {
            for (m, &o) in m.iter_mut().zip(offsets) {
                m.add(&f, &f, o);
            }
        }
    }
    m
}

// Sample sizes. The cells of one field are strongly correlated, so what
// counts is the number of fields times the area each covers in units of the
// correlation area, not the number of cells. The test lattices are therefore
// coarse and wide (the embedding is the same code for any lattice; on the
// paper's lattice the covariance of the embedding is checked exactly, lag by
// lag, in the unit tests): 400 x 300 m at 2.5 m has lags of 5, 10, 20 and
// 40 m at 2, 4, 8 and 16 cells; the diagonal lattice, 120 x 100 cells at
// 5/√2 m, has the same distances at diagonal offsets 1, 2, 4 and 8.
//
// The standard errors were measured, not assumed: each estimate was repeated
// over 40 run seeds with 10 pairs (20 fields) each, and its spread across
// seeds scaled by 1/√pairs. At 10 pairs the SE of std/5.9 is 0.010; of an
// axis correlation at most 0.016 (at 40 m; 0.0045 at 5 m); of a diagonal
// correlation at most 0.013; of the correlation between two independent
// fields 0.025. Hence 200 pairs on the axis lattice (SE 0.0022 for the std:
// the 3 % bound is 13 SE; 0.0036 for the correlations: 0.02 is 5.6 SE) and
// 150 on the diagonal lattice (SE 0.0034: 5.9 SE). The independence checks
// pool both lattices, 350 pairs (SE 0.0042), with a bound of 0.025 (6 SE).

const PAIRS_AXIS: u64 = 200;
const PAIRS_DIAGONAL: u64 = 150;

fn axis_lattice() -> GridGeometry {
    GridGeometry::new(400.0, 300.0, 2.5).expect("valid lattice")
}

fn diagonal_lattice() -> GridGeometry {
    let step = 5.0 / std::f64::consts::SQRT_2;
    GridGeometry::new(120.0 * step, 100.0 * step, step).expect("valid lattice")
}

/// Pools `pairs` pairs of fields and checks the correlation at 5, 10, 20 and
/// 40 m along both `directions`, unit lattice offsets that span
/// `metres_per_offset` each. Returns the moments at lag 0.
fn assert_correlations(
    lattice: GridGeometry,
    run_seed: u64,
    pairs: u64,
    directions: [(&str, (i64, i64)); 2],
    metres_per_offset: f64,
) -> Moments {
    let distances = [5.0, 10.0, 20.0, 40.0];
    let generator = ShadowingGenerator::new(lattice, STD_DB, DECORRELATION_M).expect("torus");
    let mut offsets = vec![(0, 0)];
    for (_, (di, dj)) in directions {
        for d in distances {
            let k = (d / metres_per_offset).round();
            assert!(
                (k * metres_per_offset - d).abs() < 1e-9,
                "{d} m is on the lattice"
            );
            offsets.push((k as i64 * di, k as i64 * dj));
        }
    }
    let m = pooled(&generator, run_seed, pairs, &offsets);
    for (n, (direction, _)) in directions.iter().enumerate() {
        for (l, &d) in distances.iter().enumerate() {
            let r = m[1 + n * distances.len() + l].correlation();
            let expect = (-d / DECORRELATION_M).exp();
            assert!(
                (r - expect).abs() < 0.02,
                "{d} m {direction}: {r} vs {expect}"
            );
        }
    }
    m[0]
}

#[test]
fn std_and_axis_correlations_match_the_model() {
    let axes = [("along x", (1, 0)), ("along y", (0, 1))];
    let lag0 = assert_correlations(axis_lattice(), 1, PAIRS_AXIS, axes, 2.5);
    let std = lag0.std();
    assert!((std / STD_DB - 1.0).abs() < 0.03, "std {std} dB");
}

#[test]
fn diagonal_correlations_match_the_model() {
    // The lattice step makes a diagonal offset of one cell exactly 5 m.
    let diagonals = [
        ("on the rising diagonal", (1, 1)),
        ("on the falling diagonal", (1, -1)),
    ];
    assert_correlations(diagonal_lattice(), 2, PAIRS_DIAGONAL, diagonals, 5.0);
}

#[test]
fn halves_of_a_pair_and_successive_pairs_are_independent() {
    let mut halves = Moments::default();
    let mut successive = Moments::default();
    for (lattice, pairs) in [
        (axis_lattice(), PAIRS_AXIS),
        (diagonal_lattice(), PAIRS_DIAGONAL),
    ] {
        let generator = ShadowingGenerator::new(lattice, STD_DB, DECORRELATION_M).expect("torus");
        let mut previous: Option<ShadowingField> = None;
        for pair in 0..pairs {
            let [re, im] = generator.field_pair(3, pair);
            halves.add(&re, &im, (0, 0));
            if let Some(p) = &previous {
                successive.add(p, &im, (0, 0));
            }
            previous = Some(re);
        }
    }
    for (what, m) in [("halves", halves), ("successive pairs", successive)] {
        let r = m.correlation();
        assert!(r.abs() < 0.025, "{what}: correlation {r}");
    }
}
