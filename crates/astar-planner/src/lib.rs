//! Shortest-path (A*) global planner: the benchmark of qosnav.
//!
//! [`AStar`] plans from g(start) to g(goal) the shortest 8-connected path
//! through free cells, with step cost Δ along an axis and √2·Δ on a diagonal
//! (a diagonal move needs only its two end cells free). Its trajectory is the
//! path's P cells, one per DP slot Δdp, and its objective is the sum of SE
//! over them, so that it compares directly with the DP planner's.
//!
//! * Lengths are exact: [`PathLength`] keeps the counts of straight and
//!   diagonal moves and compares `a + b·√2` in integers. Every shortest path
//!   therefore has the same length and the same P, whatever the tie-breaking.
//! * Ties are broken deterministically (see [`shortest_path`]).
//! * [`path_objective`] sums SE from the last slot to the first, the order in
//!   which the DP planner accumulates its values, so objectives of the two
//!   planners are compared without rounding differences.
//! * Against other agents' holds, [`space_time_path`] plans in space-time:
//!   the earliest conflict-free arrival, then the shortest such plan
//!   (docs/model.md §3, "In space-time"); [`AStar`] uses it unless the
//!   reservations are clear for the agent ([`Benchmark`]).
//!
//! ```
//! use astar_planner::{AStar, shortest_path};
//! use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
//! use nav_core::{AgentId, Cell, GlobalPlanner, GridGeometry, NoReservations, PlanRequest, DVec2};
//!
//! let geometry = GridGeometry::new(5.0, 5.0, 0.5).unwrap();
//! let map = RasterPlanningMap::new(geometry, vec![false; geometry.len()], 0.0);
//! let path = shortest_path(&map, Cell::new(0, 0), Cell::new(9, 3)).unwrap();
//! assert_eq!((path.length.straight, path.length.diagonal), (6, 3));
//!
//! let radio = RasterRadioMap::new(geometry, vec![1.0; geometry.len()]);
//! let request = PlanRequest {
//!     start: DVec2::new(0.2, 0.2),
//!     goal: DVec2::new(4.7, 1.7),
//!     t0_s: 0.0,
//!     agent: AgentId(0),
//! };
//! let trajectory = AStar::default().plan(&request, &map, &radio, &NoReservations).unwrap();
//! assert_eq!(trajectory.slots(), 10);
//! ```

mod bfs;
mod config;
mod length;
mod search;
mod spacetime;

pub use bfs::{Lattice, Neighbourhood, Padded, UNREACHED, breadth_first};
pub use config::{ConfigError, validate_slot_s};
pub use length::PathLength;
pub use search::{
    MapKey, ShortestPath, check_on_lattice, memoised_cell_count, memoised_shortest_path,
    shortest_path,
};
pub use spacetime::{Horizon, MAX_STATES, SpaceTimePath, space_time_path};

use nav_core::{
    Cell, Conflicts, GlobalPlanner, PlanError, PlanRequest, PlanningMap, RadioMap, Reservations,
    Trajectory, retime,
};

/// Δdp of docs/model.md §3: 1/√2 s, so that a slot at V = 1 m/s covers one diagonal
/// step of 0.5 m cells.
pub const DEFAULT_SLOT_S: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Configuration of [`AStar`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AStarConfig {
    slot_s: f64,
    horizon: Horizon,
}

impl AStarConfig {
    /// A configuration with slot duration `slot_s` (Δdp, seconds) and the
    /// default space-time [`Horizon`].
    ///
    /// # Errors
    /// [`ConfigError::InvalidSlotDuration`] unless `slot_s` is positive and finite.
    pub fn new(slot_s: f64) -> Result<Self, ConfigError> {
        Ok(Self {
            slot_s: validate_slot_s(slot_s)?,
            horizon: Horizon::DEFAULT,
        })
    }

    /// The same with another space-time horizon.
    pub fn with_horizon(self, horizon: Horizon) -> Self {
        Self { horizon, ..self }
    }

    /// Δdp, seconds per slot.
    pub fn slot_s(&self) -> f64 {
        self.slot_s
    }

    /// How far the space-time search looks.
    pub fn horizon(&self) -> Horizon {
        self.horizon
    }
}

impl Default for AStarConfig {
    /// Δdp = 1/√2 s (docs/model.md §3).
    fn default() -> Self {
        Self {
            slot_s: DEFAULT_SLOT_S,
            horizon: Horizon::DEFAULT,
        }
    }
}

/// Switches that change a plan's time and memory, never the plan: for
/// benchmarks of a first plan and for tests that compare. The default is
/// what planners do in use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AStarTuning {
    path_memo: bool,
}

impl AStarTuning {
    /// Search every shortest path anew instead of taking it from the
    /// thread's memo ([`memoised_shortest_path`]): the same paths.
    pub fn without_path_memo(self) -> Self {
        Self { path_memo: false }
    }

    /// Whether shortest paths may come from the thread's memo.
    pub fn path_memo(&self) -> bool {
        self.path_memo
    }
}

impl Default for AStarTuning {
    /// Shortest paths remembered per thread.
    fn default() -> Self {
        Self { path_memo: true }
    }
}

/// The A* global planner (name `"astar"`), the paper's benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AStar {
    config: AStarConfig,
    tuning: AStarTuning,
}

impl AStar {
    /// A planner with the given configuration and the default tuning.
    pub fn new(config: AStarConfig) -> Self {
        Self {
            config,
            tuning: AStarTuning::default(),
        }
    }

    /// The same planner with another tuning (the same plans).
    pub fn with_tuning(self, tuning: AStarTuning) -> Self {
        Self { tuning, ..self }
    }

    /// The planner's configuration.
    pub fn config(&self) -> &AStarConfig {
        &self.config
    }

    /// The planner's tuning.
    pub fn tuning(&self) -> &AStarTuning {
        &self.tuning
    }
}

/// g(start) and g(goal) of a request, with map errors turned into the
/// planner's errors for the start or the goal.
pub fn discretize_request(
    map: &dyn PlanningMap,
    request: &PlanRequest,
) -> Result<(Cell, Cell), PlanError> {
    let start = map
        .discretize(request.start)
        .map_err(|e| PlanError::from_map(e, true))?;
    let goal = map
        .discretize(request.goal)
        .map_err(|e| PlanError::from_map(e, false))?;
    Ok((start, goal))
}

/// What a planner asks of the benchmark for one request: its path or its
/// cell count from `start` to `goal` (the cells g(start) and g(goal)),
/// against `reservations` with slots of `slot_s` seconds from
/// `request.t0_s` and the space-time search's `horizon`, searched with
/// `tuning`. The one place that picks shortest-path A* (nobody else holds
/// anything, [`Reservations::is_clear_for`]) or the [`space_time_path`]
/// (docs/model.md §3, "In space-time").
#[derive(Clone, Copy)]
pub struct Benchmark<'a> {
    pub map: &'a dyn PlanningMap,
    pub request: &'a PlanRequest,
    pub start: Cell,
    pub goal: Cell,
    pub reservations: &'a dyn Reservations,
    pub slot_s: f64,
    pub horizon: Horizon,
    pub tuning: AStarTuning,
}

impl std::fmt::Debug for Benchmark<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The map and the reservations are trait objects without Debug.
        f.debug_struct("Benchmark")
            .field("request", self.request)
            .field("start", &self.start)
            .field("goal", &self.goal)
            .field("slot_s", &self.slot_s)
            .field("horizon", &self.horizon)
            .field("tuning", &self.tuning)
            .finish_non_exhaustive()
    }
}

impl<'a> Benchmark<'a> {
    /// The benchmark's path and the conflicts it keeps clear of: A*'s
    /// shortest path when nobody else holds anything (remembered per
    /// thread, [`memoised_shortest_path`], unless the tuning turns that
    /// off), else the [`space_time_path`] against the reservations. Its
    /// cell count is the P, or P', by which the DP planner counts its
    /// slots.
    ///
    /// # Errors
    /// Those of [`shortest_path`] and [`space_time_path`], and
    /// [`PlanError::UnusableTime`] for a t0 the slot windows cannot be
    /// computed from.
    pub fn path(&self) -> Result<(Vec<Cell>, Option<Conflicts<'a>>), PlanError> {
        let Benchmark {
            map, start, goal, ..
        } = *self;
        if self.reservations.is_clear_for(self.request.agent) {
            let path = if self.tuning.path_memo {
                memoised_shortest_path(map, start, goal)?
            } else {
                shortest_path(map, start, goal)?
            };
            return Ok((path.cells, None));
        }
        let conflicts = Conflicts::new(
            self.reservations,
            self.request.agent,
            self.request.t0_s,
            self.slot_s,
        )?;
        let path = space_time_path(map, start, goal, &conflicts, self.horizon)?;
        Ok((path.cells, Some(conflicts)))
    }

    /// The cell count of [`Benchmark::path`] and its conflicts, for a
    /// planner that needs the count alone: when nobody else holds
    /// anything, [`memoised_cell_count`] (unless the tuning turns the memos
    /// off), the same count without a search per plan.
    ///
    /// # Errors
    /// Those of [`Benchmark::path`].
    pub fn cells(&self) -> Result<(usize, Option<Conflicts<'a>>), PlanError> {
        if self.reservations.is_clear_for(self.request.agent) && self.tuning.path_memo {
            return Ok((memoised_cell_count(self.map, self.start, self.goal)?, None));
        }
        let (path, conflicts) = self.path()?;
        Ok((path.len(), conflicts))
    }
}

/// The objective of a trajectory, Σ SE over its slots, summed from the last
/// slot to the first: `se[0] + (se[1] + (… + se[N-1]))`.
///
/// That is the order in which the DP planner's values-to-go accumulate, so
/// the DP's objective equals this sum of its own cells bit for bit, and the
/// objectives of different trajectories are comparable exactly.
pub fn path_objective(se_along_path: impl DoubleEndedIterator<Item = f64>) -> f64 {
    se_along_path.rev().fold(0.0, |to_go, se| se + to_go)
}

/// Σ SE of `cells` on `radio` in the order of [`path_objective`].
///
/// # Panics
/// If a cell lies off the radio map's lattice: planners pass cells of a
/// planning map, and a radio map of another lattice is a programming error.
pub fn radio_objective(radio: &dyn RadioMap, cells: &[Cell]) -> f64 {
    path_objective(cells.iter().map(|&c| radio.se_cell(c)))
}

/// Speed zones retime a plan after it is found (docs/model.md §3, "Speed
/// zones"), so a plan against other agents' holds, which are met slot by
/// slot at full speed, cannot have them.
///
/// # Errors
/// [`PlanError::SpeedZonesAgainstHolds`] if the map has zones and someone
/// else holds anything.
pub fn check_zones(
    map: &dyn PlanningMap,
    request: &PlanRequest,
    reservations: &dyn Reservations,
) -> Result<(), PlanError> {
    if map.has_speed_zones() && !reservations.is_clear_for(request.agent) {
        return Err(PlanError::SpeedZonesAgainstHolds);
    }
    Ok(())
}

/// Checks that the two maps of a plan share one lattice, the precondition of
/// [`GlobalPlanner::plan`] for the planners of this workspace.
///
/// # Errors
/// [`PlanError::InvalidMaps`] if the lattices differ: the maps then describe
/// different areas, which no plan can reconcile.
pub fn check_same_lattice(map: &dyn PlanningMap, radio: &dyn RadioMap) -> Result<(), PlanError> {
    let (m, r) = (map.geometry(), radio.geometry());
    if m == r {
        Ok(())
    } else {
        Err(PlanError::InvalidMaps(format!(
            "the planning map is {}x{} cells of {} m, the radio map {}x{} of {} m",
            m.nx(),
            m.ny(),
            m.step_m(),
            r.nx(),
            r.ny(),
            r.step_m()
        )))
    }
}

impl GlobalPlanner for AStar {
    fn name(&self) -> &str {
        "astar"
    }

    /// The [`Benchmark::path`] from g(start) to g(goal), one cell per slot:
    /// the shortest path when nobody else holds anything, else the
    /// space-time path that keeps clear of the others' holds, arriving first
    /// and, among those, shortest.
    ///
    /// Maps on different lattices are [`PlanError::InvalidMaps`] (see
    /// [`check_same_lattice`]); the reservations must be of the same lattice
    /// too, which they cannot tell.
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
            tuning: self.tuning,
        };
        let (cells, _) = benchmark.path()?;
        // A*'s path is the shortest whatever the zones; they set its pace
        // (docs/model.md §3, "Speed zones").
        let cells = retime(&cells, map);
        Ok(Trajectory {
            objective: radio_objective(radio, &cells),
            cells,
            t0_s: request.t0_s,
            slot_s: self.config.slot_s,
        })
    }
}
