//! The roadmap a fleet under priority coordination moves on (docs/model.md
//! §5, "The fleet under priority coordination"): vertices in the planners'
//! free cells, a triangular lattice at least a pitch apart, every transport
//! point one of them; edges along free segments or round corners of free
//! cells, thinned to a Gabriel graph without crossings.

use lifelong::{Graph, GraphError, Vertex};
use nav_core::{Cell, DVec2, GridGeometry, MapError, Num, PlanningMap};

const NONE: u32 = u32::MAX;

/// How far below the clearance two corner triangles may be found by
/// [`Roadmap::separate_corners`] and still count as apart: rounding, not
/// geometry (docs/model.md §5, "Rounded corners").
const ROUNDING_M: f64 = 1e-9;

/// The roadmap's pitch by default: 2 m, twice D_hit of the paper, so that two
/// AGVs on neighbouring vertices stand 2 m apart, and on the open lattice
/// agents on vertex-disjoint edges √3 m (near obstacles less: docs/model.md
/// §5, "The fleet under priority coordination").
pub const DEFAULT_PITCH_M: f64 = 2.0;

/// Why a roadmap cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadmapError {
    #[error("roadmap pitch must be positive, finite and at least the grid step, got {} m", Num(*.0))]
    BadPitch(f64),
    #[error("roadmap clearance must be finite and not negative, got {} m", Num(*.0))]
    BadClearance(f64),
    #[error("transport point {index}: {error}")]
    Point { index: usize, error: MapError },
    #[error("roadmap graph: {0}")]
    Graph(#[from] GraphError),
}

/// A graph in the free space of a [`PlanningMap`], with the position of every
/// vertex. Vertex k < points is transport point k, at the point itself.
#[derive(Clone, Debug)]
pub struct Roadmap {
    graph: Graph,
    positions: Vec<DVec2>,
    points: usize,
    /// Per cell of the lattice, the vertex nearest through free cells (8
    /// moves, ties to the lower vertex), and for a cell that is not free
    /// the label of the free cell nearest to it; NONE only where no vertex
    /// reaches.
    nearest: Vec<u32>,
    geometry: GridGeometry,
    pitch_m: f64,
    /// The clearance from obstacles every edge keeps (the AGVs' D_hit).
    clearance_m: f64,
    /// Per cell, the map's speed factor (docs/model.md §2, "Keepout and
    /// speed zones"), or none when the map has no zones.
    speed: Option<Vec<f64>>,
    /// Per vertex w with k neighbours, entry i·k + j: how far before and
    /// after w an AGV may start and end an arc from its i-th neighbour to
    /// its j-th (docs/model.md §5, "Rounded corners"), 0 where it stops and
    /// turns on the spot.
    corners: Vec<Vec<f64>>,
    /// Per vertex u and its k-th neighbour w, the release distance with the
    /// corners at u rounded (docs/model.md §5, "Rounded corners"): at least
    /// [`Roadmap::release_m`]'s at the clearance.
    corner_release: Vec<Vec<f64>>,
}

/// What the guarantee of docs/model.md §5 asks of a roadmap, as found.
#[derive(Clone, Debug, PartialEq)]
pub struct Conditions {
    pub vertices: usize,
    pub edges: usize,
    /// Whether every transport point lies in one connected piece.
    pub points_connected: bool,
    /// Cut vertices (whose removal splits the roadmap), in increasing order.
    pub cut_vertices: Vec<Vertex>,
    /// The clearance the roadmap was built for (the AGVs' D_hit).
    pub clearance_m: f64,
    /// The smallest distance between two edges without a shared end, or a
    /// vertex and an edge not ending at it, when below the clearance (else
    /// some value at least the clearance; infinite without such a pair):
    /// how near two AGVs on the roadmap can come while they hold distinct
    /// vertices (docs/model.md §5, "Driving the roadmap").
    pub closest_m: f64,
    /// Edges, counted in each direction, along which an AGV never gets the
    /// clearance from its tail's other edges to release its tail before it
    /// reaches its head.
    pub unreleasable: usize,
}

impl Conditions {
    /// Whether the guarantee holds for `agents` AGVs: Causal-PIBT's
    /// reachability (one connected, biconnected roadmap with more vertices
    /// than agents) and the separation of AGVs driving it (edges at least
    /// the clearance apart, every tail releasable on its edge).
    pub fn hold_for(&self, agents: usize) -> bool {
        self.points_connected
            && self.cut_vertices.is_empty()
            && agents < self.vertices
            && self.spaced()
    }

    /// Whether AGVs driving the roadmap keep the clearance from each other.
    pub fn spaced(&self) -> bool {
        self.closest_m >= self.clearance_m && self.unreleasable == 0
    }
}

impl Roadmap {
    /// The roadmap of `map`'s free cells for the transport points `points`,
    /// vertices `pitch_m` apart (docs/model.md §5, "Priority coordination"):
    ///
    /// 1. every transport point is a vertex, at the point itself;
    /// 2. then the points of a triangular lattice that lie in free cells,
    ///    then, in row order, the centre of every other free cell, each
    ///    taken if no vertex so far is nearer than the pitch;
    /// 3. two vertices within 2·pitch + √2·Δ of each other are joined when
    ///    the segment between them stays `clearance_m` from every obstacle
    ///    (the AGVs drive it: docs/model.md §5, "Driving the roadmap"), and
    ///    every point of it lies in a free cell (sampled at Δ/4) or free
    ///    cells link their cells round a corner ([`free_path`]); the joined
    ///    pair stays unless a third
    ///    vertex joined to both lies in or on the circle whose diameter the
    ///    segment is (the Gabriel rule), and of those, shortest first, an
    ///    edge is kept unless it meets one kept already or runs through a
    ///    third vertex ([`planar`]);
    /// 4. pieces without a transport point are dropped, then, again and
    ///    again, vertices other than transport points with at most one
    ///    neighbour (dead ends nobody needs to enter).
    pub fn build(
        map: &dyn PlanningMap,
        points: &[DVec2],
        pitch_m: f64,
        clearance_m: f64,
    ) -> Result<Self, RoadmapError> {
        let mut roadmap = Self::build_graph(map, points, pitch_m, clearance_m)?;
        (roadmap.corners, roadmap.corner_release) = roadmap.corner_table(map);
        Ok(roadmap)
    }

    /// The [`Conditions`] of the roadmap [`Roadmap::build`] would build,
    /// without its rounded corners, which they do not read: for weighing
    /// pitches against each other at a fraction of a build's cost.
    pub fn conditions_at(
        map: &dyn PlanningMap,
        points: &[DVec2],
        pitch_m: f64,
        clearance_m: f64,
    ) -> Result<Conditions, RoadmapError> {
        Ok(Self::build_graph(map, points, pitch_m, clearance_m)?.conditions())
    }

    /// Steps 1-4 of [`Roadmap::build`]: vertices and edges, with an empty
    /// corner table.
    fn build_graph(
        map: &dyn PlanningMap,
        points: &[DVec2],
        pitch_m: f64,
        clearance_m: f64,
    ) -> Result<Self, RoadmapError> {
        let geometry = *map.geometry();
        let step = geometry.step_m();
        if !(pitch_m.is_finite() && pitch_m >= step) {
            return Err(RoadmapError::BadPitch(pitch_m));
        }
        if !(clearance_m.is_finite() && clearance_m >= 0.0) {
            return Err(RoadmapError::BadClearance(clearance_m));
        }
        let mut cells = Vec::with_capacity(points.len());
        for (index, &p) in points.iter().enumerate() {
            cells.push(
                map.discretize(p)
                    .map_err(|error| RoadmapError::Point { index, error })?,
            );
        }
        let mut positions: Vec<DVec2> = points.to_vec();
        let mut buckets = Buckets::new(&geometry, pitch_m);
        for (v, &p) in positions.iter().enumerate() {
            buckets.insert(p, v as u32);
        }
        let free = map.free_mask();
        // Spacing with a relative slack, so that lattice points exactly a
        // pitch apart are taken although their distance is rounded.
        let spacing = pitch_m * (1.0 - 1e-9);
        let mut take = |p: DVec2, c: Cell, positions: &mut Vec<DVec2>| {
            if !buckets.any_within(positions, p, spacing) {
                buckets.insert(p, positions.len() as u32);
                positions.push(p);
                cells.push(c);
            }
        };
        // The triangular lattice: rows √3/2 pitch apart, every other row
        // shifted by half a pitch.
        let row_m = pitch_m * 3f64.sqrt() / 2.0;
        for row in 0.. {
            let y = pitch_m / 2.0 + f64::from(row) * row_m;
            if y > geometry.height_m() {
                break;
            }
            let shift = if row % 2 == 1 { pitch_m / 2.0 } else { 0.0 };
            for column in 0.. {
                let x = pitch_m / 2.0 + shift + f64::from(column) * pitch_m;
                if x > geometry.width_m() {
                    break;
                }
                let p = DVec2::new(x, y);
                if let Some(c) = geometry.cell_containing(p)
                    && free[geometry.index(c)]
                {
                    take(p, c, &mut positions);
                }
            }
        }
        // Then every free cell the lattice left further than a pitch from
        // any vertex: narrow lanes off the lattice.
        for (index, &open) in free.iter().enumerate() {
            if open {
                let c = geometry.cell(index);
                take(geometry.centre(c), c, &mut positions);
            }
        }
        let cells = cells;
        let reach = 2.0 * pitch_m + std::f64::consts::SQRT_2 * step;
        let clear = |a: DVec2, b: DVec2| segment_free(&geometry, free, a, b);
        let n = positions.len();
        // Candidate edges: within reach along free segments.
        let mut candidates: Vec<Vec<u32>> = vec![Vec::new(); n];
        for u in 0..n {
            let pu = positions[u];
            buckets.visit_within(&positions, pu, reach, |v| {
                let pv = positions[v as usize];
                if v as usize > u
                    && (clear(pu, pv)
                        || free_path(
                            &geometry,
                            free,
                            cells[u],
                            cells[v as usize],
                            pu.distance(pv),
                        ))
                    && keeps_clear(map, pu, pv, clearance_m)
                {
                    candidates[u].push(v);
                }
            });
        }
        let forward: Vec<(u32, u32)> = candidates
            .iter()
            .enumerate()
            .flat_map(|(u, list)| list.iter().map(move |&v| (u as u32, v)))
            .collect();
        for (u, v) in forward {
            candidates[v as usize].push(u);
        }
        for list in &mut candidates {
            list.sort_unstable();
        }
        // The Gabriel rule among vertices joined to both ends.
        let mut gabriel = Vec::new();
        for u in 0..n {
            for &v in &candidates[u] {
                if (v as usize) < u {
                    continue;
                }
                let (pu, pv) = (positions[u], positions[v as usize]);
                let (mid, radius) = ((pu + pv) * 0.5, pu.distance(pv) * 0.5);
                let witnessed = candidates[u].iter().any(|&w| {
                    w != v
                        && candidates[v as usize].binary_search(&w).is_ok()
                        && positions[w as usize].distance(mid) <= radius * (1.0 + 1e-9)
                });
                if !witnessed {
                    gabriel.push((u as u32, v));
                }
            }
        }
        let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (u, v) in planar(&positions, gabriel, &geometry, pitch_m) {
            adjacency[u as usize].push(v);
            adjacency[v as usize].push(u);
        }
        let keep = pruned(&adjacency, points.len());
        let renumber = {
            let mut next = 0u32;
            keep.iter()
                .map(|&k| {
                    if k {
                        next += 1;
                        next - 1
                    } else {
                        NONE
                    }
                })
                .collect::<Vec<u32>>()
        };
        let mut kept_positions = Vec::new();
        let mut kept_cells = Vec::new();
        let mut kept_adjacency = Vec::new();
        for v in 0..n {
            if keep[v] {
                kept_positions.push(positions[v]);
                kept_cells.push(cells[v]);
                let mut list: Vec<u32> = adjacency[v]
                    .iter()
                    .map(|&u| renumber[u as usize])
                    .filter(|&u| u != NONE)
                    .collect();
                list.sort_unstable();
                kept_adjacency.push(list);
            }
        }
        let graph = Graph::from_adjacency(&kept_adjacency)?;
        let nearest = nearest_vertices(&geometry, free, &kept_cells);
        let speed = map.has_speed_zones().then(|| {
            (0..geometry.len())
                .map(|k| map.cell_speed_factor(geometry.cell(k)))
                .collect()
        });
        Ok(Self {
            graph,
            positions: kept_positions,
            points: points.len(),
            nearest,
            geometry,
            pitch_m,
            clearance_m,
            speed,
            corners: Vec::new(),
            corner_release: Vec::new(),
        })
    }

    /// The clearance from obstacles every edge keeps (the AGVs' D_hit the
    /// roadmap was built for).
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// How far along the edge from `u` to its neighbour `w` an AGV must be
    /// before it may release `u` when AGVs round corners: [`Roadmap::release_m`]
    /// at the clearance, or more, so that it is then at least the clearance
    /// from every rounded corner at u (docs/model.md §5, "Rounded
    /// corners"). Infinite for a pair that is no edge.
    pub fn corner_release_m(&self, u: Vertex, w: Vertex) -> f64 {
        match self.graph.neighbours(u).iter().position(|&v| v == w) {
            Some(k) => self.corner_release[u as usize][k],
            None => f64::INFINITY,
        }
    }

    /// How far before `w` (along the edge from `u`) and after it (along the
    /// edge to `x`) an AGV driving u, w, x may leave the edges for an arc
    /// tangent to both (docs/model.md §5, "Rounded corners"); 0 where it
    /// must stop at w and turn on the spot, or where u–w–x is no such way.
    pub fn corner_m(&self, u: Vertex, w: Vertex, x: Vertex) -> f64 {
        let around = self.graph.neighbours(w);
        match (
            around.iter().position(|&v| v == u),
            around.iter().position(|&v| v == x),
        ) {
            (Some(i), Some(j)) => self.corners[w as usize][i * around.len() + j],
            _ => 0.0,
        }
    }

    /// Every corner's tangent length and every edge's release distance with
    /// corners rounded (docs/model.md §5, "Rounded corners"). First, for a
    /// way u, w, x turning by at most 90°, the largest d of c, 3c/4, c/2
    /// and c/4 whose corner triangle (w and the points d before and after
    /// it) keeps the clearance D from obstacles, from every vertex but w
    /// and x and from every edge not ending at w, where c is the least of
    /// |uw| − r(u, w), |uw|/2 and |wx|/2. Then each other edge w–z releases
    /// w only where it is D from every corner at w not ending at z: a
    /// corner that would leave the edge no such point is dropped. Then each
    /// corner is shortened to at most |uw| − r*(u, w) (either way), so that
    /// u is released where an arc starts; last, corners two AGVs may drive
    /// at once are shortened until they are D apart
    /// ([`Roadmap::separate_corners`]).
    fn corner_table(&self, map: &dyn PlanningMap) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let n = self.graph.len() as Vertex;
        let hit = self.clearance_m;
        let free = map.free_mask();
        let (buckets, longest) = self.vertex_buckets();
        let mut table = Vec::with_capacity(n as usize);
        let mut release = Vec::with_capacity(n as usize);
        for w in 0..n {
            let pw = self.position(w);
            let around = self.graph.neighbours(w);
            let k = around.len();
            let mut row = vec![0.0; k * k];
            // The vertices that may come within D of a corner at w, whose
            // triangle lies within half the longest edge of w.
            let mut near = Vec::new();
            buckets.visit_within(&self.positions, pw, hit + longest, |c| {
                if c != w {
                    near.push(c);
                }
            });
            near.sort_unstable();
            for i in 0..k {
                for j in (i + 1)..k {
                    let (u, x) = (around[i], around[j]);
                    // A corner is the same arc driven either way, so each
                    // direction must be allowed: the least of the two.
                    let d = self
                        .corner_one_way(map, free, &near, u, w, x)
                        .min(self.corner_one_way(map, free, &near, x, w, u));
                    row[i * k + j] = d;
                    row[j * k + i] = d;
                }
            }
            // The releases of w's edges, dropping corners that leave one
            // without a release (in order of their pairs).
            let base: Vec<f64> = around.iter().map(|&z| self.release_m(w, z, hit)).collect();
            let mut out = base.clone();
            for i in 0..k {
                for j in (i + 1)..k {
                    let d = row[i * k + j];
                    if d == 0.0 {
                        continue;
                    }
                    let t = self.corner_triangle(around[i], w, around[j], d);
                    let needed: Vec<Option<f64>> = (0..k)
                        .map(|m| {
                            if m == i || m == j {
                                Some(out[m])
                            } else {
                                self.release_past(w, around[m], &t).map(|r| r.max(out[m]))
                            }
                        })
                        .collect();
                    if needed.iter().all(Option::is_some) {
                        out = needed.into_iter().flatten().collect();
                    } else {
                        row[i * k + j] = 0.0;
                        row[j * k + i] = 0.0;
                    }
                }
            }
            table.push(row);
            release.push(out);
        }
        // Shortened so that u is released where an arc from u starts.
        for w in 0..n {
            let around = self.graph.neighbours(w);
            let k = around.len();
            for i in 0..k {
                for j in 0..k {
                    let d = table[w as usize][i * k + j];
                    if d == 0.0 {
                        continue;
                    }
                    let pw = self.position(w);
                    let room = |u: Vertex| {
                        let back = self.graph.neighbours(u).iter().position(|&v| v == w);
                        back.map_or(0.0, |b| {
                            self.position(u).distance(pw) - release[u as usize][b]
                        })
                    };
                    let d = d.min(room(around[i])).min(room(around[j]));
                    table[w as usize][i * k + j] = if d < 1e-3 { 0.0 } else { d };
                }
            }
        }
        self.separate_corners(&mut table);
        (table, release)
    }

    /// Shortens corners at two vertices that two AGVs may drive at once
    /// until their triangles are the clearance apart (docs/model.md §5,
    /// "Rounded corners"): for each such pair nearer than that, in order of
    /// their vertices, both are scaled by 3/4, 1/2 or 1/4, the first that
    /// parts them, else cut to (|ww'| − D)/2, which parts any two triangles
    /// (each lies within its length of its vertex). Shortening only shrinks
    /// a triangle inside itself, so every other check still holds.
    fn separate_corners(&self, table: &mut [Vec<f64>]) {
        let hit = self.clearance_m;
        let (buckets, longest) = self.vertex_buckets();
        let n = self.graph.len() as Vertex;
        // The corners at w as (index in its row, u, x), each pair once.
        let corners_at = |table: &[Vec<f64>], w: Vertex| -> Vec<(usize, Vertex, Vertex)> {
            let around = self.graph.neighbours(w);
            let k = around.len();
            let mut list = Vec::new();
            for i in 0..k {
                for j in (i + 1)..k {
                    if table[w as usize][i * k + j] > 0.0 {
                        list.push((i * k + j, around[i], around[j]));
                    }
                }
            }
            list
        };
        // Each vertex's longest corner, a bound on all of them to come
        // (corners only shorten here).
        let longest_at: Vec<f64> = table
            .iter()
            .map(|row| row.iter().fold(0.0, |a, &d| f64::max(a, d)))
            .collect();
        for w in 0..n {
            let pw = self.position(w);
            let mine = corners_at(table, w);
            if mine.is_empty() {
                continue;
            }
            // Two triangles lie within half the longest edge of their
            // vertices: further pairs are apart.
            let mut near = Vec::new();
            buckets.visit_within(&self.positions, pw, hit + longest, |c| {
                if c > w {
                    near.push(c);
                }
            });
            near.sort_unstable();
            for &v in &near {
                let gap = pw.distance(self.position(v)) - hit;
                // No two of their corners can come nearer than the
                // clearance: the test of each pair below would pass them.
                if gap - longest_at[v as usize] - longest_at[w as usize] >= 0.0 {
                    continue;
                }
                for (a, u, x) in corners_at(table, v) {
                    for &(b, u2, x2) in &mine {
                        if !may_coexist(v, [u, x], w, [u2, x2]) {
                            continue;
                        }
                        let (la, lb) = (table[v as usize][a], table[w as usize][b]);
                        // Each triangle lies within its length of its
                        // vertex: discs that far apart need no closer look
                        // (the test below would pass, its margin being far
                        // above the rounding of either distance).
                        if gap - la - lb >= 0.0 {
                            continue;
                        }
                        let apart = |s: f64| {
                            let ta = self.corner_triangle(u, v, x, la * s);
                            let tb = self.corner_triangle(u2, w, x2, lb * s);
                            // To rounding: an arc that starts where the
                            // edge releases w begins D from the corners at
                            // w (the bisection of `release_past`), which a
                            // distance computed another way finds 1e-14 m
                            // less.
                            triangle_triangle_m(&ta, &tb) >= hit - ROUNDING_M
                        };
                        if apart(1.0) {
                            continue;
                        }
                        let (na, nb) = match [0.75, 0.5, 0.25].into_iter().find(|&s| apart(s)) {
                            Some(s) => (la * s, lb * s),
                            None => (la.min(gap / 2.0), lb.min(gap / 2.0)),
                        };
                        let cut = |d: f64| if d < 1e-3 { 0.0 } else { d };
                        self.set_corner(table, v, a, cut(na));
                        self.set_corner(table, w, b, cut(nb));
                    }
                }
            }
        }
    }

    /// Sets the corner at `w` with row index `at` = i·k + j (and its mirror
    /// j·k + i) to the length `d`.
    fn set_corner(&self, table: &mut [Vec<f64>], w: Vertex, at: usize, d: f64) {
        let k = self.graph.neighbours(w).len();
        let (i, j) = (at / k, at % k);
        table[w as usize][i * k + j] = d;
        table[w as usize][j * k + i] = d;
    }

    /// The corner triangle of u, w, x with tangent length d: the point d
    /// before w, w, the point d after it.
    fn corner_triangle(&self, u: Vertex, w: Vertex, x: Vertex, d: f64) -> [DVec2; 3] {
        let (pu, pw, px) = (self.position(u), self.position(w), self.position(x));
        [
            pw + (pu - pw).normalize_or_zero() * d,
            pw,
            pw + (px - pw).normalize_or_zero() * d,
        ]
    }

    /// The least s from which every point of the edge from `w` to `z` is at
    /// least the clearance from the triangle `t` (which holds w), or none
    /// if its end is not: the distance to a convex set is convex along the
    /// edge and below the clearance at w, so it is found by bisection.
    fn release_past(&self, w: Vertex, z: Vertex, t: &[DVec2; 3]) -> Option<f64> {
        let (pw, pz) = (self.position(w), self.position(z));
        let length = pw.distance(pz);
        let clear = |s: f64| triangle_clear(pw.lerp(pz, s / length), t, self.clearance_m);
        if length == 0.0 || !clear(length) {
            return None;
        }
        let (mut lo, mut hi) = (0.0, length);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            // Once lo and hi are neighbours, mid is one of them and no
            // later step changes either (clear(hi) holds, clear(lo) not).
            if mid == lo || mid == hi {
                break;
            }
            if clear(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    }

    /// [`Roadmap::corner_table`]'s entry for the way u, w, x, driven that
    /// way (the release distance is u's on the edge to w).
    #[allow(clippy::too_many_arguments)]
    fn corner_one_way(
        &self,
        map: &dyn PlanningMap,
        free: &[bool],
        near: &[Vertex],
        u: Vertex,
        w: Vertex,
        x: Vertex,
    ) -> f64 {
        let hit = self.clearance_m;
        let (pu, pw, px) = (self.position(u), self.position(w), self.position(x));
        let (luw, lwx) = (pu.distance(pw), pw.distance(px));
        if luw == 0.0 || lwx == 0.0 {
            return 0.0;
        }
        let (e1, e2) = ((pw - pu) / luw, (px - pw) / lwx);
        let turn = e1.perp_dot(e2).atan2(e1.dot(e2)).abs();
        if turn <= 1e-9 || turn > std::f64::consts::FRAC_PI_2 + 1e-9 {
            return 0.0;
        }
        let cap = (luw - self.release_m(u, w, hit))
            .min(luw / 2.0)
            .min(lwx / 2.0);
        for d in [cap, 0.75 * cap, 0.5 * cap, 0.25 * cap] {
            // Below a millimetre an arc buys nothing.
            if d < 1e-3 {
                break;
            }
            let triangle = [pw - e1 * d, pw, pw + e2 * d];
            if self.corner_keeps_clear(map, free, near, &triangle, [w, x]) {
                return d;
            }
        }
        0.0
    }

    /// Whether the corner triangle `t` = [before, w, after] keeps the
    /// clearance: see [`Roadmap::corner_table`].
    fn corner_keeps_clear(
        &self,
        map: &dyn PlanningMap,
        free: &[bool],
        near: &[Vertex],
        t: &[DVec2; 3],
        [w, x]: [Vertex; 2],
    ) -> bool {
        let hit = self.clearance_m;
        // Two sides lie on edges, which keep the clearance; the chord must
        // too, and lie in free cells. No obstacle lies inside without
        // coming within D of a side when the triangle's inradius is below
        // D (every inner point is within the inradius of a side).
        let sides = [
            t[0].distance(t[1]),
            t[1].distance(t[2]),
            t[2].distance(t[0]),
        ];
        let area = 0.5 * (t[0] - t[1]).perp_dot(t[2] - t[1]).abs();
        if area / (0.5 * (sides[0] + sides[1] + sides[2])) >= hit
            || !keeps_clear(map, t[0], t[2], hit)
            || !segment_free(&self.geometry, free, t[0], t[2])
        {
            return false;
        }
        // The triangle lies within its tangent length of w: what is further
        // than that and the clearance from w is clear of it.
        let (pw, reach) = (t[1], t[0].distance(t[1]) + hit);
        for &c in near {
            let pc = self.position(c);
            if c != x && pc.distance(pw) < reach && point_triangle_m(pc, t) < hit {
                return false;
            }
            for &z in self.graph.neighbours(c) {
                let pz = self.position(z);
                if z != w && point_segment_m(pw, pc, pz) >= reach {
                    continue;
                }
                if z == w {
                    // Edges at w: the corner's own two carry no other AGV
                    // while this one holds w, and an AGV leaving w on any
                    // other releases it only clear of the corner (the
                    // releases of [`Roadmap::corner_table`]).
                    continue;
                } else if segment_triangle_m(pc, pz, t) < hit {
                    return false;
                }
            }
        }
        true
    }

    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Where vertex `v` is: the transport point itself for v < points, a
    /// free cell's centre otherwise.
    pub fn position(&self, v: Vertex) -> DVec2 {
        self.positions[v as usize]
    }

    /// The vertex of transport point `index`.
    pub fn point_vertex(&self, index: usize) -> Vertex {
        debug_assert!(index < self.points);
        index as Vertex
    }

    /// Whether `v` is the vertex of a transport point.
    pub fn is_point_vertex(&self, v: Vertex) -> bool {
        (v as usize) < self.points
    }

    pub fn pitch_m(&self) -> f64 {
        self.pitch_m
    }

    /// The cell of the lattice containing `p`, if `p` is in the area.
    pub fn cell_of(&self, p: DVec2) -> Option<Cell> {
        self.geometry.cell_containing(p)
    }

    /// The vertex nearest to cell `c` through free cells, if any.
    pub fn nearest(&self, c: Cell) -> Option<Vertex> {
        if c.i >= self.geometry.nx() || c.j >= self.geometry.ny() {
            return None;
        }
        let v = self.nearest[self.geometry.index(c)];
        (v != NONE).then_some(v)
    }

    /// The length of the edge (or segment) from `a` to `b` in millimetres,
    /// at least 1: the integer move cost guidance is built from. Through
    /// speed zones it is the length at full speed taking as long: divided
    /// by the smallest speed factor of the cells along the segment
    /// (sampled every half cell), so guidance weighs moves by their time
    /// (docs/model.md §5, "The fleet under priority coordination").
    pub fn cost_mm(&self, a: Vertex, b: Vertex) -> u32 {
        let (pa, pb) = (self.position(a), self.position(b));
        let d = pa.distance(pb);
        let Some(speed) = &self.speed else {
            return ((d * 1000.0).round() as u32).max(1);
        };
        let n = ((d / (0.5 * self.geometry.step_m())).ceil() as usize).max(1);
        let slowest = (0..=n)
            .filter_map(|k| {
                self.geometry
                    .cell_containing(pa.lerp(pb, k as f64 / n as f64))
            })
            .map(|c| speed[self.geometry.index(c)])
            .fold(1.0, f64::min);
        ((d * 1000.0 / slowest).round() as u32).max(1)
    }

    /// How far along the edge from `u` to its neighbour `w` an AGV must be
    /// before it may release `u` (docs/model.md §5, "Driving the roadmap"):
    /// the least s from which on every point of the ray from u through w is
    /// at least `hit_m` from u and from every other edge at u. Beyond the
    /// edge's length when no point of the edge is that far.
    pub fn release_m(&self, u: Vertex, w: Vertex, hit_m: f64) -> f64 {
        let pu = self.position(u);
        let dir = (self.position(w) - pu).normalize_or_zero();
        let mut release = hit_m;
        for &z in self.graph.neighbours(u) {
            if z == w {
                continue;
            }
            let e = self.position(z) - pu;
            let lz = e.length();
            if lz == 0.0 {
                continue;
            }
            let (cos, sin) = (dir.dot(e) / lz, dir.perp_dot(e).abs() / lz);
            if cos <= 0.0 {
                // The distance to that edge is the distance to u.
                continue;
            }
            // Along the ray the distance to the segment u-z grows: s·sin φ
            // while the foot lies on the segment, then the distance to z.
            let perpendicular = if sin > 0.0 {
                hit_m / sin
            } else {
                f64::INFINITY
            };
            let s = if perpendicular * cos <= lz {
                perpendicular
            } else {
                lz * cos + (hit_m * hit_m - lz * lz * sin * sin).max(0.0).sqrt()
            };
            release = release.max(s);
        }
        release
    }

    /// What the guarantee asks of the roadmap (docs/model.md §5).
    pub fn conditions(&self) -> Conditions {
        let components = self.graph.components();
        let first = components.first().copied();
        let points_connected = components[..self.points].iter().all(|&c| Some(c) == first);
        let edges = (0..self.graph.len() as Vertex)
            .map(|v| self.graph.neighbours(v).len())
            .sum::<usize>()
            / 2;
        let unreleasable = (0..self.graph.len() as Vertex)
            .flat_map(|u| self.graph.neighbours(u).iter().map(move |&w| (u, w)))
            .filter(|&(u, w)| {
                self.release_m(u, w, self.clearance_m) > self.position(u).distance(self.position(w))
            })
            .count();
        Conditions {
            vertices: self.graph.len(),
            edges,
            points_connected,
            cut_vertices: self.graph.cut_vertices(),
            clearance_m: self.clearance_m,
            closest_m: self.closest_m(),
            unreleasable,
        }
    }

    /// The vertices in buckets of a pitch, and the longest edge's length:
    /// what searches for what is near an edge or a corner start from.
    fn vertex_buckets(&self) -> (Buckets, f64) {
        let mut buckets = Buckets::new(&self.geometry, self.pitch_m);
        for (v, &p) in self.positions.iter().enumerate() {
            buckets.insert(p, v as u32);
        }
        let longest = (0..self.graph.len() as Vertex)
            .flat_map(|u| self.graph.neighbours(u).iter().map(move |&w| (u, w)))
            .map(|(u, w)| self.position(u).distance(self.position(w)))
            .fold(0.0, f64::max);
        (buckets, longest)
    }

    /// The smallest distance between two edges without a shared end, or a
    /// vertex and an edge not ending at it, among the pairs that may be
    /// nearer than the clearance (the others are further: skipped).
    fn closest_m(&self) -> f64 {
        let n = self.graph.len() as Vertex;
        let (buckets, longest) = self.vertex_buckets();
        let mut closest = f64::INFINITY;
        for a in 0..n {
            for &b in self.graph.neighbours(a) {
                if b < a {
                    continue;
                }
                let (pa, pb) = (self.position(a), self.position(b));
                // A point within the clearance of ab lies within this of
                // its middle, and an edge through such a point has an end
                // within half the longest edge of it.
                let (middle, half) = ((pa + pb) * 0.5, pa.distance(pb) * 0.5);
                let reach = half + self.clearance_m + 0.5 * longest;
                buckets.visit_within(&self.positions, middle, reach, |c| {
                    if c == a || c == b {
                        return;
                    }
                    let pc = self.position(c);
                    closest = closest.min(point_segment_m(pc, pa, pb));
                    for &d in self.graph.neighbours(c) {
                        if d != a && d != b {
                            let pd = self.position(d);
                            closest = closest.min(segment_segment_m(pa, pb, pc, pd));
                        }
                    }
                });
            }
        }
        closest
    }
}

/// The edges that meet no other but at a shared end and pass through no
/// third vertex, taken shortest first (ties by their ends): where two
/// cross, the longer goes. The Gabriel rule alone keeps crossings where an
/// obstacle stands between a witness and an end.
fn planar(
    positions: &[DVec2],
    mut edges: Vec<(u32, u32)>,
    geometry: &GridGeometry,
    side_m: f64,
) -> Vec<(u32, u32)> {
    let length = |&(u, v): &(u32, u32)| positions[u as usize].distance(positions[v as usize]);
    edges.sort_by(|a, b| length(a).total_cmp(&length(b)).then(a.cmp(b)));
    let mut vertices = Buckets::new(geometry, side_m);
    for (v, &p) in positions.iter().enumerate() {
        vertices.insert(p, v as u32);
    }
    // Taken edges by every bucket their bounding box touches.
    let mut taken: Vec<(u32, u32)> = Vec::new();
    let mut by_bucket: Vec<Vec<u32>> = vec![Vec::new(); vertices.lists.len()];
    let mut kept = Vec::new();
    for (u, v) in edges {
        let (a, b) = (positions[u as usize], positions[v as usize]);
        let buckets = vertices.covering(a, b);
        let meets = buckets.iter().any(|&k| {
            by_bucket[k].iter().any(|&e| {
                let (s, t) = taken[e as usize];
                let shared = s == u || s == v || t == u || t == v;
                !shared && segments_meet(a, b, positions[s as usize], positions[t as usize])
            })
        });
        // A third vertex on the segment (closer than a millimetre).
        let through = || {
            let mut found = false;
            vertices.visit_within(positions, (a + b) * 0.5, a.distance(b) * 0.5, |w| {
                found |= w != u && w != v && point_segment_m(positions[w as usize], a, b) < 1e-3;
            });
            found
        };
        if meets || through() {
            continue;
        }
        let index = taken.len() as u32;
        taken.push((u, v));
        for k in buckets {
            by_bucket[k].push(index);
        }
        kept.push((u, v));
    }
    kept
}

/// Whether the closed segments ab and cd share a point.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let cross = |o: DVec2, p: DVec2, q: DVec2| (p - o).perp_dot(q - o);
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Touching or collinear: an end on the other segment.
    point_segment_m(a, c, d) < 1e-9
        || point_segment_m(b, c, d) < 1e-9
        || point_segment_m(c, a, b) < 1e-9
        || point_segment_m(d, a, b) < 1e-9
}

/// The distance between the closed segments ab and cd: 0 where they meet,
/// else the least of the four end-to-segment distances.
fn segment_segment_m(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    if segments_meet(a, b, c, d) {
        return 0.0;
    }
    point_segment_m(a, c, d)
        .min(point_segment_m(b, c, d))
        .min(point_segment_m(c, a, b))
        .min(point_segment_m(d, a, b))
}

/// The distance from `p` to the closed triangle `t`: 0 inside.
fn point_triangle_m(p: DVec2, t: &[DVec2; 3]) -> f64 {
    if in_triangle(p, t) {
        return 0.0;
    }
    point_segment_m(p, t[0], t[1])
        .min(point_segment_m(p, t[1], t[2]))
        .min(point_segment_m(p, t[2], t[0]))
}

/// Whether `p` lies in the closed triangle `t` (on no side's outer side,
/// whichever way round `t` goes).
fn in_triangle(p: DVec2, t: &[DVec2; 3]) -> bool {
    let side = |a: DVec2, b: DVec2| (b - a).perp_dot(p - a);
    let (s0, s1, s2) = (side(t[0], t[1]), side(t[1], t[2]), side(t[2], t[0]));
    (s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0)
}

/// Whether `point_triangle_m(p, t) >= clearance`, exactly, looking at
/// no more sides than it must.
fn triangle_clear(p: DVec2, t: &[DVec2; 3], clearance: f64) -> bool {
    if in_triangle(p, t) {
        return 0.0 >= clearance;
    }
    // The least of three is at least the clearance when each is.
    point_segment_m(p, t[0], t[1]) >= clearance
        && point_segment_m(p, t[1], t[2]) >= clearance
        && point_segment_m(p, t[2], t[0]) >= clearance
}

/// The distance between the segment ab and the closed triangle `t`: 0
/// where they meet (an end inside, or a side crossed).
fn segment_triangle_m(a: DVec2, b: DVec2, t: &[DVec2; 3]) -> f64 {
    if point_triangle_m(a, t) == 0.0 {
        return 0.0;
    }
    segment_segment_m(a, b, t[0], t[1])
        .min(segment_segment_m(a, b, t[1], t[2]))
        .min(segment_segment_m(a, b, t[2], t[0]))
}

/// The distance between two closed triangles: 0 where they meet (a side
/// of one crosses the other, or one lies inside the other).
fn triangle_triangle_m(a: &[DVec2; 3], b: &[DVec2; 3]) -> f64 {
    (0..3)
        .map(|k| segment_triangle_m(a[k], a[(k + 1) % 3], b))
        .fold(point_triangle_m(b[0], a), f64::min)
}

/// Whether two AGVs may be in arcs at once at the corner of vertex `w`
/// between `a` and `b` and at the corner of `w2` (≠ w) between `a2` and
/// `b2` (docs/model.md §5, "Rounded corners"). An AGV in an arc at w coming
/// from one end holds w and the other end and has released the first; two
/// AGVs never hold one vertex. Nor can one have come from w2 to w while the
/// other came from w to w2: each held the vertex it left until after it
/// took the next, so each would have taken its next vertex before the other
/// released it.
fn may_coexist(w: Vertex, [a, b]: [Vertex; 2], w2: Vertex, [a2, b2]: [Vertex; 2]) -> bool {
    [(a, b), (b, a)].into_iter().any(|(from, to)| {
        [(a2, b2), (b2, a2)].into_iter().any(|(from2, to2)| {
            let disjoint = w != to2 && to != w2 && to != to2;
            disjoint && !(from == w2 && from2 == w)
        })
    })
}

/// The distance from `p` to the segment ab.
fn point_segment_m(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Which vertices stay: those in a piece with a transport point, less the
/// dead ends (non-point vertices of degree at most one, again and again).
fn pruned(adjacency: &[Vec<u32>], points: usize) -> Vec<bool> {
    let n = adjacency.len();
    let mut keep = vec![false; n];
    let mut stack: Vec<u32> = (0..points as u32).collect();
    for &p in &stack {
        keep[p as usize] = true;
    }
    while let Some(v) = stack.pop() {
        for &u in &adjacency[v as usize] {
            if !keep[u as usize] {
                keep[u as usize] = true;
                stack.push(u);
            }
        }
    }
    let mut degree: Vec<usize> = adjacency.iter().map(Vec::len).collect();
    let mut leaves: Vec<u32> = (points..n)
        .filter(|&v| keep[v] && degree[v] <= 1)
        .map(|v| v as u32)
        .collect();
    while let Some(v) = leaves.pop() {
        if !keep[v as usize] {
            continue;
        }
        keep[v as usize] = false;
        for &u in &adjacency[v as usize] {
            let u = u as usize;
            if keep[u] {
                degree[u] -= 1;
                if u >= points && degree[u] <= 1 {
                    leaves.push(u as u32);
                }
            }
        }
    }
    keep
}

/// Whether free cells join cell `a` to cell `b` in at most 1.5·`length_m`/Δ
/// moves (8-connected), inside their bounding box grown by two cells: a lane
/// that turns a corner, where the straight segment between two vertices
/// cuts through cells that are not free (but, at the clearance of free
/// cells, far from any obstacle).
fn free_path(geometry: &GridGeometry, free: &[bool], a: Cell, b: Cell, length_m: f64) -> bool {
    if a == b {
        return true;
    }
    let limit = (1.5 * length_m / geometry.step_m()).ceil() as u32;
    let (i0, i1) = (
        a.i.min(b.i).saturating_sub(2),
        (a.i.max(b.i) + 2).min(geometry.nx() - 1),
    );
    let (j0, j1) = (
        a.j.min(b.j).saturating_sub(2),
        (a.j.max(b.j) + 2).min(geometry.ny() - 1),
    );
    let width = (i1 - i0 + 1) as usize;
    let local = |c: Cell| (c.j - j0) as usize * width + (c.i - i0) as usize;
    let mut seen = vec![false; width * (j1 - j0 + 1) as usize];
    seen[local(a)] = true;
    let mut frontier = vec![a];
    for _ in 0..limit {
        let mut next = Vec::new();
        for &c in &frontier {
            for d in geometry.neighbours8(c) {
                if d.i < i0 || d.i > i1 || d.j < j0 || d.j > j1 || !free[geometry.index(d)] {
                    continue;
                }
                if d == b {
                    return true;
                }
                if !std::mem::replace(&mut seen[local(d)], true) {
                    next.push(d);
                }
            }
        }
        if next.is_empty() {
            return false;
        }
        frontier = next;
    }
    false
}

/// Whether every point of the segment from `a` to `b`, sampled every Δ/4 and
/// at both ends, lies in a free cell.
fn segment_free(geometry: &GridGeometry, free: &[bool], a: DVec2, b: DVec2) -> bool {
    let samples = ((a.distance(b) / (geometry.step_m() / 4.0)).ceil() as usize).max(1);
    (0..=samples).all(|k| {
        let p = a.lerp(b, k as f64 / samples as f64);
        geometry
            .cell_containing(p)
            .is_some_and(|c| free[geometry.index(c)])
    })
}

/// Whether every point of the segment ab is at least `clearance_m` from
/// every obstacle: samples at most Δ/4 apart each `clearance_m` plus half
/// their spacing away (exact distances), since the distance to
/// the nearest obstacle changes no faster than the point moves.
fn keeps_clear(map: &dyn PlanningMap, a: DVec2, b: DVec2, clearance_m: f64) -> bool {
    if clearance_m == 0.0 {
        return true;
    }
    let samples = ((a.distance(b) / (map.geometry().step_m() / 4.0)).ceil() as usize).max(1);
    let need = clearance_m + 0.5 * a.distance(b) / samples as f64;
    (0..=samples).all(|k| map.exact_obstacle_distance(a.lerp(b, k as f64 / samples as f64)) >= need)
}

/// Multi-source breadth-first labels, 8 moves, sources in vertex order (so
/// ties go to the lower vertex): first over the free cells from the
/// vertices' cells, then over every other cell from the free cells so
/// labelled, so that an AGV pushed off the free cells still has a vertex.
fn nearest_vertices(geometry: &GridGeometry, free: &[bool], sources: &[Cell]) -> Vec<u32> {
    let mut label = vec![NONE; geometry.len()];
    let mut frontier = Vec::new();
    for (v, &c) in sources.iter().enumerate() {
        let index = geometry.index(c);
        if label[index] == NONE {
            label[index] = v as u32;
            frontier.push(c);
        }
    }
    spread(geometry, &mut label, frontier.clone(), |index| free[index]);
    let labelled = (0..geometry.len())
        .filter(|&index| label[index] != NONE)
        .map(|index| geometry.cell(index))
        .collect();
    spread(geometry, &mut label, labelled, |_| true);
    label
}

/// Breadth-first from `frontier` through the cells `open` admits, level by
/// level, each cell reached taking the lowest label of the cells of the
/// level before next to it: the lowest source label at the fewest moves.
fn spread(
    geometry: &GridGeometry,
    label: &mut [u32],
    mut frontier: Vec<Cell>,
    open: impl Fn(usize) -> bool,
) {
    // The level each cell was labelled at; the sources are level 0.
    let mut level = vec![u32::MAX; geometry.len()];
    for &c in &frontier {
        level[geometry.index(c)] = 0;
    }
    let mut next: Vec<Cell> = Vec::new();
    let mut depth = 0;
    while !frontier.is_empty() {
        depth += 1;
        for &c in &frontier {
            let v = label[geometry.index(c)];
            for d in geometry.neighbours8(c) {
                let index = geometry.index(d);
                if !open(index) {
                    continue;
                }
                if label[index] == NONE {
                    label[index] = v;
                    level[index] = depth;
                    next.push(d);
                } else if level[index] == depth && v < label[index] {
                    label[index] = v;
                }
            }
        }
        std::mem::swap(&mut frontier, &mut next);
        next.clear();
    }
}

/// Vertices by square buckets of the pitch's side, for the spacing and edge
/// queries.
#[derive(Clone, Debug)]
struct Buckets {
    side_m: f64,
    nx: usize,
    ny: usize,
    lists: Vec<Vec<u32>>,
}

impl Buckets {
    fn new(geometry: &GridGeometry, side_m: f64) -> Self {
        let nx = (geometry.width_m() / side_m).ceil() as usize + 1;
        let ny = (geometry.height_m() / side_m).ceil() as usize + 1;
        Self {
            side_m,
            nx,
            ny,
            lists: vec![Vec::new(); nx * ny],
        }
    }

    fn at(&self, p: DVec2) -> (usize, usize) {
        let i = ((p.x / self.side_m).floor().max(0.0) as usize).min(self.nx - 1);
        let j = ((p.y / self.side_m).floor().max(0.0) as usize).min(self.ny - 1);
        (i, j)
    }

    fn insert(&mut self, p: DVec2, v: u32) {
        let (i, j) = self.at(p);
        self.lists[j * self.nx + i].push(v);
    }

    /// Every vertex within `radius` of `p`, in increasing order of bucket
    /// then insertion.
    fn visit_within(&self, positions: &[DVec2], p: DVec2, radius: f64, mut f: impl FnMut(u32)) {
        let reach = (radius / self.side_m).ceil() as usize;
        let (ci, cj) = self.at(p);
        for j in cj.saturating_sub(reach)..=(cj + reach).min(self.ny - 1) {
            for i in ci.saturating_sub(reach)..=(ci + reach).min(self.nx - 1) {
                for &v in &self.lists[j * self.nx + i] {
                    if positions[v as usize].distance(p) <= radius {
                        f(v);
                    }
                }
            }
        }
    }

    /// The buckets the bounding box of the segment ab touches.
    fn covering(&self, a: DVec2, b: DVec2) -> Vec<usize> {
        let (i0, j0) = self.at(a.min(b));
        let (i1, j1) = self.at(a.max(b));
        (j0..=j1)
            .flat_map(|j| (i0..=i1).map(move |i| j * self.nx + i))
            .collect()
    }

    /// Whether some vertex is nearer to `p` than `radius`.
    fn any_within(&self, positions: &[DVec2], p: DVec2, radius: f64) -> bool {
        let mut found = false;
        self.visit_within(positions, p, radius, |v| {
            found |= positions[v as usize].distance(p) < radius;
        });
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Corners at neighbouring vertices 1 and 2 (docs/model.md §5,
    /// "Rounded corners"), the edge 1–2 between them.
    #[test]
    fn corners_two_agvs_cannot_drive_at_once_are_told_apart() {
        // Both turn on the shared edge: only a swap along it would let both
        // be in their arcs, or one would hold the other's vertex.
        assert!(!may_coexist(1, [2, 3], 2, [1, 4]));
        // One turns on it: the AGV from 1 through 2 on to 4 and another
        // from 5 through 1 on to 3 are apart in what they hold.
        assert!(may_coexist(1, [3, 5], 2, [1, 4]));
        // Both touch 3: one may come from it while the other goes on to
        // it (3 through 1 to 5 holds 1 and 5; 6 through 2 to 3 holds 2, 3).
        assert!(may_coexist(1, [3, 5], 2, [3, 6]));
        // Round the triangle 1, 2, 3: every way through the two corners
        // holds 1, 2 or 3 twice.
        assert!(!may_coexist(1, [2, 3], 2, [1, 3]));
        // Far apart, sharing nothing.
        assert!(may_coexist(1, [3, 4], 2, [5, 6]));
    }

    #[test]
    fn triangles_apart_inside_and_crossing() {
        let t = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
            [
                DVec2::new(a.0, a.1),
                DVec2::new(b.0, b.1),
                DVec2::new(c.0, c.1),
            ]
        };
        let big = t((0.0, 0.0), (4.0, 0.0), (0.0, 4.0));
        let inside = t((0.5, 0.5), (1.0, 0.5), (0.5, 1.0));
        let crossing = t((3.0, -1.0), (3.0, 3.0), (5.0, 1.0));
        let beside = t((0.0, -2.0), (4.0, -2.0), (2.0, -3.0));
        assert_eq!(triangle_triangle_m(&big, &inside), 0.0);
        assert_eq!(triangle_triangle_m(&inside, &big), 0.0);
        assert_eq!(triangle_triangle_m(&big, &crossing), 0.0);
        assert!((triangle_triangle_m(&big, &beside) - 2.0).abs() < 1e-12);
        assert!((triangle_triangle_m(&beside, &big) - 2.0).abs() < 1e-12);
    }
}
