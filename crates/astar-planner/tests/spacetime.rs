//! The space-time A* against the definition (docs/model.md §3, "In
//! space-time"): earliest conflict-free arrival, then the shortest length,
//! checked by a layered search over every (cell, slot) state.

use astar_planner::{AStar, Horizon, PathLength, shortest_path, space_time_path};
use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{
    AgentId, Cell, Conflicts, GlobalPlanner, GridGeometry, HoldRule, NoReservations, PlanError,
    PlanRequest, Reservations, Trajectory,
};
use proptest::prelude::*;
use qosnav_fixtures::scene::{ME, Scene, crossing, earliest_arrival, length_of, scenes};
use reservations::ReservationTable;

/// A short horizon, so that plans that must wait past it are common.
fn horizon() -> Horizon {
    Horizon::new(2, 12).expect("a valid horizon")
}

fn plan(scene: &Scene) -> Result<astar_planner::SpaceTimePath, PlanError> {
    space_time_path(
        &scene.map,
        scene.start,
        scene.goal,
        &scene.conflicts(),
        horizon(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(768))]

    /// The arrival is the earliest of any conflict-free plan within the
    /// horizon, the length the shortest of those, the plan itself feasible,
    /// conflict-free, of that arrival and length; and when there is none, the
    /// error says why.
    #[test]
    fn arrival_is_minimal_then_length(scene in scenes(6)) {
        let fewest = shortest_path(&scene.map, scene.start, scene.goal)
            .ok()
            .map(|p| p.cells.len());
        let result = plan(&scene);
        let Some(p0) = fewest.map(|_| {
            // P0 from the definition: the earliest arrival with nobody about.
            let alone = Scene { table: ReservationTable::new(scene.geometry(), HoldRule::NONE), ..scene.clone() };
            earliest_arrival(&alone, usize::MAX / 2).expect("a path").0
        }) else {
            prop_assert_eq!(result, Err(PlanError::Unreachable { from: scene.start, to: scene.goal }));
            return Ok(());
        };
        let h = horizon().slots(p0);
        match (result, earliest_arrival(&scene, h)) {
            (Ok(path), Some((arrival, length))) => {
                prop_assert_eq!(path.cells.len(), arrival);
                prop_assert_eq!(path.length, length);
                prop_assert_eq!(length_of(&path.cells), path.length);
                scene.check_plan(&path.cells).map_err(TestCaseError::fail)?;
            }
            (Err(e), None) => prop_assert_eq!(
                e,
                PlanError::NoConflictFreePlan { from: scene.start, to: scene.goal, slots: h }
            ),
            (result, expected) => prop_assert!(false, "{:?} where the definition gives {:?}", result, expected),
        }
    }

    /// Reserved, the plan keeps the footprint separation from every other
    /// agent's plan whenever both are held.
    #[test]
    fn plans_keep_clear_of_the_others(scene in scenes(6)) {
        if let Ok(path) = plan(&scene) {
            scene.check_separation(&scene.trajectory(path.cells)).map_err(TestCaseError::fail)?;
        }
    }

    /// The same plan on any thread, whatever the thread planned before.
    #[test]
    fn plans_do_not_depend_on_the_thread(a in scenes(6), b in scenes(6)) {
        let first = plan(&a);
        let _ = plan(&b);
        let a2 = a.clone();
        let elsewhere = std::thread::spawn(move || plan(&a2)).join().expect("the planning thread");
        prop_assert_eq!(&first, &plan(&a));
        prop_assert_eq!(first, elsewhere);
    }

    /// With no reservations the planner is today's A*, path for path; with a
    /// table that holds nothing the space-time search arrives at P0 =
    /// fewest moves + 1 with the shortest length of such plans, which is A*'s
    /// wherever a shortest path makes the fewest moves.
    #[test]
    fn alone_it_is_shortest_path_astar(scene in scenes(8)) {
        let g = scene.geometry();
        let radio = RasterRadioMap::new(g, scene.se.clone());
        let request = PlanRequest {
            start: g.centre(scene.start),
            goal: g.centre(scene.goal),
            t0_s: scene.t0_s,
            agent: ME,
        };
        let planned = AStar::default().plan(&request, &scene.map, &radio, &NoReservations);
        let shortest = shortest_path(&scene.map, scene.start, scene.goal);
        prop_assert_eq!(planned.map(|t| t.cells), shortest.clone().map(|p| p.cells));
        let empty = ReservationTable::new(g, scene.rule());
        let conflicts = Conflicts::new(&empty, ME, scene.t0_s, scene.slot_s).expect("a usable time");
        let spacetime = space_time_path(&scene.map, scene.start, scene.goal, &conflicts, horizon());
        if let (Ok(st), Ok(sp)) = (spacetime, shortest) {
            prop_assert!(st.cells.len() <= sp.cells.len());
            if st.cells.len() == sp.cells.len() {
                prop_assert_eq!(st.length, sp.length);
            }
            prop_assert!(st.cells.windows(2).all(|w| w[0] != w[1]), "no waits alone");
        }
    }
}

#[test]
fn a_late_margin_is_a_conflict() {
    // Straight along row 1 from t0 = 0, slot 3 is due at (2, 1) over [2, 3)
    // and held with the 0.5 s margin until 3.5; agent 0 holds (2, 1) from
    // 3.25 s on. Only the margin meets it: a planner that looked at due
    // times alone would drive straight through.
    let (map, _, table) = crossing(0.5);
    let (start, goal) = (Cell::new(0, 1), Cell::new(4, 1));
    let straight: Vec<Cell> = (0..5).map(|i| Cell::new(i, 1)).collect();
    let nominal = HoldRule::NONE;
    for (n, &c) in (1..).zip(&straight) {
        let (a, b) = nominal.slot_window(0.0, 1.0, n, 5);
        assert!(
            !table.is_blocked(ME, c, a, b),
            "slot {n} is free at its due times"
        );
    }
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    assert!(!conflicts.is_free(Cell::new(2, 1), 3, 5));
    let path = space_time_path(&map, start, goal, &conflicts, Horizon::DEFAULT).expect("a plan");
    // Still five slots: round (2, 1) by (2, 0), which agent 0 reaches at 4.25 s.
    assert_eq!(path.cells.len(), 5);
    assert_eq!(
        path.length,
        PathLength {
            straight: 2,
            diagonal: 2
        }
    );
    assert_eq!(path.cells[2], Cell::new(2, 0));
    // Without the margin the straight row is the plan.
    let (map, _, table) = crossing(0.0);
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    let path = space_time_path(&map, start, goal, &conflicts, Horizon::DEFAULT).expect("a plan");
    assert_eq!(path.cells, straight);
}

#[test]
fn waits_for_the_goal_and_slips_past_at_the_last_moment() {
    // A 4 x 1 corridor. Agent 1 stands on the goal (3, 0) for ever: no plan.
    let g = GridGeometry::new(4.0, 1.0, 1.0).expect("a valid lattice");
    let map = RasterPlanningMap::new(g, vec![false; g.len()], 0.0);
    let mut table = ReservationTable::new(g, HoldRule::NONE);
    table
        .reserve_stay(AgentId(1), Cell::new(3, 0), 0.0)
        .expect("a stay");
    let (start, goal) = (Cell::new(0, 0), Cell::new(3, 0));
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    assert_eq!(
        space_time_path(&map, start, goal, &conflicts, Horizon::DEFAULT),
        Err(PlanError::NoConflictFreePlan {
            from: start,
            to: goal,
            slots: 2 * 4 + 64
        })
    );
    // At 5 s it plans to step back to (2, 0): it holds the goal over [0, 6)
    // and (2, 0) from 6 s on, for ever. The only way through is (2, 0) in
    // slot 6, [5, 6), and the goal from slot 7 on, [6, ∞).
    let back = Trajectory {
        cells: vec![Cell::new(3, 0), Cell::new(2, 0)],
        t0_s: 5.0,
        slot_s: 1.0,
        objective: 0.0,
    };
    table.reserve_plan(AgentId(1), &back).expect("a plan");
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    let path = space_time_path(&map, start, goal, &conflicts, Horizon::DEFAULT).expect("a plan");
    assert_eq!(path.cells.len(), 7);
    assert_eq!(&path.cells[5..], [Cell::new(2, 0), goal]);
    assert_eq!(
        path.length,
        PathLength {
            straight: 3,
            diagonal: 0
        }
    );
}

/// A plan of `cells` from t0 = 0 with 1 s slots, each (cell, slots) held
/// that many slots in turn.
fn held(runs: &[((u32, u32), usize)], t0_s: f64) -> Trajectory {
    Trajectory {
        cells: runs
            .iter()
            .flat_map(|&((i, j), n)| std::iter::repeat_n(Cell::new(i, j), n))
            .collect(),
        t0_s,
        slot_s: 1.0,
        objective: 0.0,
    }
}

#[test]
fn an_earlier_but_longer_arrival_is_kept() {
    // Columns 0 to 2 are open, then a corridor along row 1 to the goal (6, 1).
    // Agent 3 holds (1, 1) until 10 s, agent 2 the corridor's mouth (3, 1)
    // over [6, 40), agent 1 the goal until 30 s. Straight along row 1 is
    // shortest to (2, 1) but waits for (1, 1) and reaches (2, 1) in slot 12,
    // too late for the mouth; round (1, 0) or (1, 2) it is there in slot 3,
    // through the mouth in time, and waits in the corridor for the goal,
    // free from slot 31. The later, shorter label at (2, 1) is made first
    // (its bound is shorter), and must not keep the earlier one out.
    let g = GridGeometry::new(7.0, 3.0, 1.0).expect("a valid lattice");
    let blocked: Vec<bool> = (0..g.len())
        .map(|k| {
            let c = g.cell(k);
            c.i >= 3 && c.j != 1
        })
        .collect();
    let map = RasterPlanningMap::new(g, blocked, 0.0);
    let mut table = ReservationTable::new(g, HoldRule::NONE);
    let plans = [
        (1, held(&[((6, 1), 30), ((6, 0), 1)], 0.0)),
        (2, held(&[((3, 1), 34), ((3, 0), 1)], 6.0)),
        (3, held(&[((1, 1), 10), ((0, 0), 1)], 0.0)),
    ];
    for (agent, plan) in &plans {
        table
            .reserve_plan(AgentId(*agent), plan)
            .expect("a plan on the lattice");
    }
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    let (start, goal) = (Cell::new(0, 1), Cell::new(6, 1));
    let path = space_time_path(&map, start, goal, &conflicts, Horizon::DEFAULT).expect("a plan");
    assert_eq!(path.cells.len(), 31);
    assert_eq!(
        path.length,
        PathLength {
            straight: 4,
            diagonal: 2
        }
    );
    let mouth = path.cells.iter().position(|&c| c == Cell::new(3, 1));
    assert!(
        mouth.is_some_and(|k| k < 6),
        "through (3, 1) before 6 s: {:?}",
        path.cells
    );
}

#[test]
fn the_planner_refuses_what_it_cannot_plan_against() {
    let g = GridGeometry::new(3.0, 1.0, 1.0).expect("a valid lattice");
    let map = RasterPlanningMap::new(g, vec![false; g.len()], 0.0);
    let radio = RasterRadioMap::new(g, vec![1.0; g.len()]);
    let table = ReservationTable::new(g, HoldRule::NONE);
    let request = PlanRequest {
        start: g.centre(Cell::new(0, 0)),
        goal: g.centre(Cell::new(2, 0)),
        t0_s: f64::NAN,
        agent: ME,
    };
    let planner = AStar::default();
    assert!(matches!(
        planner.plan(&request, &map, &radio, &table),
        Err(PlanError::UnusableTime { .. })
    ));
    // Alone, t0 is only copied, as before.
    assert!(
        planner
            .plan(&request, &map, &radio, &NoReservations)
            .is_ok()
    );
    assert!(table.is_empty() && !table.is_clear_for(ME));
    let request = PlanRequest {
        t0_s: 1.0,
        ..request
    };
    let t = planner
        .plan(&request, &map, &radio, &table)
        .expect("a plan");
    assert_eq!(t.cells, [0, 1, 2].map(|i| Cell::new(i, 0)));
}

#[test]
fn horizons_must_cover_the_trip() {
    assert!(Horizon::new(0, 100).is_err());
    let h = Horizon::new(3, 10).expect("a valid horizon");
    assert_eq!(h.slots(20), 70);
    assert_eq!(Horizon::DEFAULT.slots(127), 318);
}

/// The goal distances a thread keeps between searches belong to one free
/// mask: a second map on the same lattice with a wall across the way gets
/// its own (the detour a fresh thread finds), and the first map its own
/// again afterwards.
#[test]
fn kept_goal_distances_never_leak_between_maps() {
    // The walled map's way round is by row 9.
    let (open, walled) = qosnav_fixtures::cases::open_and_walled();
    let g = *nav_core::PlanningMap::geometry(&open);
    let (start, goal) = (Cell::new(0, 0), Cell::new(9, 0));
    let table = ReservationTable::new(g, HoldRule::NONE);
    let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
    let plan = |map: &RasterPlanningMap| {
        space_time_path(map, start, goal, &conflicts, Horizon::DEFAULT).expect("a plan")
    };
    let first = plan(&open);
    let detour = plan(&walled);
    let fresh = std::thread::scope(|s| s.spawn(|| plan(&walled)).join().expect("no panic"));
    assert_eq!(detour, fresh);
    assert!(detour.cells.len() > first.cells.len() + 5, "{detour:?}");
    assert_eq!(plan(&open), first);
}

/// Lattices of 3 x 2 and 2 x 3 free cells share one mask, and the goal
/// (2, 0) of the first has the flat index of (0, 1) of the
/// second: the kept distances are keyed by the lattice's shape too.
#[test]
fn kept_goal_distances_belong_to_one_lattice_shape() {
    let map = |nx: u32, ny: u32| {
        let g = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).expect("a lattice");
        RasterPlanningMap::new(g, vec![false; g.len()], 0.0)
    };
    let plan = |map: &RasterPlanningMap, goal: Cell| {
        let table = ReservationTable::new(*nav_core::PlanningMap::geometry(map), HoldRule::NONE);
        let conflicts = Conflicts::new(&table, ME, 0.0, 1.0).expect("a usable time");
        space_time_path(map, Cell::new(0, 0), goal, &conflicts, Horizon::DEFAULT)
    };
    let (wide, tall) = (map(3, 2), map(2, 3));
    let _ = plan(&wide, Cell::new(2, 0)).expect("a plan");
    let on_tall = plan(&tall, Cell::new(0, 1));
    let fresh = std::thread::scope(|s| {
        s.spawn(|| plan(&tall, Cell::new(0, 1)))
            .join()
            .expect("no panic")
    });
    assert_eq!(on_tall, fresh);
}
