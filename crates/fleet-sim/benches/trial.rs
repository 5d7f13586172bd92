//! One 3600 s, three-AGV trial per method (`astar` = A* + DWA, `proposed` =
//! DP + DWA) on the paper layout (docs/model.md §2) with a smooth SE map, with
//! and without plan memoization, with a QoS requirement (docs/model.md §5,
//! "QoS": its cost against the same trial without), and the same trial with
//! trivial planners to show the cost of the loop itself.

use astar_planner::AStar;
use criterion::{Criterion, criterion_group, criterion_main};
use dp_planner::{DpConfig, DpPlanner};
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, run_trial};
use nav_core::{GlobalPlanner, LocalPlanner, PlanningMap};
use qosnav_fixtures::doubles::{FieldMap, Pursuit, StraightPlanner};
use qosnav_fixtures::paper;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = FleetConfig::paper(paper::transport_points());
    let memo = FleetConfig {
        memoize_plans: true,
        ..cfg.clone()
    };
    let qos = FleetConfig {
        qos: Some(qos::Requirement {
            scheduler: qos::Scheduler::EqualShare,
            bandwidth_hz: 100e6,
            classes: vec![qos::Class {
                agvs: 0..3,
                required_bps: 200e6,
                survival_s: 2.0,
            }],
        }),
        ..memo.clone()
    };
    // The raster map's own distance is a scan of every blocked cell; the
    // interpolated field stands in for the grid crate's fast field.
    let layout = FieldMap::new(paper::raster());
    let open = FieldMap::new(paper::open_hall_raster());
    let radio = paper::radio();
    let dwa = Dwa::new(DwaConfig::default()).expect("default DWA configuration");
    let astar = AStar::default();
    let dp = DpPlanner::new(DpConfig::default());
    let straight = StraightPlanner::new(1.3);
    let pursuit = Pursuit::paper();

    let mut group = c.benchmark_group("trial_3600s_3agv");
    group.sample_size(10);
    let mut run = |name: &str,
                   cfg: &FleetConfig,
                   map: &dyn PlanningMap,
                   global: &dyn GlobalPlanner,
                   local: &dyn LocalPlanner| {
        group.bench_function(name, |b| {
            b.iter(|| {
                run_trial(cfg, map, &radio, global, local, 0, black_box(0)).expect("a valid trial")
            })
        });
    };
    run(
        "loop_straight_pursuit_open_hall",
        &cfg,
        &open,
        &straight,
        &pursuit,
    );
    run("astar_dwa", &cfg, &layout, &astar, &dwa);
    run("astar_dwa_memoized", &memo, &layout, &astar, &dwa);
    run("astar_dwa_memoized_qos", &qos, &layout, &astar, &dwa);
    run("proposed_dp_dwa", &cfg, &layout, &dp, &dwa);
    run("proposed_dp_dwa_memoized", &memo, &layout, &dp, &dwa);
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
