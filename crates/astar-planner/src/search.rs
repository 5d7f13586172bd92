use crate::PathLength;
use crate::length::{FLOAT_EXACT_MOVES, FloatKey, Keyed, OpenKey};
use nav_core::{Cell, GridGeometry, PlanError, PlanningMap};
use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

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
const MOVES: [(i32, i32, PathLength); 8] = [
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

/// An open-list entry. The heap pops the smallest f = g + h first; among
/// equal f the smallest h (the node nearest the goal, so the search dives
/// instead of widening over the many equal-f cells of an open floor); among
/// those the smallest flat index. The order is total, so the search is
/// deterministic.
///
/// Lengths are [`FloatKey`]s (16-byte entries, plain float compares) on
/// lattices small enough for them to be exact, [`Keyed`] ones otherwise.
#[derive(Clone, Copy)]
struct Open<K> {
    f: K,
    h: K,
    index: u32,
}

impl<K: OpenKey> Ord for Open<K> {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        other
            .f
            .order(&self.f)
            .then_with(|| other.h.order(&self.h))
            .then_with(|| other.index.cmp(&self.index))
    }
}

impl<K: OpenKey> PartialEq for Open<K> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl<K: OpenKey> Eq for Open<K> {}

impl<K: OpenKey> PartialOrd for Open<K> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Whether [`FloatKey`] is exact for every f = g + h of a search on a lattice
/// of `cells` cells: g counts at most `cells` moves (a shortest path visits a
/// cell once) and h at most as many.
fn float_keys_are_exact(cells: usize) -> bool {
    cells.saturating_mul(2) <= FLOAT_EXACT_MOVES as usize
}

/// Per-thread buffers, so that repeated plans on one map do not allocate and
/// clear a lattice-sized array each time: a cell's entries are valid only
/// when its `stamp` equals the current search's.
#[derive(Default)]
struct Scratch {
    stamp: Vec<u32>,
    current: u32,
    g: Vec<PathLength>,
    parent: Vec<u32>,
    closed: Vec<bool>,
}

impl Scratch {
    fn begin(&mut self, cells: usize) {
        if self.stamp.len() != cells || self.current == u32::MAX {
            self.stamp = vec![0; cells];
            self.g = vec![PathLength::ZERO; cells];
            self.parent = vec![NO_PARENT; cells];
            self.closed = vec![false; cells];
            self.current = 0;
        }
        self.current += 1;
    }

    fn touch(&mut self, k: usize) {
        if self.stamp[k] != self.current {
            self.stamp[k] = self.current;
            self.g[k] = PathLength {
                straight: u32::MAX,
                diagonal: u32::MAX,
            };
            self.parent[k] = NO_PARENT;
            self.closed[k] = false;
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
    static FLOAT_HEAP: RefCell<BinaryHeap<Open<FloatKey>>> = const { RefCell::new(BinaryHeap::new()) };
    static KEYED_HEAP: RefCell<BinaryHeap<Open<Keyed>>> = const { RefCell::new(BinaryHeap::new()) };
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
        goal,
    };
    let found = if float_keys_are_exact(geometry.len()) {
        FLOAT_HEAP.with_borrow_mut(|heap| search.run(heap))
    } else {
        KEYED_HEAP.with_borrow_mut(|heap| search.run(heap))
    };
    found.ok_or(unreachable)
}

/// One A* search, with the open-list key type chosen by the caller.
struct Search<'a> {
    geometry: GridGeometry,
    free: &'a [bool],
    start: Cell,
    goal: Cell,
}

impl Search<'_> {
    fn run<K: OpenKey>(&self, heap: &mut BinaryHeap<Open<K>>) -> Option<ShortestPath> {
        let Search {
            geometry,
            free,
            start,
            goal,
        } = *self;
        let (s, t) = (geometry.index(start), geometry.index(goal));
        heap.clear();
        let heuristic = |c: Cell| PathLength::octile(c.i.abs_diff(goal.i), c.j.abs_diff(goal.j));
        let (nx, ny) = (geometry.nx() as i64, geometry.ny() as i64);

        SCRATCH.with_borrow_mut(|sc| {
            sc.begin(geometry.len());
            sc.touch(s);
            sc.g[s] = PathLength::ZERO;
            let h0 = heuristic(start);
            heap.push(Open {
                f: h0.into(),
                h: h0.into(),
                index: s as u32,
            });
            while let Some(Open { index, .. }) = heap.pop() {
                let k = index as usize;
                if sc.closed[k] {
                    // A stale entry: the cell was reached again by a shorter route.
                    continue;
                }
                sc.closed[k] = true;
                if k == t {
                    let length = sc.g[t];
                    let mut cells = Vec::with_capacity(length.moves() as usize + 1);
                    let mut at = t as u32;
                    while at != NO_PARENT {
                        cells.push(geometry.cell(at as usize));
                        at = sc.parent[at as usize];
                    }
                    cells.reverse();
                    return Some(ShortestPath { cells, length });
                }
                let c = geometry.cell(k);
                let gk = sc.g[k];
                for &(di, dj, step) in &MOVES {
                    let (ni, nj) = (
                        i64::from(c.i) + i64::from(di),
                        i64::from(c.j) + i64::from(dj),
                    );
                    if ni < 0 || nj < 0 || ni >= nx || nj >= ny {
                        continue;
                    }
                    let next = Cell::new(ni as u32, nj as u32);
                    let m = geometry.index(next);
                    if !free[m] {
                        continue;
                    }
                    sc.touch(m);
                    let g = gk + step;
                    if sc.closed[m] || g >= sc.g[m] {
                        continue;
                    }
                    sc.g[m] = g;
                    sc.parent[m] = index;
                    let h = heuristic(next);
                    heap.push(Open {
                        f: (g + h).into(),
                        h: h.into(),
                        index: m as u32,
                    });
                }
            }
            None
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The float keys used on ordinary lattices and the exact keys used on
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
                goal: geometry.cell(t.index(geometry.len())),
            };
            let float = search.run(&mut BinaryHeap::<Open<FloatKey>>::new());
            let keyed = search.run(&mut BinaryHeap::<Open<Keyed>>::new());
            prop_assert_eq!(float, keyed);
        }
    }

    #[test]
    fn float_keys_only_where_exact() {
        assert!(float_keys_are_exact(10_000));
        assert!(float_keys_are_exact(1 << 22));
        assert!(!float_keys_are_exact((1 << 22) + 1));
    }
}
