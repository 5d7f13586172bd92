use glam::DVec2;

/// A cell of the planning lattice: `i` counts along x, `j` along y (docs/model.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    pub i: u32,
    pub j: u32,
}

impl Cell {
    pub const fn new(i: u32, j: u32) -> Self {
        Self { i, j }
    }

    /// Chebyshev distance in cells: the fewest 8-connected moves between two
    /// cells when nothing is in the way.
    pub fn chebyshev(self, other: Cell) -> u32 {
        self.i.abs_diff(other.i).max(self.j.abs_diff(other.j))
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("grid step must be positive and finite, got {0} m")]
    BadStep(f64),
    #[error("area must be positive and finite, got {width_m} m x {height_m} m")]
    BadArea { width_m: f64, height_m: f64 },
    #[error("area {width_m} m x {height_m} m is not a whole number of {step_m} m cells")]
    NotWhole {
        width_m: f64,
        height_m: f64,
        step_m: f64,
    },
}

/// The square lattice laid over the area `[0, width] x [0, height]`.
///
/// Cell (i, j) covers `[i·Δ, (i+1)·Δ) x [j·Δ, (j+1)·Δ)` and has its centre at
/// `((i+0.5)·Δ, (j+0.5)·Δ)`. Flat arrays over the lattice are stored with j
/// outer and i inner, the row order of the radio-map CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridGeometry {
    nx: u32,
    ny: u32,
    step_m: f64,
}

impl GridGeometry {
    pub fn new(width_m: f64, height_m: f64, step_m: f64) -> Result<Self, GeometryError> {
        if !(step_m.is_finite() && step_m > 0.0) {
            return Err(GeometryError::BadStep(step_m));
        }
        if !(width_m.is_finite() && height_m.is_finite() && width_m > 0.0 && height_m > 0.0) {
            return Err(GeometryError::BadArea { width_m, height_m });
        }
        let nx = (width_m / step_m).round();
        let ny = (height_m / step_m).round();
        // A relative tolerance: 50 / 0.5 is exact, but 10 / 0.1 is not in binary.
        let whole = |n: f64, len: f64| (n * step_m - len).abs() <= 1e-9 * len.max(1.0);
        if !(whole(nx, width_m) && whole(ny, height_m)) || nx < 1.0 || ny < 1.0 || nx * ny > 1e8 {
            return Err(GeometryError::NotWhole {
                width_m,
                height_m,
                step_m,
            });
        }
        Ok(Self {
            nx: nx as u32,
            ny: ny as u32,
            step_m,
        })
    }

    pub fn nx(&self) -> u32 {
        self.nx
    }
    pub fn ny(&self) -> u32 {
        self.ny
    }
    pub fn step_m(&self) -> f64 {
        self.step_m
    }
    pub fn width_m(&self) -> f64 {
        f64::from(self.nx) * self.step_m
    }
    pub fn height_m(&self) -> f64 {
        f64::from(self.ny) * self.step_m
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx as usize * self.ny as usize
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of a cell, j outer and i inner.
    pub fn index(&self, c: Cell) -> usize {
        debug_assert!(c.i < self.nx && c.j < self.ny);
        c.j as usize * self.nx as usize + c.i as usize
    }

    /// The cell at a flat index.
    pub fn cell(&self, index: usize) -> Cell {
        debug_assert!(index < self.len());
        let nx = self.nx as usize;
        Cell::new((index % nx) as u32, (index / nx) as u32)
    }

    pub fn centre(&self, c: Cell) -> DVec2 {
        DVec2::new(
            (f64::from(c.i) + 0.5) * self.step_m,
            (f64::from(c.j) + 0.5) * self.step_m,
        )
    }

    /// Whether a point lies in the closed area `[0, width] x [0, height]`.
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x <= self.width_m() && p.y <= self.height_m()
    }

    /// The cell containing `p`, or `None` outside the area. Points on the far
    /// border (x = width or y = height) belong to the last cell, so that every
    /// point of the closed area has a cell.
    pub fn cell_containing(&self, p: DVec2) -> Option<Cell> {
        if !self.contains(p) {
            return None;
        }
        let i = ((p.x / self.step_m).floor() as u32).min(self.nx - 1);
        let j = ((p.y / self.step_m).floor() as u32).min(self.ny - 1);
        Some(Cell::new(i, j))
    }

    /// Cells of the 8-neighbourhood of `c` that lie on the lattice.
    pub fn neighbours8(&self, c: Cell) -> impl Iterator<Item = Cell> + '_ {
        const OFFSETS: [(i32, i32); 8] = [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ];
        OFFSETS.iter().filter_map(move |&(di, dj)| {
            let i = c.i.checked_add_signed(di)?;
            let j = c.j.checked_add_signed(dj)?;
            (i < self.nx && j < self.ny).then_some(Cell::new(i, j))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_lattice_is_100_by_100() {
        let g = GridGeometry::new(50.0, 50.0, 0.5).unwrap();
        assert_eq!((g.nx(), g.ny(), g.len()), (100, 100, 10_000));
        assert_eq!(g.centre(Cell::new(0, 0)), DVec2::new(0.25, 0.25));
        assert_eq!(g.centre(Cell::new(99, 3)), DVec2::new(49.75, 1.75));
        assert_eq!(g.index(Cell::new(3, 2)), 203);
        assert_eq!(g.cell(203), Cell::new(3, 2));
    }

    #[test]
    fn cell_containing_handles_borders() {
        let g = GridGeometry::new(50.0, 50.0, 0.5).unwrap();
        assert_eq!(
            g.cell_containing(DVec2::new(0.0, 0.0)),
            Some(Cell::new(0, 0))
        );
        assert_eq!(
            g.cell_containing(DVec2::new(50.0, 50.0)),
            Some(Cell::new(99, 99))
        );
        assert_eq!(
            g.cell_containing(DVec2::new(0.5, 0.49)),
            Some(Cell::new(1, 0))
        );
        assert_eq!(g.cell_containing(DVec2::new(-0.01, 3.0)), None);
        assert_eq!(g.cell_containing(DVec2::new(3.0, 50.01)), None);
        assert_eq!(g.cell_containing(DVec2::new(f64::NAN, 3.0)), None);
    }

    #[test]
    fn refuses_bad_geometry() {
        assert!(GridGeometry::new(50.0, 50.0, 0.0).is_err());
        assert!(GridGeometry::new(50.0, 50.0, -1.0).is_err());
        assert!(GridGeometry::new(50.0, -3.0, 0.5).is_err());
        assert!(GridGeometry::new(50.0, 50.0, 0.3).is_err());
        assert!(GridGeometry::new(10.0, 10.0, 0.1).is_ok());
    }

    #[test]
    fn neighbours_stay_on_the_lattice() {
        let g = GridGeometry::new(2.0, 2.0, 0.5).unwrap();
        assert_eq!(g.neighbours8(Cell::new(0, 0)).count(), 3);
        assert_eq!(g.neighbours8(Cell::new(1, 1)).count(), 8);
        assert_eq!(g.neighbours8(Cell::new(3, 1)).count(), 5);
    }
}
