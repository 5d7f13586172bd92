//! Obstacles given as a raster of blocked square pixels (a Nav2 map's
//! occupied cells, docs/model.md §2), with exact distances.
//!
//! The distance from p to pixel (a, b), the square [a·s, (a+1)·s] x
//! [b·s, (b+1)·s], is sqrt(dx_a(p.x)² + dy_b(p.y)²) with dx_a(x) =
//! max(0, a·s − x, x − (a+1)·s) and dy_b likewise: it separates by axis. So
//! the distance to the nearest blocked pixel is the minimum over rows b of
//! dy_b² + G_b(p.x)², G_b the 1-D distance to the nearest blocked pixel of
//! row b, which two precomputed arrays (the nearest blocked column at or left
//! of, and at or right of, every pixel) give in O(1).
//!
//! * A single query ([`PixelObstacles::distance`]) walks rows outward from
//!   p's row and stops once dy² alone exceeds the best so far: exact, at a
//!   cost proportional to the distance in pixels.
//! * The grid's raster of node distances
//!   ([`PixelObstacles::node_distances`]) is computed for a whole column of
//!   nodes at once: min over rows of G_b + dy_b(y)² is attained either inside
//!   the row holding y (value G_b) or at a row edge t_k = k·s, where it is
//!   min(G_{k−1}, G_k) + (y − t_k)²; the lower envelope of those parabolas
//!   (Felzenszwalb and Huttenlocher's 1-D distance transform over the edge
//!   sites) is evaluated at the nodes in linear time. Exact as well: the
//!   tests check it against the single query and both against brute force
//!   over every pixel square.
//!
//! Both are f64 throughout, exact up to the rounding of a·s and of the
//! squares (relative 1e-15), far below the f32 rounding of the shapes'
//! distances.

use nav_core::DVec2;

const NONE: u32 = u32::MAX;

/// Blocked square pixels of side `size_m` on `nx` x `ny` pixels, pixel (a, b)
/// covering [a·s, (a+1)·s] x [b·s, (b+1)·s] (row b = 0 at y = 0).
#[derive(Clone)]
pub struct PixelObstacles {
    nx: usize,
    ny: usize,
    size_m: f64,
    blocked_count: usize,
    /// Per pixel (row b outer), the nearest blocked column at or left of it
    /// in its row, or `NONE`.
    left: Vec<u32>,
    /// Likewise at or right of it.
    right: Vec<u32>,
}

impl std::fmt::Debug for PixelObstacles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PixelObstacles")
            .field("nx", &self.nx)
            .field("ny", &self.ny)
            .field("size_m", &self.size_m)
            .field("blocked_count", &self.blocked_count)
            .finish_non_exhaustive()
    }
}

/// Why a pixel raster cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PixelError {
    #[error("pixel size must be finite and positive, got {0} m")]
    BadSize(f64),
    #[error("{nx} x {ny} pixels need {expected} values, got {got}")]
    BadLength {
        nx: usize,
        ny: usize,
        expected: usize,
        got: usize,
    },
    #[error("{nx} x {ny} pixels: at most {} columns and rows", u32::MAX - 1)]
    TooLarge { nx: usize, ny: usize },
}

/// The pixel count of an `nx` x `ny` raster of side `size_m` given `got`
/// values, or why it cannot be used.
pub(crate) fn check_raster(
    nx: usize,
    ny: usize,
    size_m: f64,
    got: usize,
) -> Result<usize, PixelError> {
    if !(size_m.is_finite() && size_m > 0.0) {
        return Err(PixelError::BadSize(size_m));
    }
    if nx >= NONE as usize || ny >= NONE as usize {
        return Err(PixelError::TooLarge { nx, ny });
    }
    let expected = nx.checked_mul(ny).ok_or(PixelError::TooLarge { nx, ny })?;
    if got != expected {
        return Err(PixelError::BadLength {
            nx,
            ny,
            expected,
            got,
        });
    }
    Ok(expected)
}

impl PixelObstacles {
    /// `blocked[b·nx + a]` tells whether pixel (a, b) is an obstacle.
    pub fn new(nx: usize, ny: usize, size_m: f64, blocked: &[bool]) -> Result<Self, PixelError> {
        let expected = check_raster(nx, ny, size_m, blocked.len())?;
        let mut left = vec![NONE; expected];
        let mut right = vec![NONE; expected];
        for b in 0..ny {
            let row = b * nx..(b + 1) * nx;
            let mut last = NONE;
            for (a, k) in row.clone().enumerate() {
                if blocked[k] {
                    last = a as u32;
                }
                left[k] = last;
            }
            last = NONE;
            for (a, k) in row.enumerate().rev() {
                if blocked[k] {
                    last = a as u32;
                }
                right[k] = last;
            }
        }
        Ok(Self {
            nx,
            ny,
            size_m,
            blocked_count: blocked.iter().filter(|b| **b).count(),
            left,
            right,
        })
    }

    /// Columns and rows.
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The side of a pixel.
    pub fn pixel_m(&self) -> f64 {
        self.size_m
    }

    /// How many pixels are obstacles.
    pub fn blocked_count(&self) -> usize {
        self.blocked_count
    }

    /// Whether pixel (a, b) is an obstacle.
    pub fn is_blocked(&self, a: usize, b: usize) -> bool {
        self.left[b * self.nx + a] == a as u32
    }

    /// Width and height of the raster.
    pub fn extent_m(&self) -> DVec2 {
        DVec2::new(self.nx as f64, self.ny as f64) * self.size_m
    }

    /// The distance along one axis from `x` to the interval of pixel `k`.
    #[inline]
    fn gap(&self, k: u32, x: f64) -> f64 {
        let lo = f64::from(k) * self.size_m;
        let hi = f64::from(k + 1) * self.size_m;
        (lo - x).max(x - hi).max(0.0)
    }

    /// The pixel index along an axis of `n` pixels that holds `x`, clamped.
    #[inline]
    fn clamp_index(&self, x: f64, n: usize) -> usize {
        let f = (x / self.size_m).floor();
        if f <= 0.0 {
            0
        } else if f >= (n - 1) as f64 {
            n - 1
        } else {
            f as usize
        }
    }

    /// The distance from `x` to the nearest blocked pixel of row `b`, or
    /// infinity.
    #[inline]
    fn row_gap(&self, b: usize, x: f64) -> f64 {
        let k = b * self.nx + self.clamp_index(x, self.nx);
        let (l, r) = (self.left[k], self.right[k]);
        let mut best = f64::INFINITY;
        if l != NONE {
            best = self.gap(l, x);
        }
        if r != NONE {
            best = best.min(self.gap(r, x));
        }
        best
    }

    /// The exact distance from `p` to the nearest blocked pixel (0 inside
    /// one), infinite without any; NaN for NaN.
    pub fn distance(&self, p: DVec2) -> f64 {
        if p.is_nan() {
            return f64::NAN;
        }
        if self.blocked_count == 0 || !p.is_finite() {
            return f64::INFINITY;
        }
        let b0 = self.clamp_index(p.y, self.ny);
        let mut best2 = f64::INFINITY;
        // dy grows monotonically away from p's (clamped) row, so each walk
        // stops at the first row whose dy² alone is no better.
        for b in b0..self.ny {
            let dy = self.gap(b as u32, p.y);
            if dy * dy >= best2 {
                break;
            }
            let dx = self.row_gap(b, p.x);
            best2 = best2.min(dx * dx + dy * dy);
        }
        for b in (0..b0).rev() {
            let dy = self.gap(b as u32, p.y);
            if dy * dy >= best2 {
                break;
            }
            let dx = self.row_gap(b, p.x);
            best2 = best2.min(dx * dx + dy * dy);
        }
        best2.sqrt()
    }

    /// Exact distances at the nodes (a·h, b·h), a = 0..=nx, b = 0..=ny, row
    /// by row (b outer), as the grid's distance field stores them.
    pub(crate) fn node_distances(&self, h: f64, nx: usize, ny: usize) -> Vec<f32> {
        let row = nx + 1;
        let mut out = vec![f32::INFINITY; row * (ny + 1)];
        if self.blocked_count == 0 {
            return out;
        }
        let s = self.size_m;
        // Per node column: G_b² for every pixel row, the edge sites' values,
        // and the lower envelope (sites v, boundaries z) over the finite ones.
        let mut g2 = vec![0.0f64; self.ny];
        let mut v: Vec<(f64, f64)> = Vec::with_capacity(self.ny + 1);
        let mut z: Vec<f64> = Vec::with_capacity(self.ny + 2);
        for a in 0..=nx {
            let x = a as f64 * h;
            for (b, g) in g2.iter_mut().enumerate() {
                let d = self.row_gap(b, x);
                *g = d * d;
            }
            v.clear();
            z.clear();
            for k in 0..=self.ny {
                let below = if k > 0 { g2[k - 1] } else { f64::INFINITY };
                let above = if k < self.ny { g2[k] } else { f64::INFINITY };
                let f = below.min(above);
                if !f.is_finite() {
                    continue;
                }
                let q = k as f64 * s;
                // Where the parabola of (q, f) overtakes the envelope's last.
                loop {
                    let Some(&(qv, fv)) = v.last() else {
                        z.push(f64::NEG_INFINITY);
                        break;
                    };
                    let cross = ((f + q * q) - (fv + qv * qv)) / (2.0 * (q - qv));
                    if cross <= z[z.len() - 1] {
                        v.pop();
                        z.pop();
                    } else {
                        z.push(cross);
                        break;
                    }
                }
                v.push((q, f));
            }
            let mut j = 0;
            for b in 0..=ny {
                let y = b as f64 * h;
                let mut best2 = f64::INFINITY;
                if !v.is_empty() {
                    while j + 1 < v.len() && z[j + 1] < y {
                        j += 1;
                    }
                    let (q, f) = v[j];
                    best2 = f + (y - q) * (y - q);
                }
                // Inside a row the row's own gap counts with dy = 0.
                if y >= 0.0 && y < self.ny as f64 * s {
                    let r = self.clamp_index(y, self.ny);
                    if self.gap(r as u32, y) == 0.0 {
                        best2 = best2.min(g2[r]);
                    }
                }
                out[b * row + a] = best2.sqrt() as f32;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Brute force over every blocked pixel square, the formula written out.
    fn brute(blocked: &[bool], nx: usize, s: f64, p: DVec2) -> f64 {
        let mut best = f64::INFINITY;
        for (k, _) in blocked.iter().enumerate().filter(|(_, b)| **b) {
            let (a, b) = ((k % nx) as f64, (k / nx) as f64);
            let dx = (a * s - p.x).max(p.x - (a + 1.0) * s).max(0.0);
            let dy = (b * s - p.y).max(p.y - (b + 1.0) * s).max(0.0);
            best = best.min((dx * dx + dy * dy).sqrt());
        }
        best
    }

    #[test]
    fn one_pixel() {
        let px = PixelObstacles::new(3, 2, 0.5, &[false, true, false, false, false, false])
            .expect("raster");
        assert_eq!(px.distance(DVec2::new(0.75, 0.25)), 0.0);
        assert_eq!(px.distance(DVec2::new(0.5, 0.5)), 0.0);
        assert_eq!(px.distance(DVec2::new(0.75, 1.5)), 1.0);
        assert_eq!(px.distance(DVec2::new(-3.0, 0.25)), 3.5);
        assert_eq!(px.distance(DVec2::new(1.0 + 3.0, 0.5 + 4.0)), 5.0);
        assert!(px.is_blocked(1, 0) && !px.is_blocked(0, 0));
        let empty = PixelObstacles::new(2, 2, 1.0, &[false; 4]).expect("raster");
        assert_eq!(empty.distance(DVec2::new(1.0, 1.0)), f64::INFINITY);
        assert!(PixelObstacles::new(2, 2, 1.0, &[false; 3]).is_err());
        assert!(PixelObstacles::new(2, 2, 0.0, &[false; 4]).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The single query and the column transform both equal brute force
        /// over all pixel squares, inside the raster, on its edges and beyond.
        #[test]
        fn exact_against_brute_force(
            nx in 1usize..12,
            ny in 1usize..12,
            density in 0.0f64..0.5,
            seed in any::<u64>(),
            h_parts in 1usize..4,
        ) {
            let s = 0.05;
            let mut state = seed | 1;
            let blocked: Vec<bool> = (0..nx * ny)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state % 1000) as f64 / 1000.0 < density
                })
                .collect();
            let px = PixelObstacles::new(nx, ny, s, &blocked).expect("raster");
            // Nodes at h = s / parts, one column and row beyond the raster.
            let h = s / h_parts as f64;
            let (fx, fy) = (nx * h_parts + 1, ny * h_parts + 1);
            let nodes = px.node_distances(h, fx, fy);
            for b in 0..=fy {
                for a in 0..=fx {
                    let p = DVec2::new(a as f64 * h, b as f64 * h);
                    let want = brute(&blocked, nx, s, p);
                    let got = px.distance(p);
                    prop_assert!(got == want || (got - want).abs() <= 1e-12, "{p}: {got} vs {want}");
                    let node = f64::from(nodes[b * (fx + 1) + a]);
                    prop_assert!(
                        (node.is_infinite() && want.is_infinite()) || (node - want).abs() <= 1e-6,
                        "node {p}: {node} vs {want}"
                    );
                }
            }
            for k in 0..50u32 {
                let p = DVec2::new(
                    (f64::from(k * 37 % 101) / 100.0) * (nx as f64 * s + 0.4) - 0.2,
                    (f64::from(k * 53 % 97) / 96.0) * (ny as f64 * s + 0.4) - 0.2,
                );
                let (got, want) = (px.distance(p), brute(&blocked, nx, s, p));
                prop_assert!(got == want || (got - want).abs() <= 1e-12, "{p}: {got} vs {want}");
            }
        }
    }
}
