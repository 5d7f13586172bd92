//! The fleet with the team's A* and DWA on SPEC §5's layout.

mod common;

use astar_planner::AStar;
use common::{FieldMap, check_trace, paper_layout, paper_points, paper_radio};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, TaskStatus, run_trial};
use nav_core::{MotionLimits, PlanningMap};

#[test]
fn astar_and_dwa_finish_tasks_within_their_limits() {
    let map = FieldMap::new(paper_layout());
    let radio = paper_radio(*map.geometry());
    let dwa = Dwa::new(DwaConfig::default()).unwrap();
    let cfg = FleetConfig {
        duration_s: 900.0,
        record_trace: true,
        ..FleetConfig::paper(paper_points())
    };
    let out = run_trial(&cfg, &map, &radio, &AStar::default(), &dwa, 3, 1).unwrap();
    check_trace(&cfg, &out, &radio, Some(MotionLimits::PAPER));
    assert!(
        out.tasks_finished() >= 20,
        "{} finished",
        out.tasks_finished()
    );
    assert_eq!(out.plan_failures(), 0);
    // The shortest path is followed closely: DWA's detours and acceleration
    // cost time, but no finished task takes more than twice τ_t0.
    assert!(out.normalised_times().all(|x| x > 0.5 && x < 2.0));
    assert!(
        out.tasks
            .iter()
            .filter(|t| t.status == TaskStatus::Finished)
            .all(|t| t.slots > 1)
    );

    // A* is a pure function of (g(start), g(goal)) and the maps.
    let memo = FleetConfig {
        memoize_plans: true,
        ..cfg.clone()
    };
    assert_eq!(
        run_trial(&memo, &map, &radio, &AStar::default(), &dwa, 3, 1).unwrap(),
        out
    );
}
