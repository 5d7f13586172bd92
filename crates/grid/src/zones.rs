//! Speed zones as a raster of speed factors (a Nav2 speed mask,
//! docs/model.md §2, "Speed zones").
//!
//! Pixel (a, b) covers [a·s, (a+1)·s] x [b·s, (b+1)·s] like
//! [`crate::PixelObstacles`], and holds the fraction f in (0, 1] of the AGVs'
//! speed and yaw-rate limits allowed there; 1 is no limit, and so is every
//! point off the raster.

use crate::PixelError;
use crate::pixels::check_raster;
use nav_core::{Cell, DVec2, GridGeometry};

/// Speed factors on `nx` x `ny` pixels of side `size_m`, row b = 0 at y = 0.
#[derive(Clone, PartialEq)]
pub struct SpeedZones {
    nx: usize,
    ny: usize,
    size_m: f64,
    factor: Vec<f64>,
}

impl std::fmt::Debug for SpeedZones {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpeedZones")
            .field("nx", &self.nx)
            .field("ny", &self.ny)
            .field("size_m", &self.size_m)
            .finish_non_exhaustive()
    }
}

/// Why a raster of speed factors cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ZoneError {
    #[error(transparent)]
    Raster(#[from] PixelError),
    #[error("pixel {index} has speed factor {factor}: factors lie in (0, 1]")]
    BadFactor { index: usize, factor: f64 },
}

impl SpeedZones {
    /// `factor[b·nx + a]` is pixel (a, b)'s factor.
    pub fn new(nx: usize, ny: usize, size_m: f64, factor: Vec<f64>) -> Result<Self, ZoneError> {
        check_raster(nx, ny, size_m, factor.len())?;
        if let Some(index) = factor.iter().position(|f| !(*f > 0.0 && *f <= 1.0)) {
            return Err(ZoneError::BadFactor {
                index,
                factor: factor[index],
            });
        }
        Ok(Self {
            nx,
            ny,
            size_m,
            factor,
        })
    }

    /// The raster's extent, m.
    pub fn extent_m(&self) -> DVec2 {
        DVec2::new(self.nx as f64 * self.size_m, self.ny as f64 * self.size_m)
    }

    /// The pixels whose factor is below 1.
    pub fn limited_pixels(&self) -> usize {
        self.factor.iter().filter(|f| **f < 1.0).count()
    }

    /// The smallest factor of the raster.
    pub fn smallest(&self) -> f64 {
        self.factor.iter().copied().fold(1.0, f64::min)
    }

    /// The factor at `p`: that of the pixel containing it (a point on an edge
    /// belongs to the pixel beyond it), 1 off the raster or for a NaN point.
    pub fn at(&self, p: DVec2) -> f64 {
        let (a, b) = (p.x / self.size_m, p.y / self.size_m);
        if !(a >= 0.0 && b >= 0.0 && a < self.nx as f64 && b < self.ny as f64) {
            return 1.0;
        }
        self.factor[b as usize * self.nx + a as usize]
    }

    /// Per cell of `geometry`, the smallest factor of the pixels that meet
    /// the cell's open square (1 where none does).
    pub fn per_cell(&self, geometry: &GridGeometry) -> Vec<f64> {
        let s = self.size_m;
        // The pixels meeting the open interval (lo, hi): the first is the one
        // containing lo, the last the one whose lower edge is below hi.
        let span = |lo: f64, hi: f64, n: usize| {
            let first = (lo / s).floor().max(0.0) as usize;
            let last = ((hi / s).ceil() as usize).min(n);
            first..last.max(first)
        };
        (0..geometry.len())
            .map(|k| {
                let c: Cell = geometry.cell(k);
                let half = 0.5 * geometry.step_m();
                let centre = geometry.centre(c);
                let cols = span(centre.x - half, centre.x + half, self.nx);
                let rows = span(centre.y - half, centre.y + half, self.ny);
                rows.flat_map(|b| {
                    let row = &self.factor[b * self.nx..(b + 1) * self.nx];
                    row[cols.clone()].iter().copied()
                })
                .fold(1.0, f64::min)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_are_read_per_pixel_and_per_cell() {
        // 4 x 2 pixels of 0.5 m: the right half of the bottom row at 50 %.
        let f = vec![1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0, 0.25];
        let z = SpeedZones::new(4, 2, 0.5, f).unwrap();
        assert_eq!(z.at(DVec2::new(0.1, 0.1)), 1.0);
        assert_eq!(z.at(DVec2::new(1.0, 0.1)), 0.5);
        assert_eq!(z.at(DVec2::new(1.9, 0.9)), 0.25);
        assert_eq!(z.at(DVec2::new(2.0, 0.1)), 1.0);
        assert_eq!(z.at(DVec2::new(-0.1, 0.1)), 1.0);
        assert_eq!(z.at(DVec2::NAN), 1.0);
        assert_eq!(z.limited_pixels(), 3);
        assert_eq!(z.smallest(), 0.25);
        // Cells of 1 m: the first cell meets only free pixels; the second
        // meets the 50 % and the 25 % ones.
        let g = GridGeometry::new(2.0, 1.0, 1.0).unwrap();
        assert_eq!(z.per_cell(&g), vec![1.0, 0.25]);
        // Cells of 0.25 m on the same raster see one pixel each.
        let g = GridGeometry::new(2.0, 1.0, 0.25).unwrap();
        let cells = z.per_cell(&g);
        assert_eq!(cells[3], 1.0);
        assert_eq!(cells[4], 0.5);
        assert_eq!(cells[7 + 8 * 3], 0.25);
    }

    #[test]
    fn bad_rasters_are_refused() {
        assert!(matches!(
            SpeedZones::new(2, 1, 0.5, vec![1.0, 0.0]),
            Err(ZoneError::BadFactor { index: 1, .. })
        ));
        assert!(matches!(
            SpeedZones::new(2, 1, 0.5, vec![1.0, f64::NAN]),
            Err(ZoneError::BadFactor { index: 1, .. })
        ));
        assert!(SpeedZones::new(2, 1, 0.5, vec![1.0]).is_err());
        assert!(SpeedZones::new(2, 1, 0.0, vec![1.0, 1.0]).is_err());
    }
}
