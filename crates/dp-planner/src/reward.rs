//! Algorithm 1 with the objective the caller gives: a value per slot and
//! cell, maximised exactly over the same trajectories as [`crate::optimal_cells`]
//! (docs/model.md §3, "Objectives for QoS"). `dp-load` maximises Σ of a
//! reward (log of the predicted rate, whose N_b varies by slot), `dp-outage`
//! the pair (fewest short slots, then the largest Σ SE).
//!
//! A plain form of the DP, not the Σ SE planner's windowed, separable,
//! per-thread one: a reward that varies by slot defeats what makes that
//! one fast (one SE raster for every slot, memoised spans keyed by the
//! task), and a generic value has no −∞ to pad the lattice with. It keeps
//! the same pruning (slot n visits only the cells within n − 1 moves of the
//! start and N − n of the goal), the same ties and the same order of
//! summation, so with a reward equal to SE in every slot it returns the
//! cells and the objective of [`crate::optimal_cells`] bit for bit (tested).

use crate::error::DpError;
use crate::hops::explain_infeasible;
use crate::solve::MAX_SLOT_CELLS;
use crate::value::{Shortfall, SlotValue};
use astar_planner::{Lattice, UNREACHED, breadth_first, check_on_lattice};
use nav_core::{Cell, GridGeometry, PlanningMap};

/// The moves from a cell in the order ties are broken: stay, then
/// lexicographic in (dj, di) with 0 before −1 before +1 (docs/model.md §3,
/// "Ties").
const MOVES: [(i64, i64); 9] = [
    (0, 0),
    (-1, 0),
    (1, 0),
    (0, -1),
    (-1, -1),
    (1, -1),
    (0, 1),
    (-1, 1),
    (1, 1),
];

/// No cell in that direction (off the lattice, blocked or out of reach).
const NONE: u32 = u32::MAX;

/// A trajectory that maximises the caller's objective.
#[derive(Clone, Debug, PartialEq)]
pub struct RewardPlan<V> {
    /// `u[1..N]`: `cells[0]` is the start, the last the goal; slot n of the
    /// reward (counted from 0) is `cells[n]`.
    pub cells: Vec<Cell>,
    /// The objective of `cells`: `v(0, cells[0]).then(v(1, cells[1]).then(…))`,
    /// accumulated from the last slot to the first, as the pass did; no
    /// feasible trajectory has a better value in that order.
    pub value: V,
    /// The work of the plan: the slot-cells the pass visited (and the
    /// number of times the reward was read).
    pub slot_cells: usize,
}

/// The N-slot trajectory from `start` to `goal` (each step a stay or one of
/// the 8 moves, every cell free: docs/model.md §3) whose value
/// `reward(0, u[1]).then(reward(1, u[2]).then(… reward(N − 1, u[N])))` is
/// the best under [`SlotValue::compare`], ties broken as in
/// [`crate::optimal_cells`].
///
/// `reward(n, c)` is slot n's value at cell c, slots counted from 0. It is
/// called exactly once for every slot-cell that can lie on a feasible
/// trajectory (c free, within n moves of the start and N − 1 − n of the
/// goal), and for no other; the plan depends only on the values it returns.
///
/// # Errors
/// * [`nav_core::PlanError::StartOutside`] / `GoalOutside`: a cell off the lattice;
/// * `Unreachable`, `TooFewSlots`: no feasible trajectory (as [`crate::optimal_cells`]);
/// * [`DpError::NonFiniteReward`]: a value read is NaN or infinite (the first
///   one met, from the last slot back);
/// * [`DpError::TooManySlotCells`]: more slot-cells than [`MAX_SLOT_CELLS`],
///   refused before anything of that size is allocated.
pub fn best_cells_by<V: SlotValue>(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
    mut reward: impl FnMut(usize, Cell) -> V,
) -> Result<RewardPlan<V>, DpError> {
    let geometry = *map.geometry();
    check_on_lattice(&geometry, start, true)?;
    check_on_lattice(&geometry, goal, false)?;
    let infeasible = || DpError::from(explain_infeasible(map, start, goal, slots, false));
    let Some(reach) = Reach::new(map, start, goal, slots)? else {
        return Err(infeasible());
    };
    let mut values: Vec<Option<V>> = vec![None; reach.slot_cells];
    // The backward pass of eq. (8): V_n(c) = reward(n, c) followed by the
    // best V_{n+1} among c's moves, the first best in the tie order.
    for n in (0..slots).rev() {
        for k in 0..reach.cells.len() {
            let Some(at) = reach.slot(k, n) else {
                continue;
            };
            let cell = geometry.cell(reach.cells[k]);
            let r = reward(n, cell);
            if let Some(value) = r.non_finite() {
                return Err(DpError::NonFiniteReward {
                    slot: n,
                    cell,
                    value,
                });
            }
            values[at] = if n + 1 == slots {
                Some(r)
            } else {
                reach.best_move(&values, k, n + 1).map(|(_, v)| r.then(v))
            };
        }
    }
    let first = reach.start;
    let Some(value) = reach.slot(first, 0).and_then(|at| values[at]) else {
        return Err(infeasible());
    };
    // The forward walk: at each slot the move the pass took, found by the
    // same rule on the same values, so the cells attain `value` exactly.
    let mut cells = Vec::with_capacity(slots);
    cells.push(start);
    let mut k = first;
    for n in 1..slots {
        let Some((next, _)) = reach.best_move(&values, k, n) else {
            return Err(infeasible());
        };
        k = next;
        cells.push(geometry.cell(reach.cells[k]));
    }
    Ok(RewardPlan {
        cells,
        value,
        slot_cells: reach.slot_cells,
    })
}

/// `dp-load`'s core: the trajectory with the largest Σ of `reward(n, c)`,
/// summed from the last slot to the first (docs/model.md §3, "Objectives
/// for QoS"). With `reward(n, c)` = SE(c) it is [`crate::optimal_cells`]'s
/// plan, cells and objective bit for bit.
///
/// # Errors
/// Those of [`best_cells_by`].
pub fn max_reward_cells(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
    reward: impl FnMut(usize, Cell) -> f64,
) -> Result<RewardPlan<f64>, DpError> {
    best_cells_by(map, start, goal, slots, reward)
}

/// `dp-outage`'s core: `slot(n, c)` says whether slot n at cell c is short
/// (its predicted rate below the requirement) and its SE; the trajectory
/// has the fewest short slots, and among those the largest Σ SE, compared
/// as a pair ([`Shortfall`]), never as a weighted sum (docs/model.md §3,
/// "Objectives for QoS").
///
/// # Errors
/// Those of [`best_cells_by`]; a NaN or infinite SE is
/// [`DpError::NonFiniteReward`].
pub fn fewest_short_cells(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
    mut slot: impl FnMut(usize, Cell) -> (bool, f64),
) -> Result<RewardPlan<Shortfall>, DpError> {
    best_cells_by(map, start, goal, slots, |n, c| {
        let (short, se) = slot(n, c);
        Shortfall::slot(short, se)
    })
}

/// The cells that can lie on a feasible trajectory, each with the slots it
/// can be at and its moves: slot n holds cell c when d_start(c) ≤ n and
/// d_goal(c) ≤ N − 1 − n (slots from 0), a contiguous run of slots per cell,
/// stored cell after cell.
struct Reach {
    /// Lattice index of each cell within reach, in index order.
    cells: Vec<usize>,
    /// Its first slot, d_start.
    first: Vec<usize>,
    /// Its last slot, N − 1 − d_goal.
    last: Vec<usize>,
    /// Where its slots' values start in the value buffer.
    offset: Vec<usize>,
    /// Its 9 moves in the tie order, as positions in `cells` ([`NONE`] for none).
    moves: Vec<[u32; 9]>,
    /// The start's position in `cells`.
    start: usize,
    /// Σ over cells of their slots.
    slot_cells: usize,
}

impl Reach {
    /// `None` when no feasible trajectory exists.
    fn new(
        map: &dyn PlanningMap,
        start: Cell,
        goal: Cell,
        slots: usize,
    ) -> Result<Option<Self>, DpError> {
        let geometry = *map.geometry();
        let free = map.free_mask();
        let (s, g) = (geometry.index(start), geometry.index(goal));
        if slots == 0 || !free[s] || !free[g] {
            return Ok(None);
        }
        // N − 1 moves at most; a larger N reaches every cell it can anyway.
        let budget = u32::try_from(slots - 1).unwrap_or(UNREACHED - 1);
        let from_start = distances(&geometry, free, s, budget);
        let from_goal = distances(&geometry, free, g, budget);
        let mut reach = Self {
            cells: Vec::new(),
            first: Vec::new(),
            last: Vec::new(),
            offset: Vec::new(),
            moves: Vec::new(),
            start: 0,
            slot_cells: 0,
        };
        let mut position = vec![NONE; geometry.len()];
        for (k, (&ds, &dg)) in from_start.iter().zip(&from_goal).enumerate() {
            if ds == UNREACHED || dg == UNREACHED {
                continue;
            }
            let (ds, dg) = (ds as usize, dg as usize);
            let Some(span) = slots.checked_sub(ds + dg) else {
                continue;
            };
            if span == 0 {
                continue;
            }
            position[k] = reach.cells.len() as u32;
            reach.cells.push(k);
            reach.first.push(ds);
            reach.last.push(slots - 1 - dg);
            reach.offset.push(reach.slot_cells);
            reach.slot_cells = reach.slot_cells.saturating_add(span);
            if reach.slot_cells > MAX_SLOT_CELLS {
                return Err(DpError::TooManySlotCells {
                    slot_cells: reach.slot_cells,
                    limit: MAX_SLOT_CELLS,
                });
            }
        }
        if position[s] == NONE {
            return Ok(None);
        }
        reach.start = position[s] as usize;
        let (nx, ny) = (i64::from(geometry.nx()), i64::from(geometry.ny()));
        reach.moves = reach
            .cells
            .iter()
            .map(|&k| {
                let c = geometry.cell(k);
                MOVES.map(|(di, dj)| {
                    let (i, j) = (i64::from(c.i) + di, i64::from(c.j) + dj);
                    if (0..nx).contains(&i) && (0..ny).contains(&j) {
                        position[(j * nx + i) as usize]
                    } else {
                        NONE
                    }
                })
            })
            .collect();
        Ok(Some(reach))
    }

    /// Where cell `k`'s value at slot `n` is kept, if slot n can hold it.
    #[inline]
    fn slot(&self, k: usize, n: usize) -> Option<usize> {
        (self.first[k] <= n && n <= self.last[k]).then(|| self.offset[k] + n - self.first[k])
    }

    /// The first move from cell `k` in the tie order whose value at slot
    /// `n` is the best: the pass and the walk both choose by it.
    #[inline]
    fn best_move<V: SlotValue>(&self, values: &[Option<V>], k: usize, n: usize) -> Option<(usize, V)> {
        let mut best: Option<(usize, V)> = None;
        for &m in &self.moves[k] {
            if m == NONE {
                continue;
            }
            let m = m as usize;
            let Some(v) = self.slot(m, n).and_then(|at| values[at]) else {
                continue;
            };
            if best.is_none_or(|(_, b)| v.compare(&b).is_gt()) {
                best = Some((m, v));
            }
        }
        best
    }
}

/// Fewest moves from lattice index `from` through free cells, up to `budget`.
fn distances(geometry: &GridGeometry, free: &[bool], from: usize, budget: u32) -> Vec<u32> {
    let lattice = Lattice {
        nx: geometry.nx() as usize,
        ny: geometry.ny() as usize,
    };
    let mut dist = vec![UNREACHED; geometry.len()];
    let mut queue = Vec::new();
    breadth_first(&lattice, from, budget, &mut dist, &mut queue, |m, _| free[m]);
    dist
}
