//! The obstacle distance sampled on a fine raster and read back bilinearly.

use nav_core::DVec2;

/// Exact distances at the nodes `(a·h, b·h)`, a = 0..=nx, b = 0..=ny, stored
/// row by row (b outer). f32 loses nothing: the distances come from parry2d
/// in f32, and half the memory keeps more of the raster in cache.
#[derive(Clone)]
pub(crate) struct DistanceField {
    step_m: f64,
    inv_step: f64,
    /// Intervals along x and y; there is one node more on each axis.
    nx: usize,
    ny: usize,
    values: Vec<f32>,
}

impl std::fmt::Debug for DistanceField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The values are hundreds of thousands of numbers: show the shape only.
        f.debug_struct("DistanceField")
            .field("step_m", &self.step_m)
            .field("nodes", &(self.nx + 1, self.ny + 1))
            .finish_non_exhaustive()
    }
}

impl DistanceField {
    /// A raster of `nx` x `ny` intervals from its node values, row by row;
    /// `nx`, `ny` >= 1.
    pub(crate) fn from_values(step_m: f64, nx: usize, ny: usize, values: Vec<f32>) -> Self {
        debug_assert_eq!(values.len(), (nx + 1) * (ny + 1));
        Self {
            step_m,
            inv_step: 1.0 / step_m,
            nx,
            ny,
            values,
        }
    }

    /// The bilinear interpolant at `p`, or `None` off the raster (or for NaN).
    #[inline]
    pub(crate) fn sample(&self, p: DVec2) -> Option<f64> {
        let fx = p.x * self.inv_step;
        let fy = p.y * self.inv_step;
        if !(fx >= 0.0 && fy >= 0.0 && fx <= self.nx as f64 && fy <= self.ny as f64) {
            return None;
        }
        // On the far edge the last interval is used, at parameter 1.
        let a = (fx as usize).min(self.nx - 1);
        let b = (fy as usize).min(self.ny - 1);
        let (tx, ty) = (fx - a as f64, fy - b as f64);
        let row = self.nx + 1;
        let k = b * row + a;
        let at = |k: usize| f64::from(self.values[k]);
        let (v00, v10, v01, v11) = (at(k), at(k + 1), at(k + row), at(k + row + 1));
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
            .collect();
        let field = DistanceField::from_values(0.25, 8, 4, values);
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
