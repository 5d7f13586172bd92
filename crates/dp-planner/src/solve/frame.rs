//! Remembered searches: the spans of a thread's latest tasks.
//!
//! The searches and the spans depend on the lattice, the free cells, the two
//! ends and N alone; a thread keeps those of its latest tasks that it
//! searched more than once ([`FrameMemo`]), and a later plan of the same
//! task on another radio map (a later trial of a fleet) runs only the
//! passes.
//! [`DpTuning::without_memos`](crate::DpTuning::without_memos) turns that
//! off for measurements.
//!
//! **Invariant:** a frame serves only the lattice, free mask, ends and N it
//! was searched for (the mask compared in full), and restores exactly the
//! spans and rows [`super::spans::find_spans`] would write; plans against
//! holds never take one.

use super::workspace::{Span, Workspace, empty_spans};
use astar_planner::MapKey;
use nav_core::GridGeometry;
use std::collections::{HashMap, HashSet, VecDeque};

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
pub(super) struct FrameMemo {
    pub(super) map: MapKey,
    pub(super) frames: HashMap<(usize, usize, usize), Frame>,
    /// Tasks searched once and not kept ([`FrameMemo::seen_before`]).
    pub(super) seen: HashSet<(usize, usize, usize)>,
    /// Tasks in the order they were first kept, for forgetting the oldest.
    pub(super) order: VecDeque<(usize, usize, usize)>,
    pub(super) bytes: usize,
}

/// One task's spans, compactly: per slot its rows, and the columns of
/// each of those rows' spans (lattices of up to 2^16 - 1 columns; wider
/// ones are not kept).
pub(super) struct Frame {
    /// Whether the goal is within N - 1 moves of the start.
    pub(super) feasible: bool,
    /// [`Workspace::search_bytes`] when the task was searched.
    pub(super) search_bytes: usize,
    pub(super) slot_rows: Vec<(u32, u32)>,
    /// (lo, hi) of rows first..=last of every slot, slot after slot.
    pub(super) columns: Vec<[u16; 2]>,
}

/// The memo marks at most this many tasks as searched once (24 bytes each).
pub(super) const SEEN_TASKS: usize = 1 << 16;

/// The memo keeps at most this many bytes of frames per thread.
pub(super) const FRAME_BYTES: usize = 32 << 20;

impl Frame {
    pub(super) fn bytes(&self) -> usize {
        size_of_val(&self.slot_rows[..]) + size_of_val(&self.columns[..])
    }

    /// The frame of the spans in `ws`, if the lattice is narrow enough.
    pub(super) fn of(ws: &Workspace, feasible: bool, rows: usize) -> Option<Frame> {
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

    /// Writes the frame's spans and rows, as [`find_spans`](super::spans::find_spans) would have.
    pub(super) fn restore(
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
    pub(super) fn sync(&mut self, geometry: &GridGeometry, free: &[bool]) {
        if self.map.changes_to(geometry, free) {
            self.frames.clear();
            self.seen.clear();
            self.order.clear();
            self.bytes = 0;
        }
    }

    /// Whether `task` was searched before since the memo last forgot
    /// (marking it searched): a frame is kept from a task's second search
    /// on. The marks are forgotten all at once beyond [`SEEN_TASKS`].
    pub(super) fn seen_before(&mut self, task: (usize, usize, usize)) -> bool {
        if self.seen.len() >= SEEN_TASKS {
            self.seen.clear();
        }
        !self.seen.insert(task)
    }

    /// Keeps `frame`, forgetting the oldest beyond the limit.
    pub(super) fn keep(&mut self, task: (usize, usize, usize), frame: Frame) {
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
