//! Space-time reservations: what a planner may know of the other agents'
//! plans (docs/model.md §5, "Reservations").
//!
//! # Time
//!
//! Times are seconds on the fleet's clock, the clock of
//! [`PlanRequest::t0_s`](crate::PlanRequest). Every interval is half-open:
//! a hold `[start, end)` holds its cell at each instant t with
//! start ≤ t < end, and `end` may be `f64::INFINITY` (held until the agent's
//! next plan takes over). A query window `[from, to)` *meets* a hold when the
//! two share an instant, that is start < to and from < end for a non-empty
//! window. A window with to ≤ from, or with a NaN bound, meets nothing.

use std::ops::ControlFlow;

use crate::{Cell, PlanError, Trajectory};

/// An agent (an AGV) as reservations know it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct AgentId(pub u32);

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HoldRuleError {
    #[error("before_s must be a finite number of seconds >= 0, got {0}")]
    BadBefore(f64),
    #[error("after_s must be a finite number of seconds >= 0, got {0}")]
    BadAfter(f64),
    #[error("clearance_m must be a finite number of metres >= 0, got {0}")]
    BadClearance(f64),
}

/// How a plan is held (docs/model.md §5, "Reservations"): slot n's cell over
/// [t_n − before, t_{n+1} + after), the last slot's until the next plan, and
/// with each planned cell every cell whose centre is within the clearance.
///
/// `before` and `after` are the local planner's tracking lag: how much earlier
/// or later than due the AGV may be in a slot's cell. Both are non-negative, so
/// the windows of consecutive slots overlap and an AGV moving between two
/// cells holds both for the overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldRule {
    before_s: f64,
    after_s: f64,
    clearance_m: f64,
}

impl HoldRule {
    /// No margins and a footprint of the planned cell alone.
    pub const NONE: HoldRule = HoldRule {
        before_s: 0.0,
        after_s: 0.0,
        clearance_m: 0.0,
    };

    pub fn new(before_s: f64, after_s: f64, clearance_m: f64) -> Result<Self, HoldRuleError> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !ok(before_s) {
            return Err(HoldRuleError::BadBefore(before_s));
        }
        if !ok(after_s) {
            return Err(HoldRuleError::BadAfter(after_s));
        }
        if !ok(clearance_m) {
            return Err(HoldRuleError::BadClearance(clearance_m));
        }
        Ok(Self {
            before_s,
            after_s,
            clearance_m,
        })
    }

    pub fn before_s(&self) -> f64 {
        self.before_s
    }
    pub fn after_s(&self) -> f64 {
        self.after_s
    }
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// The window over which slot `n` (1-based) of a plan of `slots` slots,
    /// with slot 1 due at `t0_s` and `slot_s` seconds per slot, holds its cell:
    /// [t_n − before, t_{n+1} + after) with t_n = t0 + (n−1)·Δdp, and
    /// [t_n − before, +∞) for the last slot. A planner asks about these very
    /// windows, so that what it avoids is what the table would hold.
    ///
    /// t_{n+1} is computed as t0 + n·Δdp, the same expression as the next
    /// slot's start, so that with zero margins consecutive windows touch
    /// exactly, without a rounding gap.
    pub fn slot_window(&self, t0_s: f64, slot_s: f64, n: usize, slots: usize) -> (f64, f64) {
        let due = |k: usize| t0_s + k as f64 * slot_s;
        let start = due(n.saturating_sub(1)) - self.before_s;
        let end = if n >= slots {
            f64::INFINITY
        } else {
            due(n) + self.after_s
        };
        (start, end)
    }
}

/// What the global planners may know of the other agents' plans: the
/// reservation table of cooperative (space-time) planning, queried by one
/// agent about all the others. Its own holds are invisible to the agent.
///
/// Queries never allocate and never fail: a cell off the lattice is held by
/// nobody. See the module docs for the time semantics.
pub trait Reservations: Send + Sync {
    /// The rule by which holds are made, so that a planner asks about the
    /// windows its own plan would hold ([`HoldRule::slot_window`]).
    fn hold_rule(&self) -> HoldRule;

    /// Whether an agent other than `me` holds `cell` at some instant of
    /// [from_s, to_s).
    fn is_blocked(&self, me: AgentId, cell: Cell, from_s: f64, to_s: f64) -> bool;

    /// Calls `f` for every cell that an agent other than `me` holds at some
    /// instant of [from_s, to_s), and only for those, in an order fixed by the
    /// holds alone. A cell held by several agents in the window (or twice by
    /// one) may be reported once per hold, which painting a mask tolerates.
    fn for_each_blocked(&self, me: AgentId, from_s: f64, to_s: f64, f: &mut dyn FnMut(Cell));

    /// Calls `visit(start, end)` for the safe intervals of `cell` from
    /// `from_s` on: the maximal intervals [start, end) within [from_s, +∞)
    /// during which no agent other than `me` holds it, in increasing time.
    /// They are disjoint and never touch; `end` is `f64::INFINITY` for the
    /// last one unless the cell is held for ever; the first may start at
    /// `from_s` though the free stretch began earlier. Visiting stops when
    /// `visit` breaks. `from_s` may be −∞; NaN or +∞ visits nothing.
    fn safe_intervals(
        &self,
        me: AgentId,
        cell: Cell,
        from_s: f64,
        visit: &mut dyn FnMut(f64, f64) -> ControlFlow<()>,
    );

    /// Whether no agent other than `me` holds anything, ever: every query by
    /// `me` answers "free". Planners then skip all space-time work and plan
    /// as alone. The default, `false`, is always correct (it only costs
    /// time); [`NoReservations`] says `true`.
    fn is_clear_for(&self, me: AgentId) -> bool {
        let _ = me;
        false
    }
}

/// No reservations at all: every agent plans alone, as in the paper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoReservations;

impl Reservations for NoReservations {
    fn hold_rule(&self) -> HoldRule {
        HoldRule::NONE
    }

    fn is_clear_for(&self, _: AgentId) -> bool {
        true
    }

    fn is_blocked(&self, _: AgentId, _: Cell, _: f64, _: f64) -> bool {
        false
    }

    fn for_each_blocked(&self, _: AgentId, _: f64, _: f64, _: &mut dyn FnMut(Cell)) {}

    fn safe_intervals(
        &self,
        _: AgentId,
        _: Cell,
        from_s: f64,
        visit: &mut dyn FnMut(f64, f64) -> ControlFlow<()>,
    ) {
        // False for NaN too.
        if from_s < f64::INFINITY {
            let _ = visit(from_s, f64::INFINITY);
        }
    }
}

/// |t0| must stay below this many slots: then due times of consecutive
/// slots provably differ (see [`SlotClock::new`]).
const MAX_T0_SLOTS: f64 = (1u64 << 49) as f64;

/// The slot grid of one plan: slot n (1-based) due at t0 + (n − 1)·Δdp and
/// held over [`HoldRule::slot_window`] (docs/model.md §5, "Reservations").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotClock {
    t0_s: f64,
    slot_s: f64,
    rule: HoldRule,
}

impl SlotClock {
    /// A clock with slot 1 due at `t0_s` and `slot_s` seconds per slot.
    ///
    /// With |t0| < 2⁴⁹·Δdp and slot numbers below 2³², t0 + k·Δdp is within
    /// Δdp/4 of its real value (two roundings, each below 2⁻⁵³ of a value
    /// under 2⁵⁰·Δdp), so due times strictly increase and no window is empty:
    /// the windows' starts and ends increase with n, which is what lets
    /// [`Conflicts::slot_runs`] find slot runs by arithmetic.
    ///
    /// # Errors
    /// [`PlanError::UnusableTime`] otherwise (a NaN or infinite t0 among them).
    pub fn new(t0_s: f64, slot_s: f64, rule: HoldRule) -> Result<Self, PlanError> {
        let slot_ok = slot_s.is_finite() && slot_s > 0.0;
        if slot_ok && t0_s.is_finite() && t0_s.abs() < MAX_T0_SLOTS * slot_s {
            Ok(Self { t0_s, slot_s, rule })
        } else {
            Err(PlanError::UnusableTime { t0_s, slot_s })
        }
    }

    pub fn t0_s(&self) -> f64 {
        self.t0_s
    }
    pub fn slot_s(&self) -> f64 {
        self.slot_s
    }
    pub fn rule(&self) -> HoldRule {
        self.rule
    }

    /// Slot `n`'s window in a plan of `slots` slots ([`HoldRule::slot_window`]).
    pub fn window(&self, n: usize, slots: usize) -> (f64, f64) {
        self.rule.slot_window(self.t0_s, self.slot_s, n, slots)
    }

    /// The first slot of `lo..=hi` whose window starts at or after `t`, or
    /// `hi + 1`. Window starts do not depend on the plan's length.
    fn first_starting_from(&self, t: f64, lo: usize, hi: usize) -> usize {
        let start = |n: usize| self.window(n, usize::MAX).0;
        // Start(n) = t0 + (n − 1)·Δdp − before = t at this n; the guess is off
        // by rounding at most, and the walks make the answer exact.
        let x = (t + self.rule.before_s - self.t0_s) / self.slot_s + 1.0;
        let mut n = guess(x.ceil(), lo, hi + 1);
        while n > lo && start(n - 1) >= t {
            n -= 1;
        }
        while n <= hi && start(n) < t {
            n += 1;
        }
        n
    }

    /// The last slot of `lo..=hi` (plans of `slots` slots) whose window ends
    /// at or before `t`, or `lo − 1`.
    fn last_ending_by(&self, t: f64, lo: usize, hi: usize, slots: usize) -> usize {
        let end = |n: usize| self.window(n, slots).1;
        // End(n) = t0 + n·Δdp + after = t at this n (the last slot's is +∞).
        let x = (t - self.rule.after_s - self.t0_s) / self.slot_s;
        let mut n = guess(x.floor(), lo - 1, hi);
        while n >= lo && end(n) > t {
            n -= 1;
        }
        while n < hi && end(n + 1) <= t {
            n += 1;
        }
        n
    }
}

/// `x` as a slot number clamped to `lo..=hi`; NaN gives `lo`.
fn guess(x: f64, lo: usize, hi: usize) -> usize {
    if x >= hi as f64 {
        hi
    } else if x > lo as f64 {
        // Within (lo, hi): the cast is exact for the integers it meets.
        x as usize
    } else {
        lo
    }
}

/// What one agent's plan must keep clear of (docs/model.md §3, "In
/// space-time"): slot n of its plan may use cell c only if no other agent
/// holds c at an instant of slot n's window ([`SlotClock::window`]), the
/// last slot's window open-ended.
#[derive(Clone, Copy)]
pub struct Conflicts<'a> {
    table: &'a dyn Reservations,
    me: AgentId,
    clock: SlotClock,
}

impl std::fmt::Debug for Conflicts<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Conflicts")
            .field("me", &self.me)
            .field("clock", &self.clock)
            .finish_non_exhaustive()
    }
}

impl<'a> Conflicts<'a> {
    /// The conflicts of `me`'s plan with slot 1 due at `t0_s`, `slot_s`
    /// seconds per slot, under the table's own [`HoldRule`].
    ///
    /// # Errors
    /// [`PlanError::UnusableTime`] (see [`SlotClock::new`]).
    pub fn new(
        table: &'a dyn Reservations,
        me: AgentId,
        t0_s: f64,
        slot_s: f64,
    ) -> Result<Self, PlanError> {
        Ok(Self {
            table,
            me,
            clock: SlotClock::new(t0_s, slot_s, table.hold_rule())?,
        })
    }

    pub fn me(&self) -> AgentId {
        self.me
    }
    pub fn clock(&self) -> &SlotClock {
        &self.clock
    }

    /// Whether slot `n` of a plan of `slots` slots may use `cell`: the
    /// definition, one [`Reservations::is_blocked`] query.
    pub fn is_free(&self, cell: Cell, n: usize, slots: usize) -> bool {
        let (from, to) = self.clock.window(n, slots);
        !self.table.is_blocked(self.me, cell, from, to)
    }

    /// The earliest slot n of `lo..=hi` at which `cell` may be a plan's last
    /// slot, held from its window's start on for ever; `None` if none may.
    /// Later slots may then too (their windows are contained), so this is
    /// a binary search of O(log(hi − lo)) queries.
    pub fn first_final_slot(&self, cell: Cell, lo: usize, hi: usize) -> Option<usize> {
        let open = |n: usize| self.is_free(cell, n, n);
        if lo > hi || !open(hi) {
            return None;
        }
        let (mut a, mut b) = (lo, hi);
        while a < b {
            let m = a + (b - a) / 2;
            if open(m) {
                b = m;
            } else {
                a = m + 1;
            }
        }
        Some(b)
    }

    /// Calls `visit(first, last, free)` for runs of slots that together
    /// cover `lo..=hi` in increasing order, each run all free or all blocked
    /// for `cell` in a plan of `slots` slots (as [`Conflicts::is_free`]
    /// says), consecutive runs of different kinds. `lo` must be at least 1.
    ///
    /// One [`Reservations::safe_intervals`] visit: a slot is free exactly
    /// when its window lies inside one safe interval (the window is an
    /// interval, the safe intervals are disjoint and do not touch, and no
    /// window is empty by [`SlotClock::new`]). Window starts and ends grow
    /// with n, so the free slots of a safe interval [a, b) are a run, from
    /// the first slot starting at or after a to the last one ending by b,
    /// and every slot between two such runs is blocked. Costs O(m) for the m
    /// safe intervals met, each boundary found by arithmetic and checked on
    /// the very windows [`Conflicts::is_free`] asks about.
    pub fn slot_runs(
        &self,
        cell: Cell,
        lo: usize,
        hi: usize,
        slots: usize,
        visit: &mut impl FnMut(usize, usize, bool),
    ) {
        debug_assert!(lo >= 1);
        if lo > hi {
            return;
        }
        let clock = &self.clock;
        // The run not yet reported: runs of one kind that meet are joined.
        let mut pending: Option<(usize, usize, bool)> = None;
        let mut emit = |first: usize, last: usize, free: bool| match &mut pending {
            Some((_, end, kind)) if *kind == free => *end = last,
            _ => {
                if let Some((a, b, kind)) = pending.replace((first, last, free)) {
                    visit(a, b, kind);
                }
            }
        };
        // Slots from `next` on are not yet classified.
        let mut next = lo;
        let (from, _) = clock.window(lo, slots);
        self.table
            .safe_intervals(self.me, cell, from, &mut |a: f64, b: f64| {
                let first = clock.first_starting_from(a, next, hi);
                if first > next {
                    // Starting before this safe interval and not inside an
                    // earlier one: each window meets a held instant.
                    emit(next, first - 1, false);
                    next = first;
                }
                if first > hi {
                    return ControlFlow::Break(());
                }
                let last = clock.last_ending_by(b, first, hi, slots);
                if last >= first {
                    emit(first, last, true);
                    next = last + 1;
                }
                if next > hi {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
        if next <= hi {
            emit(next, hi, false);
        }
        if let Some((a, b, kind)) = pending {
            visit(a, b, kind);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_1_SQRT_2;

    #[test]
    fn rule_refuses_what_would_leave_gaps() {
        assert_eq!(
            HoldRule::new(-0.1, 0.0, 1.0),
            Err(HoldRuleError::BadBefore(-0.1))
        );
        assert_eq!(
            HoldRule::new(0.0, f64::INFINITY, 1.0),
            Err(HoldRuleError::BadAfter(f64::INFINITY))
        );
        assert!(matches!(
            HoldRule::new(0.0, 0.0, f64::NAN),
            Err(HoldRuleError::BadClearance(_))
        ));
        let rule = HoldRule::new(0.5, 1.0, 1.5).unwrap();
        assert_eq!(
            (rule.before_s(), rule.after_s(), rule.clearance_m()),
            (0.5, 1.0, 1.5)
        );
    }

    #[test]
    fn slot_windows_chain_without_gaps_and_the_last_is_open() {
        let rule = HoldRule::new(0.25, 0.5, 1.0).unwrap();
        let t0 = 10.3;
        let (s1, e1) = rule.slot_window(t0, FRAC_1_SQRT_2, 1, 4);
        assert_eq!(s1, t0 - 0.25);
        assert_eq!(e1, t0 + FRAC_1_SQRT_2 + 0.5);
        assert_eq!(rule.slot_window(t0, FRAC_1_SQRT_2, 4, 4).1, f64::INFINITY);
        // With no margins, slot n ends at the very float slot n + 1 starts.
        for n in 1..200 {
            let (_, end) = HoldRule::NONE.slot_window(t0, FRAC_1_SQRT_2, n, 300);
            let (next, _) = HoldRule::NONE.slot_window(t0, FRAC_1_SQRT_2, n + 1, 300);
            assert_eq!(end, next, "slot {n}");
        }
    }

    #[test]
    fn nothing_is_reserved_without_reservations() {
        let none: &dyn Reservations = &NoReservations;
        let me = AgentId(0);
        assert!(!none.is_blocked(me, Cell::new(1, 2), 0.0, f64::INFINITY));
        let mut cells = 0;
        none.for_each_blocked(me, f64::NEG_INFINITY, f64::INFINITY, &mut |_| cells += 1);
        assert_eq!(cells, 0);
        let mut seen = Vec::new();
        none.safe_intervals(me, Cell::new(0, 0), 3.5, &mut |a, b| {
            seen.push((a, b));
            ControlFlow::Continue(())
        });
        assert_eq!(seen, [(3.5, f64::INFINITY)]);
        none.safe_intervals(me, Cell::new(0, 0), f64::NAN, &mut |a, b| {
            seen.push((a, b));
            ControlFlow::Continue(())
        });
        assert_eq!(seen.len(), 1);
        assert_eq!(none.hold_rule(), HoldRule::NONE);
        assert!(none.is_clear_for(me));
    }

    #[test]
    fn clocks_refuse_times_whose_slots_would_merge() {
        let rule = HoldRule::NONE;
        assert!(SlotClock::new(3600.0, FRAC_1_SQRT_2, rule).is_ok());
        for (t0, slot) in [
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
            (0.0, 0.0),
            (0.0, f64::NAN),
            (1e15, 1.0),
        ] {
            let Err(PlanError::UnusableTime { t0_s, slot_s }) = SlotClock::new(t0, slot, rule)
            else {
                panic!("t0 {t0} s, slot {slot} s accepted");
            };
            assert_eq!(
                (t0_s.to_bits(), slot_s.to_bits()),
                (t0.to_bits(), slot.to_bits())
            );
        }
        // Just inside the bound, consecutive due times still differ.
        let t0 = 0.99 * MAX_T0_SLOTS;
        let clock = SlotClock::new(t0, 1.0, rule).unwrap();
        for n in 1..100 {
            assert!(clock.window(n, usize::MAX).0 < clock.window(n + 1, usize::MAX).0);
        }
    }
}

/// Why a reservation was refused: the fleet handed the table something no
/// planner of the same lattice produces.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReserveError {
    #[error("a trajectory without slots cannot be reserved")]
    EmptyTrajectory,
    #[error(
        "trajectory t0 = {t0_s} s with slots of {slot_s} s: both must be finite, the slot positive"
    )]
    BadTiming { t0_s: f64, slot_s: f64 },
    #[error("a stay must start at a finite time, got {0} s")]
    BadStayStart(f64),
    #[error("slot {slot} is cell ({}, {}), off the {nx} x {ny} lattice", .cell.i, .cell.j)]
    CellOutside {
        /// 1-based, as the trajectory's slots; 1 for a stay.
        slot: usize,
        cell: Cell,
        nx: u32,
        ny: u32,
    },
}

/// The side of a reservation table that the fleet, its owner, writes
/// (docs/model.md §5, "Reservations"): every AGV's plan is reserved as soon as
/// it is made, in the order plans are made, so that the next planner sees it.
pub trait ReservationBook: Reservations {
    /// Replaces `agent`'s holds from the plan's first window on with the
    /// plan's; the last slot is held until the agent's next plan.
    fn reserve_plan(&mut self, agent: AgentId, plan: &Trajectory) -> Result<(), ReserveError>;

    /// `agent` holds `cell` from `from_s` on, until its next plan (an AGV
    /// waiting for a plan, or standing where a trial starts it).
    fn reserve_stay(&mut self, agent: AgentId, cell: Cell, from_s: f64)
    -> Result<(), ReserveError>;

    /// Forgets the holds that end at or before `now_s`; no answer about an
    /// instant from `now_s` on changes.
    fn prune_before(&mut self, now_s: f64);

    /// The reservations as the planners read them.
    fn as_reservations(&self) -> &dyn Reservations;
}
