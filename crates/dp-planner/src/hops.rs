//! Why no trajectory exists. Only failed plans pay for this.

use nav_core::{Cell, PlanError, PlanningMap};

/// The error for a plan the DP found infeasible, with or without other
/// agents' holds to keep clear of (`conflicted`).
pub(crate) fn explain_infeasible(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    slots: usize,
    conflicted: bool,
) -> PlanError {
    match crate::solve::fewest_moves(map, start, goal) {
        Some(moves) if slots < moves + 1 => PlanError::TooFewSlots {
            slots,
            needed: moves + 1,
        },
        // Alone, with enough slots the DP always succeeds (move, then stay);
        // then only the others' holds are in the way.
        Some(_) if conflicted => PlanError::NoConflictFreePlan {
            from: start,
            to: goal,
            slots,
        },
        _ => PlanError::Unreachable {
            from: start,
            to: goal,
        },
    }
}
