#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The roadmap of priority coordination (docs/model.md §5, "Priority
//! coordination") on generated halls (docs/model.md §2, "Generated
//! layouts"): every invariant its construction (`fleet_sim::Roadmap::build`)
//! states, checked from the outside against the planners' free cells.

use layouts::Kind;
use nav_core::{Cell, DVec2, GridGeometry};
use proptest::prelude::*;
use qosnav::World;

/// Pitches the halls are built with: the default, the grid step itself, and
/// pitches that are not a whole number of cells.
const PITCHES_M: [f64; 5] = [2.0, 0.5, 1.25, 1.7, 3.0];

/// A generated hall as a world with the roadmap pitch `pitch_m`. Shadowing
/// is off: the roadmap does not read the radio map, and the FFT would only
/// slow the test.
fn world(kind: Kind, seed: u64, pitch_m: f64) -> World {
    let mut scenario = layouts::generate(kind, seed);
    scenario.radio.shadowing.enabled = false;
    scenario.fleet.roadmap_pitch_m = Some(pitch_m);
    World::new(scenario).unwrap()
}

/// The roadmap of `world` with what the checks need of the lattice.
struct Checked<'a> {
    geometry: GridGeometry,
    free: &'a [bool],
    map: &'a dyn nav_core::PlanningMap,
    /// D_hit: every edge keeps it from the obstacles.
    hit_m: f64,
    positions: Vec<DVec2>,
    edges: Vec<(u32, u32)>,
    points: usize,
    pitch_m: f64,
}

impl Checked<'_> {
    /// Whether `p` lies in a free cell of the lattice.
    fn free_at(&self, p: DVec2) -> bool {
        self.geometry
            .cell_containing(p)
            .is_some_and(|c| self.free[self.geometry.index(c)])
    }

    /// The build's rule for a segment: every point sampled every Δ/4, both
    /// ends included, in a free cell.
    fn clear(&self, a: DVec2, b: DVec2) -> bool {
        let samples = ((a.distance(b) / (self.geometry.step_m() / 4.0)).ceil() as usize).max(1);
        (0..=samples).all(|s| self.free_at(a.lerp(b, s as f64 / samples as f64)))
    }

    /// The longest piece of the segment from `a` to `b` inside the open
    /// square of one blocked cell (or off the lattice), in metres: 0 when the
    /// segment lies in the union of the closed free cells, whatever a
    /// sampling would see.
    fn blocked_chord_m(&self, a: DVec2, b: DVec2) -> f64 {
        let g = self.geometry;
        let step = g.step_m();
        let (lo, hi) = (a.min(b), a.max(b));
        let first = |v: f64| ((v / step).floor() as i64 - 1).max(0);
        let length = a.distance(b);
        let mut longest = 0.0f64;
        for j in first(lo.y)..=((hi.y / step).floor() as i64 + 1) {
            for i in first(lo.x)..=((hi.x / step).floor() as i64 + 1) {
                let (i, j) = (i as u32, j as u32);
                let open = i < g.nx() && j < g.ny() && self.free[g.index(Cell { i, j })];
                if open {
                    continue;
                }
                let corner = DVec2::new(f64::from(i) * step, f64::from(j) * step);
                // The parameters t in [0, 1] of the segment inside the
                // open square, axis by axis.
                let (mut t0, mut t1) = (0.0f64, 1.0f64);
                for (p, d, c) in [(a.x, b.x - a.x, corner.x), (a.y, b.y - a.y, corner.y)] {
                    if d == 0.0 {
                        if !(p > c && p < c + step) {
                            t1 = -1.0;
                        }
                    } else {
                        let (u, v) = ((c - p) / d, (c + step - p) / d);
                        t0 = t0.max(u.min(v));
                        t1 = t1.min(u.max(v));
                    }
                }
                longest = longest.max((t1 - t0) * length);
            }
        }
        longest
    }

    /// Whether the build joins `u` and `v` before the Gabriel rule: within
    /// reach, 2·pitch + √2·Δ, along a segment of free cells sampled at Δ/4,
    /// or along a path of free cells (`around_a_corner`), on a segment that
    /// keeps D_hit from the obstacles.
    fn joined(&self, u: u32, v: u32) -> bool {
        let (a, b) = (self.positions[u as usize], self.positions[v as usize]);
        a.distance(b) <= self.reach_m()
            && (self.clear(a, b) || self.around_a_corner(a, b))
            && self.keeps_clear(a, b)
    }

    /// The build's clearance rule, sampled ten times as densely: a segment
    /// the build keeps has no point nearer than D_hit to an obstacle, and
    /// one it drops has a sample of its own nearer than D_hit plus half its
    /// spacing (so the two may disagree only within Δ/8 of D_hit).
    fn keeps_clear(&self, a: DVec2, b: DVec2) -> bool {
        let samples = ((a.distance(b) / (self.geometry.step_m() / 4.0)).ceil() as usize).max(1);
        let need = self.hit_m + 0.5 * a.distance(b) / samples as f64;
        (0..=samples).all(|k| {
            self.map
                .exact_obstacle_distance(a.lerp(b, k as f64 / samples as f64))
                >= need
        })
    }

    /// The build's second rule: the cells of `a` and `b` joined by free
    /// cells in at most ceil(1.5·|ab|/Δ) 8-connected moves inside their
    /// bounding box grown by two cells (a plain search over that box).
    fn around_a_corner(&self, a: DVec2, b: DVec2) -> bool {
        let g = self.geometry;
        let cell = |p: DVec2| g.cell_containing(p).filter(|c| self.free[g.index(*c)]);
        let (Some(ca), Some(cb)) = (cell(a), cell(b)) else {
            return false;
        };
        let limit = (1.5 * a.distance(b) / g.step_m()).ceil() as usize;
        let lo = (
            ca.i.min(cb.i).saturating_sub(2),
            ca.j.min(cb.j).saturating_sub(2),
        );
        let hi = (
            (ca.i.max(cb.i) + 2).min(g.nx() - 1),
            (ca.j.max(cb.j) + 2).min(g.ny() - 1),
        );
        let inside = |c: Cell| c.i >= lo.0 && c.i <= hi.0 && c.j >= lo.1 && c.j <= hi.1;
        let mut depth = std::collections::HashMap::from([(ca, 0usize)]);
        let mut queue = std::collections::VecDeque::from([ca]);
        while let Some(c) = queue.pop_front() {
            let d = depth[&c];
            if c == cb {
                return d <= limit;
            }
            for m in g.neighbours8(c) {
                if inside(m) && self.free[g.index(m)] && !depth.contains_key(&m) {
                    depth.insert(m, d + 1);
                    queue.push_back(m);
                }
            }
        }
        false
    }

    /// Whether `p` is a point of the triangular lattice of docs/model.md §5:
    /// rows pitch·√3/2 apart, every other row shifted by pitch/2, the first
    /// row and column pitch/2 from the corner.
    fn on_lattice(&self, p: DVec2) -> bool {
        let (pitch, row_m) = (self.pitch_m, self.pitch_m * 3f64.sqrt() / 2.0);
        let row = ((p.y - pitch / 2.0) / row_m).round();
        let shift = if row.rem_euclid(2.0) == 1.0 {
            pitch / 2.0
        } else {
            0.0
        };
        let column = ((p.x - pitch / 2.0 - shift) / pitch).round();
        let at = DVec2::new(
            pitch / 2.0 + shift + column * pitch,
            pitch / 2.0 + row * row_m,
        );
        row >= 0.0 && column >= 0.0 && p.distance(at) <= 1e-9
    }

    /// The longest edge the build considers: 2·pitch + √2·Δ.
    fn reach_m(&self) -> f64 {
        2.0 * self.pitch_m + std::f64::consts::SQRT_2 * self.geometry.step_m()
    }
}

/// Points by square buckets, for the pairs within a distance without
/// comparing every pair.
struct Buckets {
    side_m: f64,
    lists: std::collections::BTreeMap<(i64, i64), Vec<usize>>,
}

impl Buckets {
    fn new(points: &[DVec2], side_m: f64) -> Self {
        let mut lists = std::collections::BTreeMap::<(i64, i64), Vec<usize>>::new();
        for (k, &p) in points.iter().enumerate() {
            lists.entry(Self::key(p, side_m)).or_default().push(k);
        }
        Self { side_m, lists }
    }

    fn key(p: DVec2, side_m: f64) -> (i64, i64) {
        ((p.x / side_m).floor() as i64, (p.y / side_m).floor() as i64)
    }

    /// Every point of the buckets around `p`: a superset of those within
    /// the side of a bucket.
    fn around(&self, p: DVec2) -> impl Iterator<Item = usize> + '_ {
        let (i, j) = Self::key(p, self.side_m);
        (j - 1..=j + 1)
            .flat_map(move |j| (i - 1..=i + 1).map(move |i| (i, j)))
            .filter_map(|k| self.lists.get(&k))
            .flatten()
            .copied()
    }
}

fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

/// Whether the open segments ab and cd cross at one point inside both: a
/// proper intersection, each segment's ends strictly on either side of the
/// other's line. Their bounding boxes must overlap first: for segments on
/// one line the cross products are rounding noise of either sign, which
/// alone would make two collinear edges tens of metres apart "cross".
fn properly_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let boxes_overlap = a.min(b).cmple(c.max(d)).all() && c.min(d).cmple(a.max(b)).all();
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    boxes_overlap && d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Whether segments ab and cd meet: a proper crossing, or an end of one
/// within 1e-9 m of the other (collinear overlaps included; lattice points
/// are irrational, so "on" cannot be exact).
fn meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    properly_cross(a, b, c, d)
        || [(c, a, b), (d, a, b), (a, c, d), (b, c, d)]
            .iter()
            .any(|&(p, q, r)| to_segment(p, q, r).0 <= 1e-9)
}

/// The distance from `p` to the segment ab, and whether `p` projects onto
/// its inside.
fn to_segment(p: DVec2, a: DVec2, b: DVec2) -> (f64, bool) {
    let ab = b - a;
    let t = (p - a).dot(ab) / ab.length_squared();
    let inside = t > 0.0 && t < 1.0;
    (p.distance(a.lerp(b, t.clamp(0.0, 1.0))), inside)
}

/// What one hall measured besides the invariants it passed.
#[derive(Clone, Debug)]
struct Measured {
    /// The smallest distance between two vertex-disjoint edges that do not
    /// meet, over the pitch (infinite when none are nearer than the pitch).
    disjoint_over_pitch: f64,
    /// The same among edges none of whose four ends is a transport point.
    disjoint_inner_over_pitch: f64,
    /// Pairs of edges that meet other than at a shared end, and the first.
    crossings: usize,
    first_crossing: Option<String>,
    /// The longest piece of a straight edge inside one blocked cell, metres.
    blocked_chord_m: f64,
    /// Edges joined around a corner (free cells, not a free segment).
    around_corners: usize,
    /// The conditions of the guarantee, as `Roadmap::conditions` finds them.
    #[expect(
        dead_code,
        reason = "printed through Debug with QOSNAV_ROADMAP_MEASURE"
    )]
    points_connected: bool,
    #[expect(
        dead_code,
        reason = "printed through Debug with QOSNAV_ROADMAP_MEASURE"
    )]
    cut_vertices: usize,
}

/// Every invariant of the roadmap of `world` but one, and what it measured;
/// an error names what broke. Edges that meet other than at a shared end
/// are counted, not refused (see `edges_meet_only_at_shared_ends`).
fn check(world: &World) -> Result<Measured, String> {
    let roadmap = world.roadmap().map_err(|e| e.to_string())?;
    let graph = roadmap.graph();
    let map = world.planning_map();
    let n = graph.len();
    let points = world.transport_points();
    let mut edges = Vec::new();
    for u in 0..n as u32 {
        let list = graph.neighbours(u);
        if !list.windows(2).all(|w| w[0] < w[1]) || list.contains(&u) {
            return Err(format!(
                "vertex {u}: neighbours {list:?} are not a sorted simple list"
            ));
        }
        for &v in list {
            if !graph.neighbours(v).contains(&u) {
                return Err(format!("edge {u}-{v} is not symmetric"));
            }
            if u < v {
                edges.push((u, v));
            }
        }
    }
    let c = Checked {
        geometry: *map.geometry(),
        free: map.free_mask(),
        map,
        hit_m: world.scenario().planning.hit_distance_m,
        positions: (0..n as u32).map(|v| roadmap.position(v)).collect(),
        edges,
        points: points.len(),
        pitch_m: roadmap.pitch_m(),
    };
    let conditions = roadmap.conditions();
    if conditions.vertices != n || conditions.edges != c.edges.len() {
        return Err(format!(
            "conditions {conditions:?} for a graph of {n} vertices and {} edges",
            c.edges.len()
        ));
    }

    if n < c.points {
        return Err(format!("{n} vertices for {} transport points", c.points));
    }
    // Transport point 0's piece, and every transport point's.
    let reached = |sources: &[u32]| {
        let mut seen = vec![false; n];
        let mut stack = sources.to_vec();
        for &v in sources {
            seen[v as usize] = true;
        }
        while let Some(v) = stack.pop() {
            for &u in graph.neighbours(v) {
                if !std::mem::replace(&mut seen[u as usize], true) {
                    stack.push(u);
                }
            }
        }
        seen
    };
    let first = reached(&[0]);
    if conditions.points_connected != first[..c.points].iter().all(|&s| s) {
        return Err(format!(
            "points_connected is {}",
            conditions.points_connected
        ));
    }
    // The build's pruning: no piece without a transport point, no vertex
    // but a transport point with fewer than two neighbours.
    let all: Vec<u32> = (0..c.points as u32).collect();
    if let Some(v) = reached(&all).iter().position(|&s| !s) {
        return Err(format!(
            "vertex {v} is in a piece without a transport point"
        ));
    }
    if let Some(v) = (c.points..n).find(|&v| graph.neighbours(v as u32).len() < 2) {
        return Err(format!("vertex {v} is a dead end but no transport point"));
    }

    // Transport point k is vertex k, at the point itself.
    for (k, &p) in points.iter().enumerate() {
        if roadmap.point_vertex(k) != k as u32 || c.positions[k] != p {
            return Err(format!(
                "transport point {k} at {p} is vertex {} at {}",
                roadmap.point_vertex(k),
                c.positions[k]
            ));
        }
    }
    // Every other vertex a point of the triangular lattice or a cell's
    // centre, in a free cell, at least the pitch from every vertex (less the
    // build's relative slack of 1e-9).
    let spacing = c.pitch_m * (1.0 - 1e-9);
    let reach = c.reach_m();
    let by_vertex = Buckets::new(&c.positions, reach);
    for v in c.points..n {
        let p = c.positions[v];
        let Some(cell) = c
            .geometry
            .cell_containing(p)
            .filter(|&cell| c.free[c.geometry.index(cell)])
        else {
            return Err(format!("vertex {v} at {p} is not in a free cell"));
        };
        if c.geometry.centre(cell) != p && !c.on_lattice(p) {
            return Err(format!(
                "vertex {v} at {p} is neither a lattice point nor a cell's centre"
            ));
        }
        for u in by_vertex.around(p) {
            if u != v && c.positions[u].distance(p) < spacing {
                return Err(format!(
                    "vertices {u} and {v} are {} m apart, less than the pitch",
                    c.positions[u].distance(p)
                ));
            }
        }
    }
    let mut measured = Measured {
        disjoint_over_pitch: f64::INFINITY,
        disjoint_inner_over_pitch: f64::INFINITY,
        crossings: 0,
        first_crossing: None,
        blocked_chord_m: 0.0,
        around_corners: 0,
        points_connected: conditions.points_connected,
        cut_vertices: conditions.cut_vertices.len(),
    };
    for &(u, v) in &c.edges {
        let (a, b) = (c.positions[u as usize], c.positions[v as usize]);
        // In free cells at the build's samples (at most Δ/4 apart), and so
        // between them too but for corners cut by at most one sample's
        // spacing: a longer piece inside a blocked cell would hold a sample.
        // Or else around a corner, along free cells.
        if c.clear(a, b) {
            let chord = c.blocked_chord_m(a, b);
            measured.blocked_chord_m = measured.blocked_chord_m.max(chord);
            if chord > c.geometry.step_m() / 4.0 * (1.0 + 1e-9) {
                return Err(format!(
                    "edge {u}-{v} from {a} to {b} runs {chord} m through a blocked cell"
                ));
            }
        } else if c.around_a_corner(a, b) {
            measured.around_corners += 1;
        } else {
            return Err(format!(
                "edge {u}-{v} from {a} to {b} has a sample outside the free cells and no path of free cells"
            ));
        }
        if !c.joined(u, v) {
            return Err(format!("edge {u}-{v} is no candidate of the build"));
        }
        // The AGVs drive it: no point of it, sampled every Δ/40, nearer than
        // D_hit to an obstacle.
        let dense = ((a.distance(b) / (c.geometry.step_m() / 40.0)).ceil() as usize).max(1);
        for k in 0..=dense {
            let p = a.lerp(b, k as f64 / dense as f64);
            let clearance = map.exact_obstacle_distance(p);
            if clearance < c.hit_m {
                return Err(format!(
                    "edge {u}-{v} passes {clearance} m from an obstacle at {p}, under D_hit"
                ));
            }
        }
        // The Gabriel rule as the build states it: no third vertex joined
        // to both ends lies in or on the circle with the edge as diameter.
        let (mid, radius) = ((a + b) * 0.5, a.distance(b) * 0.5);
        for w in by_vertex.around(mid).map(|w| w as u32) {
            if w != u
                && w != v
                && c.positions[w as usize].distance(mid) <= radius
                && c.joined(u, w)
                && c.joined(v, w)
            {
                return Err(format!(
                    "vertex {w} lies in the circle on edge {u}-{v} and is joined to both ends"
                ));
            }
        }
    }
    // Edges are at most `reach` long, so two edges nearer than the pitch
    // have midpoints within reach + pitch: one bucket side.
    let midpoints: Vec<DVec2> = (c.edges.iter())
        .map(|&(u, v)| (c.positions[u as usize] + c.positions[v as usize]) * 0.5)
        .collect();
    let by_edge = Buckets::new(&midpoints, reach + c.pitch_m);
    for (x, &(u, v)) in c.edges.iter().enumerate() {
        for y in by_edge.around(midpoints[x]).filter(|&y| y > x) {
            let (s, t) = c.edges[y];
            let [a, b, p, q] = [u, v, s, t].map(|e| c.positions[e as usize]);
            let shared = u == s || u == t || v == s || v == t;
            let met = if shared {
                // Edges of one vertex meet there only: neither far end lies
                // on the other edge.
                let far_x = [(u, a), (v, b)].into_iter().find(|e| e.0 != s && e.0 != t);
                let far_y = [(s, p), (t, q)].into_iter().find(|e| e.0 != u && e.0 != v);
                far_x.is_some_and(|f| to_segment(f.1, p, q).0 <= 1e-9)
                    || far_y.is_some_and(|f| to_segment(f.1, a, b).0 <= 1e-9)
            } else {
                meet(a, b, p, q)
            };
            if met {
                measured.crossings += 1;
                measured.first_crossing.get_or_insert_with(|| {
                    format!("edges {u}-{v} ({a} to {b}) and {s}-{t} ({p} to {q}) meet")
                });
            }
            if met || shared {
                continue;
            }
            let distance = c.disjoint_gap((u, v), (s, t))?;
            if distance <= c.pitch_m {
                measured.disjoint_over_pitch =
                    measured.disjoint_over_pitch.min(distance / c.pitch_m);
                if [u, v, s, t].iter().all(|&e| e as usize >= c.points) {
                    measured.disjoint_inner_over_pitch =
                        measured.disjoint_inner_over_pitch.min(distance / c.pitch_m);
                }
            }
        }
    }
    check_nearest(world, roadmap, &c)?;
    Ok(measured)
}

impl Checked<'_> {
    /// The distance between vertex-disjoint edges that do not meet, or the
    /// bound of the construction they break. Segments that do not meet are
    /// nearest at an end of one, so the distance is the least of the four
    /// ends' distances to the other edge.
    ///
    /// The one bound the construction gives (docs/model.md §5): an end w
    /// over the inside of an edge ab, joined to both a and b and at least the
    /// pitch from each, lies outside the circle on ab (the Gabriel rule) and
    /// outside the circles of radius pitch around a and b, so more than
    /// pitch/√2 from ab: the least height over ab of a point outside all
    /// three, reached as |ab| tends to √2·pitch. An end not joined to both,
    /// or transport points nearer each other than the pitch, get no bound.
    fn disjoint_gap(&self, (u, v): (u32, u32), (s, t): (u32, u32)) -> Result<f64, String> {
        let floor = self.pitch_m / std::f64::consts::SQRT_2;
        let mut distance = f64::INFINITY;
        for (w, (a, b)) in [(s, (u, v)), (t, (u, v)), (u, (s, t)), (v, (s, t))] {
            let [pw, pa, pb] = [w, a, b].map(|e| self.positions[e as usize]);
            let (gap, inside) = to_segment(pw, pa, pb);
            distance = distance.min(gap);
            let spaced = w as usize >= self.points
                || (a as usize >= self.points && b as usize >= self.points);
            if inside
                && spaced
                && gap <= floor * (1.0 - 1e-9)
                && self.joined(w, a)
                && self.joined(w, b)
            {
                return Err(format!(
                    "vertex {w} is {gap} m from edge {a}-{b}, not more than pitch/√2 = {floor} m"
                ));
            }
        }
        Ok(distance)
    }
}

/// `nearest(cell)`: for a free cell some vertex reaches through free cells
/// (8 moves), the lowest of the vertices it takes fewest moves to reach;
/// `None` for every other cell and off the lattice.
fn check_nearest(world: &World, roadmap: &fleet_sim::Roadmap, c: &Checked) -> Result<(), String> {
    const UNREACHED: u32 = u32::MAX;
    let g = c.geometry;
    let map = world.planning_map();
    // Breadth-first from every vertex's cell; `lowest` is the lowest vertex
    // among those at the fewest moves, taken over every predecessor.
    let mut moves = vec![UNREACHED; g.len()];
    let mut lowest = vec![UNREACHED; g.len()];
    let mut frontier = Vec::new();
    for (v, p) in c.positions.iter().enumerate() {
        let cell = map.discretize(*p).map_err(|e| e.to_string())?;
        let index = g.index(cell);
        if moves[index] == UNREACHED {
            moves[index] = 0;
            lowest[index] = v as u32;
            frontier.push(cell);
        }
    }
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for &cell in &frontier {
            let (d, from) = (moves[g.index(cell)], lowest[g.index(cell)]);
            for m in g.neighbours8(cell) {
                let index = g.index(m);
                if c.free[index] && moves[index] == UNREACHED {
                    (moves[index], lowest[index]) = (d + 1, from);
                    next.push(m);
                } else if moves[index] == d + 1 {
                    lowest[index] = lowest[index].min(from);
                }
            }
        }
        frontier = next;
    }
    // Then every other cell: the lowest label among the labelled cells at
    // the fewest moves through any cells.
    let mut frontier: Vec<Cell> = (0..g.len())
        .filter(|&index| moves[index] != UNREACHED)
        .map(|index| g.cell(index))
        .collect();
    let mut steps = vec![UNREACHED; g.len()];
    for &cell in &frontier {
        steps[g.index(cell)] = 0;
    }
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for &cell in &frontier {
            let (d, from) = (steps[g.index(cell)], lowest[g.index(cell)]);
            for m in g.neighbours8(cell) {
                let index = g.index(m);
                if steps[index] == UNREACHED {
                    (steps[index], lowest[index]) = (d + 1, from);
                    next.push(m);
                } else if steps[index] == d + 1 {
                    lowest[index] = lowest[index].min(from);
                }
            }
        }
        frontier = next;
    }
    for index in 0..g.len() {
        let cell = g.cell(index);
        let expected = (steps[index] != UNREACHED).then_some(lowest[index]);
        let found = roadmap.nearest(cell);
        if found != expected {
            return Err(format!(
                "cell {cell:?}: nearest vertex {found:?}, expected {expected:?} at {} moves",
                moves[index]
            ));
        }
    }
    for off in [Cell { i: g.nx(), j: 0 }, Cell { i: 0, j: g.ny() }] {
        if roadmap.nearest(off).is_some() {
            return Err(format!(
                "{off:?} is off the lattice but has a nearest vertex"
            ));
        }
    }
    Ok(())
}

/// The hall of a case, with what [`check`] found.
fn checked(kind: usize, seed: u64, pitch: usize) -> Result<Measured, TestCaseError> {
    let (kind, pitch_m) = (Kind::ALL[kind], PITCHES_M[pitch]);
    let measured = check(&world(kind, seed, pitch_m))
        .map_err(|e| TestCaseError::fail(format!("{kind} seed {seed} pitch {pitch_m} m: {e}")))?;
    if std::env::var_os("QOSNAV_ROADMAP_MEASURE").is_some() {
        eprintln!("measured {kind} {seed} {pitch_m}: {measured:?}");
    }
    Ok(measured)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn the_roadmap_keeps_its_invariants_on_generated_halls(
        kind in 0..Kind::ALL.len(),
        seed in any::<u64>(),
        pitch in 0..PITCHES_M.len(),
    ) {
        checked(kind, seed, pitch)?;
    }

    /// The Gabriel rule drops a crossing only when a witness is joined to
    /// both ends of the edge, and beside obstacles' corners and in
    /// single-lane aisles it often is not: about one generated hall in four
    /// has vertex-disjoint edges that cross, as does scenarios/paper.json at
    /// the default pitch ((43, 42.57)-(43, 46.03) m across (45, 42.57)-(42,
    /// 44.30) m: the lattice point (42, 44.30) m lies in the first edge's
    /// circle but is not joined to (43, 42.57) m), and an edge can run
    /// through a third vertex whose own segment to the far end has a sample
    /// in a blocked cell (shelf-rows seed 15101884375376681032, pitch 0.5 m:
    /// (30, 19.74)-(30.5, 20.60) m through (30.25, 20.17) m). To run once
    /// `Roadmap::build` keeps no such pair.
    #[test]
    fn edges_meet_only_at_shared_ends(
        kind in 0..Kind::ALL.len(),
        seed in any::<u64>(),
        pitch in 0..PITCHES_M.len(),
    ) {
        let measured = checked(kind, seed, pitch)?;
        prop_assert_eq!(measured.crossings, 0, "{:?}", measured.first_crossing);
    }
}

/// The shipped scenarios' roadmaps (a Nav2 map's and an imported radio
/// map's included) keep the same invariants.
#[test]
fn the_shipped_scenarios_roadmaps_keep_their_invariants() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut seen = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let world = World::new(qosnav::Scenario::load(&path).unwrap()).unwrap();
        let measured = check(&world).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if std::env::var_os("QOSNAV_ROADMAP_MEASURE").is_some() {
            eprintln!("measured {}: {measured:?}", path.display());
        }
        seen += 1;
    }
    assert!(seen >= 8, "{seen} scenarios in {}", root.display());
}

/// The distance from `p` to the closed triangle `t`, 0 inside (an
/// implementation of its own, beside the roadmap's).
fn to_triangle(p: DVec2, t: &[DVec2; 3]) -> f64 {
    let s = [
        cross(t[0], t[1], p),
        cross(t[1], t[2], p),
        cross(t[2], t[0], p),
    ];
    if s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0) {
        return 0.0;
    }
    (0..3)
        .map(|k| to_segment(p, t[k], t[(k + 1) % 3]).0)
        .fold(f64::INFINITY, f64::min)
}

/// Every rounded corner of a generated hall's roadmap (docs/model.md §5,
/// "Rounded corners"): a turn of at most 90°, no longer than half of either
/// edge; its triangle at least the clearance from obstacles (sampled on a
/// barycentric grid of 1 cm), from every vertex but the corner's and the
/// far end, and from every edge not ending at the corner's vertex; every
/// other edge at the vertex, from its release with corners on, at least the
/// clearance from the triangle (sampled every centimetre); the arc from
/// the vertex it comes from starts where that vertex is released; and any
/// two triangles at different vertices that two AGVs may be in at once
/// (`may_coexist`) at least the clearance apart.
fn check_corners(world: &World) -> Result<usize, String> {
    let roadmap = world.roadmap().map_err(|e| e.to_string())?;
    let (map, graph, hit) = (world.planning_map(), roadmap.graph(), roadmap.clearance_m());
    let at = |v: u32| roadmap.position(v);
    let mut rounded = 0;
    // Every corner once (u < x): its vertex, ends and triangle.
    let mut triangles: Vec<(u32, [u32; 2], [DVec2; 3])> = Vec::new();
    for w in 0..graph.len() as u32 {
        let around = graph.neighbours(w);
        for &u in around {
            for &x in around {
                let d = roadmap.corner_m(u, w, x);
                if u == x || d == 0.0 {
                    continue;
                }
                rounded += 1;
                let name = format!("corner {u}-{w}-{x} ({:?}), length {d}", at(w));
                let (e1, e2) = ((at(w) - at(u)).normalize(), (at(x) - at(w)).normalize());
                if e1.dot(e2) < -1e-9 || d > at(u).distance(at(w)) / 2.0 + 1e-12 {
                    return Err(format!(
                        "{name}: a turn over 90° or longer than half an edge"
                    ));
                }
                if at(u).distance(at(w)) - d < roadmap.corner_release_m(u, w) - 1e-9 {
                    return Err(format!("{name}: starts before its vertex is released"));
                }
                let t = [at(w) - e1 * d, at(w), at(w) + e2 * d];
                if u < x {
                    triangles.push((w, [u, x], t));
                }
                let n = (d / 0.01).ceil() as usize;
                for i in 0..=n {
                    for j in 0..=(n - i) {
                        let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
                        let p = t[1] + (t[0] - t[1]) * a + (t[2] - t[1]) * b;
                        if map.exact_obstacle_distance(p) < hit - 1e-9 {
                            return Err(format!("{name}: {p} nearer an obstacle than {hit} m"));
                        }
                    }
                }
                for c in 0..graph.len() as u32 {
                    if c != w && c != x && to_triangle(at(c), &t) < hit - 1e-9 {
                        return Err(format!("{name}: vertex {c} nearer than {hit} m"));
                    }
                    for &z in graph.neighbours(c) {
                        if c == w || z == w || z < c {
                            continue;
                        }
                        let (a, b) = (at(c), at(z));
                        let apart = if meet(a, b, t[0], t[1])
                            || meet(a, b, t[1], t[2])
                            || meet(a, b, t[2], t[0])
                            || to_triangle(a, &t) == 0.0
                        {
                            0.0
                        } else {
                            [to_triangle(a, &t), to_triangle(b, &t)]
                                .into_iter()
                                .chain((0..3).map(|k| to_segment(t[k], a, b).0))
                                .fold(f64::INFINITY, f64::min)
                        };
                        if apart < hit - 1e-9 {
                            return Err(format!("{name}: edge {c}-{z} {apart} m away"));
                        }
                    }
                }
                for &z in around {
                    if z == u || z == x {
                        continue;
                    }
                    let (l, r) = (at(w).distance(at(z)), roadmap.corner_release_m(w, z));
                    let k = ((l - r) / 0.01).ceil().max(1.0) as usize;
                    for s in 0..=k {
                        let p = at(w).lerp(at(z), (r + (l - r) * s as f64 / k as f64) / l);
                        if to_triangle(p, &t) < hit - 1e-9 {
                            return Err(format!(
                                "{name}: edge {w}-{z} past its release {r} m is within {hit} m at {p}"
                            ));
                        }
                    }
                }
            }
        }
    }
    // Two triangles nearer than the clearance lie within twice the longest
    // tangent length and the clearance of each other's vertices.
    let longest = triangles
        .iter()
        .map(|(_, _, t)| t[0].distance(t[1]))
        .fold(0.0, f64::max);
    let buckets = Buckets::new(
        &triangles.iter().map(|&(w, _, _)| at(w)).collect::<Vec<_>>(),
        hit + 2.0 * longest,
    );
    for (k, &(w, ends, t)) in triangles.iter().enumerate() {
        for m in buckets.around(at(w)) {
            let (w2, ends2, t2) = triangles[m];
            if m <= k || w2 == w || !may_coexist((w, ends), (w2, ends2)) {
                continue;
            }
            let apart = triangles_apart_m(&t, &t2);
            if apart < hit - 1e-9 {
                return Err(format!(
                    "corners {}-{w}-{} and {}-{w2}-{} may be driven at once {apart} m apart",
                    ends[0], ends[1], ends2[0], ends2[1]
                ));
            }
        }
    }
    Ok(rounded)
}

/// Whether one AGV may be in an arc at the corner (w, {a, b}) while another
/// is in one at (w2, {a2, b2}): for some way through each, the vertices
/// each then holds (its corner's and the one it goes on to) are disjoint,
/// and they did not come each from the other's corner vertex (a swap along
/// one edge, which holding the vertex left until the next is taken rules
/// out).
fn may_coexist((w, [a, b]): (u32, [u32; 2]), (w2, [a2, b2]): (u32, [u32; 2])) -> bool {
    let ways = |a: u32, b: u32| [(a, b), (b, a)];
    ways(a, b).iter().any(|&(from, to)| {
        ways(a2, b2).iter().any(|&(from2, to2)| {
            let held = [w, to];
            let held2 = [w2, to2];
            let shared = held.iter().any(|v| held2.contains(v));
            let swap = from == w2 && from2 == w;
            !(shared || swap)
        })
    })
}

/// The distance between two closed triangles: 0 where a side of one meets
/// a side of the other or a corner of one lies inside the other, else the
/// least distance from a corner of one to a side of the other (where two
/// disjoint convex polygons come nearest).
fn triangles_apart_m(t: &[DVec2; 3], t2: &[DVec2; 3]) -> f64 {
    let sides = |t: &[DVec2; 3]| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])];
    let touch = sides(t)
        .iter()
        .any(|&(a, b)| sides(t2).iter().any(|&(c, d)| meet(a, b, c, d)))
        || to_triangle(t[0], t2) == 0.0
        || to_triangle(t2[0], t) == 0.0;
    if touch {
        return 0.0;
    }
    t.iter()
        .map(|&p| to_triangle(p, t2))
        .chain(t2.iter().map(|&p| to_triangle(p, t)))
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn rounded_corners_keep_the_clearance_on_generated_halls(
        kind in 0..Kind::ALL.len(),
        seed in any::<u64>(),
        pitch in 0..PITCHES_M.len(),
    ) {
        let world = world(Kind::ALL[kind], seed, PITCHES_M[pitch]);
        check_corners(&world).map_err(|e| TestCaseError::fail(format!("{} seed {seed} pitch {}: {e}", Kind::ALL[kind], PITCHES_M[pitch])))?;
    }
}

/// The warehouse rounds most of its corners, and every one keeps the
/// clearance.
#[test]
fn the_warehouse_rounds_its_corners_clear() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/warehouse.json");
    let world = World::new(qosnav::Scenario::load(&path).unwrap()).unwrap();
    let rounded = check_corners(&world).unwrap();
    assert!(rounded > 4000, "{rounded} corners rounded");
}

/// The pitch chosen when `fleet.roadmap_pitch_m` is unset (docs/model.md
/// §5, "Roadmap"): the warehouse takes 3 m while its 347 vertices give 20
/// per AGV, 2.5 m while its 511 do, 2 m beyond; Nav2's depot takes 2.5 m at
/// every size, for its fewer cut vertices, room or not; the paper's aisles
/// step down as the warehouse does. A rule without the room test, or
/// without the cut vertices, fails here.
#[test]
fn the_pitch_is_the_coarsest_with_room_or_fewer_cut_vertices() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let pitch = |file: &str, agvs: usize| {
        let mut scenario = qosnav::Scenario::load(&root.join(file)).unwrap();
        scenario.radio.shadowing.enabled = false;
        scenario.agvs.count = agvs;
        let world = World::new(scenario).unwrap();
        let roadmap = world.roadmap().unwrap();
        let c = roadmap.conditions();
        (roadmap.pitch_m(), c.vertices, c.cut_vertices.len())
    };
    for (agvs, expected) in [
        (3, 3.0),
        (17, 3.0),
        (18, 2.5),
        (25, 2.5),
        (26, 2.0),
        (60, 2.0),
    ] {
        let (p, vertices, cuts) = pitch("warehouse.json", agvs);
        assert_eq!(
            (p, cuts),
            (expected, 0),
            "warehouse, {agvs} AGVs: {vertices} vertices"
        );
    }
    for (agvs, expected) in [(5, 3.0), (6, 2.5), (7, 2.0)] {
        assert_eq!(pitch("paper-aisles.json", agvs).0, expected, "{agvs} AGVs");
    }
    for agvs in [3, 8] {
        let (p, vertices, cuts) = pitch("nav2-depot.json", agvs);
        assert_eq!(p, 2.5, "depot, {agvs} AGVs");
        // Without room for the fleet: the cut vertices decided.
        assert!(vertices < 20 * agvs, "{vertices}");
        assert_eq!(cuts, 3);
    }
    // Nav2's warehouse map: the coarse lattices cut points off.
    assert_eq!(pitch("nav2-warehouse.json", 3).0, 1.5);
}
