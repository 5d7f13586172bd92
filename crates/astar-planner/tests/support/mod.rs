//! Random small maps and reference checks shared by the property tests of the
//! two planner crates (the DP crate includes this file by path).
#![allow(dead_code)]

use nav_core::raster::RasterPlanningMap;
use nav_core::{Cell, GridGeometry, PlanningMap};
use proptest::prelude::*;

/// A random small lattice of 1 m cells: obstacles where `blocked`, SE per
/// cell, and a free start and goal (when the lattice has a free cell).
#[derive(Clone, Debug)]
pub struct Case {
    pub map: RasterPlanningMap,
    pub se: Vec<f64>,
    pub start: Cell,
    pub goal: Cell,
}

impl Case {
    pub fn geometry(&self) -> GridGeometry {
        *self.map.geometry()
    }

    pub fn se_of(&self, c: Cell) -> f64 {
        self.se[self.geometry().index(c)]
    }
}

/// SE values: either multiples of 1/2 (sums are exact and ties frequent, to
/// exercise tie-breaking) or arbitrary floats in the SPEC's range (sums round).
fn se_values(len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        prop::collection::vec((0u32..8).prop_map(|k| 5.0 + 0.5 * f64::from(k)), len),
        prop::collection::vec(5.0..11.0f64, len),
    ]
}

/// Lattices of up to `max_side` x `max_side` cells with about a quarter of the
/// cells blocked (clearance 0, so a cell is free exactly when not blocked).
pub fn cases(max_side: u32) -> impl Strategy<Value = Case> {
    (1..=max_side, 1..=max_side).prop_flat_map(|(nx, ny)| cases_of_size(nx, ny))
}

/// Random cases on an `nx` x `ny` lattice.
pub fn cases_of_size(nx: u32, ny: u32) -> impl Strategy<Value = Case> {
    let len = (nx * ny) as usize;
    (
        prop::collection::vec(prop::bool::weighted(0.25), len),
        se_values(len),
        any::<prop::sample::Index>(),
        any::<prop::sample::Index>(),
    )
        .prop_filter_map("no free cell", move |(mut blocked, se, s, g)| {
            let geometry = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).ok()?;
            // Keep at least one free cell: the first one is never blocked.
            blocked[0] = false;
            let free: Vec<usize> = (0..blocked.len()).filter(|&k| !blocked[k]).collect();
            let start = geometry.cell(free[s.index(free.len())]);
            let goal = geometry.cell(free[g.index(free.len())]);
            let map = RasterPlanningMap::new(geometry, blocked, 0.0);
            Some(Case {
                map,
                se,
                start,
                goal,
            })
        })
}

/// Dijkstra on the same graph with float weights 1 and √2 and a linear scan
/// for the next node: a reference written independently of the A* code.
pub fn dijkstra_length(map: &dyn PlanningMap, start: Cell, goal: Cell) -> Option<f64> {
    let g = *map.geometry();
    let mut dist = vec![f64::INFINITY; g.len()];
    let mut done = vec![false; g.len()];
    dist[g.index(start)] = 0.0;
    loop {
        let k = (0..g.len())
            .filter(|&k| !done[k] && dist[k].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))?;
        if k == g.index(goal) {
            return Some(dist[k]);
        }
        done[k] = true;
        let c = g.cell(k);
        for n in g.neighbours8(c) {
            if !map.is_free(n) {
                continue;
            }
            let w = if n.i != c.i && n.j != c.j {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            let m = g.index(n);
            dist[m] = dist[m].min(dist[k] + w);
        }
    }
}

/// Whether `cells` is a feasible trajectory of SPEC §2 from `start` to `goal`:
/// every cell free and on the lattice, each step a stay or a move to one of the
/// 8 neighbours. Returns the reason when it is not.
pub fn check_feasible(
    map: &dyn PlanningMap,
    cells: &[Cell],
    start: Cell,
    goal: Cell,
) -> Result<(), String> {
    let g = map.geometry();
    if cells.first() != Some(&start) || cells.last() != Some(&goal) {
        return Err(format!("ends {:?}..{:?}", cells.first(), cells.last()));
    }
    for (n, c) in cells.iter().enumerate() {
        if c.i >= g.nx() || c.j >= g.ny() || !map.is_free(*c) {
            return Err(format!("slot {n}: cell {c:?} not free"));
        }
    }
    for w in cells.windows(2) {
        if w[0].chebyshev(w[1]) > 1 {
            return Err(format!("jump {:?} -> {:?}", w[0], w[1]));
        }
    }
    Ok(())
}
