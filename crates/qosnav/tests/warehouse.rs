//! `scenarios/warehouse.json` obeys the scenario rules: walls around the
//! hall, every transport point free for planning and reachable from every
//! other, room for a fleet of 100 AGVs.
#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
mod common;

use common::workspace_root;
use nav_core::{DVec2, PlanRequest};
use qosnav::{Method, Scenario, World};

fn warehouse() -> World {
    let path = workspace_root().join("scenarios/warehouse.json");
    World::new(Scenario::load(&path).unwrap()).unwrap()
}

#[test]
fn the_hall_is_large_with_many_transport_points_and_thirty_agvs() {
    let world = warehouse();
    let g = world.geometry();
    assert_eq!((g.width_m(), g.height_m()), (100.0, 60.0));
    // Each of up to 100 AGVs needs a start point of its own, and a choice
    // of destinations besides.
    assert!(world.transport_points().len() >= 120);
    assert_eq!(world.scenario().agvs.count, 30);
}

#[test]
fn walls_close_the_hall() {
    let world = warehouse();
    let (w, h) = (world.geometry().width_m(), world.geometry().height_m());
    for k in 0..=400 {
        let s = f64::from(k) / 400.0;
        for p in [
            DVec2::new(s * w, 0.0),
            DVec2::new(s * w, h),
            DVec2::new(0.0, s * h),
            DVec2::new(w, s * h),
        ] {
            assert_eq!(
                world.planning_map().exact_obstacle_distance(p),
                0.0,
                "{p} is open"
            );
        }
    }
}

#[test]
fn transport_points_are_free_and_apart() {
    let world = warehouse();
    let planning = &world.scenario().planning;
    let clearance = planning.hit_distance_m + planning.safety_margin_m;
    assert_eq!(clearance, 3.0, "the default D_hit + D_safe");
    let points = world.transport_points();
    for (k, &p) in points.iter().enumerate() {
        assert!(
            world.planning_map().exact_obstacle_distance(p) >= clearance,
            "point {k}"
        );
        let cell = world.geometry().cell_containing(p).unwrap();
        assert!(world.planning_map().is_free(cell), "point {k}");
    }
    let radius = world.scenario().agvs.arrival_radius_m;
    for (k, a) in points.iter().enumerate() {
        for b in &points[k + 1..] {
            assert!(a.distance(*b) > radius, "{a} and {b}");
        }
    }
}

#[test]
fn every_transport_point_is_reachable_from_every_other() {
    // Free cells with A*'s moves form an undirected graph, so one point that
    // reaches all others puts them all in one component.
    let world = warehouse();
    let radio = world.radio_map(0, 0, false).unwrap();
    let astar = world.global_planner(Method::ASTAR.global);
    let points = world.transport_points();
    for (k, &goal) in points.iter().enumerate().skip(1) {
        let request = PlanRequest {
            start: points[0],
            goal,
            t0_s: 0.0,
            agent: nav_core::AgentId(0),
        };
        let plan = astar.plan(
            &request,
            world.planning_map(),
            &radio,
            &nav_core::NoReservations,
        );
        assert!(plan.is_ok(), "point {k}: {plan:?}");
    }
}
