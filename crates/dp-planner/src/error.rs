//! Why the DP planner could not plan: a leaf module, so that the crate
//! root, the solver and the tuning all report through it without using
//! each other.

use astar_planner::ConfigError;
use nav_core::{Cell, PlanError};

/// Why the DP planner could not plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DpError {
    /// The task itself cannot be planned (outside, unreachable, too few slots,
    /// bad slack).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The configuration cannot be used.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The SE slice does not have one value per cell.
    #[error("expected one SE value per cell ({expected}), got {actual}")]
    SeLength { expected: usize, actual: usize },
    /// A free cell within reach of the plan (N - 1 moves of both ends) has
    /// an SE that is NaN or infinite.
    #[error("SE at free cell ({}, {}) is {value}, not a finite number", .cell.i, .cell.j)]
    NonFiniteSe { cell: Cell, value: f64 },
    /// A value read by [`crate::best_cells_by`] (a reward, or the SE of
    /// [`crate::fewest_short_cells`]) at a slot-cell within reach is NaN or
    /// infinite; slots count from 0.
    #[error("reward of slot {slot} at cell ({}, {}) is {value}, not a finite number", .cell.i, .cell.j)]
    NonFiniteReward { slot: usize, cell: Cell, value: f64 },
    /// N is so large that the policy would not fit in memory.
    #[error("the plan would visit {slot_cells} slot-cells, more than the limit of {limit}")]
    TooManySlotCells { slot_cells: usize, limit: usize },
}
