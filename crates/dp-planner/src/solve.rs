//! The backward pass of eq. (8) and the forward walk of Algorithm 1.
//!
//! Values V_n(c), the best Σ SE of slots n..N from cell c at slot n, live on a
//! lattice padded by one cell of -inf on every side, so the 3 x 3
//! neighbourhood of any cell is read without bounds tests. -inf stands for
//! "cannot reach the goal in time" and for blocked cells; SE values are finite,
//! so no sum is ever NaN.

use crate::DpError;
use nav_core::{Cell, GridGeometry, PlanningMap};
use std::cell::RefCell;

/// The most slot-cells (Σ over slots of the cells the pass visits) a plan may
/// need; their policy codes take half a byte each, so 2²⁶ of them are 32 MiB.
/// On the paper's 100 x 100 lattice that allows N up to about 6700 even when
/// every slot visits the whole lattice.
pub const MAX_SLOT_CELLS: usize = 1 << 26;

/// Policy code → move. Code `3·dj_rank + di_rank`, rank 0 = no change,
/// 1 = -1, 2 = +1: code 0 is "stay".
const RANK_TO_DELTA: [i32; 3] = [0, -1, 1];

/// The cells a slot's pass visits: the rectangle `[i0, i1] x [j0, j1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Window {
    i0: u32,
    i1: u32,
    j0: u32,
    j1: u32,
}

impl Window {
    fn width(&self) -> usize {
        (self.i1 - self.i0 + 1) as usize
    }
    fn height(&self) -> usize {
        (self.j1 - self.j0 + 1) as usize
    }
    fn cells(&self) -> usize {
        self.width() * self.height()
    }
    /// Bytes of policy codes: each row packed two codes to a byte.
    fn code_bytes(&self) -> usize {
        self.width().div_ceil(2) * self.height()
    }
}

/// The window of slot n (1-based) of an N-slot plan: the cells within n - 1
/// moves of the start and within N - n moves of the goal, ignoring obstacles
/// (Chebyshev balls, so the intersection is a rectangle). No other cell can lie
/// on a feasible trajectory at slot n, so leaving them at -inf changes nothing
/// (see `backward_pass`). `None` when the two balls do not meet.
fn window(
    geometry: &GridGeometry,
    start: Cell,
    goal: Cell,
    n: usize,
    slots: usize,
) -> Option<Window> {
    let from_start = u32::try_from(n - 1).unwrap_or(u32::MAX);
    let to_goal = u32::try_from(slots - n).unwrap_or(u32::MAX);
    let lo = |s: u32, g: u32| s.saturating_sub(from_start).max(g.saturating_sub(to_goal));
    let hi = |s: u32, g: u32, len: u32| {
        s.saturating_add(from_start)
            .min(g.saturating_add(to_goal))
            .min(len - 1)
    };
    let w = Window {
        i0: lo(start.i, goal.i),
        i1: hi(start.i, goal.i, geometry.nx()),
        j0: lo(start.j, goal.j),
        j1: hi(start.j, goal.j, geometry.ny()),
    };
    (w.i0 <= w.i1 && w.j0 <= w.j1).then_some(w)
}

/// Buffers of one plan, kept per thread and reused while the lattice size
/// stays the same.
#[derive(Default)]
struct Workspace {
    /// Padded width and height.
    pw: usize,
    ph: usize,
    /// SE of free cells, -inf for blocked cells and the padding.
    se: Vec<f64>,
    /// V_{n+1} (read) and V_n (written); -inf outside their windows.
    next: Vec<f64>,
    cur: Vec<f64>,
    /// Three rows of the horizontal 3-max and its codes, for rows j-1, j, j+1.
    row_max: [Vec<f64>; 3],
    row_code: [Vec<u8>; 3],
    /// One row of combined codes before packing.
    codes: Vec<u8>,
    /// Packed codes of every slot 1..N-1, slot after slot.
    policy: Vec<u8>,
    windows: Vec<Window>,
    offsets: Vec<usize>,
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
                ..Workspace::default()
            };
        }
    }

    fn padded(&self, i: u32, j: u32) -> usize {
        (j as usize + 1) * self.pw + i as usize + 1
    }

    /// Sets every value of `w` in `buf` back to -inf.
    fn clear(buf: &mut [f64], pw: usize, w: &Window) {
        for j in w.j0..=w.j1 {
            let at = (j as usize + 1) * pw + w.i0 as usize + 1;
            buf[at..at + w.width()].fill(f64::NEG_INFINITY);
        }
    }
}

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// The horizontal 3-max of one padded row, with its argmax as a rank
/// (0: same column, 1: column - 1, 2: column + 1; ties to the lower rank).
/// `row` holds the values of columns i0 - 1 ..= i1 + 1.
#[inline]
fn row_pass(row: &[f64], max: &mut [f64], code: &mut [u8]) {
    let w = max.len();
    let (left, mid, right) = (&row[..w], &row[1..w + 1], &row[2..w + 2]);
    for x in 0..w {
        let (l, m, r) = (left[x], mid[x], right[x]);
        // Plain comparisons rather than f64::max: no NaN can occur, and these
        // compile to packed max/compare instructions.
        let take_left = l >= r;
        let side = if take_left { l } else { r };
        let take_mid = m >= side;
        max[x] = if take_mid { m } else { side };
        code[x] = if take_mid {
            0
        } else if take_left {
            1
        } else {
            2
        };
    }
}

/// The vertical 3-max of three row maxima, plus SE: V_n over one row of the
/// window, and the combined move code `3·dj_rank + di_rank` of each cell.
#[inline]
#[allow(clippy::too_many_arguments)]
fn column_pass(
    below: (&[f64], &[u8]),
    here: (&[f64], &[u8]),
    above: (&[f64], &[u8]),
    se: &[f64],
    out: &mut [f64],
    codes: &mut [u8],
) {
    let w = out.len();
    let (b, bc) = (&below.0[..w], &below.1[..w]);
    let (h, hc) = (&here.0[..w], &here.1[..w]);
    let (a, ac) = (&above.0[..w], &above.1[..w]);
    let se = &se[..w];
    let codes = &mut codes[..w];
    for x in 0..w {
        let take_below = b[x] >= a[x];
        let side = if take_below { b[x] } else { a[x] };
        let side_code = if take_below { 3 + bc[x] } else { 6 + ac[x] };
        let take_here = h[x] >= side;
        let best = if take_here { h[x] } else { side };
        codes[x] = if take_here { hc[x] } else { side_code };
        out[x] = se[x] + best;
    }
}

/// Packs codes two to a byte, the lower nibble first.
#[inline]
fn pack(codes: &[u8], packed: &mut [u8]) {
    for (byte, pair) in packed.iter_mut().zip(codes.chunks(2)) {
        *byte = pair[0] | pair.get(1).map_or(0, |hi| hi << 4);
    }
}

/// The result of the DP: one cell per slot and V_1(start).
#[derive(Clone, Debug, PartialEq)]
pub struct DpPlan {
    /// u[1..N]: `cells[0]` is the start, the last the goal.
    pub cells: Vec<Cell>,
    /// Σ SE over `cells`, summed from the last slot to the first (it is
    /// V_1(start), accumulated by the backward pass in that order).
    pub objective: f64,
}

/// Runs the DP. The caller has checked the cells, the SE slice and the slot
/// count; returns `None` when no trajectory exists (goal unreachable or too
/// few slots), which the caller then explains.
pub(crate) fn solve(
    map: &dyn PlanningMap,
    se: &[f64],
    start: Cell,
    goal: Cell,
    slots: usize,
) -> Result<Option<DpPlan>, DpError> {
    let geometry = *map.geometry();
    let free = map.free_mask();
    let (s, g) = (geometry.index(start), geometry.index(goal));
    if !free[s] || !free[g] || slots == 0 {
        return Ok(None);
    }
    if slots == 1 {
        return Ok((s == g).then(|| DpPlan {
            cells: vec![start],
            objective: se[s],
        }));
    }
    let too_many = |slot_cells| DpError::TooManySlotCells {
        slot_cells,
        limit: MAX_SLOT_CELLS,
    };
    // Every slot visits at least one cell: refuse absurd N before allocating.
    if slots > MAX_SLOT_CELLS {
        return Err(too_many(slots));
    }
    let mut windows = Vec::with_capacity(slots);
    let mut slot_cells = 0usize;
    for n in 1..=slots {
        let Some(w) = window(&geometry, start, goal, n, slots) else {
            return Ok(None);
        };
        slot_cells += w.cells();
        windows.push(w);
    }
    if slot_cells > MAX_SLOT_CELLS {
        return Err(too_many(slot_cells));
    }
    WORKSPACE.with_borrow_mut(|ws| {
        ws.prepare(&geometry);
        ws.windows = windows;
        fill_se(ws, &geometry, free, se)?;
        let objective = backward_pass(ws, goal, slots, se[g]);
        if objective == f64::NEG_INFINITY {
            return Ok(None);
        }
        let cells = forward_walk(ws, start, slots);
        debug_assert_eq!(cells.last(), Some(&goal));
        Ok(Some(DpPlan { cells, objective }))
    })
}

/// Copies SE into the padded lattice, -inf on blocked cells. Only the union
/// of the windows is ever read, but a whole-lattice copy is a few
/// microseconds and keeps the buffer valid for any window.
fn fill_se(
    ws: &mut Workspace,
    geometry: &GridGeometry,
    free: &[bool],
    se: &[f64],
) -> Result<(), DpError> {
    let nx = geometry.nx() as usize;
    for (j, (se_row, free_row)) in se.chunks_exact(nx).zip(free.chunks_exact(nx)).enumerate() {
        let at = (j + 1) * ws.pw + 1;
        for (x, ((out, &v), &f)) in ws.se[at..at + nx]
            .iter_mut()
            .zip(se_row)
            .zip(free_row)
            .enumerate()
        {
            if f && !v.is_finite() {
                return Err(DpError::NonFiniteSe {
                    cell: Cell::new(x as u32, j as u32),
                    value: v,
                });
            }
            *out = if f { v } else { f64::NEG_INFINITY };
        }
    }
    Ok(())
}

/// Eq. (8) from slot N - 1 down to 1, storing the argmax codes; returns
/// V_1(start) (the window of slot 1 is the start cell alone).
///
/// Why the windows lose nothing: a cell c in the window of slot n has every
/// neighbour within n moves of the start; a neighbour outside the window of
/// slot n + 1 is therefore more than N - n - 1 moves from the goal, so its
/// true value is -inf, which is what the buffer holds. Values on windows are
/// thus exact, ties included.
fn backward_pass(ws: &mut Workspace, goal: Cell, slots: usize, se_goal: f64) -> f64 {
    let pw = ws.pw;
    // The buffers are -inf everywhere when a plan starts.
    let goal_at = ws.padded(goal.i, goal.j);
    ws.next[goal_at] = se_goal;

    ws.offsets.clear();
    ws.offsets.resize(slots, 0);
    let mut total = 0;
    for n in 1..slots {
        ws.offsets[n - 1] = total;
        total += ws.windows[n - 1].code_bytes();
    }
    ws.policy.clear();
    ws.policy.resize(total, 0);

    for n in (1..slots).rev() {
        let w = ws.windows[n - 1];
        // `cur` still holds V_{n+2}: reset its window before writing V_n.
        if n + 2 <= slots {
            Workspace::clear(&mut ws.cur, pw, &ws.windows[n + 1]);
        }
        let width = w.width();
        for buf in ws.row_max.iter_mut() {
            buf.resize(width, f64::NEG_INFINITY);
        }
        for buf in ws.row_code.iter_mut() {
            buf.resize(width, 0);
        }
        ws.codes.resize(width, 0);
        let stride = width.div_ceil(2);
        let row_start = |j_padded: usize| j_padded * pw + w.i0 as usize;

        // Ring slot of padded row r: r % 3. Rows j0 - 1 and j0 first (padded j0, j0 + 1).
        let first = w.j0 as usize;
        for r in first..first + 2 {
            let at = row_start(r);
            let k = r % 3;
            row_pass(
                &ws.next[at..at + width + 2],
                &mut ws.row_max[k],
                &mut ws.row_code[k],
            );
        }
        for (y, j) in (w.j0..=w.j1).enumerate() {
            let r = j as usize + 1; // padded row of j
            let at = row_start(r + 1);
            let k_above = (r + 1) % 3;
            row_pass(
                &ws.next[at..at + width + 2],
                &mut ws.row_max[k_above],
                &mut ws.row_code[k_above],
            );
            let (kb, kh, ka) = ((r + 2) % 3, r % 3, k_above);
            let out_at = r * pw + w.i0 as usize + 1;
            column_pass(
                (&ws.row_max[kb], &ws.row_code[kb]),
                (&ws.row_max[kh], &ws.row_code[kh]),
                (&ws.row_max[ka], &ws.row_code[ka]),
                &ws.se[out_at..out_at + width],
                &mut ws.cur[out_at..out_at + width],
                &mut ws.codes,
            );
            let p = ws.offsets[n - 1] + y * stride;
            pack(&ws.codes, &mut ws.policy[p..p + stride]);
        }
        std::mem::swap(&mut ws.cur, &mut ws.next);
    }
    let start_window = ws.windows[0];
    let value = ws.next[ws.padded(start_window.i0, start_window.j0)];
    // Leave both buffers at -inf for the next plan: `next` holds V_1 on
    // window 1 and `cur` V_2 on window 2 (every later window was cleared).
    Workspace::clear(&mut ws.next, pw, &ws.windows[0]);
    Workspace::clear(&mut ws.cur, pw, &ws.windows[1]);
    value
}

/// Algorithm 1, lines 13-17: follows the stored codes from the start.
fn forward_walk(ws: &Workspace, start: Cell, slots: usize) -> Vec<Cell> {
    let mut cells = Vec::with_capacity(slots);
    let mut c = start;
    cells.push(c);
    for n in 1..slots {
        let w = ws.windows[n - 1];
        let (x, y) = ((c.i - w.i0) as usize, (c.j - w.j0) as usize);
        let byte = ws.policy[ws.offsets[n - 1] + y * w.width().div_ceil(2) + x / 2];
        let code = if x % 2 == 0 { byte & 0x0f } else { byte >> 4 };
        let (di, dj) = (
            RANK_TO_DELTA[usize::from(code % 3)],
            RANK_TO_DELTA[usize::from(code / 3)],
        );
        // A cell with a finite value always points at a finite neighbour on
        // the lattice, so these stay in range.
        c = Cell::new(c.i.wrapping_add_signed(di), c.j.wrapping_add_signed(dj));
        cells.push(c);
    }
    cells
}
