//! Shadowing fields with the exact covariance σ²·exp(-d/d_cor) between cell
//! centres, by circulant embedding.
//!
//! The lattice is embedded in a torus of `Mx x My` cells. The covariance
//! between torus cells at wrapped offsets (dx, dy) is c(dx, dy) =
//! σ²·exp(-Δ·√(dx² + dy²)/d_cor), which for `M >= 2(n - 1)` is the target for
//! every pair of lattice cells. That matrix is block circulant, so the 2-D DFT
//! diagonalises it: its eigenvalues λ are the DFT of c. When none is
//! negative, Y = DFT(√(λ/N)·Z) with complex white noise Z (N = Mx·My) has
//! real and imaginary parts that are two independent Gaussian fields with
//! exactly that covariance; restricted to the lattice, they are two trials.

use crate::error::check;
use crate::limits::check_shadowing;
use crate::normal::normal_pair;
use crate::{RadioConfig, RadioError};
use nav_core::seed::{Stream, mix64, stream_seed};
use nav_core::{Cell, DVec2, GridGeometry, raster};
use rand_core::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
// The scalar planner, not the SIMD one: the SIMD planner picks AVX, SSE or
// NEON kernels at run time, whose round-off differs, so the same seed would
// give different fields on different CPUs. The scalar kernels cost about
// 0.7 ms more per pair of 100 x 100 fields.
use rustfft::{Fft, FftPlannerScalar};
use std::sync::Arc;

/// The largest torus the search tries, in cells (64 MiB of complex numbers).
pub const MAX_TORUS_CELLS: usize = 1 << 22;

/// The most negative eigenvalue mass (relative to σ², summed over all
/// eigenvalues of the normalised spectrum) that is taken for round-off and
/// clipped to zero. Clipping changes every covariance of the embedded field
/// by at most this much times σ² (see
/// [`ShadowingGenerator::covariance_error_bound_db2`]), far below anything a
/// simulation could detect; a torus too small for the covariance has negative
/// eigenvalues orders of magnitude larger.
pub const NEGATIVE_MASS_TOLERANCE: f64 = 1e-9;

/// One shadowing draw ξ in dB at every cell centre of a lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowingField {
    geometry: GridGeometry,
    values_db: Vec<f64>,
}

impl ShadowingField {
    /// No shadowing at all (`--no-shadowing`).
    pub fn zero(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            values_db: vec![0.0; geometry.len()],
        }
    }

    /// A field given cell by cell, indexed by [`GridGeometry::index`].
    pub fn from_values(geometry: GridGeometry, values_db: Vec<f64>) -> Result<Self, RadioError> {
        if values_db.len() != geometry.len() {
            return Err(RadioError::WrongLength {
                expected: geometry.len(),
                got: values_db.len(),
            });
        }
        if let Some(&v) = values_db.iter().find(|v| !v.is_finite()) {
            check("shadowing value (dB)", v, false, "finite")?;
        }
        Ok(Self {
            geometry,
            values_db,
        })
    }

    /// The lattice the field is drawn on.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// ξ in dB per cell, indexed by [`GridGeometry::index`].
    pub fn values_db(&self) -> &[f64] {
        &self.values_db
    }

    /// ξ at a cell centre.
    pub fn at_cell(&self, c: Cell) -> f64 {
        self.values_db[self.geometry.index(c)]
    }

    /// ξ at a continuous position: bilinear in the four nearest centres,
    /// clamped at the border (docs/model.md §1).
    pub fn at(&self, p: DVec2) -> f64 {
        raster::bilinear(&self.geometry, &self.values_db, p)
    }
}

/// Draws the shadowing fields of the trials of a run on one lattice.
///
/// The spectrum depends only on the lattice, σ and d_cor, so it is computed
/// once here and every trial costs one noise draw and one 2-D FFT (shared by
/// two trials).
///
/// Trials come in pairs (2m, 2m + 1): the real part of the complex white
/// noise of pair m is drawn from trial 2m's shadowing seed and the imaginary
/// part from trial 2m + 1's, and the two halves of one FFT are the two
/// fields. Either way of asking ([`field`](Self::field) or
/// [`field_pair`](Self::field_pair)) gives the same field for a trial.
///
/// Drawing takes `&self` and allocates its own buffers, so one generator
/// serves the trials of all threads.
pub struct ShadowingGenerator {
    geometry: GridGeometry,
    std_db: f64,
    decorrelation_m: f64,
    torus: (usize, usize),
    /// σ·√(λ/N) per torus cell, y outer and x inner.
    amplitude: Vec<f64>,
    negative_mass: f64,
    fft_x: Arc<dyn Fft<f64>>,
    fft_y: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for ShadowingGenerator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShadowingGenerator")
            .field("geometry", &self.geometry)
            .field("std_db", &self.std_db)
            .field("decorrelation_m", &self.decorrelation_m)
            .field("torus", &self.torus)
            .field("negative_mass", &self.negative_mass)
            .finish_non_exhaustive()
    }
}

/// Whether n has no prime factor other than 2, 3 and 5: the sizes rustfft
/// handles with its fastest butterflies.
fn is_smooth(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

fn smooth_at_least(n: usize) -> usize {
    (n.max(1)..).find(|&m| is_smooth(m)).unwrap_or(usize::MAX)
}

/// What the torus search carries from one size to the next: the FFT
/// plans, and the unit-variance covariance exp(-k·|(dx, dy)|) at the
/// wrapped offsets of every size so far (the same values on every torus
/// that holds the offset, so each is computed once for the whole search).
struct Embedding {
    planner: FftPlannerScalar<f64>,
    /// The grid step over d_cor.
    k: f64,
    /// Offsets dx 0..width and dy 0..height, dy outer.
    width: usize,
    height: usize,
    covariance: Vec<f64>,
}

impl Embedding {
    fn new(geometry: &GridGeometry, decorrelation_m: f64) -> Self {
        Self {
            planner: FftPlannerScalar::new(),
            k: geometry.step_m() / decorrelation_m,
            width: 0,
            height: 0,
            covariance: Vec::new(),
        }
    }

    /// Makes the covariance cover offsets 0..width x 0..height.
    fn cover(&mut self, width: usize, height: usize) {
        let (w, h) = (width.max(self.width), height.max(self.height));
        if (w, h) == (self.width, self.height) {
            return;
        }
        let (old, ow, oh, k) = (&self.covariance, self.width, self.height, self.k);
        self.covariance = (0..w * h)
            .into_par_iter()
            .with_min_len(4096)
            .map(|at| {
                let (dx, dy) = (at % w, at / w);
                if dx < ow && dy < oh {
                    old[dy * ow + dx]
                } else {
                    (-k * (dx as f64).hypot(dy as f64)).exp()
                }
            })
            .collect();
        (self.width, self.height) = (w, h);
    }

    /// The spectrum of the covariance on an `mx x my` torus: eigenvalues
    /// divided by N, y outer. They are real (c is even in both axes), so
    /// the imaginary parts, pure round-off, are dropped.
    #[cfg(test)]
    fn spectrum(&mut self, torus: (usize, usize)) -> Vec<f64> {
        let mut transform = self.transform(torus);
        self.transform_columns(&mut transform, torus.0);
        transform.spectrum()
    }

    /// [`Transform::screened_negative_mass`] of the `mx x my` torus.
    #[cfg(test)]
    fn screened_negative_mass(&mut self, torus: (usize, usize)) -> f64 {
        let mut transform = self.transform(torus);
        self.transform_columns(&mut transform, torus.0 / 2 + 1);
        transform.screened_negative_mass()
    }

    /// The first half of the 2-D DFT of the covariance on an `mx x my`
    /// torus, no column transformed yet.
    fn transform(&mut self, (mx, my): (usize, usize)) -> Transform {
        let wrap = |i: usize, m: usize| i.min(m - i);
        // c depends on the wrapped offsets only, 0..=m/2 per axis.
        self.cover(mx / 2 + 1, my / 2 + 1);
        let fx = self.planner.plan_fft_forward(mx);
        let (covariance, width) = (&self.covariance, self.width);
        // Rows j and my - j hold the same values, so their transforms are
        // the same bits: each is computed once, for the wrapped offsets
        // 0..=my/2, and column i's row j is read at row wrap(j).
        let rows = rows_then_columns(&*fx, mx, my / 2 + 1, mx, |dy, row| {
            for (i, z) in row.iter_mut().enumerate() {
                *z = Complex::new(covariance[dy * width + wrap(i, mx)], 0.0);
            }
        });
        Transform {
            torus: (mx, my),
            rows,
            columns: Vec::new(),
        }
    }

    /// Transforms the columns of `t` up to column `upto` (exclusive); each
    /// column is the same bits however many are done at once.
    fn transform_columns(&mut self, t: &mut Transform, upto: usize) {
        let (mx, my) = t.torus;
        let (from, upto) = (t.columns.len() / my.max(1), upto.min(mx));
        if upto <= from {
            return;
        }
        let wrap = |i: usize, m: usize| i.min(m - i);
        let half = my / 2 + 1;
        let fy = self.planner.plan_fft_forward(my);
        let mut columns = vec![Complex::default(); (upto - from) * my];
        columns
            .par_chunks_mut(my)
            .zip(t.rows[from * half..upto * half].par_chunks(half))
            .for_each(|(column, rows)| {
                for (j, z) in column.iter_mut().enumerate() {
                    *z = rows[wrap(j, my)];
                }
            });
        fft_rows(&*fy, &mut columns);
        t.columns.extend_from_slice(&columns);
    }
}

/// One torus size's 2-D DFT of the covariance, column by column.
struct Transform {
    torus: (usize, usize),
    /// The distinct rows transformed, column by column (my/2 + 1 values each).
    rows: Vec<Complex<f64>>,
    /// The columns transformed so far, from column 0 (my values each).
    columns: Vec<Complex<f64>>,
}

impl Transform {
    /// The spectrum (eigenvalues divided by N, y outer), once every column
    /// is transformed. They are real (c is even in both axes), so the
    /// imaginary parts, pure round-off, are dropped.
    fn spectrum(&self) -> Vec<f64> {
        let (mx, my) = self.torus;
        debug_assert_eq!(self.columns.len(), mx * my, "every column transformed");
        let n = (mx * my) as f64;
        let mut spectrum = vec![0.0; mx * my];
        spectrum
            .par_chunks_mut(mx)
            .enumerate()
            .for_each(|(j, row)| {
                for (i, m) in row.iter_mut().enumerate() {
                    *m = self.columns[i * my + j].re / n;
                }
            });
        spectrum
    }

    /// The negative mass of [`Transform::spectrum`] to within
    /// [`SCREEN_MARGIN`], from columns 0..=mx/2 alone (transformed first):
    /// column mx - i equals column i but for round-off (c is even in x), so
    /// each of the others counts twice. Half the column transforms, for the
    /// sizes the torus search rejects.
    fn screened_negative_mass(&self) -> f64 {
        let (mx, my) = self.torus;
        let n = (mx * my) as f64;
        (self.columns.chunks_exact(my).take(mx / 2 + 1))
            .enumerate()
            .map(|(i, column)| {
                let weight = if i == 0 || 2 * i == mx { 1.0 } else { 2.0 };
                weight * column.iter().map(|z| (-z.re / n).max(0.0)).sum::<f64>()
            })
            .sum()
    }
}

/// How far [`Transform::screened_negative_mass`] may be from the negative
/// mass of the full spectrum: a size screened within this of the tolerance
/// is decided on the full spectrum. The two differ by the round-off of the
/// mirrored columns, below 10^-20 per eigenvalue over N (each below 1 in
/// magnitude, their sum being 1), so below 10^-13 on the largest torus.
const SCREEN_MARGIN: f64 = 1e-12;

/// The first half of a 2-D DFT and the turn between its halves: the rows
/// j = 0..my of an `mx`-wide y-outer array, each filled by `row(j, out)`,
/// transformed by `fx`, and the first `keep` columns of the result returned
/// column by column (`my` values each) for the column pass. Rows go in bands
/// on rayon's threads, each filled, transformed and turned while it is in
/// cache, so the whole array (tens of MB on a big hall's torus) is never
/// held; every row is transformed by the same plan, to the same bits as a
/// transform of the whole array.
fn rows_then_columns(
    fx: &dyn Fft<f64>,
    mx: usize,
    my: usize,
    keep: usize,
    row: impl Fn(usize, &mut [Complex<f64>]) + Sync,
) -> Vec<Complex<f64>> {
    // Bands of at least 64 K values: smaller ones would not pay for a task.
    let band = (65_536 / mx.max(1)).max(1);
    let rows_of = |b: usize| band.min(my - b * band);
    let blocks: Vec<Vec<Complex<f64>>> = (0..my.div_ceil(band))
        .into_par_iter()
        .map(|b| {
            let rows = rows_of(b);
            let mut buf = vec![Complex::default(); rows * mx];
            for (r, out) in buf.chunks_exact_mut(mx).enumerate() {
                row(b * band + r, out);
            }
            let mut scratch = vec![Complex::default(); fx.get_inplace_scratch_len()];
            fx.process_with_scratch(&mut buf, &mut scratch);
            let mut block = Vec::with_capacity(keep * rows);
            for i in 0..keep {
                block.extend((0..rows).map(|r| buf[r * mx + i]));
            }
            block
        })
        .collect();
    let mut columns = vec![Complex::default(); keep * my];
    columns
        .par_chunks_mut(my.max(1))
        .enumerate()
        .for_each(|(i, column)| {
            for (b, block) in blocks.iter().enumerate() {
                let rows = rows_of(b);
                column[b * band..][..rows].copy_from_slice(&block[i * rows..][..rows]);
            }
        });
    columns
}

/// In-place 2-D forward DFT of a y-outer array: the reference the banded
/// passes are checked against.
#[cfg(test)]
fn fft_2d(planner: &mut FftPlannerScalar<f64>, data: &mut [Complex<f64>], mx: usize, my: usize) {
    let fx = planner.plan_fft_forward(mx);
    let fy = planner.plan_fft_forward(my);
    fft_rows(&*fx, data);
    let mut columns: Vec<Complex<f64>> = (0..mx)
        .flat_map(|i| data[i..].iter().step_by(mx).copied())
        .collect();
    fft_rows(&*fy, &mut columns);
    for (i, column) in columns.chunks_exact(my).enumerate() {
        for (j, z) in column.iter().enumerate() {
            data[j * mx + i] = *z;
        }
    }
}

/// The DFT of every row of `data` (rows of `fft.len()` values), in place.
/// Rows are independent: they are transformed in bands on rayon's threads,
/// each row by the same plan and so to the same bits as in one pass.
fn fft_rows(fft: &dyn Fft<f64>, data: &mut [Complex<f64>]) {
    let len = fft.len().max(1);
    // Bands of at least 64 K values: smaller ones would not pay for a task.
    let band = len * (65_536 / len).max(1);
    data.par_chunks_mut(band).for_each(|rows| {
        let mut scratch = vec![Complex::default(); fft.get_inplace_scratch_len()];
        fft.process_with_scratch(rows, &mut scratch);
    });
}

/// The negative part of a normalised spectrum: Σ max(0, -μ).
fn negative_mass(spectrum: &[f64]) -> f64 {
    spectrum.iter().map(|&m| (-m).max(0.0)).sum()
}

impl ShadowingGenerator {
    /// Searches the torus and computes the spectrum.
    ///
    /// The torus is the first of a sequence of `Mx x My` sizes (products of
    /// 2, 3 and 5, at least `2(n - 1)` per axis) whose spectrum has a negative
    /// mass of at most [`NEGATIVE_MASS_TOLERANCE`]; the sequence grows the
    /// axis with the smaller padding beyond `2(n - 1)` first, so both axes get
    /// about the same padding in metres. Fails with
    /// [`RadioError::TorusSearchFailed`] if none up to [`MAX_TORUS_CELLS`]
    /// cells qualifies (a decorrelation distance far larger than the area).
    pub fn new(
        geometry: GridGeometry,
        std_db: f64,
        decorrelation_m: f64,
    ) -> Result<Self, RadioError> {
        Self::with_max_torus_cells(geometry, std_db, decorrelation_m, MAX_TORUS_CELLS)
    }

    fn with_max_torus_cells(
        geometry: GridGeometry,
        std_db: f64,
        decorrelation_m: f64,
        max_cells: usize,
    ) -> Result<Self, RadioError> {
        check_shadowing(std_db, decorrelation_m)?;
        let (nx, ny) = (geometry.nx() as usize, geometry.ny() as usize);
        let minimum = |n: usize| (2 * n.saturating_sub(1)).max(1);
        let (min_x, min_y) = (minimum(nx), minimum(ny));
        let mut embedding = Embedding::new(&geometry, decorrelation_m);
        let mut torus = (smooth_at_least(min_x), smooth_at_least(min_y));
        let (spectrum, negative) = loop {
            if torus.0.saturating_mul(torus.1) > max_cells {
                return Err(RadioError::TorusSearchFailed {
                    nx: geometry.nx(),
                    ny: geometry.ny(),
                    decorrelation_m,
                    max_cells,
                });
            }
            // Most sizes are rejected by far: screened first on half the
            // columns, a size is decided on its full spectrum only when it
            // may pass, so the search takes the same size as on full
            // spectra alone.
            let mut transform = embedding.transform(torus);
            embedding.transform_columns(&mut transform, torus.0 / 2 + 1);
            if transform.screened_negative_mass() <= NEGATIVE_MASS_TOLERANCE + SCREEN_MARGIN {
                embedding.transform_columns(&mut transform, torus.0);
                let spectrum = transform.spectrum();
                let negative = negative_mass(&spectrum);
                if negative <= NEGATIVE_MASS_TOLERANCE {
                    break (spectrum, negative);
                }
            }
            // A single row or column needs no padding across it: the
            // covariance there is 1-D, which embeds at the minimum size.
            let grow_x = nx > 1 && (ny == 1 || torus.0 - min_x <= torus.1 - min_y);
            if grow_x {
                torus.0 = smooth_at_least(torus.0 + 1);
            } else {
                torus.1 = smooth_at_least(torus.1 + 1);
            }
        };
        // In place: the spectrum is not needed once scaled.
        let amplitude = spectrum
            .into_iter()
            .map(|m| std_db * m.max(0.0).sqrt())
            .collect();
        Ok(Self {
            geometry,
            std_db,
            decorrelation_m,
            torus,
            amplitude,
            negative_mass: negative,
            fft_x: embedding.planner.plan_fft_forward(torus.0),
            fft_y: embedding.planner.plan_fft_forward(torus.1),
        })
    }

    /// The generator for a configuration's shadowing std and decorrelation.
    pub fn for_config(config: &RadioConfig, geometry: GridGeometry) -> Result<Self, RadioError> {
        Self::new(geometry, config.shadowing_std_db, config.decorrelation_m)
    }

    /// The lattice the fields are drawn on.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// σ, the standard deviation of ξ, dB.
    pub fn std_db(&self) -> f64 {
        self.std_db
    }

    /// d_cor, the decorrelation distance, m.
    pub fn decorrelation_m(&self) -> f64 {
        self.decorrelation_m
    }

    /// The torus the lattice is embedded in, (Mx, My) cells.
    pub fn torus_size(&self) -> (usize, usize) {
        self.torus
    }

    /// The largest difference, in dB², between any covariance of the
    /// generated fields and σ²·exp(-d/d_cor): the eigenvalues clipped to zero
    /// change every entry of the circulant covariance by at most the sum of
    /// their magnitudes over N.
    pub fn covariance_error_bound_db2(&self) -> f64 {
        self.negative_mass * self.std_db * self.std_db
    }

    /// Which pair a trial belongs to, and which half of it it is (0: the real
    /// part, 1: the imaginary part).
    pub const fn pair_of(trial: u64) -> (u64, usize) {
        (trial >> 1, (trial & 1) as usize)
    }

    /// The shadowing field of trial `trial` of a run seeded `run_seed`: a pure
    /// function of the lattice, σ, d_cor, `run_seed` and `trial`.
    ///
    /// It costs as much as [`field_pair`](Self::field_pair), whose other half
    /// it drops; a simulation running both trials of a pair should ask for
    /// the pair.
    pub fn field(&self, run_seed: u64, trial: u64) -> ShadowingField {
        let (pair, half) = Self::pair_of(trial);
        let [re, im] = self.field_pair(run_seed, pair);
        if half == 0 { re } else { im }
    }

    /// The fields of trials 2·`pair` and 2·`pair` + 1 (`pair` is taken
    /// modulo 2^63, as trial numbers are u64).
    pub fn field_pair(&self, run_seed: u64, pair: u64) -> [ShadowingField; 2] {
        self.station_field_pair(run_seed, pair, 0)
    }

    /// The field of base station `station` in trial `trial`: station 0's is
    /// [`field`](Self::field), every other station's comes from a seed
    /// stream of its own ([`station_seed`]), so the fields of different
    /// stations are independent (docs/model.md §1, "Several base stations").
    pub fn station_field(&self, run_seed: u64, trial: u64, station: u32) -> ShadowingField {
        let (pair, half) = Self::pair_of(trial);
        let [re, im] = self.station_field_pair(run_seed, pair, station);
        if half == 0 { re } else { im }
    }

    /// [`field_pair`](Self::field_pair) for base station `station`.
    pub fn station_field_pair(
        &self,
        run_seed: u64,
        pair: u64,
        station: u32,
    ) -> [ShadowingField; 2] {
        let first = pair << 1;
        self.pair_from_seeds(
            station_seed(run_seed, first, station),
            station_seed(run_seed, first | 1, station),
        )
    }

    /// The Gaussian fields behind base station `station`'s LOS state in
    /// trials 2·`pair` and 2·`pair` + 1 ([`los_seed`]); a generator of unit
    /// std and the state's correlation distance draws them (docs/model.md
    /// §1, "LOS probability").
    pub fn los_field_pair(&self, run_seed: u64, pair: u64, station: u32) -> [ShadowingField; 2] {
        let first = pair << 1;
        self.pair_from_seeds(
            los_seed(run_seed, first, station),
            los_seed(run_seed, first | 1, station),
        )
    }

    /// [`los_field_pair`](Self::los_field_pair) for one trial.
    pub fn los_field(&self, run_seed: u64, trial: u64, station: u32) -> ShadowingField {
        let (pair, half) = Self::pair_of(trial);
        let [re, im] = self.los_field_pair(run_seed, pair, station);
        if half == 0 { re } else { im }
    }

    /// The two fields of the noise drawn from `re` (real part) and `im`.
    fn pair_from_seeds(&self, re: u64, im: u64) -> [ShadowingField; 2] {
        // Normal draws come two at a time; an odd torus drops the last half
        // pair. The two streams are independent, so they are drawn at once.
        let n = self.amplitude.len();
        let draw = |seed: u64| {
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            let mut out = Vec::with_capacity(n + 1);
            for _ in 0..n.div_ceil(2) {
                let (a, b) = normal_pair(&mut rng);
                out.extend([a, b]);
            }
            out
        };
        let (res, ims) = rayon::join(|| draw(re), || draw(im));
        self.transform(&res, &ims)
    }

    /// The lattice part of the 2-D DFT of the scaled noise (real parts
    /// `res`, imaginary parts `ims`), split into its real and imaginary parts.
    fn transform(&self, res: &[f64], ims: &[f64]) -> [ShadowingField; 2] {
        let (mx, my) = self.torus;
        let (nx, ny) = (self.geometry.nx() as usize, self.geometry.ny() as usize);
        // Rows first, then only the nx columns the lattice covers: the other
        // Mx - nx columns of the torus are never looked at.
        let mut columns = rows_then_columns(&*self.fft_x, mx, my, nx, |j, row| {
            let at = j * mx;
            let scaled = res[at..at + mx]
                .iter()
                .zip(&ims[at..at + mx])
                .zip(&self.amplitude[at..at + mx]);
            for (z, ((&a, &b), &amp)) in row.iter_mut().zip(scaled) {
                *z = Complex::new(a, b) * amp;
            }
        });
        fft_rows(&*self.fft_y, &mut columns);
        let mut re = Vec::with_capacity(nx * ny);
        let mut im = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let z = columns[i * my + j];
                re.push(z.re);
                im.push(z.im);
            }
        }
        [re, im].map(|values_db| ShadowingField {
            geometry: self.geometry,
            values_db,
        })
    }
}

/// The seed of base station `station`'s shadowing in trial `trial`: station
/// 0 keeps the trial's shadowing stream (so a single-BS run draws what it
/// always drew), station b > 0 mixes that seed with a tag of its own, a
/// stream no other draw of the trial uses.
pub fn station_seed(run_seed: u64, trial: u64, station: u32) -> u64 {
    let seed = stream_seed(run_seed, trial, Stream::Shadowing);
    if station == 0 {
        seed
    } else {
        mix64(seed ^ mix64(STATION_TAG | u64::from(station)))
    }
}

/// The seed of the Gaussian field behind base station `station`'s LOS state
/// in trial `trial`: the trial's shadowing seed mixed with a tag of its own,
/// so the state is independent of the shadowing and of the other stations.
pub fn los_seed(run_seed: u64, trial: u64, station: u32) -> u64 {
    let seed = stream_seed(run_seed, trial, Stream::Shadowing);
    mix64(seed ^ mix64(LOS_TAG | u64::from(station)))
}

/// Distinguishes the stations' streams from every [`Stream`] id (which are
/// below 2^32).
const STATION_TAG: u64 = 0x5354_4154 << 32;

/// Distinguishes the LOS streams from the stations' and every [`Stream`].
const LOS_TAG: u64 = 0x4C4F_5321 << 32;

/// The shadowing field of trial `trial` of a run seeded `run_seed`, from
/// scratch: what `qosnav radio-map --seed S --trial K` needs. A simulation
/// drawing many trials keeps one [`ShadowingGenerator`] instead.
pub fn trial_field(
    geometry: GridGeometry,
    std_db: f64,
    decorrelation_m: f64,
    run_seed: u64,
    trial: u64,
) -> Result<ShadowingField, RadioError> {
    Ok(ShadowingGenerator::new(geometry, std_db, decorrelation_m)?.field(run_seed, trial))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> GridGeometry {
        GridGeometry::new(50.0, 50.0, 0.5).unwrap()
    }

    /// The covariance of the generated field at every torus offset: the DFT
    /// of the clipped spectrum (which is even, so forward and inverse agree).
    fn embedded_covariance(g: &ShadowingGenerator) -> Vec<f64> {
        let (mx, my) = g.torus;
        let mut c: Vec<Complex<f64>> = g
            .amplitude
            .iter()
            .map(|a| Complex::new(a * a, 0.0))
            .collect();
        fft_2d(&mut FftPlannerScalar::new(), &mut c, mx, my);
        c.iter().map(|z| z.re).collect()
    }

    /// Checks, lag by lag, that the field's covariance between any two cell
    /// centres is σ²·exp(-d/d_cor), with d from the lattice's own centres.
    fn assert_exact_covariance(g: &ShadowingGenerator) {
        let geo = g.geometry;
        let cov = embedded_covariance(g);
        let origin = geo.centre(Cell::new(0, 0));
        let s2 = g.std_db * g.std_db;
        let mut worst: f64 = 0.0;
        for dj in 0..geo.ny() {
            for di in 0..geo.nx() {
                let d = geo.centre(Cell::new(di, dj)).distance(origin);
                let target = s2 * (-d / g.decorrelation_m).exp();
                let got = cov[dj as usize * g.torus.0 + di as usize];
                worst = worst.max((got - target).abs());
            }
        }
        assert!(worst < 1e-10 * s2, "worst covariance error {worst}");
        assert!(g.covariance_error_bound_db2() <= NEGATIVE_MASS_TOLERANCE * s2);
    }

    #[test]
    fn paper_lattice_embeds_exactly_on_375_squared() {
        let g = ShadowingGenerator::new(paper(), 5.9, 20.0).unwrap();
        assert_eq!(g.torus_size(), (375, 375));
        assert_exact_covariance(&g);
        // The sizes just before it in the search do have negative
        // eigenvalues, far above the round-off tolerance.
        let mut embedding = Embedding::new(&paper(), 20.0);
        for torus in [(200, 200), (375, 360), (360, 375)] {
            let spectrum = embedding.spectrum(torus);
            assert!(
                negative_mass(&spectrum) > 1e3 * NEGATIVE_MASS_TOLERANCE,
                "{torus:?}"
            );
        }
    }

    #[test]
    fn the_screen_is_within_its_margin_of_the_full_spectrum() {
        let lattices = [
            (
                paper(),
                20.0,
                [(200, 200), (375, 360), (375, 375), (243, 250)],
            ),
            (
                GridGeometry::new(7.0, 3.0, 1.0).unwrap(),
                2.0,
                [(12, 4), (15, 5), (16, 6), (13, 7)],
            ),
        ];
        for (geo, d, tori) in lattices {
            // One embedding through growing and shrinking sizes, as the
            // search uses it, against a fresh one per size.
            let mut embedding = Embedding::new(&geo, d);
            for torus in tori {
                let full = negative_mass(&Embedding::new(&geo, d).spectrum(torus));
                assert_eq!(
                    embedding.spectrum(torus),
                    Embedding::new(&geo, d).spectrum(torus)
                );
                let screened = embedding.screened_negative_mass(torus);
                assert!(
                    (full - screened).abs() <= SCREEN_MARGIN / 1e3,
                    "{torus:?}: {full} vs {screened}"
                );
            }
        }
    }

    #[test]
    fn non_square_and_degenerate_lattices_embed_exactly() {
        for (w, h, step, d) in [
            (50.0, 30.0, 0.5, 20.0),
            (7.0, 3.0, 1.0, 2.0),
            (20.0, 0.5, 0.5, 20.0),
            (0.5, 20.0, 0.5, 20.0),
            (1.0, 1.0, 1.0, 20.0),
        ] {
            let geo = GridGeometry::new(w, h, step).unwrap();
            let g = ShadowingGenerator::new(geo, 2.0, d).unwrap();
            let (mx, my) = g.torus_size();
            assert!(mx >= 2 * (geo.nx() as usize - 1) && my >= 2 * (geo.ny() as usize - 1));
            assert_exact_covariance(&g);
            let f = g.field(9, 4);
            assert_eq!(f.values_db().len(), geo.len());
            assert!(f.values_db().iter().all(|v| v.is_finite()));
        }
    }

    /// The banded row pass and turn, then the column pass, give the columns
    /// of the whole-array 2-D DFT bit for bit: several bands, the last one
    /// short, every column kept or only the first few.
    #[test]
    fn banded_passes_equal_the_whole_array_transform() {
        let (mx, my) = (30, 4500);
        let input = |i: usize, j: usize| {
            let k = (j * mx + i) as f64;
            Complex::new((k * 0.37).sin(), (k * 0.011).cos())
        };
        let mut planner = FftPlannerScalar::new();
        let mut whole: Vec<Complex<f64>> = (0..mx * my).map(|k| input(k % mx, k / mx)).collect();
        fft_2d(&mut planner, &mut whole, mx, my);
        let (fx, fy) = (planner.plan_fft_forward(mx), planner.plan_fft_forward(my));
        for keep in [mx, 7] {
            let mut columns = rows_then_columns(&*fx, mx, my, keep, |j, row| {
                for (i, z) in row.iter_mut().enumerate() {
                    *z = input(i, j);
                }
            });
            fft_rows(&*fy, &mut columns);
            for i in 0..keep {
                for j in 0..my {
                    let (got, want) = (columns[i * my + j], whole[j * mx + i]);
                    assert_eq!(
                        (got.re.to_bits(), got.im.to_bits()),
                        (want.re.to_bits(), want.im.to_bits()),
                        "column {i}, row {j}"
                    );
                }
            }
        }
    }

    #[test]
    fn transform_is_the_2d_dft_restricted_to_the_lattice() {
        let geo = GridGeometry::new(3.0, 4.0, 1.0).unwrap();
        let g = ShadowingGenerator::new(geo, 1.0, 1.5).unwrap();
        let (mx, my) = g.torus;
        // Arbitrary but distinct complex inputs, scaled as the noise is.
        let res: Vec<f64> = (0..mx * my).map(|k| (k as f64 * 0.37).sin()).collect();
        let ims: Vec<f64> = (0..mx * my).map(|k| (k as f64 * 0.11).cos()).collect();
        let noise: Vec<Complex<f64>> = (0..mx * my)
            .map(|k| Complex::new(res[k], ims[k]) * g.amplitude[k])
            .collect();
        let [re, im] = g.transform(&res, &ims);
        let tau = std::f64::consts::TAU;
        for j in 0..geo.ny() as usize {
            for i in 0..geo.nx() as usize {
                let mut sum = Complex::new(0.0, 0.0);
                for l in 0..my {
                    for k in 0..mx {
                        let phase =
                            -tau * ((k * i) as f64 / mx as f64 + (l * j) as f64 / my as f64);
                        sum += noise[l * mx + k] * Complex::from_polar(1.0, phase);
                    }
                }
                let c = Cell::new(i as u32, j as u32);
                assert!((re.at_cell(c) - sum.re).abs() < 1e-12);
                assert!((im.at_cell(c) - sum.im).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_trial_is_a_pure_function_of_seed_and_trial() {
        let g = ShadowingGenerator::new(paper(), 5.9, 20.0).unwrap();
        let a = g.field(42, 7);
        assert_eq!(a, g.field(42, 7));
        // The same trial from a generator built afresh, and from the pair.
        assert_eq!(a, trial_field(paper(), 5.9, 20.0, 42, 7).unwrap());
        let [p6, p7] = g.field_pair(42, 3);
        assert_eq!(a, p7);
        assert_eq!(g.field(42, 6), p6);
        // Other trials, halves and run seeds differ everywhere.
        for other in [p6, g.field(42, 8), g.field(43, 7)] {
            let same = a
                .values_db()
                .iter()
                .zip(other.values_db())
                .filter(|(x, y)| x == y)
                .count();
            assert_eq!(same, 0);
        }
        assert_eq!(ShadowingGenerator::pair_of(7), (3, 1));
        assert_eq!(ShadowingGenerator::pair_of(u64::MAX), (u64::MAX >> 1, 1));
    }

    #[test]
    fn stations_draw_their_own_fields() {
        let g = ShadowingGenerator::new(paper(), 5.9, 20.0).unwrap();
        // Station 0 is the trial's field of a single-BS run.
        assert_eq!(g.station_field(42, 7, 0), g.field(42, 7));
        assert_eq!(
            station_seed(42, 7, 0),
            stream_seed(42, 7, Stream::Shadowing)
        );
        let [a, b] = g.station_field_pair(42, 3, 2);
        assert_eq!(b, g.station_field(42, 7, 2));
        assert_eq!(a, g.station_field(42, 6, 2));
        // Other stations differ from it and from each other everywhere.
        let fields: Vec<_> = (0..4).map(|s| g.station_field(42, 7, s)).collect();
        for x in 0..4 {
            for y in x + 1..4 {
                let same = (fields[x].values_db().iter())
                    .zip(fields[y].values_db())
                    .filter(|(p, q)| p == q)
                    .count();
                assert_eq!(same, 0, "stations {x} and {y}");
            }
        }
    }

    #[test]
    fn zero_std_gives_zero_shadowing() {
        let g = ShadowingGenerator::new(paper(), 0.0, 20.0).unwrap();
        assert_eq!(g.field(1, 2), ShadowingField::zero(paper()));
    }

    #[test]
    fn refuses_bad_parameters_and_too_long_correlation() {
        for (s, d) in [
            (-1.0, 20.0),
            (f64::NAN, 20.0),
            (5.9, 0.0),
            (5.9, f64::INFINITY),
        ] {
            assert!(matches!(
                ShadowingGenerator::new(paper(), s, d),
                Err(RadioError::InvalidParameter { .. })
            ));
        }
        // A correlation far longer than the lattice needs a torus far larger
        // than the lattice; the limit is lowered to keep the test fast.
        let small = GridGeometry::new(10.0, 10.0, 1.0).unwrap();
        let err = ShadowingGenerator::with_max_torus_cells(small, 5.9, 1e3, 1 << 14);
        assert!(
            matches!(err, Err(RadioError::TorusSearchFailed { .. })),
            "{err:?}"
        );
    }

    #[test]
    fn fields_given_by_value_are_checked() {
        let geo = GridGeometry::new(2.0, 1.0, 1.0).unwrap();
        assert!(ShadowingField::from_values(geo, vec![0.0]).is_err());
        assert!(ShadowingField::from_values(geo, vec![0.0, f64::NAN]).is_err());
        let f = ShadowingField::from_values(geo, vec![1.0, 3.0]).unwrap();
        assert_eq!(f.at(DVec2::new(1.0, 0.5)), 2.0);
        assert_eq!(f.at(DVec2::new(-4.0, 9.0)), 1.0);
    }

    #[test]
    fn one_generator_serves_every_thread() {
        fn shared<T: Send + Sync>() {}
        shared::<ShadowingGenerator>();
        shared::<ShadowingField>();
    }

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_at_least(0), 1);
        assert_eq!(smooth_at_least(198), 200);
        assert_eq!(smooth_at_least(361), 375);
        assert!(!is_smooth(7 * 64));
    }
}
