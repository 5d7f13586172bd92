//! The breadth-first searches, the spans of every (slot, row) and the
//! masks of other agents' holds.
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
//! **Invariant:** slot n's spans contain every free cell with
//! `ds <= n - 1` and `dg <= N - n`, and depend on nothing but the lattice,
//! the free cells, the two ends and N (so [`super::frame`] may remember
//! them); the searches leave their distance buffers all [`FAR`].

use super::FAR;
use super::workspace::{Span, Workspace, empty_spans};
use astar_planner::{Lattice, Padded, breadth_first};
use nav_core::{Cell, Conflicts, PlanningMap};

/// The fewest moves from `start` to `goal` through free cells, if any.
pub(crate) fn fewest_moves(map: &dyn PlanningMap, start: Cell, goal: Cell) -> Option<usize> {
    let geometry = map.geometry();
    let free = map.free_mask();
    let (s, g) = (geometry.index(start), geometry.index(goal));
    if !free[s] {
        return None;
    }
    let lattice = Lattice {
        nx: geometry.nx() as usize,
        ny: geometry.ny() as usize,
    };
    let mut dist = vec![FAR; free.len()];
    breadth_first(&lattice, s, FAR - 1, &mut dist, &mut Vec::new(), |m, _| {
        free[m]
    });
    (dist[g] != FAR).then(|| dist[g] as usize)
}

/// Breadth-first searches from the start and the goal, then the span of
/// every (slot, row) (see the module documentation) and the cells with
/// ds + dg <= N - 1 with their distances. Returns whether the goal is within
/// N - 1 moves of the start; the distance buffers are left all [`FAR`].
pub(super) fn find_spans(
    ws: &mut Workspace,
    rows: usize,
    start: Cell,
    goal: Cell,
    slots: usize,
) -> bool {
    let budget = u32::try_from(slots - 1).unwrap_or(FAR - 1).min(FAR - 1);
    let (s, g, pw) = (ws.padded(start), ws.padded(goal), ws.pw);
    // From the goal, only the cells c with cheb(c, start) + dg(c) <= N - 1,
    // the Chebyshev distance cheb being a lower bound of ds: no other cell
    // has ds + dg <= N - 1. The labels stay exact (every cell x on a
    // shortest path from the goal to such a c has cheb(x, start) + dg(x) <=
    // cheb(c, start) + dg(c)), and the search from the start, which admits
    // only cells with ds + dg <= N - 1, labels the same cells as with an
    // unpruned search from the goal.
    let (si, sj) = ((s % pw) as u32, (s / pw) as u32);
    let columns = DivBy::new(pw as u32);
    let se = &ws.se;
    breadth_first(
        &Padded { pw },
        g,
        budget,
        &mut ws.to_goal,
        &mut ws.queue_g,
        |m, d| {
            // Padded indices fit a u32: the lattice is far below 2^32 cells.
            let (j, i) = columns.div_rem(m as u32);
            let cheb = i.abs_diff(si).max(j.abs_diff(sj));
            se[m] != f64::NEG_INFINITY && cheb <= budget - d
        },
    );
    if ws.to_goal[s] == FAR {
        reset(&mut ws.to_goal, &ws.queue_g);
        return false;
    }
    // From the start, only the cells with ds + dg <= N - 1: no other cell can
    // be on a trajectory, and the spans below consider these cells alone.
    // Such a cell has a label from the goal, so it is free (FAR, unlabelled,
    // exceeds every budget). The pruning keeps the labels exact: every cell
    // on a shortest path from the start to such a cell has a sum of
    // distances no larger than its own.
    let to_goal = &ws.to_goal;
    breadth_first(
        &Padded { pw },
        s,
        budget,
        &mut ws.from_start,
        &mut ws.queue_s,
        |m, d| to_goal[m] <= budget - d,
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
pub(super) fn find_conflicts(ws: &mut Workspace, conflicts: &Conflicts, slots: usize) -> usize {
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
pub(super) fn blocked_at_slot(ws: &Workspace, n: usize) -> std::ops::Range<usize> {
    match ws.blocked_at.get(n - 1..=n) {
        Some(&[from, to]) => from as usize..to as usize,
        _ => 0..0,
    }
}

/// Sets the distances of the cells a search reached back to [`FAR`].
pub(super) fn reset(dist: &mut [u32], reached: &[u32]) {
    for &k in reached {
        dist[k as usize] = FAR;
    }
}

/// Division by a fixed divisor d by one multiplication (Lemire, Kaser and
/// Kurz, "Faster remainder by direct computation", 2019: with
/// M = ⌊(2^64 − 1) / d⌋ + 1, n / d = ⌊M·n / 2^64⌋ and n mod d =
/// ⌊(M·n mod 2^64)·d / 2^64⌋ for every 32-bit n and d ≥ 2, M fitting 64
/// bits from d = 2 on; a padded row is at least 3 cells wide): the search
/// from the goal asks for the row and column of every cell it looks at,
/// and a hardware division there costs more than the pruning saves.
#[derive(Clone, Copy)]
struct DivBy {
    m: u64,
    d: u32,
}

impl DivBy {
    fn new(d: u32) -> Self {
        debug_assert!(d >= 2, "division by multiplication needs d >= 2");
        Self {
            m: u64::MAX / u64::from(d) + 1,
            d,
        }
    }

    /// (n / d, n mod d).
    #[inline]
    fn div_rem(self, n: u32) -> (u32, u32) {
        let q = ((u128::from(self.m) * u128::from(n)) >> 64) as u32;
        let low = self.m.wrapping_mul(u64::from(n));
        let r = ((u128::from(low) * u128::from(self.d)) >> 64) as u32;
        (q, r)
    }
}

#[cfg(test)]
mod tests {
    use super::DivBy;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn division_by_multiplication_is_exact(d in 2u32.., n in any::<u32>()) {
            prop_assert_eq!(DivBy::new(d).div_rem(n), (n / d, n % d));
        }
    }

    #[test]
    fn division_is_exact_at_the_edges() {
        for d in [2, 3, 7, 202, 65_535, 65_536, u32::MAX - 1, u32::MAX] {
            for n in [0, 1, d - 1, d, d.wrapping_add(1), u32::MAX - 1, u32::MAX] {
                assert_eq!(DivBy::new(d).div_rem(n), (n / d, n % d), "{n} / {d}");
            }
        }
    }
}
