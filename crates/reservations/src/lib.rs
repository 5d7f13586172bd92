//! A space-time reservation table for cooperative global planning, in the
//! spirit of Silver's Cooperative A* (a table of cell x time) and SIPP (safe
//! intervals per cell), behind [`nav_core::Reservations`].
//!
//! Time is continuous: agents replan at any sampling time, so their slot
//! grids are not aligned, and a hold is a half-open interval of seconds on
//! the fleet's clock. The rules (docs/model.md §5, "Reservations"):
//!
//! * slot n of a plan holds its cell over [t_n − before, t_{n+1} + after)
//!   ([`HoldRule::slot_window`](nav_core::HoldRule::slot_window)), the last
//!   slot over [t_N − before, +∞), until the agent's next plan takes over;
//! * with each planned cell, its footprint is held: every cell whose centre
//!   is within the clearance of the planned cell's centre;
//! * a new plan (or stay) of an agent replaces the agent's holds from its
//!   takeover time t0 − before on; [`ReservationTable::prune_before`] forgets
//!   holds that ended, to keep a long trial's table small;
//! * an agent never sees its own holds.
//!
//! An agent that avoids the others' holds with its own planned cells, over
//! its own slots' windows, keeps its planned cells farther than the clearance
//! from theirs at every instant both are held. Swaps are among what that
//! excludes: two agents trading 8-neighbouring cells are, at the slot before,
//! on cells √2·Δ apart at most, so a clearance of at least √2·Δ (any
//! clearance of D_hit = 1 m or more on the paper's 0.5 m lattice) makes the
//! footprints of the two cells hold each other; and with before + after > 0
//! the two agents hold the very same cell during the overlap of their slots,
//! whatever the clearance.
//!
//! # Costs
//!
//! With k the holds on one cell (of all agents), h the holds of one agent, A
//! the agents and f the footprint's cells (29 for 1.5 m on 0.5 m):
//!
//! * `is_blocked`: O(log k), a binary search over the cell's holds by start,
//!   each carrying the latest end of its prefix for its top agent and for
//!   all others.
//! * `for_each_blocked`: O(A log h + r + s), r the holds meeting the window
//!   and s those an agent's walk skips: holds that end before the window
//!   but start after an earlier, longer hold of the same agent that reaches
//!   into it. An agent's holds start and end in nearly the same order, so s
//!   counts only the cells passed while one cell stays held, near a wait.
//! * `safe_intervals`: O(log k + m), m the cell's holds ending after
//!   `from_s` up to where the visit stops.
//! * [`ReservationTable::reserve_plan`]: O(N·f + c·k log k), c the cells of
//!   the agent's old and new holds; each cell's index is sorted anew.
//! * [`ReservationTable::prune_before`]: O(all holds + cells).
//!
//! Memory: about 80 bytes per hold and 30 per lattice cell. The bench's 99
//! plans of 100 slots with a 1.5 m clearance make 38 447 holds (3 MB), at
//! most 13 on one cell.
//!
//! Queries never allocate. Holds are kept per cell (for the first and third
//! query) and per agent (for the second); every order is a function of the
//! holds alone (agents by id, holds by start, end, agent), so answers and the
//! order of `for_each_blocked` do not depend on the order of reservations.
//!
//! ```
//! use std::ops::ControlFlow;
//! use nav_core::{AgentId, Cell, GridGeometry, HoldRule, Reservations, Trajectory};
//! use reservations::ReservationTable;
//!
//! let geometry = GridGeometry::new(10.0, 10.0, 0.5)?;
//! let rule = HoldRule::new(0.0, 0.0, 1.0)?;
//! let mut table = ReservationTable::new(geometry, rule);
//! let plan = Trajectory {
//!     cells: vec![Cell::new(2, 2), Cell::new(3, 2), Cell::new(4, 2)],
//!     t0_s: 0.0,
//!     slot_s: 1.0,
//!     objective: 0.0,
//! };
//! table.reserve_plan(AgentId(1), &plan)?;
//! let me = AgentId(2);
//! // Two cells (1 m) from the first slot's cell, during its slot.
//! assert!(table.is_blocked(me, Cell::new(4, 2), 0.0, 1.0));
//! assert!(!table.is_blocked(me, Cell::new(5, 2), 0.0, 1.0));
//! // (6, 2) is within 1 m of the last cell from slot 3 on, for ever.
//! let mut safe = Vec::new();
//! table.safe_intervals(me, Cell::new(6, 2), 0.0, &mut |a, b| {
//!     safe.push((a, b));
//!     ControlFlow::Continue(())
//! });
//! assert_eq!(safe, [(0.0, 2.0)]);
//! // The agent itself sees nothing.
//! assert!(!table.is_blocked(AgentId(1), Cell::new(3, 2), 0.0, 10.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod agent;
mod cell;
mod footprint;
mod table;

pub use agent::Hold;
pub use nav_core::ReserveError;
pub use table::ReservationTable;
