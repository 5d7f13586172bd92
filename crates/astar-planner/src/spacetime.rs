//! Space-time A*: the benchmark planner against the other agents' holds
//! (docs/model.md §3, "In space-time").
//!
//! A state is (cell, slot): the plan is at the cell in that slot. Each slot
//! makes one of the 8 moves or stays, and slot n may use cell c only when no
//! other agent holds c over slot n's window ([`Conflicts`]). A plan ends at
//! the goal in a slot from which the goal is held by nobody for ever (the
//! last slot's window is open-ended). Plans are ranked by arrival slot, then
//! by Euclidean length, exactly.
//!
//! The search is A* on the pair (arrival, length), compared
//! lexicographically, with the bound (max(n + dg(c), n_goal), L + octile(c)):
//! dg the fewest moves from c to the goal through free cells (a
//! breadth-first search from the goal), n_goal the earliest slot the goal may
//! be the last. No plan through (c, n) arrives earlier than the first
//! component, and one arriving exactly then is no shorter than the second;
//! a move or a stay never lowers the bound (dg drops by at most one per
//! slot, the octile distance obeys the triangle inequality), so the bound is
//! consistent in the lexicographic order and the first final state popped is
//! optimal.

use crate::length::{FIXED_EXACT_MOVES, FIXED_KEY_BITS, fixed_key, float_shorter};
use crate::search::{MOVES, check_on_lattice, free_step};
use crate::{ConfigError, PathLength};
use nav_core::{Cell, Conflicts, GridGeometry, PlanError, PlanningMap};
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

/// How many slots the space-time search looks at: `factor · P₀ + extra_slots`,
/// P₀ the earliest arrival with nobody else about (the fewest moves from start
/// to goal, plus one). Beyond it the plan is
/// [`PlanError::NoConflictFreePlan`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Horizon {
    factor: u32,
    extra_slots: u32,
}

impl Horizon {
    /// 2·P₀ + 64 slots: waiting up to as long again as the trip takes, plus
    /// 45 s at the paper's Δdp, for the others to clear the way.
    pub const DEFAULT: Horizon = Horizon {
        factor: 2,
        extra_slots: 64,
    };

    /// # Errors
    /// [`ConfigError::InvalidHorizon`] for a factor of 0: the horizon must
    /// leave room for the trip itself.
    pub fn new(factor: u32, extra_slots: u32) -> Result<Self, ConfigError> {
        if factor == 0 {
            return Err(ConfigError::InvalidHorizon { factor });
        }
        Ok(Self {
            factor,
            extra_slots,
        })
    }

    pub fn factor(&self) -> u32 {
        self.factor
    }
    pub fn extra_slots(&self) -> u32 {
        self.extra_slots
    }

    /// The horizon in slots for a trip whose earliest arrival alone is `p0`.
    pub fn slots(&self, p0: usize) -> usize {
        p0.saturating_mul(self.factor as usize)
            .saturating_add(self.extra_slots as usize)
    }
}

impl Default for Horizon {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The most (cell, slot) states a search may need: the horizon times the
/// cells connected to the goal. A state costs about 70 bytes at most (node,
/// index entry, open-list entry), so this bounds a search's memory by about
/// 600 MB; the paper's lattice needs a fraction (3832 free cells times a
/// horizon of a few hundred slots), and a real search far fewer.
pub const MAX_STATES: usize = 1 << 23;

/// A conflict-free space-time path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpaceTimePath {
    /// P' cells, one per slot, the start first and the goal last; waits
    /// repeat a cell.
    pub cells: Vec<Cell>,
    /// Its exact length (waits add nothing).
    pub length: PathLength,
    /// States the search expanded: its work.
    pub expanded: usize,
}

const FAR: u32 = u32::MAX;
const NO_PARENT: u32 = u32::MAX;

/// One (cell, slot) state.
#[derive(Clone, Copy)]
struct Node {
    cell: u32,
    slot: u32,
    parent: u32,
    closed: bool,
    length: PathLength,
}

/// A multiplicative hash of the (slot, cell) key: the index is only looked
/// up, never iterated, so its order cannot leak into results.
#[derive(Default)]
struct KeyHash(u64);

impl Hasher for KeyHash {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, key: u64) {
        // Fibonacci hashing; the high bits, which the table uses, mix all of the key.
        self.0 = (self.0 ^ key).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// Per-thread buffers, reused by the thread's next search.
#[derive(Default)]
struct Scratch {
    /// Fewest moves to the goal per cell, [`FAR`] where not reached; all
    /// [`FAR`] between searches.
    to_goal: Vec<u32>,
    queue: Vec<u32>,
    nodes: Vec<Node>,
    index: HashMap<u64, u32, BuildHasherDefault<KeyHash>>,
    heap: BinaryHeap<Reverse<(u128, u32)>>,
    /// Per cell: the search that filled its entry of `free_runs`, and where
    /// its runs start and end there.
    runs_of: Vec<(u32, u32, u32)>,
    /// Free slot runs (first, last) of the cells asked about.
    free_runs: Vec<(u32, u32)>,
    search: u32,
}

impl Scratch {
    fn begin(&mut self, cells: usize) {
        if self.to_goal.len() != cells || self.search == u32::MAX {
            self.to_goal = vec![FAR; cells];
            self.runs_of = vec![(0, 0, 0); cells];
            self.search = 0;
        }
        self.search += 1;
        self.nodes.clear();
        self.index.clear();
        self.heap.clear();
        self.free_runs.clear();
    }

    /// Whether slot `n` may use cell `k`: its free runs over slots
    /// 1..=horizon, found by one safe-interval visit the first time the
    /// search asks about the cell.
    fn is_free(
        &mut self,
        conflicts: &Conflicts,
        geometry: &GridGeometry,
        k: usize,
        n: u32,
        horizon: usize,
    ) -> bool {
        let (search, mut from, mut to) = self.runs_of[k];
        if search != self.search {
            from = self.free_runs.len() as u32;
            let runs = &mut self.free_runs;
            // Every slot of the search is a middle slot: a final slot is
            // checked on its own (`first_final_slot`).
            conflicts.slot_runs(
                geometry.cell(k),
                1,
                horizon,
                usize::MAX,
                &mut |a, b, free| {
                    if free {
                        runs.push((a as u32, b as u32));
                    }
                },
            );
            to = self.free_runs.len() as u32;
            self.runs_of[k] = (self.search, from, to);
        }
        let runs = &self.free_runs[from as usize..to as usize];
        let at = runs.partition_point(|r| r.1 < n);
        at < runs.len() && runs[at].0 <= n
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Open-list key: arrival bound, then length bound, then the octile
/// distance left (among equals the state nearest the goal, so the search
/// dives), each an exact integer (see [`fixed_key`]); the node number, in
/// order of creation, breaks what is left.
fn key(arrival: u32, length: PathLength, left: PathLength) -> u128 {
    u128::from(arrival) << (2 * FIXED_KEY_BITS)
        | u128::from(fixed_key(length)) << FIXED_KEY_BITS
        | u128::from(fixed_key(left))
}

/// The conflict-free plan from `start` to `goal` that arrives first and,
/// among those, is shortest (docs/model.md §3, "In space-time"). With
/// nobody else about it arrives at P₀ = fewest moves + 1, which is also
/// shortest-path A*'s P wherever a shortest path makes the fewest moves.
///
/// Ties between plans of equal arrival and length go by the open-list order
/// (smallest arrival bound, length bound, octile distance left, then the
/// state created first), the order successors are created in (A*'s moves:
/// straight +x, +y, −x, −y, then diagonals counter-clockwise from (+1, +1),
/// then the stay) and the rule that a state's parent changes only on a
/// strictly shorter route.
///
/// Cost: a breadth-first search over the cells connected to the goal, then
/// at most H·C states for a horizon of H slots and C such cells, each
/// expanded once with 9 successor checks (a hash look-up; the cell's free
/// slot runs, found by one [`Conflicts::slot_runs`] visit per cell the
/// search touches) and heap operations of O(log open).
///
/// # Errors
/// * [`PlanError::StartOutside`] / [`PlanError::GoalOutside`]: a cell off the lattice;
/// * [`PlanError::Unreachable`]: no path through free cells at all;
/// * [`PlanError::NoConflictFreePlan`]: none within the horizon (also when
///   the start is held in slot 1, or the goal is held for ever from some time
///   on within it);
/// * [`PlanError::TooLarge`]: a horizon times connected cells beyond
///   [`MAX_STATES`], or lengths beyond the exact open-list keys.
pub fn space_time_path(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
    conflicts: &Conflicts,
    horizon: Horizon,
) -> Result<SpaceTimePath, PlanError> {
    let geometry = *map.geometry();
    check_on_lattice(&geometry, start, true)?;
    check_on_lattice(&geometry, goal, false)?;
    let free = map.free_mask();
    let (s, t) = (geometry.index(start), geometry.index(goal));
    if !free[s] || !free[t] {
        return Err(PlanError::Unreachable {
            from: start,
            to: goal,
        });
    }
    SCRATCH.with_borrow_mut(|sc| {
        sc.begin(geometry.len());
        let component = bfs_to_goal(sc, &geometry, free, t);
        let result = search(
            sc, &geometry, free, start, goal, conflicts, horizon, component,
        );
        let Scratch { to_goal, queue, .. } = sc;
        for &k in queue.iter() {
            to_goal[k as usize] = FAR;
        }
        result
    })
}

/// Fewest moves to the goal from every cell connected to it; returns how
/// many cells that is.
fn bfs_to_goal(sc: &mut Scratch, geometry: &GridGeometry, free: &[bool], goal: usize) -> usize {
    let Scratch { to_goal, queue, .. } = sc;
    queue.clear();
    queue.push(goal as u32);
    to_goal[goal] = 0;
    let mut head = 0;
    while head < queue.len() {
        let k = queue[head] as usize;
        head += 1;
        let d = to_goal[k] + 1;
        for m in geometry.neighbours8(geometry.cell(k)) {
            let m = geometry.index(m);
            if free[m] && to_goal[m] == FAR {
                to_goal[m] = d;
                queue.push(m as u32);
            }
        }
    }
    queue.len()
}

#[allow(clippy::too_many_arguments)]
fn search(
    sc: &mut Scratch,
    geometry: &GridGeometry,
    free: &[bool],
    start: Cell,
    goal: Cell,
    conflicts: &Conflicts,
    horizon: Horizon,
    component: usize,
) -> Result<SpaceTimePath, PlanError> {
    let (s, t) = (geometry.index(start), geometry.index(goal));
    if sc.to_goal[s] == FAR {
        return Err(PlanError::Unreachable {
            from: start,
            to: goal,
        });
    }
    let p0 = sc.to_goal[s] as usize + 1;
    let h = horizon.slots(p0);
    let conflicted = PlanError::NoConflictFreePlan {
        from: start,
        to: goal,
        slots: h,
    };
    // Lengths of at most h moves plus octile distances: exact keys need
    // both counts within FIXED_EXACT_MOVES.
    let side = geometry.nx().max(geometry.ny()) as usize;
    if h.saturating_add(side) > FIXED_EXACT_MOVES as usize {
        return Err(PlanError::TooLarge {
            needed: h.saturating_add(side),
            limit: FIXED_EXACT_MOVES as usize,
        });
    }
    let states = h.saturating_mul(component);
    if states > MAX_STATES {
        return Err(PlanError::TooLarge {
            needed: states,
            limit: MAX_STATES,
        });
    }
    let Some(goal_from) = conflicts.first_final_slot(goal, p0, h) else {
        return Err(conflicted);
    };
    let goal_from = goal_from as u32;
    if !sc.is_free(conflicts, geometry, s, 1, h) {
        return Err(conflicted);
    }
    let h32 = h as u32;
    let left = |c: Cell| PathLength::octile(c.i.abs_diff(goal.i), c.j.abs_diff(goal.j));

    sc.nodes.push(Node {
        cell: s as u32,
        slot: 1,
        parent: NO_PARENT,
        closed: false,
        length: PathLength::ZERO,
    });
    sc.index.insert(1 << 32 | s as u64, 0);
    let arrival = (1 + sc.to_goal[s]).max(goal_from);
    sc.heap
        .push(Reverse((key(arrival, left(start), left(start)), 0)));
    let mut expanded = 0;
    while let Some(Reverse((_, id))) = sc.heap.pop() {
        let node = sc.nodes[id as usize];
        if node.closed {
            continue;
        }
        sc.nodes[id as usize].closed = true;
        expanded += 1;
        if node.cell as usize == t && node.slot >= goal_from {
            let mut cells = Vec::with_capacity(node.slot as usize);
            let mut at = id;
            while at != NO_PARENT {
                let n = sc.nodes[at as usize];
                cells.push(geometry.cell(n.cell as usize));
                at = n.parent;
            }
            cells.reverse();
            return Ok(SpaceTimePath {
                cells,
                length: node.length,
                expanded,
            });
        }
        let slot = node.slot + 1;
        if slot > h32 {
            continue;
        }
        let c = geometry.cell(node.cell as usize);
        let stay = (0, 0, PathLength::ZERO);
        for &(di, dj, step) in MOVES.iter().chain([&stay]) {
            let Some((next, m)) = free_step(geometry, free, c, (di, dj)) else {
                continue;
            };
            // Free cells next to a reached one are connected to the goal.
            if slot.saturating_add(sc.to_goal[m]) > h32 {
                continue;
            }
            let length = node.length + step;
            let state = u64::from(slot) << 32 | m as u64;
            let id = match sc.index.get(&state) {
                Some(&k) => {
                    let old = &mut sc.nodes[k as usize];
                    if old.closed || !float_shorter(length, old.length) {
                        continue;
                    }
                    old.parent = id;
                    old.length = length;
                    k
                }
                None => {
                    if !sc.is_free(conflicts, geometry, m, slot, h) {
                        continue;
                    }
                    let k = sc.nodes.len() as u32;
                    sc.nodes.push(Node {
                        cell: m as u32,
                        slot,
                        parent: id,
                        closed: false,
                        length,
                    });
                    sc.index.insert(state, k);
                    k
                }
            };
            let arrival = (slot + sc.to_goal[m]).max(goal_from);
            let rest = left(next);
            sc.heap
                .push(Reverse((key(arrival, length + rest, rest), id)));
        }
    }
    Err(conflicted)
}
