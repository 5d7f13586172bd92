//! The forward walk of Algorithm 1, lines 13-17: recovering the path from
//! kept slots, not a policy.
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
//!
//! **Invariant:** the walk reads only values it recomputed, which equal the
//! pass's bit for bit, so its cells are those of a stored policy for any K.

use super::pass::max;
use super::spans::blocked_at_slot;
use super::workspace::Workspace;
use nav_core::Cell;

/// Moves in the tie order (docs/model.md §3): stay, then lexicographic in
/// (dj, di) with 0 before -1 before +1.
pub(crate) const MOVES: [(i32, i32); 9] = [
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

/// One row of a window: V_n = SE + the max over the 3 x 3 block of the
/// wider window's V_{n+1}, whose three rows hold columns lo - 1 ..= hi + 1.
#[inline]
pub(super) fn window_row(from: [&[f64]; 3], se: &[f64], out: &mut [f64]) {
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
pub(super) struct Window {
    /// Where it starts in the walk's buffer.
    pub(super) at: usize,
    /// Its radius m.
    pub(super) radius: i64,
    /// c0.
    pub(super) i0: i64,
    pub(super) j0: i64,
}

impl Window {
    pub(super) fn side(self) -> usize {
        2 * self.radius as usize + 1
    }

    /// The buffer index of lattice cell (i, j), which must be within the radius.
    pub(super) fn index(self, i: i64, j: i64) -> usize {
        let (x, y) = (i - self.i0 + self.radius, j - self.j0 + self.radius);
        self.at + y as usize * self.side() + x as usize
    }

    pub(super) fn holds(self, i: i64, j: i64) -> bool {
        (i - self.i0).abs() <= self.radius && (j - self.j0).abs() <= self.radius
    }
}

/// Algorithm 1, lines 13-17: from the start, at every slot the best
/// neighbour by V_{n+1}, recomputed stretch by stretch from the kept slots
/// (see the module documentation).
pub(super) fn forward_walk(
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
