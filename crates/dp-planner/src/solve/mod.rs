//! The backward pass of eq. (8) and the forward walk of Algorithm 1.
//!
//! Values V_n(c), the best Σ SE of slots n..N from cell c at slot n, live on a
//! lattice padded by one cell of -inf on every side, so the 3 x 3
//! neighbourhood of any cell is read without bounds tests. -inf stands for
//! "cannot reach the goal in time" and for blocked cells; SE values are finite,
//! so no sum is ever NaN.
//!
//! The steps of a plan, one module each: [`workspace`] (the buffers a plan
//! runs in), [`spans`] (the searches, the spans and the masks), [`frame`]
//! (remembered spans), [`pass`] (the backward pass) and [`walk`] (the
//! forward walk). This module runs them in that order for one plan.
//!
//! **Invariant:** a plan's cells and objective are those of eq. (8) over the
//! whole lattice, ties included, whatever the thread planned before and
//! whatever its [`DpTuning`] (docs/model.md §3).

mod frame;
mod pass;
mod spans;
mod walk;
mod workspace;

use crate::error::DpError;
use crate::tuning::DpTuning;
use frame::Frame;
use nav_core::{Cell, Conflicts, GridGeometry, PlanningMap};
use pass::{backward_pass, clear_values, lay_out_kept, split_for};
pub(crate) use spans::fewest_moves;
use spans::{find_conflicts, find_spans};
use std::cell::RefCell;
use walk::forward_walk;
// The tie order (docs/model.md §3, "Ties"), which the QoS objectives' DP
// shares.
pub(crate) use walk::MOVES;
use workspace::Workspace;

/// The most slot-cells (Σ over slots of the cells the pass visits, plus one
/// per row and slot for the span table) a plan may need: 2³² - 1, so that
/// every offset into the kept values and every slot number fits a u32.
/// Memory runs out before it on most machines (the span table alone is
/// 12 bytes per row and slot), while a 400 m x 400 m hall of 0.5 m cells
/// with shelf rows, planned corner to corner, needs a twentieth of it.
pub const MAX_SLOT_CELLS: usize = u32::MAX as usize;

/// Unreached in a breadth-first search.
const FAR: u32 = astar_planner::UNREACHED;

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// The result of the DP: one cell per slot and V_1(start).
#[derive(Clone, Debug, PartialEq)]
pub struct DpPlan {
    /// `u[1..N]`: `cells[0]` is the start, the last the goal.
    pub cells: Vec<Cell>,
    /// Σ SE over `cells`, summed from the last slot to the first (it is
    /// V_1(start), accumulated by the backward pass in that order).
    pub objective: f64,
    /// The work of the plan: Σ over slots of the cells the backward pass visited.
    pub slot_cells: usize,
    /// Bytes of the values kept to recover the path: every K-th slot's
    /// (see [`DpPlan::kept_every`]) plus the walk's recomputed stretch.
    pub kept_bytes: usize,
    /// K: the values of one slot in K are kept.
    pub kept_every: usize,
    /// Bytes of DP buffers this plan used: values, SE and distances over the
    /// padded lattice, the span table, the kept values and smaller scratch (A*'s
    /// buffers come on top). The thread keeps them for its next plan.
    pub workspace_bytes: usize,
    /// Slot-cells the pass would visit that other agents hold: the mask's
    /// size (0 without reservations).
    pub masked_slot_cells: usize,
}

/// Runs the DP, keeping clear of `conflicts` if given. The caller has checked
/// the cells and the SE slice; returns `None` when no trajectory exists (goal
/// unreachable, too few slots, or every trajectory conflicted), which the
/// caller then explains.
pub(crate) fn solve(
    map: &dyn PlanningMap,
    se: &[f64],
    (start, goal): (Cell, Cell),
    slots: usize,
    conflicts: Option<&Conflicts>,
    tuning: &DpTuning,
) -> Result<Option<DpPlan>, DpError> {
    let geometry = *map.geometry();
    let free = map.free_mask();
    let (s, g) = (geometry.index(start), geometry.index(goal));
    if !free[s] || !free[g] || slots == 0 {
        return Ok(None);
    }
    if slots == 1 {
        let held = conflicts.is_some_and(|c| !c.is_free(start, 1, 1));
        return Ok((s == g && !held).then(|| DpPlan {
            cells: vec![start],
            objective: se[s],
            slot_cells: 1,
            kept_bytes: 0,
            kept_every: 1,
            workspace_bytes: 0,
            masked_slot_cells: 0,
        }));
    }
    let rows = geometry.ny() as usize;
    let table = slots.saturating_mul(rows);
    let too_many = |slot_cells| DpError::TooManySlotCells {
        slot_cells,
        limit: MAX_SLOT_CELLS,
    };
    // Refuse absurd N before allocating anything of its size.
    if table > MAX_SLOT_CELLS {
        return Err(too_many(table));
    }
    WORKSPACE.with_borrow_mut(|ws| {
        ws.prepare(&geometry);
        let Some(reach) = reach(&geometry, start, goal, slots) else {
            return Ok(None);
        };
        fill_se(ws, &geometry, free, se, reach)?;
        ws.frames.sync(&geometry, free);
        let task = (s, g, slots);
        let remembered = (tuning.frame_memo() && conflicts.is_none())
            .then(|| ws.frames.frames.get(&task))
            .flatten();
        let (feasible, search_bytes) = match remembered {
            Some(frame) => {
                frame.restore(&mut ws.spans, &mut ws.slot_rows, rows, slots);
                (frame.feasible, frame.search_bytes)
            }
            None => {
                let feasible = find_spans(ws, rows, start, goal, slots);
                // A task is kept from its second search on: most tasks of
                // a long lifelong trial come once, and copying their spans
                // cost more than the memo saved.
                if ws.frames.seen_before(task)
                    && let Some(frame) = Frame::of(ws, feasible, rows)
                {
                    ws.frames.keep(task, frame);
                }
                (feasible, ws.search_bytes())
            }
        };
        let found = Found {
            feasible,
            search_bytes,
        };
        plan_in_frame(ws, found, (start, goal), slots, se[g], conflicts, tuning)
    })
}

/// What the searches of a plan found, or its remembered frame.
struct Found {
    /// Whether the goal is in reach at all.
    feasible: bool,
    search_bytes: usize,
}

/// The plan once the spans are known.
fn plan_in_frame(
    ws: &mut Workspace,
    Found {
        feasible,
        search_bytes,
    }: Found,
    (start, goal): (Cell, Cell),
    slots: usize,
    se_goal: f64,
    conflicts: Option<&Conflicts>,
    tuning: &DpTuning,
) -> Result<Option<DpPlan>, DpError> {
    let rows = ws.ph - 2;
    let table = slots.saturating_mul(rows);
    let too_many = |slot_cells| DpError::TooManySlotCells {
        slot_cells,
        limit: MAX_SLOT_CELLS,
    };
    if !feasible {
        return Ok(None);
    }
    let masked_slot_cells = match conflicts {
        Some(conflicts) => find_conflicts(ws, conflicts, slots),
        None => {
            ws.blocked_at.clear();
            0
        }
    };
    let slot_cells = lay_out_kept(ws, rows, slots, tuning.kept_every());
    if slot_cells + table > MAX_SLOT_CELLS {
        clear_values(ws, rows, slots);
        return Err(too_many(slot_cells + table));
    }
    let split = split_for(slot_cells, slots, tuning.pieces());
    ws.pieces = 0;
    let objective = if split.pieces > 1 && rayon::current_thread_index().is_none() {
        // Onto a pool thread, so that handing out pieces is cheap.
        rayon::scope(|_| backward_pass(ws, start, goal, slots, se_goal, split))
    } else {
        backward_pass(ws, start, goal, slots, se_goal, split)
    };
    if objective == f64::NEG_INFINITY {
        // Every trajectory meets another agent's hold (without
        // reservations this cannot happen once the searches found the
        // goal in time).
        clear_values(ws, rows, slots);
        return Ok(None);
    }
    let cells = forward_walk(ws, start, goal, slots, se_goal);
    debug_assert_eq!(cells.last(), Some(&goal));
    clear_values(ws, rows, slots);
    let kept_bytes = size_of_val(&ws.kept[..]) + size_of_val(&ws.window[..]);
    Ok(Some(DpPlan {
        cells,
        objective,
        slot_cells,
        kept_bytes,
        kept_every: ws.stride,
        workspace_bytes: ws.bytes(search_bytes, conflicts.is_some()),
        masked_slot_cells,
    }))
}

/// The box of cells within N - 1 moves of both the start and the goal when
/// nothing is in the way (lattice columns i0..=i1, rows j0..=j1), or `None`
/// if there is no such cell. No search or pass of the plan reaches beyond it.
fn reach(geometry: &GridGeometry, start: Cell, goal: Cell, slots: usize) -> Option<[u32; 4]> {
    let r = u32::try_from(slots - 1).unwrap_or(u32::MAX);
    let lo = |a: u32, b: u32| a.saturating_sub(r).max(b.saturating_sub(r));
    let hi = |a: u32, b: u32, len: u32| a.saturating_add(r).min(b.saturating_add(r)).min(len - 1);
    let (i0, i1) = (lo(start.i, goal.i), hi(start.i, goal.i, geometry.nx()));
    let (j0, j1) = (lo(start.j, goal.j), hi(start.j, goal.j, geometry.ny()));
    (i0 <= i1 && j0 <= j1).then_some([i0, i1, j0, j1])
}

/// Copies SE into the padded lattice, -inf on blocked cells, over the box
/// `reach` only, and fences the box with a ring of -inf. A cell beyond the
/// box is more than N - 1 moves from the start or the goal, and so is every
/// cell a shortest path through it could serve: fenced in, the searches
/// label exactly the cells that matter, no span leaves the box, and what the
/// buffer holds beyond the fence (an earlier plan's SE) is never read.
///
/// # Errors
/// [`DpError::NonFiniteSe`] for a free cell of the box whose SE is not finite.
fn fill_se(
    ws: &mut Workspace,
    geometry: &GridGeometry,
    free: &[bool],
    se: &[f64],
    reach: [u32; 4],
) -> Result<(), DpError> {
    let nx = geometry.nx() as usize;
    let [i0, i1, j0, j1] = reach.map(|v| v as usize);
    let w = i1 - i0 + 1;
    // The check is folded into a flag, not a branch, so the copy vectorises;
    // the offending cell is looked up only when there is one.
    let mut bad = false;
    for j in j0..=j1 {
        let (from, to) = (j * nx + i0, (j + 1) * ws.pw + i0 + 1);
        let cells = ws.se[to..to + w].iter_mut().zip(&se[from..from + w]);
        for ((out, &v), &f) in cells.zip(&free[from..from + w]) {
            bad |= f & !v.is_finite();
            *out = if f { v } else { f64::NEG_INFINITY };
        }
    }
    // The fence: padded rows j0 and j1 + 2, padded columns i0 and i1 + 2.
    let pw = ws.pw;
    for pj in [j0, j1 + 2] {
        ws.se[pj * pw + i0..=pj * pw + i1 + 2].fill(f64::NEG_INFINITY);
    }
    for pj in j0 + 1..=j1 + 1 {
        ws.se[pj * pw + i0] = f64::NEG_INFINITY;
        ws.se[pj * pw + i1 + 2] = f64::NEG_INFINITY;
    }
    if !bad {
        return Ok(());
    }
    let k = (j0..=j1)
        .flat_map(|j| j * nx + i0..=j * nx + i1)
        .find(|&k| free[k] && !se[k].is_finite())
        .unwrap_or_default();
    Err(DpError::NonFiniteSe {
        cell: geometry.cell(k),
        value: se[k],
    })
}
