//! The backward pass of eq. (8) and the forward walk of Algorithm 1.
//!
//! Values V_n(c), the best Σ SE of slots n..N from cell c at slot n, live on a
//! lattice padded by one cell of -inf on every side, so the 3 x 3
//! neighbourhood of any cell is read without bounds tests. -inf stands for
//! "cannot reach the goal in time" and for blocked cells; SE values are finite,
//! so no sum is ever NaN.
//!
//! # Which cells a slot visits
//!
//! Only cells with `ds(c) <= n - 1` and `dg(c) <= N - n` can be on a feasible
//! trajectory at slot n, where ds and dg are the fewest moves from the start
//! and to the goal through free cells (breadth-first searches, cut at depth
//! N - 1). Slot n visits, in each row, the span between the outermost such
//! cells, or rather the intersection of the row's spans of `ds <= n - 1` and
//! of `dg <= N - n`, which contains it and costs O(rows · N) to find.
//!
//! Visiting a superset of those cells is exact: for a cell c of the set, a
//! neighbour c' that lies outside the set of slot n + 1 has `ds(c') <= n`, so
//! it must have `dg(c') > N - n - 1`: its true value is -inf, which is what
//! the buffer holds outside the visited spans. Values of visited cells
//! outside the set are never larger than their true values (fewer options),
//! so they cannot win a max that matters. Values on the set, ties included,
//! are those of a pass over the whole lattice.
//!
//! # Other agents' holds
//!
//! With [`Conflicts`], V_n(c) is -inf for a slot-cell another agent holds
//! over slot n's window (docs/model.md §3, "In space-time"). Only the cells
//! with `ds(c) <= n - 1` and `dg(c) <= N - n` need the mask: a visited cell
//! outside that set at slot n cannot be on a trajectory from the start then,
//! and the argument above carries over, since masking only lowers values
//! (a cell reached from the start whose computed value is finite can reach
//! the goal in time, so it is in the set and masked where it must be). Each
//! such cell's blocked slots come from one safe-interval visit
//! ([`Conflicts::slot_runs`]) over its own slots ds + 1 ..= N - dg, laid out
//! per slot; after the pass computes V_n, the blocked cells of slot n are set
//! to -inf. The spans stay those of the free cells alone: supersets still.
//!
//! # Remembered searches
//!
//! The searches and the spans depend on the lattice, the free cells, the two
//! ends and N alone; a thread keeps those of its latest tasks
//! ([`FrameMemo`]) and a later plan of the same task on another radio map
//! (the next trial of a fleet) runs only the passes. [`without_memos`]
//! turns that off for measurements.
//!
//! # Threads
//!
//! A slot's output rows depend only on the slot after it, so a big plan's
//! slots are swept in pieces of rows on rayon's threads, each piece with its
//! own row maxima and writing only its rows of V_n ([`split_for`]). Every
//! value is computed by the same max and sum whichever piece holds it, so
//! the cut changes no bit; only plans made outside a pool are cut (see
//! [`split_for`] for why).
//!
//! # Recovering the path: kept slots, not a policy
//!
//! The pass stores no move per slot-cell: computing and packing an argmax
//! code per cell cost more than the values themselves. It keeps the values
//! of every K-th slot instead (slots 1 + K, 1 + 2K, ... over their spans),
//! and the forward walk recomputes, one stretch of at most K slots at a
//! time, the values it needs from the next kept slot: those within m moves
//! of the stretch's first cell at its m-th slot, the only ones the walk can
//! read there. They are the pass's values bit for bit (the same sums in the
//! same order, -inf outside the same spans, the same masks), so the walk
//! takes the same moves a stored policy would have: at each slot the first
//! neighbour, in the tie order of the crate documentation, whose V_{n+1} is
//! the largest. K grows with the square root of the cells per slot, so the
//! recomputation is a small fraction of the pass and the kept values a
//! small fraction of the slot-cells.

use crate::DpError;
use nav_core::{Cell, Conflicts, GridGeometry, PlanningMap};
use std::cell::RefCell;
use std::collections::{HashMap, VecDeque};

/// The most slot-cells (Σ over slots of the cells the pass visits, plus one
/// per row and slot for the span table) a plan may need: 2³² - 1, so that
/// every offset into the kept values and every slot number fits a u32.
/// Memory runs out before it on most machines (the span table alone is
/// 12 bytes per row and slot), while a 400 m x 400 m hall of 0.5 m cells
/// with shelf rows, planned corner to corner, needs a twentieth of it.
pub const MAX_SLOT_CELLS: usize = u32::MAX as usize;

/// Moves in the tie order (docs/model.md §3): stay, then lexicographic in
/// (dj, di) with 0 before -1 before +1.
const MOVES: [(i32, i32); 9] = [
    (0, 0),
    (-1, 0),
    (1, 0),
    (0, -1),
    (-1, -1),
    (1, -1),
    (0, 1),
    (-1, 1),
    (1, 1),
];

/// Unreached in a breadth-first search.
const FAR: u32 = u32::MAX;

/// The columns `lo..=hi` of one row that one slot visits (empty if lo > hi),
/// and, on a kept slot, where their values start in the kept values.
#[derive(Clone, Copy, Debug, Default)]
struct Span {
    lo: u32,
    hi: u32,
    kept_at: u32,
}

impl Span {
    /// Empty, and the identity of [`Span::union`].
    const EMPTY: Span = Span {
        lo: u32::MAX,
        hi: 0,
        kept_at: 0,
    };

    fn at(i: u32) -> Span {
        Span {
            lo: i,
            hi: i,
            kept_at: 0,
        }
    }

    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    fn width(&self) -> usize {
        if self.is_empty() {
            0
        } else {
            (self.hi - self.lo + 1) as usize
        }
    }

    fn union(self, other: Span) -> Span {
        Span {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
            kept_at: 0,
        }
    }

    fn intersection(self, other: Span) -> Span {
        Span {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
            kept_at: 0,
        }
    }
}

/// One row of the horizontal 3-max: its first column, and per column the
/// max (a buffer as wide as the lattice, used up to the span).
#[derive(Default)]
struct RowMax {
    lo: u32,
    max: Vec<f64>,
}

/// Buffers of one plan, kept per thread and reused.
#[derive(Default)]
struct Workspace {
    /// Padded width and height.
    pw: usize,
    ph: usize,
    /// SE of free cells, -inf for blocked cells and the padding.
    se: Vec<f64>,
    /// V_{n+1} (read) and V_n (written); -inf outside their spans.
    next: Vec<f64>,
    cur: Vec<f64>,
    /// Fewest moves from the start and to the goal, on the padded lattice.
    from_start: Vec<u32>,
    to_goal: Vec<u32>,
    /// The cells each search labelled.
    queue_s: Vec<u32>,
    queue_g: Vec<u32>,
    /// Spans of one row's cells with `ds <= d` and `dg <= d`, indexed by d.
    hull_s: Vec<Span>,
    hull_g: Vec<Span>,
    /// The span of every (slot, row), slot-major.
    spans: Vec<Span>,
    /// The first and last row with a non-empty span, per slot.
    slot_rows: Vec<(u32, u32)>,
    /// The horizontal 3-max rows of each piece of a slot's sweep: the
    /// first [`Workspace::pieces`] are this plan's.
    rings: Vec<[RowMax; 3]>,
    /// The most pieces a slot of this plan was swept in.
    pieces: usize,
    /// Every K-th slot is kept (see the module documentation).
    stride: usize,
    /// The values of the kept slots over their spans.
    kept: Vec<f64>,
    /// The forward walk's recomputed values of one stretch.
    window: Vec<f64>,
    /// The cells with ds + dg <= N - 1 (padded index, ds, dg): those the
    /// masks are looked up for.
    labelled: Vec<(u32, u32, u32)>,
    /// The spans of the thread's latest plans, by their task.
    frames: FrameMemo,
    /// Blocked slots (padded index, first, last) of the cells that need a
    /// mask, then the padded indices of each slot's blocked cells: those of
    /// slot n at `blocked[blocked_at[n - 1]..blocked_at[n]]`.
    blocked_runs: Vec<(u32, u32, u32)>,
    blocked_at: Vec<u32>,
    blocked: Vec<u32>,
}

fn held<T>(v: &[T]) -> usize {
    size_of_val(v)
}

impl Workspace {
    fn prepare(&mut self, geometry: &GridGeometry) {
        let (pw, ph) = (geometry.nx() as usize + 2, geometry.ny() as usize + 2);
        if (pw, ph) != (self.pw, self.ph) {
            *self = Workspace {
                pw,
                ph,
                se: vec![f64::NEG_INFINITY; pw * ph],
                next: vec![f64::NEG_INFINITY; pw * ph],
                cur: vec![f64::NEG_INFINITY; pw * ph],
                from_start: vec![FAR; pw * ph],
                to_goal: vec![FAR; pw * ph],
                ..Workspace::default()
            };
        }
    }

    /// Bytes of the buffers in use (their lengths: capacities would depend
    /// on what the thread planned before).
    /// The plan's bytes: the lattice-sized buffers, its spans and kept
    /// values, `search_bytes` of its searches (as they were when the task
    /// was searched, so that a remembered task counts alike) and its masks
    /// when `masked`.
    fn bytes(&self, search_bytes: usize, masked: bool) -> usize {
        let ring: usize = self.rings[..self.pieces]
            .iter()
            .flatten()
            .map(|r| held(&r.max))
            .sum();
        let masks = held(&self.blocked_runs) + held(&self.blocked_at) + held(&self.blocked);
        held(&self.se)
            + held(&self.next)
            + held(&self.cur)
            + held(&self.from_start)
            + held(&self.to_goal)
            + held(&self.spans)
            + held(&self.slot_rows)
            + ring
            + held(&self.kept)
            + held(&self.window)
            + search_bytes
            + if masked { masks } else { 0 }
    }

    /// Bytes of the scratch of the searches just run.
    fn search_bytes(&self) -> usize {
        held(&self.queue_s)
            + held(&self.queue_g)
            + held(&self.hull_s)
            + held(&self.hull_g)
            + held(&self.labelled)
    }

    fn padded(&self, c: Cell) -> usize {
        (c.j as usize + 1) * self.pw + c.i as usize + 1
    }

    /// Sets the values of `spans` (one per row, empty outside `rows`) in
    /// `buf` back to -inf.
    fn clear(buf: &mut [f64], pw: usize, spans: &[Span], rows: std::ops::Range<usize>) {
        for (j, span) in spans.iter().enumerate().take(rows.end).skip(rows.start) {
            if !span.is_empty() {
                let at = (j + 1) * pw + span.lo as usize + 1;
                buf[at..at + span.width()].fill(f64::NEG_INFINITY);
            }
        }
    }

    /// Sets the values of `old` (one span per row) in `buf` back to -inf
    /// where `new` does not cover them: the pass is about to write all of
    /// `new`, and spans move by a cell or so from slot to slot, so this
    /// writes a few cells per row instead of every one. `old` is empty
    /// outside `rows`.
    fn clear_outside(
        buf: &mut [f64],
        pw: usize,
        old: &[Span],
        new: &[Span],
        rows: std::ops::Range<usize>,
    ) {
        let pairs = old.iter().zip(new).enumerate();
        for (j, (old, new)) in pairs.take(rows.end).skip(rows.start) {
            if old.is_empty() {
                continue;
            }
            let row = (j + 1) * pw + 1;
            let (lo, hi) = (old.lo as usize, old.hi as usize);
            if new.is_empty() {
                buf[row + lo..=row + hi].fill(f64::NEG_INFINITY);
                continue;
            }
            let (keep_lo, keep_hi) = (new.lo as usize, new.hi as usize);
            if lo < keep_lo {
                buf[row + lo..row + keep_lo.min(hi + 1)].fill(f64::NEG_INFINITY);
            }
            if hi > keep_hi {
                buf[row + lo.max(keep_hi + 1)..=row + hi].fill(f64::NEG_INFINITY);
            }
        }
    }
}

/// What a plan's searches find, which depends on the lattice, the free
/// cells, the two ends and N, never on SE or the holds: the spans of every
/// slot. A fleet plans the same few tasks in trial after trial with a new
/// radio map each time (the paper's fleet about 600 tasks in all), and the
/// two breadth-first searches and the spans were a third of its plans; the
/// memo keeps them per thread, keyed by the lattice and the free mask
/// itself (compared in full) and by (start, goal, N). Plans against holds
/// search anew: they need every cell's distances for the masks, which
/// would double a frame's size.
#[derive(Default)]
struct FrameMemo {
    lattice: (u32, u32),
    free: Vec<bool>,
    frames: HashMap<(usize, usize, usize), Frame>,
    /// Tasks in the order they were first kept, for forgetting the oldest.
    order: VecDeque<(usize, usize, usize)>,
    bytes: usize,
}

/// One task's spans, compactly: per slot its rows, and the columns of
/// each of those rows' spans (lattices of up to 2^16 - 1 columns; wider
/// ones are not kept).
struct Frame {
    /// Whether the goal is within N - 1 moves of the start.
    feasible: bool,
    /// [`Workspace::search_bytes`] when the task was searched.
    search_bytes: usize,
    slot_rows: Vec<(u32, u32)>,
    /// (lo, hi) of rows first..=last of every slot, slot after slot.
    columns: Vec<[u16; 2]>,
}

/// The memo keeps at most this many bytes of frames per thread.
const FRAME_BYTES: usize = 32 << 20;

impl Frame {
    fn bytes(&self) -> usize {
        size_of_val(&self.slot_rows[..]) + size_of_val(&self.columns[..])
    }

    /// The frame of the spans in `ws`, if the lattice is narrow enough.
    fn of(ws: &Workspace, feasible: bool, rows: usize) -> Option<Frame> {
        let narrow = |v: u32| u16::try_from(v).ok();
        if ws.pw > usize::from(u16::MAX) {
            return None;
        }
        let mut columns = Vec::new();
        if feasible {
            for (n, &(first, last)) in ws.slot_rows.iter().enumerate() {
                for j in first..=last {
                    let span = ws.spans[n * rows + j as usize];
                    // Empty spans are (u32::MAX, 0): kept as (u16::MAX, 0).
                    columns.push([narrow(span.lo).unwrap_or(u16::MAX), narrow(span.hi)?]);
                }
            }
        }
        Some(Frame {
            feasible,
            search_bytes: ws.search_bytes(),
            slot_rows: if feasible {
                ws.slot_rows.clone()
            } else {
                Vec::new()
            },
            columns,
        })
    }

    /// Writes the frame's spans and rows, as [`find_spans`] would have.
    fn restore(
        &self,
        spans: &mut Vec<Span>,
        slot_rows: &mut Vec<(u32, u32)>,
        rows: usize,
        slots: usize,
    ) {
        empty_spans(spans, slot_rows, rows, slots);
        slot_rows.extend_from_slice(&self.slot_rows);
        let mut columns = self.columns.iter();
        for (n, &(first, last)) in self.slot_rows.iter().enumerate() {
            for j in first..=last {
                let Some(&[lo, hi]) = columns.next() else {
                    return;
                };
                if lo != u16::MAX {
                    spans[n * rows + j as usize] = Span {
                        lo: u32::from(lo),
                        hi: u32::from(hi),
                        kept_at: 0,
                    };
                }
            }
        }
    }
}

impl FrameMemo {
    /// Forgets every frame unless they belong to this lattice and mask.
    fn sync(&mut self, geometry: &GridGeometry, free: &[bool]) {
        // Two lattices of one size but other shapes can share a mask.
        let lattice = (geometry.nx(), geometry.ny());
        if self.lattice != lattice || self.free.as_slice() != free {
            self.lattice = lattice;
            self.free.clear();
            self.free.extend_from_slice(free);
            self.frames.clear();
            self.order.clear();
            self.bytes = 0;
        }
    }

    /// Keeps `frame`, forgetting the oldest beyond the limit.
    fn keep(&mut self, task: (usize, usize, usize), frame: Frame) {
        self.bytes += frame.bytes();
        if let Some(old) = self.frames.insert(task, frame) {
            self.bytes -= old.bytes();
        } else {
            self.order.push_back(task);
        }
        while self.bytes > FRAME_BYTES {
            let Some(oldest) = self.order.pop_front() else {
                break;
            };
            if let Some(gone) = self.frames.remove(&oldest) {
                self.bytes -= gone.bytes();
            }
        }
    }
}

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
    /// K chosen by the caller instead of [`stride`], if set.
    static KEPT_EVERY: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
    /// Whether plans may take their spans from [`FrameMemo`].
    static FRAMES_ON: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
    /// Pieces per slot chosen by the caller instead of [`split_for`], if set.
    static PIECES: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// Runs `f` with every plan of this thread searching anew: no spans from
/// the plans before, no A* path for P from its memo
/// ([`astar_planner::without_path_memo`]). The plans are the same; for
/// benchmarks of a first plan, and tests that compare.
pub fn without_memos<T>(f: impl FnOnce() -> T) -> T {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            FRAMES_ON.set(self.0);
        }
    }
    let _restore = Restore(FRAMES_ON.replace(false));
    astar_planner::without_path_memo(f)
}

/// Runs `f` with every plan of this thread keeping the values of one slot
/// in `k` (at least 1) instead of the K the planner would choose. Plans are
/// the same for every K, bit for bit (the module documentation says why);
/// only time and memory change. For tests that pin this, and for measuring.
pub fn with_kept_every<T>(k: usize, f: impl FnOnce() -> T) -> T {
    with_setting(&KEPT_EVERY, k.max(1), f)
}

/// Runs `f` with every plan of this thread cutting each slot's rows into
/// `pieces` (at least 1) pieces, however few cells they have, on rayon's
/// threads, instead of the split the planner would choose (one piece for
/// all but big plans). Plans are the same for every split, bit for bit;
/// for the tests that pin this.
pub fn with_pieces<T>(pieces: usize, f: impl FnOnce() -> T) -> T {
    with_setting(&PIECES, pieces.max(1), f)
}

type Setting = std::thread::LocalKey<std::cell::Cell<Option<usize>>>;

/// Runs `f` with this thread's `setting` at `value`, then puts back what it
/// was, even if `f` panics.
fn with_setting<T>(setting: &'static Setting, value: usize, f: impl FnOnce() -> T) -> T {
    struct Restore(&'static Setting, Option<usize>);
    impl Drop for Restore {
        fn drop(&mut self) {
            self.0.set(self.1);
        }
    }
    let _restore = Restore(setting, setting.replace(Some(value)));
    f()
}

/// Breadth-first search over free cells (finite `se`) from `from`, labelling
/// only cells within `budget` moves; with `other` (distances from another
/// cell), only cells whose two distances add up to at most `budget`. `dist`
/// must be all [`FAR`] on entry; `queue` ends up holding the labelled cells
/// (padded indices), so that the caller can reset them.
///
/// The pruning keeps the labels exact: every cell on a shortest path to a
/// labelled cell c has a sum of distances no larger than c's.
fn bfs(
    se: &[f64],
    pw: usize,
    from: usize,
    budget: u32,
    dist: &mut [u32],
    queue: &mut Vec<u32>,
    other: Option<&[u32]>,
) {
    let offsets = [
        1,
        -1,
        pw as isize,
        -(pw as isize),
        pw as isize + 1,
        pw as isize - 1,
        -(pw as isize) + 1,
        -(pw as isize) - 1,
    ];
    queue.clear();
    queue.push(from as u32);
    dist[from] = 0;
    let mut head = 0;
    while head < queue.len() {
        let k = queue[head] as usize;
        head += 1;
        let d = dist[k] + 1;
        if d > budget {
            continue;
        }
        for off in offsets {
            // Never off the buffer: free cells are inside the padding.
            let m = k.wrapping_add_signed(off);
            let within = other.is_none_or(|o| o[m] != FAR && o[m] <= budget - d);
            if dist[m] == FAR && se[m] != f64::NEG_INFINITY && within {
                dist[m] = d;
                queue.push(m as u32);
            }
        }
    }
}

/// The fewest moves from `start` to `goal` through free cells, if any.
pub(crate) fn fewest_moves(map: &dyn PlanningMap, start: Cell, goal: Cell) -> Option<usize> {
    let geometry = map.geometry();
    let (pw, ph) = (geometry.nx() as usize + 2, geometry.ny() as usize + 2);
    let mut free = vec![f64::NEG_INFINITY; pw * ph];
    for (k, &f) in map.free_mask().iter().enumerate() {
        let c = geometry.cell(k);
        if f {
            free[(c.j as usize + 1) * pw + c.i as usize + 1] = 0.0;
        }
    }
    let at = |c: Cell| (c.j as usize + 1) * pw + c.i as usize + 1;
    if free[at(start)] != 0.0 {
        return None;
    }
    let mut dist = vec![FAR; pw * ph];
    bfs(
        &free,
        pw,
        at(start),
        FAR - 1,
        &mut dist,
        &mut Vec::new(),
        None,
    );
    (dist[at(goal)] != FAR).then(|| dist[at(goal)] as usize)
}

/// The larger of two values that are never NaN. Written as a comparison
/// (not `f64::max`, which must handle NaN) it is one `maxpd` per two lanes.
#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The horizontal 3-max of one padded row: `row` holds the values of
/// columns lo - 1 ..= hi + 1, `out` gets one max per column lo..=hi.
#[inline]
fn row_pass(row: &[f64], out: &mut [f64]) {
    let w = out.len();
    let (left, mid, right) = (&row[..w], &row[1..w + 1], &row[2..w + 2]);
    for (((out, &l), &m), &r) in out.iter_mut().zip(left).zip(mid).zip(right) {
        *out = max(max(l, m), r);
    }
}

/// The vertical 3-max of three row maxima, plus SE: V_n over one span.
/// The max is exact whatever the order of its operands, so the values are
/// those of the nine-move max of eq. (8).
#[inline]
fn column_pass(below: &[f64], here: &[f64], above: &[f64], se: &[f64], out: &mut [f64]) {
    let w = out.len();
    let (below, here, above, se) = (&below[..w], &here[..w], &above[..w], &se[..w]);
    for x in 0..w {
        out[x] = se[x] + max(max(below[x], here[x]), above[x]);
    }
}

/// The result of the DP: one cell per slot and V_1(start).
#[derive(Clone, Debug, PartialEq)]
pub struct DpPlan {
    /// `u[1..N]`: `cells[0]` is the start, the last the goal.
    pub cells: Vec<Cell>,
    /// Σ SE over `cells`, summed from the last slot to the first (it is
    /// V_1(start), accumulated by the backward pass in that order).
    pub objective: f64,
    /// The work of the plan: Σ over slots of the cells the backward pass visited.
    pub slot_cells: usize,
    /// Bytes of the values kept to recover the path: every K-th slot's
    /// (see [`DpPlan::kept_every`]) plus the walk's recomputed stretch.
    pub kept_bytes: usize,
    /// K: the values of one slot in K are kept.
    pub kept_every: usize,
    /// Bytes of DP buffers this plan used: values, SE and distances over the
    /// padded lattice, the span table, the kept values and smaller scratch (A*'s
    /// buffers come on top). The thread keeps them for its next plan.
    pub workspace_bytes: usize,
    /// Slot-cells the pass would visit that other agents hold: the mask's
    /// size (0 without reservations).
    pub masked_slot_cells: usize,
}

/// Runs the DP, keeping clear of `conflicts` if given. The caller has checked
/// the cells and the SE slice; returns `None` when no trajectory exists (goal
/// unreachable, too few slots, or every trajectory conflicted), which the
/// caller then explains.
pub(crate) fn solve(
    map: &dyn PlanningMap,
    se: &[f64],
    start: Cell,
    goal: Cell,
    slots: usize,
    conflicts: Option<&Conflicts>,
) -> Result<Option<DpPlan>, DpError> {
    let geometry = *map.geometry();
    let free = map.free_mask();
    let (s, g) = (geometry.index(start), geometry.index(goal));
    if !free[s] || !free[g] || slots == 0 {
        return Ok(None);
    }
    if slots == 1 {
        let held = conflicts.is_some_and(|c| !c.is_free(start, 1, 1));
        return Ok((s == g && !held).then(|| DpPlan {
            cells: vec![start],
            objective: se[s],
            slot_cells: 1,
            kept_bytes: 0,
            kept_every: 1,
            workspace_bytes: 0,
            masked_slot_cells: 0,
        }));
    }
    let rows = geometry.ny() as usize;
    let table = slots.saturating_mul(rows);
    let too_many = |slot_cells| DpError::TooManySlotCells {
        slot_cells,
        limit: MAX_SLOT_CELLS,
    };
    // Refuse absurd N before allocating anything of its size.
    if table > MAX_SLOT_CELLS {
        return Err(too_many(table));
    }
    WORKSPACE.with_borrow_mut(|ws| {
        ws.prepare(&geometry);
        let Some(reach) = reach(&geometry, start, goal, slots) else {
            return Ok(None);
        };
        fill_se(ws, &geometry, free, se, reach)?;
        ws.frames.sync(&geometry, free);
        let task = (s, g, slots);
        let remembered = (FRAMES_ON.get() && conflicts.is_none())
            .then(|| ws.frames.frames.get(&task))
            .flatten();
        let (feasible, search_bytes) = match remembered {
            Some(frame) => {
                frame.restore(&mut ws.spans, &mut ws.slot_rows, rows, slots);
                (frame.feasible, frame.search_bytes)
            }
            None => {
                let feasible = find_spans(ws, rows, start, goal, slots);
                if let Some(frame) = Frame::of(ws, feasible, rows) {
                    ws.frames.keep(task, frame);
                }
                (feasible, ws.search_bytes())
            }
        };
        let found = Found {
            feasible,
            search_bytes,
        };
        plan_in_frame(ws, found, start, goal, slots, se[g], conflicts)
    })
}

/// What the searches of a plan found, or its remembered frame.
struct Found {
    /// Whether the goal is in reach at all.
    feasible: bool,
    search_bytes: usize,
}

/// The plan once the spans are known.
fn plan_in_frame(
    ws: &mut Workspace,
    Found {
        feasible,
        search_bytes,
    }: Found,
    start: Cell,
    goal: Cell,
    slots: usize,
    se_goal: f64,
    conflicts: Option<&Conflicts>,
) -> Result<Option<DpPlan>, DpError> {
    let rows = ws.ph - 2;
    let table = slots.saturating_mul(rows);
    let too_many = |slot_cells| DpError::TooManySlotCells {
        slot_cells,
        limit: MAX_SLOT_CELLS,
    };
    if !feasible {
        return Ok(None);
    }
    let masked_slot_cells = match conflicts {
        Some(conflicts) => find_conflicts(ws, conflicts, slots),
        None => {
            ws.blocked_at.clear();
            0
        }
    };
    let slot_cells = lay_out_kept(ws, rows, slots);
    if slot_cells + table > MAX_SLOT_CELLS {
        clear_values(ws, rows, slots);
        return Err(too_many(slot_cells + table));
    }
    let split = split_for(slot_cells, slots);
    ws.pieces = 0;
    let objective = if split.pieces > 1 && rayon::current_thread_index().is_none() {
        // Onto a pool thread, so that handing out pieces is cheap.
        rayon::scope(|_| backward_pass(ws, start, goal, slots, se_goal, split))
    } else {
        backward_pass(ws, start, goal, slots, se_goal, split)
    };
    if objective == f64::NEG_INFINITY {
        // Every trajectory meets another agent's hold (without
        // reservations this cannot happen once the searches found the
        // goal in time).
        clear_values(ws, rows, slots);
        return Ok(None);
    }
    let cells = forward_walk(ws, start, goal, slots, se_goal);
    debug_assert_eq!(cells.last(), Some(&goal));
    clear_values(ws, rows, slots);
    let kept_bytes = size_of_val(&ws.kept[..]) + size_of_val(&ws.window[..]);
    Ok(Some(DpPlan {
        cells,
        objective,
        slot_cells,
        kept_bytes,
        kept_every: ws.stride,
        workspace_bytes: ws.bytes(search_bytes, conflicts.is_some()),
        masked_slot_cells,
    }))
}

/// The box of cells within N - 1 moves of both the start and the goal when
/// nothing is in the way (lattice columns i0..=i1, rows j0..=j1), or `None`
/// if there is no such cell. No search or pass of the plan reaches beyond it.
fn reach(geometry: &GridGeometry, start: Cell, goal: Cell, slots: usize) -> Option<[u32; 4]> {
    let r = u32::try_from(slots - 1).unwrap_or(u32::MAX);
    let lo = |a: u32, b: u32| a.saturating_sub(r).max(b.saturating_sub(r));
    let hi = |a: u32, b: u32, len: u32| a.saturating_add(r).min(b.saturating_add(r)).min(len - 1);
    let (i0, i1) = (lo(start.i, goal.i), hi(start.i, goal.i, geometry.nx()));
    let (j0, j1) = (lo(start.j, goal.j), hi(start.j, goal.j, geometry.ny()));
    (i0 <= i1 && j0 <= j1).then_some([i0, i1, j0, j1])
}

/// Copies SE into the padded lattice, -inf on blocked cells, over the box
/// `reach` only, and fences the box with a ring of -inf. A cell beyond the
/// box is more than N - 1 moves from the start or the goal, and so is every
/// cell a shortest path through it could serve: fenced in, the searches
/// label exactly the cells that matter, no span leaves the box, and what the
/// buffer holds beyond the fence (an earlier plan's SE) is never read.
///
/// # Errors
/// [`DpError::NonFiniteSe`] for a free cell of the box whose SE is not finite.
fn fill_se(
    ws: &mut Workspace,
    geometry: &GridGeometry,
    free: &[bool],
    se: &[f64],
    reach: [u32; 4],
) -> Result<(), DpError> {
    let nx = geometry.nx() as usize;
    let [i0, i1, j0, j1] = reach.map(|v| v as usize);
    let w = i1 - i0 + 1;
    // The check is folded into a flag, not a branch, so the copy vectorises;
    // the offending cell is looked up only when there is one.
    let mut bad = false;
    for j in j0..=j1 {
        let (from, to) = (j * nx + i0, (j + 1) * ws.pw + i0 + 1);
        let cells = ws.se[to..to + w].iter_mut().zip(&se[from..from + w]);
        for ((out, &v), &f) in cells.zip(&free[from..from + w]) {
            bad |= f & !v.is_finite();
            *out = if f { v } else { f64::NEG_INFINITY };
        }
    }
    // The fence: padded rows j0 and j1 + 2, padded columns i0 and i1 + 2.
    let pw = ws.pw;
    for pj in [j0, j1 + 2] {
        ws.se[pj * pw + i0..=pj * pw + i1 + 2].fill(f64::NEG_INFINITY);
    }
    for pj in j0 + 1..=j1 + 1 {
        ws.se[pj * pw + i0] = f64::NEG_INFINITY;
        ws.se[pj * pw + i1 + 2] = f64::NEG_INFINITY;
    }
    if !bad {
        return Ok(());
    }
    let k = (j0..=j1)
        .flat_map(|j| j * nx + i0..=j * nx + i1)
        .find(|&k| free[k] && !se[k].is_finite())
        .unwrap_or_default();
    Err(DpError::NonFiniteSe {
        cell: geometry.cell(k),
        value: se[k],
    })
}

/// Breadth-first searches from the start and the goal, then the span of
/// every (slot, row) (see the module documentation) and the cells with
/// ds + dg <= N - 1 with their distances. Returns whether the goal is within
/// N - 1 moves of the start; the distance buffers are left all [`FAR`].
fn find_spans(ws: &mut Workspace, rows: usize, start: Cell, goal: Cell, slots: usize) -> bool {
    let budget = u32::try_from(slots - 1).unwrap_or(FAR - 1).min(FAR - 1);
    let (s, g, pw) = (ws.padded(start), ws.padded(goal), ws.pw);
    bfs(
        &ws.se,
        pw,
        g,
        budget,
        &mut ws.to_goal,
        &mut ws.queue_g,
        None,
    );
    if ws.to_goal[s] == FAR {
        reset(&mut ws.to_goal, &ws.queue_g);
        return false;
    }
    // From the start, only the cells with ds + dg <= N - 1: no other cell can
    // be on a trajectory, and the spans below consider these cells alone.
    bfs(
        &ws.se,
        pw,
        s,
        budget,
        &mut ws.from_start,
        &mut ws.queue_s,
        Some(&ws.to_goal),
    );

    // The box of those cells.
    let (i0, i1, j0, j1) =
        ws.queue_s
            .iter()
            .fold((usize::MAX, 0, usize::MAX, 0), |(i0, i1, j0, j1), &k| {
                let (j, i) = (k as usize / pw, k as usize % pw);
                (i0.min(i), i1.max(i), j0.min(j), j1.max(j))
            });

    empty_spans(&mut ws.spans, &mut ws.slot_rows, rows, slots);
    ws.slot_rows.resize(slots, (u32::MAX, 0));
    // All empty between rows: each row empties what it used.
    for hull in [&mut ws.hull_s, &mut ws.hull_g] {
        hull.clear();
        hull.resize(slots, Span::EMPTY);
    }
    // Padded rows j0..=j1, padded columns i0..=i1.
    for pj in j0..=j1 {
        let row = pj * pw;
        // hull[d]: the span of the row's cells at distance d, then (after
        // the running union) at distance <= d, for d from the least to the
        // most distance of the row (beyond the most it stays the same).
        let (mut least_s, mut least_g, mut most_s, mut most_g) = (FAR, FAR, 0, 0);
        let cells = row + i0..=row + i1;
        for (k, (&ds, &dg)) in cells
            .clone()
            .zip(ws.from_start[cells.clone()].iter().zip(&ws.to_goal[cells]))
        {
            if ds != FAR {
                let i = Span::at((k - row - 1) as u32);
                ws.hull_s[ds as usize] = ws.hull_s[ds as usize].union(i);
                ws.hull_g[dg as usize] = ws.hull_g[dg as usize].union(i);
                (least_s, least_g) = (least_s.min(ds), least_g.min(dg));
                (most_s, most_g) = (most_s.max(ds), most_g.max(dg));
            }
        }
        if least_s == FAR {
            continue;
        }
        let (least_s, least_g) = (least_s as usize, least_g as usize);
        let (most_s, most_g) = (most_s as usize, most_g as usize);
        for (hull, least, most) in [
            (&mut ws.hull_s, least_s, most_s),
            (&mut ws.hull_g, least_g, most_g),
        ] {
            for d in least + 1..=most {
                hull[d] = hull[d].union(hull[d - 1]);
            }
        }
        // Non-empty only for n - 1 >= least_s and N - n >= least_g.
        let j = (pj - 1) as u32;
        for n in least_s + 1..=slots.saturating_sub(least_g) {
            let span =
                ws.hull_s[(n - 1).min(most_s)].intersection(ws.hull_g[(slots - n).min(most_g)]);
            if !span.is_empty() {
                ws.spans[(n - 1) * rows + j as usize] = span;
                let r = &mut ws.slot_rows[n - 1];
                *r = (r.0.min(j), r.1.max(j));
            }
        }
        ws.hull_s[least_s..=most_s].fill(Span::EMPTY);
        ws.hull_g[least_g..=most_g].fill(Span::EMPTY);
    }
    ws.labelled.clear();
    ws.labelled.extend(
        ws.queue_s
            .iter()
            .map(|&k| (k, ws.from_start[k as usize], ws.to_goal[k as usize])),
    );
    reset(&mut ws.from_start, &ws.queue_s);
    reset(&mut ws.to_goal, &ws.queue_g);
    true
}

/// The blocked slot-cells of the cells with ds + dg <= N - 1 (those the start
/// search labelled, [`Workspace::labelled`]), over each one's slots ds + 1 ..= N - dg, laid out per
/// slot (see the module documentation); returns how many there are.
fn find_conflicts(ws: &mut Workspace, conflicts: &Conflicts, slots: usize) -> usize {
    let pw = ws.pw;
    ws.blocked_runs.clear();
    for &(k, ds, dg) in &ws.labelled {
        let (lo, hi) = (ds as usize + 1, slots - dg as usize);
        let (j, i) = (k as usize / pw - 1, k as usize % pw - 1);
        let cell = Cell::new(i as u32, j as u32);
        let runs = &mut ws.blocked_runs;
        conflicts.slot_runs(cell, lo, hi, slots, &mut |first, last, free| {
            if !free {
                // Slot numbers fit: N x rows is below MAX_SLOT_CELLS.
                runs.push((k, first as u32, last as u32));
            }
        });
    }
    // Counting sort by slot. A run adds one to the count of each of its
    // slots: +1 at its first and -1 after its last (modulo 2^32, the counts
    // being below it), summed twice over, make the counts and then where each
    // slot's cells start.
    ws.blocked_at.clear();
    ws.blocked_at.resize(slots + 2, 0);
    for &(_, first, last) in &ws.blocked_runs {
        let (up, down) = (first as usize, last as usize + 1);
        ws.blocked_at[up] = ws.blocked_at[up].wrapping_add(1);
        ws.blocked_at[down] = ws.blocked_at[down].wrapping_sub(1);
    }
    ws.blocked_at.pop();
    let (mut count, mut total) = (0u32, 0u32);
    for at in &mut ws.blocked_at {
        count = count.wrapping_add(*at);
        *at = total;
        total += count;
    }
    // blocked_at[n] is now where slot n's cells start; filling moves it to
    // where they end, which is slot n + 1's start.
    ws.blocked.clear();
    ws.blocked.resize(total as usize, 0);
    for &(k, first, last) in &ws.blocked_runs {
        for n in first..=last {
            let at = &mut ws.blocked_at[n as usize];
            ws.blocked[*at as usize] = k;
            *at += 1;
        }
    }
    total as usize
}

/// The padded indices of the cells blocked at slot `n`; none without
/// reservations.
fn blocked_at_slot(ws: &Workspace, n: usize) -> std::ops::Range<usize> {
    match ws.blocked_at.get(n - 1..=n) {
        Some(&[from, to]) => from as usize..to as usize,
        _ => 0..0,
    }
}

/// Leaves `spans` a table of `slots` x `rows` empty spans and `slot_rows`
/// empty. Every span outside the rows `slot_rows` gives its slot is empty
/// (the table's invariant between plans), so only those rows are reset:
/// a plan's rows are often a few of the lattice's.
fn empty_spans(spans: &mut Vec<Span>, slot_rows: &mut Vec<(u32, u32)>, rows: usize, slots: usize) {
    for n in 1..=slot_rows.len() {
        let used = rows_of(slot_rows, n);
        let at = (n - 1) * rows;
        spans[at + used.start..at + used.end].fill(Span::EMPTY);
    }
    slot_rows.clear();
    // Its length, not only its content, is that of a fresh table: the plan
    // reports the bytes in use.
    spans.truncate(slots * rows);
    spans.resize(slots * rows, Span::EMPTY);
}

/// The lattice rows of slot `n`'s spans, first..=last (empty for a slot
/// without cells): the span table holds empty spans in every other row.
fn rows_of(slot_rows: &[(u32, u32)], n: usize) -> std::ops::Range<usize> {
    match slot_rows.get(n - 1) {
        Some(&(first, last)) if first <= last => first as usize..last as usize + 1,
        _ => 0..0,
    }
}

/// Sets the distances of the cells a search reached back to [`FAR`].
fn reset(dist: &mut [u32], reached: &[u32]) {
    for &k in reached {
        dist[k as usize] = FAR;
    }
}

/// K for a plan of `slot_cells` over `slots` slots. The walk recomputes
/// about (4/3)·K² cells per slot and the pass keeps 1/K of its values, so
/// K ~ sqrt(cells per slot / 64) keeps the first near a fiftieth of the pass
/// and the second far below a byte per slot-cell on big halls.
fn stride(slot_cells: usize, slots: usize) -> usize {
    let per_slot = slot_cells / slots.max(1);
    (per_slot / 64).isqrt().clamp(1, 1 << 10)
}

/// Whether the pass keeps the values of slot `n`: slots 1 + K, 1 + 2K, ...
/// below N (V_N is the goal's SE alone, which the walk knows).
fn is_kept(n: usize, slots: usize, stride: usize) -> bool {
    n > 1 && n < slots && (n - 1).is_multiple_of(stride)
}

/// Chooses K, gives every span of a kept slot its place in the kept values
/// and sizes them; returns the slot-cells of the plan (all N slots).
fn lay_out_kept(ws: &mut Workspace, rows: usize, slots: usize) -> usize {
    let cells: usize = (1..=slots)
        .map(|n| {
            let used = rows_of(&ws.slot_rows, n);
            let slot = &ws.spans[(n - 1) * rows..n * rows];
            slot[used].iter().map(Span::width).sum::<usize>()
        })
        .sum();
    ws.stride = KEPT_EVERY.get().unwrap_or_else(|| stride(cells, slots));
    let mut kept = 0usize;
    for n in (1 + ws.stride..slots).step_by(ws.stride) {
        let used = rows_of(&ws.slot_rows, n);
        for span in &mut ws.spans[(n - 1) * rows..n * rows][used] {
            // Below the slot-cell limit, so it fits (the caller checks).
            span.kept_at = u32::try_from(kept).unwrap_or(u32::MAX);
            kept += span.width();
        }
    }
    if cells + slots * rows <= MAX_SLOT_CELLS {
        ws.kept.clear();
        ws.kept.resize(kept, f64::NEG_INFINITY);
    }
    cells
}

/// Leaves both value buffers at -inf for the next plan.
fn clear_values(ws: &mut Workspace, rows: usize, slots: usize) {
    for n in 1..=slots.min(2) {
        let spans = &ws.spans[(n - 1) * rows..n * rows];
        let used = rows_of(&ws.slot_rows, n);
        Workspace::clear(&mut ws.next, ws.pw, spans, used.clone());
        Workspace::clear(&mut ws.cur, ws.pw, spans, used);
    }
}

/// The fewest cells a piece of a slot's sweep is given: below about ten
/// microseconds of work, handing a piece to another thread costs more than
/// it saves. The paper's slots (about 700 cells) are never split.
const MIN_PIECE_CELLS: usize = 8192;

/// How a plan's slots are cut for its passes: into at most `pieces`
/// pieces of at least `min_cells` cells each.
#[derive(Clone, Copy)]
struct Split {
    pieces: usize,
    min_cells: usize,
}

/// The split of a plan over `slots` slots and `slot_cells` slot-cells: one
/// piece (one thread) unless the plan is big and not itself running on a
/// pool thread. A plan inside a pool (a fleet's trials run on rayon) stays
/// on its thread: its workspace is that thread's, and a thread that waits
/// for a piece may pick up another trial's plan meanwhile, which would need
/// the same workspace. The split changes no value (docs/model.md §3,
/// "Threads"), only where it is computed.
fn split_for(slot_cells: usize, slots: usize) -> Split {
    if let Some(pieces) = PIECES.get() {
        return Split {
            pieces,
            min_cells: 1,
        };
    }
    let big = slot_cells / slots.max(1) >= 2 * MIN_PIECE_CELLS;
    let pieces = if big && rayon::current_thread_index().is_none() {
        rayon::current_num_threads().max(1)
    } else {
        1
    };
    Split {
        pieces,
        min_cells: MIN_PIECE_CELLS,
    }
}

/// Eq. (8) from slot N - 1 down to 1, keeping every K-th slot's values;
/// returns V_1(start). Each slot's rows are swept in up to `pieces` pieces
/// of similar work, on rayon's threads when there are several.
fn backward_pass(
    ws: &mut Workspace,
    start: Cell,
    goal: Cell,
    slots: usize,
    se_goal: f64,
    split: Split,
) -> f64 {
    let pw = ws.pw;
    let rows = ws.ph - 2;
    let goal_at = ws.padded(goal);
    // The buffers are -inf everywhere when a plan starts.
    ws.next[goal_at] = se_goal;
    for k in blocked_at_slot(ws, slots) {
        ws.next[ws.blocked[k] as usize] = f64::NEG_INFINITY;
    }
    while ws.rings.len() < split.pieces {
        ws.rings.push(std::array::from_fn(|_| RowMax {
            lo: 0,
            max: vec![f64::NEG_INFINITY; pw],
        }));
    }
    ws.pieces = ws.pieces.max(1);
    let mut bounds = Vec::new();

    for n in (1..slots).rev() {
        let spans = &ws.spans[(n - 1) * rows..n * rows];
        // `cur` still holds V_{n+2}: reset what V_n will not overwrite.
        if n + 2 <= slots {
            let old = &ws.spans[(n + 1) * rows..(n + 2) * rows];
            let used = rows_of(&ws.slot_rows, n + 2);
            Workspace::clear_outside(&mut ws.cur, pw, old, spans, used);
        }
        let used = rows_of(&ws.slot_rows, n);
        if !used.is_empty() {
            split_rows(spans, used.clone(), split, &mut bounds);
            ws.pieces = ws.pieces.max(bounds.len() - 1);
            let pass = Pass {
                next: &ws.next,
                se: &ws.se,
                pw,
                spans,
            };
            // The output rows' padded rows first + 1 ..= last + 1, cut at the
            // pieces' bounds.
            let mut out = &mut ws.cur[(used.start + 1) * pw..(used.end + 1) * pw];
            if let [_, _] = bounds[..] {
                sweep(&pass, used.clone(), &mut ws.rings[0], out);
            } else {
                let mut work = Vec::with_capacity(bounds.len() - 1);
                for (piece, ring) in bounds.windows(2).zip(ws.rings.iter_mut()) {
                    let rows = piece[0]..piece[1];
                    let (here, rest) = std::mem::take(&mut out).split_at_mut(rows.len() * pw);
                    out = rest;
                    work.push((rows, ring, here));
                }
                run_pieces(&pass, &mut work);
            }
        }
        for k in blocked_at_slot(ws, n) {
            ws.cur[ws.blocked[k] as usize] = f64::NEG_INFINITY;
        }
        if is_kept(n, slots, ws.stride) {
            for (j, span) in spans.iter().enumerate().take(used.end).skip(used.start) {
                let (w, to) = (span.width(), span.kept_at as usize);
                if w > 0 {
                    let from = (j + 1) * pw + span.lo as usize + 1;
                    ws.kept[to..to + w].copy_from_slice(&ws.cur[from..from + w]);
                }
            }
        }
        std::mem::swap(&mut ws.cur, &mut ws.next);
    }
    ws.next[ws.padded(start)]
}

/// Cuts the rows `used` into at most `split.pieces` runs of about equal
/// work (cells of their spans, plus one per row), each of at least
/// `split.min_cells`: `bounds` gets their first rows and then `used.end`.
fn split_rows(spans: &[Span], used: std::ops::Range<usize>, split: Split, bounds: &mut Vec<usize>) {
    bounds.clear();
    bounds.push(used.start);
    if split.pieces > 1 {
        let total: usize = spans[used.clone()].iter().map(|s| s.width() + 1).sum();
        let pieces = split.pieces.min(total / split.min_cells).max(1);
        let mut done = 0;
        for j in used.clone() {
            done += spans[j].width() + 1;
            // Cut after row j once its share of the work is done.
            let cut = bounds.len();
            if cut < pieces && done * pieces >= total * cut {
                bounds.push(j + 1);
            }
        }
    }
    if bounds.last() != Some(&used.end) {
        bounds.push(used.end);
    }
}

/// What every piece of one slot's sweep reads.
struct Pass<'a> {
    /// V_{n+1} on the padded lattice.
    next: &'a [f64],
    se: &'a [f64],
    pw: usize,
    /// Slot n's span of every lattice row.
    spans: &'a [Span],
}

/// One piece: its output rows, its 3-max rows and its part of V_n (the
/// padded rows of its output rows).
type Piece<'a> = (std::ops::Range<usize>, &'a mut [RowMax; 3], &'a mut [f64]);

/// Sweeps the pieces, halves on rayon's threads.
fn run_pieces(pass: &Pass, pieces: &mut [Piece]) {
    match pieces {
        [] => {}
        [(rows, ring, out)] => sweep(pass, rows.clone(), ring, out),
        _ => {
            let (a, b) = pieces.split_at_mut(pieces.len() / 2);
            rayon::join(|| run_pieces(pass, a), || run_pieces(pass, b));
        }
    }
}

/// V_n over the output rows `out_rows` of one slot, written to `out`, which
/// holds their padded rows. The sweep takes lattice rows q = first - 1 ..=
/// last + 1: the horizontal max of row q (over the union of the spans of
/// the output rows next to it) goes to ring slot (q + 1) % 3; once rows
/// j - 1, j, j + 1 are in, the output row j = q - 1 is done. The values do
/// not depend on how the rows are cut: each is the same max and sum.
fn sweep(pass: &Pass, out_rows: std::ops::Range<usize>, ring: &mut [RowMax; 3], out: &mut [f64]) {
    let Pass {
        next,
        se,
        pw,
        spans,
    } = *pass;
    let (first, last) = (out_rows.start as i64, out_rows.end as i64 - 1);
    let base = (out_rows.start + 1) * pw;
    for q in first - 1..=last + 1 {
        let need = span_in(spans, q - 1)
            .union(span_in(spans, q))
            .union(span_in(spans, q + 1));
        let padded_row = (q + 1) as usize;
        let into = &mut ring[padded_row % 3];
        into.lo = need.lo;
        let w = need.width();
        if w > 0 {
            // Columns lo - 1 ..= hi + 1 of the padded row start at padded column lo.
            let at = padded_row * pw + need.lo as usize;
            row_pass(&next[at..at + w + 2], &mut into.max[..w]);
        }
        let j = q - 1;
        if j < first {
            continue;
        }
        let span = span_in(spans, j);
        let w = span.width();
        if w == 0 {
            continue;
        }
        let r = (j + 1) as usize;
        let take = |padded: usize| {
            let from = &ring[padded % 3];
            let off = (span.lo - from.lo) as usize;
            &from.max[off..off + w]
        };
        let at = r * pw + span.lo as usize + 1;
        column_pass(
            take(r - 1),
            take(r),
            take(r + 1),
            &se[at..at + w],
            &mut out[at - base..at - base + w],
        );
    }
}

/// The span of row `row` among one slot's spans, empty off the lattice.
fn span_in(spans: &[Span], row: i64) -> Span {
    usize::try_from(row)
        .ok()
        .and_then(|j| spans.get(j).copied())
        .unwrap_or(Span::EMPTY)
}

/// One row of a window: V_n = SE + the max over the 3 x 3 block of the
/// wider window's V_{n+1}, whose three rows hold columns lo - 1 ..= hi + 1.
#[inline]
fn window_row(from: [&[f64]; 3], se: &[f64], out: &mut [f64]) {
    let w = out.len();
    let [b, h, a] = from.map(|r| &r[..w + 2]);
    let se = &se[..w];
    for x in 0..w {
        let below = max(max(b[x], b[x + 1]), b[x + 2]);
        let here = max(max(h[x], h[x + 1]), h[x + 2]);
        let above = max(max(a[x], a[x + 1]), a[x + 2]);
        out[x] = se[x] + max(max(below, here), above);
    }
}

/// One stretch's window of slot `n0 + m`: the cells within m moves of its
/// first cell c0, a square of side 2m + 1 centred on c0, row-major.
#[derive(Clone, Copy)]
struct Window {
    /// Where it starts in the walk's buffer.
    at: usize,
    /// Its radius m.
    radius: i64,
    /// c0.
    i0: i64,
    j0: i64,
}

impl Window {
    fn side(self) -> usize {
        2 * self.radius as usize + 1
    }

    /// The buffer index of lattice cell (i, j), which must be within the radius.
    fn index(self, i: i64, j: i64) -> usize {
        let (x, y) = (i - self.i0 + self.radius, j - self.j0 + self.radius);
        self.at + y as usize * self.side() + x as usize
    }

    fn holds(self, i: i64, j: i64) -> bool {
        (i - self.i0).abs() <= self.radius && (j - self.j0).abs() <= self.radius
    }
}

/// Algorithm 1, lines 13-17: from the start, at every slot the best
/// neighbour by V_{n+1}, recomputed stretch by stretch from the kept slots
/// (see the module documentation).
fn forward_walk(
    ws: &mut Workspace,
    start: Cell,
    goal: Cell,
    slots: usize,
    se_goal: f64,
) -> Vec<Cell> {
    let (pw, rows) = (ws.pw, ws.ph - 2);
    let mut cells = Vec::with_capacity(slots);
    cells.push(start);
    let mut n0 = 1;
    while n0 < slots {
        // n0 is 1 or a kept slot, so the next kept slot (or N) is K on.
        let top = (n0 + ws.stride).min(slots);
        let reach = top - n0;
        let c0 = cells[cells.len() - 1];
        let (i0, j0) = (i64::from(c0.i), i64::from(c0.j));
        // Windows of radius 1..=reach, the widest first in the buffer.
        let mut windows = Vec::with_capacity(reach);
        let mut at = 0;
        for radius in (1..=reach as i64).rev() {
            let w = Window { at, radius, i0, j0 };
            at += w.side() * w.side();
            windows.push(w);
        }
        windows.reverse();
        ws.window.clear();
        ws.window.resize(at, f64::NEG_INFINITY);

        // The stretch's last slot, from the kept values (or the goal's SE).
        let last = windows[reach - 1];
        if top == slots {
            let (gi, gj) = (i64::from(goal.i), i64::from(goal.j));
            if last.holds(gi, gj) {
                ws.window[last.index(gi, gj)] = se_goal;
            }
        } else {
            let spans = &ws.spans[(top - 1) * rows..top * rows];
            for j in (j0 - last.radius).max(0)..=(j0 + last.radius).min(rows as i64 - 1) {
                let span = spans[j as usize];
                let lo = i64::from(span.lo).max(i0 - last.radius);
                let hi = i64::from(span.hi).min(i0 + last.radius);
                for i in lo..=hi {
                    let kept = span.kept_at as usize + (i - i64::from(span.lo)) as usize;
                    ws.window[last.index(i, j)] = ws.kept[kept];
                }
            }
        }
        // The slots between, backward, as the pass computed them.
        for m in (1..reach).rev() {
            let (w, from, n) = (windows[m - 1], windows[m], n0 + m);
            let spans = &ws.spans[(n - 1) * rows..n * rows];
            for j in (j0 - w.radius).max(0)..=(j0 + w.radius).min(rows as i64 - 1) {
                let span = spans[j as usize];
                let lo = i64::from(span.lo).max(i0 - w.radius);
                let hi = i64::from(span.hi).min(i0 + w.radius);
                if lo > hi {
                    continue;
                }
                let width = (hi - lo + 1) as usize;
                // The wider window `from` comes first in the buffer.
                let (before, this) = ws.window.split_at_mut(w.at);
                let rows_from = [-1, 0, 1].map(|dj| {
                    let at = from.index(lo - 1, j + dj);
                    &before[at..at + width + 2]
                });
                let se_at = (j as usize + 1) * pw + lo as usize + 1;
                let out_at = w.index(lo, j) - w.at;
                window_row(
                    rows_from,
                    &ws.se[se_at..se_at + width],
                    &mut this[out_at..out_at + width],
                );
            }
            for k in blocked_at_slot(ws, n) {
                let b = ws.blocked[k] as usize;
                let (i, j) = ((b % pw) as i64 - 1, (b / pw) as i64 - 1);
                if w.holds(i, j) {
                    ws.window[w.index(i, j)] = f64::NEG_INFINITY;
                }
            }
        }
        // The walk through the stretch.
        for w in &windows {
            let c = cells[cells.len() - 1];
            let (ci, cj) = (i64::from(c.i), i64::from(c.j));
            let mut best = (f64::NEG_INFINITY, c);
            for (di, dj) in MOVES {
                // Off the lattice the window holds -inf, which never wins.
                let (i, j) = (ci + i64::from(di), cj + i64::from(dj));
                let v = ws.window[w.index(i, j)];
                // Strictly larger: the first of equal moves wins.
                if v > best.0 {
                    best = (v, Cell::new(i as u32, j as u32));
                }
            }
            cells.push(best.1);
        }
        n0 = top;
    }
    cells
}
