//! Admission under priority coordination (docs/model.md §5, "Admission"):
//! which AGVs are on tasks and which wait, first come first released.
//!
//! Past a density its roadmap cannot carry, a fleet moves fewer tasks the
//! more AGVs it sends out, as traffic does past its critical density. The
//! fleet watches the share of its AGVs on tasks that have stood still for
//! [`STUCK_AFTER_S`] or more, smoothed over [`ADMISSION_TIME_CONSTANT_S`];
//! above the threshold, an AGV whose task ends waits instead of starting the
//! next, and none is released.

use std::collections::VecDeque;

/// The time constant of the smoothed share of stuck AGVs, s.
pub const ADMISSION_TIME_CONSTANT_S: f64 = 60.0;

/// Below this speed (m/s) and yaw rate (rad/s) an AGV stands still.
const STILL_BELOW: f64 = 0.01;

/// Whether an AGV with controls (`v`, `omega`) stands still.
pub(crate) fn stands_still(v: f64, omega: f64) -> bool {
    v.abs() < STILL_BELOW && omega.abs() < STILL_BELOW
}

/// An AGV on a task counts as *stuck* once it has stood still this long
/// (s), so that waiting for one AGV to pass is not counted.
pub const STUCK_AFTER_S: f64 = 15.0;

/// The queue of held AGVs and the state of the gate.
#[derive(Debug)]
pub(crate) struct Admission {
    max_active: usize,
    threshold: f64,
    /// The smoothed share of stuck AGVs on tasks.
    smoothed: f64,
    /// The AGVs held back, first come first released.
    queue: VecDeque<usize>,
    /// AGVs held since the last release step.
    joined: usize,
    /// Per AGV, since when it has stood still on a task.
    still_since: Vec<Option<f64>>,
}

impl Admission {
    /// At most `max_active` AGVs on tasks; the gate closes while the
    /// smoothed share of stuck ones exceeds `threshold` (1: never).
    pub(crate) fn new(max_active: usize, threshold: f64) -> Self {
        Self {
            max_active,
            threshold,
            smoothed: 0.0,
            queue: VecDeque::new(),
            joined: 0,
            still_since: Vec::new(),
        }
    }

    /// No gate and no limit: every AGV always on a task.
    pub(crate) fn open() -> Self {
        Self::new(usize::MAX, 1.0)
    }

    fn is_open(&self) -> bool {
        self.smoothed <= self.threshold
    }

    /// How many AGVs are held.
    pub(crate) fn held(&self) -> usize {
        self.queue.len()
    }

    /// Whether an AGV whose task has just ended must wait, `on_tasks`
    /// counting it: when more than the limit are on tasks, when others wait
    /// before it, or while the gate is closed (unless it is the last on a
    /// task).
    pub(crate) fn must_hold(&self, on_tasks: usize) -> bool {
        on_tasks > self.max_active || !self.queue.is_empty() || (!self.is_open() && on_tasks > 1)
    }

    /// Puts `agv` at the back of the queue.
    pub(crate) fn hold(&mut self, agv: usize) {
        self.queue.push_back(agv);
        self.joined += 1;
    }

    /// The step at `t_s` of a sampling time Δt = `dt_s`: smooths in the
    /// share of the AGVs on tasks that are stuck (`moving` yields (on a
    /// task, standing still) per AGV, in AGV order: [`stands_still`], and
    /// not dwelling, docs/model.md §5, "Dwells"), then returns the AGVs to release
    /// now, front of the queue first: while the gate is open, as many as
    /// joined since the last step and one more, within the limit; while
    /// closed, one if nobody is on a task.
    pub(crate) fn step(
        &mut self,
        t_s: f64,
        dt_s: f64,
        moving: impl Iterator<Item = (bool, bool)>,
    ) -> Vec<usize> {
        // A gate at a share of 1 or more never closes (the smoothed share
        // stays within 0..=1), so with nobody held there is nothing to
        // release and nothing to measure: the fleet's pass is skipped.
        if self.threshold >= 1.0 && self.queue.is_empty() {
            return Vec::new();
        }
        let (mut on_tasks, mut stuck) = (0usize, 0usize);
        for (agv, (on_task, still)) in moving.enumerate() {
            if agv >= self.still_since.len() {
                self.still_since.resize(agv + 1, None);
            }
            let still = on_task && still;
            let since = &mut self.still_since[agv];
            *since = if still {
                Some(since.unwrap_or(t_s))
            } else {
                None
            };
            if on_task {
                on_tasks += 1;
                stuck += usize::from(since.is_some_and(|s| t_s - s >= STUCK_AFTER_S));
            }
        }
        let share = if on_tasks == 0 {
            0.0
        } else {
            stuck as f64 / on_tasks as f64
        };
        let alpha = (dt_s / ADMISSION_TIME_CONSTANT_S).min(1.0);
        self.smoothed += alpha * (share - self.smoothed);
        let room = self.max_active.saturating_sub(on_tasks);
        let count = if self.is_open() {
            room.min(self.joined + 1)
        } else {
            usize::from(on_tasks == 0).min(room)
        };
        self.joined = 0;
        let count = count.min(self.queue.len());
        self.queue.drain(..count).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (on a task, standing still) for `n` AGVs of which the first `still`
    /// stand still.
    fn fleet(n: usize, still: usize) -> impl Iterator<Item = (bool, bool)> {
        (0..n).map(move |k| (true, k < still))
    }

    #[test]
    fn the_gate_closes_while_too_many_are_stuck_and_opens_again() {
        let mut a = Admission::new(usize::MAX, 0.2);
        assert!(!a.must_hold(10));
        // Half of ten stand still from t = 1 s: stuck from t = 16 s, then s
        // approaches 0.5 with the time constant and crosses 0.2 after
        // another -60 ln(1 - 0.2/0.5) = 30.6 s.
        let mut closed_at = None;
        for k in 1..=80 {
            assert!(a.step(k as f64, 1.0, fleet(10, 5)).is_empty());
            if closed_at.is_none() && a.must_hold(10) {
                closed_at = Some(k);
            }
        }
        assert_eq!(closed_at, Some(46));
        // Closed: whoever ends a task waits, unless it is the last one.
        assert!(a.must_hold(2) && !a.must_hold(1));
        a.hold(3);
        a.hold(7);
        assert!(
            a.step(81.0, 1.0, fleet(8, 4)).is_empty(),
            "nobody is released"
        );
        // With nobody on a task, one is released even so.
        assert_eq!(a.step(82.0, 1.0, fleet(0, 0)), vec![3]);
        // Everyone moving: the gate opens once s is back at 0.2, then
        // releases one per step beyond those that joined.
        let mut released = Vec::new();
        for k in 83..200 {
            released.extend(a.step(k as f64, 1.0, fleet(8, 0)));
        }
        assert_eq!(released, vec![7]);
        assert!(!a.must_hold(9));
    }

    /// Standing still for less than [`STUCK_AFTER_S`] at a time, however
    /// often, never closes the gate: waiting for another AGV to pass is not
    /// a jam.
    #[test]
    fn short_waits_do_not_count() {
        let mut a = Admission::new(usize::MAX, 0.05);
        for k in 0..3600 {
            // Every AGV stands still 14 s of every 15.
            let still = if k % 15 == 14 { 0 } else { 10 };
            a.step(k as f64, 1.0, fleet(10, still));
        }
        assert!(!a.must_hold(10));
        for k in 3600..3700 {
            a.step(k as f64, 1.0, fleet(10, 10));
        }
        assert!(a.must_hold(10), "a stand of 100 s does");
    }

    #[test]
    fn an_open_gate_serves_first_come_first_and_keeps_the_limit() {
        let mut a = Admission::new(3, 1.0);
        assert!(a.must_hold(4) && !a.must_hold(3));
        for agv in [5, 1, 4] {
            a.hold(agv);
        }
        // Two on tasks, room for one.
        assert_eq!(a.step(1.0, 1.0, fleet(2, 2)), vec![5]);
        // Someone waits, so the next to end a task queues behind.
        assert!(a.must_hold(1));
        a.hold(0);
        assert_eq!(a.step(2.0, 1.0, fleet(1, 1)), vec![1, 4]);
        assert_eq!(a.step(3.0, 1.0, fleet(3, 3)), Vec::<usize>::new());
        assert_eq!(a.held(), 1);
        // A threshold of 1 never closes, however many are stuck.
        let mut never = Admission::open();
        for k in 0..1000 {
            never.step(k as f64, 1.0, fleet(10, 10));
        }
        assert!(!never.must_hold(10));
    }
}
