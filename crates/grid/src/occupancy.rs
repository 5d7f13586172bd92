use crate::field::DistanceField;
use crate::index::BlockIndex;
use crate::pixels::PixelObstacles;
use crate::shape::{Obstacle, Shape, ShapeError, box_shift_squared};
use crate::zones::SpeedZones;
use nav_core::{Cell, DVec2, GridGeometry, MapError, PlanningMap};
use rayon::prelude::*;

/// The distance field's step is the largest divisor of the grid step that is
/// at most this, so that cell corners are raster nodes.
pub const TARGET_FIELD_STEP_M: f64 = 0.1;

/// More raster nodes than this (128 MiB of f32) is refused rather than
/// allocated.
pub const MAX_FIELD_NODES: u64 = 1 << 25;

/// Raster intervals per side of an index block: small blocks prune better,
/// large ones cost fewer block-centre queries.
const NODES_PER_BLOCK: usize = 8;

/// Why an [`OccupancyGrid`] cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GridError {
    #[error("obstacle {index}: {reason}")]
    Obstacle { index: usize, reason: ShapeError },
    #[error("pixel obstacles of {got_m} m do not fit the area: {reason}")]
    Pixels { got_m: f64, reason: &'static str },
    #[error("clearance must be finite and non-negative, got {0} m")]
    BadClearance(f64),
    #[error("distance-field step must be finite and positive, got {0} m")]
    BadFieldStep(f64),
    #[error(
        "distance-field step {step_m} m needs {nodes} raster nodes, more than the {MAX_FIELD_NODES} allowed"
    )]
    FieldTooLarge { step_m: f64, nodes: u64 },
    #[error("speed zones of {width_m} m x {height_m} m do not fit the area")]
    ZonesTooLarge { width_m: f64, height_m: f64 },
}

/// The planning map built from obstacle shapes (docs/model.md §2).
///
/// A cell is free when the exact distance from its centre to every obstacle is
/// at least the clearance (and, for a zero clearance, when its centre is not
/// in or on an obstacle). [`PlanningMap::obstacle_distance`] reads a bilinear
/// raster; [`PlanningMap::exact_obstacle_distance`] asks parry2d.
#[derive(Clone)]
pub struct OccupancyGrid {
    geometry: GridGeometry,
    clearance_m: f64,
    shapes: Vec<Shape>,
    obstacles: Vec<Obstacle>,
    /// Obstacles as blocked pixels (a Nav2 map), beside the shapes.
    pixels: Option<PixelObstacles>,
    /// `None` without obstacles: the distance is then infinite everywhere,
    /// and a raster of infinities would interpolate to NaN.
    field: Option<DistanceField>,
    field_step_m: f64,
    index: Option<BlockIndex>,
    /// Bound on the rounding error of one exact query on the raster.
    roundoff_m: f64,
    free: Vec<bool>,
    free_count: usize,
    /// Speed zones (docs/model.md §2, "Speed zones") and their factor per
    /// cell, or none.
    zones: Option<(SpeedZones, Vec<f64>)>,
}

impl std::fmt::Debug for OccupancyGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The per-cell and per-node arrays would bury everything else.
        f.debug_struct("OccupancyGrid")
            .field("geometry", &self.geometry)
            .field("clearance_m", &self.clearance_m)
            .field("shapes", &self.shapes)
            .field("field_step_m", &self.field_step_m)
            .field("free_count", &self.free_count)
            .finish_non_exhaustive()
    }
}

impl OccupancyGrid {
    /// Builds the map with the default field step (see [`TARGET_FIELD_STEP_M`]).
    pub fn new(
        geometry: GridGeometry,
        shapes: &[Shape],
        clearance_m: f64,
    ) -> Result<Self, GridError> {
        Self::with_field_step(geometry, shapes, clearance_m, default_field_step(&geometry))
    }

    /// Builds the map with a distance-field raster of step `field_step_m`;
    /// [`PlanningMap::distance_error_bound_m`] grows as `field_step_m / √2`.
    pub fn with_field_step(
        geometry: GridGeometry,
        shapes: &[Shape],
        clearance_m: f64,
        field_step_m: f64,
    ) -> Result<Self, GridError> {
        Self::build(geometry, shapes, None, clearance_m, field_step_m)
    }

    /// Builds the map with obstacles given as blocked pixels as well as
    /// shapes (docs/model.md §2, "Maps from Nav2"), with the default field
    /// step. The pixel raster is anchored at the area's corner (0, 0) and
    /// must lie within the area.
    pub fn with_pixels(
        geometry: GridGeometry,
        shapes: &[Shape],
        pixels: PixelObstacles,
        clearance_m: f64,
    ) -> Result<Self, GridError> {
        let extent = pixels.extent_m();
        let fits = |len: f64, area: f64| len <= area * (1.0 + 1e-12);
        if !(fits(extent.x, geometry.width_m()) && fits(extent.y, geometry.height_m())) {
            return Err(GridError::Pixels {
                got_m: pixels.pixel_m(),
                reason: "the raster is larger than the area",
            });
        }
        Self::build(
            geometry,
            shapes,
            Some(pixels),
            clearance_m,
            default_field_step(&geometry),
        )
    }

    fn build(
        geometry: GridGeometry,
        shapes: &[Shape],
        pixels: Option<PixelObstacles>,
        clearance_m: f64,
        field_step_m: f64,
    ) -> Result<Self, GridError> {
        let obstacles = shapes
            .iter()
            .enumerate()
            .map(|(index, s)| {
                Obstacle::new(s).map_err(|reason| GridError::Obstacle { index, reason })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if !(clearance_m.is_finite() && clearance_m >= 0.0) {
            return Err(GridError::BadClearance(clearance_m));
        }
        if !(field_step_m.is_finite() && field_step_m > 0.0) {
            return Err(GridError::BadFieldStep(field_step_m));
        }
        // Whole intervals covering the area; the tolerance keeps 50 / 0.1
        // (500.00000000000006 in binary) at 500.
        let intervals = |len: f64| ((len / field_step_m) * (1.0 - 1e-12)).ceil().max(1.0);
        let (fx, fy) = (
            intervals(geometry.width_m()),
            intervals(geometry.height_m()),
        );
        let nodes = (fx + 1.0) * (fy + 1.0);
        if nodes > MAX_FIELD_NODES as f64 {
            return Err(GridError::FieldTooLarge {
                step_m: field_step_m,
                nodes: nodes as u64,
            });
        }
        let (nx, ny) = (fx as usize, fy as usize);

        let mut roundoff_m = roundoff_bound(&obstacles, nx, ny, field_step_m);
        // The pixels' distances are f64, rounded once to f32 in the raster:
        // at most 2^-24 of the longest distance on it, well within 2^-20·L
        // for L the raster's diagonal (see the crate documentation).
        let pixels = pixels.filter(|p| p.blocked_count() > 0);
        if pixels.is_some() {
            let diagonal = (nx as f64 * field_step_m).hypot(ny as f64 * field_step_m);
            roundoff_m = roundoff_m.max(diagonal * (-20f64).exp2());
        }
        let mut grid = Self {
            geometry,
            clearance_m,
            shapes: shapes.to_vec(),
            roundoff_m,
            obstacles,
            pixels,
            field: None,
            field_step_m,
            index: None,
            free: Vec::new(),
            free_count: 0,
            zones: None,
        };
        if !grid.obstacles.is_empty() {
            let (nbx, nby) = (nx.div_ceil(NODES_PER_BLOCK), ny.div_ceil(NODES_PER_BLOCK));
            grid.index = Some(BlockIndex::build(
                &grid.obstacles,
                nbx,
                nby,
                NODES_PER_BLOCK as f64 * field_step_m,
                8.0 * grid.roundoff_m,
            ));
        }
        if !grid.obstacles.is_empty() || grid.pixels.is_some() {
            let mut values = grid.node_distances(nx, ny);
            if let Some(pixels) = &grid.pixels {
                let from_pixels = pixels.node_distances(field_step_m, nx, ny);
                let stored = values.chunks_exact_mut(DistanceField::stride(nx));
                for (row, pixel_row) in stored.zip(from_pixels.chunks_exact(nx + 1)) {
                    for (v, p) in row.iter_mut().zip(pixel_row) {
                        *v = v.min(*p);
                    }
                }
            }
            grid.field = Some(DistanceField::from_padded(field_step_m, nx, ny, values));
        }
        grid.free = (0..geometry.len())
            .into_par_iter()
            .map(|k| {
                let d = grid.exact_obstacle_distance(geometry.centre(geometry.cell(k)));
                d >= clearance_m && d > 0.0
            })
            .collect();
        grid.free_count = grid.free.iter().filter(|f| **f).count();
        Ok(grid)
    }

    /// The map with speed zones (docs/model.md §2, "Speed zones"), their
    /// raster anchored at the area's corner (0, 0) like the pixel obstacles;
    /// a raster without a factor below 1 leaves the map without zones.
    pub fn with_speed_zones(mut self, zones: SpeedZones) -> Result<Self, GridError> {
        let extent = zones.extent_m();
        let g = &self.geometry;
        let fits = |len: f64, area: f64| len <= area * (1.0 + 1e-12);
        if !(fits(extent.x, g.width_m()) && fits(extent.y, g.height_m())) {
            return Err(GridError::ZonesTooLarge {
                width_m: extent.x,
                height_m: extent.y,
            });
        }
        self.zones = (zones.limited_pixels() > 0).then(|| {
            let per_cell = zones.per_cell(g);
            (zones, per_cell)
        });
        Ok(self)
    }

    /// The speed zones, if any pixel limits the speed.
    pub fn speed_zones(&self) -> Option<&SpeedZones> {
        self.zones.as_ref().map(|(z, _)| z)
    }

    /// The obstacles as given.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The pixel obstacles, if any pixel is blocked.
    pub fn pixels(&self) -> Option<&PixelObstacles> {
        self.pixels.as_ref()
    }

    /// Number of cells free for global planning.
    pub fn free_count(&self) -> usize {
        self.free_count
    }

    /// The clearance a free cell's centre keeps from every obstacle.
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// Step of the distance-field raster.
    pub fn field_step_m(&self) -> f64 {
        self.field_step_m
    }

    /// Exact distances at the raster nodes, row by row, block by block so
    /// that each block's candidates are looked up once. Rows of blocks are
    /// independent and run on rayon's threads: every node's value is the
    /// same function of its position whatever the thread.
    ///
    /// A block takes its candidates nearest first and stops at the first
    /// whose floor is above the largest value of the block so far: no node
    /// of the block can then go lower (see [`crate::index::Candidates::nearest`]). A
    /// rectangle's distances come from one shift per column and per row
    /// ([`box_shift_squared`]), the same bits as a query per node in a loop
    /// the compiler vectorises.
    ///
    /// The values come laid out as [`DistanceField::from_padded`] takes them:
    /// node (a, b) at `b·stride + a`, the padding left for it to fill.
    fn node_distances(&self, nx: usize, ny: usize) -> Vec<f32> {
        let row = DistanceField::stride(nx);
        let mut values = vec![f32::INFINITY; row * (ny + 2)];
        let Some(index) = &self.index else {
            return values;
        };
        let (nbx, nby) = index.blocks();
        // Block b owns nodes [b·B, (b + 1)·B), the last one also its far edge.
        let span = |b: usize, nb: usize, n: usize| {
            b * NODES_PER_BLOCK..if b + 1 == nb {
                n + 1
            } else {
                (b + 1) * NODES_PER_BLOCK
            }
        };
        let h = self.field_step_m;
        let block_row = |by: usize, out: &mut [f32]| {
            let first = by * NODES_PER_BLOCK;
            let (mut sx, mut sy) = (Vec::new(), Vec::new());
            for bx in 0..nbx {
                let (xs, ys) = (span(bx, nbx, nx), span(by, nby, ny));
                let rows = || {
                    ys.clone().map(|b| {
                        let at = (b - first) * row;
                        (b, at + xs.start..at + xs.end)
                    })
                };
                let mut largest = f32::INFINITY;
                for (k, floor) in index.block(bx, by).with_floors() {
                    if floor > f64::from(largest) {
                        break;
                    }
                    let o = &self.obstacles[k as usize];
                    let c = o.centre();
                    match o.box_half_extents() {
                        Some(half) => {
                            let shift = |node: usize, centre: f64, half: f32| {
                                box_shift_squared((node as f64 * h - centre) as f32, half)
                            };
                            sx.clear();
                            sx.extend(xs.clone().map(|a| shift(a, c.x, half.x)));
                            sy.clear();
                            sy.extend(ys.clone().map(|b| shift(b, c.y, half.y)));
                            for ((_, at), &y) in rows().zip(&sy) {
                                for (v, &x) in out[at].iter_mut().zip(&sx) {
                                    *v = v.min((x + y).sqrt());
                                }
                            }
                        }
                        None => {
                            for (b, at) in rows() {
                                for (v, a) in out[at].iter_mut().zip(xs.clone()) {
                                    let p = DVec2::new(a as f64 * h, b as f64 * h);
                                    *v = v.min(o.distance(p));
                                }
                            }
                        }
                    }
                    largest = rows()
                        .flat_map(|(_, at)| out[at].iter().copied())
                        .fold(0.0, f32::max);
                }
            }
        };
        let (head, last) = values.split_at_mut((nby - 1) * NODES_PER_BLOCK * row);
        let last = &mut last[..(ny + 1 - (nby - 1) * NODES_PER_BLOCK) * row];
        head.par_chunks_mut(NODES_PER_BLOCK * row)
            .enumerate()
            .for_each(|(by, out)| block_row(by, out));
        block_row(nby - 1, last);
        values
    }

    /// The minimum over the block's candidates, or over all obstacles off
    /// the indexed square. Both give the same value: the nearest obstacle is
    /// always a candidate.
    fn indexed_distance(&self, p: DVec2) -> f32 {
        match self.index.as_ref().and_then(|ix| ix.candidates(p)) {
            Some(ids) => ids.nearest(|k| self.obstacles[k as usize].distance(p)),
            None => self.brute_force_distance(p),
        }
    }

    fn brute_force_distance(&self, p: DVec2) -> f32 {
        self.obstacles
            .iter()
            .map(|o| o.distance(p))
            .fold(f32::INFINITY, f32::min)
    }

    /// The free cell nearest to `p`, scanning square rings around `c`, the
    /// cell that contains `p`, until no farther ring can hold a nearer centre.
    fn nearest_free_from(&self, p: DVec2, c: Cell) -> Result<Cell, MapError> {
        if self.free_count == 0 {
            return Err(MapError::NoFreeCell);
        }
        let g = &self.geometry;
        let h = g.step_m();
        let (nx, ny) = (i64::from(g.nx()), i64::from(g.ny()));
        let (ci, cj) = (i64::from(c.i), i64::from(c.j));
        let max_ring = ci.max(nx - 1 - ci).max(cj).max(ny - 1 - cj);
        // (squared distance, flat index): the flat index runs j outer, i
        // inner, so the smaller pair wins a tie (docs/model.md §2).
        let mut best: Option<(f64, usize)> = None;
        let consider = |best: &mut Option<(f64, usize)>, i: i64, j: i64| {
            if i < 0 || j < 0 || i >= nx || j >= ny {
                return;
            }
            let cell = Cell::new(i as u32, j as u32);
            let k = g.index(cell);
            if self.free[k] {
                // The same expression as the brute-force reference, so that
                // ties are ties in floating point too.
                let d2 = g.centre(cell).distance_squared(p);
                if best.is_none_or(|b| (d2, k) < b) {
                    *best = Some((d2, k));
                }
            }
        };
        for r in 1..=max_ring {
            if let Some((d2, _)) = best {
                // p lies in the closed cell c, so every centre of ring r is at
                // least (r - 1/2)·h away; the slack keeps rounding from
                // skipping an exact tie.
                let lower = (r as f64 - 0.5) * h;
                if lower * lower > d2 * (1.0 + 1e-9) {
                    break;
                }
            }
            for i in ci - r..=ci + r {
                consider(&mut best, i, cj - r);
                consider(&mut best, i, cj + r);
            }
            for j in cj - r + 1..cj + r {
                consider(&mut best, ci - r, j);
                consider(&mut best, ci + r, j);
            }
        }
        best.map(|(_, k)| g.cell(k)).ok_or(MapError::NoFreeCell)
    }
}

/// The default raster step: the grid step divided by the fewest whole parts
/// that bring it to [`TARGET_FIELD_STEP_M`] or below.
pub fn default_field_step(geometry: &GridGeometry) -> f64 {
    let step = geometry.step_m();
    step / (step / TARGET_FIELD_STEP_M * (1.0 - 1e-12)).ceil().max(1.0)
}

/// A bound on |parry2d's f32 distance - the true distance| for any point of
/// the raster and any obstacle. The local point is rounded to f32 (half an
/// ulp of its magnitude per coordinate), the shape's parameters too, and the
/// closed-form query adds a few roundings of the same magnitude L, the
/// largest reach from a shape's centre to a raster corner plus its radius.
/// 2^-20·L is sixteen units of f32 rounding (2^-24·L each); against f64
/// references the unit tests observe up to 2^-22·L.
fn roundoff_bound(obstacles: &[Obstacle], nx: usize, ny: usize, step_m: f64) -> f64 {
    let (w, h) = (nx as f64 * step_m, ny as f64 * step_m);
    let corners = [
        DVec2::ZERO,
        DVec2::new(w, 0.0),
        DVec2::new(0.0, h),
        DVec2::new(w, h),
    ];
    let reach = obstacles
        .iter()
        .map(|o| {
            corners
                .iter()
                .map(|c| c.distance(o.centre()))
                .fold(0.0, f64::max)
                + o.bounding_radius_m()
        })
        .fold(1.0, f64::max);
    reach * (-20f64).exp2()
}

impl PlanningMap for OccupancyGrid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn free_mask(&self) -> &[bool] {
        &self.free
    }

    fn nearest_free(&self, p: DVec2) -> Result<Cell, MapError> {
        let c = self
            .geometry
            .cell_containing(p)
            .ok_or(MapError::Outside(p))?;
        self.nearest_free_from(p, c)
    }

    #[inline]
    fn obstacle_distance(&self, p: DVec2) -> f64 {
        match &self.field {
            Some(field) => field
                .sample(p)
                .unwrap_or_else(|| self.exact_obstacle_distance(p)),
            None => f64::INFINITY,
        }
    }

    fn has_speed_zones(&self) -> bool {
        self.zones.is_some()
    }

    fn speed_factor(&self, p: DVec2) -> f64 {
        self.zones.as_ref().map_or(1.0, |(z, _)| z.at(p))
    }

    fn cell_speed_factor(&self, c: Cell) -> f64 {
        self.zones
            .as_ref()
            .map_or(1.0, |(_, per_cell)| per_cell[self.geometry.index(c)])
    }

    /// h/√2 + 3ε for raster step h and f32 rounding ε of one parry2d query;
    /// the proof is in the crate documentation.
    fn distance_error_bound_m(&self) -> f64 {
        self.field_step_m * std::f64::consts::FRAC_1_SQRT_2 + 3.0 * self.roundoff_m
    }

    fn exact_obstacle_distance(&self, p: DVec2) -> f64 {
        if p.is_nan() {
            return f64::NAN;
        }
        if !p.is_finite() {
            // Infinitely far from every bounded shape; f32 would give NaN.
            return f64::INFINITY;
        }
        let shapes = f64::from(self.indexed_distance(p));
        match &self.pixels {
            Some(pixels) => shapes.min(pixels.distance(p)),
            None => shapes,
        }
    }
}

#[cfg(test)]
mod tests;
