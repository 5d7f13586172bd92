//! Maps given cell by cell, with no geometry library behind them.
//!
//! They let a planner be used, tested and benchmarked on a map someone already
//! has as arrays, and they are the brute-force references that the real
//! engines are tested against: every query here is a plain scan.

use crate::{Cell, GridGeometry, MapError, PlanningMap, RadioMap};
use glam::DVec2;

/// Obstacles are the squares of the blocked cells. A cell is free for global
/// planning when it is not blocked and its centre is at least `clearance_m`
/// from every blocked square.
#[derive(Clone, Debug)]
pub struct RasterPlanningMap {
    geometry: GridGeometry,
    blocked: Vec<bool>,
    free: Vec<bool>,
    /// Speed factors per cell (docs/model.md §2, "Speed zones"), empty for
    /// none.
    speed: Vec<f64>,
}

impl RasterPlanningMap {
    /// `blocked` is indexed by [`GridGeometry::index`].
    ///
    /// # Panics
    /// If `blocked` does not have one entry per cell: that is a programming error.
    pub fn new(geometry: GridGeometry, blocked: Vec<bool>, clearance_m: f64) -> Self {
        assert_eq!(blocked.len(), geometry.len(), "one entry per cell");
        let mut map = Self {
            geometry,
            free: vec![false; blocked.len()],
            blocked,
            speed: Vec::new(),
        };
        map.free = (0..map.geometry.len())
            .map(|k| {
                let c = map.geometry.cell(k);
                !map.blocked[k]
                    && map.exact_obstacle_distance(map.geometry.centre(c)) >= clearance_m
            })
            .collect();
        map
    }

    pub fn blocked(&self) -> &[bool] {
        &self.blocked
    }

    /// The map with speed zones given cell by cell: `factors[k]` in (0, 1]
    /// for the cell of index k, constant over its square.
    ///
    /// # Panics
    /// If `factors` does not have one entry per cell, or one is not in (0, 1].
    pub fn with_speed_factors(mut self, factors: Vec<f64>) -> Self {
        assert_eq!(factors.len(), self.geometry.len(), "one entry per cell");
        assert!(
            factors.iter().all(|f| *f > 0.0 && *f <= 1.0),
            "factors in (0, 1]"
        );
        self.speed = factors;
        self
    }
}

impl PlanningMap for RasterPlanningMap {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn free_mask(&self) -> &[bool] {
        &self.free
    }

    fn nearest_free(&self, p: DVec2) -> Result<Cell, MapError> {
        nearest_free_by_scan(&self.geometry, &self.free, p)
    }

    fn obstacle_distance(&self, p: DVec2) -> f64 {
        self.exact_obstacle_distance(p)
    }

    fn distance_error_bound_m(&self) -> f64 {
        0.0
    }

    fn has_speed_zones(&self) -> bool {
        !self.speed.is_empty()
    }

    fn speed_factor(&self, p: DVec2) -> f64 {
        match self.geometry.cell_containing(p) {
            Some(c) if !self.speed.is_empty() => self.speed[self.geometry.index(c)],
            _ => 1.0,
        }
    }

    fn cell_speed_factor(&self, c: Cell) -> f64 {
        self.speed
            .get(self.geometry.index(c))
            .copied()
            .unwrap_or(1.0)
    }

    fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
        let h = self.geometry.step_m();
        self.blocked
            .iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(k, _)| {
                let c = self.geometry.cell(k);
                let lo = DVec2::new(f64::from(c.i), f64::from(c.j)) * h;
                let hi = lo + DVec2::splat(h);
                (p.clamp(lo, hi) - p).length()
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// [`PlanningMap::nearest_free`] by a plain scan of a free mask indexed by
/// [`GridGeometry::index`]: for maps given cell by cell.
///
/// # Errors
/// [`MapError::Outside`] for a point off the area, [`MapError::NoFreeCell`]
/// when no cell is free.
pub fn nearest_free_by_scan(
    geometry: &GridGeometry,
    free: &[bool],
    p: DVec2,
) -> Result<Cell, MapError> {
    if !geometry.contains(p) {
        return Err(MapError::Outside(p));
    }
    // Index order is (j, i) lexicographic, so a strict `<` keeps the first
    // of equally near cells: the tie rule of docs/model.md §2.
    let mut best: Option<(f64, usize)> = None;
    for (k, _) in free.iter().enumerate().filter(|(_, f)| **f) {
        let d2 = geometry.centre(geometry.cell(k)).distance_squared(p);
        if best.is_none_or(|(b, _)| d2 < b) {
            best = Some((d2, k));
        }
    }
    best.map(|(_, k)| geometry.cell(k))
        .ok_or(MapError::NoFreeCell)
}

/// A radio map given as SE per cell. The SNR follows from SE by inverting
/// Shannon's formula; between centres the SNR in dB is bilinear, clamped at
/// the border, as the shadowing of the real map is.
#[derive(Clone, Debug)]
pub struct RasterRadioMap {
    geometry: GridGeometry,
    se: Vec<f64>,
    snr_db: Vec<f64>,
}

impl RasterRadioMap {
    /// # Panics
    /// If `se` does not have one entry per cell.
    pub fn new(geometry: GridGeometry, se: Vec<f64>) -> Self {
        assert_eq!(se.len(), geometry.len(), "one entry per cell");
        let snr_db = se
            .iter()
            .map(|&s| 10.0 * (s.exp2() - 1.0).log10())
            .collect();
        Self {
            geometry,
            se,
            snr_db,
        }
    }
}

/// Bilinear interpolation of a per-cell field at `p`, clamped at the border.
pub fn bilinear(geometry: &GridGeometry, values: &[f64], p: DVec2) -> f64 {
    let h = geometry.step_m();
    let (nx, ny) = (geometry.nx() as usize, geometry.ny() as usize);
    let fx = (p.x / h - 0.5).clamp(0.0, (nx - 1) as f64);
    let fy = (p.y / h - 0.5).clamp(0.0, (ny - 1) as f64);
    let (i0, j0) = (
        (fx.floor() as usize).min(nx.saturating_sub(2)),
        (fy.floor() as usize).min(ny.saturating_sub(2)),
    );
    let (i1, j1) = ((i0 + 1).min(nx - 1), (j0 + 1).min(ny - 1));
    let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
    let at = |i: usize, j: usize| values[j * nx + i];
    let bottom = at(i0, j0) * (1.0 - tx) + at(i1, j0) * tx;
    let top = at(i0, j1) * (1.0 - tx) + at(i1, j1) * tx;
    bottom * (1.0 - ty) + top * ty
}

impl RadioMap for RasterRadioMap {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }
    fn se_cells(&self) -> &[f64] {
        &self.se
    }
    fn snr_db_cells(&self) -> &[f64] {
        &self.snr_db
    }
    fn snr_db_at(&self, p: DVec2) -> f64 {
        bilinear(&self.geometry, &self.snr_db, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raster_map_distances_and_discretize() {
        let g = GridGeometry::new(5.0, 5.0, 1.0).unwrap();
        let mut blocked = vec![false; 25];
        blocked[g.index(Cell::new(2, 2))] = true;
        let m = RasterPlanningMap::new(g, blocked, 1.0);
        assert_eq!(m.exact_obstacle_distance(DVec2::new(2.5, 2.5)), 0.0);
        assert!((m.exact_obstacle_distance(DVec2::new(0.5, 2.5)) - 1.5).abs() < 1e-12);
        // The 8 neighbours of the block are 0.5 m (edge) or 0.707 m (corner) away: not free.
        assert_eq!(m.free_mask().iter().filter(|f| **f).count(), 16);
        // From inside the block, the nearest free centres are at distance 2
        // (straight); the tie goes to the smallest j: cell (2, 0).
        assert_eq!(m.discretize(DVec2::new(2.5, 2.5)), Ok(Cell::new(2, 0)));
        assert_eq!(m.discretize(DVec2::new(0.2, 0.2)), Ok(Cell::new(0, 0)));
        assert!(m.discretize(DVec2::new(-1.0, 0.2)).is_err());
    }

    #[test]
    fn bilinear_hits_centres_and_clamps() {
        let g = GridGeometry::new(3.0, 2.0, 1.0).unwrap();
        let v: Vec<f64> = (0..6).map(f64::from).collect();
        assert_eq!(bilinear(&g, &v, g.centre(Cell::new(2, 1))), 5.0);
        assert_eq!(bilinear(&g, &v, DVec2::new(1.0, 0.5)), 0.5);
        assert_eq!(bilinear(&g, &v, DVec2::new(0.0, 0.0)), 0.0);
        assert_eq!(bilinear(&g, &v, DVec2::new(3.0, 2.0)), 5.0);
    }

    #[test]
    fn raster_radio_round_trips_se() {
        let g = GridGeometry::new(2.0, 1.0, 1.0).unwrap();
        let r = RasterRadioMap::new(g, vec![3.0, 5.0]);
        assert!((r.se_at(g.centre(Cell::new(1, 0))) - 5.0).abs() < 1e-12);
    }
}
