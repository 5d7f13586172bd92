//! The fleet under priority coordination (docs/model.md §5, "The fleet
//! under priority coordination"): its roadmap, its refusals and what a trial
//! keeps.

use astar_planner::AStar;
use dwa_planner::{Dwa, DwaConfig};
use fleet_sim::{FleetConfig, PriorityConfig, Roadmap, SimError, TrialOutcome, run_priority_trial};
use nav_core::{GlobalPlanner, PlanningMap};
use qosnav_fixtures::paper;

fn dwa() -> Dwa {
    Dwa::new(DwaConfig {
        safety_filter: true,
        ..DwaConfig::default()
    })
    .expect("a valid DWA")
}

/// Trial 0 of seed `seed` under priority coordination on the paper hall
/// (its raster, radio map and points, a roadmap of 2 m for D_hit 1 m, A*).
fn paper_trial(cfg: &FleetConfig, priority: PriorityConfig, seed: u64) -> TrialOutcome {
    let (map, radio) = (paper::raster(), paper::radio());
    let roadmap = Roadmap::build(&map, &paper::transport_points(), 2.0, 1.0)
        .expect("the paper hall's roadmap");
    let (astar, dwa) = (AStar::default(), dwa());
    run_priority_trial(cfg, &map, &radio, &astar, &dwa, &roadmap, priority, seed, 0)
        .expect("a priority trial")
}

#[test]
fn the_paper_hall_s_roadmap_keeps_its_points_and_its_spacing() {
    let map = paper::raster();
    let points = paper::transport_points();
    let roadmap = Roadmap::build(&map, &points, 2.0, 1.0).unwrap();
    let g = map.geometry();
    for (k, &p) in points.iter().enumerate() {
        assert_eq!(roadmap.position(roadmap.point_vertex(k)), p);
    }
    let n = roadmap.graph().len() as u32;
    for v in points.len() as u32..n {
        let p = roadmap.position(v);
        let cell = g.cell_containing(p).unwrap();
        assert!(map.is_free(cell), "vertex {v} at {p} is not free");
        for u in 0..n {
            if u != v {
                assert!(roadmap.position(u).distance(p) >= 2.0 * (1.0 - 1e-9));
            }
        }
    }
    let c = roadmap.conditions();
    assert!(
        c.points_connected && c.vertices == n as usize && c.edges > 0,
        "{c:?}"
    );
}

#[test]
fn bad_configurations_are_refused() {
    let map = paper::raster();
    let radio = paper::radio();
    let points = paper::transport_points();
    let roadmap = Roadmap::build(&map, &points, 2.0, 1.0).unwrap();
    let astar = AStar::default();
    let global: &dyn GlobalPlanner = &astar;
    let dwa = dwa();
    let run = |cfg: &FleetConfig, priority: PriorityConfig| {
        run_priority_trial(cfg, &map, &radio, global, &dwa, &roadmap, priority, 0, 0)
    };
    // As many AGVs as points leaves none a goal of its own.
    let full = FleetConfig {
        agv_count: points.len(),
        duration_s: 10.0,
        ..FleetConfig::paper(points.clone())
    };
    assert!(matches!(
        run(&full, PriorityConfig::default()),
        Err(SimError::NoSparePoint { agvs: 8, points: 8 })
    ));
    let cfg = FleetConfig {
        duration_s: 10.0,
        ..FleetConfig::paper(points.clone())
    };
    let limits = |limits| PriorityConfig {
        limits,
        ..Default::default()
    };
    let paper = nav_core::MotionLimits::PAPER;
    for (name, priority) in [
        (
            "sweeps",
            PriorityConfig {
                sweeps: 0,
                ..Default::default()
            },
        ),
        (
            "off_route_factor",
            PriorityConfig {
                off_route_factor: 0.5,
                ..Default::default()
            },
        ),
        (
            "against_lane_factor",
            PriorityConfig {
                against_lane_factor: 0.9,
                ..Default::default()
            },
        ),
        (
            "contraflow_factor",
            PriorityConfig {
                contraflow_factor: -1.0,
                ..Default::default()
            },
        ),
        (
            "contraflow_factor",
            PriorityConfig {
                contraflow_factor: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "lookahead_m",
            PriorityConfig {
                lookahead_m: -1.0,
                ..Default::default()
            },
        ),
        (
            "max_active",
            PriorityConfig {
                max_active: Some(0),
                ..Default::default()
            },
        ),
        (
            "stuck_share",
            PriorityConfig {
                stuck_share: 0.0,
                ..Default::default()
            },
        ),
        (
            "limits.max_speed_mps",
            limits(nav_core::MotionLimits {
                max_speed_mps: 0.0,
                ..paper
            }),
        ),
        (
            "limits.max_yaw_accel_radps2",
            limits(nav_core::MotionLimits {
                max_yaw_accel_radps2: f64::NAN,
                ..paper
            }),
        ),
    ] {
        match run(&cfg, priority) {
            Err(SimError::BadParameter { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    assert!(matches!(
        Roadmap::build(&map, &points, 0.1, 1.0),
        Err(fleet_sim::RoadmapError::BadPitch(_))
    ));
    assert!(matches!(
        Roadmap::build(&map, &points, 2.0, -1.0),
        Err(fleet_sim::RoadmapError::BadClearance(_))
    ));
}

/// Three AGVs on the paper hall for 20 minutes: tasks end, nobody comes
/// within D_hit of anybody or anything at any sub-step, and the trial is a
/// function of its seed.
#[test]
fn a_priority_trial_finishes_tasks_and_keeps_the_fleet_apart() {
    let cfg = FleetConfig {
        duration_s: 1200.0,
        ..FleetConfig::paper(paper::transport_points())
    };
    let run = || paper_trial(&cfg, PriorityConfig::default(), 3);
    let out = run();
    assert!(out.tasks_finished() >= 10, "{}", out.tasks_finished());
    assert_eq!(out.agv_violations + out.obstacle_violations, 0);
    assert_eq!(out.separation.agv_violations_substep, 0);
    assert_eq!(out.separation.obstacle_violations_substep, 0);
    assert_eq!(format!("{:?}", run()), format!("{out:?}"));
}

/// Admission's limit (docs/model.md §5, "Admission"; its gate off): five
/// AGVs of which at most two are on tasks at any instant, the others held
/// and taken first come first served, so that every AGV finishes tasks;
/// with abandonment off every task that ended arrived. A limit that does
/// not bind changes nothing, bit for bit.
#[test]
fn admission_keeps_at_most_its_limit_on_tasks_and_serves_every_agv() {
    let cfg = FleetConfig {
        agv_count: 5,
        duration_s: 1800.0,
        abandon_factor: f64::INFINITY,
        ..FleetConfig::paper(paper::transport_points())
    };
    let run = |max_active| {
        let priority = PriorityConfig {
            max_active,
            stuck_share: 1.0,
            ..PriorityConfig::default()
        };
        paper_trial(&cfg, priority, 4)
    };
    let limited = run(Some(2));
    let open_at = |t: f64| {
        (limited.tasks.iter())
            .filter(|r| r.t0_s <= t && t < r.end_s)
            .count()
    };
    for record in &limited.tasks {
        assert!(
            open_at(record.t0_s) <= 2,
            "{} open at {}",
            open_at(record.t0_s),
            record.t0_s
        );
    }
    assert_eq!(open_at(0.0), 2);
    for agv in 0..5 {
        let finished = (limited.tasks.iter())
            .filter(|r| r.agv == agv && r.status == fleet_sim::TaskStatus::Finished)
            .count();
        assert!(finished >= 2, "AGV {agv} finished {finished}");
    }
    assert_eq!(limited.tasks_abandoned(), 0);
    // Three AGVs wait at every instant: 3 x 1800 AGV-seconds, less the
    // instants at which one has just finished and the next not yet begun
    // (none: a release happens at the sampling time of the finish).
    assert!(
        (limited.held_s - 3.0 * 1800.0).abs() < 1e-6,
        "{}",
        limited.held_s
    );
    assert_eq!(limited.agv_violations + limited.obstacle_violations, 0);
    assert_eq!(limited.separation.agv_violations_substep, 0);

    let (unset, loose) = (run(None), run(Some(5)));
    assert_eq!(unset.held_s, 0.0);
    assert_eq!(format!("{unset:?}"), format!("{loose:?}"));
    assert!(unset.tasks_finished() > limited.tasks_finished());
}

/// Through speed zones a move costs its time, not its length: an edge's
/// cost is its length over the smallest factor along it, and without zones
/// it is the length, to the millimetre.
#[test]
fn guidance_weighs_moves_through_speed_zones_by_their_time() {
    let plain = paper::raster();
    let points = paper::transport_points();
    let g = *plain.geometry();
    // The left half of the hall at 50 %.
    let factors = (0..g.len())
        .map(|k| {
            if g.centre(g.cell(k)).x < 25.0 {
                0.5
            } else {
                1.0
            }
        })
        .collect();
    let zoned = plain.clone().with_speed_factors(factors);
    let (a, b) = (
        Roadmap::build(&plain, &points, 2.0, 1.0).unwrap(),
        Roadmap::build(&zoned, &points, 2.0, 1.0).unwrap(),
    );
    assert_eq!(a.graph().len(), b.graph().len());
    let (mut slow, mut fast) = (0, 0);
    for u in 0..a.graph().len() as u32 {
        for &v in a.graph().neighbours(u) {
            let length = a.cost_mm(u, v);
            let (pu, pv) = (a.position(u), a.position(v));
            assert_eq!(length, ((pu.distance(pv) * 1000.0).round() as u32).max(1));
            if pu.x < 24.0 && pv.x < 24.0 {
                assert_eq!(
                    b.cost_mm(u, v),
                    ((pu.distance(pv) * 2000.0).round() as u32).max(1)
                );
                slow += 1;
            } else if pu.x > 26.0 && pv.x > 26.0 {
                assert_eq!(b.cost_mm(u, v), length);
                fast += 1;
            }
        }
    }
    assert!(slow > 50 && fast > 50, "{slow} {fast}");
}

/// The release distance of docs/model.md §5, "Driving the roadmap": from it
/// on, the ray along an edge keeps the clearance from every other edge at
/// its tail, and a little before it does not.
#[test]
fn release_distances_clear_the_tail_s_other_edges() {
    let map = paper::raster();
    let points = paper::transport_points();
    let roadmap = Roadmap::build(&map, &points, 2.0, 1.0).unwrap();
    let graph = roadmap.graph();
    let distance_to_segment = |p: nav_core::DVec2, a: nav_core::DVec2, b: nav_core::DVec2| {
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        p.distance(a + (b - a) * t)
    };
    let mut tight = 0;
    for u in 0..graph.len() as u32 {
        let pu = roadmap.position(u);
        for &w in graph.neighbours(u) {
            let r = roadmap.release_m(u, w, 1.0);
            let dir = (roadmap.position(w) - pu).normalize();
            let nearest = |s: f64| {
                let p = pu + dir * s;
                (graph.neighbours(u).iter())
                    .filter(|&&z| z != w)
                    .map(|&z| distance_to_segment(p, pu, roadmap.position(z)))
                    .fold(p.distance(pu), f64::min)
            };
            for k in 0..=40 {
                let s = r + k as f64 * 0.1;
                assert!(nearest(s) >= 1.0 - 1e-9, "{u}->{w} at {s}: {}", nearest(s));
            }
            // Just short of it some edge (or the tail) is nearer than 1 m.
            if nearest(r - 1e-6) < 1.0 {
                tight += 1;
            }
        }
    }
    let directed: usize = (0..graph.len() as u32)
        .map(|u| graph.neighbours(u).len())
        .sum();
    assert_eq!(tight, directed, "every release is the least one");
    let c = roadmap.conditions();
    assert!(c.spaced(), "{c:?}");
}

/// The spacing the conditions report is the brute-force one over every
/// pair where that is under D_hit, and at least D_hit where it is not: on
/// the paper hall at the default pitch (spaced) and at a 1 m pitch (its
/// lattice edges √3/2 m apart: not).
#[test]
fn the_reported_spacing_is_that_of_every_pair() {
    let map = paper::raster();
    let points = paper::transport_points();
    let distance_to_segment = |p: nav_core::DVec2, a: nav_core::DVec2, b: nav_core::DVec2| {
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        p.distance(a + (b - a) * t)
    };
    for (pitch, spaced) in [(2.0, true), (1.0, false)] {
        let roadmap = Roadmap::build(&map, &points, pitch, 1.0).unwrap();
        let g = roadmap.graph();
        let n = g.len() as u32;
        let edges: Vec<(u32, u32)> = (0..n)
            .flat_map(|u| g.neighbours(u).iter().map(move |&w| (u, w)))
            .filter(|&(u, w)| u < w)
            .collect();
        let at = |v: u32| roadmap.position(v);
        let mut brute = f64::INFINITY;
        for &(a, b) in &edges {
            for v in (0..n).filter(|&v| v != a && v != b) {
                brute = brute.min(distance_to_segment(at(v), at(a), at(b)));
            }
            for &(c, d) in &edges {
                if [c, d].iter().any(|x| *x == a || *x == b) {
                    continue;
                }
                // Segments that do not cross: the nearest pair has an end.
                let ends = distance_to_segment(at(a), at(c), at(d))
                    .min(distance_to_segment(at(b), at(c), at(d)))
                    .min(distance_to_segment(at(c), at(a), at(b)))
                    .min(distance_to_segment(at(d), at(a), at(b)));
                brute = brute.min(ends);
            }
        }
        let c = roadmap.conditions();
        if brute < 1.0 {
            assert!(
                (c.closest_m - brute).abs() < 1e-12,
                "pitch {pitch}: {} against {brute}",
                c.closest_m
            );
        } else {
            assert!(
                c.closest_m >= 1.0,
                "pitch {pitch}: {} against {brute}",
                c.closest_m
            );
        }
        assert_eq!(
            c.spaced(),
            spaced,
            "pitch {pitch}: {c:?}, brute force {brute}"
        );
    }
}

/// A* whose every plan stays `stay` extra slots on the middle cell of its
/// path: a plan with a dwell (its objective is left as A*'s).
struct Lingering {
    stay: usize,
}

impl GlobalPlanner for Lingering {
    fn name(&self) -> &str {
        "lingering"
    }

    fn plan(
        &self,
        request: &nav_core::PlanRequest,
        map: &dyn PlanningMap,
        radio: &dyn nav_core::RadioMap,
        reservations: &dyn nav_core::Reservations,
    ) -> Result<nav_core::Trajectory, nav_core::PlanError> {
        let mut plan = AStar::default().plan(request, map, radio, reservations)?;
        let middle = plan.cells.len() / 2;
        let cell = plan.cells[middle];
        plan.cells
            .splice(middle..middle, std::iter::repeat_n(cell, self.stay));
        Ok(plan)
    }
}

/// Dwells (docs/model.md §5, "Dwells"): one AGV whose plans stay 40 slots
/// (28.3 s) mid-way stands at the vertex nearest that cell for at least
/// that long in every finished task, unless the vertex is its goal's; with
/// the same paths and no stays it never stands that long.
#[test]
fn an_agv_dwells_where_its_plan_stays() {
    let (map, radio) = (paper::raster(), paper::radio());
    let points = paper::transport_points();
    let roadmap = Roadmap::build(&map, &points, 2.0, 1.0).expect("the paper hall's roadmap");
    let cfg = FleetConfig {
        agv_count: 1,
        duration_s: 1800.0,
        record_trace: true,
        ..FleetConfig::paper(points.clone())
    };
    let dwa = dwa();
    let run = |planner: &dyn GlobalPlanner| {
        run_priority_trial(
            &cfg,
            &map,
            &radio,
            planner,
            &dwa,
            &roadmap,
            PriorityConfig::default(),
            2,
            0,
        )
        .expect("a priority trial")
    };
    // The longest run of sampling times in [t0, end) at which the AGV
    // stood still.
    let longest_stand = |out: &TrialOutcome, t0: f64, end: f64| {
        let (mut run, mut longest) = (0, 0);
        for row in out.trace.iter().filter(|r| t0 <= r.t_s && r.t_s < end) {
            let still = row.control.v == 0.0 && row.control.omega == 0.0;
            run = if still { run + 1 } else { 0 };
            longest = longest.max(run);
        }
        longest
    };
    let stay = 40;
    let lingering = run(&Lingering { stay });
    // A*'s slot, 1/√2 s, and the DWA's Δt of 1 s: one trace row a second.
    let stay_s = stay as f64 * std::f64::consts::FRAC_1_SQRT_2;
    let (mut dwelt, mut at_goal) = (0, 0);
    for task in lingering
        .tasks
        .iter()
        .filter(|t| t.status == fleet_sim::TaskStatus::Finished)
    {
        let plan = (lingering.plans.iter())
            .find(|p| p.task == task.index)
            .expect("the task's plan");
        let cells = &plan.cells;
        let middle = (cells.len() - stay) / 2;
        let vertex = roadmap.nearest(cells[middle]);
        if vertex == Some(roadmap.point_vertex(task.destination)) {
            at_goal += 1;
            continue;
        }
        let stood = longest_stand(&lingering, task.t0_s, task.end_s);
        // The robot lands at the vertex at a step boundary and stands from
        // there until the dwell ends, stay_s or more later.
        assert!(
            stood as f64 >= stay_s.floor() - 1.0,
            "task {} stood {stood} s at most",
            task.index
        );
        dwelt += 1;
    }
    assert!(
        dwelt >= 10 && at_goal <= 2,
        "{dwelt} dwelt, {at_goal} at the goal"
    );

    let plain = run(&AStar::default());
    for task in &plain.tasks {
        let stood = longest_stand(&plain, task.t0_s, task.end_s);
        assert!(
            stood < 20,
            "task {} stood {stood} s without a dwell",
            task.index
        );
    }
}
