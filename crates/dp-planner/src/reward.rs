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
use crate::solve::{MAX_SLOT_CELLS, MOVES};
use crate::value::{Shortfall, SlotValue};
use astar_planner::{Lattice, UNREACHED, breadth_first, check_on_lattice};
use nav_core::{Cell, GridGeometry, PlanningMap};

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
    let mut values: Vec<V> = Vec::new();
    // The backward pass of eq. (8): V_n(c) = reward(n, c) followed by the
    // best V_{n+1} among c's moves, the first best in the tie order. Slot
    // n + 1 is complete before slot n reads it: every slot-cell it holds was
    // written, or the pass has stopped.
    for n in (0..slots).rev() {
        for &k in reach.at_slot(n) {
            let k = k as usize;
            let cell = reach.cells[k];
            let r = reward(n, cell);
            if let Some(value) = r.non_finite() {
                return Err(DpError::NonFiniteReward {
                    slot: n,
                    cell,
                    value,
                });
            }
            let v = if n + 1 == slots {
                // The goal alone: the first value read fills the buffer,
                // which the pass then overwrites slot-cell by slot-cell.
                values = vec![r; reach.slot_cells];
                r
            } else {
                // Never `None`: a cell within reach at slot n has a move
                // towards the goal within reach at n + 1 (docs/model.md §3,
                // "Objectives for QoS").
                let Some((_, rest)) = reach.best_move(&values, k, n + 1) else {
                    return Err(infeasible());
                };
                r.then(rest)
            };
            // Never `None` either: slot n holds the cell and the buffer has
            // every slot-cell; a broken invariant is an error, not a panic.
            let entry = reach.slot(k, n).and_then(|at| values.get_mut(at));
            *entry.ok_or_else(infeasible)? = v;
        }
    }
    let first = reach.start;
    let Some(&value) = reach.slot(first, 0).and_then(|at| values.get(at)) else {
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
        cells.push(reach.cells[k]);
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
/// whose values are stored one after another, cell after cell.
struct Reach {
    /// Each cell within reach, in index order.
    cells: Vec<Cell>,
    /// Its run of slots and where their values start.
    runs: Vec<Run>,
    /// Its 9 moves in the tie order, as positions in `cells` ([`NONE`] for none).
    moves: Vec<[u32; 9]>,
    /// The cells each slot holds, slot after slot, each slot's in index order.
    by_slot: Vec<u32>,
    /// Where each slot's cells start in `by_slot` (N + 1 entries).
    slot_start: Vec<usize>,
    /// The start's position in `cells`.
    start: usize,
    /// Σ over cells of their slots.
    slot_cells: usize,
}

/// A cell's slots `first..first + len` and the position of slot `first`'s
/// value; all below 2³², as the slot-cells are at most [`MAX_SLOT_CELLS`].
#[derive(Clone, Copy)]
struct Run {
    first: u32,
    len: u32,
    offset: u32,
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
        // Each cell within reach with its first slot and slot count.
        let mut within = Vec::new();
        let mut slot_cells = 0usize;
        for (k, (&ds, &dg)) in from_start.iter().zip(&from_goal).enumerate() {
            if ds == UNREACHED || dg == UNREACHED {
                continue;
            }
            let Some(len) = slots.checked_sub(ds as usize + dg as usize) else {
                continue;
            };
            if len > 0 {
                within.push((k, ds, len));
                slot_cells = slot_cells.saturating_add(len);
            }
        }
        if slot_cells > MAX_SLOT_CELLS {
            return Err(DpError::TooManySlotCells {
                slot_cells,
                limit: MAX_SLOT_CELLS,
            });
        }
        if from_goal[s] == UNREACHED || within.is_empty() {
            return Ok(None);
        }
        // Below 2³² from here on: every run lies within the slot-cells, and
        // a feasible task has a cell in each of its N slots.
        let narrow = |x: usize| u32::try_from(x).unwrap_or(u32::MAX);
        let mut position = vec![NONE; geometry.len()];
        let mut cells = Vec::with_capacity(within.len());
        let mut runs = Vec::with_capacity(within.len());
        let mut offset = 0;
        for &(k, first, len) in &within {
            position[k] = narrow(cells.len());
            cells.push(geometry.cell(k));
            runs.push(Run {
                first,
                len: narrow(len),
                offset: narrow(offset),
            });
            offset += len;
        }
        let (nx, ny) = (i64::from(geometry.nx()), i64::from(geometry.ny()));
        let moves = cells
            .iter()
            .map(|&c| {
                // In the tie order (docs/model.md §3, "Ties").
                MOVES.map(|(di, dj)| {
                    let (i, j) = (
                        i64::from(c.i) + i64::from(di),
                        i64::from(c.j) + i64::from(dj),
                    );
                    if (0..nx).contains(&i) && (0..ny).contains(&j) {
                        position[(j * nx + i) as usize]
                    } else {
                        NONE
                    }
                })
            })
            .collect();
        // Each slot's cells, by counting; positions ascend within a slot.
        let mut slot_start = vec![0usize; slots + 1];
        for run in &runs {
            for n in run.first..run.first + run.len {
                slot_start[n as usize + 1] += 1;
            }
        }
        for n in 0..slots {
            slot_start[n + 1] += slot_start[n];
        }
        let mut fill = slot_start.clone();
        let mut by_slot = vec![0u32; slot_cells];
        for (k, run) in runs.iter().enumerate() {
            for n in run.first..run.first + run.len {
                let n = n as usize;
                by_slot[fill[n]] = narrow(k);
                fill[n] += 1;
            }
        }
        Ok(Some(Self {
            start: position[s] as usize,
            cells,
            runs,
            moves,
            by_slot,
            slot_start,
            slot_cells,
        }))
    }

    /// The positions of the cells slot `n` holds.
    fn at_slot(&self, n: usize) -> &[u32] {
        &self.by_slot[self.slot_start[n]..self.slot_start[n + 1]]
    }

    /// Where cell `k`'s value at slot `n` is kept, if slot n can hold it.
    #[inline]
    fn slot(&self, k: usize, n: usize) -> Option<usize> {
        let run = self.runs[k];
        // One comparison: below `first` wraps to a large number.
        let d = (n as u32).wrapping_sub(run.first);
        (d < run.len).then(|| (run.offset + d) as usize)
    }

    /// The first move from cell `k` in the tie order whose value at slot
    /// `n` is the best: the pass and the walk both choose by it.
    #[inline(always)]
    fn best_move<V: SlotValue>(&self, values: &[V], k: usize, n: usize) -> Option<(usize, V)> {
        let mut best: Option<(usize, V)> = None;
        for &m in &self.moves[k] {
            if m == NONE {
                continue;
            }
            let m = m as usize;
            let Some(&v) = self.slot(m, n).and_then(|at| values.get(at)) else {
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
    breadth_first(&lattice, from, budget, &mut dist, &mut queue, |m, _| {
        free[m]
    });
    dist
}
