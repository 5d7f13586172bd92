//! Why no trajectory exists. Only failed plans pay for this.

use nav_core::{Cell, PlanError, PlanningMap};

/// The error for a plan the DP found infeasible.
pub(crate) fn explain_infeasible(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
) -> PlanError {
    match crate::solve::fewest_moves(map, start, goal) {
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
