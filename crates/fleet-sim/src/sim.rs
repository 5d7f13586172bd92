use crate::admission::Admission;
use crate::draw::{Destinations, distinct_starts};
use crate::priority::Coordinator;
use crate::separation::Monitor;
use crate::{
    FleetConfig, PlanRecord, PriorityConfig, QosRow, Roadmap, SimError, TaskRecord, TaskStatus,
    TraceRow, TrialOutcome,
};
use nav_core::seed::{Stream, stream_seed};
use nav_core::{
    AgentId, AgvState, Cell, Control, DVec2, GlobalPlanner, Learner, LocalPlanner, MapError,
    NoReservations, Peer, PlanError, PlanRequest, PlanningMap, Pose, RadioMap, ReservationBook,
    Reservations, Trajectory,
};
use std::collections::BTreeMap;
use std::collections::btree_map::Entry;
use std::ops::ControlFlow;

/// The global planner of a trial, with the optional memo of its plans.
struct Plans<'a> {
    global: &'a dyn GlobalPlanner,
    map: &'a dyn PlanningMap,
    radio: &'a dyn RadioMap,
    /// Plans by (g(start), g(goal)); `None` when memoization is off.
    memo: Option<BTreeMap<(Cell, Cell), Result<Trajectory, PlanError>>>,
    /// g of every transport point, the goal half of the memo key.
    goal_cells: Vec<Result<Cell, MapError>>,
    /// The fleet's reservations, when it is coordinated: every plan is made
    /// against them and entered at once (docs/model.md §5, "Coordinated
    /// fleets"). Plans then depend on the table, so nothing is memoised.
    book: Option<&'a mut dyn ReservationBook>,
    /// What the planners know when the fleet learns the map as it drives
    /// (docs/model.md §1, "The online fleet"); `None`: `radio`.
    learner: Option<&'a mut dyn Learner>,
}

/// The map the planners plan on: the learner's as it stands, or `radio`.
fn known<'s>(learner: &'s Option<&mut dyn Learner>, radio: &'s dyn RadioMap) -> &'s dyn RadioMap {
    match learner {
        Some(l) => l.known(),
        None => radio,
    }
}

impl<'a> Plans<'a> {
    fn new(
        cfg: &FleetConfig,
        global: &'a dyn GlobalPlanner,
        map: &'a dyn PlanningMap,
        radio: &'a dyn RadioMap,
        book: Option<&'a mut dyn ReservationBook>,
        learner: Option<&'a mut dyn Learner>,
    ) -> Self {
        // A planner that reads the other AGVs plans differently for the
        // same cells as they move: nothing of it can be memoised.
        let memoize = cfg.memoize_plans && book.is_none() && !global.reads_peers();
        Self {
            global,
            map,
            radio,
            book,
            learner,
            memo: memoize.then(BTreeMap::new),
            goal_cells: if memoize {
                cfg.transport_points
                    .iter()
                    .map(|&p| map.discretize(p))
                    .collect()
            } else {
                Vec::new()
            },
        }
    }

    /// A plan for `agv` among `peers` (empty unless the planner reads
    /// them), entered into the reservations when there are any; an AGV left
    /// without a plan holds the cell it stands on instead.
    fn plan(
        &mut self,
        agv: usize,
        (start, destination, goal): (DVec2, usize, DVec2),
        t0_s: f64,
        peers: &[Peer<'_>],
    ) -> Result<Result<Trajectory, PlanError>, SimError> {
        // `validate` has checked that the count fits in u32.
        let agent = AgentId(agv as u32);
        let request = PlanRequest {
            start,
            goal,
            t0_s,
            agent,
        };
        let radio = known(&self.learner, self.radio);
        if let Some(book) = self.book.as_deref_mut() {
            let plan =
                self.global
                    .plan_among(&request, self.map, radio, book.as_reservations(), peers);
            match &plan {
                Ok(trajectory) if !trajectory.cells.is_empty() => {
                    book.reserve_plan(agent, trajectory)?;
                }
                _ => {
                    if let Ok(cell) = self.map.discretize(start) {
                        book.reserve_stay(agent, cell, t0_s)?;
                    }
                }
            }
            return Ok(plan);
        }
        if self.global.reads_peers() {
            let none = &NoReservations;
            return Ok(self
                .global
                .plan_among(&request, self.map, radio, none, peers));
        }
        Ok(self.plan_alone(start, destination, request))
    }

    /// A coordinated plan for `agv`, entered into the reservations only if
    /// one is found; `None` leaves the book as it was.
    fn try_plan(
        &mut self,
        agv: usize,
        start: DVec2,
        goal: DVec2,
        t0_s: f64,
    ) -> Result<Option<Trajectory>, SimError> {
        let agent = AgentId(agv as u32);
        let request = PlanRequest {
            start,
            goal,
            t0_s,
            agent,
        };
        let Some(book) = self.book.as_deref_mut() else {
            return Ok(None);
        };
        let radio = known(&self.learner, self.radio);
        match self
            .global
            .plan(&request, self.map, radio, book.as_reservations())
        {
            Ok(trajectory) if !trajectory.cells.is_empty() => {
                book.reserve_plan(agent, &trajectory)?;
                Ok(Some(trajectory))
            }
            _ => Ok(None),
        }
    }

    fn plan_alone(
        &mut self,
        start: DVec2,
        destination: usize,
        request: PlanRequest,
    ) -> Result<Trajectory, PlanError> {
        let (t0_s, none) = (request.t0_s, &NoReservations);
        let radio = known(&self.learner, self.radio);
        let Some(memo) = &mut self.memo else {
            return self.global.plan(&request, self.map, radio, none);
        };
        let from = self
            .map
            .discretize(start)
            .map_err(|e| PlanError::from_map(e, true))?;
        let to = self.goal_cells[destination]
            .clone()
            .map_err(|e| PlanError::from_map(e, false))?;
        match memo.entry((from, to)) {
            Entry::Occupied(hit) => {
                let mut plan = hit.get().clone();
                if let Ok(trajectory) = &mut plan {
                    trajectory.t0_s = t0_s;
                }
                plan
            }
            Entry::Vacant(slot) => slot
                .insert(self.global.plan(&request, self.map, radio, none))
                .clone(),
        }
    }

    /// Every AGV measures at `t_s` (docs/model.md §1, "The online fleet");
    /// when the planners' map changes, the plans remembered on the old one
    /// go.
    fn observe(&mut self, t_s: f64, states: &[AgvState]) -> Result<(), SimError> {
        let Some(learner) = self.learner.as_deref_mut() else {
            return Ok(());
        };
        let positions: Vec<DVec2> = states.iter().map(|s| s.pose.position).collect();
        if learner.observe(t_s, &positions)?
            && let Some(memo) = &mut self.memo
        {
            memo.clear();
        }
        Ok(())
    }
}

/// Whether an agent other than `me` holds `cell` for ever from some instant
/// after `from_s` on: its last safe interval is finite, or it has none.
fn held_for_ever(book: &dyn Reservations, me: AgentId, cell: Cell, from_s: f64) -> bool {
    let mut open = false;
    book.safe_intervals(me, cell, from_s, &mut |_, end| {
        open = end == f64::INFINITY;
        if open {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    !open
}

/// The task an AGV is on.
#[derive(Debug)]
struct Task {
    index: u32,
    destination: usize,
    start: DVec2,
    t0_s: f64,
    /// `None` when planning failed: the AGV stands still until the next
    /// sampling time.
    plan: Option<Trajectory>,
    /// What the task's first plan promised; replans keep it.
    promise: Option<Promise>,
    /// Since when a coordinated AGV has found no conflict-free plan: it holds
    /// its cell and plans the same task again at every sampling time.
    waiting_since_s: Option<f64>,
    /// Since when an AGV under priority coordination has been held back by
    /// admission (docs/model.md §5, "Admission"): `index` is then the task
    /// it will start, `destination` the point it was last bound for (its
    /// goal on the roadmap still), and it has no plan.
    held_since_s: Option<f64>,
}

/// A task's first plan: abandonment (5·τ_t0 after its t0) and the normalised
/// time of Fig. 3 count from it, through any replanning (docs/model.md §5,
/// "Coordinated fleets").
#[derive(Clone, Copy, Debug)]
struct Promise {
    t0_s: f64,
    travel_s: f64,
    slots: usize,
}

impl Promise {
    fn of(trajectory: &Trajectory) -> Self {
        Promise {
            t0_s: trajectory.t0_s,
            travel_s: trajectory.travel_time_s(),
            slots: trajectory.slots(),
        }
    }
}

impl Task {
    /// Stands in for a task while it is being replanned.
    fn placeholder() -> Self {
        Task {
            index: 0,
            destination: 0,
            start: DVec2::ZERO,
            t0_s: 0.0,
            plan: None,
            promise: None,
            waiting_since_s: None,
            held_since_s: None,
        }
    }

    /// An AGV held back from starting task `index` since `t_s`, last bound
    /// for `destination`.
    fn held(index: u32, destination: usize, t_s: f64) -> Self {
        Task {
            index,
            destination,
            held_since_s: Some(t_s),
            ..Task::placeholder()
        }
    }
}

/// Everything of the fleet that changes during a trial.
struct Fleet<'a> {
    cfg: &'a FleetConfig,
    plans: Plans<'a>,
    /// The shared snapshot: pose and current velocity of every AGV.
    states: Vec<AgvState>,
    tasks: Vec<Task>,
    destinations: Vec<Destinations>,
    /// Closed tasks per AGV, in index order.
    records: Vec<Vec<TaskRecord>>,
    /// Plans made again because a coordinated AGV had left its plan.
    replans: u64,
    /// Every plan taken up, only with `record_trace`.
    plan_log: Vec<PlanRecord>,
    /// The coordinator of a fleet under priority coordination.
    priority: Option<Coordinator<'a>>,
    /// Which AGVs are on tasks (docs/model.md §5, "Admission"); always
    /// open without priority coordination.
    admission: Admission,
    /// AGV-seconds spent held back, of AGVs released so far.
    held_s: f64,
}

impl Fleet<'_> {
    /// Starts task `index` of `agv` at `t_s`: (4c)-(4e) and a fresh plan.
    fn assign(
        &mut self,
        agv: usize,
        index: u32,
        previous: usize,
        t_s: f64,
    ) -> Result<Task, SimError> {
        let destination = if let Some(coordinator) = &self.priority {
            self.destinations[agv].next_free(previous, |d| !coordinator.taken(agv, d))
        } else if self.plans.book.is_some() {
            self.free_destination(agv, previous, t_s)
        } else {
            self.destinations[agv].next(previous)
        };
        let goal = self.cfg.transport_points[destination];
        let start = self.states[agv].pose.position;
        // The paper's AGV faces its goal at rest when a task begins (4c)-(4e);
        // one on the roadmap may be moving through the point, and keeps its
        // state (docs/model.md §5, "Driving the roadmap").
        if self.priority.is_none() {
            let to_goal = goal - start;
            self.states[agv] = AgvState {
                pose: Pose {
                    position: start,
                    theta: to_goal.y.atan2(to_goal.x),
                },
                control: Control::default(),
            };
        }
        let task = Task {
            index,
            destination,
            start,
            t0_s: t_s,
            plan: None,
            promise: None,
            waiting_since_s: None,
            held_since_s: None,
        };
        let task = self.plan_task(agv, task, t_s)?;
        if let Some(coordinator) = &mut self.priority {
            coordinator.set_goal(agv, destination, task.plan.as_ref())?;
        }
        Ok(task)
    }

    /// A coordinated AGV's destination: uniform among the points other than
    /// its previous one that are not taken (docs/model.md §5, "Coordinated
    /// fleets"), as drawn without coordination when every point is taken. A
    /// point is taken when another AGV is bound for it (its plan will hold
    /// it once there), or when its cell is held for ever already: by another
    /// plan's final hold, or by an AGV standing there without a plan (at
    /// t = 0 every AGV not planned yet). No plan to a taken point can be
    /// conflict-free, and two AGVs each bound for where the other stands
    /// would wait for each other until both abandon.
    fn free_destination(&mut self, agv: usize, previous: usize, t_s: f64) -> usize {
        let (me, map, tasks) = (AgentId(agv as u32), self.plans.map, &self.tasks);
        let book = self.plans.book.as_deref().map(|b| b.as_reservations());
        let points = &self.cfg.transport_points;
        self.destinations[agv].next_free(previous, |d| {
            let bound = tasks
                .iter()
                .enumerate()
                .any(|(other, t)| other != agv && t.destination == d);
            let held = || {
                book.zip(map.discretize(points[d]).ok())
                    .is_some_and(|(book, cell)| held_for_ever(book, me, cell, t_s))
            };
            !bound && !held()
        })
    }

    /// Plans `task` (a new one, one waiting for a conflict-free plan, or one
    /// replanned from where the AGV is) at `t_s`. A coordinated AGV that finds
    /// no conflict-free plan waits instead of failing.
    fn plan_task(&mut self, agv: usize, mut task: Task, t_s: f64) -> Result<Task, SimError> {
        let (start, destination) = (self.states[agv].pose.position, task.destination);
        let goal = self.cfg.transport_points[destination];
        // The other AGVs as a planner that reads them sees them
        // (docs/model.md §3, "Objectives for QoS"): where they stand, and
        // under priority coordination the plans they follow.
        let peers: Vec<Peer<'_>> = if self.plans.global.reads_peers() {
            let coordinated = self.priority.is_some();
            (self.states.iter().enumerate())
                .filter(|&(other, _)| other != agv)
                .map(|(other, state)| Peer {
                    agent: AgentId(other as u32),
                    position: state.pose.position,
                    plan: coordinated
                        .then(|| self.tasks.get(other).and_then(|t| t.plan.as_ref()))
                        .flatten(),
                })
                .collect()
        } else {
            Vec::new()
        };
        let planned = self
            .plans
            .plan(agv, (start, destination, goal), t_s, &peers)?;
        let plan = match planned {
            // `cell_due` needs a cell; an empty plan is the planner's failure.
            Ok(trajectory) if trajectory.cells.is_empty() => Err(PlanError::TooFewSlots {
                slots: 0,
                needed: 1,
            }),
            other => other,
        };
        task.plan = match plan {
            Ok(trajectory) => {
                self.log_plan(agv, task.index, t_s, &trajectory);
                task.waiting_since_s = None;
                task.promise.get_or_insert(Promise::of(&trajectory));
                Some(trajectory)
            }
            Err(PlanError::NoConflictFreePlan { .. }) if self.plans.book.is_some() => {
                task.waiting_since_s.get_or_insert(t_s);
                None
            }
            Err(error) => {
                task.waiting_since_s = None;
                let promise = task.promise.take();
                self.records[agv].push(TaskRecord {
                    agv,
                    index: task.index,
                    start: task.start,
                    destination,
                    t0_s: task.t0_s,
                    slots: promise.map_or(0, |p| p.slots),
                    planned_travel_s: promise.map_or(0.0, |p| p.travel_s),
                    end_s: t_s,
                    status: TaskStatus::PlanFailed(error),
                });
                None
            }
        };
        Ok(task)
    }

    /// Plans the task of `agv` again at `t_s`; returns whether it now waits.
    fn replan(&mut self, agv: usize, t_s: f64) -> Result<bool, SimError> {
        let task = std::mem::replace(&mut self.tasks[agv], Task::placeholder());
        self.tasks[agv] = self.plan_task(agv, task, t_s)?;
        Ok(self.tasks[agv].waiting_since_s.is_some())
    }

    /// Plans the task of a coordinated AGV that has left its plan again from
    /// where it is; if no conflict-free plan is found, the AGV keeps its plan
    /// (and its holds) and tries again at the next sampling time.
    fn replan_deviated(&mut self, agv: usize, t_s: f64) -> Result<bool, SimError> {
        let task = &self.tasks[agv];
        let (start, goal) = (
            self.states[agv].pose.position,
            self.cfg.transport_points[task.destination],
        );
        if let Some(trajectory) = self.plans.try_plan(agv, start, goal, t_s)? {
            self.replans += 1;
            self.log_plan(agv, self.tasks[agv].index, t_s, &trajectory);
            self.tasks[agv].plan = Some(trajectory);
        }
        Ok(false)
    }

    /// Step (1) of the time line for one AGV: closes a finished, overdue or
    /// unplanned task and starts the next at once; a task waiting for a
    /// conflict-free plan plans again, or is abandoned after waiting too long;
    /// a coordinated AGV that has left its plan plans again from where it is.
    /// Returns whether the AGV spent this sampling time waiting.
    fn close_or_keep(&mut self, agv: usize, t_s: f64) -> Result<bool, SimError> {
        let task = &self.tasks[agv];
        if task.held_since_s.is_some() {
            return Ok(false);
        }
        if let Some(since_s) = task.waiting_since_s {
            if t_s - since_s <= self.cfg.plan_wait_limit_s {
                return self.replan(agv, t_s);
            }
            self.close(agv, t_s, TaskStatus::Abandoned);
        } else {
            let status = match (&task.plan, task.promise) {
                (Some(trajectory), Some(promise)) => {
                    let position = self.states[agv].pose.position;
                    let goal = self.cfg.transport_points[task.destination];
                    if position.distance(goal) <= self.cfg.arrival_radius_m {
                        Some(TaskStatus::Finished)
                    } else if t_s - promise.t0_s > self.cfg.abandon_factor * promise.travel_s {
                        Some(TaskStatus::Abandoned)
                    } else if self.plans.book.is_some()
                        && position
                            .distance(self.plans.map.geometry().centre(trajectory.cell_due(t_s)))
                            > self.cfg.replan_deviation_m
                    {
                        return self.replan_deviated(agv, t_s);
                    } else {
                        return Ok(false);
                    }
                }
                _ => None,
            };
            if let Some(status) = status {
                self.close(agv, t_s, status);
            }
        }
        let (next, previous) = (self.tasks[agv].index + 1, self.tasks[agv].destination);
        // Someone waits before it, or too many are on tasks: it waits too.
        if self
            .admission
            .must_hold(self.tasks.len() - self.admission.held())
        {
            self.hold(agv, Task::held(next, previous, t_s))?;
            return Ok(false);
        }
        self.tasks[agv] = self.assign(agv, next, previous, t_s)?;
        Ok(self.tasks[agv].waiting_since_s.is_some())
    }

    /// Holds `agv` back with `task` and sends it to park.
    fn hold(&mut self, agv: usize, task: Task) -> Result<(), SimError> {
        if agv < self.tasks.len() {
            self.tasks[agv] = task;
        } else {
            self.tasks.push(task);
        }
        self.admission.hold(agv);
        if let Some(coordinator) = &mut self.priority {
            coordinator.park(agv)?;
        }
        Ok(())
    }

    /// Admission's step at `t_s` (after every AGV's step (1)): starts the
    /// next task of the AGVs it releases; returns how many of them wait
    /// for a plan.
    fn release(&mut self, t_s: f64, dt_s: f64) -> Result<u64, SimError> {
        let coordinator = self.priority.as_ref();
        let moving =
            (self.tasks.iter().zip(&self.states).enumerate()).map(|(agv, (task, state))| {
                // An AGV dwelling where its plan does stands by choice, not
                // stuck (docs/model.md §5, "Dwells").
                let still = crate::admission::stands_still(state.control.v, state.control.omega)
                    && !coordinator.is_some_and(|c| c.dwelling(agv, t_s));
                (task.held_since_s.is_none(), still)
            });
        let released = self.admission.step(t_s, dt_s, moving);
        let mut waits = 0;
        for agv in released {
            let task = &self.tasks[agv];
            self.held_s += task.held_since_s.map_or(0.0, |since| t_s - since);
            let (next, previous) = (task.index, task.destination);
            self.tasks[agv] = self.assign(agv, next, previous, t_s)?;
            waits += u64::from(self.tasks[agv].waiting_since_s.is_some());
        }
        Ok(waits)
    }

    /// Keeps a copy of a plan `agv` takes up at `t_s` when the trace is
    /// asked for; otherwise nothing, so a run without a trace is unchanged.
    fn log_plan(&mut self, agv: usize, task: u32, t_s: f64, trajectory: &Trajectory) {
        if self.cfg.record_trace {
            self.plan_log.push(PlanRecord {
                agv,
                task,
                t_s,
                cells: trajectory.cells.clone(),
            });
        }
    }

    /// Records the task of `agv` as ended at `end_s`, unless planning failed
    /// (then it is recorded already).
    fn close(&mut self, agv: usize, end_s: f64, status: TaskStatus) {
        let task = &self.tasks[agv];
        if task.plan.is_none() && task.waiting_since_s.is_none() {
            return;
        }
        // A task that never had a plan has no slots and no planned time.
        self.records[agv].push(TaskRecord {
            agv,
            index: task.index,
            start: task.start,
            destination: task.destination,
            t0_s: task.t0_s,
            slots: task.promise.map_or(0, |p| p.slots),
            planned_travel_s: task.promise.map_or(0.0, |p| p.travel_s),
            end_s,
            status,
        });
    }
}

/// Runs trial `trial` of a run seeded `run_seed`: the time line of the crate
/// documentation, with `global` planning every task and `local` steering
/// every AGV.
///
/// `radio` should be the trial's own radio map (its shadowing drawn from the
/// same (run_seed, trial)); the start points and destinations are drawn here.
pub fn run_trial(
    cfg: &FleetConfig,
    map: &dyn PlanningMap,
    radio: &dyn RadioMap,
    global: &dyn GlobalPlanner,
    local: &dyn LocalPlanner,
    run_seed: u64,
    trial: u64,
) -> Result<TrialOutcome, SimError> {
    run_trial_with(
        cfg,
        map,
        radio,
        global,
        local,
        Mode::Alone,
        None,
        run_seed,
        trial,
    )
}

/// [`run_trial`] for a fleet under priority coordination (docs/model.md §5,
/// "Priority coordination"): Causal-PIBT on `roadmap` (built for `cfg`'s
/// transport points on `map`) decides which vertex each AGV may move to,
/// each task's plan is its preferred route there, and every AGV drives the
/// edges it is granted exactly (docs/model.md §5, "Driving the roadmap"; the
/// local planner is not asked). Needs more transport points than AGVs, so
/// that every AGV has a goal of its own.
#[allow(clippy::too_many_arguments)]
pub fn run_priority_trial(
    cfg: &FleetConfig,
    map: &dyn PlanningMap,
    radio: &dyn RadioMap,
    global: &dyn GlobalPlanner,
    local: &dyn LocalPlanner,
    roadmap: &Roadmap,
    priority: PriorityConfig,
    run_seed: u64,
    trial: u64,
) -> Result<TrialOutcome, SimError> {
    run_trial_with(
        cfg,
        map,
        radio,
        global,
        local,
        Mode::Priority(roadmap, priority),
        None,
        run_seed,
        trial,
    )
}

/// [`run_trial`] for a coordinated fleet (docs/model.md §5, "Coordinated
/// fleets"): every AGV holds its start cell from t = 0, every plan is made
/// against `book` in the order the plans are made (task assignment, ties by
/// AGV index) and entered into it at once, and an AGV that finds no
/// conflict-free plan holds its cell, brakes and plans the same task again at
/// the next sampling time. `book` should be empty and on the maps' lattice.
#[allow(clippy::too_many_arguments)]
pub fn run_coordinated_trial(
    cfg: &FleetConfig,
    map: &dyn PlanningMap,
    radio: &dyn RadioMap,
    global: &dyn GlobalPlanner,
    local: &dyn LocalPlanner,
    book: &mut dyn ReservationBook,
    run_seed: u64,
    trial: u64,
) -> Result<TrialOutcome, SimError> {
    run_trial_with(
        cfg,
        map,
        radio,
        global,
        local,
        Mode::Book(book),
        None,
        run_seed,
        trial,
    )
}

/// How the AGVs of a trial take each other into account.
pub enum Mode<'a> {
    /// The paper's: each plans alone.
    Alone,
    /// Space-time reservations in the book.
    Book(&'a mut dyn ReservationBook),
    /// Causal-PIBT on the roadmap.
    Priority(&'a Roadmap, PriorityConfig),
}

impl std::fmt::Debug for Mode<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Mode::Alone => f.write_str("Alone"),
            Mode::Book(_) => f.write_str("Book"),
            Mode::Priority(_, config) => f.debug_tuple("Priority").field(config).finish(),
        }
    }
}

/// The general form of [`run_trial`], [`run_coordinated_trial`] and
/// [`run_priority_trial`] (after `mode`), with an optional `learner` for a
/// fleet that learns its radio map as it drives (docs/model.md §1, "The
/// online fleet"): at every sampling time, before anyone plans, it is told
/// where every AGV is, and every plan is made on [`Learner::known`] as it
/// stands then; the simulation scores `radio`.
///
/// One lifetime for all: the book's trait object is invariant in its
/// lifetime, and the shared references shrink to it.
#[allow(clippy::too_many_arguments)]
pub fn run_trial_with<'a>(
    cfg: &'a FleetConfig,
    map: &'a dyn PlanningMap,
    radio: &'a dyn RadioMap,
    global: &'a dyn GlobalPlanner,
    local: &'a dyn LocalPlanner,
    mode: Mode<'a>,
    learner: Option<&'a mut dyn Learner>,
    run_seed: u64,
    trial: u64,
) -> Result<TrialOutcome, SimError> {
    let (mut book, priority) = match mode {
        Mode::Alone => (None, None),
        Mode::Book(book) => (Some(book), None),
        Mode::Priority(roadmap, priority) => (None, Some((roadmap, priority))),
    };
    let dt = local.sampling_time_s();
    if map.geometry() != radio.geometry() {
        return Err(SimError::GeometryMismatch);
    }
    let last = cfg.check(map.geometry(), dt)?;
    let n = cfg.agv_count;
    let points = cfg.transport_points.len();
    let starts = distinct_starts(stream_seed(run_seed, trial, Stream::Starts), n, points);
    // The before-margin of the holds: no planner asks about an instant
    // earlier than that before now, so older holds can go.
    let keep_s = book
        .as_deref()
        .map_or(0.0, |b| b.as_reservations().hold_rule().before_s());
    if let Some(book) = book.as_deref_mut() {
        // Every AGV stands on its start point before anyone plans.
        for (agv, &s) in starts.iter().enumerate() {
            if let Ok(cell) = map.discretize(cfg.transport_points[s]) {
                book.reserve_stay(AgentId(agv as u32), cell, 0.0)?;
            }
        }
    }
    let coordinated = book.is_some();
    let admission = priority.map_or_else(Admission::open, |(_, p)| {
        Admission::new(p.max_active.unwrap_or(usize::MAX), p.stuck_share)
    });
    let max_active = priority
        .and_then(|(_, p)| p.max_active)
        .unwrap_or(usize::MAX);
    let priority = match priority {
        Some((roadmap, priority)) => {
            if points <= n {
                return Err(SimError::NoSparePoint { agvs: n, points });
            }
            Some(Coordinator::new(
                roadmap,
                priority,
                &starts,
                cfg.hit_distance_m,
                dt,
            )?)
        }
        None => None,
    };
    let mut fleet = Fleet {
        cfg,
        plans: Plans::new(cfg, global, map, radio, book, learner),
        states: starts
            .iter()
            .map(|&s| AgvState {
                pose: Pose {
                    position: cfg.transport_points[s],
                    theta: 0.0,
                },
                control: Control::default(),
            })
            .collect(),
        tasks: Vec::with_capacity(n),
        destinations: (0..n)
            .map(|agv| {
                // `validate` has checked that the count fits in u32.
                let stream = Stream::Destinations(agv as u32);
                Destinations::new(stream_seed(run_seed, trial, stream), points)
            })
            .collect(),
        records: vec![Vec::new(); n],
        replans: 0,
        plan_log: Vec::new(),
        priority,
        admission,
        held_s: 0.0,
    };
    // The AGVs measure where they stand before the first plans.
    fleet.plans.observe(0.0, &fleet.states)?;
    for (agv, &start) in starts.iter().enumerate() {
        if agv < max_active {
            let task = fleet.assign(agv, 0, start, 0.0)?;
            fleet.tasks.push(task);
        } else {
            fleet.hold(agv, Task::held(0, start, 0.0))?;
        }
    }
    let mut plan_waits = fleet
        .tasks
        .iter()
        .filter(|t| t.waiting_since_s.is_some())
        .count() as u64;

    let geometry = *map.geometry();
    let mut monitor = Monitor::new(map, cfg.hit_distance_m, cfg.substeps, n);
    let mut se: Vec<Vec<f64>> = (0..n).map(|_| Vec::with_capacity(last + 1)).collect();
    let mut trace = Vec::with_capacity(if cfg.record_trace { n * (last + 1) } else { 0 });
    let mut controls = vec![Control::default(); n];
    let mut distance_m = vec![0.0; n];
    // QoS (docs/model.md §5, "QoS"): each AGV's station, rate and outage at
    // every sampling time, from the same SE as the trace's.
    let mut link_qos = match &cfg.qos {
        Some(req) if req.agvs() != n => {
            return Err(SimError::QosClasses {
                classes: req.agvs(),
                agvs: n,
            });
        }
        Some(req) => Some(qos::TrialQos::new(req, dt)),
        None => None,
    };
    let (mut se_now, mut serving) = (vec![0.0; n], vec![0u32; n]);
    let mut trace_qos = Vec::with_capacity(match (&link_qos, cfg.record_trace) {
        (Some(_), true) => n * (last + 1),
        _ => 0,
    });
    let (mut obstacle_violations, mut agv_violations) = (0u64, 0u64);

    for k in 0..=last {
        // From k, not by accumulation, so that t_k carries no drift.
        let t_s = k as f64 * dt;
        if k > 0 {
            fleet.plans.observe(t_s, &fleet.states)?;
            for agv in 0..n {
                plan_waits += u64::from(fleet.close_or_keep(agv, t_s)?);
            }
            plan_waits += fleet.release(t_s, dt)?;
            // Pruning every so often keeps the table small at little cost.
            if k % 16 == 0
                && let Some(book) = fleet.plans.book.as_deref_mut()
            {
                book.prune_before(t_s - keep_s);
            }
        }
        let states = &fleet.states;
        for (series, state) in se.iter_mut().zip(states) {
            series.push(radio.se_at(state.pose.position));
        }
        let link = match &mut link_qos {
            Some(trial) => {
                for (agv, state) in states.iter().enumerate() {
                    se_now[agv] = se[agv][k];
                    serving[agv] = radio.serving_at(state.pose.position);
                }
                Some(trial.step(&se_now, &serving)?)
            }
            None => None,
        };
        let (agv, obstacle) = monitor.sampling_time(states);
        agv_violations += agv;
        obstacle_violations += obstacle;
        if let Some(coordinator) = &mut fleet.priority {
            coordinator.activate(states, t_s)?;
        }
        let (states, coordinator) = (&fleet.states, fleet.priority.as_ref());
        for (agv, control) in controls.iter_mut().enumerate() {
            let task = &fleet.tasks[agv];
            *control = match (&task.plan, coordinator) {
                // Under priority coordination an AGV drives the roadmap, with
                // or without a plan: the coordinator may push it on.
                (_, Some(coordinator)) => coordinator.control(agv, &states[agv], map),
                (Some(trajectory), None) => {
                    let target = geometry.centre(trajectory.cell_due(t_s + dt));
                    local.decide(agv, states, target, map)
                }
                // A coordinated AGV without a plan slows down where it
                // stands, within its window, rather than stopping at once.
                (None, None) if coordinated => {
                    local.decide(agv, states, states[agv].pose.position, map)
                }
                (None, None) => Control::default(),
            };
            if !(control.v.is_finite() && control.omega.is_finite()) {
                return Err(SimError::BadControl {
                    agv,
                    t_s,
                    control: *control,
                });
            }
        }
        if cfg.record_trace {
            trace.extend(states.iter().zip(&controls).enumerate().map(
                |(agv, (state, &control))| TraceRow {
                    t_s,
                    agv,
                    pose: state.pose,
                    control,
                    se_bps_hz: se[agv][k],
                    task: fleet.tasks[agv].index,
                },
            ));
            if let Some((rates, outage)) = link {
                trace_qos.extend((0..n).map(|agv| QosRow {
                    serving_bs: serving[agv],
                    rate_mbps: rates[agv],
                    outage: outage[agv],
                }));
            }
        }
        if k < last {
            monitor.interval(&fleet.states, &controls, dt);
            for ((state, &control), travelled) in
                fleet.states.iter_mut().zip(&controls).zip(&mut distance_m)
            {
                state.pose = state.pose.advance(control, dt);
                state.control = control;
                *travelled += control.v.abs() * dt;
            }
        }
    }

    let end_s = last as f64 * dt;
    for agv in 0..n {
        fleet.close(agv, end_s, TaskStatus::Unfinished);
    }
    let held_s = fleet.held_s
        + (fleet.tasks.iter())
            .filter_map(|t| t.held_since_s)
            .map(|since| end_s - since)
            .sum::<f64>();
    Ok(TrialOutcome {
        trial,
        sampling_time_s: dt,
        se,
        tasks: fleet.records.into_iter().flatten().collect(),
        obstacle_violations,
        agv_violations,
        distance_m,
        separation: monitor.finish(),
        plan_waits,
        replans: fleet.replans,
        held_s,
        trace,
        plans: fleet.plan_log,
        trace_qos,
        qos: link_qos.map(qos::TrialQos::finish),
    })
}
