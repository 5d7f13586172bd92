//! The fleet with the team's A*, DP and DWA on the paper layout
//! (docs/model.md §2).

mod common;

use astar_planner::AStar;
use common::{check_trace, tasks_of};
use dp_planner::{DpConfig, DpPlanner};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, TaskStatus, TrialOutcome, run_trial};
use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{GlobalPlanner, MotionLimits};
use qosnav_fixtures::doubles::FieldMap;
use qosnav_fixtures::paper;

struct Paper {
    map: FieldMap<RasterPlanningMap>,
    radio: RasterRadioMap,
    dwa: Dwa,
}

impl Paper {
    fn new() -> Self {
        let map = FieldMap::new(paper::raster());
        let radio = paper::radio();
        let dwa = Dwa::new(DwaConfig::default()).expect("default DWA configuration");
        Self { map, radio, dwa }
    }

    fn run(&self, cfg: &FleetConfig, global: &dyn GlobalPlanner, trial: u64) -> TrialOutcome {
        run_trial(cfg, &self.map, &self.radio, global, &self.dwa, 3, trial).expect("a valid trial")
    }
}

fn config(duration_s: f64, memoize_plans: bool) -> FleetConfig {
    FleetConfig {
        duration_s,
        record_trace: true,
        memoize_plans,
        ..FleetConfig::paper(paper::transport_points())
    }
}

#[test]
fn astar_and_dwa_finish_tasks_within_their_limits() {
    let p = Paper::new();
    let cfg = config(900.0, false);
    let out = p.run(&cfg, &AStar::default(), 1);
    check_trace(&cfg, &out, &p.radio, Some(MotionLimits::PAPER));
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
    assert_eq!(p.run(&config(900.0, true), &AStar::default(), 1), out);
}

#[test]
fn dp_raises_the_se_of_the_same_trial() {
    let p = Paper::new();
    let cfg = config(600.0, false);
    let dp = DpPlanner::new(DpConfig::default());
    for trial in 0..2 {
        let astar = p.run(&cfg, &AStar::default(), trial);
        let proposed = p.run(&cfg, &dp, trial);
        check_trace(&cfg, &proposed, &p.radio, Some(MotionLimits::PAPER));
        assert!(proposed.tasks_finished() >= 10);
        // Paired: the same starts and destination sequences.
        for agv in 0..3 {
            let (a, d) = (tasks_of(&astar, agv), tasks_of(&proposed, agv));
            assert_eq!(a[0].start, d[0].start);
            assert!(
                a.iter()
                    .zip(&d)
                    .all(|(x, y)| x.destination == y.destination)
            );
        }
        // Without shadowing the SE map is smooth, and DP's detours toward the
        // BS pay: the paper reports about +5 %; this layout gives 5-7 %.
        let gain = proposed.mean_se() / astar.mean_se() - 1.0;
        assert!(gain > 0.02, "trial {trial}: DP gains only {gain}");
        // DP is a pure function of (g(start), g(goal)) and the maps too.
        assert_eq!(p.run(&config(600.0, true), &dp, trial), proposed);
    }
}
