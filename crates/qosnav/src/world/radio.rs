//! The radio model of a world ([`RadioModel`]): the base stations as the
//! radio crate's network, the shadowing and LOS generators, an imported map
//! (docs/model.md §1), and every trial's radio map built from them.

use super::WorldError;
use super::errors::{import_error, radio_error};
use nav_core::{DVec2, GridGeometry};
use radio::{
    Clutter, ImportedGrid, Interference, Link, LosModel, Network, PathLossModel, Quantity,
    RadioConfig, RadioGrid, Resampled, ShadowingField, ShadowingGenerator,
};
use scenario::{Los, PathLoss, Scenario, limits};
use std::sync::Arc;

/// What every trial's radio map is made from.
#[derive(Debug)]
pub(super) struct RadioModel {
    geometry: GridGeometry,
    /// The first base station's link (every station shares its shadowing
    /// parameters).
    pub(super) config: RadioConfig,
    /// Every base station, in the scenario's order.
    pub(super) network: Network,
    /// `None` when the scenario has no shadowing; built eagerly, since the
    /// torus search is where a lattice too fine for the decorrelation distance
    /// is found.
    pub(super) shadowing: Option<Arc<ShadowingGenerator>>,
    /// The unit-variance fields behind a probabilistic LOS state
    /// (docs/model.md §1, "LOS probability"); `None` without one.
    los: Option<Arc<ShadowingGenerator>>,
    /// Per station, its imported link's SNR without shadowing per cell
    /// (docs/model.md §1, "Imported maps"); `None` when path loss makes the
    /// map.
    imported: Option<Arc<Vec<Vec<f64>>>>,
    /// How many of the imported map's cells had no coverage and got the
    /// floor (`radio.import.floor_db`); 0 without an import.
    pub(super) floored: usize,
}

impl RadioModel {
    /// The model of `scenario` on `geometry`, its generators taken from
    /// `base` where they would be the same, and the result of building trial
    /// 0's map (kept apart, so that the caller reports it after the
    /// planners' settings, as a run would meet them).
    pub(super) fn build(
        scenario: &Scenario,
        geometry: GridGeometry,
        base: Option<&RadioModel>,
        array: Option<&[u8]>,
    ) -> Result<(RadioModel, Result<(), WorldError>), WorldError> {
        let network = network(scenario)?;
        let config = network.links()[0].config;
        let (imported, floored) = match &scenario.radio.import {
            Some(im) => {
                let links = import(scenario, im, &geometry, &network, array)?;
                let floored = links.iter().map(|r| r.floored).sum();
                let snr = links.into_iter().map(|r| r.snr_db).collect();
                (Some(Arc::new(snr)), floored)
            }
            None => (None, 0),
        };
        // An imported map has its own shadowing: the scenario's goes on top
        // only when asked.
        let shadowing_asked = scenario.radio.import.as_ref().is_none_or(|im| im.shadowing);
        let shadowing =
            if shadowing_asked && scenario.radio.shadowing.enabled && config.shadowing_std_db > 0.0
            {
                // The torus search fails only for a decorrelation distance long
                // against the lattice, so that is the field to name.
                let reusable = base.and_then(|b| {
                    b.shadowing.as_ref().filter(|g| {
                        *g.geometry() == geometry
                            && g.std_db() == config.shadowing_std_db
                            && g.decorrelation_m() == config.decorrelation_m
                    })
                });
                Some(match reusable {
                    Some(g) => Arc::clone(g),
                    None => Arc::new(ShadowingGenerator::for_config(&config, geometry).map_err(
                        |e| WorldError::parameter("radio.shadowing.decorrelation_m", e),
                    )?),
                })
            } else {
                None
            };
        let los = match config.los {
            LosModel::Probabilistic(c) => {
                let reusable = base.and_then(|b| {
                    b.los.as_ref().filter(|g| {
                        *g.geometry() == geometry && g.decorrelation_m() == c.correlation_m
                    })
                });
                Some(match reusable {
                    Some(g) => Arc::clone(g),
                    None => Arc::new(
                        ShadowingGenerator::new(geometry, 1.0, c.correlation_m).map_err(|e| {
                            WorldError::parameter("radio.clutter.los_correlation_m", e)
                        })?,
                    ),
                })
            }
            LosModel::Never | LosModel::Always => None,
        };
        let model = RadioModel {
            geometry,
            config,
            network,
            shadowing,
            los,
            imported,
            floored,
        };
        let trial_0 = model.radio_map(scenario, 0, 0, true).map(drop);
        Ok((model, trial_0))
    }

    /// See [`World::radio_map`](super::World::radio_map).
    pub(super) fn radio_map(
        &self,
        scenario: &Scenario,
        run_seed: u64,
        trial: u64,
        shadowing: bool,
    ) -> Result<RadioGrid, WorldError> {
        let stations = 0..self.station_count();
        let fields: Vec<ShadowingField> = match (&self.shadowing, shadowing) {
            (Some(generator), true) => stations
                .clone()
                .map(|b| generator.station_field(run_seed, trial, b))
                .collect(),
            _ => stations
                .clone()
                .map(|_| ShadowingField::zero(self.geometry))
                .collect(),
        };
        // The LOS state is part of the path loss: drawn with or without
        // shadowing.
        let los: Vec<ShadowingField> = match &self.los {
            Some(generator) => stations
                .map(|b| generator.los_field(run_seed, trial, b))
                .collect(),
            None => Vec::new(),
        };
        self.map_of(scenario, &fields, &los)
    }

    /// The number of base stations (at most `radio::MAX_STATIONS`, checked
    /// by the scenario).
    fn station_count(&self) -> u32 {
        self.network.links().len() as u32
    }

    /// See [`World::radio_map_pair`](super::World::radio_map_pair).
    pub(super) fn radio_map_pair(
        &self,
        scenario: &Scenario,
        run_seed: u64,
        pair: u64,
    ) -> Result<[RadioGrid; 2], WorldError> {
        if self.shadowing.is_none() && self.los.is_none() {
            let map = self.radio_map(scenario, run_seed, 0, false)?;
            return Ok([map.clone(), map]);
        }
        let mut fields = [Vec::new(), Vec::new()];
        let mut los = [Vec::new(), Vec::new()];
        for b in 0..self.station_count() {
            let zero = || ShadowingField::zero(self.geometry);
            let pair_fields = match &self.shadowing {
                Some(g) => g.station_field_pair(run_seed, pair, b),
                None => [zero(), zero()],
            };
            for (half, f) in fields.iter_mut().zip(pair_fields) {
                half.push(f);
            }
            if let Some(g) = &self.los {
                for (half, f) in los.iter_mut().zip(g.los_field_pair(run_seed, pair, b)) {
                    half.push(f);
                }
            }
        }
        // The two maps are independent: built at once.
        let (first, second) = rayon::join(
            || self.map_of(scenario, &fields[0], &los[0]),
            || self.map_of(scenario, &fields[1], &los[1]),
        );
        Ok([first?, second?])
    }

    fn map_of(
        &self,
        scenario: &Scenario,
        fields: &[ShadowingField],
        los: &[ShadowingField],
    ) -> Result<RadioGrid, WorldError> {
        match &self.imported {
            Some(snr) => {
                RadioGrid::imported_network(&self.network, self.geometry, snr.to_vec(), fields)
            }
            None => RadioGrid::with_network_los(&self.network, self.geometry, fields, los),
        }
        .map_err(|e| radio_error(scenario, e))
    }
}

/// Reads and resamples `radio.import` onto the lattice: per station, its
/// link's SNR without shadowing per cell (docs/model.md §1, "Imported
/// maps"). Station k's link is file k of a list, else the one file; within
/// a file, transmitter `tx[k]` of a list, else `tx`, else (several stations
/// and one file) transmitter k. Every refusal names the field and, for the
/// file's content, the file. `array`, when given, is the one npy file's
/// bytes, held by the caller.
fn import(
    s: &Scenario,
    im: &scenario::Import,
    geometry: &GridGeometry,
    network: &Network,
    array: Option<&[u8]>,
) -> Result<Vec<Resampled>, WorldError> {
    let paths = im.path.as_slice();
    let listed = matches!(im.path, scenario::OneOrEach::Each(_));
    if array.is_some() && (listed || im.format != scenario::ImportFormat::Npy) {
        return Err(WorldError::parameter(
            "radio.import",
            "an array held in memory is one npy file: give one path and format npy",
        ));
    }
    let quantity = match im.quantity() {
        scenario::ImportQuantity::PathGain => Quantity::PathGain,
        scenario::ImportQuantity::RssDbm => Quantity::RssDbm,
        scenario::ImportQuantity::SnrDb => Quantity::SnrDb,
    };
    let v = |a: Option<[f64; 2]>| a.map_or(DVec2::ZERO, |[x, y]| DVec2::new(x, y));
    // Each file is read once, however many stations take a layer of it.
    let mut read: Vec<Option<Vec<u8>>> = vec![None; paths.len()];
    let mut links = Vec::with_capacity(network.links().len());
    for (k, link) in network.links().iter().enumerate() {
        let f = if listed { k } else { 0 };
        let field = if listed {
            format!("radio.import.path[{f}]")
        } else {
            "radio.import.path".to_string()
        };
        let file = s
            .base_dir
            .as_deref()
            .unwrap_or(std::path::Path::new(""))
            .join(&paths[f]);
        let shown = file.display().to_string();
        let at_path =
            |e: &dyn std::fmt::Display| WorldError::parameter(&field, format!("{shown}: {e}"));
        // A regular file within the limit, checked before it is read
        // (docs/model.md §8, "Input files").
        let at_file = |e: infile::InputError| at_path(&e.problem);
        let tx = match &im.tx {
            Some(scenario::OneOrEach::Each(list)) => Some(list[k]),
            Some(scenario::OneOrEach::One(t)) => Some(*t),
            None if !listed && network.links().len() > 1 => Some(k as u64),
            None => None,
        };
        let grid = match im.format {
            scenario::ImportFormat::Npy => {
                if read[f].is_none() {
                    read[f] = Some(match array {
                        // The same limit as a file's (docs/model.md §8).
                        Some(bytes) if bytes.len() as u64 > limits::MAX_IMPORT_BYTES => {
                            return Err(at_path(&format_args!(
                                "{} bytes, more than the limit of {}",
                                bytes.len(),
                                limits::MAX_IMPORT_BYTES
                            )));
                        }
                        Some(bytes) => bytes.to_vec(),
                        None => infile::read_bounded(&file, limits::MAX_IMPORT_BYTES)
                            .map_err(at_file)?,
                    });
                }
                let bytes = read[f].as_deref().unwrap_or_default();
                ImportedGrid::from_npy(bytes, tx, v(im.center_m), v(im.size_m), v(im.cell_size_m))
            }
            scenario::ImportFormat::Csv => ImportedGrid::from_csv(
                &infile::read_text_bounded(&file, limits::MAX_IMPORT_BYTES).map_err(at_file)?,
            ),
        }
        .map_err(|e| import_error(&field, &shown, e))?
        // The file's positions are in the scenario's (the map's) frame.
        .shifted(s.origin());
        let c = &link.config;
        links.push(
            grid.snr_db_on(geometry, quantity, c.tx_power_dbm, c.noise_dbm, im.floor_db)
                .map_err(|e| import_error(&field, &shown, e))?,
        );
    }
    Ok(links)
}

/// The base stations of the scenario as the radio crate's network; a
/// station's refusal names its field.
fn network(s: &Scenario) -> Result<Network, WorldError> {
    // The shared parameters first, so that their refusal names `radio`; then
    // each station's own.
    radio_config(s)
        .validate()
        .map_err(|e| WorldError::parameter("radio", e))?;
    let links = s
        .stations()
        .iter()
        .map(|bs| Link {
            config: RadioConfig {
                // The engines' frame has its corner at (0, 0) (docs/model.md §2).
                bs_position: DVec2::new(bs.x_m, bs.y_m) - s.origin(),
                bs_height_m: bs.height_m,
                tx_power_dbm: s.radio.station_power_dbm(bs),
                ..radio_config(s)
            },
            channel: bs.channel,
        })
        .collect();
    let interference = match s.radio.interference {
        scenario::Interference::None => Interference::None,
        scenario::Interference::CoChannel => Interference::CoChannel,
    };
    Network::new(links, interference).map_err(|e| radio_error(s, e))
}

/// The link budget shared by every station, with the paper's station.
fn radio_config(s: &Scenario) -> RadioConfig {
    let r = &s.radio;
    let path_loss = match r.path_loss {
        PathLoss::InfShNlos { .. } => PathLossModel::InfShNlos,
        PathLoss::InfSlNlos { .. } => PathLossModel::InfSlNlos,
        PathLoss::InfDlNlos { .. } => PathLossModel::InfDlNlos,
        PathLoss::InfDhNlos { .. } => PathLossModel::InfDhNlos,
        PathLoss::InfLos => PathLossModel::InfLos,
        PathLoss::Custom { a, b_db, c } => PathLossModel::Custom { a, b_db, c },
    };
    RadioConfig {
        agv_height_m: s.agvs.antenna_height_m,
        tx_power_dbm: r.tx_power_dbm(),
        carrier_ghz: r.carrier_ghz,
        noise_dbm: r.noise_dbm,
        path_loss,
        // The scenario's validation insists on an explicit std for a custom model.
        shadowing_std_db: r
            .shadowing
            .std_db
            .or(path_loss.shadowing_std_db())
            .unwrap_or(0.0),
        decorrelation_m: r.shadowing.decorrelation_m,
        los: match r.path_loss.los() {
            Los::Never => LosModel::Never,
            Los::Always => LosModel::Always,
            Los::Probabilistic => {
                let c = r.resolved_clutter();
                LosModel::Probabilistic(Clutter {
                    density: c.density,
                    height_m: c.height_m,
                    size_m: c.size_m,
                    correlation_m: c.correlation_m,
                })
            }
        },
        ..RadioConfig::default()
    }
}
