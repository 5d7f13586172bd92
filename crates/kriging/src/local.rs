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
    buckets: Buckets,
}

/// The measurements by square bucket, for the search of each tile's
/// nearest: bucket (i, j) of side `side` from `origin` holds
/// `order[starts[b]..starts[b + 1]]`, b = j·nx + i, in index order.
#[derive(Clone, Debug)]
struct Buckets {
    origin: DVec2,
    side: f64,
    nx: i64,
    ny: i64,
    starts: Vec<usize>,
    order: Vec<usize>,
}

impl Buckets {
    fn new(points: &[DVec2], tile_m: f64) -> Buckets {
        let (lo, hi) = points.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let (lo, extent) = if points.is_empty() {
            (DVec2::ZERO, DVec2::ZERO)
        } else {
            (lo, hi - lo)
        };
        // Buckets of the tile's side, widened so that there are at most
        // about four per measurement however spread out they are.
        let cap = 4.0 * points.len() as f64 + 16.0;
        let mut side = tile_m;
        while ((extent.x / side).floor() + 1.0) * ((extent.y / side).floor() + 1.0) > cap {
            side *= 2.0;
        }
        let nx = (extent.x / side).floor() as i64 + 1;
        let ny = (extent.y / side).floor() as i64 + 1;
        let bucket = |p: &DVec2| {
            let i = (((p.x - lo.x) / side).floor() as i64).clamp(0, nx - 1);
            let j = (((p.y - lo.y) / side).floor() as i64).clamp(0, ny - 1);
            (j * nx + i) as usize
        };
        let mut starts = vec![0usize; (nx * ny) as usize + 1];
        for p in points {
            starts[bucket(p) + 1] += 1;
        }
        for b in 1..starts.len() {
            starts[b] += starts[b - 1];
        }
        let mut fill = starts.clone();
        let mut order = vec![0usize; points.len()];
        for (j, p) in points.iter().enumerate() {
            let b = bucket(p);
            order[fill[b]] = j;
            fill[b] += 1;
        }
        Buckets {
            origin: lo,
            side,
            nx,
            ny,
            starts,
            order,
        }
    }

    /// The `m` points nearest `centre` by (squared distance, index), as
    /// (squared distance's bits, index): the same set as a scan of all.
    /// Rings of buckets are visited outwards; every point beyond ring r is
    /// at least r·side from `centre`, so once m candidates lie within that
    /// the rest cannot come nearer.
    fn nearest(&self, points: &[DVec2], centre: DVec2, m: usize) -> Vec<(u64, usize)> {
        let c = (centre - self.origin) / self.side;
        let (ci, cj) = (c.x.floor() as i64, c.y.floor() as i64);
        // The ring beyond which no bucket lies.
        let last = [ci, self.nx - 1 - ci, cj, self.ny - 1 - cj]
            .into_iter()
            .map(i64::abs)
            .max()
            .unwrap_or(0)
            + 1;
        let mut found: Vec<(u64, usize)> = Vec::with_capacity(4 * m);
        let mut scratch = Vec::new();
        for r in 0..=last {
            for j in (cj - r)..=(cj + r) {
                if !(0..self.ny).contains(&j) {
                    continue;
                }
                let edge = j == cj - r || j == cj + r;
                let mut i = ci - r;
                while i <= ci + r {
                    if (0..self.nx).contains(&i) {
                        let b = (j * self.nx + i) as usize;
                        for &k in &self.order[self.starts[b]..self.starts[b + 1]] {
                            found.push((points[k].distance_squared(centre).to_bits(), k));
                        }
                    }
                    // Inside the ring only its two ends.
                    i += if edge || i == ci + r { 1 } else { 2 * r };
                }
            }
            if found.len() >= m {
                scratch.clone_from(&found);
                scratch.select_nth_unstable(m - 1);
                let reach = r as f64 * self.side;
                if f64::from_bits(scratch[m - 1].0) <= reach * reach {
                    break;
                }
            }
        }
        found.select_nth_unstable(m - 1);
        found.truncate(m);
        found
    }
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
            buckets: Buckets::new(points, config.tile_m),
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
        // With no more measurements than neighbours every tile takes them
        // all: one factor serves (the same arithmetic as one per tile).
        let all = if self.points.len() <= self.config.neighbours {
            Some(self.around(DVec2::ZERO)?)
        } else {
            None
        };
        let answered: Vec<Vec<Estimate>> = tiles
            .par_iter()
            .map(|&((i, j), ref members)| {
                let centre = DVec2::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
                let own;
                let posterior = match &all {
                    Some(all) => all,
                    None => {
                        own = self.around(centre)?;
                        &own
                    }
                };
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
            self.buckets.nearest(&self.points, centre, m)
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The ring search finds the very set a scan of every point does,
        /// for clustered points, far outliers and centres outside them.
        #[test]
        fn the_ring_search_is_a_scan(
            raw in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0u8..4), 2..300),
            centre in (-80.0f64..180.0, -80.0f64..180.0),
            m in 1usize..64,
            tile in 0.3f64..9.0,
        ) {
            let points: Vec<DVec2> = raw
                .iter()
                .map(|&(u, v, kind)| match kind {
                    // A cluster, an aisle, the hall, and far away.
                    0 => DVec2::new(20.0 + 2.0 * u, 30.0 + 2.0 * v),
                    1 => DVec2::new(100.0 * u, 12.0 + 0.1 * v),
                    2 => DVec2::new(100.0 * u, 60.0 * v),
                    _ => DVec2::new(1e4 * u, -1e4 * v),
                })
                .collect();
            let m = m.min(points.len() - 1).max(1);
            let centre = DVec2::new(centre.0, centre.1);
            let mut got = Buckets::new(&points, tile).nearest(&points, centre, m);
            got.sort_unstable();
            let mut all: Vec<(u64, usize)> = (points.iter().enumerate())
                .map(|(j, p)| (p.distance_squared(centre).to_bits(), j))
                .collect();
            all.sort_unstable();
            all.truncate(m);
            prop_assert_eq!(got, all);
        }
    }
}
