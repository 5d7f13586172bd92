use crate::PathLength;
use crate::bfs::UNREACHED;
use crate::length::{FIXED_EXACT_MOVES, FIXED_KEY_BITS, Keyed, fixed_key, float_shorter};
use nav_core::{Cell, GridGeometry, PlanError, PlanningMap};
use std::cell::RefCell;
use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap, HashSet, VecDeque};

/// A shortest path: its cells from start to goal and its exact length.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShortestPath {
    /// P cells, both ends included; a single cell when start and goal coincide.
    pub cells: Vec<Cell>,
    /// The length, `cells.len() - 1` moves.
    pub length: PathLength,
}

/// The 8 moves in the order A* relaxes them: straight moves first, then
/// diagonals, each group counter-clockwise from +x.
pub(crate) const MOVES: [(i32, i32, PathLength); 8] = [
    (1, 0, PathLength::STRAIGHT),
    (0, 1, PathLength::STRAIGHT),
    (-1, 0, PathLength::STRAIGHT),
    (0, -1, PathLength::STRAIGHT),
    (1, 1, PathLength::DIAGONAL),
    (-1, 1, PathLength::DIAGONAL),
    (-1, -1, PathLength::DIAGONAL),
    (1, -1, PathLength::DIAGONAL),
];

const NO_PARENT: u32 = u32::MAX;

/// The free cell (di, dj) away from `c`, with its flat index, if it lies on
/// the lattice of `nx` x `ny` cells.
#[inline]
pub(crate) fn free_step(
    geometry: &GridGeometry,
    free: &[bool],
    c: Cell,
    (di, dj): (i32, i32),
) -> Option<(Cell, usize)> {
    let (nx, ny) = (i64::from(geometry.nx()), i64::from(geometry.ny()));
    let (ni, nj) = (
        i64::from(c.i) + i64::from(di),
        i64::from(c.j) + i64::from(dj),
    );
    if ni < 0 || nj < 0 || ni >= nx || nj >= ny {
        return None;
    }
    let next = Cell::new(ni as u32, nj as u32);
    let m = geometry.index(next);
    free[m].then_some((next, m))
}

/// A*'s open list. It pops the smallest f = g + h first; among equal f the
/// smallest h (the node nearest the goal, so the search dives instead of
/// widening over the many equal-f cells of an open floor); among those the
/// smallest flat index. The order is total, so the search is deterministic,
/// and both implementations pop in the same order.
trait OpenList {
    fn clear(&mut self);
    fn push(&mut self, f: PathLength, h: PathLength, index: u32);
    fn pop(&mut self) -> Option<u32>;
    /// Whether `new < old`, exactly.
    fn shorter(new: PathLength, old: PathLength) -> bool;
}

/// The open list of ordinary lattices: (f, h, index) packed into one `u128`
/// as two [`fixed_key`]s and the index, so that a comparison is one integer
/// compare and an entry 16 bytes.
#[derive(Default)]
struct PackedHeap(BinaryHeap<Reverse<u128>>);

impl OpenList for PackedHeap {
    fn clear(&mut self) {
        self.0.clear();
    }

    fn push(&mut self, f: PathLength, h: PathLength, index: u32) {
        let key = u128::from(fixed_key(f)) << (32 + FIXED_KEY_BITS)
            | u128::from(fixed_key(h)) << 32
            | u128::from(index);
        self.0.push(Reverse(key));
    }

    fn pop(&mut self) -> Option<u32> {
        // The low 32 bits are the index: the truncation is the unpacking.
        self.0.pop().map(|Reverse(key)| key as u32)
    }

    fn shorter(new: PathLength, old: PathLength) -> bool {
        float_shorter(new, old)
    }
}

/// An entry of the open list of huge lattices, exact on any lattice.
#[derive(Clone, Copy)]
struct Open {
    f: Keyed,
    h: Keyed,
    index: u32,
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        other
            .f
            .order(&self.f)
            .then_with(|| other.h.order(&self.h))
            .then_with(|| other.index.cmp(&self.index))
    }
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Open {}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl OpenList for BinaryHeap<Open> {
    fn clear(&mut self) {
        BinaryHeap::clear(self);
    }

    fn push(&mut self, f: PathLength, h: PathLength, index: u32) {
        BinaryHeap::push(
            self,
            Open {
                f: f.into(),
                h: h.into(),
                index,
            },
        );
    }

    fn pop(&mut self) -> Option<u32> {
        BinaryHeap::pop(self).map(|open| open.index)
    }

    fn shorter(new: PathLength, old: PathLength) -> bool {
        new < old
    }
}

/// Whether [`PackedHeap`] is exact for every f = g + h of a search on a
/// lattice of `cells` cells: g counts at most `cells` moves (a shortest path
/// visits a cell once) and h at most as many.
fn packed_keys_are_exact(cells: usize) -> bool {
    cells.saturating_mul(2) <= FIXED_EXACT_MOVES as usize
}

/// A cell's state in one search, in one 16-byte record so that a relaxation
/// reads one place. `stamp` is `2·search` while the cell is open and
/// `2·search + 1` once closed; any other value means untouched by this
/// search, so nothing is cleared between searches.
#[derive(Clone, Copy, Default)]
struct Node {
    stamp: u32,
    parent: u32,
    g: PathLength,
}

/// Per-thread buffers, so that repeated plans on one map do not allocate and
/// clear a lattice-sized array each time.
#[derive(Default)]
struct Scratch {
    nodes: Vec<Node>,
    /// The current search's number, from 1.
    search: u32,
}

impl Scratch {
    /// Starts a search; returns the stamp of its open cells.
    fn begin(&mut self, cells: usize) -> u32 {
        if self.nodes.len() != cells || self.search >= u32::MAX / 2 - 1 {
            self.nodes = vec![Node::default(); cells];
            self.search = 0;
        }
        self.search += 1;
        2 * self.search
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
    static PACKED_HEAP: RefCell<PackedHeap> = RefCell::new(PackedHeap::default());
    static KEYED_HEAP: RefCell<BinaryHeap<Open>> = const { RefCell::new(BinaryHeap::new()) };
}

/// Checks that a start (`is_start`) or goal cell given by a caller lies on the
/// lattice; if not, the error names the cell's centre, a point outside the area.
///
/// # Errors
/// [`PlanError::StartOutside`] or [`PlanError::GoalOutside`].
pub fn check_on_lattice(geometry: &GridGeometry, c: Cell, is_start: bool) -> Result<(), PlanError> {
    if c.i < geometry.nx() && c.j < geometry.ny() {
        return Ok(());
    }
    let p = geometry.centre(c);
    Err(if is_start {
        PlanError::StartOutside(p)
    } else {
        PlanError::GoalOutside(p)
    })
}

/// The shortest 8-connected path from `start` to `goal` through free cells,
/// with step costs Δ (straight) and √2·Δ (diagonal), by A* with the octile
/// heuristic (admissible and consistent on this lattice, so the first time
/// the goal is popped its length is optimal).
///
/// Lengths are exact ([`PathLength`]), so all shortest paths have the same
/// length and the same number of cells, P. Which of several shortest paths is
/// returned is fixed by the open-list order (smallest f, then smallest h, then
/// smallest flat index), the relaxation order of moves (straight +x, +y, -x,
/// -y, then diagonals counter-clockwise from (+1, +1)) and the rule that a
/// cell's parent changes only on a strictly shorter route.
///
/// # Errors
/// [`PlanError::StartOutside`] / [`PlanError::GoalOutside`] for a cell off the
/// lattice, [`PlanError::Unreachable`] when no path exists (also when start or
/// goal is not a free cell).
pub fn shortest_path(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
) -> Result<ShortestPath, PlanError> {
    let geometry = *map.geometry();
    check_on_lattice(&geometry, start, true)?;
    check_on_lattice(&geometry, goal, false)?;
    let free = map.free_mask();
    let unreachable = PlanError::Unreachable {
        from: start,
        to: goal,
    };
    let (s, t) = (geometry.index(start), geometry.index(goal));
    if !free[s] || !free[t] {
        return Err(unreachable);
    }
    if s == t {
        return Ok(ShortestPath {
            cells: vec![start],
            length: PathLength::ZERO,
        });
    }
    let search = Search {
        geometry,
        free,
        start,
        goal: Some(goal),
    };
    let found = if packed_keys_are_exact(geometry.len()) {
        PACKED_HEAP.with_borrow_mut(|heap| search.run(heap))
    } else {
        KEYED_HEAP.with_borrow_mut(|heap| search.run(heap))
    };
    found.ok_or(unreachable)
}

/// The shortest paths of a thread's latest (start, goal) pairs on one
/// lattice and free mask. A path depends on nothing else, while a fleet
/// plans between the same few transport points in trial after trial (the
/// radio map changes, the free cells do not): the search was a seventh of a
/// paper trial, for the DP planner's P and for the A* method alike. The
/// memo is keyed by the lattice and the free mask itself (compared in full,
/// a fraction of one search), so another map never sees this one's paths.
#[derive(Default)]
struct PathMemo {
    map: MapKey,
    /// `None`: no path.
    paths: HashMap<(u32, u32), Option<ShortestPath>>,
    /// Cells of the paths held.
    cells: usize,
}

/// What a thread's memo was filled on: the lattice's shape and the free
/// mask itself (compared in full, a fraction of one search), so that
/// another map never sees its entries.
#[derive(Debug, Default)]
pub struct MapKey {
    lattice: (u32, u32),
    free: Vec<bool>,
}

impl MapKey {
    /// Whether the memo must forget its entries because `geometry` and
    /// `free` are not those it was filled on; it is then keyed by them.
    pub fn changes_to(&mut self, geometry: &GridGeometry, free: &[bool]) -> bool {
        // Two lattices of one size but other shapes can share a mask.
        let lattice = (geometry.nx(), geometry.ny());
        if self.lattice == lattice && self.free.as_slice() == free {
            return false;
        }
        self.lattice = lattice;
        self.free.clear();
        self.free.extend_from_slice(free);
        true
    }
}

/// The memo is emptied when its paths would hold more cells than this
/// (16 MiB of cells).
const MEMO_CELLS: usize = 2 << 20;

thread_local! {
    static PATH_MEMO: RefCell<PathMemo> = RefCell::new(PathMemo::default());
}

/// [`shortest_path`], remembered per thread: the same result, searched once
/// per lattice, free mask and pair of cells. Planners call it unless their
/// tuning says otherwise ([`crate::AStarTuning::without_path_memo`]).
///
/// # Errors
/// Those of [`shortest_path`].
pub fn memoised_shortest_path(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
) -> Result<ShortestPath, PlanError> {
    let geometry = *map.geometry();
    check_on_lattice(&geometry, start, true)?;
    check_on_lattice(&geometry, goal, false)?;
    let (s, t) = (geometry.index(start) as u32, geometry.index(goal) as u32);
    let unreachable = PlanError::Unreachable {
        from: start,
        to: goal,
    };
    PATH_MEMO.with_borrow_mut(|memo| {
        if memo.map.changes_to(&geometry, map.free_mask()) {
            memo.paths.clear();
            memo.cells = 0;
        }
        if let Some(known) = memo.paths.get(&(s, t)) {
            return known.clone().ok_or(unreachable);
        }
        let found = match shortest_path(map, start, goal) {
            Ok(path) => Some(path),
            Err(PlanError::Unreachable { .. }) => None,
            Err(e) => return Err(e),
        };
        let cells = found.as_ref().map_or(1, |p| p.cells.len());
        if memo.cells + cells > MEMO_CELLS {
            memo.paths.clear();
            memo.cells = 0;
        }
        memo.cells += cells;
        memo.paths.insert((s, t), found.clone());
        found.ok_or(unreachable)
    })
}

/// One A* search, with the open-list key type chosen by the caller; without
/// a goal, Dijkstra's search of every cell reachable from the start.
struct Search<'a> {
    geometry: GridGeometry,
    free: &'a [bool],
    start: Cell,
    goal: Option<Cell>,
}

impl Search<'_> {
    /// The shortest path to the goal, if any.
    fn run<Q: OpenList>(&self, heap: &mut Q) -> Option<ShortestPath> {
        let geometry = self.geometry;
        let t = geometry.index(self.goal?);
        self.explore(heap, |nodes, closed| {
            if nodes[t].stamp != closed {
                return None;
            }
            let length = nodes[t].g;
            let mut cells = Vec::with_capacity(length.moves() as usize + 1);
            let mut at = t as u32;
            while at != NO_PARENT {
                cells.push(geometry.cell(at as usize));
                at = nodes[at as usize].parent;
            }
            cells.reverse();
            Some(ShortestPath { cells, length })
        })
    }

    /// Searches until the goal is closed (or every reachable cell, without
    /// one) and hands the nodes and the closed stamp to `done`.
    fn explore<Q: OpenList, R>(&self, heap: &mut Q, done: impl FnOnce(&[Node], u32) -> R) -> R {
        let Search {
            geometry,
            free,
            start,
            goal,
        } = *self;
        let s = geometry.index(start);
        let t = goal.map(|g| geometry.index(g));
        heap.clear();
        let heuristic = |c: Cell| {
            goal.map_or(PathLength::ZERO, |g| {
                PathLength::octile(c.i.abs_diff(g.i), c.j.abs_diff(g.j))
            })
        };

        SCRATCH.with_borrow_mut(|sc| {
            let open = sc.begin(geometry.len());
            let closed = open + 1;
            let nodes = &mut sc.nodes;
            nodes[s] = Node {
                stamp: open,
                parent: NO_PARENT,
                g: PathLength::ZERO,
            };
            let h0 = heuristic(start);
            heap.push(h0, h0, s as u32);
            while let Some(index) = heap.pop() {
                let k = index as usize;
                if nodes[k].stamp == closed {
                    // A stale entry: the cell was reached again by a shorter route.
                    continue;
                }
                nodes[k].stamp = closed;
                if Some(k) == t {
                    break;
                }
                let c = geometry.cell(k);
                let gk = nodes[k].g;
                for &(di, dj, step) in &MOVES {
                    let Some((next, m)) = free_step(&geometry, free, c, (di, dj)) else {
                        continue;
                    };
                    let node = &mut nodes[m];
                    let g = gk + step;
                    if node.stamp == closed || (node.stamp == open && !Q::shorter(g, node.g)) {
                        continue;
                    }
                    *node = Node {
                        stamp: open,
                        parent: index,
                        g,
                    };
                    let h = heuristic(next);
                    heap.push(g + h, h, m as u32);
                }
            }
            done(nodes, closed)
        })
    }
}

/// Moves of a shortest path from every cell to `goal` (the same as from
/// `goal`: a move's reverse is allowed whenever the move is, both cells
/// being free), [`UNREACHED`] where there is none. Lengths are exact, so
/// every shortest path has the same numbers of straight and of diagonal
/// moves (√2 is irrational): the count is that of [`shortest_path`]'s path,
/// whichever path it returns.
fn moves_to(map: &dyn PlanningMap, goal: Cell) -> Vec<u32> {
    if packed_keys_are_exact(map.geometry().len()) {
        moves_to_by_queues(map, goal)
    } else {
        moves_to_by_heap(map, goal)
    }
}

/// [`moves_to`] by Dijkstra's search with an open list of exact keys, on
/// any lattice.
fn moves_to_by_heap(map: &dyn PlanningMap, goal: Cell) -> Vec<u32> {
    let search = Search {
        geometry: *map.geometry(),
        free: map.free_mask(),
        start: goal,
        goal: None,
    };
    KEYED_HEAP.with_borrow_mut(|heap| {
        search.explore(heap, |nodes: &[Node], closed: u32| -> Vec<u32> {
            (nodes.iter())
                .map(|n| {
                    if n.stamp == closed {
                        n.g.moves()
                    } else {
                        UNREACHED
                    }
                })
                .collect()
        })
    })
}

/// [`moves_to`] by Dijkstra's search with one first-in first-out queue per
/// move length, on lattices whose lengths [`fixed_key`] orders exactly:
/// cells are closed in order of their length, so each queue receives its
/// lengths in order (a closed length plus its own move's) and the shorter
/// of the two heads is the next to close. A few times cheaper than a heap.
fn moves_to_by_queues(map: &dyn PlanningMap, goal: Cell) -> Vec<u32> {
    let geometry = *map.geometry();
    let (nx, ny) = (geometry.nx() as usize, geometry.ny() as usize);
    // On a lattice padded by a ring of blocked cells, a cell's neighbours
    // lie at fixed offsets, without bounds tests.
    let pw = nx + 2;
    let mut free = vec![false; pw * (ny + 2)];
    for (row, out) in map
        .free_mask()
        .chunks_exact(nx)
        .zip(free.chunks_exact_mut(pw).skip(1))
    {
        out[1..=nx].copy_from_slice(row);
    }
    let moves = MOVES.map(|(di, dj, step)| (dj as isize * pw as isize + di as isize, step));
    const FAR: PathLength = PathLength {
        straight: u32::MAX,
        diagonal: 0,
    };
    let mut length = vec![FAR; free.len()];
    let mut closed = vec![false; free.len()];
    // Queue 0 holds cells reached by a straight move, queue 1 by a diagonal.
    let mut queues = [VecDeque::new(), VecDeque::new()];
    let t = (goal.j as usize + 1) * pw + goal.i as usize + 1;
    length[t] = PathLength::ZERO;
    queues[0].push_back((0u64, t));
    loop {
        let head = |q: &VecDeque<(u64, usize)>| q.front().map_or(u64::MAX, |&(key, _)| key);
        let pick = usize::from(head(&queues[1]) < head(&queues[0]));
        let Some((_, k)) = queues[pick].pop_front() else {
            break;
        };
        if closed[k] {
            // A stale entry: the cell was reached again by a shorter route.
            continue;
        }
        closed[k] = true;
        let gk = length[k];
        for &(offset, step) in &moves {
            // Never off the buffer: the ring is never free.
            let m = k.wrapping_add_signed(offset);
            if !free[m] || closed[m] {
                continue;
            }
            let g = gk + step;
            if length[m] != FAR && !float_shorter(g, length[m]) {
                continue;
            }
            length[m] = g;
            queues[usize::from(step == PathLength::DIAGONAL)].push_back((fixed_key(g), m));
        }
    }
    (length.chunks_exact(pw).skip(1).take(ny))
        .flat_map(|row| &row[1..=nx])
        .map(|&g| if g == FAR { UNREACHED } else { g.moves() })
        .collect()
}

/// The moves to each of a thread's goals on one lattice and free mask
/// ([`memoised_cell_count`]).
#[derive(Default)]
struct FieldMemo {
    map: MapKey,
    fields: HashMap<u32, Vec<u32>>,
    /// Goals asked for once, whose field is not built yet.
    seen: HashSet<u32>,
    bytes: usize,
}

/// The memo forgets its fields beyond this many bytes (32 MiB: the
/// warehouse's 126 goals take 12 MiB).
const FIELD_BYTES: usize = 32 << 20;

thread_local! {
    static FIELD_MEMO: RefCell<FieldMemo> = RefCell::new(FieldMemo::default());
}

/// P, the number of cells of [`shortest_path`] from `start` to `goal`,
/// remembered per thread. A lifelong fleet sends its AGVs from everywhere
/// to a few goals, so a pair seldom comes twice while a goal comes again
/// and again: from its second time on, one Dijkstra search from the goal
/// ([`moves_to`]) answers every start, where each A* search had covered
/// most of the hall. The DP planner needs P alone; the A* planner, which
/// drives the path itself, still searches it
/// ([`memoised_shortest_path`]).
///
/// # Errors
/// Those of [`shortest_path`].
pub fn memoised_cell_count(
    map: &dyn PlanningMap,
    start: Cell,
    goal: Cell,
) -> Result<usize, PlanError> {
    let geometry = *map.geometry();
    check_on_lattice(&geometry, start, true)?;
    check_on_lattice(&geometry, goal, false)?;
    let (s, t) = (geometry.index(start), geometry.index(goal));
    let free = map.free_mask();
    let unreachable = PlanError::Unreachable {
        from: start,
        to: goal,
    };
    if !free[s] || !free[t] {
        return Err(unreachable);
    }
    let known = FIELD_MEMO.with_borrow_mut(|memo| {
        if memo.map.changes_to(&geometry, free) {
            memo.fields.clear();
            memo.seen.clear();
            memo.bytes = 0;
        }
        if !memo.fields.contains_key(&(t as u32)) {
            if memo.seen.insert(t as u32) {
                return None;
            }
            let field = moves_to(map, goal);
            memo.bytes += size_of_val(&field[..]);
            if memo.bytes > FIELD_BYTES {
                memo.fields.clear();
                memo.bytes = size_of_val(&field[..]);
            }
            memo.fields.insert(t as u32, field);
        }
        memo.fields.get(&(t as u32)).map(|field| field[s])
    });
    match known {
        Some(UNREACHED) => Err(unreachable),
        Some(moves) => Ok(moves as usize + 1),
        None => memoised_shortest_path(map, start, goal).map(|path| path.cells.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The packed keys used on ordinary lattices and the exact keys used on
        /// huge ones give the same search, path and all.
        #[test]
        fn both_key_types_search_alike(
            nx in 1u32..14, ny in 1u32..14,
            blocked in prop::collection::vec(prop::bool::weighted(0.3), 14 * 14),
            s in any::<prop::sample::Index>(), t in any::<prop::sample::Index>(),
        ) {
            let geometry = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).unwrap();
            let free: Vec<bool> = blocked[..geometry.len()].iter().map(|b| !b).collect();
            let search = Search {
                geometry,
                free: &free,
                start: geometry.cell(s.index(geometry.len())),
                goal: Some(geometry.cell(t.index(geometry.len()))),
            };
            let packed = search.run(&mut PackedHeap::default());
            let keyed = search.run(&mut BinaryHeap::<Open>::new());
            prop_assert_eq!(packed, keyed);
        }
    }

    proptest! {
        /// The remembered cell count is that of A*'s path, or its error,
        /// whether the goal is met for the first time (A*), again (its
        /// field is built) or later (read from the field).
        #[test]
        fn remembered_cell_counts_are_those_of_a_star(
            nx in 1u32..12, ny in 1u32..12,
            blocked in prop::collection::vec(prop::bool::weighted(0.35), 12 * 12),
            queries in prop::collection::vec((any::<prop::sample::Index>(), 0usize..3), 1..12),
            goals in prop::collection::vec(any::<prop::sample::Index>(), 3),
        ) {
            let geometry = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).unwrap();
            let free: Vec<bool> = blocked[..geometry.len()].iter().map(|b| !b).collect();
            let map = nav_core::raster::RasterPlanningMap::new(geometry, free.iter().map(|f| !f).collect(), 0.0);
            for (s, g) in queries {
                let start = geometry.cell(s.index(geometry.len()));
                let goal = geometry.cell(goals[g].index(geometry.len()));
                let expected = shortest_path(&map, start, goal).map(|p| p.cells.len());
                prop_assert_eq!(memoised_cell_count(&map, start, goal), expected);
            }
        }
    }

    proptest! {
        /// Both searches of a goal's field agree, the queues' on the
        /// lattices that use them and the heap's on any.
        #[test]
        fn both_field_searches_agree(
            nx in 1u32..14, ny in 1u32..14,
            blocked in prop::collection::vec(prop::bool::weighted(0.3), 14 * 14),
            t in any::<prop::sample::Index>(),
        ) {
            let geometry = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).unwrap();
            let blocked = blocked[..geometry.len()].to_vec();
            let map = nav_core::raster::RasterPlanningMap::new(geometry, blocked, 0.0);
            let goal = geometry.cell(t.index(geometry.len()));
            prop_assert_eq!(moves_to_by_queues(&map, goal), moves_to_by_heap(&map, goal));
        }
    }

    #[test]
    fn packed_keys_only_where_exact() {
        assert!(packed_keys_are_exact(10_000));
        assert!(packed_keys_are_exact(1 << 21));
        assert!(!packed_keys_are_exact((1 << 21) + 1));
    }
}
