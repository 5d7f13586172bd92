//! Random space-time scenes for the tests of both planners (the DP crate
//! includes this file by path): a small lattice with obstacles, other agents'
//! plans reserved in a real `ReservationTable`, and a task for agent
//! [`ME`]. Every check here asks the table directly, over windows computed
//! from `HoldRule::slot_window`, never through the planners' own helpers.
#![allow(dead_code)]

use std::f64::consts::FRAC_1_SQRT_2;

use astar_planner::PathLength;
use nav_core::raster::RasterPlanningMap;
use nav_core::{
    AgentId, Cell, Conflicts, GridGeometry, HoldRule, PlanningMap, Reservations, Trajectory,
};
use proptest::prelude::*;
use reservations::ReservationTable;

/// The agent that plans; the others are 0, 1, 2, ...
pub const ME: AgentId = AgentId(9);

#[derive(Clone, Debug)]
pub struct Scene {
    pub map: RasterPlanningMap,
    pub se: Vec<f64>,
    pub table: ReservationTable,
    /// The plans reserved, one per other agent.
    pub others: Vec<(AgentId, Trajectory)>,
    pub start: Cell,
    pub goal: Cell,
    pub t0_s: f64,
    pub slot_s: f64,
}

impl Scene {
    pub fn geometry(&self) -> GridGeometry {
        *self.map.geometry()
    }

    pub fn rule(&self) -> HoldRule {
        self.table.hold_rule()
    }

    pub fn conflicts(&self) -> Conflicts<'_> {
        Conflicts::new(&self.table, ME, self.t0_s, self.slot_s).expect("a usable time")
    }

    /// Slot `n` of a plan of `slots` slots may use `c`: one table query.
    pub fn is_free(&self, c: Cell, n: usize, slots: usize) -> bool {
        let (from, to) = self.rule().slot_window(self.t0_s, self.slot_s, n, slots);
        !self.table.is_blocked(ME, c, from, to)
    }

    /// Whether the goal may be the last cell of a plan of `n` slots.
    pub fn goal_open(&self, n: usize) -> bool {
        self.is_free(self.goal, n, n)
    }

    pub fn trajectory(&self, cells: Vec<Cell>) -> Trajectory {
        Trajectory {
            cells,
            t0_s: self.t0_s,
            slot_s: self.slot_s,
            objective: 0.0,
        }
    }

    /// A plan from start to goal, stays and 8-moves through free cells,
    /// whose every slot-cell is free of the others' holds.
    pub fn check_plan(&self, cells: &[Cell]) -> Result<(), String> {
        let g = self.geometry();
        if cells.first() != Some(&self.start) || cells.last() != Some(&self.goal) {
            return Err(format!("ends {:?}..{:?}", cells.first(), cells.last()));
        }
        let slots = cells.len();
        for (k, &c) in cells.iter().enumerate() {
            if c.i >= g.nx() || c.j >= g.ny() || !self.map.is_free(c) {
                return Err(format!("slot {}: {c:?} is not free", k + 1));
            }
            if !self.is_free(c, k + 1, slots) {
                return Err(format!("slot {}: {c:?} is held by another agent", k + 1));
            }
        }
        match cells.windows(2).find(|w| w[0].chebyshev(w[1]) > 1) {
            Some(w) => Err(format!("jump {:?} -> {:?}", w[0], w[1])),
            None => Ok(()),
        }
    }

    /// Reserves `mine` for [`ME`] and checks the separation the table is
    /// for: whenever one of my slots and one of another agent's are held at
    /// a common instant, their cells' centres are farther apart than the
    /// clearance.
    pub fn check_separation(&self, mine: &Trajectory) -> Result<(), String> {
        let mut table = self.table.clone();
        table
            .reserve_plan(ME, mine)
            .map_err(|e| format!("reserving: {e}"))?;
        let rule = self.rule();
        let windows = |t: &Trajectory| -> Vec<(Cell, f64, f64)> {
            let n = t.cells.len();
            (1..=n)
                .map(|k| {
                    let (s, e) = rule.slot_window(t.t0_s, t.slot_s, k, n);
                    (t.cells[k - 1], s, e)
                })
                .collect()
        };
        let g = self.geometry();
        for (agent, other) in &self.others {
            for &(a, sa, ea) in &windows(mine) {
                for &(b, sb, eb) in &windows(other) {
                    let d = g.centre(a).distance(g.centre(b));
                    if sa.max(sb) < ea.min(eb) && d <= rule.clearance_m() {
                        return Err(format!(
                            "{a:?} and {agent:?}'s {b:?} are {d} m apart over [{}, {})",
                            sa.max(sb),
                            ea.min(eb)
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The length of the moves a plan makes (stays add nothing).
pub fn length_of(cells: &[Cell]) -> PathLength {
    cells.windows(2).fold(PathLength::ZERO, |l, w| {
        let (di, dj) = (w[0].i.abs_diff(w[1].i), w[0].j.abs_diff(w[1].j));
        l + PathLength::octile(di, dj)
    })
}

/// The earliest arrival of a conflict-free plan within `horizon` slots and
/// the shortest length among those that arrive then, by a layered search
/// over every (cell, slot) state: the definition, written without A*.
pub fn earliest_arrival(scene: &Scene, horizon: usize) -> Option<(usize, PathLength)> {
    let g = scene.geometry();
    let mut layer: Vec<Option<PathLength>> = vec![None; g.len()];
    // Slot 1 is a middle slot unless the plan ends there.
    if scene.is_free(scene.start, 1, usize::MAX) && scene.map.is_free(scene.start) {
        layer[g.index(scene.start)] = Some(PathLength::ZERO);
    }
    for n in 1..=horizon {
        if let Some(length) = layer[g.index(scene.goal)]
            && scene.goal_open(n)
        {
            return Some((n, length));
        }
        let mut next: Vec<Option<PathLength>> = vec![None; g.len()];
        for (k, length) in layer.iter().enumerate() {
            let Some(length) = *length else { continue };
            let c = g.cell(k);
            for m in std::iter::once(c).chain(g.neighbours8(c)) {
                if !scene.map.is_free(m) || !scene.is_free(m, n + 1, usize::MAX) {
                    continue;
                }
                let l = length + length_of(&[c, m]);
                let slot = &mut next[g.index(m)];
                if slot.is_none_or(|old| l < old) {
                    *slot = Some(l);
                }
            }
        }
        layer = next;
    }
    None
}

/// A walk from `start`: each choice picks the stay or one of the lattice
/// neighbours of the current cell.
fn walk(geometry: &GridGeometry, start: Cell, choices: &[prop::sample::Index]) -> Vec<Cell> {
    let mut cells = vec![start];
    for choice in choices {
        let c = *cells.last().expect("the walk holds the start");
        let options: Vec<Cell> = std::iter::once(c).chain(geometry.neighbours8(c)).collect();
        cells.push(options[choice.index(options.len())]);
    }
    cells
}

/// A 5 x 3 hall of 1 m cells whose middle row has the best SE, with a rule
/// of no early margin, `after_s` late and no clearance; agent 0 comes down
/// column 2 from 2.25 s on, one cell per second, while a plan from (0, 1) at
/// t0 = 0 would ride along row 1 and be at (2, 1) in slot 3, [2, 3).
pub fn crossing(after_s: f64) -> (RasterPlanningMap, Vec<f64>, ReservationTable) {
    let g = GridGeometry::new(5.0, 3.0, 1.0).expect("a valid lattice");
    let map = RasterPlanningMap::new(g, vec![false; g.len()], 0.0);
    let se = (0..g.len())
        .map(|k| if g.cell(k).j == 1 { 9.0 } else { 5.0 })
        .collect();
    let rule = HoldRule::new(0.0, after_s, 0.0).expect("a valid rule");
    let mut table = ReservationTable::new(g, rule);
    let down = Trajectory {
        cells: vec![Cell::new(2, 2), Cell::new(2, 1), Cell::new(2, 0)],
        t0_s: 2.25,
        slot_s: 1.0,
        objective: 0.0,
    };
    table
        .reserve_plan(AgentId(0), &down)
        .expect("a plan on the lattice");
    (map, se, table)
}

fn rule() -> impl Strategy<Value = HoldRule> {
    (
        prop::sample::select(vec![0.0, 0.25, 0.5]),
        prop::sample::select(vec![0.0, 0.25, 0.5, 1.0]),
        // On 1 m cells: the cell alone, a plus, a 3 x 3 block.
        prop::sample::select(vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.5]),
    )
        .prop_map(|(b, a, c)| HoldRule::new(b, a, c).expect("a valid rule"))
}

fn slot_s() -> impl Strategy<Value = f64> {
    prop::sample::select(vec![0.5, 0.75, 1.0, FRAC_1_SQRT_2])
}

/// Scenes on lattices of 2 to `max_side` cells a side (1 m cells, about a
/// fifth blocked, SE in steps of 1/2 or arbitrary), with up to three other
/// agents' plans of 3 to 13 slots starting between 0 and 6 s (so that they
/// cross the task's plan rather than stand on its start), and a task between
/// free cells from t0 in [0, 1] s, its goal a cell no other agent parks on
/// for ever where there is one.
pub fn scenes(max_side: u32) -> impl Strategy<Value = Scene> {
    (2..=max_side, 2..=max_side).prop_flat_map(|(nx, ny)| {
        let len = (nx * ny) as usize;
        let other = (
            0..len,
            prop::collection::vec(any::<prop::sample::Index>(), 2..12),
            0..24i32,
            slot_s(),
        );
        let se = prop_oneof![
            prop::collection::vec((0u32..8).prop_map(|k| 5.0 + 0.5 * f64::from(k)), len),
            prop::collection::vec(5.0..11.0f64, len),
        ];
        (
            prop::collection::vec(prop::bool::weighted(0.2), len),
            se,
            rule(),
            prop::collection::vec(other, 0..4),
            (any::<prop::sample::Index>(), any::<prop::sample::Index>()),
            (0..4i32, slot_s()),
        )
            .prop_map(
                move |(mut blocked, se, rule, others, (s, t), (t0_q, slot_s))| {
                    let geometry = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0)
                        .expect("a valid lattice");
                    blocked[0] = false;
                    let free: Vec<usize> = (0..len).filter(|&k| !blocked[k]).collect();
                    let mut table = ReservationTable::new(geometry, rule);
                    let others: Vec<(AgentId, Trajectory)> = others
                        .into_iter()
                        .enumerate()
                        .map(|(a, (from, moves, t0_q, slot_s))| {
                            let plan = Trajectory {
                                cells: walk(&geometry, geometry.cell(from), &moves),
                                t0_s: f64::from(t0_q) * 0.25,
                                slot_s,
                                objective: 0.0,
                            };
                            let agent = AgentId(a as u32);
                            table
                                .reserve_plan(agent, &plan)
                                .expect("a plan on the lattice");
                            (agent, plan)
                        })
                        .collect();
                    // Goals another agent parks on for ever allow no plan at
                    // all; keep them rare (when every free cell is parked on).
                    let parked =
                        |k: &usize| table.is_blocked(ME, geometry.cell(*k), 1e9, f64::INFINITY);
                    let goals: Vec<usize> = free.iter().copied().filter(|k| !parked(k)).collect();
                    let goals = if goals.is_empty() { &free } else { &goals };
                    Scene {
                        map: RasterPlanningMap::new(geometry, blocked, 0.0),
                        se,
                        start: geometry.cell(free[s.index(free.len())]),
                        goal: geometry.cell(goals[t.index(goals.len())]),
                        table,
                        others,
                        t0_s: f64::from(t0_q) * 0.25,
                        slot_s,
                    }
                },
            )
    })
}
