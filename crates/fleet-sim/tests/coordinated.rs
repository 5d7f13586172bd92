//! The coordinated fleet's own rules (docs/model.md §5, "Coordinated
//! fleets"): destinations that cannot be reached conflict-free are not
//! drawn, and an AGV far off its plan plans again from where it is.

mod common;

use astar_planner::AStar;
use common::{hall, hall_points, smooth_radio};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, TaskStatus, TrialOutcome, run_coordinated_trial, run_trial};
use nav_core::{
    AgvState, Control, DVec2, GlobalPlanner, HoldRule, LocalPlanner, PlanningMap, RadioMap,
};
use qosnav_fixtures::doubles::{Pursuit, StraightPlanner};
use qosnav_fixtures::paper;
use reservations::ReservationTable;
use std::sync::atomic::{AtomicU32, Ordering};

/// The hold rule of the scenario defaults: D_hit + 0.5 m, 1 s before, 2 s after.
fn rule() -> HoldRule {
    HoldRule::new(1.0, 2.0, 1.5).expect("a valid hold rule")
}

fn coordinated(
    cfg: &FleetConfig,
    map: &dyn PlanningMap,
    radio: &dyn RadioMap,
    global: &dyn GlobalPlanner,
    local: &dyn LocalPlanner,
    trial: u64,
) -> TrialOutcome {
    let mut table = ReservationTable::new(*map.geometry(), rule());
    run_coordinated_trial(cfg, map, radio, global, local, &mut table, 5, trial)
        .expect("a valid trial")
}

/// Two AGVs on three points of the paper hall: each starts on a point the
/// other might draw. With the paper's draw the first AGV is bound for the
/// second's start point half the time, and the second for the first's
/// half of those times: the two then wait for each other's plans, which
/// never come, and abandon both tasks after `plan_wait_limit_s` (a quarter
/// of the trials, so P(no such trial in 24) = 0.75^24 < 0.1 %). Points held
/// for ever are not drawn, so no task is abandoned.
#[test]
fn agvs_are_not_sent_to_where_another_stands_without_a_plan() {
    let map = paper::raster();
    let radio = paper::radio();
    let points = paper::transport_points();
    let cfg = FleetConfig {
        agv_count: 2,
        duration_s: 300.0,
        transport_points: vec![points[0], points[2], points[4]],
        ..FleetConfig::paper(Vec::new())
    };
    let dwa = Dwa::new(DwaConfig {
        safety_filter: true,
        ..DwaConfig::default()
    })
    .expect("a valid DWA");
    for trial in 0..24 {
        let out = coordinated(&cfg, &map, &radio, &AStar::default(), &dwa, trial);
        assert_eq!(out.tasks_abandoned(), 0, "trial {trial}: {:?}", out.tasks);
        assert!(out.tasks_finished() >= 2, "trial {trial}: {:?}", out.tasks);
    }
}

/// Pursuit that stands still for its first `stall` calls: an AGV held up
/// (by the safety filter, say) while its plan moves on.
struct Stalled {
    pursuit: Pursuit,
    stall: u32,
    calls: AtomicU32,
}

impl LocalPlanner for Stalled {
    fn sampling_time_s(&self) -> f64 {
        self.pursuit.sampling_time_s()
    }

    fn decide(
        &self,
        me: usize,
        fleet: &[AgvState],
        target: DVec2,
        map: &dyn PlanningMap,
    ) -> Control {
        if self.calls.fetch_add(1, Ordering::Relaxed) < self.stall {
            return Control::default();
        }
        self.pursuit.decide(me, fleet, target, map)
    }
}

/// One AGV held up for 20 s at the start of its first task: coordinated, it
/// plans that task again whenever it is more than `replan_deviation_m` from
/// where its plan has it, and the task keeps its first plan's τ_t0;
/// uncoordinated, or with an infinite deviation, it never replans.
#[test]
fn an_agv_far_off_its_plan_plans_again_and_keeps_its_first_promise() {
    let map = hall(20.0, |_| false);
    let radio = smooth_radio(*map.geometry());
    let cfg = FleetConfig {
        agv_count: 1,
        duration_s: 120.0,
        replan_deviation_m: 3.0,
        ..FleetConfig::paper(hall_points())
    };
    let stalled = || Stalled {
        pursuit: Pursuit::paper(),
        stall: 20,
        calls: AtomicU32::new(0),
    };
    let planner = StraightPlanner::new(1.0);
    let replanned = coordinated(&cfg, &map, &radio, &planner, &stalled(), 0);
    let alone = run_trial(&cfg, &map, &radio, &planner, &stalled(), 5, 0).expect("a valid trial");
    let never = FleetConfig {
        replan_deviation_m: f64::INFINITY,
        ..cfg.clone()
    };
    let kept = coordinated(&never, &map, &radio, &planner, &stalled(), 0);

    assert!(replanned.replans >= 2, "{} replans", replanned.replans);
    assert_eq!(alone.replans, 0);
    assert_eq!(kept.replans, 0);
    // A single AGV draws the same destinations either way, so its first
    // task is the same task with the same first plan.
    let (first, first_alone) = (&replanned.tasks[0], &alone.tasks[0]);
    assert_eq!(first.destination, first_alone.destination);
    assert_eq!(first.slots, first_alone.slots);
    assert_eq!(first.planned_travel_s, first_alone.planned_travel_s);
    assert_eq!(first.status, TaskStatus::Finished, "{:?}", replanned.tasks);
}
