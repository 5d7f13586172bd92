use crate::{Cell, GridGeometry};
use glam::DVec2;

/// Link quality over the area: the radio map of one trial.
///
/// Implementations are immutable once built, so one map serves every thread.
pub trait RadioMap: Send + Sync {
    fn geometry(&self) -> &GridGeometry;

    /// Spectral efficiency log2(1 + SNR) in bit/s/Hz at every cell centre,
    /// indexed by [`GridGeometry::index`].
    fn se_cells(&self) -> &[f64];

    /// SNR in dB at every cell centre, indexed by [`GridGeometry::index`].
    fn snr_db_cells(&self) -> &[f64];

    /// SNR in dB at a continuous position (path loss at the exact position,
    /// shadowing interpolated between cell centres).
    fn snr_db_at(&self, p: DVec2) -> f64;

    /// Spectral efficiency at a continuous position.
    fn se_at(&self, p: DVec2) -> f64 {
        se_from_snr_db(self.snr_db_at(p))
    }

    /// Spectral efficiency at a cell centre.
    fn se_cell(&self, c: Cell) -> f64 {
        self.se_cells()[self.geometry().index(c)]
    }

    /// The station serving the cell that contains `p` (the nearest border
    /// cell outside the area): what QoS counts an AGV's load on
    /// (docs/model.md §5, "QoS"). 0 for a map of one station.
    fn serving_at(&self, p: DVec2) -> u32 {
        let _ = p;
        0
    }
}

/// Shannon's spectral efficiency for an SNR in dB.
pub fn se_from_snr_db(snr_db: f64) -> f64 {
    (10f64.powf(snr_db / 10.0)).ln_1p() / std::f64::consts::LN_2
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error("point ({}, {}) m is outside the area", .0.x, .0.y)]
    Outside(DVec2),
    #[error("the map has no free cell at all")]
    NoFreeCell,
}

/// What the planners may know of the space: the costmap of Nav2's terms.
pub trait PlanningMap: Send + Sync {
    fn geometry(&self) -> &GridGeometry;

    /// Whether each cell is free for global planning (eq. 5f), indexed by
    /// [`GridGeometry::index`].
    fn free_mask(&self) -> &[bool];

    fn is_free(&self, c: Cell) -> bool {
        self.free_mask()[self.geometry().index(c)]
    }

    /// g(u) of docs/model.md §2: the cell containing `p` if it is free, else
    /// [`PlanningMap::nearest_free`]. Maps implement only the search.
    fn discretize(&self, p: DVec2) -> Result<Cell, MapError> {
        let c = self
            .geometry()
            .cell_containing(p)
            .ok_or(MapError::Outside(p))?;
        if self.is_free(c) {
            Ok(c)
        } else {
            self.nearest_free(p)
        }
    }

    /// The free cell whose centre is nearest to `p`, ties to the smaller j,
    /// then the smaller i (docs/model.md §2); [`MapError::NoFreeCell`] when there is
    /// none, [`MapError::Outside`] for a point off the area.
    fn nearest_free(&self, p: DVec2) -> Result<Cell, MapError>;

    /// Distance from `p` to the nearest obstacle (0 inside one), fast enough for
    /// the local planner's many queries; it may differ from the exact distance
    /// by at most [`PlanningMap::distance_error_bound_m`].
    fn obstacle_distance(&self, p: DVec2) -> f64;

    /// The largest difference between [`PlanningMap::obstacle_distance`] and
    /// [`PlanningMap::exact_obstacle_distance`] anywhere in the area.
    fn distance_error_bound_m(&self) -> f64;

    /// The exact distance from `p` to the nearest obstacle, 0 inside one.
    fn exact_obstacle_distance(&self, p: DVec2) -> f64;

    /// Whether the map has speed zones at all (docs/model.md §2, "Speed
    /// zones"); without them every factor is 1 and the planners and the DWA
    /// skip the zone work.
    fn has_speed_zones(&self) -> bool {
        false
    }

    /// The fraction f in (0, 1] of the AGVs' speed and yaw-rate limits that
    /// a speed zone allows at `p`, 1 outside every zone (docs/model.md §2,
    /// "Speed zones"). The DWA's window obeys it.
    fn speed_factor(&self, p: DVec2) -> f64 {
        let _ = p;
        1.0
    }

    /// The smallest [`PlanningMap::speed_factor`] over cell `c`'s square:
    /// what the planners' time model counts for a step into or out of `c`
    /// (docs/model.md §3, "Speed zones").
    fn cell_speed_factor(&self, c: Cell) -> f64 {
        let _ = c;
        1.0
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn se_of_known_snr() {
        assert!((super::se_from_snr_db(0.0) - 1.0).abs() < 1e-15);
        let se = super::se_from_snr_db(30.0);
        assert!((se - 1001f64.log2()).abs() < 1e-12);
    }
}
