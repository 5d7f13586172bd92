//! The holds of one agent, over all cells: the index behind
//! `for_each_blocked`.

use nav_core::{AgentId, Cell};

/// One agent holds `cell` over [start_s, end_s) (`end_s` may be +∞).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hold {
    pub cell: Cell,
    pub start_s: f64,
    pub end_s: f64,
}

/// Holds sorted by start, each with the latest end of its prefix.
#[derive(Clone, Debug)]
pub(crate) struct AgentHolds {
    pub(crate) id: AgentId,
    holds: Vec<Hold>,
    reach: Vec<f64>,
}

impl AgentHolds {
    /// `holds` must be sorted by start.
    pub(crate) fn new(id: AgentId, holds: Vec<Hold>) -> Self {
        debug_assert!(holds.is_sorted_by(|a, b| a.start_s <= b.start_s));
        let mut agent = Self {
            id,
            holds,
            reach: Vec::new(),
        };
        agent.settle();
        agent
    }

    fn settle(&mut self) {
        self.reach.clear();
        let mut reach = f64::NEG_INFINITY;
        self.reach.extend(self.holds.iter().map(|h| {
            reach = reach.max(h.end_s);
            reach
        }));
    }

    pub(crate) fn holds(&self) -> &[Hold] {
        &self.holds
    }

    pub(crate) fn take_holds(&mut self) -> Vec<Hold> {
        self.reach.clear();
        std::mem::take(&mut self.holds)
    }

    pub(crate) fn prune_before(&mut self, now: f64) {
        let before = self.holds.len();
        self.holds.retain(|h| h.end_s > now);
        if self.holds.len() != before {
            self.settle();
        }
    }

    /// Calls `f` with the cell of every hold that meets [from, to), which
    /// must be non-empty. The holds before the first prefix reaching past
    /// `from` all end by then; from there on, those starting before `to`
    /// are a run, in which only the ones ending by `from` are skipped.
    pub(crate) fn for_each_meeting(&self, from: f64, to: f64, f: &mut dyn FnMut(Cell)) {
        let first = self.reach.partition_point(|&r| r <= from);
        for h in &self.holds[first..] {
            if h.start_s >= to {
                break;
            }
            if h.end_s > from {
                f(h.cell);
            }
        }
    }
}
