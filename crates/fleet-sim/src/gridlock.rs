//! Gridlocks in a traced trial (docs/model.md §5, "Gridlocks"): AGVs that
//! hold each other in place, each with a task it neither finishes nor moves
//! on. Wait-and-replan coordination gridlocks on single-lane aisles and in
//! dead ends; this finds where and when, from the trace alone.

use crate::{TaskStatus, TrialOutcome};
use nav_core::DVec2;
use std::collections::HashMap;

/// What counts as a gridlock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridlockRule {
    /// The shortest span, s.
    pub window_s: f64,
    /// How far a member may move from where it was at the span's start, m.
    pub radius_m: f64,
    /// How near a member is to another at the span's start, m.
    pub near_m: f64,
}

impl Default for GridlockRule {
    /// A minute, half a cell of the paper's lattice, and D_hit + D_safe:
    /// two AGVs nearer than the planning clearance cannot pass each other on
    /// the free cells (docs/model.md §2).
    fn default() -> Self {
        Self {
            window_s: 60.0,
            radius_m: 0.5,
            near_m: 3.0,
        }
    }
}

/// A gridlock: its members held from `start_s` to `end_s`, both sampling
/// times of the trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Gridlock {
    pub start_s: f64,
    pub end_s: f64,
    /// The AGVs, in increasing index.
    pub agvs: Vec<usize>,
}

impl Gridlock {
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// The gridlocks of a traced trial, ordered by start, then members
/// (docs/model.md §5, "Gridlocks"); none without a trace.
///
/// AGV i is *held* over the sampling times s..=e when at each of them it
/// has an open task (its trace row's task is not a plan failure), it
/// finishes no task in (t_s, t_e] (an abandoned task does not end a hold:
/// the next one waits where the last did), and it is within `radius_m` of
/// its position at t_s. A gridlock is a set of two or more AGVs, each held
/// over s..=e with t_e − t_s ≥ `window_s`, that is connected at t_s by
/// links between members within `near_m` of each other. From each start s
/// in time order, and for it each such set that is a connected piece of the
/// AGVs held at least `window_s` from s, with e the last time all of them
/// are held: a set and span inside one found already (a subset of its
/// members, ending no later) is not reported again, and one with the same
/// members overlapping one found already extends that one's end.
///
/// Cost: per start, each AGV's hold is followed until it ends, so a trace
/// of K steps whose AGVs stand still for L steps costs about K·n·L.
pub fn gridlocks(outcome: &TrialOutcome, rule: &GridlockRule) -> Vec<Gridlock> {
    let trace = Trace::of(outcome);
    let held_until = |s: usize, i: usize| -> Option<usize> {
        let at = trace.at(s, i)?;
        let mut e = s;
        while let Some(next) = trace.at(e + 1, i) {
            if next.finished != at.finished || next.position.distance(at.position) > rule.radius_m {
                break;
            }
            e += 1;
        }
        Some(e)
    };
    let mut found: Vec<Gridlock> = Vec::new();
    for s in 0..trace.times.len() {
        let t_s = trace.times[s];
        let held: Vec<(usize, usize)> = (0..trace.agvs)
            .filter_map(|i| held_until(s, i).map(|e| (i, e)))
            .filter(|&(_, e)| trace.times[e] - t_s >= rule.window_s)
            .collect();
        for piece in pieces(&held, |a, b| {
            let (pa, pb) = (trace.position(s, a), trace.position(s, b));
            pa.distance(pb) <= rule.near_m
        }) {
            let agvs: Vec<usize> = piece.iter().map(|&(i, _)| i).collect();
            let end = piece.iter().map(|&(_, e)| e).min().unwrap_or(s);
            let end_s = trace.times[end];
            let covered = found
                .iter()
                .any(|g| end_s <= g.end_s && agvs.iter().all(|a| g.agvs.contains(a)));
            if covered {
                continue;
            }
            match found.iter_mut().find(|g| g.agvs == agvs && t_s <= g.end_s) {
                Some(g) => g.end_s = end_s,
                None => found.push(Gridlock {
                    start_s: t_s,
                    end_s,
                    agvs,
                }),
            }
        }
    }
    found.sort_by(|a, b| a.start_s.total_cmp(&b.start_s).then(a.agvs.cmp(&b.agvs)));
    found
}

/// The connected pieces of two or more of `held` (AGV, end) under `near`,
/// each in increasing AGV order, pieces by their first AGV.
fn pieces(
    held: &[(usize, usize)],
    near: impl Fn(usize, usize) -> bool,
) -> Vec<Vec<(usize, usize)>> {
    let mut group: Vec<usize> = (0..held.len()).collect();
    fn root(group: &mut [usize], mut a: usize) -> usize {
        while group[a] != a {
            group[a] = group[group[a]];
            a = group[a];
        }
        a
    }
    for a in 0..held.len() {
        for b in a + 1..held.len() {
            if near(held[a].0, held[b].0) {
                let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                group[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut out: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut first_of: HashMap<usize, usize> = HashMap::new();
    for (k, &h) in held.iter().enumerate() {
        let r = root(&mut group, k);
        match first_of.get(&r) {
            Some(&slot) => out[slot].push(h),
            None => {
                first_of.insert(r, out.len());
                out.push(vec![h]);
            }
        }
    }
    out.retain(|p| p.len() >= 2);
    out
}

/// One AGV at one sampling time, as the detector needs it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    position: DVec2,
    /// Tasks the AGV finished up to this time.
    finished: usize,
}

/// The trace as a table: `samples[k * agvs + i]` is AGV i at `times[k]`,
/// `None` where it has no open task (or no row).
#[derive(Debug)]
struct Trace {
    times: Vec<f64>,
    agvs: usize,
    samples: Vec<Option<Sample>>,
}

impl Trace {
    fn of(outcome: &TrialOutcome) -> Trace {
        let agvs = outcome.trace.iter().map(|r| r.agv + 1).max().unwrap_or(0);
        let mut times: Vec<f64> = Vec::new();
        for r in &outcome.trace {
            if times.last() != Some(&r.t_s) {
                times.push(r.t_s);
            }
        }
        let status: HashMap<(usize, u32), &TaskStatus> = outcome
            .tasks
            .iter()
            .map(|t| ((t.agv, t.index), &t.status))
            .collect();
        let mut finishes: Vec<Vec<f64>> = vec![Vec::new(); agvs];
        for t in &outcome.tasks {
            if t.status == TaskStatus::Finished && t.agv < agvs {
                finishes[t.agv].push(t.end_s);
            }
        }
        for f in &mut finishes {
            f.sort_by(f64::total_cmp);
        }
        let mut samples = vec![None; times.len() * agvs];
        let mut k = 0;
        for r in &outcome.trace {
            while times[k] != r.t_s {
                k += 1;
            }
            let open = status
                .get(&(r.agv, r.task))
                .is_some_and(|s| !matches!(s, TaskStatus::PlanFailed(_)));
            if open {
                samples[k * agvs + r.agv] = Some(Sample {
                    position: r.pose.position,
                    finished: finishes[r.agv].partition_point(|&e| e <= r.t_s),
                });
            }
        }
        Trace {
            times,
            agvs,
            samples,
        }
    }

    fn at(&self, k: usize, i: usize) -> Option<Sample> {
        if k >= self.times.len() {
            return None;
        }
        self.samples[k * self.agvs + i]
    }

    fn position(&self, k: usize, i: usize) -> DVec2 {
        self.at(k, i).map_or(DVec2::NAN, |s| s.position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Separation, TaskRecord, TraceRow};
    use nav_core::{Control, Pose};

    /// A 200 s trace at Δt = 1 s of AGVs at `path(agv, t)`, each on one
    /// task for the whole trial.
    fn outcome(agvs: usize, path: impl Fn(usize, f64) -> DVec2) -> TrialOutcome {
        let mut trace = Vec::new();
        for k in 0..=200 {
            let t = k as f64;
            for agv in 0..agvs {
                let p = path(agv, t);
                trace.push(TraceRow {
                    t_s: t,
                    agv,
                    pose: Pose::new(p.x, p.y, 0.0),
                    control: Control::default(),
                    se_bps_hz: 1.0,
                    task: 0,
                });
            }
        }
        let tasks = (0..agvs)
            .map(|agv| TaskRecord {
                agv,
                index: 0,
                start: path(agv, 0.0),
                destination: 0,
                t0_s: 0.0,
                slots: 10,
                planned_travel_s: 10.0,
                end_s: 200.0,
                status: TaskStatus::Unfinished,
            })
            .collect();
        TrialOutcome {
            trial: 0,
            sampling_time_s: 1.0,
            se: vec![vec![1.0; 201]; agvs],
            tasks,
            obstacle_violations: 0,
            agv_violations: 0,
            distance_m: vec![0.0; agvs],
            separation: Separation::default(),
            plan_waits: 0,
            replans: 0,
            held_s: 0.0,
            trace,
            plans: Vec::new(),
            trace_qos: Vec::new(),
            qos: None,
        }
    }

    /// Two AGVs 1.5 m apart, facing each other; `moving` after t = 50 s
    /// they drive apart at 1 m/s, else they stay (with a jitter far below
    /// the radius) until t = 150 s.
    fn facing(moving: bool) -> TrialOutcome {
        outcome(2, |agv, t| {
            let side = if agv == 0 { -1.0 } else { 1.0 };
            let x = if moving && t > 50.0 {
                0.75 + (t - 50.0)
            } else if t > 150.0 {
                0.75 + (t - 150.0)
            } else {
                0.75 + 0.01 * (t * 0.3).sin()
            };
            DVec2::new(20.0 + side * x, 10.0)
        })
    }

    #[test]
    fn two_agvs_frozen_face_to_face_for_100_s_are_one_gridlock() {
        let found = gridlocks(&facing(false), &GridlockRule::default());
        assert_eq!(
            found,
            vec![Gridlock {
                start_s: 0.0,
                end_s: 150.0,
                agvs: vec![0, 1],
            }]
        );
    }

    #[test]
    fn the_same_agvs_moving_apart_are_none() {
        assert_eq!(gridlocks(&facing(true), &GridlockRule::default()), vec![]);
    }

    #[test]
    fn a_lone_frozen_agv_is_none() {
        let lone = outcome(2, |agv, t| {
            if agv == 0 {
                DVec2::new(5.0, 5.0)
            } else {
                DVec2::new(30.0, 5.0 + t.min(10.0))
            }
        });
        assert_eq!(gridlocks(&lone, &GridlockRule::default()), vec![]);
        let alone = outcome(1, |_, _| DVec2::new(5.0, 5.0));
        assert_eq!(gridlocks(&alone, &GridlockRule::default()), vec![]);
    }

    #[test]
    fn a_finished_task_ends_the_hold_and_a_plan_failure_is_no_open_task() {
        let mut o = facing(false);
        o.tasks[0].status = TaskStatus::Finished;
        o.tasks[0].end_s = 30.0;
        for r in o.trace.iter_mut().filter(|r| r.agv == 0 && r.t_s >= 30.0) {
            r.task = 1;
        }
        o.tasks.insert(
            1,
            TaskRecord {
                index: 1,
                t0_s: 30.0,
                status: TaskStatus::Unfinished,
                ..o.tasks[0].clone()
            },
        );
        // Held from 30 s on, after the finish: one gridlock of 120 s.
        let found = gridlocks(&o, &GridlockRule::default());
        assert_eq!(found.len(), 1);
        assert_eq!((found[0].start_s, found[0].end_s), (30.0, 150.0));
        o.tasks[1].status = TaskStatus::PlanFailed(nav_core::PlanError::NoFreeCell);
        assert_eq!(gridlocks(&o, &GridlockRule::default()), vec![]);
    }

    #[test]
    fn no_trace_no_gridlock() {
        let mut o = facing(false);
        o.trace.clear();
        assert_eq!(gridlocks(&o, &GridlockRule::default()), vec![]);
    }
}
