//! The backward pass of eq. (8), with K and the split of each slot's rows
//! for rayon's threads.
//!
//! A slot's output rows depend only on the slot after it, so a big plan's
//! slots are swept in pieces of rows on rayon's threads, each piece with its
//! own row maxima and writing only its rows of V_n ([`split_for`]). Every
//! value is computed by the same max and sum whichever piece holds it, so
//! the cut changes no bit; only plans made outside a pool are cut (see
//! [`split_for`] for why).
//!
//! **Invariant:** every value is the same max and sum whichever piece
//! computes it, and the kept slots hold V_n over their spans bit for bit,
//! for any K and any split ([`crate::DpTuning`] may force either).

use super::MAX_SLOT_CELLS;
use super::spans::blocked_at_slot;
use super::workspace::{RowMax, Span, Workspace, rows_of};
use nav_core::Cell;

/// The larger of two values that are never NaN. Written as a comparison
/// (not `f64::max`, which must handle NaN) it is one `maxpd` per two lanes.
#[inline(always)]
pub(super) fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The horizontal 3-max of one padded row: `row` holds the values of
/// columns lo - 1 ..= hi + 1, `out` gets one max per column lo..=hi.
#[inline(always)]
pub(super) fn row_pass(row: &[f64], out: &mut [f64]) {
    let w = out.len();
    let (left, mid, right) = (&row[..w], &row[1..w + 1], &row[2..w + 2]);
    for (((out, &l), &m), &r) in out.iter_mut().zip(left).zip(mid).zip(right) {
        *out = max(max(l, m), r);
    }
}

/// The vertical 3-max of three row maxima, plus SE: V_n over one span.
/// The max is exact whatever the order of its operands, so the values are
/// those of the nine-move max of eq. (8).
#[inline(always)]
pub(super) fn column_pass(below: &[f64], here: &[f64], above: &[f64], se: &[f64], out: &mut [f64]) {
    let w = out.len();
    let (below, here, above, se) = (&below[..w], &here[..w], &above[..w], &se[..w]);
    for x in 0..w {
        out[x] = se[x] + max(max(below[x], here[x]), above[x]);
    }
}

/// K for a plan of `slot_cells` over `slots` slots. The walk recomputes
/// about (4/3)·K² cells per slot and the pass keeps 1/K of its values, so
/// K ~ sqrt(cells per slot / 64) keeps the first near a fiftieth of the pass
/// and the second far below a byte per slot-cell on big halls.
pub(super) fn stride(slot_cells: usize, slots: usize) -> usize {
    let per_slot = slot_cells / slots.max(1);
    (per_slot / 64).isqrt().clamp(1, 1 << 10)
}

/// Whether the pass keeps the values of slot `n`: slots 1 + K, 1 + 2K, ...
/// below N (V_N is the goal's SE alone, which the walk knows).
pub(super) fn is_kept(n: usize, slots: usize, stride: usize) -> bool {
    n > 1 && n < slots && (n - 1).is_multiple_of(stride)
}

/// Chooses K (`kept_every` if given, else [`stride`]), gives every span of
/// a kept slot its place in the kept values and sizes them; returns the
/// slot-cells of the plan (all N slots).
pub(super) fn lay_out_kept(
    ws: &mut Workspace,
    rows: usize,
    slots: usize,
    kept_every: Option<usize>,
) -> usize {
    let cells: usize = (1..=slots)
        .map(|n| {
            let used = rows_of(&ws.slot_rows, n);
            let slot = &ws.spans[(n - 1) * rows..n * rows];
            slot[used].iter().map(Span::width).sum::<usize>()
        })
        .sum();
    ws.stride = kept_every.unwrap_or_else(|| stride(cells, slots));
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
pub(super) fn clear_values(ws: &mut Workspace, rows: usize, slots: usize) {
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
pub(super) const MIN_PIECE_CELLS: usize = 8192;

/// How a plan's slots are cut for its passes: into at most `pieces`
/// pieces of at least `min_cells` cells each.
#[derive(Clone, Copy)]
pub(super) struct Split {
    pub(super) pieces: usize,
    pub(super) min_cells: usize,
}

/// The split of a plan over `slots` slots and `slot_cells` slot-cells: one
/// piece (one thread) unless the plan is big and not itself running on a
/// pool thread. A plan inside a pool (a fleet's trials run on rayon) stays
/// on its thread: its workspace is that thread's, and a thread that waits
/// for a piece may pick up another trial's plan meanwhile, which would need
/// the same workspace. The split changes no value (docs/model.md §3,
/// "Threads"), only where it is computed. `pieces`, when given, cuts every
/// slot into that many pieces of any size, for the tests that pin this.
pub(super) fn split_for(slot_cells: usize, slots: usize, pieces: Option<usize>) -> Split {
    if let Some(pieces) = pieces {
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
pub(super) fn backward_pass(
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
pub(super) fn split_rows(
    spans: &[Span],
    used: std::ops::Range<usize>,
    split: Split,
    bounds: &mut Vec<usize>,
) {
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
pub(super) struct Pass<'a> {
    /// V_{n+1} on the padded lattice.
    pub(super) next: &'a [f64],
    pub(super) se: &'a [f64],
    pub(super) pw: usize,
    /// Slot n's span of every lattice row.
    pub(super) spans: &'a [Span],
}

/// One piece: its output rows, its 3-max rows and its part of V_n (the
/// padded rows of its output rows).
pub(super) type Piece<'a> = (std::ops::Range<usize>, &'a mut [RowMax; 3], &'a mut [f64]);

/// Sweeps the pieces, halves on rayon's threads.
pub(super) fn run_pieces(pass: &Pass, pieces: &mut [Piece]) {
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
pub(super) fn sweep(
    pass: &Pass,
    out_rows: std::ops::Range<usize>,
    ring: &mut [RowMax; 3],
    out: &mut [f64],
) {
    // Compiled once more for the CPU's widest vectors and picked at run
    // time: the same maxima and sums lane by lane, so the same bits.
    pulp::Arch::new().dispatch(|| sweep_rows(pass, out_rows, ring, out));
}

/// [`sweep`]'s body, inlined into each of its vector widths.
#[inline(always)]
fn sweep_rows(
    pass: &Pass,
    out_rows: std::ops::Range<usize>,
    ring: &mut [RowMax; 3],
    out: &mut [f64],
) {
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
pub(super) fn span_in(spans: &[Span], row: i64) -> Span {
    usize::try_from(row)
        .ok()
        .and_then(|j| spans.get(j).copied())
        .unwrap_or(Span::EMPTY)
}
