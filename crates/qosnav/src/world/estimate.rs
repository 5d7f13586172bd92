//! Radio maps learned from measurements (docs/model.md §1, "Maps learned
//! from measurements"): the measurements of `radio.estimate`, the kriging
//! posterior of a trial's map, and the map the planners plan on.

use super::{World, WorldError};
use ::radio::{LosModel, RadioGrid, ShadowingField};

use kriging::Gudmundson;
use nav_core::seed::{Stream, stream_seed};
use nav_core::{DVec2, GridGeometry, RadioMap};
use rand_core::SeedableRng;
use rand_pcg::Pcg64Mcg;
use scenario::limits;

/// Measurements of SNR: positions in the engines' frame, values in dB,
/// each of one station's link without interference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measurements {
    pub points: Vec<DVec2>,
    pub snr_db: Vec<f64>,
    /// The station whose link each measures (0 with one station).
    pub station: Vec<u32>,
}

impl Measurements {
    /// How many measure station `b`'s link: with the online fleet, whose
    /// every report measures every station, the cells it measured.
    pub fn of_station(&self, b: u32) -> usize {
        self.station.iter().filter(|&&s| s == b).count()
    }
}

/// The posterior of one trial's map, cell by cell (index order), and the
/// map the planners plan on.
#[derive(Clone, Debug)]
pub struct Estimated {
    /// Posterior mean of SNR, dB; with several stations the SINR of the
    /// posterior mean links, under the scenario's interference.
    pub snr_db: Vec<f64>,
    /// Posterior standard deviation, dB, of the (serving station's) link
    /// (`None` when not asked for).
    pub std_db: Option<Vec<f64>>,
    /// SNR mean − k·std as a radio map: what the planners see.
    pub map: RadioGrid,
    /// The measurements conditioned on.
    pub measurements: Measurements,
}

/// Reads `radio.estimate.measurements`: a CSV with header `x_m,y_m,snr_db`
/// (map frame), or `x_m,y_m,snr_db,bs` (required with several stations:
/// the station, from 0), each row inside the area, at most
/// [`limits::MAX_MEASUREMENTS`] rows.
pub(super) fn read_measurements(
    path: &std::path::Path,
    origin: DVec2,
    geometry: &GridGeometry,
    stations: usize,
) -> Result<Measurements, WorldError> {
    const FIELD: &str = "radio.estimate.measurements";
    let shown = path.display().to_string();
    let fail = |why: String| WorldError::parameter(FIELD, format!("{shown}: {why}"));
    let text = infile::read_text_bounded(path, limits::MAX_MEASUREMENT_BYTES)
        .map_err(|e| fail(e.problem.to_string()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|h| h.split(',').map(str::trim).collect())
        .unwrap_or_default();
    let with_bs = match header.as_slice() {
        ["x_m", "y_m", "snr_db"] if stations == 1 => false,
        ["x_m", "y_m", "snr_db", "bs"] => true,
        _ if stations > 1 => {
            return Err(fail(format!(
                "with {stations} stations the header must be x_m,y_m,snr_db,bs, got `{}`",
                header.join(",")
            )));
        }
        _ => {
            return Err(fail(format!(
                "the header must be x_m,y_m,snr_db (or x_m,y_m,snr_db,bs), got `{}`",
                header.join(",")
            )));
        }
    };
    let columns = if with_bs { 4 } else { 3 };
    let mut m = Measurements::default();
    for (k, line) in lines.enumerate() {
        let row = k + 2;
        if m.points.len() as u64 == limits::MAX_MEASUREMENTS {
            return Err(fail(format!(
                "more than {} measurements",
                limits::MAX_MEASUREMENTS
            )));
        }
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .filter(|v| v.len() == columns)
            .ok_or_else(|| {
                fail(format!(
                    "line {row}: expected {columns} finite numbers, got `{line}`"
                ))
            })?;
        let station = if with_bs { values[3] } else { 0.0 };
        if !(station >= 0.0 && station < stations as f64 && station.fract() == 0.0) {
            return Err(fail(format!(
                "line {row}: bs {station} is not a station (0 to {})",
                stations - 1
            )));
        }
        let p = DVec2::new(values[0], values[1]) - origin;
        if !geometry.contains(p) {
            return Err(fail(format!(
                "line {row}: ({}, {}) m is outside the area",
                values[0], values[1]
            )));
        }
        m.points.push(p);
        m.snr_db.push(values[2]);
        m.station.push(station as u32);
    }
    if m.points.is_empty() {
        return Err(fail("no measurement in the file".into()));
    }
    Ok(m)
}

impl World {
    /// The measurements trial `trial` of a run seeded `run_seed` knows: the
    /// file's, or `samples` distinct free cells drawn uniformly from the
    /// trial's own stream, each the true map's SNR at the cell centre plus
    /// noise of `noise_std_db` from the same stream (docs/model.md §1).
    /// `None` without `radio.estimate`.
    /// `truth` is the trial's own map ([`World::radio_map`]).
    pub fn measurements(
        &self,
        run_seed: u64,
        trial: u64,
        truth: &RadioGrid,
    ) -> Result<Option<Measurements>, WorldError> {
        let Some(e) = &self.scenario.radio.estimate else {
            return Ok(None);
        };
        if let Some(m) = &self.measurements {
            return Ok(Some(m.as_ref().clone()));
        }
        let n = e.samples.unwrap_or(0) as usize;
        let free: Vec<usize> = (self.planning_map().free_mask().iter().enumerate())
            .filter_map(|(k, &f)| f.then_some(k))
            .collect();
        if n > free.len() {
            return Err(WorldError::parameter(
                "radio.estimate.samples",
                format!(
                    "{n} measurements at distinct free cells, but the map has {} free cells",
                    free.len()
                ),
            ));
        }
        let mut rng = Pcg64Mcg::seed_from_u64(stream_seed(run_seed, trial, Stream::Measurements));
        // A partial Fisher-Yates shuffle: the first n of a uniform order.
        let mut cells = free;
        for k in 0..n {
            let pick = k + (rand_core::Rng::next_u64(&mut rng) % (cells.len() - k) as u64) as usize;
            cells.swap(k, pick);
        }
        let g = self.geometry();
        // Every station's link is measured at each cell, noise drawn cell
        // by cell, station by station.
        let stations = self.network().links().len();
        let links: Vec<Vec<f64>> = (0..stations)
            .map(|b| truth.link_snr_db_cells(b).unwrap_or_default())
            .collect();
        let mut m = Measurements::default();
        let mut noise = Vec::with_capacity(n * stations + 1);
        while noise.len() < n * stations {
            let (a, b) = ::radio::normal_pair(&mut rng);
            noise.extend([a, b]);
        }
        for (k, &c) in cells[..n].iter().enumerate() {
            for (b, link) in links.iter().enumerate() {
                m.points.push(g.centre(g.cell(c)));
                m.snr_db
                    .push(link[c] + e.noise_std_db * noise[k * stations + b]);
                // At most MAX_STATIONS, far below u32::MAX.
                m.station.push(b as u32);
            }
        }
        Ok(Some(m))
    }

    /// The kriging posterior of trial `trial`'s map from its measurements
    /// (docs/model.md §1, "Maps learned from measurements"): the prior mean
    /// is the map without shadowing, the field's covariance the scenario's
    /// shadowing. `with_std` asks for the standard deviation even when the
    /// planners' map does not need it (`confidence_k` 0). `None` without
    /// `radio.estimate`.
    pub fn estimate(
        &self,
        run_seed: u64,
        trial: u64,
        with_std: bool,
    ) -> Result<Option<Estimated>, WorldError> {
        if self.scenario.radio.estimate.is_none() {
            return Ok(None);
        }
        let truth = self.radio_map(run_seed, trial, true)?;
        self.estimate_given(run_seed, trial, &truth, with_std)
    }

    /// [`World::estimate`] with the trial's own map at hand (`truth`, from
    /// [`World::radio_map`] or [`World::radio_map_pair`]).
    pub fn estimate_given(
        &self,
        run_seed: u64,
        trial: u64,
        truth: &RadioGrid,
        with_std: bool,
    ) -> Result<Option<Estimated>, WorldError> {
        let Some(e) = self.scenario.radio.estimate.clone() else {
            return Ok(None);
        };
        let Some(measurements) = self.measurements(run_seed, trial, truth)? else {
            return Ok(None);
        };
        let prior = self.radio_map(run_seed, trial, false)?;
        let config = self.radio_config();
        let cov = Gudmundson {
            std_db: config.shadowing_std_db,
            decorrelation_m: config.decorrelation_m,
        };
        let g = self.geometry();
        let centres: Vec<DVec2> = (0..g.len()).map(|k| g.centre(g.cell(k))).collect();
        let need_std = with_std || e.confidence_k > 0.0;
        // Each station's link on its own: its fields are independent.
        let stations = self.network().links().len();
        let (mut means, mut stds) = (Vec::with_capacity(stations), Vec::with_capacity(stations));
        for b in 0..stations {
            let mine =
                (0..measurements.points.len()).filter(|&j| measurements.station[j] as usize == b);
            let (points, residuals): (Vec<DVec2>, Vec<f64>) = mine
                .map(|j| {
                    let p = measurements.points[j];
                    (
                        p,
                        measurements.snr_db[j] - prior.link_snr_db_at(b, p).unwrap_or(0.0),
                    )
                })
                .unzip();
            let noise = vec![e.noise_std_db * e.noise_std_db; points.len()];
            let posterior =
                kriging::posterior_at(cov, &noise, &points, &residuals, &centres, need_std)
                    .map_err(|err| WorldError::parameter("radio.estimate", err))?;
            let prior_link = prior.link_snr_db_cells(b).unwrap_or_default();
            let mean: Vec<f64> = posterior.iter().map(|x| x.mean_db).collect();
            let std = need_std.then(|| posterior.iter().map(|x| x.std_db).collect::<Vec<f64>>());
            means.push(
                prior_link
                    .iter()
                    .zip(&mean)
                    .map(|(p, m)| p + m)
                    .collect::<Vec<f64>>(),
            );
            stds.push(std);
        }
        let mean_map = self.estimated_grid(means.clone())?;
        let serving = mean_map.serving_cells().to_vec();
        let std: Option<Vec<f64>> = need_std.then(|| {
            (0..g.len())
                .map(|k| stds[serving[k] as usize].as_ref().map_or(0.0, |s| s[k]))
                .collect()
        });
        let snr_db = mean_map.snr_db_cells().to_vec();
        let map = if e.confidence_k > 0.0 {
            self.estimated_grid(cautious(&means, &stds, e.confidence_k))?
        } else {
            mean_map
        };
        Ok(Some(Estimated {
            snr_db,
            std_db: std,
            map,
            measurements,
        }))
    }

    /// The planners' map of estimated links (each station's SNR in dB at
    /// every cell centre, its whole link): combined as the scenario combines
    /// links (association to the strongest, its interference), every link
    /// LOS-free, since the estimate is the link itself (docs/model.md §1).
    pub(super) fn estimated_grid(&self, links: Vec<Vec<f64>>) -> Result<RadioGrid, WorldError> {
        let network = ::radio::Network::new(
            (self.network().links().iter())
                .map(|l| ::radio::Link {
                    config: ::radio::RadioConfig {
                        los: LosModel::Never,
                        ..l.config
                    },
                    channel: l.channel,
                })
                .collect(),
            self.network().interference(),
        )
        .map_err(|err| WorldError::parameter("radio.estimate", err))?;
        let zero = vec![ShadowingField::zero(self.geometry()); links.len()];
        RadioGrid::imported_network(&network, self.geometry(), links, &zero)
            .map_err(|err| WorldError::parameter("radio.estimate", err))
    }

    /// Whether the fleet learns its map as it drives
    /// (`radio.estimate.online`; docs/model.md §1, "The online fleet").
    pub fn learns_online(&self) -> bool {
        (self.scenario.radio.estimate.as_ref()).is_some_and(|e| e.online.is_some())
    }

    /// How many measurements `radio.estimate.measurements` holds (0 without
    /// a file).
    pub fn measurements_in_file(&self) -> usize {
        self.measurements.as_ref().map_or(0, |m| m.points.len())
    }

    /// The map the planners plan on in trial `trial`: the estimate's with
    /// `radio.estimate`, else the trial's own (docs/model.md §1).
    pub fn planners_map(&self, run_seed: u64, trial: u64) -> Result<RadioGrid, WorldError> {
        let truth = self.radio_map(run_seed, trial, true)?;
        Ok(match self.estimate_given(run_seed, trial, &truth, false)? {
            Some(e) => e.map,
            None => truth,
        })
    }
}

/// Each station's link mean − k·std where its std is known: what the
/// planners plan on with `confidence_k` k (docs/model.md §1).
pub(super) fn cautious(means: &[Vec<f64>], stds: &[Option<Vec<f64>>], k: f64) -> Vec<Vec<f64>> {
    (means.iter().zip(stds))
        .map(|(m, s)| match s {
            Some(s) => m.iter().zip(s).map(|(m, s)| m - k * s).collect(),
            None => m.clone(),
        })
        .collect()
}

/// A global planner that plans on `known` whatever map it is handed: how a
/// fleet whose planners know only the estimate runs on the true map, which
/// the simulation scores (docs/model.md §1, "Maps learned from
/// measurements"). Plans are still functions of the task and the maps, so a
/// trial's memo of them stays exact.
#[derive(Clone, Copy)]
pub struct Knowing<'a> {
    pub planner: &'a dyn nav_core::GlobalPlanner,
    pub known: &'a dyn RadioMap,
}

impl std::fmt::Debug for Knowing<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Knowing({})", self.planner.name())
    }
}

impl nav_core::GlobalPlanner for Knowing<'_> {
    fn name(&self) -> &str {
        self.planner.name()
    }

    fn plan(
        &self,
        request: &nav_core::PlanRequest,
        map: &dyn nav_core::PlanningMap,
        _truth: &dyn RadioMap,
        reservations: &dyn nav_core::Reservations,
    ) -> Result<nav_core::Trajectory, nav_core::PlanError> {
        self.planner.plan(request, map, self.known, reservations)
    }

    fn reads_peers(&self) -> bool {
        self.planner.reads_peers()
    }

    fn plan_among(
        &self,
        request: &nav_core::PlanRequest,
        map: &dyn nav_core::PlanningMap,
        _truth: &dyn RadioMap,
        reservations: &dyn nav_core::Reservations,
        peers: &[nav_core::Peer<'_>],
    ) -> Result<nav_core::Trajectory, nav_core::PlanError> {
        self.planner
            .plan_among(request, map, self.known, reservations, peers)
    }
}
