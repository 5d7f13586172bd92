//! Priority coordination of a fleet (docs/model.md §5, "Priority
//! coordination"): Causal-PIBT on a [`Roadmap`], every AGV's DWA steering at
//! the vertex the coordinator lets it have.

use crate::{Roadmap, SimError};
use lifelong::{CausalPibt, Mode, Vertex, guidance::guidance_to};
use nav_core::{AgvState, DVec2, Trajectory};

/// How a fleet under priority coordination runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorityConfig {
    /// An extended AGV (moving from its tail to its head) contracts at its
    /// head, releasing its tail, once it is this near the head's position.
    pub contract_radius_m: f64,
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
    /// The deceleration the AGV's speed is kept within reach of: an AGV
    /// moving to its head steers at a point as far ahead as it could travel
    /// in one sampling time and still stop at the head (its A^v).
    pub braking_mps2: f64,
    /// An AGV further than this from its edge (from its tail, beyond the
    /// contract radius, when it is not moving to a head) is *lost*: the
    /// safety filter pushed it off. It gives its head up and is moved to
    /// the free vertex nearest to it (docs/model.md §5, "The fleet under
    /// priority coordination").
    pub lost_m: f64,
}

impl Default for PriorityConfig {
    /// Contraction 1.5 m from the head, 3 rounds, off-route moves 1.25x
    /// dearer and moves against the lane 1.5x, the paper's A^v = 0.2 m/s²,
    /// lost 1 m off the edge: chosen on
    /// the warehouse at 1 and 30 AGVs (docs/model.md §5, "Priority
    /// coordination", where the measurements are).
    fn default() -> Self {
        Self {
            contract_radius_m: 1.5,
            sweeps: 3,
            off_route_factor: 1.25,
            against_lane_factor: 1.5,
            braking_mps2: 0.2,
            lost_m: 1.0,
        }
    }
}

impl PriorityConfig {
    pub(crate) fn check(&self) -> Result<(), SimError> {
        if !(self.contract_radius_m.is_finite() && self.contract_radius_m > 0.0) {
            return Err(SimError::BadParameter {
                name: "contract_radius_m",
                expected: "positive and finite",
                value: self.contract_radius_m,
            });
        }
        if !(self.lost_m.is_finite() && self.lost_m > 0.0) {
            return Err(SimError::BadParameter {
                name: "lost_m",
                expected: "positive and finite",
                value: self.lost_m,
            });
        }
        if !(self.braking_mps2.is_finite() && self.braking_mps2 > 0.0) {
            return Err(SimError::BadParameter {
                name: "braking_mps2",
                expected: "positive and finite",
                value: self.braking_mps2,
            });
        }
        if self.sweeps == 0 {
            return Err(SimError::BadParameter {
                name: "sweeps",
                expected: "at least 1",
                value: 0.0,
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
        Ok(())
    }
}

/// The coordinator's state in a trial.
pub(crate) struct Coordinator<'a> {
    pub(crate) roadmap: &'a Roadmap,
    cfg: PriorityConfig,
    pibt: CausalPibt<'a>,
    /// Per vertex, whether the current task's route passes it (scratch).
    on_route: Vec<bool>,
    /// Δt, the local planner's sampling time.
    dt_s: f64,
    /// Heads given up by AGVs pushed off their edges.
    pub(crate) retractions: u64,
}

impl<'a> Coordinator<'a> {
    /// Every AGV contracted at the vertex of its start point, bound for it.
    pub(crate) fn new(
        roadmap: &'a Roadmap,
        cfg: PriorityConfig,
        start_points: &[usize],
        dt_s: f64,
    ) -> Result<Self, SimError> {
        cfg.check()?;
        let starts: Vec<Vertex> = start_points
            .iter()
            .map(|&s| roadmap.point_vertex(s))
            .collect();
        let mut on_route = vec![false; roadmap.graph().len()];
        let guidance = starts
            .iter()
            .map(|&v| route_guidance(roadmap, &mut on_route, &cfg, v, None))
            .collect();
        let positions = (0..roadmap.graph().len() as Vertex)
            .map(|v| roadmap.position(v).to_array())
            .collect();
        let pibt = CausalPibt::new(roadmap.graph(), &starts, &starts, guidance)?
            .with_positions(positions)?;
        Ok(Self {
            roadmap,
            cfg,
            pibt,
            on_route,
            dt_s,
            retractions: 0,
        })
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
        let h = route_guidance(self.roadmap, &mut self.on_route, &self.cfg, goal, plan);
        self.pibt.set_goal(agv, goal, h)?;
        Ok(())
    }

    /// The activations of one sampling time: `sweeps` rounds over the fleet
    /// in index order; a lost AGV first gives its head up and is moved to a
    /// free vertex near it (the agents queued for its vertices would wait
    /// for it for ever otherwise); an extended AGV is activated (contracts)
    /// only once it is within the contract radius of its head.
    pub(crate) fn activate(&mut self, states: &[AgvState]) -> Result<(), SimError> {
        for _ in 0..self.cfg.sweeps {
            for (agv, state) in states.iter().enumerate() {
                let position = state.pose.position;
                if self.lost(agv, position) {
                    self.pibt.retract(agv)?;
                    if let Some(v) = self.free_vertex_near(position) {
                        self.pibt.relocate(agv, v)?;
                    }
                    self.retractions += 1;
                }
                if self.pibt.mode(agv) == Mode::Extended {
                    let head = self.pibt.head(agv).map(|v| self.roadmap.position(v));
                    if head.is_some_and(|h| {
                        state.pose.position.distance(h) > self.cfg.contract_radius_m
                    }) {
                        continue;
                    }
                }
                self.pibt.activate(agv)?;
            }
        }
        Ok(())
    }

    /// The free vertex nearest to `position` among the vertex nearest to
    /// it through free cells and those up to four edges from that one (ties
    /// to the lower vertex); `None` when all are taken.
    fn free_vertex_near(&self, position: DVec2) -> Option<Vertex> {
        let cell = self.roadmap.cell_of(position)?;
        let v = self.roadmap.nearest(cell)?;
        let graph = self.roadmap.graph();
        let mut seen = vec![v];
        let mut frontier = vec![v];
        for _ in 0..4 {
            let mut next = Vec::new();
            for &u in &frontier {
                for &w in graph.neighbours(u) {
                    if !seen.contains(&w) {
                        seen.push(w);
                        next.push(w);
                    }
                }
            }
            frontier = next;
        }
        seen.into_iter()
            .filter(|&u| self.pibt.occupied(u).is_none())
            .map(|u| (self.roadmap.position(u).distance(position), u))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map(|(_, u)| u)
    }

    /// Whether `agv` at `position` is lost: further than the contract radius
    /// plus `lost_m` from its tail (it contracted that far short of it, and
    /// may still be getting there), and, when extended, further than
    /// `lost_m` from its edge as well.
    fn lost(&self, agv: usize, position: DVec2) -> bool {
        let tail = self.roadmap.position(self.pibt.tail(agv));
        let far = position.distance(tail) > self.cfg.contract_radius_m + self.cfg.lost_m;
        far && (self.pibt.mode(agv) != Mode::Extended
            || self.off_edge_m(agv, position) > self.cfg.lost_m)
    }

    /// How far `position` is from the segment from `agv`'s tail to its head
    /// (its tail when it has none).
    fn off_edge_m(&self, agv: usize, position: DVec2) -> f64 {
        let tail = self.roadmap.position(self.pibt.tail(agv));
        let head = self
            .pibt
            .head(agv)
            .map_or(tail, |h| self.roadmap.position(h));
        let edge = head - tail;
        let length2 = edge.length_squared();
        let s = if length2 > 0.0 {
            ((position - tail).dot(edge) / length2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        position.distance(tail + edge * s)
    }

    /// Where `agv`, at `position`, steers: its tail unless it moves to its
    /// head; then the point of the segment from tail to head that lies as
    /// far beyond its own projection as it could go in one Δt and still
    /// stop at the head (docs/model.md §5, "Priority coordination").
    pub(crate) fn target(&self, agv: usize, position: DVec2) -> DVec2 {
        let tail = self.roadmap.position(self.pibt.tail(agv));
        let head = match (self.pibt.mode(agv), self.pibt.head(agv)) {
            (Mode::Extended, Some(head)) => self.roadmap.position(head),
            _ => return tail,
        };
        let (edge, length) = (head - tail, tail.distance(head));
        if length == 0.0 {
            return head;
        }
        let along = ((position - tail).dot(edge) / length).clamp(0.0, length);
        let left = length - along;
        let (a, dt) = (self.cfg.braking_mps2, self.dt_s);
        // The largest v with v·Δt + v²/(2a) ≤ left: one Δt at v, then braking.
        let v = a * (-dt + (dt * dt + 2.0 * left / a).sqrt());
        tail + edge * ((along + (v * dt).min(left)) / length)
    }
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

/// Guidance to `goal` on the roadmap: each move costs its length in mm,
/// times the off-route factor unless both ends lie on the plan's route (the
/// vertices nearest to its cells, their neighbours and the goal), times the
/// against-lane factor against its lane.
fn route_guidance(
    roadmap: &Roadmap,
    on_route: &mut [bool],
    cfg: &PriorityConfig,
    goal: Vertex,
    plan: Option<&Trajectory>,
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
    guidance_to(roadmap.graph(), goal, |a, b| {
        let mut factor = 1.0;
        if !(on_route[a as usize] && on_route[b as usize]) {
            factor *= cfg.off_route_factor;
        }
        if against_lane(roadmap, a, b) {
            factor *= cfg.against_lane_factor;
        }
        // At most 10^6 x a few metres in millimetres: within u32.
        (f64::from(roadmap.cost_mm(a, b)) * factor).round() as u32
    })
    // The goal is a vertex of the roadmap, so no error is possible.
    .unwrap_or_else(|_| vec![lifelong::UNREACHABLE; roadmap.graph().len()])
}
