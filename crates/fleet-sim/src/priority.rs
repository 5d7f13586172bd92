//! Priority coordination of a fleet (docs/model.md §5, "Priority
//! coordination"): Causal-PIBT on a [`Roadmap`], every AGV driving the edges
//! the coordinator lets it have exactly ([`crate::rails`]).

use crate::rails::Rail;
use crate::{Roadmap, SimError};
use lifelong::{CausalPibt, Mode, Vertex, guidance::guidance_by_edge};
use nav_core::{AgvState, Control, MotionLimits, PlanningMap, Trajectory};

/// How a fleet under priority coordination runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorityConfig {
    /// Rounds of activations per sampling time: each activates every AGV
    /// once, in index order.
    pub sweeps: u32,
    /// A move off the AGV's preferred route (its global plan's vertices)
    /// costs its length times this in the guidance (≥ 1; 1 ignores the plan).
    pub off_route_factor: f64,
    /// A move against its lane's direction costs this much more (≥ 1; 1
    /// makes every lane two-way): soft one-way lanes, rows of the roadmap
    /// alternately east- and westbound, columns alternately north- and
    /// southbound (docs/model.md §5, "The fleet under priority
    /// coordination").
    pub against_lane_factor: f64,
    /// How near its head (m, along its way) an extended AGV may contract
    /// there and ask for the next vertex, its robot still driving to it: the
    /// road it may hold ahead (0: only once it is at its head or the release
    /// distance along its last edge; docs/model.md §5, "The fleet under
    /// priority coordination", "Lookahead").
    pub lookahead_m: f64,
    /// Whether AGVs may drive arcs through the corners of their ways where
    /// the roadmap allows ([`Roadmap::corner_m`]) instead of stopping and
    /// turning on the spot (docs/model.md §5, "Rounded corners").
    pub round_corners: bool,
    /// κ of *contraflow guidance* (docs/model.md §5, "Contraflow"): a
    /// task's guidance prices a move at (1 + κ·n) times its cost, n the
    /// number of other AGVs whose routes take that edge the other way (0:
    /// off).
    pub contraflow_factor: f64,
    /// V, Ω, A^v and A^ω of eqs. (2a)-(2d): the window every control of the
    /// AGVs driving the roadmap lies in.
    pub limits: MotionLimits,
    /// At most this many AGVs are on tasks at once (docs/model.md §5,
    /// "Admission"); `None`: no limit.
    pub max_active: Option<usize>,
    /// Admission's gate closes while the share of AGVs on tasks that have
    /// stood still for [`crate::STUCK_AFTER_S`] or more, smoothed over
    /// [`crate::ADMISSION_TIME_CONSTANT_S`], exceeds this (in (0, 1]; 1
    /// never closes it).
    pub stuck_share: f64,
}

/// The default of [`PriorityConfig::stuck_share`] (docs/model.md §5,
/// "Admission", where it was chosen).
pub const DEFAULT_STUCK_SHARE: f64 = 0.05;

impl Default for PriorityConfig {
    /// 3 rounds, off-route moves 1.25x dearer and moves against the lane
    /// 3x, contraflow at κ = 4, a lookahead of [`DEFAULT_LOOKAHEAD_M`], the paper's limits: chosen on
    /// the warehouse at 1 to 60 AGVs (docs/model.md §5, "The fleet under
    /// priority coordination", where the measurements are).
    fn default() -> Self {
        Self {
            sweeps: 3,
            off_route_factor: 1.25,
            against_lane_factor: 3.0,
            lookahead_m: DEFAULT_LOOKAHEAD_M,
            round_corners: true,
            contraflow_factor: DEFAULT_CONTRAFLOW_FACTOR,
            limits: MotionLimits::PAPER,
            max_active: None,
            stuck_share: DEFAULT_STUCK_SHARE,
        }
    }
}

/// The default κ of [`PriorityConfig::contraflow_factor`] (docs/model.md
/// §5, "Contraflow", where it was chosen).
pub const DEFAULT_CONTRAFLOW_FACTOR: f64 = 4.0;

/// The default lookahead, m: the braking distance from the paper's 1 m/s at
/// 0.2 m/s² over 1 s steps, so that an AGV at full speed asks for its next
/// vertex where it would otherwise start braking.
pub const DEFAULT_LOOKAHEAD_M: f64 = 3.0;

impl PriorityConfig {
    pub(crate) fn check(&self) -> Result<(), SimError> {
        if !(self.stuck_share > 0.0 && self.stuck_share <= 1.0) {
            return Err(SimError::BadParameter {
                name: "stuck_share",
                expected: "above 0 and at most 1",
                value: self.stuck_share,
            });
        }
        if self.max_active == Some(0) {
            return Err(SimError::BadParameter {
                name: "max_active",
                expected: "at least 1",
                value: 0.0,
            });
        }
        if !(0.0..=1e3).contains(&self.lookahead_m) {
            return Err(SimError::BadParameter {
                name: "lookahead_m",
                expected: "at least 0 and at most 1000",
                value: self.lookahead_m,
            });
        }
        if self.sweeps == 0 {
            return Err(SimError::BadParameter {
                name: "sweeps",
                expected: "at least 1",
                value: 0.0,
            });
        }
        if !(0.0..=1e3).contains(&self.contraflow_factor) {
            return Err(SimError::BadParameter {
                name: "contraflow_factor",
                expected: "at least 0 and at most 1000",
                value: self.contraflow_factor,
            });
        }
        for (name, value) in [
            ("off_route_factor", self.off_route_factor),
            ("against_lane_factor", self.against_lane_factor),
        ] {
            if !(1.0..=1e3).contains(&value) {
                return Err(SimError::BadParameter {
                    name,
                    expected: "at least 1 and at most 1000",
                    value,
                });
            }
        }
        let l = &self.limits;
        for (name, value) in [
            ("limits.max_speed_mps", l.max_speed_mps),
            ("limits.max_yaw_rate_radps", l.max_yaw_rate_radps),
            ("limits.max_accel_mps2", l.max_accel_mps2),
            ("limits.max_yaw_accel_radps2", l.max_yaw_accel_radps2),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::BadParameter {
                    name,
                    expected: "positive and finite",
                    value,
                });
            }
        }
        Ok(())
    }
}

/// The coordinator's state in a trial.
pub(crate) struct Coordinator<'a> {
    pub(crate) roadmap: &'a Roadmap,
    cfg: PriorityConfig,
    pibt: CausalPibt<'a>,
    /// Where each AGV is on the roadmap.
    rails: Vec<Rail>,
    /// Per AGV, the vertices it holds in the coordinator for its robot:
    /// those of its way, and the one it last passed until it is the release
    /// distance past it.
    holds: Vec<Vec<Vertex>>,
    /// Per vertex u and its k-th neighbour w, how far along the edge from u
    /// an AGV must be before it releases u (docs/model.md §5, "Driving the
    /// roadmap").
    release_m: Vec<Vec<f64>>,
    /// Per edge from u to v ([`lifelong::Graph::edges_of`]), what the move
    /// back from v to u costs a guidance: on the route and off it
    /// ([`guidance_costs`]), found once.
    costs: Vec<[u32; 2]>,
    /// Per vertex, whether the current task's route passes it (scratch).
    on_route: Vec<bool>,
    /// Δt, the local planner's sampling time.
    dt_s: f64,
    /// Whether AGVs round corners ([`PriorityConfig::round_corners`] on a
    /// roadmap built for their D_hit).
    round: bool,
    /// Per vertex, whether a held AGV may park there ([`parking_vertices`]);
    /// empty until an AGV is first held.
    parking: Vec<bool>,
    /// Per AGV, the dwell of its current task's plan it is bound for or
    /// at ([`longest_stay`]), and the goal's guidance to steer by after it.
    dwells: Vec<Option<(Dwell, Vec<u64>)>>,
    /// Per AGV, the route its guidance gave when last set: the descent from
    /// its tail then, through its dwell if any, to its goal.
    routes: Vec<Vec<Vertex>>,
    /// Per edge from u to v, how many other AGVs' routes still to go take
    /// it (scratch of [`Coordinator::fill_flow`]).
    flow: Vec<u32>,
}

impl<'a> Coordinator<'a> {
    /// Every AGV contracted at the vertex of its start point, bound for it.
    pub(crate) fn new(
        roadmap: &'a Roadmap,
        cfg: PriorityConfig,
        start_points: &[usize],
        hit_m: f64,
        dt_s: f64,
    ) -> Result<Self, SimError> {
        cfg.check()?;
        let starts: Vec<Vertex> = start_points
            .iter()
            .map(|&s| roadmap.point_vertex(s))
            .collect();
        let mut on_route = vec![false; roadmap.graph().len()];
        let costs = guidance_costs(roadmap, &cfg);
        let guidance = starts
            .iter()
            .map(|&v| route_guidance(roadmap, &costs, &mut on_route, v, None, &[], 0.0))
            .collect();
        let positions = (0..roadmap.graph().len() as Vertex)
            .map(|v| roadmap.position(v).to_array())
            .collect();
        let pibt = CausalPibt::new(roadmap.graph(), &starts, &starts, guidance)?
            .with_positions(positions)?;
        // Corners are rounded only on a roadmap built for the AGVs' D_hit
        // or more, the clearance its corners keep.
        let round = cfg.round_corners && roadmap.clearance_m() >= hit_m;
        let release_m = (0..roadmap.graph().len() as Vertex)
            .map(|u| {
                (roadmap.graph().neighbours(u).iter())
                    .map(|&w| {
                        if round {
                            roadmap.corner_release_m(u, w)
                        } else {
                            roadmap.release_m(u, w, hit_m)
                        }
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            roadmap,
            cfg,
            pibt,
            rails: starts.iter().map(|&v| Rail::new(v)).collect(),
            holds: vec![Vec::new(); starts.len()],
            release_m,
            costs,
            on_route,
            dt_s,
            round,
            parking: Vec::new(),
            dwells: vec![None; starts.len()],
            routes: starts.iter().map(|&v| vec![v]).collect(),
            flow: vec![0; roadmap.graph().edge_count()],
        })
    }

    /// Sends held `agv` to park (docs/model.md §5, "Admission"): to the
    /// parking vertex nearest its tail in edges (ties in breadth-first
    /// order) that is no other AGV's goal; where there is none it keeps its
    /// goal.
    pub(crate) fn park(&mut self, agv: usize) -> Result<(), SimError> {
        let graph = self.roadmap.graph();
        if self.parking.is_empty() {
            self.parking = parking_vertices(self.roadmap);
        }
        let mut unavailable = vec![false; graph.len()];
        for other in (0..self.pibt.len()).filter(|&a| a != agv) {
            unavailable[self.pibt.goal(other) as usize] = true;
        }
        // Its goal's guidance back first: a parking vertex that is its goal
        // already, or none, leaves the goal, and a dwell's waypoint would
        // steer it on.
        self.end_dwell(agv)?;
        let from = self.pibt.tail(agv);
        let mut seen = vec![false; graph.len()];
        seen[from as usize] = true;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(v) = queue.pop_front() {
            if self.parking[v as usize] && !unavailable[v as usize] {
                if v != self.pibt.goal(agv) {
                    let h = self.guidance(agv, v, None);
                    self.routes[agv] = descent(graph, &h, from);
                    self.pibt.set_goal(agv, v, h)?;
                }
                return Ok(());
            }
            for &u in graph.neighbours(v) {
                if !seen[u as usize] {
                    seen[u as usize] = true;
                    queue.push_back(u);
                }
            }
        }
        Ok(())
    }

    /// Whether transport point `point` is the goal of an AGV other than `agv`.
    pub(crate) fn taken(&self, agv: usize, point: usize) -> bool {
        let v = self.roadmap.point_vertex(point);
        (0..self.pibt.len()).any(|other| other != agv && self.pibt.goal(other) == v)
    }

    /// Sends `agv` to transport point `point`, preferring the vertices of its
    /// plan (none when planning failed).
    pub(crate) fn set_goal(
        &mut self,
        agv: usize,
        point: usize,
        plan: Option<&Trajectory>,
    ) -> Result<(), SimError> {
        let goal = self.roadmap.point_vertex(point);
        let h = self.guidance(agv, goal, plan);
        let (graph, tail) = (self.roadmap.graph(), self.pibt.tail(agv));
        self.dwells[agv] = None;
        // A dwell at the goal is none (the task ends there); one where
        // another AGV is bound, to its goal or its own dwell, is left to it.
        let dwell = plan
            .and_then(|plan| longest_stay(self.roadmap, plan))
            .filter(|d| {
                let v = d.vertex;
                v != goal
                    && (0..self.pibt.len()).filter(|&b| b != agv).all(|b| {
                        self.pibt.goal(b) != v
                            && self.dwells[b]
                                .as_ref()
                                .is_none_or(|(other, _)| other.vertex != v)
                    })
            });
        let Some(dwell) = dwell else {
            self.routes[agv] = descent(graph, &h, tail);
            self.pibt.set_goal(agv, goal, h)?;
            return Ok(());
        };
        self.pibt.set_goal(agv, goal, h.clone())?;
        let via = self.guidance(agv, dwell.vertex, plan);
        let mut route = descent(graph, &via, tail);
        route.extend_from_slice(&descent(graph, &h, dwell.vertex)[1..]);
        self.routes[agv] = route;
        self.pibt.set_guidance(agv, dwell.vertex, via)?;
        self.dwells[agv] = Some((dwell, h));
        Ok(())
    }

    /// `agv`'s guidance to `target`, its plan's route preferred: the
    /// costs of [`route_guidance`], with contraflow against the other AGVs'
    /// routes still to go when its factor is above 0.
    fn guidance(&mut self, agv: usize, target: Vertex, plan: Option<&Trajectory>) -> Vec<u64> {
        let kappa = self.cfg.contraflow_factor;
        if kappa > 0.0 {
            self.fill_flow(agv);
        }
        route_guidance(
            self.roadmap,
            &self.costs,
            &mut self.on_route,
            target,
            plan,
            &self.flow,
            kappa,
        )
    }

    /// Counts, per edge, the other AGVs whose routes take it from where
    /// their agents stand on (an AGV pushed off its route counts nothing).
    fn fill_flow(&mut self, agv: usize) {
        let graph = self.roadmap.graph();
        self.flow.fill(0);
        for (b, route) in self.routes.iter().enumerate() {
            if b == agv {
                continue;
            }
            let tail = self.pibt.tail(b);
            let Some(at) = route.iter().position(|&v| v == tail) else {
                continue;
            };
            for step in route[at..].windows(2) {
                let (u, v) = (step[0], step[1]);
                if let Some(k) = graph.neighbours(u).iter().position(|&w| w == v) {
                    self.flow[graph.edges_of(u).start + k] += 1;
                }
            }
        }
    }

    /// Whether `agv` dwells at `t_s` (docs/model.md §5, "Dwells"):
    /// contracted at the vertex of its dwell before the dwell ends, and
    /// nobody waits on it.
    pub(crate) fn dwelling(&self, agv: usize, t_s: f64) -> bool {
        let tail = self.pibt.tail(agv);
        self.pibt.mode(agv) == Mode::Contracted
            && self.dwells[agv]
                .as_ref()
                .is_some_and(|(d, _)| d.vertex == tail && d.end_s.is_none_or(|e| t_s < e))
            && !self.pibt.is_asked(agv)
    }

    /// Starts `agv`'s dwell once its robot stands at the dwell's vertex with
    /// its agent contracted there: it ends when the plan leaves the cell or
    /// after the plan's time there, whichever is later. Ends it then, or
    /// gives it up when the robot has not got there by the end of its plan,
    /// steering the agent by its goal's guidance again.
    fn update_dwell(&mut self, agv: usize, t_s: f64) -> Result<(), SimError> {
        let (rail, tail) = (&self.rails[agv], self.pibt.tail(agv));
        let Some((dwell, _)) = &mut self.dwells[agv] else {
            return Ok(());
        };
        let over = match dwell.end_s {
            Some(end_s) => t_s >= end_s,
            None if t_s >= dwell.give_up_s => true,
            None => {
                if self.pibt.mode(agv) == Mode::Contracted
                    && tail == dwell.vertex
                    && rail.at() == tail
                    && rail.remaining() == 0
                {
                    dwell.end_s = Some(dwell.leave_s.max(t_s + dwell.stay_s));
                }
                false
            }
        };
        if over {
            self.end_dwell(agv)?;
        }
        Ok(())
    }

    /// Ends `agv`'s dwell, if any: its agent is steered by its goal's
    /// guidance again.
    fn end_dwell(&mut self, agv: usize) -> Result<(), SimError> {
        if let Some((_, h)) = self.dwells[agv].take() {
            let goal = self.pibt.goal(agv);
            self.pibt.set_guidance(agv, goal, h)?;
        }
        Ok(())
    }

    /// The activations of the sampling time `t_s`: `sweeps` rounds over the
    /// fleet in index order. An extended AGV is activated (contracts at its
    /// head, releasing its tail) only once it has reached its head, or has
    /// driven the release distance along the edge from its tail; a
    /// dwelling one ([`Coordinator::dwelling`]) not at all. A head granted
    /// is added to the AGV's way.
    pub(crate) fn activate(&mut self, states: &[AgvState], t_s: f64) -> Result<(), SimError> {
        let roadmap = self.roadmap;
        let place = |v: Vertex| roadmap.position(v);
        for (rail, state) in self.rails.iter_mut().zip(states) {
            rail.pass(state.pose.position, place);
        }
        for (agv, state) in states.iter().enumerate() {
            self.hold_way(agv, state)?;
            self.update_dwell(agv, t_s)?;
        }
        for _ in 0..self.cfg.sweeps {
            for (agv, state) in states.iter().enumerate() {
                let wait = match self.pibt.mode(agv) {
                    Mode::Extended => !self.may_contract(agv, state),
                    Mode::Contracted => self.dwelling(agv, t_s),
                    Mode::Requesting => false,
                };
                if wait {
                    continue;
                }
                self.pibt.activate(agv)?;
                self.follow(agv);
                self.hold_way(agv, state)?;
            }
        }
        // Only the activated agent extends (Causal-PIBT's rules), so every
        // head is on its AGV's way already; this keeps that true regardless.
        for agv in 0..self.rails.len() {
            self.follow(agv);
        }
        Ok(())
    }

    /// Adds `agv`'s head to its way when it has just extended to it.
    fn follow(&mut self, agv: usize) {
        if self.pibt.mode(agv) == Mode::Extended
            && let Some(head) = self.pibt.head(agv)
            && self.rails[agv].last() != head
        {
            debug_assert_eq!(self.rails[agv].last(), self.pibt.tail(agv));
            self.rails[agv].push(head);
        }
    }

    /// Holds for `agv`'s robot the vertices of its way and, until it is the
    /// release distance past it, the vertex it last passed: its agent may
    /// have left them in the coordinator already (the lookahead). Every
    /// vertex held was `agv`'s tail or head, so no two AGVs hold one.
    fn hold_way(&mut self, agv: usize, state: &AgvState) -> Result<(), SimError> {
        let (rail, roadmap) = (&self.rails[agv], self.roadmap);
        let mut holds = std::mem::take(&mut self.holds[agv]);
        for &v in &holds {
            self.pibt.hold(v, false)?;
        }
        holds.clear();
        let released = rail.next().is_some_and(|next| {
            let k = (roadmap.graph().neighbours(rail.at()).iter())
                .position(|&w| w == next)
                .unwrap_or(0);
            rail.progress_m(state.pose.position, |v| roadmap.position(v))
                >= self.release_m[rail.at() as usize][k]
        });
        if !released {
            holds.push(rail.at());
        }
        holds.extend(rail.ahead());
        for &v in &holds {
            self.pibt.hold(v, true)?;
        }
        self.holds[agv] = holds;
        Ok(())
    }

    /// Whether extended `agv` may contract: at its head already, within the
    /// lookahead of it along its way, or on the edge from its tail to its
    /// head at least the release distance along.
    fn may_contract(&self, agv: usize, state: &AgvState) -> bool {
        let (rail, tail) = (&self.rails[agv], self.pibt.tail(agv));
        let Some(head) = self.pibt.head(agv) else {
            return true;
        };
        let place = |v| self.roadmap.position(v);
        if rail.remaining() > 0 && rail.left_m(state.pose.position, place) <= self.cfg.lookahead_m {
            return true;
        }
        // The way may pass a vertex twice (a move back): what counts is
        // where on it the AGV is.
        match rail.remaining() {
            0 => return rail.at() == head,
            1 if rail.at() == tail => {}
            _ => return false,
        }
        let k = (self.roadmap.graph().neighbours(tail).iter())
            .position(|&w| w == head)
            .unwrap_or(0);
        let progress = rail.progress_m(state.pose.position, |v| self.roadmap.position(v));
        progress >= self.release_m[tail as usize][k]
    }

    /// `agv`'s control over the next Δt: along its way (docs/model.md §5,
    /// "Driving the roadmap"), within the speed zones of `map` at the AGV
    /// and at the next vertex.
    pub(crate) fn control(&self, agv: usize, state: &AgvState, map: &dyn PlanningMap) -> Control {
        let rail = &self.rails[agv];
        let speed = match rail.next() {
            Some(next) if map.has_speed_zones() => {
                let (p, q) = (state.pose.position, self.roadmap.position(next));
                map.speed_factor(p)
                    .min(map.speed_factor((p + q) * 0.5))
                    .min(map.speed_factor(q))
            }
            _ => 1.0,
        };
        let roadmap = self.roadmap;
        rail.control(
            state,
            &self.cfg.limits,
            self.dt_s,
            speed,
            |v| roadmap.position(v),
            |u, w, x| {
                if self.round {
                    roadmap.corner_m(u, w, x)
                } else {
                    0.0
                }
            },
        )
    }
}

/// Where a plan stays on one cell for two or more slots, as seen on the
/// roadmap (docs/model.md §5, "Dwells").
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dwell {
    /// The vertex nearest the cell.
    vertex: Vertex,
    /// How long the plan stays there, s.
    stay_s: f64,
    /// When the plan leaves the cell.
    leave_s: f64,
    /// When the plan ends: a dwell not reached by then is given up.
    give_up_s: f64,
    /// When the dwell ends, set once the AGV's robot stands at the vertex.
    end_s: Option<f64>,
}

/// The dwell of `plan`: its longest run of two or more slots on one cell
/// (the first of the longest), at the vertex nearest the cell.
fn longest_stay(roadmap: &Roadmap, plan: &Trajectory) -> Option<Dwell> {
    let cells = &plan.cells;
    let (mut best, mut first) = (None::<(usize, usize)>, 0);
    while first < cells.len() {
        let mut last = first;
        while last + 1 < cells.len() && cells[last + 1] == cells[first] {
            last += 1;
        }
        if last > first && best.is_none_or(|(a, b)| last - first > b - a) {
            best = Some((first, last));
        }
        first = last + 1;
    }
    let (first, last) = best?;
    Some(Dwell {
        vertex: roadmap.nearest(cells[first])?,
        // Cell n is due at t0 + n·Δdp: the plan leaves the run when cell
        // last + 1 is due, having stayed (last − first) slots.
        stay_s: (last - first) as f64 * plan.slot_s,
        leave_s: plan.t0_s + (last + 1) as f64 * plan.slot_s,
        give_up_s: plan.t0_s + plan.travel_time_s(),
        end_s: None,
    })
}

/// Where held AGVs park (docs/model.md §5, "Admission"): the vertices other
/// than transport points whose betweenness over the shortest paths between
/// transport points ([`lifelong::Graph::betweenness`]) is at most the lower
/// quartile of theirs: out of the way of the tasks.
fn parking_vertices(roadmap: &Roadmap) -> Vec<bool> {
    let graph = roadmap.graph();
    let points: Vec<Vertex> = (0..graph.len() as Vertex)
        .filter(|&v| roadmap.is_point_vertex(v))
        .collect();
    let b = graph.betweenness(&points);
    let mut others: Vec<f64> = (0..graph.len())
        .filter(|&v| !roadmap.is_point_vertex(v as Vertex))
        .map(|v| b[v])
        .collect();
    if others.is_empty() {
        return vec![false; graph.len()];
    }
    others.sort_by(f64::total_cmp);
    let quartile = others[(others.len() - 1) / 4];
    (0..graph.len())
        .map(|v| !roadmap.is_point_vertex(v as Vertex) && b[v] <= quartile)
        .collect()
}

/// Whether the move from `a` to `b` goes against its lane: a move more along
/// x than along y belongs to the row floor(y/(p·√3/2)) of its midpoint
/// (the triangular lattice's rows), eastbound when the row is even; any
/// other to the column floor(x/p), northbound when even.
fn against_lane(roadmap: &Roadmap, a: Vertex, b: Vertex) -> bool {
    let (pa, pb) = (roadmap.position(a), roadmap.position(b));
    let (d, mid, p) = (pb - pa, (pa + pb) * 0.5, roadmap.pitch_m());
    let (lane, forward) = if d.x.abs() >= d.y.abs() {
        ((mid.y / (p * 3f64.sqrt() / 2.0)).floor(), d.x > 0.0)
    } else {
        ((mid.x / p).floor(), d.y > 0.0)
    };
    (lane.rem_euclid(2.0) == 0.0) != forward
}

/// What each move costs a guidance: per edge from u to v, the move back
/// from v to u, its length in mm times the against-lane factor against its
/// lane, and times the off-route factor too for the second value
/// ([`route_guidance`]).
fn guidance_costs(roadmap: &Roadmap, cfg: &PriorityConfig) -> Vec<[u32; 2]> {
    let graph = roadmap.graph();
    let mut costs = vec![[0; 2]; graph.edge_count()];
    for u in 0..graph.len() as Vertex {
        for (e, &v) in graph.edges_of(u).zip(graph.neighbours(u)) {
            let (mm, against) = (roadmap.cost_mm(v, u), against_lane(roadmap, v, u));
            costs[e] = [false, true].map(|off| {
                let mut factor = 1.0;
                if off {
                    factor *= cfg.off_route_factor;
                }
                if against {
                    factor *= cfg.against_lane_factor;
                }
                // At most 10^6 x a few metres in millimetres: within u32.
                (f64::from(mm) * factor).round() as u32
            });
        }
    }
    costs
}

/// The route an agent descending `h` from `from` takes when nobody is in
/// its way: each step to the neighbour of least guidance (the first of
/// equals), until the guidance's target or a vertex with no lower
/// neighbour.
fn descent(graph: &lifelong::Graph, h: &[u64], from: Vertex) -> Vec<Vertex> {
    let mut route = vec![from];
    let mut v = from;
    for _ in 0..graph.len() {
        if h[v as usize] == 0 {
            break;
        }
        let Some(&u) = graph.neighbours(v).iter().min_by_key(|&&u| h[u as usize]) else {
            break;
        };
        if h[u as usize] >= h[v as usize] {
            break;
        }
        route.push(u);
        v = u;
    }
    route
}

/// Guidance to `goal` on the roadmap: each move costs its length in mm,
/// times the off-route factor unless both ends lie on the plan's route (the
/// vertices nearest to its cells, their neighbours and the goal), times the
/// against-lane factor against its lane; `costs` holds both prices of every
/// move ([`guidance_costs`]).
fn route_guidance(
    roadmap: &Roadmap,
    costs: &[[u32; 2]],
    on_route: &mut [bool],
    goal: Vertex,
    plan: Option<&Trajectory>,
    flow: &[u32],
    contraflow: f64,
) -> Vec<u64> {
    on_route.fill(false);
    on_route[goal as usize] = true;
    let graph = roadmap.graph();
    for &cell in plan.map_or(&[][..], |t| &t.cells[..]) {
        if let Some(v) = roadmap.nearest(cell) {
            // The vertex and its neighbours: a lane one vertex wide along a
            // diagonal plan would be a staircase, a turn every pitch.
            on_route[v as usize] = true;
            for &u in graph.neighbours(v) {
                on_route[u as usize] = true;
            }
        }
    }
    let on_route = &*on_route;
    guidance_by_edge(graph, goal, |v, u, e| {
        let off = !(on_route[v as usize] && on_route[u as usize]);
        let cost = costs[e][usize::from(off)];
        // Others on the edge from u to v come the other way.
        match flow.get(e) {
            Some(&n) if n > 0 && contraflow > 0.0 => (f64::from(cost)
                * (1.0 + contraflow * f64::from(n)))
            .round()
            .min(f64::from(u32::MAX)) as u32,
            _ => cost,
        }
    })
    // The goal is a vertex of the roadmap, so no error is possible.
    .unwrap_or_else(|_| vec![lifelong::UNREACHABLE; roadmap.graph().len()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use qosnav_fixtures::paper;
    use std::collections::HashSet;

    /// Over every ordered pair of the paper hall's transport points (p, q),
    /// with one AGV's route from p to q counted as flow
    /// (docs/model.md §5, "Contraflow"): the directed edges a route from q
    /// back to p shares with it head on, and those a route from p to q
    /// shares with it the same way. Contraflow must cut the first and,
    /// pricing only the other way, leave the second alone.
    fn sharing(kappa: f64) -> (usize, usize) {
        let points = paper::transport_points();
        let roadmap = Roadmap::build(&paper::raster(), &points, 2.0, 1.0).unwrap();
        let graph = roadmap.graph();
        // Two-way lanes: the soft one-way lanes part opposite flows already.
        let cfg = PriorityConfig {
            contraflow_factor: kappa,
            against_lane_factor: 1.0,
            ..PriorityConfig::default()
        };
        let n = points.len();
        let (mut against, mut along) = (0, 0);
        for (p, q) in (0..n).flat_map(|p| (0..n).map(move |q| (p, q))) {
            if p == q {
                continue;
            }
            let x = (0..n).find(|&x| x != p && x != q).unwrap();
            let mut c = Coordinator::new(&roadmap, cfg, &[p, x], 1.0, 1.0).unwrap();
            c.set_goal(0, q, None).unwrap();
            let first = c.routes[0].clone();
            assert_eq!(first.first(), Some(&roadmap.point_vertex(p)));
            assert_eq!(first.last(), Some(&roadmap.point_vertex(q)));
            // The flow is the first route's edges, each once, its way.
            c.fill_flow(1);
            for w in first.windows(2) {
                let k = graph
                    .neighbours(w[0])
                    .iter()
                    .position(|&v| v == w[1])
                    .unwrap();
                assert_eq!(c.flow[graph.edges_of(w[0]).start + k], 1);
            }
            assert_eq!(c.flow.iter().sum::<u32>() as usize, first.len() - 1);
            let steps: HashSet<(Vertex, Vertex)> = first.windows(2).map(|w| (w[0], w[1])).collect();
            let mut route = |from: usize, to: usize| {
                let (from, to) = (roadmap.point_vertex(from), roadmap.point_vertex(to));
                let h = route_guidance(
                    &roadmap,
                    &c.costs,
                    &mut c.on_route,
                    to,
                    None,
                    &c.flow,
                    kappa,
                );
                descent(graph, &h, from)
            };
            let back = route(q, p);
            against += (back.windows(2))
                .filter(|w| steps.contains(&(w[1], w[0])))
                .count();
            let again = route(p, q);
            along += (again.windows(2))
                .filter(|w| steps.contains(&(w[0], w[1])))
                .count();
        }
        (against, along)
    }

    #[test]
    fn contraflow_steers_routes_off_edges_others_take_the_other_way() {
        let (against_0, along_0) = sharing(0.0);
        let (against_4, along_4) = sharing(4.0);
        assert!(
            against_0 >= 100,
            "{against_0} shared head on without contraflow"
        );
        assert!(
            2 * against_4 <= against_0,
            "head on: {against_4} edges with contraflow, {against_0} without"
        );
        assert_eq!(
            along_4, along_0,
            "the same way, with contraflow and without"
        );
    }
}
