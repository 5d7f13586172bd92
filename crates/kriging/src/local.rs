//! Local kriging (docs/model.md §1, "Maps learned from measurements",
//! "Above 4096"): the posterior at each query from the measurements nearest
//! its tile, for more measurements than exact kriging takes.
//!
//! The queries are grouped into square tiles of side `tile_m` (tile (i, j)
//! covers [i·s, (i+1)·s) × [j·s, (j+1)·s)); each tile conditions exactly on
//! the `neighbours` measurements nearest its centre (ties by index) and
//! answers its queries from that one factor. With no more measurements than
//! `neighbours` every tile takes them all, and the result is exact kriging's
//! to rounding. Far measurements are screened by the near ones: the error
//! against exact kriging is measured in `tests/local.rs`.
//!
//! Each tile's arithmetic runs in one fixed order and the tiles are
//! independent, so results do not depend on rayon's thread count.

use crate::{Estimate, Gudmundson, Kriging, KrigingError, check};
use glam::DVec2;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The neighbourhood of local kriging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalConfig {
    /// Measurements each tile conditions on.
    pub neighbours: usize,
    /// Side of the square tiles the queries are grouped in, m.
    pub tile_m: f64,
}

impl LocalConfig {
    /// 128 neighbours over tiles of 2.5 m (5 × 5 cells of the paper's
    /// lattice): within 0.05 dB RMS of exact kriging on 10⁴ measurements
    /// over the paper's hall, and an update in well under 100 ms there
    /// (docs/performance.md).
    pub const DEFAULT: LocalConfig = LocalConfig {
        neighbours: 128,
        tile_m: 2.5,
    };
}

/// Measurements ready for local kriging.
#[derive(Clone, Debug)]
pub struct Local {
    cov: Gudmundson,
    config: LocalConfig,
    points: Vec<DVec2>,
    noise_var_db2: Vec<f64>,
    residuals: Vec<f64>,
}

impl Local {
    /// Takes `residuals[j]` measured at `points[j]` with noise variance
    /// `noise_var_db2[j]` (dB²), any number of them.
    ///
    /// # Errors
    /// As [`Kriging::heteroscedastic`] (no limit on the count), and a
    /// neighbourhood of no measurement or a tile that is not a finite
    /// positive length.
    pub fn new(
        cov: Gudmundson,
        noise_var_db2: &[f64],
        points: &[DVec2],
        residuals: &[f64],
        config: LocalConfig,
    ) -> Result<Local, KrigingError> {
        check(cov, noise_var_db2, points, residuals)?;
        if config.neighbours == 0 {
            return Err(KrigingError::Parameter {
                what: "the neighbours of local kriging",
                got: 0.0,
            });
        }
        if !(config.tile_m.is_finite() && config.tile_m > 0.0) {
            return Err(KrigingError::Parameter {
                what: "the tile of local kriging",
                got: config.tile_m,
            });
        }
        Ok(Local {
            cov,
            config,
            points: points.to_vec(),
            noise_var_db2: noise_var_db2.to_vec(),
            residuals: residuals.to_vec(),
        })
    }

    /// The measurements taken.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The posterior at every point of `qs`, in order: mean and standard
    /// deviation, or the mean alone (`std_db` 0) without `with_std`.
    ///
    /// # Errors
    /// A tile's K singular: noise 0 and a repeated point among its
    /// neighbours.
    pub fn at_all(&self, qs: &[DVec2], with_std: bool) -> Result<Vec<Estimate>, KrigingError> {
        let s = self.config.tile_m;
        let mut tiles: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
        for (k, q) in qs.iter().enumerate() {
            // `as` saturates: a query beyond i64's tiles shares the last.
            let key = ((q.x / s).floor() as i64, (q.y / s).floor() as i64);
            tiles.entry(key).or_default().push(k);
        }
        let tiles: Vec<((i64, i64), Vec<usize>)> = tiles.into_iter().collect();
        let answered: Vec<Vec<Estimate>> = tiles
            .par_iter()
            .map(|&((i, j), ref members)| {
                let centre = DVec2::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
                let posterior = self.around(centre)?;
                Ok(members
                    .iter()
                    .map(|&k| {
                        if with_std {
                            posterior.at(qs[k])
                        } else {
                            Estimate {
                                mean_db: posterior.mean_at(qs[k]),
                                std_db: 0.0,
                            }
                        }
                    })
                    .collect())
            })
            .collect::<Result<_, KrigingError>>()?;
        let mut out = vec![
            Estimate {
                mean_db: 0.0,
                std_db: 0.0,
            };
            qs.len()
        ];
        for ((_, members), estimates) in tiles.iter().zip(answered) {
            for (&k, e) in members.iter().zip(estimates) {
                out[k] = e;
            }
        }
        Ok(out)
    }

    /// Exact kriging on the measurements nearest `centre`, in index order.
    fn around(&self, centre: DVec2) -> Result<Kriging, KrigingError> {
        let n = self.points.len();
        let m = self.config.neighbours.min(n);
        let mut near: Vec<(u64, usize)> = if m == n {
            (0..n).map(|j| (0, j)).collect()
        } else {
            // Squared distances are not negative, so their bits order them;
            // the index breaks ties.
            let mut all: Vec<(u64, usize)> = (self.points.iter().enumerate())
                .map(|(j, p)| (p.distance_squared(centre).to_bits(), j))
                .collect();
            all.select_nth_unstable(m - 1);
            all.truncate(m);
            all
        };
        near.sort_unstable_by_key(|&(_, j)| j);
        let pick = |v: &[f64]| -> Vec<f64> { near.iter().map(|&(_, j)| v[j]).collect() };
        let points: Vec<DVec2> = near.iter().map(|&(_, j)| self.points[j]).collect();
        Kriging::unchecked(
            self.cov,
            &pick(&self.noise_var_db2),
            &points,
            &pick(&self.residuals),
        )
        .map_err(|e| match e {
            // The index of the whole set, not of the tile's.
            KrigingError::Singular { index } => KrigingError::Singular {
                index: near[index].1,
            },
            other => other,
        })
    }
}
