//! What the examples share: a loop that drives AGVs along trajectories with
//! the planner. The map of their own (a hall of round pillars) and the
//! hand-written trajectories are `qosnav_fixtures::pillar` and `::paths`,
//! which the benchmark uses too.

use dwa_planner::{Dwa, target_for};
use nav_core::{AgvState, Control, LocalPlanner, PlanningMap, Pose, Trajectory};

/// An AGV has arrived within this distance of its destination (docs/model.md §5).
pub const ARRIVAL_M: f64 = 0.5;

/// One AGV's sampled motion: the state at t = 0, Δt, 2Δt, ...
#[derive(Debug, Clone)]
pub struct Run {
    pub states: Vec<AgvState>,
    /// When it came within [`ARRIVAL_M`] of its last cell, if it did.
    pub arrival_s: Option<f64>,
}

/// Drives each AGV along its trajectory from the centre of its first cell,
/// at rest and facing its destination (eqs. 4c-4e), until all have arrived
/// or `limit_s` has passed. Every AGV decides from the same snapshot.
pub fn drive(dwa: &Dwa, map: &dyn PlanningMap, paths: &[Trajectory], limit_s: f64) -> Vec<Run> {
    let g = *map.geometry();
    let dt = dwa.sampling_time_s();
    let goal = |p: &Trajectory| g.centre(*p.cells.last().expect("a trajectory has cells"));
    let mut fleet: Vec<AgvState> = paths
        .iter()
        .map(|p| {
            let start = g.centre(p.cells[0]);
            let heading = goal(p) - start;
            AgvState {
                pose: Pose {
                    position: start,
                    theta: heading.y.atan2(heading.x),
                },
                control: Control::default(),
            }
        })
        .collect();
    let mut runs: Vec<Run> = fleet
        .iter()
        .map(|s| Run {
            states: vec![*s],
            arrival_s: None,
        })
        .collect();
    let mut t = 0.0;
    while t < limit_s && runs.iter().any(|r| r.arrival_s.is_none()) {
        let snapshot = fleet.clone();
        for (me, (state, path)) in fleet.iter_mut().zip(paths).enumerate() {
            let target = target_for(path, t, dt, &g).expect("a trajectory has cells");
            let u = if runs[me].arrival_s.is_some() {
                Control::default()
            } else {
                dwa.decide(me, &snapshot, target, map)
            };
            *state = AgvState {
                pose: state.pose.advance(u, dt),
                control: u,
            };
        }
        t += dt;
        for (run, (state, path)) in runs.iter_mut().zip(fleet.iter().zip(paths)) {
            run.states.push(*state);
            if run.arrival_s.is_none() && state.pose.position.distance(goal(path)) <= ARRIVAL_M {
                run.arrival_s = Some(t);
            }
        }
    }
    runs
}
