//! The obstacle distance sampled on a fine raster and read back bilinearly.

use nav_core::DVec2;

/// Exact distances at the nodes `(a·h, b·h)`, a = 0..=nx, b = 0..=ny, stored
/// row by row (b outer). f32 loses nothing: the distances come from parry2d
/// in f32, and half the memory keeps more of the raster in cache.
///
/// Each row and the whole raster carry one padding node more, a copy of the
/// last: a point on the far edge then reads its interval at parameter 0 with
/// no clamping of indices on the hot path.
#[derive(Clone)]
pub(crate) struct DistanceField {
    step_m: f64,
    inv_step: f64,
    /// Intervals along x and y, as floats for the range test.
    extent: DVec2,
    /// Stored nodes per row: nx + 2.
    row: usize,
    values: Vec<f32>,
}

impl std::fmt::Debug for DistanceField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The values are hundreds of thousands of numbers: show the shape only.
        f.debug_struct("DistanceField")
            .field("step_m", &self.step_m)
            .field("intervals", &self.extent)
            .finish_non_exhaustive()
    }
}

impl DistanceField {
    /// A raster of `nx` x `ny` intervals from its (nx + 1)·(ny + 1) node
    /// values, row by row.
    #[cfg(test)]
    pub(crate) fn from_values(step_m: f64, nx: usize, ny: usize, values: &[f32]) -> Self {
        debug_assert_eq!(values.len(), (nx + 1) * (ny + 1));
        let mut padded = vec![0.0; (nx + 2) * (ny + 2)];
        for (b, src) in values.chunks_exact(nx + 1).enumerate() {
            padded[b * (nx + 2)..][..nx + 1].copy_from_slice(src);
        }
        Self::from_padded(step_m, nx, ny, padded)
    }

    /// The raster from node values already laid out as stored: rows of
    /// [`DistanceField::stride`] values, b = 0..=ny, each with room for its
    /// padding node, and room for the padding row; the padding is filled
    /// here. A big hall's raster (tens of MB) is then never copied.
    pub(crate) fn from_padded(step_m: f64, nx: usize, ny: usize, mut values: Vec<f32>) -> Self {
        let row = Self::stride(nx);
        debug_assert_eq!(values.len(), row * (ny + 2));
        for b in 0..=ny {
            values[b * row + nx + 1] = values[b * row + nx];
        }
        values.copy_within(ny * row..(ny + 1) * row, (ny + 1) * row);
        Self {
            step_m,
            inv_step: 1.0 / step_m,
            extent: DVec2::new(nx as f64, ny as f64),
            row,
            values,
        }
    }

    /// Stored nodes per row of a raster of `nx` intervals.
    pub(crate) fn stride(nx: usize) -> usize {
        nx + 2
    }

    /// The bilinear interpolant at `p`, or `None` off the raster (or for NaN).
    #[inline]
    pub(crate) fn sample(&self, p: DVec2) -> Option<f64> {
        let f = p * self.inv_step;
        if !(f.x >= 0.0 && f.y >= 0.0 && f.x <= self.extent.x && f.y <= self.extent.y) {
            return None;
        }
        let (a, b) = (f.x as u32, f.y as u32);
        let (tx, ty) = (f.x - f64::from(a), f.y - f64::from(b));
        let k = b as usize * self.row + a as usize;
        let at = |k: usize| f64::from(self.values[k]);
        let (v00, v10) = (at(k), at(k + 1));
        let (v01, v11) = (at(k + self.row), at(k + self.row + 1));
        let bottom = v00 + (v10 - v00) * tx;
        let top = v01 + (v11 - v01) * tx;
        Some(bottom + (top - bottom) * ty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_nodes_and_affine_functions() {
        // Bilinear interpolation is exact on affine functions, at nodes and
        // on the borders of the raster alike.
        let f = |p: DVec2| (2.0 * p.x - 0.5 * p.y + 3.0) as f32;
        let values = (0..=4)
            .flat_map(|b| (0..=8).map(move |a| DVec2::new(f64::from(a), f64::from(b)) * 0.25))
            .map(f)
            .collect::<Vec<_>>();
        let field = DistanceField::from_values(0.25, 8, 4, &values);
        for p in [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(0.3, 0.9),
            DVec2::new(1.99, 0.01),
            DVec2::new(2.0, 0.4),
        ] {
            let v = field.sample(p).unwrap();
            assert!((v - f64::from(f(p))).abs() < 1e-5, "{p}: {v}");
        }
        assert_eq!(field.sample(DVec2::new(2.01, 0.0)), None);
        assert_eq!(field.sample(DVec2::new(-0.01, 0.0)), None);
        assert_eq!(field.sample(DVec2::new(f64::NAN, 0.0)), None);
    }
}
