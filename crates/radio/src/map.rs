//! The radio map of one trial: SNR (or SINR) and SE per cell and at any
//! point, from one or several base stations.

use crate::network::{Link, MAX_STATIONS, Network};
use crate::pathloss::PathLossCurve;
use crate::{
    LOS_SHADOWING_STD_DB, LosModel, PathLossModel, RadioConfig, RadioError, ShadowingField, is_los,
    los_probability,
};
use nav_core::{Cell, DVec2, GridGeometry, RadioMap, raster, se_from_snr_db};
use rayon::prelude::*;

/// One station's part of a map: its path loss at the map's carrier, its
/// budget, its shadowing draw and its LOS state.
#[derive(Clone, Debug)]
struct StationMap {
    config: RadioConfig,
    /// The model's own law (NLOS, or whatever the model is).
    curve: PathLossCurve,
    /// PL_LOS, for the cells in the LOS state.
    los_curve: PathLossCurve,
    /// P - σ², dB: the part of the SNR that does not depend on position.
    budget_db: f64,
    /// ξ per cell, each scaled to its cell's state (docs/model.md §1, "LOS
    /// probability").
    shadowing_db: Vec<f64>,
    /// The LOS state per cell; `None` when every cell has the same,
    /// `all_los`.
    los: Option<Vec<bool>>,
    all_los: bool,
    /// An imported map's SNR without shadowing per cell, in place of the
    /// path loss (docs/model.md §1, "Imported maps").
    imported: Option<Vec<f64>>,
}

impl StationMap {
    fn new(
        config: RadioConfig,
        geometry: &GridGeometry,
        shadowing: &ShadowingField,
        los_field: Option<&ShadowingField>,
        station: usize,
    ) -> Result<Self, RadioError> {
        let los = match config.los {
            LosModel::Never | LosModel::Always => None,
            LosModel::Probabilistic(clutter) => {
                let g = los_field.ok_or(RadioError::MissingLosField { station })?;
                check_geometry(geometry, g)?;
                let states = (0..geometry.len()).map(|k| {
                    let d2 = geometry
                        .centre(geometry.cell(k))
                        .distance(config.bs_position);
                    let p = los_probability(
                        config.path_loss,
                        &clutter,
                        config.bs_height_m,
                        config.agv_height_m,
                        d2,
                    );
                    is_los(g.values_db()[k], p)
                });
                Some(states.collect::<Vec<bool>>())
            }
        };
        let all_los = config.los == LosModel::Always;
        let mut shadowing_db = shadowing.values_db().to_vec();
        if config.los != LosModel::Never {
            // The field is drawn with the NLOS σ; a LOS cell gets the LOS σ
            // by scaling its unit-variance value.
            let scale = if config.shadowing_std_db > 0.0 {
                LOS_SHADOWING_STD_DB / config.shadowing_std_db
            } else {
                0.0
            };
            for (k, xi) in shadowing_db.iter_mut().enumerate() {
                if los.as_ref().map_or(all_los, |v| v[k]) {
                    *xi *= scale;
                }
            }
        }
        Ok(Self {
            config,
            curve: config.path_loss.at_carrier(config.carrier_ghz),
            los_curve: PathLossModel::InfLos.at_carrier(config.carrier_ghz),
            budget_db: config.tx_power_dbm - config.noise_dbm,
            shadowing_db,
            los,
            all_los,
            imported: None,
        })
    }

    /// Whether cell `k` is in the LOS state.
    #[inline]
    fn is_los_cell(&self, k: usize) -> bool {
        self.los.as_ref().map_or(self.all_los, |v| v[k])
    }

    /// The SNR of this station's link alone, without shadowing, at `p` in
    /// the state `los`.
    #[inline]
    fn snr_without_shadowing_db(&self, geometry: &GridGeometry, p: DVec2, los: bool) -> f64 {
        if let Some(snr) = &self.imported {
            return raster::bilinear(geometry, snr, p);
        }
        let curve = if los { &self.los_curve } else { &self.curve };
        self.budget_db - curve.path_loss_db(self.config.distance_3d_m(p))
    }

    /// The same at the centre `p` of cell `k`: an imported map's own value.
    #[inline]
    fn cell_snr_without_shadowing_db(&self, k: usize, p: DVec2) -> f64 {
        match &self.imported {
            Some(snr) => snr[k],
            None => {
                let curve = if self.is_los_cell(k) {
                    &self.los_curve
                } else {
                    &self.curve
                };
                self.budget_db - curve.path_loss_db(self.config.distance_3d_m(p))
            }
        }
    }
}

fn check_geometry(geometry: &GridGeometry, field: &ShadowingField) -> Result<(), RadioError> {
    if field.geometry() == geometry {
        return Ok(());
    }
    let g = field.geometry();
    Err(RadioError::GeometryMismatch {
        map: (geometry.nx(), geometry.ny(), geometry.step_m()),
        field: (g.nx(), g.ny(), g.step_m()),
    })
}

/// The index of the cell containing `p`, or of the border cell nearest to
/// it outside the area: where a continuous position takes its LOS state.
fn clamped_cell(geometry: &GridGeometry, p: DVec2) -> usize {
    let h = geometry.step_m();
    let clamp = |v: f64, n: u32| {
        // `as` saturates, and a NaN becomes 0: any cell will do for a
        // position that has no distance either.
        ((v / h).floor().max(0.0) as u32).min(n - 1)
    };
    geometry.index(Cell::new(
        clamp(p.x, geometry.nx()),
        clamp(p.y, geometry.ny()),
    ))
}

/// SNR (eq. 3) and spectral efficiency over the area for one shadowing draw
/// per base station; with several stations, of the link to the serving one,
/// and SINR under co-channel interference (docs/model.md §1).
///
/// Per-cell values are computed once at construction; a query at a
/// continuous position costs, per station, one square root, one `log10` and
/// a bilinear look-up (plus the `powf` and `ln_1p` of Shannon's formula for
/// SE, and one `powf` per interferer).
#[derive(Clone, Debug)]
pub struct RadioGrid {
    geometry: GridGeometry,
    network: Network,
    stations: Vec<StationMap>,
    serving: Vec<u32>,
    snr_db: Vec<f64>,
    se: Vec<f64>,
}

impl RadioGrid {
    /// The map of `config` (one base station) over `geometry` with the
    /// shadowing draw `shadowing`.
    ///
    /// Fails if the configuration is invalid, the field is for another
    /// lattice, or any cell's SNR or SE is not finite.
    pub fn new(
        config: &RadioConfig,
        geometry: GridGeometry,
        shadowing: &ShadowingField,
    ) -> Result<Self, RadioError> {
        config.validate()?;
        Self::build(
            Network::single(*config),
            geometry,
            std::slice::from_ref(shadowing),
            &[],
        )
    }

    /// The map of an imported SNR without shadowing, `snr_db[k]` at cell k
    /// (from [`ImportedGrid::snr_db_on`](crate::ImportedGrid::snr_db_on)),
    /// with `shadowing` on top (docs/model.md §1, "Imported maps"). One
    /// station, `config`'s, whose LOS state must be `Never`: the import is
    /// the whole link.
    pub fn imported(
        config: &RadioConfig,
        geometry: GridGeometry,
        snr_db: Vec<f64>,
        shadowing: &ShadowingField,
    ) -> Result<Self, RadioError> {
        config.validate()?;
        Self::imported_network(
            &Network::single(*config),
            geometry,
            vec![snr_db],
            std::slice::from_ref(shadowing),
        )
    }

    /// The map of a network whose every link is imported: `snr_db[b][k]`
    /// station b's SNR without shadowing at cell k, `shadowing[b]` its draw
    /// on top; association to the strongest and interference as for
    /// computed links (docs/model.md §1, "Imported maps"). No station may
    /// have a LOS state: each import is its whole link.
    pub fn imported_network(
        network: &Network,
        geometry: GridGeometry,
        snr_db: Vec<Vec<f64>>,
        shadowing: &[ShadowingField],
    ) -> Result<Self, RadioError> {
        let links = network.links().len();
        for (got, expected) in [(snr_db.len(), links), (shadowing.len(), links)] {
            if got != expected {
                return Err(RadioError::FieldCount { expected, got });
            }
        }
        let mut stations = Vec::with_capacity(links);
        for (b, ((link, snr), field)) in network
            .links()
            .iter()
            .zip(snr_db)
            .zip(shadowing)
            .enumerate()
        {
            if link.config.los != LosModel::Never {
                return Err(RadioError::LosWithImport);
            }
            if snr.len() != geometry.len() {
                return Err(RadioError::WrongLength {
                    expected: geometry.len(),
                    got: snr.len(),
                });
            }
            check_geometry(&geometry, field)?;
            let mut station = StationMap::new(link.config, &geometry, field, None, b)?;
            station.imported = Some(snr);
            stations.push(station);
        }
        Self::finish(network.clone(), geometry, stations)
    }

    /// The map of a network of base stations, `shadowing[b]` being station
    /// b's draw, none of them with a probabilistic LOS state.
    ///
    /// Fails if a field is for another lattice, the number of fields is not
    /// the number of stations, or any cell's SINR or SE is not finite.
    pub fn with_network(
        network: &Network,
        geometry: GridGeometry,
        shadowing: &[ShadowingField],
    ) -> Result<Self, RadioError> {
        Self::with_network_los(network, geometry, shadowing, &[])
    }

    /// [`with_network`](Self::with_network) where `los[b]` is the
    /// zero-mean, unit-variance Gaussian field behind station b's LOS state
    /// (drawn with the state's correlation distance); needed for the
    /// stations with [`LosModel::Probabilistic`], ignored for the others.
    pub fn with_network_los(
        network: &Network,
        geometry: GridGeometry,
        shadowing: &[ShadowingField],
        los: &[ShadowingField],
    ) -> Result<Self, RadioError> {
        if shadowing.len() != network.links().len() {
            return Err(RadioError::FieldCount {
                expected: network.links().len(),
                got: shadowing.len(),
            });
        }
        Self::build(network.clone(), geometry, shadowing, los)
    }

    fn build(
        network: Network,
        geometry: GridGeometry,
        shadowing: &[ShadowingField],
        los: &[ShadowingField],
    ) -> Result<Self, RadioError> {
        for field in shadowing {
            check_geometry(&geometry, field)?;
        }
        let stations = (network.links().iter().zip(shadowing).enumerate())
            .map(|(b, (&Link { config, .. }, field))| {
                StationMap::new(config, &geometry, field, los.get(b), b)
            })
            .collect::<Result<Vec<StationMap>, RadioError>>()?;
        Self::finish(network, geometry, stations)
    }

    /// Association, SINR and SE at every cell.
    fn finish(
        network: Network,
        geometry: GridGeometry,
        stations: Vec<StationMap>,
    ) -> Result<Self, RadioError> {
        // Cells are independent: rayon's threads take bands of them, each
        // cell computed as it would be alone.
        let cell = |k: usize| {
            let p = geometry.centre(geometry.cell(k));
            let mut each = [0.0; MAX_STATIONS];
            for (s, station) in each.iter_mut().zip(&stations) {
                *s = station.cell_snr_without_shadowing_db(k, p) - station.shadowing_db[k];
            }
            let (b, snr) = network.combine(&each[..stations.len()]);
            // At most MAX_STATIONS, far below u32::MAX.
            (b as u32, snr, se_from_snr_db(snr))
        };
        let cells: Vec<(u32, f64, f64)> = (0..geometry.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(cell)
            .collect();
        let serving: Vec<u32> = cells.iter().map(|c| c.0).collect();
        let snr_db: Vec<f64> = cells.iter().map(|c| c.1).collect();
        let se: Vec<f64> = cells.iter().map(|c| c.2).collect();
        // A validated configuration keeps the budget finite, but the field is
        // data: a value of -1e308 dB is finite and still makes SE infinite.
        let bad = (snr_db.iter().zip(&se)).position(|(s, e)| !(s.is_finite() && e.is_finite()));
        if let Some(k) = bad {
            return Err(RadioError::NonFiniteLink {
                cell: geometry.cell(k),
                snr_db: snr_db[k],
                se: se[k],
            });
        }
        Ok(Self {
            geometry,
            network,
            stations,
            serving,
            snr_db,
            se,
        })
    }

    /// The (validated) configuration of the first base station.
    pub fn config(&self) -> &RadioConfig {
        &self.stations[0].config
    }

    /// The base stations and their interference.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// ξ of the first base station in dB per cell, indexed by
    /// [`GridGeometry::index`].
    pub fn shadowing_db(&self) -> &[f64] {
        &self.stations[0].shadowing_db
    }

    /// The index of the station serving each cell (the strongest received),
    /// indexed by [`GridGeometry::index`].
    pub fn serving_cells(&self) -> &[u32] {
        &self.serving
    }

    /// Path loss in dB at the exact position `p` (3-D distance to the first
    /// base station, in the state of the cell containing `p`).
    pub fn path_loss_db_at(&self, p: DVec2) -> f64 {
        let s = &self.stations[0];
        let los = s.is_los_cell(clamped_cell(&self.geometry, p));
        if s.imported.is_some() {
            // An imported map's loss is what its SNR leaves of the budget.
            return s.budget_db - s.snr_without_shadowing_db(&self.geometry, p, los);
        }
        let curve = if los { &s.los_curve } else { &s.curve };
        curve.path_loss_db(s.config.distance_3d_m(p))
    }

    /// Whether each cell's link to station `station` is in the LOS state,
    /// indexed by [`GridGeometry::index`].
    pub fn los_cells(&self, station: usize) -> Vec<bool> {
        let s = &self.stations[station];
        (0..self.geometry.len()).map(|k| s.is_los_cell(k)).collect()
    }

    /// Station `station`'s link alone at every cell centre: its SNR without
    /// interference, shadowing included, dB: what a measurement of that one
    /// station sees (docs/model.md §1, "Maps learned from measurements").
    /// `None` for a station the map does not have.
    pub fn link_snr_db_cells(&self, station: usize) -> Option<Vec<f64>> {
        let s = self.stations.get(station)?;
        let g = &self.geometry;
        Some(
            (0..g.len())
                .map(|k| {
                    s.cell_snr_without_shadowing_db(k, g.centre(g.cell(k))) - s.shadowing_db[k]
                })
                .collect(),
        )
    }

    /// The same at a continuous position, as [`RadioGrid::link_at`] takes
    /// each station's value there.
    pub fn link_snr_db_at(&self, station: usize, p: DVec2) -> Option<f64> {
        let s = self.stations.get(station)?;
        let k = clamped_cell(&self.geometry, p);
        Some(
            s.snr_without_shadowing_db(&self.geometry, p, s.is_los_cell(k))
                - raster::bilinear(&self.geometry, &s.shadowing_db, p),
        )
    }

    /// The serving station and the SINR in dB at a continuous position.
    /// Each station's LOS state is that of the cell containing `p` (the
    /// nearest border cell outside the area).
    pub fn link_at(&self, p: DVec2) -> (usize, f64) {
        let mut each = [0.0; MAX_STATIONS];
        let k = clamped_cell(&self.geometry, p);
        for (s, station) in each.iter_mut().zip(&self.stations) {
            *s = station.snr_without_shadowing_db(&self.geometry, p, station.is_los_cell(k))
                - raster::bilinear(&self.geometry, &station.shadowing_db, p);
        }
        self.network.combine(&each[..self.stations.len()])
    }
}

impl RadioMap for RadioGrid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn se_cells(&self) -> &[f64] {
        &self.se
    }

    fn snr_db_cells(&self) -> &[f64] {
        &self.snr_db
    }

    /// Per station P - PL(d3(p)) - ξ(p) - σ², with ξ bilinear between
    /// centres and clamped at the border, then association and interference
    /// as at the centres. Outside the area the path loss is still exact and
    /// ξ is the border's.
    fn snr_db_at(&self, p: DVec2) -> f64 {
        self.link_at(p).1
    }

    /// The `serving_bs` of the cell containing `p` (`radio-map`'s column).
    fn serving_at(&self, p: DVec2) -> u32 {
        self.serving[clamped_cell(&self.geometry, p)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Interference, PathLossModel, ShadowingGenerator};
    use nav_core::Cell;
    use proptest::prelude::*;

    fn paper() -> GridGeometry {
        GridGeometry::new(50.0, 50.0, 0.5).unwrap()
    }

    fn clear(config: &RadioConfig) -> RadioGrid {
        RadioGrid::new(config, paper(), &ShadowingField::zero(paper())).unwrap()
    }

    #[test]
    fn one_station_s_link_is_the_map() {
        let config = RadioConfig::default();
        let g = paper();
        let field = ShadowingGenerator::new(g, 5.9, 20.0).unwrap().field(1, 2);
        let map = RadioGrid::new(&config, g, &field).unwrap();
        assert_eq!(map.link_snr_db_cells(0).unwrap(), map.snr_db_cells());
        let p = DVec2::new(12.3, 40.1);
        assert_eq!(map.link_snr_db_at(0, p).unwrap(), map.snr_db_at(p));
        assert!(map.link_snr_db_cells(1).is_none());
    }

    #[test]
    fn hand_checked_values_without_shadowing() {
        // SNR = 13.0103 - PL + 94 dB with PL = 32.4 + 23·log10(d) + 20·log10(6):
        // d = 14 m (under the BS): PL = 74.324, SNR = 32.686 dB, SE = 10.859;
        // d = √(50² + 14²) = 51.92 m: PL = 87.416, SNR = 19.594 dB, SE = 6.525;
        // d = √(2·50² + 14²) = 72.08 m: PL = 90.694, SNR = 16.316 dB, SE = 5.453.
        let centre = clear(&RadioConfig::default());
        assert!((centre.se_at(DVec2::new(25.0, 25.0)) - 10.859).abs() < 1e-3);
        let corner = clear(&RadioConfig {
            bs_position: DVec2::ZERO,
            ..RadioConfig::default()
        });
        assert!((corner.snr_db_at(DVec2::new(30.0, 40.0)) - 19.594).abs() < 1e-3);
        assert!((corner.se_at(DVec2::new(30.0, 40.0)) - 6.525).abs() < 1e-3);
        assert!((corner.se_at(DVec2::new(50.0, 50.0)) - 5.453).abs() < 1e-3);
    }

    #[test]
    fn cells_agree_with_points_at_their_centres() {
        let config = RadioConfig::default();
        let field = crate::trial_field(paper(), 5.9, 20.0, 5, 1).unwrap();
        let map = RadioGrid::new(&config, paper(), &field).unwrap();
        for k in (0..paper().len()).step_by(97) {
            let c = paper().cell(k);
            let p = paper().centre(c);
            assert!((map.snr_db_at(p) - map.snr_db_cells()[k]).abs() < 1e-9);
            assert!((map.se_at(p) - map.se_cell(c)).abs() < 1e-9);
            let clear_snr = clear(&config).snr_db_cells()[k];
            assert!((map.snr_db_cells()[k] - (clear_snr - field.values_db()[k])).abs() < 1e-12);
        }
    }

    #[test]
    fn path_loss_is_exact_and_shadowing_bilinear_between_centres() {
        let geo = GridGeometry::new(3.0, 2.0, 1.0).unwrap();
        let xi: Vec<f64> = vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0];
        let field = ShadowingField::from_values(geo, xi).unwrap();
        let config = RadioConfig {
            bs_position: DVec2::new(0.2, 0.3),
            ..RadioConfig::default()
        };
        let map = RadioGrid::new(&config, geo, &field).unwrap();
        // A quarter of the way from centre (0, 0) to (1, 0) and halfway up to
        // (0, 1): ξ = 0.25·2 + 0.5·6 = 3.5 dB.
        let p = DVec2::new(0.75, 1.0);
        let d = ((0.55f64).powi(2) + 0.7f64.powi(2) + 14.0 * 14.0).sqrt();
        let pl = 32.4 + 23.0 * d.log10() + 20.0 * 6f64.log10();
        let expect = config.tx_power_dbm - pl - 3.5 + 94.0;
        assert!((map.snr_db_at(p) - expect).abs() < 1e-12);
        assert!((map.path_loss_db_at(p) - pl).abs() < 1e-12);
    }

    #[test]
    fn refuses_a_field_of_another_lattice_and_bad_config() {
        let other = GridGeometry::new(50.0, 49.5, 0.5).unwrap();
        let err = RadioGrid::new(
            &RadioConfig::default(),
            paper(),
            &ShadowingField::zero(other),
        );
        assert!(matches!(err, Err(RadioError::GeometryMismatch { .. })));
        let bad = RadioConfig {
            carrier_ghz: -6.0,
            ..RadioConfig::default()
        };
        let err = RadioGrid::new(&bad, paper(), &ShadowingField::zero(paper()));
        assert!(matches!(err, Err(RadioError::OutOfRange { .. })));
    }

    #[test]
    fn refuses_a_field_that_makes_a_link_non_finite() {
        // -1e308 dB of shadowing is a finite number, and so is the SNR it
        // gives, but 10^(SNR/10) overflows: SE would be infinite.
        let mut xi = vec![0.0; paper().len()];
        let k = paper().index(Cell::new(7, 3));
        xi[k] = -1e308;
        let field = ShadowingField::from_values(paper(), xi).unwrap();
        let err = RadioGrid::new(&RadioConfig::default(), paper(), &field).unwrap_err();
        let RadioError::NonFiniteLink { cell, snr_db, se } = err else {
            panic!("{err:?}");
        };
        assert_eq!(cell, Cell::new(7, 3));
        assert!(snr_db.is_finite() && se == f64::INFINITY, "{snr_db} {se}");
        let message = err.to_string();
        assert_eq!(
            message,
            "cell (7, 3) gets SNR 1e308 dB and SE inf bit/s/Hz, not finite numbers"
        );
    }

    #[test]
    fn every_corner_of_the_stated_ranges_gives_finite_maps() {
        // The ranges of RadioConfig::validate are what keeps the link budget
        // finite: try the extreme of each, together, in both directions.
        let (p, n) = (crate::TX_POWER_RANGE_DBM, crate::NOISE_RANGE_DBM);
        let (f, b, c) = (
            crate::CARRIER_RANGE_GHZ,
            crate::PATH_LOSS_OFFSET_RANGE_DB,
            crate::CARRIER_FACTOR_RANGE,
        );
        let far = crate::MAX_COORDINATE_M;
        // The least path loss: -200 dB of offset and 10c·log10(f) = -200 dB
        // at 100 GHz, so SNR reaches 660 dB near the BS.
        let strongest = RadioConfig {
            tx_power_dbm: *p.end(),
            noise_dbm: *n.start(),
            carrier_ghz: *f.end(),
            path_loss: PathLossModel::Custom {
                a: f64::MIN_POSITIVE,
                b_db: *b.start(),
                c: *c.start(),
            },
            agv_height_m: 15.0,
            ..RadioConfig::default()
        };
        let weakest = RadioConfig {
            tx_power_dbm: *p.start(),
            noise_dbm: *n.end(),
            carrier_ghz: *f.end(),
            path_loss: PathLossModel::Custom {
                a: crate::MAX_PATH_LOSS_EXPONENT,
                b_db: *b.end(),
                c: *c.end(),
            },
            bs_position: DVec2::new(-far, far),
            bs_height_m: far,
            agv_height_m: 0.0,
            ..RadioConfig::default()
        };
        let field = crate::trial_field(paper(), crate::MAX_SHADOWING_STD_DB, 20.0, 9, 0).unwrap();
        for config in [strongest, weakest] {
            assert_eq!(config.validate(), Ok(()), "{config:?}");
            let map = RadioGrid::new(&config, paper(), &field).unwrap();
            assert!(map.snr_db_cells().iter().all(|s| s.is_finite()));
            assert!(map.se_cells().iter().all(|s| s.is_finite()));
        }
    }

    fn station(x: f64, y: f64, channel: u32) -> Link {
        Link {
            config: RadioConfig {
                bs_position: DVec2::new(x, y),
                ..RadioConfig::default()
            },
            channel,
        }
    }

    fn two_stations(interference: Interference, channels: (u32, u32)) -> RadioGrid {
        let net = Network::new(
            vec![
                station(10.0, 25.0, channels.0),
                station(40.0, 25.0, channels.1),
            ],
            interference,
        )
        .unwrap();
        let zero = ShadowingField::zero(paper());
        RadioGrid::with_network(&net, paper(), &[zero.clone(), zero]).unwrap()
    }

    #[test]
    fn sinr_and_association_by_hand_without_shadowing() {
        // BSs 15 m high at (10, 25) and (40, 25) m, 20 mW each, SH NLOS, 6 GHz.
        // At (15, 25) m: d0 = √(5² + 14²) = 14.866 m, d1 = √(25² + 14²) =
        // 28.653 m; PL = 32.4 + 23·log10(d) + 15.563 dB gives 74.924 and
        // 81.478 dB, SNR 32.087 and 25.532 dB (1616.9 and 357.46).
        let p = DVec2::new(15.0, 25.0);
        let snr = |d: f64| 13.0103 + 94.0 - (32.4 + 23.0 * d.log10() + 20.0 * 6f64.log10());
        let (s0, s1) = (snr(14.866), snr(28.653));
        assert!((s0 - 32.087).abs() < 1e-3 && (s1 - 25.532).abs() < 1e-3);
        let quiet = two_stations(Interference::None, (0, 0));
        let (b, at) = quiet.link_at(p);
        assert_eq!(b, 0);
        assert!((at - 32.087).abs() < 1e-3, "{at}");
        // Co-channel: SINR = 1616.9 / (1 + 357.46) = 4.5106, 6.5423 dB.
        let loud = two_stations(Interference::CoChannel, (0, 0));
        let (b, at) = loud.link_at(p);
        assert_eq!(b, 0);
        assert!((at - 6.5423).abs() < 1e-3, "{at}");
        assert!((loud.se_at(p) - (1.0f64 + 4.5106).log2()).abs() < 1e-3);
        // On other channels the second station is not heard.
        let apart = two_stations(Interference::CoChannel, (0, 1));
        assert_eq!(apart.link_at(p), quiet.link_at(p));
        // The cell arrays are the same function at the centres, and the
        // second station serves the right half of the hall.
        let g = paper();
        for (i, j) in [(30, 50), (50, 50), (90, 10), (99, 99)] {
            let c = Cell::new(i, j);
            let k = g.index(c);
            let (b, at) = loud.link_at(g.centre(c));
            assert_eq!(
                (loud.serving_cells()[k] as usize, loud.snr_db_cells()[k]),
                (b, at)
            );
            assert_eq!(b, usize::from(i >= 50));
        }
    }

    #[test]
    fn a_point_equidistant_to_two_equal_stations() {
        // On x = 25 m both stations are received equally: the first serves,
        // and on one channel SINR = S / (1 + S) just below 0 dB.
        let p = DVec2::new(25.0, 25.0);
        let quiet = two_stations(Interference::None, (0, 0));
        let loud = two_stations(Interference::CoChannel, (0, 0));
        let (b, snr) = quiet.link_at(p);
        assert_eq!(b, 0);
        let s = 10f64.powf(snr / 10.0);
        let (b, sinr) = loud.link_at(p);
        assert_eq!(b, 0);
        assert!(
            (sinr - 10.0 * (s / (1.0 + s)).log10()).abs() < 1e-12,
            "{sinr}"
        );
        assert!(sinr < 0.0 && sinr > -0.01, "{sinr}");
        assert!((loud.se_at(p) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn the_los_state_switches_path_loss_and_shadowing_std() {
        let geo = GridGeometry::new(3.0, 2.0, 1.0).unwrap();
        let xi = ShadowingField::from_values(geo, vec![5.9, -5.9, 0.0, 1.0, 2.0, 3.0]).unwrap();
        let nlos = RadioConfig {
            bs_position: DVec2::new(0.5, 0.5),
            ..RadioConfig::default()
        };
        let always = RadioConfig {
            los: LosModel::Always,
            ..nlos
        };
        let (a, b) = (
            RadioGrid::new(&nlos, geo, &xi).unwrap(),
            RadioGrid::new(&always, geo, &xi).unwrap(),
        );
        // Under the BS (d = 14 m): PL_LOS = 31.84 + 21.5·log10(14) +
        // 19·log10(6) = 71.2667 dB against SH's 74.3240 dB, and ξ scaled
        // from 5.9 dB to 4.3 dB.
        let pl_los = 31.84 + 21.5 * 14f64.log10() + 19.0 * 6f64.log10();
        let budget = nlos.tx_power_dbm + 94.0;
        assert!((b.snr_db_cells()[0] - (budget - pl_los - 4.3)).abs() < 1e-12);
        assert!(
            (a.snr_db_cells()[0] - (budget - a.path_loss_db_at(DVec2::new(0.5, 0.5)) - 5.9)).abs()
                < 1e-12
        );
        assert!((b.path_loss_db_at(DVec2::new(0.5, 0.5)) - pl_los).abs() < 1e-12);
        assert!(b.los_cells(0).iter().all(|&l| l) && !a.los_cells(0).iter().any(|&l| l));
        // A probabilistic state needs its field, and an NLOS model.
        let clutter = crate::Clutter::example_for(PathLossModel::InfShNlos).unwrap();
        let prob = RadioConfig {
            los: LosModel::Probabilistic(clutter),
            ..nlos
        };
        let e = RadioGrid::new(&prob, geo, &xi).unwrap_err();
        assert_eq!(e, RadioError::MissingLosField { station: 0 });
        let custom = RadioConfig {
            path_loss: PathLossModel::Custom {
                a: 2.0,
                b_db: 30.0,
                c: 2.0,
            },
            ..always
        };
        assert_eq!(custom.validate(), Err(RadioError::LosWithoutNlosModel));
        // The state between centres is that of the cell containing the
        // point: with g = -9 (LOS wherever P > 0) left and +9 (NLOS) right.
        let g = ShadowingField::from_values(geo, vec![-9.0, 9.0, 9.0, -9.0, 9.0, 9.0]).unwrap();
        let net = Network::single(prob);
        let zero = ShadowingField::zero(geo);
        let m = RadioGrid::with_network_los(&net, geo, &[zero], &[g]).unwrap();
        assert_eq!(m.los_cells(0), [true, false, false, true, false, false]);
        let (left, right) = (DVec2::new(0.999, 0.5), DVec2::new(1.001, 0.5));
        assert!(m.path_loss_db_at(left) < m.path_loss_db_at(right) - 2.0);
    }

    #[test]
    fn one_station_as_a_network_is_the_single_map_bit_for_bit() {
        let config = RadioConfig::default();
        let field = crate::trial_field(paper(), 5.9, 20.0, 5, 1).unwrap();
        let single = RadioGrid::new(&config, paper(), &field).unwrap();
        for interference in [Interference::None, Interference::CoChannel] {
            let net = Network::new(vec![Link { config, channel: 3 }], interference).unwrap();
            let map = RadioGrid::with_network(&net, paper(), std::slice::from_ref(&field)).unwrap();
            assert_eq!(map.snr_db_cells(), single.snr_db_cells());
            assert_eq!(map.se_cells(), single.se_cells());
            let p = DVec2::new(12.34, 37.89);
            assert_eq!(map.snr_db_at(p), single.snr_db_at(p));
        }
        let net = Network::single(config);
        let err = RadioGrid::with_network(&net, paper(), &[]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a network of 1 base stations needs as many shadowing fields, got 0"
        );
    }

    fn model() -> impl Strategy<Value = PathLossModel> {
        prop_oneof![
            Just(PathLossModel::InfShNlos),
            Just(PathLossModel::InfSlNlos),
            Just(PathLossModel::InfDlNlos),
            Just(PathLossModel::InfDhNlos),
            Just(PathLossModel::InfLos),
            (0.5..4.0f64, 0.0..60.0f64, 0.0..3.0f64)
                .prop_map(|(a, b_db, c)| PathLossModel::Custom { a, b_db, c }),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Without shadowing, the farther point from the BS never has the
        /// better link, for every model, BS placement and height.
        #[test]
        fn se_falls_with_distance_from_the_bs(
            m in model(),
            bs in (0.0..50.0f64, 0.0..50.0f64),
            bs_height in 1.5..20.0f64,
            points in proptest::collection::vec((0.0..50.0f64, 0.0..50.0f64), 2..40),
        ) {
            let config = RadioConfig {
                bs_position: DVec2::new(bs.0, bs.1),
                bs_height_m: bs_height,
                path_loss: m,
                ..RadioConfig::default()
            };
            let map = clear(&config);
            let mut by_distance: Vec<(f64, f64)> = points
                .iter()
                .map(|&(x, y)| {
                    let p = DVec2::new(x, y);
                    (config.distance_3d_m(p), map.se_at(p))
                })
                .collect();
            by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in by_distance.windows(2) {
                prop_assert!(w[1].1 <= w[0].1, "{w:?}");
                // Beyond the 1 m clamp the decrease is strict.
                if w[1].0 > w[0].0 + 1e-9 && w[0].0 >= 1.0 {
                    prop_assert!(w[1].1 < w[0].1, "{w:?}");
                }
            }
            // The cell arrays follow the same order.
            let far = Cell::new(0, 0);
            let near = paper().cell_containing(config.bs_position).unwrap();
            prop_assert!(map.se_cell(near) >= map.se_cell(far));
        }
    }
}
