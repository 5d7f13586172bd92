//! Causal-PIBT, the time-independent PIBT (Okumura, Tamura and Défago,
//! "Time-Independent Planning for Multiple Moving Agents", AAAI 2021; the
//! reference code is Kei18/time-independent-planning's `causal_pibt.cpp`).
//!
//! No clock: agents are activated one at a time, in any order and at any
//! rate, and each activation applies one rule to the activated agent (and
//! the agents it interacts with). An agent is *contracted* (at its tail),
//! *requesting* (at its tail, wanting a neighbour, its head) or *extended*
//! (moving from tail to head and occupying both). It becomes extended only
//! when nobody occupies its head (no agent's tail, no extended agent's head)
//! and it has the highest priority of the agents requesting that head; the
//! next activation of an extended agent contracts it at its head, releasing
//! its tail. An agent whose tail is requested by an agent of higher priority
//! inherits that priority, with the vertices the inheritance chain has used
//! (S) and the candidates it has left (C); a child that runs out of
//! candidates sends its requesting parent back to contracted with the used
//! vertices added to the parent's S, so the parent tries another candidate
//! (backtracking across activations). docs/model.md §5, "Priority
//! coordination", states the guarantee and its conditions.
//!
//! One departure from the reference code: a released child (its parent
//! extended, inherited elsewhere or gave up) acts again with its own
//! priority. The reference keeps the inherited one, and the property tests
//! found a fixed point of that rule on a 37-vertex lattice with 32 agents:
//! a cycle of requesting agents, all with one root's old priority, each
//! waiting for the next's tail, none allowed to inherit from an equal.
//!
//! Every rule is local and runs in a loop over the agents: no recursion, no
//! randomness, no global state; the same activations give the same states.

use crate::graph::{Graph, Vertex};
use std::cmp::{Ordering, Reverse};
use thiserror::Error;

const NONE: u32 = u32::MAX;

/// The mode of an agent in the time-independent model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// At its tail.
    Contracted,
    /// At its tail, wanting its head (a neighbour).
    Requesting,
    /// Moving from its tail to its head, occupying both.
    Extended,
}

/// Why a fleet cannot be built, an agent activated or a goal set.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum CausalError {
    #[error("{starts} starts, {goals} goals and {guidance} guidances: one each per agent")]
    CountMismatch {
        starts: usize,
        goals: usize,
        guidance: usize,
    },
    #[error("{agents} agents on {vertices} vertices: there must be fewer agents than vertices")]
    TooManyAgents { agents: usize, vertices: usize },
    #[error("agent {agent} names vertex {vertex}, which is not a vertex of the graph")]
    NoSuchVertex { agent: usize, vertex: Vertex },
    #[error("agents {first} and {second} both start on vertex {vertex}")]
    SharedStart {
        first: usize,
        second: usize,
        vertex: Vertex,
    },
    #[error("agents {first} and {second} both have goal {vertex}")]
    SharedGoal {
        first: usize,
        second: usize,
        vertex: Vertex,
    },
    #[error(
        "agent {agent}'s guidance has {len} values for {vertices} vertices, or not 0 at its goal"
    )]
    BadGuidance {
        agent: usize,
        len: usize,
        vertices: usize,
    },
    #[error("vertex {vertex} is not a vertex of the graph, which has {vertices}")]
    NotAVertex { vertex: Vertex, vertices: usize },
    #[error("{len} positions for {vertices} vertices: one each")]
    BadPositions { len: usize, vertices: usize },
    #[error("there is no agent {agent}; the fleet has {agents}")]
    NoSuchAgent { agent: usize, agents: usize },
}

/// An agent's priority, higher wins: an agent with a goal to reach beats
/// one at its goal, then fewer goals reached beats more, then the larger id
/// (the reference's `Prio`, without its MAPF-plan term).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Priority {
    has_goal: bool,
    reached: u64,
    id: usize,
}

impl Ord for Priority {
    fn cmp(&self, other: &Self) -> Ordering {
        self.has_goal
            .cmp(&other.has_goal)
            .then(other.reached.cmp(&self.reached))
            .then(self.id.cmp(&other.id))
    }
}

impl PartialOrd for Priority {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Which rules apply; all of them outside this module's tests, which switch
/// one off to show that the property tests catch the mutant.
#[derive(Clone, Copy, Debug)]
struct Rules {
    inheritance: bool,
    occupancy: bool,
}

const ALL_RULES: Rules = Rules {
    inheritance: true,
    occupancy: true,
};

#[derive(Clone, Debug)]
struct Agent {
    mode: Mode,
    tail: Vertex,
    /// NONE when contracted.
    head: Vertex,
    goal: Vertex,
    guidance: Vec<u64>,
    /// Its own priority (the reference's `pori`).
    own: Priority,
    /// The priority it acts with, its own or inherited (`ptmp`).
    acting: Priority,
    /// Itself when it inherits from nobody.
    parent: usize,
    children: Vec<usize>,
    /// S: the vertices the inheritance chain has used.
    used: Vec<Vertex>,
    /// C: the candidates left.
    candidates: Vec<Vertex>,
    /// The tail before the last move, NONE before the first.
    previous: Vertex,
}

/// The state of a fleet under Causal-PIBT: every agent's mode, tail, head,
/// goal, priority, inheritance tree, S and C, and which agent occupies each
/// vertex.
#[derive(Clone, Debug)]
pub struct CausalPibt<'g> {
    graph: &'g Graph,
    agents: Vec<Agent>,
    /// Per vertex, the agent whose tail it is or whose extended head it is.
    occupant: Vec<u32>,
    /// Per vertex, whether the caller holds it ([`CausalPibt::hold`]).
    held: Vec<bool>,
    rules: Rules,
    /// Where each vertex lies, when the graph is drawn in the plane: ties of
    /// guidance then go to the move that turns least.
    positions: Option<Vec<[f64; 2]>>,
}

impl<'g> CausalPibt<'g> {
    /// A contracted fleet at `starts` (distinct), bound for `goals`
    /// (distinct), agent a descending `guidance[a]` (one value per vertex,
    /// lower first, 0 at its goal: `guidance::distances_to` or
    /// `guidance_to`). Fewer agents than vertices, as the guarantee asks.
    pub fn new(
        graph: &'g Graph,
        starts: &[Vertex],
        goals: &[Vertex],
        guidance: Vec<Vec<u64>>,
    ) -> Result<Self, CausalError> {
        let n = starts.len();
        if goals.len() != n || guidance.len() != n {
            return Err(CausalError::CountMismatch {
                starts: n,
                goals: goals.len(),
                guidance: guidance.len(),
            });
        }
        if n >= graph.len() {
            return Err(CausalError::TooManyAgents {
                agents: n,
                vertices: graph.len(),
            });
        }
        let mut occupant = vec![NONE; graph.len()];
        let mut goal_of = vec![NONE; graph.len()];
        for (agent, ((&start, &goal), h)) in starts.iter().zip(goals).zip(&guidance).enumerate() {
            for v in [start, goal] {
                if v as usize >= graph.len() {
                    return Err(CausalError::NoSuchVertex { agent, vertex: v });
                }
            }
            check_guidance(graph, agent, goal, h)?;
            claim(&mut occupant, start, agent, |first, second, vertex| {
                CausalError::SharedStart {
                    first,
                    second,
                    vertex,
                }
            })?;
            claim(&mut goal_of, goal, agent, |first, second, vertex| {
                CausalError::SharedGoal {
                    first,
                    second,
                    vertex,
                }
            })?;
        }
        let agents = starts
            .iter()
            .zip(goals)
            .zip(guidance)
            .enumerate()
            .map(|(id, ((&tail, &goal), guidance))| {
                let own = Priority {
                    has_goal: tail != goal,
                    reached: 0,
                    id,
                };
                Agent {
                    mode: Mode::Contracted,
                    tail,
                    head: NONE,
                    goal,
                    guidance,
                    own,
                    acting: own,
                    parent: id,
                    children: Vec::new(),
                    used: Vec::new(),
                    candidates: Vec::new(),
                    previous: NONE,
                }
            })
            .collect();
        let mut fleet = Self {
            graph,
            agents,
            occupant,
            held: vec![false; graph.len()],
            rules: ALL_RULES,
            positions: None,
        };
        for a in 0..n {
            fleet.reset(a);
        }
        Ok(fleet)
    }

    /// The same fleet on a graph drawn in the plane, vertex v at
    /// `positions[v]`: among candidates of equal guidance an agent takes the
    /// one that turns least from its last move, before the other ties
    /// (docs/model.md §5, "Priority coordination"). A unicycle that goes
    /// straight on keeps its speed; on a lattice, equal guidance is the rule
    /// (every staircase is a shortest path). Refused unless there is one
    /// position per vertex.
    pub fn with_positions(mut self, positions: Vec<[f64; 2]>) -> Result<Self, CausalError> {
        if positions.len() != self.graph.len() {
            return Err(CausalError::BadPositions {
                len: positions.len(),
                vertices: self.graph.len(),
            });
        }
        self.positions = Some(positions);
        Ok(self)
    }

    /// The number of agents.
    pub fn len(&self) -> usize {
        self.agents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// Agent `agent`'s mode (panics, like a slice, if there is no such agent).
    pub fn mode(&self, agent: usize) -> Mode {
        self.agents[agent].mode
    }

    /// The vertex the agent stands on.
    pub fn tail(&self, agent: usize) -> Vertex {
        self.agents[agent].tail
    }

    /// The neighbour the agent requests or moves to; `None` when contracted.
    pub fn head(&self, agent: usize) -> Option<Vertex> {
        let head = self.agents[agent].head;
        (head != NONE).then_some(head)
    }

    pub fn goal(&self, agent: usize) -> Vertex {
        self.agents[agent].goal
    }

    /// How many goals the agent has reached (contracted at while bound for).
    pub fn reached(&self, agent: usize) -> u64 {
        self.agents[agent].own.reached
    }

    /// The agent whose tail `vertex` is or whose extended head it is; `None`
    /// for a free vertex or one that is not in the graph.
    pub fn occupied(&self, vertex: Vertex) -> Option<usize> {
        match self.occupant.get(vertex as usize) {
            Some(&a) if a != NONE => Some(a as usize),
            _ => None,
        }
    }

    /// Holds (or releases) `vertex` for the caller: while held, no agent
    /// extends into it, and agents rank it as an occupied vertex. For a
    /// caller whose robots lag behind their agents: a robot still on its way
    /// to (or not yet clear of) a vertex its agent has left keeps it held
    /// (docs/model.md §5, "The fleet under priority coordination",
    /// "Lookahead"). Safety holds as long as a vertex is held only by the
    /// caller of the agent that last occupied it, from the moment that agent
    /// leaves it; reachability is unchanged once every hold is released,
    /// which a caller whose robots always reach their agents' vertices does
    /// in finite time. Refused for a vertex not in the graph.
    pub fn hold(&mut self, vertex: Vertex, held: bool) -> Result<(), CausalError> {
        match self.held.get_mut(vertex as usize) {
            Some(slot) => {
                *slot = held;
                Ok(())
            }
            None => Err(CausalError::NotAVertex {
                vertex,
                vertices: self.graph.len(),
            }),
        }
    }

    /// Whether the caller holds `vertex` ([`CausalPibt::hold`]).
    pub fn is_held(&self, vertex: Vertex) -> bool {
        self.held.get(vertex as usize).copied().unwrap_or(false)
    }

    /// Gives the agent a new goal and its guidance, for lifelong use (when
    /// it has reached its goal). Its priority becomes that of an agent with
    /// a goal to reach (or not, if it stands on the goal), its count of
    /// reached goals kept, as the reference recomputes it; a contracted
    /// agent that inherits from nobody and passes on to nobody acts with it
    /// at once (its S and C start afresh), any other agent from its next
    /// reset. The goal must not be another agent's.
    pub fn set_goal(
        &mut self,
        agent: usize,
        goal: Vertex,
        guidance: Vec<u64>,
    ) -> Result<(), CausalError> {
        self.check_agent(agent)?;
        if goal as usize >= self.graph.len() {
            return Err(CausalError::NoSuchVertex {
                agent,
                vertex: goal,
            });
        }
        check_guidance(self.graph, agent, goal, &guidance)?;
        if let Some(other) = (0..self.len()).find(|&b| b != agent && self.agents[b].goal == goal) {
            return Err(CausalError::SharedGoal {
                first: other.min(agent),
                second: other.max(agent),
                vertex: goal,
            });
        }
        let me = &mut self.agents[agent];
        me.goal = goal;
        me.guidance = guidance;
        me.own.has_goal = me.tail != goal;
        if me.mode == Mode::Contracted && me.parent == agent && me.children.is_empty() {
            self.reset(agent);
        }
        Ok(())
    }

    /// Steers the agent by `guidance`, 0 at `via`, instead of its goal's
    /// until called again: a waypoint of the caller's on the way to the goal
    /// (a robot that dwells where its plan does). The goal stays, and with
    /// it the agent's priority and the rule of distinct goals; the agent
    /// stays at `via` as at a goal. Reachability asks the caller to give
    /// the goal's guidance back in finite time (`via` the goal).
    pub fn set_guidance(
        &mut self,
        agent: usize,
        via: Vertex,
        guidance: Vec<u64>,
    ) -> Result<(), CausalError> {
        self.check_agent(agent)?;
        if via as usize >= self.graph.len() {
            return Err(CausalError::NoSuchVertex { agent, vertex: via });
        }
        check_guidance(self.graph, agent, via, &guidance)?;
        self.agents[agent].guidance = guidance;
        Ok(())
    }

    /// Whether another agent waits on `agent`: one requests its tail, or
    /// it acts for one (it has inherited a priority). A caller that leaves
    /// an agent unactivated for a while (a robot dwelling where its plan
    /// does) activates it while this holds, or the asker waits on it. Panics,
    /// like a slice, if there is no such agent.
    pub fn is_asked(&self, agent: usize) -> bool {
        let me = &self.agents[agent];
        me.parent != agent || self.best_requester(me.tail).is_some()
    }

    /// One activation of `agent`, by the rule of its mode.
    pub fn activate(&mut self, agent: usize) -> Result<(), CausalError> {
        self.check_agent(agent)?;
        match self.agents[agent].mode {
            Mode::Contracted => self.act_contracted(agent),
            Mode::Requesting => self.act_requesting(agent),
            Mode::Extended => self.act_extended(agent),
        }
        Ok(())
    }

    /// Takes an extended agent back to contracted at its tail, releasing its
    /// head; returns whether it was extended. Not a rule of Causal-PIBT: for
    /// a caller whose agent cannot get to its head (a robot pushed off its
    /// edge), so that the agents waiting for that head need not wait for
    /// ever. Safety holds as for every rule (the head is released, the tail
    /// kept); reachability is not proven with retractions.
    pub fn retract(&mut self, agent: usize) -> Result<bool, CausalError> {
        self.check_agent(agent)?;
        let me = &mut self.agents[agent];
        if me.mode != Mode::Extended {
            return Ok(false);
        }
        // An extended agent is a root without children (it became one on
        // extending), so no inheritance tree changes.
        if self.occupant[me.head as usize] == agent as u32 {
            self.occupant[me.head as usize] = NONE;
        }
        me.head = NONE;
        me.mode = Mode::Contracted;
        self.reset(agent);
        Ok(true)
    }

    /// Moves a contracted or requesting agent to the free vertex `vertex`
    /// (no agent's tail, no extended head, not held), contracted, with its own
    /// priority: for a caller whose robot is no longer at its tail. It leaves
    /// its inheritance tree (its children act with their own priorities
    /// again, its parent loses a child) and frees its old tail. Returns
    /// whether it moved: not when it is extended or the vertex is occupied.
    /// Safety holds; reachability is not proven with relocations.
    pub fn relocate(&mut self, agent: usize, vertex: Vertex) -> Result<bool, CausalError> {
        self.check_agent(agent)?;
        if vertex as usize >= self.graph.len() {
            return Err(CausalError::NoSuchVertex { agent, vertex });
        }
        if self.agents[agent].mode == Mode::Extended
            || self.occupant[vertex as usize] != NONE
            || self.held[vertex as usize]
        {
            return Ok(false);
        }
        self.release_children(agent);
        let parent = self.agents[agent].parent;
        if parent != agent {
            self.agents[parent].children.retain(|&c| c != agent);
        }
        let me = &mut self.agents[agent];
        if self.occupant[me.tail as usize] == agent as u32 {
            self.occupant[me.tail as usize] = NONE;
        }
        self.occupant[vertex as usize] = agent as u32;
        me.parent = agent;
        me.tail = vertex;
        me.head = NONE;
        me.previous = NONE;
        me.mode = Mode::Contracted;
        me.own.has_goal = me.tail != me.goal;
        self.reset(agent);
        Ok(true)
    }

    fn check_agent(&self, agent: usize) -> Result<(), CausalError> {
        if agent < self.len() {
            Ok(())
        } else {
            Err(CausalError::NoSuchAgent {
                agent,
                agents: self.len(),
            })
        }
    }

    /// Contracted: inherit if asked to, then request the best candidate
    /// left, stay (and start afresh) if that is the tail, or, with no
    /// candidate left, send the requesting parent back to try another.
    fn act_contracted(&mut self, a: usize) {
        if self.agents[a].candidates.is_empty() && self.agents[a].parent == a {
            self.release_children(a);
            self.reset(a);
        }
        self.inherit(a);
        let tail = self.agents[a].tail;
        if self.agents[a].candidates.is_empty() {
            let p = self.agents[a].parent;
            if p != a && self.agents[p].mode == Mode::Requesting && self.agents[p].head == tail {
                let mut used = self.agents[p].used.clone();
                union(&mut used, &self.agents[a].used);
                let parent = &mut self.agents[p];
                parent.candidates.retain(|v| !used.contains(v));
                parent.used = used;
                parent.head = NONE;
                parent.mode = Mode::Contracted;
            }
            return;
        }
        let u = self.next_vertex(a);
        if u == tail {
            self.release_children(a);
            self.reset(a);
            return;
        }
        let me = &mut self.agents[a];
        me.candidates.retain(|&v| v != u);
        union(&mut me.used, &[u, tail]);
        me.head = u;
        me.mode = Mode::Requesting;
    }

    /// Requesting: inherit if asked to; give up a head the parent's chain
    /// has used; otherwise, once the head is free, the requester of highest
    /// priority extends and the others go back to contracted.
    fn act_requesting(&mut self, a: usize) {
        self.inherit(a);
        let p = self.agents[a].parent;
        let head = self.agents[a].head;
        if p != a && self.agents[p].used.contains(&head) {
            self.agents[a].head = NONE;
            self.agents[a].mode = Mode::Contracted;
            return;
        }
        if self.rules.occupancy
            && (self.occupant[head as usize] != NONE || self.held[head as usize])
        {
            return;
        }
        let Some(winner) = self.best_requester(head) else {
            return;
        };
        for b in 0..self.len() {
            let other = &mut self.agents[b];
            if b != winner && other.mode == Mode::Requesting && other.head == head {
                other.head = NONE;
                other.mode = Mode::Contracted;
            }
        }
        if winner != a {
            return;
        }
        if p != a {
            self.agents[p].children.retain(|&c| c != a);
        }
        self.agents[a].parent = a;
        self.release_children(a);
        self.agents[a].mode = Mode::Extended;
        self.occupant[head as usize] = a as u32;
    }

    /// Extended: contract at the head, releasing the tail; count a goal
    /// reached and recompute whether a goal is left to reach.
    fn act_extended(&mut self, a: usize) {
        let me = &mut self.agents[a];
        if self.occupant[me.tail as usize] == a as u32 {
            self.occupant[me.tail as usize] = NONE;
        }
        me.previous = me.tail;
        me.tail = me.head;
        me.head = NONE;
        me.mode = Mode::Contracted;
        if me.own.has_goal && me.tail == me.goal {
            me.own.reached += 1;
        }
        me.own.has_goal = me.tail != me.goal;
        self.reset(a);
    }

    /// Priority inheritance: the agent of highest priority requesting a's
    /// tail, if higher than a's, becomes a's parent; a takes its priority
    /// and its S (with a's own head if requesting) and keeps as candidates
    /// the neighbours not in S.
    fn inherit(&mut self, a: usize) {
        if !self.rules.inheritance {
            return;
        }
        let Some(k) = self.best_requester(self.agents[a].tail) else {
            return;
        };
        if self.agents[k].acting <= self.agents[a].acting {
            return;
        }
        self.release_children(a);
        let old = self.agents[a].parent;
        if old != a {
            self.agents[old].children.retain(|&c| c != a);
        }
        self.agents[k].children.push(a);
        let (acting, mut used) = (self.agents[k].acting, self.agents[k].used.clone());
        let me = &mut self.agents[a];
        if me.mode == Mode::Requesting {
            union(&mut used, &[me.head]);
        }
        me.parent = k;
        me.acting = acting;
        me.candidates = self
            .graph
            .neighbours(me.tail)
            .iter()
            .copied()
            .filter(|v| !used.contains(v))
            .collect();
        me.used = used;
    }

    /// The requester of `v` of highest acting priority (the first of equals,
    /// which only agents of one inheritance tree can be).
    fn best_requester(&self, v: Vertex) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (b, other) in self.agents.iter().enumerate() {
            if other.mode == Mode::Requesting && other.head == v {
                match best {
                    Some(x) if self.agents[x].acting >= other.acting => {}
                    _ => best = Some(b),
                }
            }
        }
        best
    }

    /// Every child of a is its own root again, with its own priority (the
    /// departure from the reference code that the module's doc explains).
    fn release_children(&mut self, a: usize) {
        for c in std::mem::take(&mut self.agents[a].children) {
            let child = &mut self.agents[c];
            child.parent = c;
            child.acting = child.own;
        }
    }

    /// Back to its own priority, S empty, every neighbour and the tail a
    /// candidate.
    fn reset(&mut self, a: usize) {
        let me = &mut self.agents[a];
        me.used.clear();
        me.candidates.clear();
        me.candidates
            .extend_from_slice(self.graph.neighbours(me.tail));
        me.candidates.push(me.tail);
        me.acting = me.own;
    }

    /// How much the move from `tail` to `to` turns from the move from
    /// `previous` to `tail`: 1000·(1 − cos) rounded, 0 straight on, for a
    /// stay, without positions or before a first move.
    fn turn(&self, previous: Vertex, tail: Vertex, to: Vertex) -> u32 {
        let Some(p) = &self.positions else {
            return 0;
        };
        if previous == NONE || to == tail {
            return 0;
        }
        let [a, b, c] = [previous, tail, to].map(|v| p[v as usize]);
        let (d1, d2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let norms = (d1[0].hypot(d1[1])) * (d2[0].hypot(d2[1]));
        if norms == 0.0 {
            return 0;
        }
        let cos = ((d1[0] * d2[0] + d1[1] * d2[1]) / norms).clamp(-1.0, 1.0);
        (1000.0 * (1.0 - cos)).round() as u32
    }

    /// The candidate to request: the tail if it is a candidate and the goal;
    /// otherwise the lowest guidance, then (on a graph with positions) the
    /// least turn, then a free vertex before an occupied one, then the larger
    /// degree, then the lower vertex (where the reference draws at random).
    /// Called with candidates left.
    fn next_vertex(&self, a: usize) -> Vertex {
        let me = &self.agents[a];
        if me.tail == me.goal && me.candidates.contains(&me.tail) {
            return me.tail;
        }
        me.candidates
            .iter()
            .copied()
            .min_by_key(|&v| {
                (
                    me.guidance[v as usize],
                    self.turn(me.previous, me.tail, v),
                    self.occupant[v as usize] != NONE || self.held[v as usize],
                    Reverse(self.graph.neighbours(v).len()),
                    v,
                )
            })
            .unwrap_or(me.tail)
    }
}

fn check_guidance(graph: &Graph, agent: usize, goal: Vertex, h: &[u64]) -> Result<(), CausalError> {
    if h.len() == graph.len() && h[goal as usize] == 0 {
        Ok(())
    } else {
        Err(CausalError::BadGuidance {
            agent,
            len: h.len(),
            vertices: graph.len(),
        })
    }
}

/// Marks `vertex` as `agent`'s in `owner`, or names the agent that has it
/// in the error `shared(first, second, vertex)`.
fn claim(
    owner: &mut [u32],
    vertex: Vertex,
    agent: usize,
    shared: impl FnOnce(usize, usize, Vertex) -> CausalError,
) -> Result<(), CausalError> {
    let slot = &mut owner[vertex as usize];
    if *slot != NONE {
        return Err(shared(*slot as usize, agent, vertex));
    }
    *slot = agent as u32;
    Ok(())
}

/// `set` ∪= `more`, keeping `set`'s order and adding in `more`'s.
fn union(set: &mut Vec<Vertex>, more: &[Vertex]) {
    for &v in more {
        if !set.contains(&v) {
            set.push(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::distances_to;

    /// A ring of 4: 0 - 1 - 2 - 3 - 0.
    fn ring() -> Graph {
        Graph::from_adjacency(&[vec![1, 3], vec![0, 2], vec![1, 3], vec![2, 0]]).unwrap()
    }

    fn fleet<'g>(g: &'g Graph, starts: &[Vertex], goals: &[Vertex]) -> CausalPibt<'g> {
        let h = goals.iter().map(|&v| distances_to(g, v).unwrap()).collect();
        CausalPibt::new(g, starts, goals, h).unwrap()
    }

    /// A vertex the caller holds is not entered, however often the agent
    /// bound for it is activated, and is entered once released.
    #[test]
    fn a_held_vertex_is_entered_only_once_released() {
        let g = ring();
        let mut f = fleet(&g, &[0], &[1]);
        f.hold(1, true).unwrap();
        assert!(f.is_held(1));
        for _ in 0..10 {
            f.activate(0).unwrap();
            assert_eq!(f.tail(0), 0);
            assert_ne!(f.mode(0), Mode::Extended);
        }
        f.hold(1, false).unwrap();
        f.activate(0).unwrap();
        assert_eq!(f.mode(0), Mode::Extended);
        f.activate(0).unwrap();
        assert_eq!((f.tail(0), f.mode(0)), (1, Mode::Contracted));
        assert_eq!(
            f.hold(4, true),
            Err(CausalError::NotAVertex {
                vertex: 4,
                vertices: 4
            })
        );
    }

    /// A waypoint's guidance steers an agent there and keeps it there, its
    /// goal unchanged; the goal's guidance back takes it on. A guidance
    /// not 0 at its waypoint is refused.
    #[test]
    fn a_waypoint_steers_the_agent_and_its_goal_stays() {
        let g = ring();
        let mut f = fleet(&g, &[0], &[2]);
        let via = distances_to(&g, 3).unwrap();
        assert!(matches!(
            f.set_guidance(0, 1, via.clone()),
            Err(CausalError::BadGuidance { .. })
        ));
        f.set_guidance(0, 3, via).unwrap();
        for _ in 0..12 {
            f.activate(0).unwrap();
        }
        // Its own ranking would take 0 -> 1 -> 2 (ties by the lower vertex).
        assert_eq!((f.tail(0), f.mode(0), f.goal(0)), (3, Mode::Contracted, 2));
        assert_eq!(f.reached(0), 0);
        f.set_guidance(0, 2, distances_to(&g, 2).unwrap()).unwrap();
        assert!(settle(&g, &mut f, &[2], 10));
        assert_eq!(f.reached(0), 1);
    }

    /// An agent is asked while another requests its tail, and while it acts
    /// for one it inherited from; not otherwise.
    #[test]
    fn an_agent_is_asked_while_another_requests_its_tail() {
        let g = ring();
        // Agents 1 and 2 stand at their goals 1 and 3; agent 0 must pass
        // one of them to reach 2, and asks the lower.
        let mut f = fleet(&g, &[0, 1, 3], &[2, 1, 3]);
        assert!((0..3).all(|a| !f.is_asked(a)));
        f.activate(0).unwrap();
        assert_eq!((f.mode(0), f.head(0)), (Mode::Requesting, Some(1)));
        assert!(f.is_asked(1) && !f.is_asked(0) && !f.is_asked(2));
        f.activate(1).unwrap();
        // Agent 1 inherits: it acts for agent 0 now, and requests on.
        assert!(f.is_asked(1));
        assert_eq!(f.mode(1), Mode::Requesting);
    }

    /// Whether two agents hold one vertex (tails and extended heads).
    fn collides(g: &Graph, f: &CausalPibt) -> bool {
        let mut held = vec![false; g.len()];
        (0..f.len()).any(|a| {
            let head = (f.mode(a) == Mode::Extended).then(|| f.head(a)).flatten();
            [Some(f.tail(a)), head]
                .into_iter()
                .flatten()
                .any(|v| std::mem::replace(&mut held[v as usize], true))
        })
    }

    /// Round-robin activations until every agent is contracted at its goal
    /// (or `limit` rounds); whether they got there.
    fn settle(g: &Graph, f: &mut CausalPibt, goals: &[Vertex], limit: usize) -> bool {
        for _ in 0..limit {
            for a in 0..f.len() {
                f.activate(a).unwrap();
                assert!(!collides(g, f));
            }
            if (0..f.len()).all(|a| f.mode(a) == Mode::Contracted && f.tail(a) == goals[a]) {
                return true;
            }
        }
        false
    }

    #[test]
    fn one_move_takes_three_activations_and_releases_the_tail() {
        let g = ring();
        let mut f = fleet(&g, &[0], &[1]);
        f.activate(0).unwrap();
        assert_eq!((f.mode(0), f.head(0)), (Mode::Requesting, Some(1)));
        assert_eq!(f.occupied(1), None);
        f.activate(0).unwrap();
        assert_eq!(f.mode(0), Mode::Extended);
        assert_eq!((f.occupied(0), f.occupied(1)), (Some(0), Some(0)));
        f.activate(0).unwrap();
        assert_eq!(
            (f.mode(0), f.tail(0), f.head(0)),
            (Mode::Contracted, 1, None)
        );
        assert_eq!((f.occupied(0), f.reached(0)), (None, 1));
        // At its goal it stays.
        f.activate(0).unwrap();
        assert_eq!((f.mode(0), f.tail(0)), (Mode::Contracted, 1));
    }

    /// Round-robin activations for `rounds` rounds; whether agent 0 ever
    /// got to its goal.
    fn first_arrives(g: &Graph, f: &mut CausalPibt, rounds: usize) -> bool {
        for _ in 0..rounds {
            for a in 0..f.len() {
                f.activate(a).unwrap();
                assert!(!collides(g, f));
            }
            if f.reached(0) > 0 {
                return true;
            }
        }
        false
    }

    #[test]
    fn an_agent_at_its_goal_inherits_and_makes_room() {
        // Agent 0 must pass 1 or 3, where agents 1 and 2 sit on their goals.
        // (All three cannot stand on their goals at once: on a ring their
        // cyclic order never changes.)
        let g = ring();
        let mut f = fleet(&g, &[0, 1, 3], &[2, 1, 3]);
        assert!(first_arrives(&g, &mut f, 100));
    }

    #[test]
    fn without_inheritance_the_agents_on_their_goals_block_for_ever() {
        // The mutant that never passes priorities on: agent 0 requests an
        // occupied vertex whose agent has no reason to leave.
        let g = ring();
        let mut f = fleet(&g, &[0, 1, 3], &[2, 1, 3]);
        f.rules.inheritance = false;
        assert!(!first_arrives(&g, &mut f, 10_000));
    }

    #[test]
    fn without_the_occupancy_check_agents_collide() {
        // The mutant that extends into an occupied head.
        let g = ring();
        let mut f = fleet(&g, &[0, 1, 3], &[2, 1, 3]);
        f.rules.occupancy = false;
        let collided = (0..100).any(|k| {
            f.activate(k % 3).unwrap();
            collides(&g, &f)
        });
        assert!(collided);
    }

    #[test]
    fn a_new_goal_sends_an_arrived_agent_on() {
        let g = ring();
        let mut f = fleet(&g, &[0], &[1]);
        assert!(settle(&g, &mut f, &[1], 10));
        f.set_goal(0, 3, distances_to(&g, 3).unwrap()).unwrap();
        assert!(settle(&g, &mut f, &[3], 10));
        assert_eq!(f.reached(0), 2);
    }

    #[test]
    fn a_retracted_agent_is_back_at_its_tail_and_its_head_is_free() {
        let g = ring();
        let mut f = fleet(&g, &[0], &[1]);
        assert_eq!(f.retract(0), Ok(false));
        f.activate(0).unwrap();
        f.activate(0).unwrap();
        assert_eq!(f.mode(0), Mode::Extended);
        assert_eq!(f.retract(0), Ok(true));
        assert_eq!(
            (f.mode(0), f.tail(0), f.head(0)),
            (Mode::Contracted, 0, None)
        );
        assert_eq!((f.occupied(0), f.occupied(1)), (Some(0), None));
        // It goes on as before.
        assert!(settle(&g, &mut f, &[1], 10));
    }

    #[test]
    fn a_relocated_agent_leaves_its_tail_and_its_tree() {
        let g = ring();
        // Agent 1 requests 0, where agent 0 stands: 0 inherits from it.
        let mut f = fleet(&g, &[0, 1], &[2, 0]);
        f.activate(1).unwrap();
        assert_eq!(f.head(1), Some(0));
        f.activate(0).unwrap();
        assert_eq!(f.relocate(0, 1), Ok(false), "occupied");
        assert_eq!(f.relocate(0, 3), Ok(true));
        assert_eq!(
            (f.tail(0), f.mode(0), f.occupied(0), f.occupied(3)),
            (3, Mode::Contracted, None, Some(0))
        );
        // The parent can now take the freed vertex.
        f.activate(1).unwrap();
        assert_eq!(f.mode(1), Mode::Extended);
        assert!(matches!(
            f.relocate(0, 9),
            Err(CausalError::NoSuchVertex { .. })
        ));
        assert!(settle(&g, &mut f, &[2, 0], 50));
    }

    #[test]
    fn ties_of_guidance_go_to_the_least_turn() {
        // A 3 x 3 lattice, 4-connected; agent 0 comes from (0,0) to (1,0)
        // bound for (2,2): (2,0) straight on and (1,1) turning have equal
        // guidance.
        let (g, cells) = Graph::grid4(3, 3, |_, _| true);
        let at = |i, j| cells.iter().position(|&c| c == (i, j)).unwrap() as Vertex;
        let positions = cells
            .iter()
            .map(|&(i, j)| [f64::from(i), f64::from(j)])
            .collect();
        let h = vec![distances_to(&g, at(2, 2)).unwrap()];
        let mut f = CausalPibt::new(&g, &[at(0, 0)], &[at(2, 2)], h)
            .unwrap()
            .with_positions(positions)
            .unwrap();
        for _ in 0..3 {
            f.activate(0).unwrap();
        }
        // Without a last move, the lower vertex wins the tie: (1,0).
        assert_eq!(f.tail(0), at(1, 0));
        f.activate(0).unwrap();
        assert_eq!(f.head(0), Some(at(2, 0)));
        assert!(matches!(
            fleet(&g, &[0], &[1]).with_positions(vec![[0.0, 0.0]]),
            Err(CausalError::BadPositions {
                len: 1,
                vertices: 9
            })
        ));
    }

    #[test]
    fn bad_input_is_refused() {
        let g = ring();
        let h = |v| distances_to(&g, v).unwrap();
        let new =
            |s: &[Vertex], t: &[Vertex], h: Vec<Vec<u64>>| CausalPibt::new(&g, s, t, h).map(|_| ());
        assert_eq!(
            new(&[0, 0], &[1, 2], vec![h(1), h(2)]),
            Err(CausalError::SharedStart {
                first: 0,
                second: 1,
                vertex: 0
            })
        );
        assert_eq!(
            new(&[0, 1], &[2, 2], vec![h(2), h(2)]),
            Err(CausalError::SharedGoal {
                first: 0,
                second: 1,
                vertex: 2
            })
        );
        assert_eq!(
            new(&[0, 9], &[1, 2], vec![h(1), h(2)]),
            Err(CausalError::NoSuchVertex {
                agent: 1,
                vertex: 9
            })
        );
        assert_eq!(
            new(&[0], &[1], vec![h(2)]),
            Err(CausalError::BadGuidance {
                agent: 0,
                len: 4,
                vertices: 4
            })
        );
        assert!(matches!(
            new(&[0, 1, 2, 3], &[0, 1, 2, 3], (0..4).map(h).collect()),
            Err(CausalError::TooManyAgents { .. })
        ));
        assert!(matches!(
            new(&[0], &[1, 2], vec![h(1)]),
            Err(CausalError::CountMismatch { .. })
        ));
        let mut f = fleet(&g, &[0, 2], &[1, 3]);
        assert_eq!(
            f.activate(2),
            Err(CausalError::NoSuchAgent {
                agent: 2,
                agents: 2
            })
        );
        assert_eq!(
            f.set_goal(0, 3, h(3)),
            Err(CausalError::SharedGoal {
                first: 0,
                second: 1,
                vertex: 3
            })
        );
    }
}
