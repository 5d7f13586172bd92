#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! Generated halls (docs/model.md §2, "Generated layouts") against the
//! façade, and the gridlock of wait-and-replan coordination on them
//! (docs/model.md §5, "Gridlocks").

mod common;

use common::qosnav_on_threads;
use fleet_sim::{GridlockRule, gridlocks};
use layouts::{Kind, Layout};
use nav_core::DVec2;
use proptest::prelude::*;
use qosnav::experiment::{RunOptions, run_one};
use qosnav::shard::Shard;
use qosnav::{Coordination, Method, World};

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, ..ProptestConfig::default() })]

    #[test]
    fn the_facade_accepts_every_generated_layout(kind in 0..Kind::ALL.len(), seed in any::<u64>()) {
        let kind = Kind::ALL[kind];
        let scenario = layouts::generate(kind, seed);
        let clearance = scenario.planning.hit_distance_m + scenario.planning.safety_margin_m;
        let points = scenario.transport_points.clone();
        // Speed is measured elsewhere (docs/performance.md), never here.
        let world = World::new(scenario)
            .map_err(|e| TestCaseError::fail(format!("{kind} seed {seed}: {e}")))?;
        let map = world.planning_map();
        for t in &points {
            let p = DVec2::new(t.x_m, t.y_m) - world.origin();
            let cell = map.geometry().cell_containing(p).unwrap();
            prop_assert!(map.is_free(cell), "{kind} seed {seed}: {} not free", t.name);
            prop_assert!(map.exact_obstacle_distance(p) >= clearance);
        }
    }
}

/// Wait-and-replan coordination (docs/model.md §5, "Coordinated fleets")
/// gridlocks on single-lane meshes and in dead ends: over a fixed list of
/// generated halls with 12 AGVs for 1200 s, the detector finds AGVs that
/// hold each other in place for a minute or more.
#[test]
fn reservations_gridlock_on_single_lanes_and_dead_ends() {
    let method = Method::PROPOSED.with_coordination(Coordination::Reservations);
    let rule = GridlockRule::default();
    let halls = [
        (Kind::SingleLane, 0),
        (Kind::SingleLane, 1),
        (Kind::SingleLane, 2),
        (Kind::DeadEnds, 0),
        (Kind::DeadEnds, 1),
    ];
    let mut seen = Vec::new();
    for (kind, seed) in halls {
        let scenario = Layout::new(kind)
            .transport_points(20)
            .agvs(12)
            .generate(seed);
        let world = World::new(scenario).unwrap();
        let options = RunOptions {
            seed: 0,
            trials: 1,
            duration_s: 1200.0,
            agvs: 12,
            record_trace: true,
            shard: Shard::WHOLE,
            qos: None,
        };
        let outcome = run_one(&world, method, &options, 0).unwrap();
        let found = gridlocks(&outcome, &rule);
        for g in &found {
            assert!(
                g.duration_s() >= rule.window_s && g.agvs.len() >= 2,
                "{g:?}"
            );
        }
        seen.push((kind, seed, found.len(), outcome.tasks_abandoned()));
    }
    assert!(
        seen.iter().any(|&(_, _, gridlocks, _)| gridlocks > 0),
        "no gridlock on any hall (kind, seed, gridlocks, abandoned tasks): {seen:?}"
    );
}

/// The violations of the proposed method under `coordination` on every
/// kind of hall, two seeds each, 8 AGVs for 600 s: per hall (kind, seed,
/// (4g), (4f), (4g) and (4f) at sub-steps, the smallest AGV-AGV and
/// AGV-obstacle distances).
#[allow(clippy::type_complexity)]
fn separation_on_generated_halls(
    coordination: Coordination,
) -> Vec<(Kind, u64, u64, u64, u64, u64, f64, f64)> {
    let method = Method::PROPOSED.with_coordination(coordination);
    let mut seen = Vec::new();
    for kind in Kind::ALL {
        for seed in 0..2 {
            let scenario = Layout::new(kind)
                .transport_points(16)
                .agvs(8)
                .generate(seed);
            let world = World::new(scenario).unwrap();
            let options = RunOptions {
                seed: 0,
                trials: 1,
                duration_s: 600.0,
                agvs: 8,
                record_trace: false,
                shard: Shard::WHOLE,
                qos: None,
            };
            let o = run_one(&world, method, &options, 0).unwrap();
            let s = o.separation;
            seen.push((
                kind,
                seed,
                o.agv_violations,
                o.obstacle_violations,
                s.agv_violations_substep,
                s.obstacle_violations_substep,
                s.min_agv_distance_m,
                s.min_obstacle_distance_m,
            ));
        }
    }
    seen
}

/// Reservations with the DWA's safety filter keep every AGV at least D_hit
/// from every other AGV and every obstacle at every sub-step instant
/// (docs/model.md §4, "Safety filter"; §5, "Coordinated fleets"), on halls
/// no one drew; the paper's uncoordinated fleet, on the same halls, does
/// not (so the check can fail).
#[test]
fn reservations_keep_the_fleet_apart_on_generated_halls() {
    let apart = |r: &(Kind, u64, u64, u64, u64, u64, f64, f64)| {
        r.2 == 0 && r.3 == 0 && r.4 == 0 && r.5 == 0
    };
    for mode in [Coordination::Reservations, Coordination::Priority] {
        let coordinated = separation_on_generated_halls(mode);
        assert!(
            coordinated.iter().all(apart),
            "{mode:?}: violations (kind, seed, 4g, 4f, 4g sub-step, 4f sub-step, min AGV, min obstacle): {coordinated:?}"
        );
    }
    let paper = separation_on_generated_halls(Coordination::None);
    assert!(!paper.iter().all(apart), "{paper:?}");
}

/// A run under priority coordination is the same, to the byte, on one
/// thread and on two: the coordinator of a trial is the trial's own, and
/// its activations follow the AGVs' order (docs/model.md §5, "Priority
/// coordination").
#[test]
fn priority_runs_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Layout::new(Kind::Ring)
        .transport_points(16)
        .agvs(6)
        .generate(3);
    let file = dir.path().join("ring.json");
    std::fs::write(&file, layouts::to_json(&scenario)).unwrap();
    let run = |threads: &str| {
        let out = dir.path().join(format!("out-{threads}.json"));
        let flags = [
            "simulate",
            "--method",
            "proposed",
            "--coordination",
            "priority",
            "--trials",
            "3",
            "--duration-s",
            "300",
            "--seed",
            "11",
        ];
        let files = [("--scenario", &file), ("--out", &out)];
        let args = flags.iter().map(std::ffi::OsString::from).chain(
            files
                .iter()
                .flat_map(|(flag, path)| [flag.into(), path.as_os_str().to_owned()]),
        );
        qosnav_on_threads(args, threads);
        std::fs::read(&out).unwrap()
    };
    let (one, two) = (run("1"), run("2"));
    assert!(!one.is_empty());
    assert_eq!(one, two);
}

/// Where the guarantee's conditions hold (a connected, biconnected roadmap
/// with more vertices than AGVs, docs/model.md §5): generated halls whose
/// roadmaps pass `validate`, 8 AGVs for 1200 s with abandonment off. On
/// shelf-row halls (two-lane aisles) and single-lane meshes alike priority
/// coordination ends every task within 50·τ_t0 of its start, or has it
/// still open with less than that behind it (docs/model.md §5, "What is
/// guaranteed": an observed bound, not a theorem; the slowest task seen on
/// 16 halls of each kind and 4 seeds took 35.5·τ_t0); reservations, with
/// abandonment off too, leave tasks past that bound on the single-lane
/// meshes.
#[test]
fn priority_ends_tasks_where_the_conditions_hold() {
    const BOUND: f64 = 50.0;
    // τ_t0, or for a task that never got a plan (a reservation wait) the
    // straight distance at 1 m/s.
    let late = |world: &World, o: &fleet_sim::TrialOutcome, end_s: f64| {
        let points = world.transport_points();
        o.tasks
            .iter()
            .filter(|t| {
                let until = if t.status == fleet_sim::TaskStatus::Unfinished {
                    end_s
                } else {
                    t.end_s
                };
                let tau = t
                    .planned_travel_s
                    .max(t.start.distance(points[t.destination]));
                until - t.t0_s > BOUND * tau
            })
            .count()
    };
    // Per kind: (seed, tasks finished, late under priority, late under
    // reservations) of each hall that meets the conditions.
    let mut seen = Vec::new();
    for kind in [Kind::ShelfRows, Kind::SingleLane] {
        let mut halls = Vec::new();
        for seed in 0..4 {
            let mut scenario = Layout::new(kind)
                .transport_points(20)
                .agvs(8)
                .generate(seed);
            scenario.simulation.abandon_after_planned_times = 1e6;
            scenario.fleet.plan_wait_limit_s = 1e9;
            let world = World::new(scenario).unwrap();
            if !world.roadmap().unwrap().conditions().hold_for(8) {
                continue;
            }
            let options = RunOptions {
                seed: 0,
                trials: 1,
                duration_s: 1200.0,
                agvs: 8,
                record_trace: false,
                shard: Shard::WHOLE,
                qos: None,
            };
            let run = |coordination| {
                let method = Method::PROPOSED.with_coordination(coordination);
                run_one(&world, method, &options, 0).unwrap()
            };
            let priority = run(Coordination::Priority);
            let reservations = run(Coordination::Reservations);
            halls.push((
                seed,
                priority.tasks_finished(),
                late(&world, &priority, 1200.0),
                late(&world, &reservations, 1200.0),
            ));
        }
        seen.push((kind, halls));
    }
    let [(_, wide), (_, single)] = &seen[..] else {
        unreachable!()
    };
    assert!(wide.len() >= 2 && single.len() >= 2, "{seen:?}");
    assert!(
        wide.iter()
            .chain(single)
            .all(|&(_, finished, late, _)| finished > 0 && late == 0),
        "(kind, [(seed, finished, late, late under reservations)]): {seen:?}"
    );
    // Not a bound any coordinator meets: reservations miss it.
    let reservations_late: usize = single.iter().map(|h| h.3).sum();
    assert!(reservations_late > 0, "{seen:?}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Priority coordination on halls no one drew (docs/model.md §5,
    /// "Driving the roadmap" and "Rounded corners"): every control lies in
    /// the dynamic window of the one before (eqs. (2a)-(2d)), every AGV is
    /// on a segment of the roadmap or inside a rounded corner's triangle at
    /// every sampling time (to a micrometre), and where the roadmap is
    /// spaced no AGV comes within D_hit of another or of an obstacle at any
    /// sub-step.
    #[test]
    fn agvs_on_the_roadmap_keep_the_window_the_edges_and_the_distance(
        kind in 0..Kind::ALL.len(),
        seed in any::<u64>(),
    ) {
        let kind = Kind::ALL[kind];
        let scenario = Layout::new(kind).transport_points(16).agvs(8).generate(seed);
        let a = scenario.agvs.clone();
        let world = World::new(scenario).unwrap();
        let roadmap = world.roadmap().unwrap();
        let options = RunOptions {
            seed: 0,
            trials: 1,
            duration_s: 300.0,
            agvs: 8,
            record_trace: true,
            shard: Shard::WHOLE,
            qos: None,
        };
        let method = Method::ASTAR.with_coordination(Coordination::Priority);
        let o = run_one(&world, method, &options, 0).unwrap();
        let graph = roadmap.graph();
        let on_edge = |p: DVec2| {
            (0..graph.len() as u32).any(|u| {
                graph.neighbours(u).iter().any(|&w| {
                    let (x, y) = (roadmap.position(u), roadmap.position(w));
                    let t = ((p - x).dot(y - x) / (y - x).length_squared()).clamp(0.0, 1.0);
                    p.distance(x + (y - x) * t) < 1e-6
                })
            }) || (0..graph.len() as u32).any(|u| p.distance(roadmap.position(u)) < 1e-6)
        };
        // Inside the triangle of a corner u, w, x of length d > 0: w and
        // the points d before and after it, grown by a micrometre.
        let in_corner = |p: DVec2| {
            (0..graph.len() as u32).any(|w| {
                let pw = roadmap.position(w);
                if p.distance(pw) > 10.0 {
                    return false;
                }
                let around = graph.neighbours(w);
                around.iter().any(|&u| {
                    around.iter().any(|&x| {
                        let d = roadmap.corner_m(u, w, x);
                        if u == x || d <= 0.0 {
                            return false;
                        }
                        let a = pw + (roadmap.position(u) - pw).normalize() * d;
                        let b = pw + (roadmap.position(x) - pw).normalize() * d;
                        let side = |o: DVec2, q: DVec2| {
                            (q - o).perp_dot(p - o) / (q - o).length().max(1e-12)
                        };
                        let (s0, s1, s2) = (side(a, pw), side(pw, b), side(b, a));
                        (s0 >= -1e-6 && s1 >= -1e-6 && s2 >= -1e-6)
                            || (s0 <= 1e-6 && s1 <= 1e-6 && s2 <= 1e-6)
                    })
                })
            })
        };
        let (dv, dw) = (a.max_accel_mps2, a.max_yaw_accel_degps2.to_radians());
        let (v_max, w_max) = (a.max_speed_mps, a.max_yaw_rate_degps.to_radians());
        let mut last: Vec<Option<nav_core::Control>> = vec![None; 8];
        for row in &o.trace {
            let p = row.pose.position;
            prop_assert!(on_edge(p) || in_corner(p), "{kind} seed {seed}: AGV {} off the roadmap at {p}, t {}", row.agv, row.t_s);
            let u = row.control;
            prop_assert!(u.v.abs() <= v_max + 1e-12 && u.omega.abs() <= w_max + 1e-12);
            if let Some(before) = last[row.agv] {
                prop_assert!((u.v - before.v).abs() <= dv + 1e-9, "{kind} seed {seed}: v {} after {}", u.v, before.v);
                prop_assert!((u.omega - before.omega).abs() <= dw + 1e-9, "{kind} seed {seed}: ω {} after {}", u.omega, before.omega);
            }
            last[row.agv] = Some(u);
        }
        if roadmap.conditions().spaced() {
            let s = o.separation;
            prop_assert_eq!(
                (o.agv_violations, o.obstacle_violations, s.agv_violations_substep, s.obstacle_violations_substep),
                (0, 0, 0, 0),
                "{} seed {}", kind, seed
            );
        }
    }
}
