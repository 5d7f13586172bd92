//! Dynamic-programming global planner maximising the sum of spectral
//! efficiency: the paper's Algorithm 1, exactly.
//!
//! Given N slots, [`optimal_cells`] finds the trajectory `u[1..N]` with
//! `u[1]` = start, `u[N]` = goal, each step a stay or a move to one of the 8
//! neighbours, every cell free, that maximises `Σ_{n=1..N} SE(u[n])` (docs/model.md §3).
//! [`DpPlanner`] (name `"dp"`) takes N = ceil(slack · P) with P the cell count
//! of the A* path, slack 1.3 by default. Against other agents' holds it takes
//! P' from the space-time A* instead, and [`optimal_cells_avoiding`] keeps
//! every slot off the cells they hold then (docs/model.md §3, "In
//! space-time"): still the exact optimum, and a plan whenever that A* has one.
//!
//! # How it is exact and fast
//!
//! * Values-to-go V_n(c) run backward from V_N = SE(goal) at the goal and -inf
//!   elsewhere, by eq. (8): V_n(c) = SE(c) + max over the 3 x 3 block around c
//!   of V_{n+1}. Blocked cells and the lattice border hold -inf, so the moves
//!   of docs/model.md §3 are exactly the 3 x 3 block and the max is separable: a
//!   horizontal max of 3, then a vertical max of 3, both straight loops over
//!   contiguous rows that the compiler vectorises.
//! * Slot n visits, row by row, only the span of cells that can be on a
//!   feasible trajectory then: within n - 1 moves of the start and N - n
//!   moves of the goal, by breadth-first distances through free cells (cut at
//!   N - 1 moves, and confined to the box of cells within N - 1 moves of both
//!   ends). Any cell left out has value -inf at that slot, so the result is
//!   that of a pass over the whole lattice, ties included. On the paper
//!   scenario corner to corner this is about 116k slot-cells instead of the
//!   1.66M of N x M.
//! * No policy is stored: the pass holds values for two slots, and keeps
//!   every K-th slot's over its spans, from which the forward walk
//!   recomputes the few values it reads, bit for bit. Buffers are per thread
//!   and reused by the thread's next plan.
//! * The objective is V_1(start) as the pass accumulated it, which is
//!   `SE(u[1]) + (SE(u[2]) + (… + SE(u[N])))`: exactly
//!   [`astar_planner::path_objective`] of the returned cells. Float addition is
//!   monotone, so no feasible trajectory has a larger sum in that order: the
//!   optimum is exact in floating point, not just up to rounding.
//!
//! # Ties
//!
//! Among moves of equal value the planner prefers to stay, then the moves in
//! the order (di, dj) = (-1, 0), (+1, 0), (0, -1), (-1, -1), (+1, -1), (0, +1),
//! (-1, +1), (+1, +1): lexicographic in (dj, di) with 0 before -1 before +1.
//! Applied slot by slot from the start, this makes the trajectory a function
//! of the inputs alone. With equal SE everywhere it waits at the start while
//! the goal can still be reached in time.
//!
//! ```
//! use dp_planner::optimal_cells;
//! use nav_core::raster::RasterPlanningMap;
//! use nav_core::{Cell, GridGeometry};
//!
//! let geometry = GridGeometry::new(3.0, 1.0, 1.0).unwrap();
//! let map = RasterPlanningMap::new(geometry, vec![false; 3], 0.0);
//! // The far cell has the best SE: go there, wait, come back.
//! let plan = optimal_cells(&map, &[1.0, 2.0, 5.0], Cell::new(0, 0), Cell::new(0, 0), 6).unwrap();
//! let i: Vec<u32> = plan.cells.iter().map(|c| c.i).collect();
//! assert_eq!(i, [0, 1, 2, 2, 1, 0]);
//! assert_eq!(plan.objective, 1.0 + 2.0 + 5.0 + 5.0 + 2.0 + 1.0);
//! ```
//!
//! # Objectives for QoS
//!
//! [`best_cells_by`] is the same DP over the same trajectories with a value
//! per slot and cell that the caller gives ([`SlotValue`]: ordered, and added
//! monotonically), with the same ties and order of summation:
//! [`max_reward_cells`] maximises Σ of a reward (`dp-load`'s core), and
//! [`fewest_short_cells`] the pair (fewest short slots, then the largest
//! Σ SE) ordered lexicographically ([`Shortfall`], `dp-outage`'s core)
//! (docs/model.md §3, "Objectives for QoS").

mod aims;
mod error;
mod hops;
mod reward;
mod solve;
mod tuning;
mod value;

pub use aims::{LOAD_RATE_FLOOR_BPS, QosAim, QosPlanner};
pub use error::DpError;
pub use reward::{RewardPlan, best_cells_by, fewest_short_cells, max_reward_cells};
pub use solve::{DpPlan, MAX_SLOT_CELLS};
pub use tuning::DpTuning;
pub use value::{Shortfall, SlotValue};

use astar_planner::{
    Benchmark, DEFAULT_SLOT_S, Horizon, check_on_lattice, check_same_lattice, check_zones,
    discretize_request, radio_objective, validate_slot_s,
};
use nav_core::{
    Cell, Conflicts, GlobalPlanner, PlanError, PlanRequest, PlanningMap, RadioMap, Reservations,
    Trajectory, retime,
};

/// The paper's slack: N = ceil(1.3 · P).
pub const DEFAULT_SLACK: f64 = 1.3;

/// N = ceil(slack · P) for a path of `path_cells` cells (docs/model.md §3).
///
/// A product within 1e-9 (relative) of an integer counts as that integer: the
/// slack arrives as a decimal such as 1.1, whose binary value makes 1.1 · 50
/// come out as 55.000000000000007, and ceil(1.1 · 50) is 55 (docs/model.md §3).
///
/// # Errors
/// [`PlanError::InvalidSlack`] unless `slack` is finite and at least 1.
pub fn slot_count(path_cells: usize, slack: f64) -> Result<usize, PlanError> {
    let slack = validate_slack(slack)?;
    let x = slack * path_cells as f64;
    let nearest = x.round();
    let n = if (x - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest
    } else {
        x.ceil()
    };
    // slack >= 1, so n >= path_cells; the cast saturates for absurd slacks,
    // which the slot-cell limit then refuses.
    Ok(n as usize)
}

fn validate_slack(slack: f64) -> Result<f64, PlanError> {
    if slack.is_finite() && slack >= 1.0 {
        Ok(slack)
    } else {
        Err(PlanError::InvalidSlack(slack))
    }
}

/// Plans with a [`DpTuning`] of the caller's: here rather than beside the
/// tuning, so that the tuning stays a plain value the solver reads.
impl DpTuning {
    /// [`crate::optimal_cells`] with this tuning: the same plan.
    ///
    /// # Errors
    /// Those of [`crate::optimal_cells`].
    pub fn optimal_cells(
        &self,
        map: &dyn PlanningMap,
        se: &[f64],
        start: Cell,
        goal: Cell,
        slots: usize,
    ) -> Result<DpPlan, DpError> {
        dp(map, se, (start, goal), slots, None, self)
    }

    /// [`crate::optimal_cells_avoiding`] with this tuning: the same plan.
    ///
    /// # Errors
    /// Those of [`crate::optimal_cells_avoiding`].
    pub fn optimal_cells_avoiding(
        &self,
        map: &dyn PlanningMap,
        se: &[f64],
        start: Cell,
        goal: Cell,
        slots: usize,
        conflicts: &Conflicts,
    ) -> Result<DpPlan, DpError> {
        dp(map, se, (start, goal), slots, Some(conflicts), self)
    }
}

/// Configuration of [`DpPlanner`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DpConfig {
    slot_s: f64,
    slack: f64,
    horizon: Horizon,
}

impl DpConfig {
    /// Slot duration Δdp `slot_s` (seconds) and slack (N = ceil(slack · P)).
    ///
    /// # Errors
    /// [`DpError::Config`] for a slot duration that is not positive and
    /// finite, [`DpError::Plan`] with [`PlanError::InvalidSlack`] for a slack
    /// that is not finite and at least 1.
    pub fn new(slot_s: f64, slack: f64) -> Result<Self, DpError> {
        Ok(Self {
            slot_s: validate_slot_s(slot_s)?,
            slack: validate_slack(slack)?,
            horizon: Horizon::DEFAULT,
        })
    }

    /// The same with another horizon for the space-time A* that finds P'.
    pub fn with_horizon(self, horizon: Horizon) -> Self {
        Self { horizon, ..self }
    }

    /// How far the space-time A* for P' looks.
    pub fn horizon(&self) -> Horizon {
        self.horizon
    }

    /// Δdp, seconds per slot.
    pub fn slot_s(&self) -> f64 {
        self.slot_s
    }

    /// The slack of N = ceil(slack · P).
    pub fn slack(&self) -> f64 {
        self.slack
    }
}

impl Default for DpConfig {
    /// The paper's values (docs/model.md §3): Δdp = 1/√2 s, slack 1.3.
    fn default() -> Self {
        Self {
            slot_s: DEFAULT_SLOT_S,
            slack: DEFAULT_SLACK,
            horizon: Horizon::DEFAULT,
        }
    }
}

/// The N-slot trajectory from `start` to `goal` that maximises Σ SE
/// (see the crate documentation for the model, the exactness and the ties).
///
/// `se` holds one value per cell, indexed by [`nav_core::GridGeometry::index`];
/// values of blocked cells, and of cells more than N - 1 moves from the start
/// or the goal, are not read.
///
/// # Errors
/// * [`PlanError::StartOutside`] / [`PlanError::GoalOutside`]: a cell off the lattice;
/// * [`PlanError::Unreachable`]: no path from start to goal through free cells
///   (also when either is blocked);
/// * [`PlanError::TooFewSlots`]: fewer slots than the fewest moves to the goal plus one;
/// * [`DpError::SeLength`], [`DpError::NonFiniteSe`]: unusable SE values;
/// * [`DpError::TooManySlotCells`]: a plan too large to hold its policy.
pub fn optimal_cells(
    map: &dyn PlanningMap,
    se: &[f64],
    start: Cell,
    goal: Cell,
    slots: usize,
) -> Result<DpPlan, DpError> {
    DpTuning::default().optimal_cells(map, se, start, goal, slots)
}

/// [`optimal_cells`] among the trajectories that keep clear of the other
/// agents' holds: slot n may not use a cell another agent holds over slot
/// n's window, the last slot's open-ended (docs/model.md §3, "In
/// space-time"). The objective is the exact maximum over those trajectories,
/// with the same ties.
///
/// # Errors
/// Those of [`optimal_cells`], and [`PlanError::NoConflictFreePlan`] when
/// trajectories exist but each meets a hold.
pub fn optimal_cells_avoiding(
    map: &dyn PlanningMap,
    se: &[f64],
    start: Cell,
    goal: Cell,
    slots: usize,
    conflicts: &Conflicts,
) -> Result<DpPlan, DpError> {
    DpTuning::default().optimal_cells_avoiding(map, se, start, goal, slots, conflicts)
}

/// The DP between `start` and `goal` with `tuning`, against `conflicts`
/// if any: both entry points above, and the planner.
fn dp(
    map: &dyn PlanningMap,
    se: &[f64],
    (start, goal): (Cell, Cell),
    slots: usize,
    conflicts: Option<&Conflicts>,
    tuning: &DpTuning,
) -> Result<DpPlan, DpError> {
    let geometry = map.geometry();
    check_on_lattice(geometry, start, true)?;
    check_on_lattice(geometry, goal, false)?;
    if se.len() != geometry.len() {
        return Err(DpError::SeLength {
            expected: geometry.len(),
            actual: se.len(),
        });
    }
    match solve::solve(map, se, (start, goal), slots, conflicts, tuning)? {
        Some(plan) => Ok(plan),
        None => {
            let conflicted = conflicts.is_some();
            Err(hops::explain_infeasible(map, start, goal, slots, conflicted).into())
        }
    }
}

/// A failed DP as the planner's error: the task's own, a plan too large,
/// or maps that break the planner's contract.
fn plan_error(e: DpError) -> PlanError {
    match e {
        DpError::Plan(e) => e,
        DpError::TooManySlotCells { slot_cells, limit } => PlanError::TooLarge {
            needed: slot_cells,
            limit,
        },
        e => PlanError::InvalidMaps(e.to_string()),
    }
}

/// The DP global planner (name `"dp"`): Algorithm 1 with N from the A* path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DpPlanner {
    config: DpConfig,
    tuning: DpTuning,
}

impl DpPlanner {
    /// A planner with the given configuration and the default tuning.
    pub fn new(config: DpConfig) -> Self {
        Self {
            config,
            tuning: DpTuning::default(),
        }
    }

    /// The same planner with another tuning (the same plans).
    pub fn with_tuning(self, tuning: DpTuning) -> Self {
        Self { tuning, ..self }
    }

    /// The planner's configuration.
    pub fn config(&self) -> &DpConfig {
        &self.config
    }

    /// The planner's tuning.
    pub fn tuning(&self) -> &DpTuning {
        &self.tuning
    }
}

impl GlobalPlanner for DpPlanner {
    fn name(&self) -> &str {
        "dp"
    }

    /// g(start) and g(goal), P from A*, N = ceil(slack · P), then
    /// [`optimal_cells`], when nobody else holds anything
    /// ([`Reservations::is_clear_for`]). Else P' from the space-time A*
    /// ([`Benchmark`]), N = ceil(slack · P'), then
    /// [`optimal_cells_avoiding`], which then always has a plan: the
    /// space-time path waiting at the goal for the spare slots
    /// (docs/model.md §3, "In space-time").
    ///
    /// Maps on different lattices, or a non-finite SE at a free cell, are
    /// [`PlanError::InvalidMaps`].
    fn plan(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
    ) -> Result<Trajectory, PlanError> {
        check_same_lattice(map, radio)?;
        check_zones(map, request, reservations)?;
        let (start, goal) = discretize_request(map, request)?;
        let benchmark = Benchmark {
            map,
            request,
            start,
            goal,
            reservations,
            slot_s: self.config.slot_s,
            horizon: self.config.horizon,
            tuning: self.tuning.astar(),
        };
        let (cells, conflicts) = benchmark.cells()?;
        let slots = slot_count(cells, self.config.slack)?;
        let se = radio.se_cells();
        let planned = dp(
            map,
            se,
            (start, goal),
            slots,
            conflicts.as_ref(),
            &self.tuning,
        );
        let plan = planned.map_err(plan_error)?;
        // The DP chooses among plans at full speed; speed zones then set
        // the pace, and the objective is the retimed plan's
        // (docs/model.md §3, "Speed zones").
        let (cells, objective) = if map.has_speed_zones() {
            let cells = retime(&plan.cells, map);
            let objective = radio_objective(radio, &cells);
            (cells, objective)
        } else {
            (plan.cells, plan.objective)
        };
        Ok(Trajectory {
            cells,
            t0_s: request.t0_s,
            slot_s: self.config.slot_s,
            objective,
        })
    }
}
