//! The plans a method's global planner refused in a run (docs/model.md §5):
//! counted per method, the first one kept for the message, and a run whose
//! plans all failed refused. A run, a shard's records and a merge all use
//! them, so they sit apart from each.

use fleet_sim::{TaskStatus, TrialOutcome};
use nav_core::{DVec2, PlanError};
use serde::{Deserialize, Serialize};

/// The first plan a method's planner refused in a run: in trial order, then
/// by time, then by AGV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFailure {
    pub trial: u64,
    pub t0_s: f64,
    pub agv: usize,
    /// The planner's error, as its message: a shard's records carry it as
    /// text (docs/model.md §6, "Shards").
    pub error: String,
}

impl std::fmt::Display for PlanFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "trial {}, AGV {} at t = {} s: {}",
            self.trial, self.agv, self.t0_s, self.error
        )
    }
}

/// How many of a method's plans failed in a run (docs/model.md §5: a failed
/// plan costs the AGV one sampling time; a run in which all failed is an
/// error, not a result).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFailures {
    pub method: &'static str,
    /// Plans asked for (one per task).
    pub plans: u64,
    pub failed: u64,
    pub first: Option<PlanFailure>,
}

impl PlanFailures {
    pub fn new(method: &'static str) -> Self {
        Self {
            method,
            plans: 0,
            failed: 0,
            first: None,
        }
    }

    /// Adds the plans of the next trial, whose positions are in the engines'
    /// frame with the map frame's `origin` at the area's corner: messages
    /// give them in the map frame (docs/model.md §2).
    pub(crate) fn add(&mut self, outcome: &TrialOutcome, origin: DVec2) {
        self.plans += outcome.tasks.len() as u64;
        let failures = outcome.tasks.iter().filter_map(|t| match &t.status {
            TaskStatus::PlanFailed(error) => Some(PlanFailure {
                trial: outcome.trial,
                t0_s: t.t0_s,
                agv: t.agv,
                error: in_map_frame(error, origin).to_string(),
            }),
            _ => None,
        });
        for failure in failures {
            self.failed += 1;
            // Trials arrive in order, so only the first trial with a failure
            // can hold the run's first one.
            let earlier = match &self.first {
                None => true,
                Some(f) => {
                    f.trial == failure.trial && (failure.t0_s, failure.agv) < (f.t0_s, f.agv)
                }
            };
            if earlier {
                self.first = Some(failure);
            }
        }
    }

    /// Adds the failures of a later trial (trials come in order, so the
    /// first failure stays the earliest).
    pub fn merge(&mut self, later: &PlanFailures) {
        self.plans += later.plans;
        self.failed += later.failed;
        if self.first.is_none() {
            self.first.clone_from(&later.first);
        }
    }

    /// One line for stderr when some plans, but not all, failed.
    pub fn warning(&self) -> Option<String> {
        let first = self.first.as_ref()?;
        Some(format!(
            "{}: {} of {} plans failed (the first: {first})",
            self.method, self.failed, self.plans
        ))
    }
}

/// `error` with its positions moved by `origin` into the map frame (a
/// cell is a cell in either frame).
fn in_map_frame(error: &PlanError, origin: DVec2) -> PlanError {
    match error {
        PlanError::StartOutside(p) => PlanError::StartOutside(*p + origin),
        PlanError::GoalOutside(p) => PlanError::GoalOutside(*p + origin),
        other => other.clone(),
    }
}

/// A run that measured nothing because the global planner refused every
/// task of one of its methods.
#[derive(Debug, thiserror::Error)]
#[error("{method}: all {plans} plans failed{}", .first.as_ref().map(|f| format!(", the first: {f}")).unwrap_or_default())]
pub struct AllPlansFailed {
    pub method: &'static str,
    pub plans: u64,
    pub first: Option<Box<PlanFailure>>,
}

/// A method none of whose plans succeeded measured nothing: an error.
pub fn refuse_all_failed(failures: &[PlanFailures]) -> Result<(), AllPlansFailed> {
    match failures.iter().find(|f| f.plans > 0 && f.failed == f.plans) {
        Some(all) => Err(AllPlansFailed {
            method: all.method,
            plans: all.plans,
            first: all.first.clone().map(Box::new),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fleet_sim::TaskRecord;
    use nav_core::{Cell, DVec2, PlanError};

    fn task(agv: usize, t0_s: f64, status: TaskStatus) -> TaskRecord {
        TaskRecord {
            agv,
            index: 0,
            start: DVec2::ZERO,
            destination: 1,
            t0_s,
            slots: 0,
            planned_travel_s: 0.0,
            end_s: t0_s,
            status,
        }
    }

    fn outcome(trial: u64, tasks: Vec<TaskRecord>) -> TrialOutcome {
        TrialOutcome {
            trial,
            sampling_time_s: 1.0,
            se: vec![vec![1.0]],
            tasks,
            obstacle_violations: 0,
            agv_violations: 0,
            distance_m: vec![0.0],
            trace: Vec::new(),
            plans: Vec::new(),
            separation: fleet_sim::Separation::default(),
            plan_waits: 0,
            replans: 0,
            held_s: 0.0,
            trace_qos: Vec::new(),
            qos: None,
        }
    }

    fn failed(i: u32) -> TaskStatus {
        TaskStatus::PlanFailed(PlanError::Unreachable {
            from: Cell::new(i, 0),
            to: Cell::new(0, 0),
        })
    }

    #[test]
    fn the_first_failure_is_by_trial_then_time_then_agv() {
        let mut f = PlanFailures::new("m");
        f.add(
            &outcome(3, vec![task(1, 9.0, TaskStatus::Finished)]),
            DVec2::ZERO,
        );
        // Within a trial, tasks come ordered by AGV; the earliest t0 wins.
        f.add(
            &outcome(4, vec![task(0, 20.0, failed(1)), task(2, 5.0, failed(2))]),
            DVec2::ZERO,
        );
        f.add(&outcome(5, vec![task(0, 1.0, failed(3))]), DVec2::ZERO);
        assert_eq!((f.plans, f.failed), (4, 3));
        let first = f.first.clone().unwrap();
        assert_eq!((first.trial, first.agv, first.t0_s), (4, 2, 5.0));
        assert!(
            f.warning()
                .unwrap()
                .starts_with("m: 3 of 4 plans failed (the first: trial 4, AGV 2 at t = 5 s")
        );
        assert!(refuse_all_failed(&[f]).is_ok());
    }

    #[test]
    fn failed_plans_are_told_in_the_map_frame() {
        let mut f = PlanFailures::new("m");
        let outside = TaskStatus::PlanFailed(PlanError::StartOutside(DVec2::new(1.5, 50.8)));
        f.add(
            &outcome(0, vec![task(0, 7.0, outside)]),
            DVec2::new(-15.0, -25.0),
        );
        let first = f.first.unwrap();
        assert_eq!(
            first.error,
            "start (-13.5, 25.799999999999997) m is outside the area"
        );
    }

    #[test]
    fn a_run_whose_plans_all_failed_is_an_error() {
        let mut f = PlanFailures::new("m");
        f.add(
            &outcome(0, vec![task(0, 0.0, failed(1)), task(1, 0.0, failed(2))]),
            DVec2::ZERO,
        );
        assert!(matches!(
            refuse_all_failed(&[PlanFailures::new("ok"), f]),
            Err(AllPlansFailed {
                method: "m",
                plans: 2,
                ..
            })
        ));
        // No plan at all is not a failure of the planner.
        assert!(refuse_all_failed(&[PlanFailures::new("none")]).is_ok());
        assert_eq!(PlanFailures::new("none").warning(), None);
    }
}
