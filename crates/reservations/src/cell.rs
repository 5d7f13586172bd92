//! The holds of one cell, by all agents: the index behind `is_blocked` and
//! `safe_intervals`.

use std::ops::ControlFlow;

use nav_core::AgentId;

/// The latest end among a prefix of a cell's holds, and the latest among the
/// holds of every other agent than the one that has it: with both, "the
/// latest end of a hold not of `me`" is one comparison for any `me`.
#[derive(Clone, Copy, Debug)]
struct Reach {
    top: f64,
    top_agent: AgentId,
    other: f64,
}

impl Reach {
    /// Before any hold. The agent is arbitrary: both ends are −∞, and the
    /// first hold makes its own agent the top one whatever this is.
    const NONE: Reach = Reach {
        top: f64::NEG_INFINITY,
        top_agent: AgentId(0),
        other: f64::NEG_INFINITY,
    };

    fn with(self, end: f64, agent: AgentId) -> Reach {
        if agent == self.top_agent {
            Reach {
                top: self.top.max(end),
                ..self
            }
        } else if end > self.top {
            Reach {
                top: end,
                top_agent: agent,
                other: self.top,
            }
        } else {
            Reach {
                other: self.other.max(end),
                ..self
            }
        }
    }

    /// The latest end of a hold of an agent other than `me`.
    fn excluding(self, me: AgentId) -> f64 {
        if me == self.top_agent {
            self.other
        } else {
            self.top
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Entry {
    start: f64,
    end: f64,
    agent: AgentId,
    /// Over this entry and every one before it.
    reach: Reach,
}

/// Sorted by start (then end, then agent, so the order is a function of
/// the holds alone), each entry carrying the [`Reach`] of its prefix.
#[derive(Clone, Debug, Default)]
pub(crate) struct CellHolds {
    entries: Vec<Entry>,
}

impl CellHolds {
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }

    /// Adds a hold; the cell answers queries again only after [`Self::settle`].
    pub(crate) fn push(&mut self, start: f64, end: f64, agent: AgentId) {
        self.entries.push(Entry {
            start,
            end,
            agent,
            reach: Reach::NONE,
        });
    }

    pub(crate) fn remove_agent(&mut self, agent: AgentId) {
        self.entries.retain(|e| e.agent != agent);
    }

    /// Drops the holds that end at or before `now`; whether any went.
    pub(crate) fn prune_before(&mut self, now: f64) -> bool {
        let before = self.entries.len();
        self.entries.retain(|e| e.end > now);
        self.entries.len() != before
    }

    /// Restores the order and the prefix reaches after changes.
    pub(crate) fn settle(&mut self) {
        self.entries.sort_unstable_by(|a, b| {
            a.start
                .total_cmp(&b.start)
                .then(a.end.total_cmp(&b.end))
                .then(a.agent.cmp(&b.agent))
        });
        let mut reach = Reach::NONE;
        for e in &mut self.entries {
            reach = reach.with(e.end, e.agent);
            e.reach = reach;
        }
    }

    /// Some hold not of `me` meets [from, to), which must be non-empty: the
    /// holds starting before `to` are a prefix, and one of them not of `me`
    /// meets the window exactly when the latest of their ends is after `from`.
    pub(crate) fn is_blocked(&self, me: AgentId, from: f64, to: f64) -> bool {
        let starting = self.entries.partition_point(|e| e.start < to);
        starting > 0 && self.entries[starting - 1].reach.excluding(me) > from
    }

    /// The complement of the others' holds within [from, +∞), `from` not
    /// NaN, as maximal intervals in increasing time.
    pub(crate) fn safe_intervals(
        &self,
        me: AgentId,
        from: f64,
        visit: &mut dyn FnMut(f64, f64) -> ControlFlow<()>,
    ) {
        // Before this entry every hold not of `me` ends by `from`.
        let first = self
            .entries
            .partition_point(|e| e.reach.excluding(me) <= from);
        let mut free_from = from;
        for e in &self.entries[first..] {
            if e.agent == me || e.end <= free_from {
                continue;
            }
            if e.start > free_from && visit(free_from, e.start).is_break() {
                return;
            }
            // Entries come by start, so nothing not yet seen is held before
            // this end: the union of the holds so far reaches exactly here.
            free_from = e.end;
            if free_from == f64::INFINITY {
                return;
            }
        }
        let _ = visit(free_from, f64::INFINITY);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_keeps_the_latest_end_of_every_other_agent() {
        let (a, b, c) = (AgentId(1), AgentId(2), AgentId(3));
        let r = Reach::NONE
            .with(5.0, a)
            .with(3.0, b)
            .with(7.0, a)
            .with(4.0, c);
        assert_eq!(
            (r.excluding(a), r.excluding(b), r.excluding(c)),
            (4.0, 7.0, 7.0)
        );
        // The top agent changes: the previous top becomes the other.
        let r = r.with(9.0, b);
        assert_eq!((r.excluding(a), r.excluding(b)), (9.0, 7.0));
    }
}
