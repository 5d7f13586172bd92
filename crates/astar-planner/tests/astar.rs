use astar_planner::{
    AStar, AStarConfig, ConfigError, PathLength, memoised_shortest_path, path_objective,
    radio_objective, shortest_path,
};
use nav_core::raster::{RasterPlanningMap, RasterRadioMap};
use nav_core::{
    AgentId, Cell, DVec2, GlobalPlanner, GridGeometry, NoReservations, PlanError, PlanRequest,
};
use proptest::prelude::*;
use qosnav_fixtures::cases::{cases, check_feasible, dijkstra_length};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// A*'s length equals Dijkstra's, its path is feasible, has no stays, and
    /// its exact length is that of the moves it makes.
    #[test]
    fn astar_is_a_feasible_shortest_path(case in cases(9)) {
        let reference = dijkstra_length(&case.map, case.start, case.goal);
        match shortest_path(&case.map, case.start, case.goal) {
            Ok(path) => {
                let dijkstra = reference.expect("A* found a path Dijkstra did not");
                prop_assert!((path.length.cells_f64() - dijkstra).abs() < 1e-9,
                    "A* {} vs Dijkstra {}", path.length.cells_f64(), dijkstra);
                check_feasible(&case.map, &path.cells, case.start, case.goal)
                    .map_err(TestCaseError::fail)?;
                let mut walked = PathLength::ZERO;
                for w in path.cells.windows(2) {
                    prop_assert_eq!(w[0].chebyshev(w[1]), 1, "A* never stays");
                    let diagonal = w[0].i != w[1].i && w[0].j != w[1].j;
                    walked = walked + if diagonal { PathLength::DIAGONAL } else { PathLength::STRAIGHT };
                }
                prop_assert_eq!(walked, path.length);
                prop_assert_eq!(path.cells.len(), path.length.moves() as usize + 1);
            }
            Err(e) => {
                prop_assert_eq!(reference, None);
                prop_assert_eq!(e, PlanError::Unreachable { from: case.start, to: case.goal });
            }
        }
    }

    /// Plans are reproducible: the per-thread buffers carry nothing from one
    /// search to the next, whatever was searched in between.
    #[test]
    fn astar_is_deterministic(a in cases(8), b in cases(8)) {
        let first = shortest_path(&a.map, a.start, a.goal);
        let _ = shortest_path(&b.map, b.start, b.goal);
        let from_other_thread = {
            let a = a.clone();
            std::thread::spawn(move || shortest_path(&a.map, a.start, a.goal)).join().unwrap()
        };
        prop_assert_eq!(&first, &shortest_path(&a.map, a.start, a.goal));
        prop_assert_eq!(first, from_other_thread);
    }
}

fn open_map(nx: u32, ny: u32) -> RasterPlanningMap {
    let g =
        GridGeometry::new(f64::from(nx) * 0.5, f64::from(ny) * 0.5, 0.5).expect("a valid lattice");
    RasterPlanningMap::new(g, vec![false; g.len()], 0.0)
}

#[test]
fn a_wall_forces_a_detour_through_its_gap() {
    // A wall along i = 3 with a gap at j = 5 on a 7 x 7 lattice.
    let g = GridGeometry::new(7.0, 7.0, 1.0).unwrap();
    let blocked: Vec<bool> = (0..g.len())
        .map(|k| {
            let c = g.cell(k);
            c.i == 3 && c.j != 5
        })
        .collect();
    let map = RasterPlanningMap::new(g, blocked, 0.0);
    let path = shortest_path(&map, Cell::new(0, 0), Cell::new(6, 0)).unwrap();
    assert!(path.cells.contains(&Cell::new(3, 5)));
    // Through the gap: the octile lengths of (0,0)->(3,5) and (3,5)->(6,0), 2 + 3·√2 each.
    assert_eq!(
        path.length,
        PathLength {
            straight: 4,
            diagonal: 6
        }
    );
}

#[test]
fn errors_instead_of_panics() {
    let g = GridGeometry::new(4.0, 4.0, 1.0).unwrap();
    let mut blocked = vec![false; g.len()];
    // Wall the corner cell (3, 3) off: (2, 3), (2, 2), (3, 2) blocked.
    for c in [Cell::new(2, 3), Cell::new(2, 2), Cell::new(3, 2)] {
        blocked[g.index(c)] = true;
    }
    let map = RasterPlanningMap::new(g, blocked, 0.0);
    let (s, t) = (Cell::new(0, 0), Cell::new(3, 3));
    assert_eq!(
        shortest_path(&map, s, t),
        Err(PlanError::Unreachable { from: s, to: t })
    );
    // A blocked start or goal cannot be left or entered.
    assert_eq!(
        shortest_path(&map, Cell::new(2, 2), s),
        Err(PlanError::Unreachable {
            from: Cell::new(2, 2),
            to: s
        })
    );
    assert_eq!(
        shortest_path(&map, Cell::new(4, 0), s),
        Err(PlanError::StartOutside(DVec2::new(4.5, 0.5)))
    );
    assert_eq!(
        shortest_path(&map, s, Cell::new(0, 9)),
        Err(PlanError::GoalOutside(DVec2::new(0.5, 9.5)))
    );

    let radio = RasterRadioMap::new(g, vec![1.0; g.len()]);
    let request = |start: DVec2, goal: DVec2| PlanRequest {
        start,
        goal,
        t0_s: 0.0,
        agent: AgentId(0),
    };
    let planner = AStar::default();
    type Case = (DVec2, DVec2, fn(&PlanError) -> bool);
    let cases: [Case; 3] = [
        (DVec2::new(-0.1, 1.0), DVec2::new(1.0, 1.0), |e| {
            matches!(e, PlanError::StartOutside(_))
        }),
        (DVec2::new(1.0, 1.0), DVec2::new(1.0, 4.5), |e| {
            matches!(e, PlanError::GoalOutside(_))
        }),
        (DVec2::new(0.5, 0.5), DVec2::new(3.5, 3.5), |e| {
            matches!(e, PlanError::Unreachable { .. })
        }),
    ];
    for (start, goal, expected) in cases {
        let err = planner
            .plan(&request(start, goal), &map, &radio, &NoReservations)
            .unwrap_err();
        assert!(expected(&err), "{start} -> {goal}: {err}");
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            AStarConfig::new(bad),
            Err(ConfigError::InvalidSlotDuration(_))
        ));
    }
}

#[test]
fn trajectory_carries_slots_time_and_objective() {
    let map = open_map(10, 10);
    let g = *nav_core::PlanningMap::geometry(&map);
    let se: Vec<f64> = (0..g.len()).map(|k| 5.0 + (k % 7) as f64 * 0.3).collect();
    let radio = RasterRadioMap::new(g, se.clone());
    let planner = AStar::new(AStarConfig::new(0.5).unwrap());
    assert_eq!(planner.name(), "astar");
    let request = PlanRequest {
        start: DVec2::new(0.3, 0.3),
        goal: DVec2::new(4.6, 2.2),
        t0_s: 12.0,
        agent: AgentId(0),
    };
    let t = planner
        .plan(&request, &map, &radio, &NoReservations)
        .unwrap();
    // (0,0) -> (9,4): 5 straight + 4 diagonal moves, 10 cells.
    assert_eq!(t.slots(), 10);
    assert_eq!((t.t0_s, t.slot_s), (12.0, 0.5));
    assert_eq!(t.cells[0], Cell::new(0, 0));
    assert_eq!(*t.cells.last().unwrap(), Cell::new(9, 4));
    assert_eq!(t.objective, radio_objective(&radio, &t.cells));
    let forward: f64 = t.cells.iter().map(|&c| se[g.index(c)]).sum();
    assert!((t.objective - forward).abs() < 1e-12);
    // Start and goal in one cell: a single slot.
    let same = PlanRequest {
        start: DVec2::new(1.1, 1.1),
        goal: DVec2::new(1.4, 1.2),
        t0_s: 0.0,
        agent: AgentId(0),
    };
    let t = planner.plan(&same, &map, &radio, &NoReservations).unwrap();
    assert_eq!(t.cells, vec![Cell::new(2, 2)]);
    assert_eq!(t.objective, se[g.index(Cell::new(2, 2))]);
}

#[test]
fn objective_is_summed_from_the_last_slot() {
    // 1e16 + 1 + 1: the forward sum loses both ones, the backward sum keeps them.
    let values = [1e16, 1.0, 1.0];
    assert_eq!(path_objective(values.iter().copied()), 1e16 + 2.0);
    assert_eq!(path_objective(std::iter::empty()), 0.0);
}

proptest! {
    /// The memo answers what the search answers: over a random sequence of
    /// maps (several sizes, so that lattices of one length but other shapes
    /// meet) and pairs, paths and errors alike, on a thread that planned
    /// them all before.
    #[test]
    fn the_path_memo_answers_as_the_search(
        cases in prop::collection::vec(cases(6), 1..6),
        rounds in 1usize..3,
    ) {
        for _ in 0..rounds {
            for case in &cases {
                let searched = shortest_path(&case.map, case.start, case.goal);
                let memoised = memoised_shortest_path(&case.map, case.start, case.goal);
                prop_assert_eq!(memoised, searched);
            }
        }
    }
}

/// Lattices of 3 x 2 and 2 x 3 free cells share one mask, and cell (2, 0)
/// of the first has the flat index of (0, 1) of the second: the memo keys
/// the lattice too, else the second would get the first one's path, which
/// is not even on its lattice.
#[test]
fn the_path_memo_keys_the_lattice_shape() {
    let map = |nx: u32, ny: u32| {
        let g = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).expect("a lattice");
        RasterPlanningMap::new(g, vec![false; g.len()], 0.0)
    };
    let (wide, tall) = (map(3, 2), map(2, 3));
    let s = Cell::new(0, 0);
    let on_wide = memoised_shortest_path(&wide, s, Cell::new(2, 0)).expect("a path");
    assert_eq!(on_wide.cells.len(), 3);
    let on_tall = memoised_shortest_path(&tall, s, Cell::new(0, 1)).expect("a path");
    assert_eq!(
        on_tall,
        shortest_path(&tall, s, Cell::new(0, 1)).expect("a path")
    );
    assert_eq!(on_tall.cells, [s, Cell::new(0, 1)]);
}
