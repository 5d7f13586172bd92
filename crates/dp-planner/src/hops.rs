//! Why no trajectory exists: a breadth-first search for the fewest moves.
//! Only failed plans pay for it.

use nav_core::{Cell, PlanError, PlanningMap};
use std::collections::VecDeque;

/// The fewest 8-connected moves from `start` to `goal` through free cells.
fn fewest_moves(map: &dyn PlanningMap, start: Cell, goal: Cell) -> Option<usize> {
    let geometry = map.geometry();
    if !map.is_free(start) || !map.is_free(goal) {
        return None;
    }
    let mut moves = vec![usize::MAX; geometry.len()];
    let mut queue = VecDeque::from([start]);
    moves[geometry.index(start)] = 0;
    while let Some(c) = queue.pop_front() {
        let here = moves[geometry.index(c)];
        if c == goal {
            return Some(here);
        }
        for n in geometry.neighbours8(c) {
            let k = geometry.index(n);
            if map.is_free(n) && moves[k] == usize::MAX {
                moves[k] = here + 1;
                queue.push_back(n);
            }
        }
    }
    None
}

/// The error for a plan the DP found infeasible.
pub(crate) fn explain_infeasible(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
) -> PlanError {
    match fewest_moves(map, start, goal) {
        Some(moves) if slots < moves + 1 => PlanError::TooFewSlots {
            slots,
            needed: moves + 1,
        },
        // With enough slots the DP always succeeds (move, then stay), so a
        // failure with a path means there is none.
        _ => PlanError::Unreachable {
            from: start,
            to: goal,
        },
    }
}
