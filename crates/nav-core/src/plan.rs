use crate::{AgentId, Cell, GridGeometry, MapError, PlanningMap, RadioMap, Reservations};
use glam::DVec2;

/// One task for a global planner: from where, to where, when, and for whom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanRequest {
    pub start: DVec2,
    pub goal: DVec2,
    /// t0, the time the task is assigned; slot 1 is due then.
    pub t0_s: f64,
    /// Who asks: its own holds in the reservations are invisible to it.
    pub agent: AgentId,
}

/// A time-indexed trajectory: slot n (1-based) is due at t0 + (n-1)·Δdp.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// One cell per slot; `cells[0]` is g(start), the last is g(goal).
    pub cells: Vec<Cell>,
    pub t0_s: f64,
    /// Δdp, seconds per slot.
    pub slot_s: f64,
    /// Σ SE over the cells (bit/s/Hz), the objective of (P2).
    pub objective: f64,
}

impl Trajectory {
    /// N, the number of slots.
    pub fn slots(&self) -> usize {
        self.cells.len()
    }

    /// τ_t0 = N·Δdp, the planned travel time (the normalisation of Fig. 3).
    pub fn travel_time_s(&self) -> f64 {
        self.slots() as f64 * self.slot_s
    }

    /// The 1-based slot of the first cell due at or after `t_s`, clamped to
    /// [1, N]: ceil((t - t0)/Δdp) + 1.
    pub fn slot_due(&self, t_s: f64) -> usize {
        // A nanosecond of slack keeps float noise from skipping a slot that is
        // due exactly at t (t - t0 = k·Δdp up to rounding).
        let x = ((t_s - self.t0_s) / self.slot_s - 1e-9).ceil();
        let n = if x.is_nan() || x < 0.0 { 1.0 } else { x + 1.0 };
        (n as usize).clamp(1, self.slots().max(1))
    }

    /// The cell of the first slot due at or after `t_s`.
    pub fn cell_due(&self, t_s: f64) -> Cell {
        self.cells[self.slot_due(t_s) - 1]
    }

    /// Cell centres, one per slot.
    pub fn points<'a>(&'a self, geometry: &'a GridGeometry) -> impl Iterator<Item = DVec2> + 'a {
        self.cells.iter().map(|&c| geometry.centre(c))
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("start ({}, {}) m is outside the area", .0.x, .0.y)]
    StartOutside(DVec2),
    #[error("goal ({}, {}) m is outside the area", .0.x, .0.y)]
    GoalOutside(DVec2),
    #[error("the map has no free cell at all")]
    NoFreeCell,
    #[error("goal cell ({}, {}) cannot be reached from start cell ({}, {})", .to.i, .to.j, .from.i, .from.j)]
    Unreachable { from: Cell, to: Cell },
    #[error("slot slack must be a finite number >= 1, got {0}")]
    InvalidSlack(f64),
    /// The plan is larger than the planner can hold: N · cells beyond its
    /// limit (a huge slack, or a long task on a huge lattice).
    #[error(
        "the plan needs {needed} slot-cells, more than the planner's limit of {limit}: use a smaller slot slack or a coarser lattice"
    )]
    TooLarge { needed: usize, limit: usize },
    #[error("{slots} slots are too few: reaching the goal takes at least {needed}")]
    TooFewSlots { slots: usize, needed: usize },
    /// The maps handed to the planner break their contract (different
    /// lattices, a non-finite SE at a free cell): a caller's mistake, reported
    /// rather than panicked on.
    #[error("the maps cannot be planned on: {0}")]
    InvalidMaps(String),
    /// Every plan of up to `slots` slots meets another agent's hold
    /// (docs/model.md §3, "In space-time"): the agent may wait and plan
    /// again once the others have moved on.
    #[error(
        "no plan from cell ({}, {}) to cell ({}, {}) within {slots} slots keeps clear of the other agents' holds",
        .from.i, .from.j, .to.i, .to.j
    )]
    NoConflictFreePlan { from: Cell, to: Cell, slots: usize },
    /// A time the slot windows of a plan cannot be computed from
    /// ([`SlotClock::new`](crate::SlotClock::new)).
    #[error(
        "t0 = {t0_s} s with slots of {slot_s} s cannot be planned against reservations: both must be finite, the slot positive, and |t0| below 2^49 slots"
    )]
    UnusableTime { t0_s: f64, slot_s: f64 },
    /// Speed zones change a plan's timing after it is found, which holds
    /// planned at full speed would no longer cover (docs/model.md §3,
    /// "Speed zones").
    #[error("a map with speed zones cannot be planned against other agents' holds")]
    SpeedZonesAgainstHolds,
    /// The planner cannot honour what the call asks of it (another agent's
    /// holds for a planner that cannot avoid them, a QoS objective without
    /// a requirement): a caller's mistake, named by the planner.
    #[error("the {planner} planner {reason}")]
    Unsupported {
        planner: &'static str,
        reason: &'static str,
    },
}

/// The slots a step takes where the speed factor is `f` (docs/model.md §3,
/// "Speed zones"): a slot covers a step at full speed, so at f it takes
/// ceil(1/f) of them, a relative 1e-9 short of a whole number counting as
/// that number (f = 0.5 takes 2).
pub fn zone_slots(f: f64) -> usize {
    if !(f > 0.0 && f < 1.0) {
        return 1;
    }
    let slots = 1.0 / f;
    let whole = slots.round();
    let k = if (slots - whole).abs() <= 1e-9 * whole {
        whole
    } else {
        slots.ceil()
    };
    // A factor so small that the count overflows is clamped; no zone of a
    // scenario gets near it (docs/model.md §8).
    k.min(u32::MAX as f64) as usize
}

/// `cells` in the time model of `map`'s speed zones (docs/model.md §3,
/// "Speed zones"): each run of a cell entered by a move is held for at
/// least [`zone_slots`] of the smaller factor of the two cells the step
/// joins, stays the plan already has there counting towards it. Without
/// zones the cells come back as they are.
pub fn retime(cells: &[Cell], map: &dyn PlanningMap) -> Vec<Cell> {
    if !map.has_speed_zones() {
        return cells.to_vec();
    }
    let mut out = Vec::with_capacity(cells.len());
    let mut n = 0;
    while n < cells.len() {
        let c = cells[n];
        let run = cells[n..].iter().take_while(|&&d| d == c).count();
        let need = match n.checked_sub(1).map(|m| cells[m]) {
            Some(from) => zone_slots(map.cell_speed_factor(from).min(map.cell_speed_factor(c))),
            None => 1,
        };
        out.extend(std::iter::repeat_n(c, run.max(need)));
        n += run;
    }
    out
}

impl PlanError {
    /// Turns a failed g(u) into the planner's error for the start or the goal.
    pub fn from_map(err: MapError, is_start: bool) -> Self {
        match err {
            MapError::Outside(p) if is_start => PlanError::StartOutside(p),
            MapError::Outside(p) => PlanError::GoalOutside(p),
            MapError::NoFreeCell => PlanError::NoFreeCell,
        }
    }
}

/// What a planner may know of another AGV of the fleet when it plans
/// (docs/model.md §3, "Objectives for QoS"): where it stands now and, when
/// the fleet is coordinated, the plan it follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peer<'a> {
    pub agent: AgentId,
    pub position: DVec2,
    /// Its plan, given only when a coordinator makes it follow one; `None`
    /// predicts that it stays where it is.
    pub plan: Option<&'a Trajectory>,
}

/// A global planner (Nav2's planner plugin): a whole task at once, on the
/// relaxed problem (P2).
pub trait GlobalPlanner: Send + Sync {
    /// A short name for outputs, e.g. `"dp"` or `"astar"`.
    fn name(&self) -> &str;

    /// A plan for `request.agent` that keeps clear of the other agents'
    /// holds in `reservations` ([`NoReservations`](crate::NoReservations)
    /// when every agent plans alone). The reservations are part of the
    /// signature so that no planner can ignore coordination by omission.
    fn plan(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
    ) -> Result<Trajectory, PlanError>;

    /// Whether plans depend on the rest of the fleet ([`Peer`]s): a fleet
    /// then hands them to [`GlobalPlanner::plan_among`] and memoises
    /// nothing. `false` for a planner of (P2), whose plan is a function of
    /// the task and the maps alone.
    fn reads_peers(&self) -> bool {
        false
    }

    /// [`GlobalPlanner::plan`] knowing the other AGVs of the fleet (every
    /// one but `request.agent`). A planner that does not read them
    /// ([`GlobalPlanner::reads_peers`] `false`) plans as alone.
    fn plan_among(
        &self,
        request: &PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn RadioMap,
        reservations: &dyn Reservations,
        peers: &[Peer<'_>],
    ) -> Result<Trajectory, PlanError> {
        let _ = peers;
        self.plan(request, map, radio, reservations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(n: usize) -> Trajectory {
        Trajectory {
            cells: (0..n as u32).map(|i| Cell::new(i, 0)).collect(),
            t0_s: 10.0,
            slot_s: std::f64::consts::FRAC_1_SQRT_2,
            objective: 0.0,
        }
    }

    #[test]
    fn slot_due_follows_the_spec() {
        let t = traj(10);
        // At t0, one sampling time ahead: ceil(1/0.7071) + 1 = 3.
        assert_eq!(t.slot_due(10.0 + 1.0), 3);
        assert_eq!(t.slot_due(10.0), 1);
        assert_eq!(t.slot_due(5.0), 1);
        // Exactly on a slot boundary: slot 5 is due at t0 + 4·Δdp.
        assert_eq!(t.slot_due(10.0 + 4.0 * std::f64::consts::FRAC_1_SQRT_2), 5);
        assert_eq!(t.slot_due(1e6), 10);
        assert!((t.travel_time_s() - 10.0 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn zone_slots_count_whole_steps() {
        assert_eq!(zone_slots(1.0), 1);
        assert_eq!(zone_slots(0.5), 2);
        assert_eq!(zone_slots(0.8), 2);
        assert_eq!(zone_slots(0.25), 4);
        assert_eq!(zone_slots(1.0 / 3.0), 3);
        assert_eq!(zone_slots(0.3), 4);
        // Not a factor at all: one slot, as without zones.
        assert_eq!(zone_slots(f64::NAN), 1);
        assert_eq!(zone_slots(0.0), 1);
    }

    #[test]
    fn retiming_holds_entered_cells_as_long_as_their_zone_needs() {
        use crate::raster::RasterPlanningMap;
        let g = GridGeometry::new(5.0, 1.0, 1.0).unwrap();
        let plain = RasterPlanningMap::new(g, vec![false; 5], 0.0);
        // Cell 2 is a 50 % zone, cell 3 a 25 % one.
        let zoned = plain
            .clone()
            .with_speed_factors(vec![1.0, 1.0, 0.5, 0.25, 1.0]);
        let c = |i: u32| Cell::new(i, 0);
        let cells = [c(0), c(1), c(2), c(3), c(3), c(4)];
        assert_eq!(retime(&cells, &plain), cells.to_vec());
        // Into cell 2: 2 slots; into 3: 4 (the plan's own stay counts); out of
        // 3 into 4: the smaller factor of the two, 4 slots.
        let want = [0, 1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4].map(c);
        assert_eq!(retime(&cells, &zoned), want.to_vec());
        // The start is not entered by a move: it keeps its slots.
        assert_eq!(retime(&[c(3), c(3)], &zoned), vec![c(3), c(3)]);
    }
}
