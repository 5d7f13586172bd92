//! The online fleet (docs/model.md §1, "The online fleet"): every AGV
//! measures every station's link at each sampling time, its reports are
//! binned by cell, and the planners' map is the kriging posterior of the
//! bins, updated every `radio.estimate.online.every_s`.

use super::estimate::cautious;
use super::{Estimated, Measurements, World, WorldError};
use ::radio::RadioGrid;
use kriging::{Gudmundson, Local, LocalConfig};
use nav_core::seed::{Stream, stream_seed};
use nav_core::{DVec2, LearnError, Learner, RadioMap};
use rand_core::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::collections::BTreeMap;

/// The neighbourhood of the online updates: 64 measurements per tile of
/// 2.5 m, a quarter of the default's cost per update for 0.045 dB RMS
/// against exact kriging on 10⁴ measurements (0.0099 dB with 128;
/// docs/model.md §1, "The online fleet").
const NEIGHBOURHOOD: LocalConfig = LocalConfig {
    neighbours: 64,
    tile_m: LocalConfig::DEFAULT.tile_m,
};

/// The reports of one station's link in one cell: their count, the sum of
/// their residuals (measurement less the prior at the point) and of their
/// positions.
#[derive(Clone, Copy, Debug, Default)]
struct Bin {
    count: u32,
    residual_db: f64,
    position: DVec2,
}

/// A fleet that learns its hall as it drives: a [`Learner`] over one trial.
#[derive(Debug)]
pub struct Online<'w> {
    world: &'w World,
    /// The trial's own map, which the AGVs measure.
    truth: &'w RadioGrid,
    /// The map without shadowing: the prior mean.
    prior: RadioGrid,
    cov: Gudmundson,
    noise_std_db: f64,
    every_s: f64,
    confidence_k: f64,
    rng: Pcg64Mcg,
    /// A normal draw left over from the last pair.
    spare: Option<f64>,
    /// Per station, the bins by cell index.
    bins: Vec<BTreeMap<usize, Bin>>,
    /// Reports since the last update.
    fresh: bool,
    /// The next update is due at the first sampling time at or after
    /// `next · every_s`.
    next: u64,
    /// The free cells and their centres: the cells the planners read.
    free: Vec<(usize, DVec2)>,
    map: RadioGrid,
    /// Updates made, reports taken.
    pub updates: u64,
    pub reports: u64,
}

impl<'w> Online<'w> {
    /// The learner of trial `trial` of a run seeded `run_seed`, whose map
    /// is `truth`; at t = 0 the planners know the prior alone. `None`
    /// without `radio.estimate.online`.
    pub fn new(
        world: &'w World,
        run_seed: u64,
        trial: u64,
        truth: &'w RadioGrid,
    ) -> Result<Option<Online<'w>>, WorldError> {
        let Some(e) = &world.scenario().radio.estimate else {
            return Ok(None);
        };
        let Some(online) = e.online else {
            return Ok(None);
        };
        let config = world.radio_config();
        let prior = world.radio_map(run_seed, trial, false)?;
        let stations = world.network().links().len();
        let links = (0..stations)
            .map(|b| prior.link_snr_db_cells(b).unwrap_or_default())
            .collect::<Vec<_>>();
        let g = world.geometry();
        let free = (world.planning_map().free_mask().iter().enumerate())
            .filter(|&(_, &f)| f)
            .map(|(k, _)| (k, g.centre(g.cell(k))))
            .collect();
        let sigma = config.shadowing_std_db;
        // The prior's std is σ everywhere.
        let std = vec![Some(vec![sigma; g.len()]); stations];
        let map = world.estimated_grid(cautious(&links, &std, e.confidence_k))?;
        Ok(Some(Online {
            world,
            truth,
            prior,
            cov: Gudmundson {
                std_db: sigma,
                decorrelation_m: config.decorrelation_m,
            },
            noise_std_db: e.noise_std_db,
            every_s: online.every_s,
            confidence_k: e.confidence_k,
            rng: Pcg64Mcg::seed_from_u64(stream_seed(run_seed, trial, Stream::Measurements)),
            spare: None,
            bins: vec![BTreeMap::new(); stations],
            fresh: false,
            next: 1,
            free,
            map,
            updates: 0,
            reports: 0,
        }))
    }

    fn normal(&mut self) -> f64 {
        if let Some(x) = self.spare.take() {
            return x;
        }
        let (a, b) = ::radio::normal_pair(&mut self.rng);
        self.spare = Some(b);
        a
    }

    /// Every station's link, prior plus posterior mean, at every cell, and
    /// its std (with `with_std`): the posterior of the bins at `cells`
    /// (index, centre); the other cells keep the prior (mean 0, std σ).
    #[allow(clippy::type_complexity)]
    fn links(
        &self,
        cells: &[(usize, DVec2)],
        with_std: bool,
    ) -> Result<(Vec<Vec<f64>>, Vec<Option<Vec<f64>>>), WorldError> {
        let g = self.world.geometry();
        let tau2 = self.noise_std_db * self.noise_std_db;
        let queries: Vec<DVec2> = cells.iter().map(|&(_, p)| p).collect();
        let (mut means, mut stds) = (Vec::new(), Vec::new());
        for (b, bins) in self.bins.iter().enumerate() {
            let mut link = self.prior.link_snr_db_cells(b).unwrap_or_default();
            let (mut points, mut residuals, mut var) = (Vec::new(), Vec::new(), Vec::new());
            // A bin is the mean of its reports at their mean position, of
            // noise τ²/m (docs/model.md §1, "The online fleet").
            for bin in bins.values() {
                let n = f64::from(bin.count);
                points.push(bin.position / n);
                residuals.push(bin.residual_db / n);
                var.push(tau2 / n);
            }
            let posterior = Local::new(self.cov, &var, &points, &residuals, NEIGHBOURHOOD)
                .and_then(|l| l.at_all(&queries, with_std))
                .map_err(|err| WorldError::parameter("radio.estimate.online", err))?;
            let mut std = with_std.then(|| vec![self.cov.std_db; g.len()]);
            for (&(k, _), e) in cells.iter().zip(&posterior) {
                link[k] += e.mean_db;
                if let Some(std) = &mut std {
                    std[k] = e.std_db;
                }
            }
            means.push(link);
            stds.push(std);
        }
        Ok((means, stds))
    }

    /// An update: the planners' map from every report so far, at the free
    /// cells, the only ones a plan reads.
    fn update(&mut self) -> Result<(), WorldError> {
        let (means, stds) = self.links(&self.free, self.confidence_k > 0.0)?;
        self.map = self
            .world
            .estimated_grid(cautious(&means, &stds, self.confidence_k))?;
        self.updates += 1;
        Ok(())
    }

    /// The posterior of every report so far at every cell, as
    /// [`World::estimate`] gives it for fixed measurements: what the fleet
    /// knows now. Its measurements are the bins (mean position, prior
    /// plus mean residual).
    pub fn estimated(&self) -> Result<Estimated, WorldError> {
        let g = self.world.geometry();
        let cells: Vec<(usize, DVec2)> = (0..g.len()).map(|k| (k, g.centre(g.cell(k)))).collect();
        let (means, stds) = self.links(&cells, true)?;
        let mean_map = self.world.estimated_grid(means.clone())?;
        let serving = mean_map.serving_cells();
        let std_db = (0..g.len())
            .map(|k| {
                stds[serving[k] as usize]
                    .as_ref()
                    .map_or(self.cov.std_db, |s| s[k])
            })
            .collect();
        let mut measurements = Measurements::default();
        for (b, bins) in self.bins.iter().enumerate() {
            for bin in bins.values() {
                let n = f64::from(bin.count);
                let p = bin.position / n;
                measurements.points.push(p);
                measurements
                    .snr_db
                    .push(self.prior.link_snr_db_at(b, p).unwrap_or(0.0) + bin.residual_db / n);
                // At most MAX_STATIONS, far below u32::MAX.
                measurements.station.push(b as u32);
            }
        }
        Ok(Estimated {
            snr_db: mean_map.snr_db_cells().to_vec(),
            std_db: Some(std_db),
            map: self
                .world
                .estimated_grid(cautious(&means, &stds, self.confidence_k))?,
            measurements,
        })
    }
}

impl Learner for Online<'_> {
    fn observe(&mut self, t_s: f64, positions: &[DVec2]) -> Result<bool, LearnError> {
        let g = self.world.geometry();
        // AGV by AGV, station by station: one noise draw each.
        for &p in positions {
            let Some(cell) = g.cell_containing(p) else {
                continue;
            };
            let k = g.index(cell);
            for b in 0..self.bins.len() {
                let (Some(truth), Some(prior)) = (
                    self.truth.link_snr_db_at(b, p),
                    self.prior.link_snr_db_at(b, p),
                ) else {
                    continue;
                };
                let y = truth + self.noise_std_db * self.normal();
                let bin = self.bins[b].entry(k).or_default();
                bin.count += 1;
                bin.residual_db += y - prior;
                bin.position += p;
                self.reports += 1;
                self.fresh = true;
            }
        }
        // Due at the first sampling time at or after next · every_s; a
        // tolerance of a nanosecond absorbs k·Δt's rounding.
        if t_s + 1e-9 < self.next as f64 * self.every_s {
            return Ok(false);
        }
        while self.next as f64 * self.every_s <= t_s + 1e-9 {
            self.next += 1;
        }
        if !self.fresh {
            return Ok(false);
        }
        self.fresh = false;
        self.update().map_err(|e| LearnError(e.to_string()))?;
        Ok(true)
    }

    fn known(&self) -> &dyn RadioMap {
        &self.map
    }
}
