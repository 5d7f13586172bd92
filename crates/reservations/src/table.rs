use std::ops::ControlFlow;

use nav_core::{
    AgentId, Cell, GridGeometry, HoldRule, ReservationBook, Reservations, ReserveError, Trajectory,
};

use crate::agent::{AgentHolds, Hold};
use crate::cell::CellHolds;
use crate::footprint::Footprint;

/// The reservation table of cells x continuous time (docs/model.md §5,
/// "Reservations"): every agent's plan held under one [`HoldRule`], queried
/// through [`Reservations`]. See the crate docs for the costs.
#[derive(Clone, Debug)]
pub struct ReservationTable {
    geometry: GridGeometry,
    rule: HoldRule,
    footprint: Footprint,
    /// Sorted by id, so that every walk over agents has one order.
    agents: Vec<AgentHolds>,
    /// One per lattice cell, by flat index.
    cells: Vec<CellHolds>,
    /// Scratch of `replace`, all zero between calls: per cell, 1 + the index
    /// of its latest hold in the list being built.
    latest: Vec<u32>,
    /// Scratch of `replace`, all false between calls: the cells whose holds
    /// changed, and their list.
    touched: Vec<bool>,
    touched_list: Vec<usize>,
}

impl ReservationTable {
    pub fn new(geometry: GridGeometry, rule: HoldRule) -> Self {
        let cells = geometry.len();
        Self {
            geometry,
            rule,
            footprint: Footprint::new(&geometry, rule.clearance_m()),
            agents: Vec::new(),
            cells: vec![CellHolds::default(); cells],
            latest: vec![0; cells],
            touched: vec![false; cells],
            touched_list: Vec::new(),
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The cells held together with `c` (`c` itself included), on the
    /// lattice, j outer and i inner.
    pub fn footprint(&self, c: Cell) -> impl Iterator<Item = Cell> + '_ {
        self.footprint.around(&self.geometry, c)
    }

    /// Makes `trajectory` the plan of `agent` from its takeover time on, the
    /// start of its first slot's window, t0 − before: the agent's holds that
    /// start from then on are dropped and those running past it are cut there
    /// (that includes the open-ended hold at the end of its previous plan).
    /// Each run of slots on one cell, and its footprint, is held over the
    /// union of its slots' windows ([`HoldRule::slot_window`]); the last slot
    /// until the agent's next plan.
    pub fn reserve_plan(
        &mut self,
        agent: AgentId,
        trajectory: &Trajectory,
    ) -> Result<(), ReserveError> {
        let (t0_s, slot_s, cells) = (trajectory.t0_s, trajectory.slot_s, &trajectory.cells);
        let slots = cells.len();
        if slots == 0 {
            return Err(ReserveError::EmptyTrajectory);
        }
        let rule = self.rule;
        let window = |n: usize| rule.slot_window(t0_s, slot_s, n, slots);
        let (takeover_s, _) = window(1);
        let (last_start_s, _) = window(slots);
        let finite = [slot_s, takeover_s, last_start_s]
            .iter()
            .all(|t| t.is_finite());
        if !finite || slot_s <= 0.0 {
            return Err(ReserveError::BadTiming { t0_s, slot_s });
        }
        if let Some(slot) = cells.iter().position(|&c| !self.on_lattice(c)) {
            return Err(self.outside(slot + 1, cells[slot]));
        }
        // A run of slots on one cell is held over the union of its windows,
        // which overlap or touch: from the first's start to the last's end.
        let mut first = 1;
        let runs: Vec<_> = cells
            .chunk_by(|a, b| a == b)
            .map(|run| {
                let last = first + run.len() - 1;
                let held = (run[0], window(first).0, window(last).1);
                first = last + 1;
                held
            })
            .collect();
        self.replace(agent, takeover_s, &runs);
        Ok(())
    }

    /// Makes `agent` stay on `cell` from `from_s` on, until its next plan:
    /// the hold of a plan of one slot due at `from_s`, with the same takeover.
    /// For an agent that waits without a plan (one whose planning failed).
    pub fn reserve_stay(
        &mut self,
        agent: AgentId,
        cell: Cell,
        from_s: f64,
    ) -> Result<(), ReserveError> {
        if !from_s.is_finite() {
            return Err(ReserveError::BadStayStart(from_s));
        }
        if !self.on_lattice(cell) {
            return Err(self.outside(1, cell));
        }
        // The slot length does not enter the window of a last slot.
        let (start, end) = self.rule.slot_window(from_s, 0.0, 1, 1);
        self.replace(agent, start, &[(cell, start, end)]);
        Ok(())
    }

    /// Forgets every hold of `agent`.
    pub fn release(&mut self, agent: AgentId) {
        self.replace(agent, f64::NEG_INFINITY, &[]);
    }

    /// Forgets the holds that end at or before `now_s`: no query about
    /// instants from `now_s` on changes, while queries about earlier ones
    /// may lose holds. A NaN `now_s` forgets nothing.
    pub fn prune_before(&mut self, now_s: f64) {
        if now_s.is_nan() {
            return;
        }
        for agent in &mut self.agents {
            agent.prune_before(now_s);
        }
        self.agents.retain(|a| !a.holds().is_empty());
        for cell in &mut self.cells {
            if cell.prune_before(now_s) {
                cell.settle();
            }
        }
    }

    /// The agents holding anything, by increasing id.
    pub fn agents(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.agents.iter().map(|a| a.id)
    }

    /// The holds of `agent`, by increasing start: per cell, the union of the
    /// windows it is held over, as disjoint intervals that do not touch,
    /// except where a takeover cut an older hold at the instant a newer one
    /// starts.
    pub fn holds(&self, agent: AgentId) -> &[Hold] {
        match self.agents.binary_search_by_key(&agent, |a| a.id) {
            Ok(k) => self.agents[k].holds(),
            Err(_) => &[],
        }
    }

    /// The number of holds of all agents.
    pub fn len(&self) -> usize {
        self.agents.iter().map(|a| a.holds().len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// The largest number of holds on one cell, the k of the query costs.
    pub fn max_holds_per_cell(&self) -> usize {
        self.cells.iter().map(CellHolds::len).max().unwrap_or(0)
    }

    fn on_lattice(&self, c: Cell) -> bool {
        c.i < self.geometry.nx() && c.j < self.geometry.ny()
    }

    fn outside(&self, slot: usize, cell: Cell) -> ReserveError {
        ReserveError::CellOutside {
            slot,
            cell,
            nx: self.geometry.nx(),
            ny: self.geometry.ny(),
        }
    }

    fn cell_holds(&self, c: Cell) -> Option<&CellHolds> {
        self.on_lattice(c)
            .then(|| &self.cells[self.geometry.index(c)])
    }

    /// Cuts the holds of `agent` at `takeover_s` and adds `runs` (cell,
    /// start, end), in increasing start not before `takeover_s`, with their
    /// footprints, merging what overlaps or touches on a cell.
    fn replace(&mut self, agent: AgentId, takeover_s: f64, runs: &[(Cell, f64, f64)]) {
        let slot = self.agents.binary_search_by_key(&agent, |a| a.id);
        let old = match slot {
            Ok(k) => self.agents[k].take_holds(),
            Err(_) => Vec::new(),
        };
        for h in &old {
            self.touch(agent, h.cell);
        }
        let mut holds: Vec<Hold> = old
            .into_iter()
            .filter(|h| h.start_s < takeover_s)
            .map(|h| Hold {
                end_s: h.end_s.min(takeover_s),
                ..h
            })
            .collect();
        let kept = holds.len();
        for &(planned, start_s, end_s) in runs {
            for cell in self.footprint.around(&self.geometry, planned) {
                let k = self.geometry.index(cell);
                if let Some(last) = (self.latest[k] as usize).checked_sub(1)
                    && holds[last].end_s >= start_s
                {
                    holds[last].end_s = holds[last].end_s.max(end_s);
                    continue;
                }
                self.latest[k] = holds.len() as u32 + 1;
                holds.push(Hold {
                    cell,
                    start_s,
                    end_s,
                });
            }
        }
        for h in &holds[kept..] {
            self.latest[self.geometry.index(h.cell)] = 0;
        }
        for h in &holds {
            self.touch(agent, h.cell);
            self.cells[self.geometry.index(h.cell)].push(h.start_s, h.end_s, agent);
        }
        for k in self.touched_list.drain(..) {
            self.touched[k] = false;
            self.cells[k].settle();
        }
        match slot {
            Ok(k) if holds.is_empty() => {
                self.agents.remove(k);
            }
            Ok(k) => self.agents[k] = AgentHolds::new(agent, holds),
            Err(_) if holds.is_empty() => {}
            Err(k) => self.agents.insert(k, AgentHolds::new(agent, holds)),
        }
    }

    /// The first time a `replace` meets a cell, it drops the agent's holds
    /// there; the ones it keeps or adds are pushed again.
    fn touch(&mut self, agent: AgentId, c: Cell) {
        let k = self.geometry.index(c);
        if !self.touched[k] {
            self.touched[k] = true;
            self.touched_list.push(k);
            self.cells[k].remove_agent(agent);
        }
    }
}

impl Reservations for ReservationTable {
    fn hold_rule(&self) -> HoldRule {
        self.rule
    }

    fn is_blocked(&self, me: AgentId, cell: Cell, from_s: f64, to_s: f64) -> bool {
        // False for an empty window and for NaN bounds.
        from_s < to_s
            && self
                .cell_holds(cell)
                .is_some_and(|holds| holds.is_blocked(me, from_s, to_s))
    }

    fn for_each_blocked(&self, me: AgentId, from_s: f64, to_s: f64, f: &mut dyn FnMut(Cell)) {
        // Nothing for an empty window or NaN bounds.
        if from_s < to_s {
            for agent in self.agents.iter().filter(|a| a.id != me) {
                agent.for_each_meeting(from_s, to_s, f);
            }
        }
    }

    fn safe_intervals(
        &self,
        me: AgentId,
        cell: Cell,
        from_s: f64,
        visit: &mut dyn FnMut(f64, f64) -> ControlFlow<()>,
    ) {
        if from_s.is_nan() || from_s == f64::INFINITY {
            return;
        }
        match self.cell_holds(cell) {
            Some(holds) => holds.safe_intervals(me, from_s, visit),
            None => {
                let _ = visit(from_s, f64::INFINITY);
            }
        }
    }
}

impl ReservationBook for ReservationTable {
    fn reserve_plan(&mut self, agent: AgentId, plan: &Trajectory) -> Result<(), ReserveError> {
        ReservationTable::reserve_plan(self, agent, plan)
    }

    fn reserve_stay(
        &mut self,
        agent: AgentId,
        cell: Cell,
        from_s: f64,
    ) -> Result<(), ReserveError> {
        ReservationTable::reserve_stay(self, agent, cell, from_s)
    }

    fn prune_before(&mut self, now_s: f64) {
        ReservationTable::prune_before(self, now_s);
    }

    fn as_reservations(&self) -> &dyn Reservations {
        self
    }
}
