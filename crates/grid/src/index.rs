//! Which obstacles can be nearest anywhere in a square block: exact distance
//! queries then look at a handful of shapes instead of all of them.

use crate::shape::Obstacle;
use nav_core::DVec2;

/// Fine blocks per side of a coarse block of [`BlockIndex::build`].
const COARSE: usize = 8;

/// Square blocks of side `block_m` tiling `[0, nbx·block_m] x [0, nby·block_m]`,
/// each with the obstacles that may be the nearest at some point of it.
#[derive(Clone, Debug)]
pub(crate) struct BlockIndex {
    block_m: f64,
    nbx: usize,
    nby: usize,
    /// Candidates of block (bx, by) are `ids[offsets[k]..offsets[k + 1]]`
    /// with k = by·nbx + bx, nearest at the block's centre first.
    offsets: Vec<usize>,
    ids: Vec<u32>,
    /// `floors[i]`: below every computed distance of obstacle `ids[i]` at
    /// any point of its block (see [`Candidates::nearest`]).
    floors: Vec<f64>,
}

/// One block's candidates, nearest at the block's centre first, each with a
/// floor under its computed distance anywhere in the block.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidates<'a> {
    ids: &'a [u32],
    floors: &'a [f64],
}

impl<'a> Candidates<'a> {
    pub(crate) fn ids(&self) -> &'a [u32] {
        self.ids
    }

    /// The candidates with their floors, in ascending floors.
    pub(crate) fn with_floors(&self) -> impl Iterator<Item = (u32, f64)> + 'a {
        self.ids.iter().copied().zip(self.floors.iter().copied())
    }

    /// The least `distance(k)` over the candidates: the same value as the
    /// fold over all of them, with most of them never asked. Candidates come
    /// in ascending floors, and one whose floor is above the least distance
    /// found so far cannot go below it (its computed distance is strictly
    /// above its floor), nor can any after it: the minimum is unchanged.
    #[inline]
    pub(crate) fn nearest(&self, distance: impl Fn(u32) -> f32) -> f32 {
        let mut best = f32::INFINITY;
        for (k, floor) in self.with_floors() {
            if floor > f64::from(best) {
                break;
            }
            best = best.min(distance(k));
        }
        best
    }
}

impl BlockIndex {
    /// `margin_m` must cover four times the rounding error of one distance
    /// query (see `build`); a larger one only costs speed.
    ///
    /// Each block's candidates are those within `2r + margin` of the
    /// nearest obstacle's distance at its centre (r its half diagonal). A
    /// block looks only at the candidates of the coarse block of
    /// [`COARSE`]² blocks around it, built by the same rule with a wider
    /// margin: every obstacle a block keeps is one its coarse block kept
    /// (below), so the candidates are exactly those of a scan over every
    /// obstacle, at a small fraction of its cost on a big hall.
    pub(crate) fn build(
        obstacles: &[Obstacle],
        nbx: usize,
        nby: usize,
        block_m: f64,
        margin_m: f64,
    ) -> Self {
        let (cbx, cby) = (nbx.div_ceil(COARSE), nby.div_ceil(COARSE));
        let all: Vec<u32> = (0..obstacles.len() as u32).collect();
        // Coarse block C around fine block b: |c_b - c_C| <= R - r for R, r
        // their half diagonals. An obstacle s that b keeps has
        // d_s(c_b) <= D(c_b) + 2r + m, so d_s(c_C) <= d_s(c_b) + (R - r)
        // and D(c_b) <= D(c_C) + (R - r) give d_s(c_C) <= D(c_C) + 2R + m,
        // up to the rounding of two more distances: the coarse margin is
        // twice the fine one, which covers four roundings by itself.
        let coarse_m = block_m * COARSE as f64;
        let coarse = if cbx * cby > 1 {
            Some(Self::scan(
                obstacles,
                cbx,
                cby,
                coarse_m,
                2.0 * margin_m,
                |_, _| &all,
            ))
        } else {
            None
        };
        let pool = |bx: usize, by: usize| match &coarse {
            Some(c) => c.block(bx / COARSE, by / COARSE).ids(),
            None => &all[..],
        };
        Self::scan(obstacles, nbx, nby, block_m, margin_m, pool)
    }

    /// The blocks of side `block_m`, each with the obstacles of `pool(bx,
    /// by)` that may be the nearest somewhere in it, nearest at the centre first.
    fn scan<'p>(
        obstacles: &[Obstacle],
        nbx: usize,
        nby: usize,
        block_m: f64,
        margin_m: f64,
        pool: impl Fn(usize, usize) -> &'p [u32],
    ) -> Self {
        let half_diagonal = block_m * std::f64::consts::FRAC_1_SQRT_2;
        let mut offsets = Vec::with_capacity(nbx * nby + 1);
        let mut ids = Vec::new();
        let mut floors = Vec::new();
        let mut d = Vec::new();
        let mut kept: Vec<(f64, u32)> = Vec::new();
        offsets.push(0);
        for by in 0..nby {
            for bx in 0..nbx {
                let c = DVec2::new(bx as f64 + 0.5, by as f64 + 0.5) * block_m;
                let pool = pool(bx, by);
                d.clear();
                d.extend(
                    pool.iter()
                        .map(|&k| f64::from(obstacles[k as usize].distance(c))),
                );
                let nearest = d.iter().copied().fold(f64::INFINITY, f64::min);
                // For p in the block, |p - c| <= r. If shape s is nearest at p
                // then d_s(c) <= d_s(p) + r = D(p) + r <= D(c) + 2r, with D the
                // distance to the nearest shape; computed distances may be off
                // by e each, four times along that chain, hence the margin.
                let keep = nearest + 2.0 * half_diagonal + margin_m;
                kept.clear();
                kept.extend(
                    d.iter()
                        .zip(pool)
                        .filter(|&(&dk, _)| dk <= keep)
                        .map(|(&dk, &k)| (dk, k)),
                );
                // Nearest first, ties by id: the order is a function of the
                // set, whatever order the pool came in. The floor: a point p
                // of the block has |p - c| <= r, so D_s(p) >= D_s(c) - r for
                // exact distances, and computed ones are off by at most a
                // quarter of the margin each.
                kept.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                ids.extend(kept.iter().map(|&(_, k)| k));
                floors.extend(kept.iter().map(|&(dk, _)| dk - half_diagonal - margin_m));
                offsets.push(ids.len());
            }
        }
        Self {
            block_m,
            nbx,
            nby,
            offsets,
            ids,
            floors,
        }
    }

    /// The candidates of the block that contains `p`, or `None` when `p` is
    /// off the tiled square (or not a number).
    #[inline]
    pub(crate) fn candidates(&self, p: DVec2) -> Option<Candidates<'_>> {
        let fx = p.x / self.block_m;
        let fy = p.y / self.block_m;
        if !(fx >= 0.0 && fy >= 0.0 && fx <= self.nbx as f64 && fy <= self.nby as f64) {
            return None;
        }
        // The far edge belongs to the last block, which is closed.
        let bx = (fx as usize).min(self.nbx - 1);
        let by = (fy as usize).min(self.nby - 1);
        Some(self.block(bx, by))
    }

    pub(crate) fn blocks(&self) -> (usize, usize) {
        (self.nbx, self.nby)
    }

    /// The candidates of block (bx, by).
    pub(crate) fn block(&self, bx: usize, by: usize) -> Candidates<'_> {
        let k = by * self.nbx + bx;
        let at = self.offsets[k]..self.offsets[k + 1];
        Candidates {
            ids: &self.ids[at.clone()],
            floors: &self.floors[at],
        }
    }

    /// Mean number of candidates per block.
    #[cfg(test)]
    pub(crate) fn mean_candidates(&self) -> f64 {
        self.ids.len() as f64 / (self.nbx * self.nby) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::shapes;
    use proptest::prelude::*;

    proptest! {
        /// The coarse-to-fine build keeps, block by block, exactly the
        /// obstacles a scan over all of them keeps, in the same order.
        #[test]
        fn the_coarse_pass_leaves_every_block_its_candidates(
            shapes in shapes(60.0, 40),
            nbx in 1usize..40,
            nby in 1usize..40,
            block_m in 0.2..3.0f64,
        ) {
            let obstacles: Vec<Obstacle> = shapes
                .iter()
                .filter_map(|s| Obstacle::new(s).ok())
                .collect();
            let all: Vec<u32> = (0..obstacles.len() as u32).collect();
            let margin = 1e-4;
            let built = BlockIndex::build(&obstacles, nbx, nby, block_m, margin);
            let scanned = BlockIndex::scan(&obstacles, nbx, nby, block_m, margin, |_, _| &all);
            prop_assert_eq!(built.offsets, scanned.offsets);
            prop_assert_eq!(built.ids, scanned.ids);
            prop_assert_eq!(built.floors, scanned.floors);
        }
    }
}
