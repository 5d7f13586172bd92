//! Which obstacles can be nearest anywhere in a square block: exact distance
//! queries then look at a handful of shapes instead of all of them.

use crate::shape::Obstacle;
use nav_core::DVec2;

/// Square blocks of side `block_m` tiling `[0, nbx·block_m] x [0, nby·block_m]`,
/// each with the obstacles that may be the nearest at some point of it.
#[derive(Clone, Debug)]
pub(crate) struct BlockIndex {
    block_m: f64,
    nbx: usize,
    nby: usize,
    /// Candidates of block (bx, by) are `ids[offsets[k]..offsets[k + 1]]`
    /// with k = by·nbx + bx.
    offsets: Vec<usize>,
    ids: Vec<u32>,
}

impl BlockIndex {
    /// `margin_m` must cover four times the rounding error of one distance
    /// query (see `build`); a larger one only costs speed.
    pub(crate) fn build(
        obstacles: &[Obstacle],
        nbx: usize,
        nby: usize,
        block_m: f64,
        margin_m: f64,
    ) -> Self {
        let half_diagonal = block_m * std::f64::consts::FRAC_1_SQRT_2;
        let mut offsets = Vec::with_capacity(nbx * nby + 1);
        let mut ids = Vec::new();
        let mut d = vec![0.0f64; obstacles.len()];
        offsets.push(0);
        for by in 0..nby {
            for bx in 0..nbx {
                let c = DVec2::new(bx as f64 + 0.5, by as f64 + 0.5) * block_m;
                for (dk, o) in d.iter_mut().zip(obstacles) {
                    *dk = f64::from(o.distance(c));
                }
                let nearest = d.iter().copied().fold(f64::INFINITY, f64::min);
                // For p in the block, |p - c| <= r. If shape s is nearest at p
                // then d_s(c) <= d_s(p) + r = D(p) + r <= D(c) + 2r, with D the
                // distance to the nearest shape; computed distances may be off
                // by e each, four times along that chain, hence the margin.
                let keep = nearest + 2.0 * half_diagonal + margin_m;
                ids.extend(
                    d.iter()
                        .enumerate()
                        .filter(|&(_, &dk)| dk <= keep)
                        .map(|(k, _)| k as u32),
                );
                offsets.push(ids.len());
            }
        }
        Self {
            block_m,
            nbx,
            nby,
            offsets,
            ids,
        }
    }

    /// The candidates of the block that contains `p`, or `None` when `p` is
    /// off the tiled square (or not a number).
    #[inline]
    pub(crate) fn candidates(&self, p: DVec2) -> Option<&[u32]> {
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
    pub(crate) fn block(&self, bx: usize, by: usize) -> &[u32] {
        let k = by * self.nbx + bx;
        &self.ids[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Mean number of candidates per block.
    #[cfg(test)]
    pub(crate) fn mean_candidates(&self) -> f64 {
        self.ids.len() as f64 / (self.nbx * self.nby) as f64
    }
}
