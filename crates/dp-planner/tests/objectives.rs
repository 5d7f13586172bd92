//! The DP over a reward per slot and cell (`max_reward_cells`, `dp-load`'s
//! core) and over the pair (fewest short slots, largest Σ SE)
//! (`fewest_short_cells`, `dp-outage`'s core), against brute force
//! (docs/model.md §3, "Objectives for QoS").

use dp_planner::{
    DpError, DpPlanner, MAX_SLOT_CELLS, Shortfall, best_cells_by, fewest_short_cells,
    max_reward_cells, optimal_cells,
};
use nav_core::raster::RasterPlanningMap;
use nav_core::{
    Cell, GlobalPlanner, GridGeometry, NoReservations, PlanError, PlanningMap, RadioMap,
};
use proptest::prelude::*;
use qosnav_fixtures::cases::{Case, cases, check_feasible};
use qosnav_fixtures::paper;
use std::collections::BTreeSet;

/// The moves in the tie order, from its statement in docs/model.md §3
/// ("Ties"): stay, then lexicographic in (dj, di) with 0 before −1 before +1.
fn tie_order() -> Vec<(i32, i32)> {
    let rank = |d: i32| [0, -1, 1].iter().position(|&x| x == d);
    let mut moves: Vec<(i32, i32)> = (-1..=1)
        .flat_map(|dj| (-1..=1).map(move |di| (di, dj)))
        .collect();
    moves.sort_by_key(|&(di, dj)| (rank(dj), rank(di)));
    moves
}

/// Calls `visit` with every feasible N-slot trajectory of `map` from `start`
/// to `goal`, in the lexicographic order of their moves in the tie order.
/// Branches that cannot reach the goal in the slots left (Chebyshev
/// distance) hold no trajectory and are cut.
fn each_trajectory(
    map: &dyn PlanningMap,
    (start, goal): (Cell, Cell),
    slots: usize,
    visit: &mut dyn FnMut(&[Cell]),
) {
    fn walk(
        map: &dyn PlanningMap,
        goal: Cell,
        path: &mut Vec<Cell>,
        slots: usize,
        visit: &mut dyn FnMut(&[Cell]),
    ) {
        let here = *path.last().expect("the path holds the start");
        let left = slots - path.len();
        if here.chebyshev(goal) as usize > left {
            return;
        }
        if left == 0 {
            visit(path);
            return;
        }
        let g = *map.geometry();
        for (di, dj) in tie_order() {
            let (Some(i), Some(j)) = (here.i.checked_add_signed(di), here.j.checked_add_signed(dj))
            else {
                continue;
            };
            let next = Cell::new(i, j);
            if i < g.nx() && j < g.ny() && map.is_free(next) {
                path.push(next);
                walk(map, goal, path, slots, visit);
                path.pop();
            }
        }
    }
    if slots >= 1 && map.is_free(start) {
        walk(map, goal, &mut vec![start], slots, visit);
    }
}

/// Per-slot, per-cell values: multiples of 1/2 (sums exact, ties frequent)
/// or arbitrary floats (sums round), negative ones included (a log rate).
fn rewards(len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        prop::collection::vec((-4i32..4).prop_map(|k| 0.5 * f64::from(k)), len),
        prop::collection::vec(-3.0..3.0f64, len),
    ]
}

/// Whether every value is a multiple of 1/2: then no sum rounds.
fn exact(values: &[f64]) -> bool {
    values.iter().all(|v| (2.0 * v).fract() == 0.0)
}

/// A case, a slot count from one too few to five spare (at most 7), and a
/// table of `7 x cells` values for the slots.
fn tasks() -> impl Strategy<Value = (Case, usize, Vec<f64>)> {
    (cases(4), 0usize..=5).prop_flat_map(|(case, extra)| {
        let slots = (case.start.chebyshev(case.goal) as usize + extra).min(7);
        let len = 7 * case.geometry().len();
        (Just(case), Just(slots), rewards(len))
    })
}

/// Slot n's value at cell c in a table laid out slot after slot.
fn at(case: &Case, table: &[f64], n: usize, c: Cell) -> f64 {
    table[n * case.geometry().len() + case.geometry().index(c)]
}

/// Σ over slots summed from the last to the first, the order the planner
/// documents.
fn right_sum(values: impl DoubleEndedIterator<Item = f64>) -> f64 {
    values.rev().fold(0.0, |rest, v| v + rest)
}

/// The error the planner must give when no trajectory exists: the one of
/// the Σ SE planner on the same task.
fn infeasible_error(case: &Case, slots: usize) -> DpError {
    optimal_cells(&case.map, &case.se, case.start, case.goal, slots)
        .expect_err("no trajectory, so no plan")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// `max_reward_cells`' value is the enumerated maximum of Σ reward, bit
    /// for bit; its trajectory is feasible, N slots long and sums to it; with
    /// sums that do not round it is the first optimal trajectory in the tie
    /// order; no trajectory gives the Σ SE planner's error.
    #[test]
    fn max_reward_equals_brute_force((case, slots, table) in tasks()) {
        let mut best: Option<(f64, Vec<Cell>)> = None;
        each_trajectory(&case.map, (case.start, case.goal), slots, &mut |cells| {
            let sum = right_sum(cells.iter().enumerate().map(|(n, &c)| at(&case, &table, n, c)));
            if best.as_ref().is_none_or(|(b, _)| sum > *b) {
                best = Some((sum, cells.to_vec()));
            }
        });
        let planned = max_reward_cells(&case.map, case.start, case.goal, slots, |n, c| {
            at(&case, &table, n, c)
        });
        match (planned, best) {
            (Ok(plan), Some((sum, cells))) => {
                prop_assert_eq!(plan.value, sum);
                prop_assert_eq!(plan.cells.len(), slots);
                check_feasible(&case.map, &plan.cells, case.start, case.goal)
                    .map_err(TestCaseError::fail)?;
                let attained =
                    right_sum(plan.cells.iter().enumerate().map(|(n, &c)| at(&case, &table, n, c)));
                prop_assert_eq!(attained, plan.value);
                if exact(&table) {
                    prop_assert_eq!(plan.cells, cells);
                }
            }
            (Err(e), None) => prop_assert_eq!(e, infeasible_error(&case, slots)),
            (planned, best) => prop_assert!(false, "planned {planned:?}, brute force {best:?}"),
        }
    }

    /// `fewest_short_cells`' value is the enumerated optimum of the pair:
    /// the fewest short slots over every trajectory, and among the
    /// trajectories with that many the largest Σ SE, bit for bit; its
    /// trajectory is feasible and attains both; with sums that do not round
    /// it is the first optimal trajectory in the tie order.
    #[test]
    fn fewest_short_equals_brute_force(
        (case, slots, se) in tasks(),
        short in prop::collection::vec(prop::bool::weighted(0.3), 7 * 16),
    ) {
        let m = case.geometry().len();
        let is_short = |n: usize, c: Cell| short[n * m + case.geometry().index(c)];
        let count = |cells: &[Cell]| cells.iter().enumerate().filter(|&(n, &c)| is_short(n, c)).count();
        let se_sum = |cells: &[Cell]| {
            right_sum(cells.iter().enumerate().map(|(n, &c)| at(&case, &se, n, c)))
        };
        // Two passes, independent of the planner's order of pairs: the
        // fewest short slots, then the largest Σ SE among those.
        let mut fewest: Option<usize> = None;
        each_trajectory(&case.map, (case.start, case.goal), slots, &mut |cells| {
            let k = count(cells);
            fewest = Some(fewest.map_or(k, |f| f.min(k)));
        });
        let mut best: Option<(f64, Vec<Cell>)> = None;
        each_trajectory(&case.map, (case.start, case.goal), slots, &mut |cells| {
            if Some(count(cells)) != fewest {
                return;
            }
            let sum = se_sum(cells);
            if best.as_ref().is_none_or(|(b, _)| sum > *b) {
                best = Some((sum, cells.to_vec()));
            }
        });
        let planned = fewest_short_cells(&case.map, case.start, case.goal, slots, |n, c| {
            (is_short(n, c), at(&case, &se, n, c))
        });
        match (planned, fewest, best) {
            (Ok(plan), Some(fewest), Some((sum, cells))) => {
                prop_assert_eq!(plan.value, Shortfall { short: fewest, se: sum });
                check_feasible(&case.map, &plan.cells, case.start, case.goal)
                    .map_err(TestCaseError::fail)?;
                prop_assert_eq!(plan.cells.len(), slots);
                prop_assert_eq!(count(&plan.cells), fewest);
                prop_assert_eq!(se_sum(&plan.cells), sum);
                if exact(&se) {
                    prop_assert_eq!(plan.cells, cells);
                }
            }
            (Err(e), None, None) => prop_assert_eq!(e, infeasible_error(&case, slots)),
            (planned, fewest, best) => {
                prop_assert!(false, "planned {planned:?}, brute force {fewest:?} {best:?}");
            }
        }
    }

    /// The reward is read exactly once at every slot-cell some feasible
    /// trajectory passes through, and nowhere else; the plan's work is that
    /// count. NaN at every other slot-cell changes nothing.
    #[test]
    fn rewards_are_read_once_where_a_trajectory_can_be((case, slots, table) in tasks()) {
        let mut on_some = BTreeSet::new();
        each_trajectory(&case.map, (case.start, case.goal), slots, &mut |cells| {
            on_some.extend(cells.iter().enumerate().map(|(n, &c)| (n, c.i, c.j)));
        });
        let mut read = Vec::new();
        let planned = max_reward_cells(&case.map, case.start, case.goal, slots, |n, c| {
            read.push((n, c.i, c.j));
            if on_some.contains(&(n, c.i, c.j)) { at(&case, &table, n, c) } else { f64::NAN }
        });
        let once: BTreeSet<_> = read.iter().copied().collect();
        prop_assert_eq!(once.len(), read.len());
        prop_assert_eq!(&once, &on_some);
        if let Ok(plan) = planned {
            prop_assert_eq!(plan.slot_cells, read.len());
        } else {
            prop_assert!(on_some.is_empty());
        }
    }

    /// With SE as every slot's reward, the generalised DP is the Σ SE
    /// planner: the same cells and objective bit for bit, or the same error,
    /// on lattices too large to enumerate and with many spare slots.
    #[test]
    fn se_in_every_slot_gives_optimal_cells(case in cases(12), extra in 0usize..14) {
        let slots = case.start.chebyshev(case.goal) as usize + extra;
        let se_of = |_: usize, c: Cell| case.se_of(c);
        let general = max_reward_cells(&case.map, case.start, case.goal, slots, se_of);
        let paper = optimal_cells(&case.map, &case.se, case.start, case.goal, slots);
        match (general, paper) {
            (Ok(general), Ok(paper)) => {
                prop_assert_eq!(general.value, paper.objective);
                prop_assert_eq!(general.cells, paper.cells);
            }
            (general, paper) => prop_assert_eq!(general.map(|p| p.value), paper.map(|p| p.objective)),
        }
        // With no slot short the pair's SE part is the same plan too.
        let outage = fewest_short_cells(&case.map, case.start, case.goal, slots, |_, c| {
            (false, case.se_of(c))
        });
        let paper = optimal_cells(&case.map, &case.se, case.start, case.goal, slots);
        prop_assert_eq!(
            outage.map(|p| (p.cells, p.value.se, p.value.short)),
            paper.map(|p| (p.cells, p.objective, 0)),
        );
    }
}

/// On the paper hall, both tasks: SE in every slot gives the DP planner's
/// own plan (its N from A*), cells and objective bit for bit.
#[test]
fn se_in_every_slot_gives_the_planners_plan_on_the_paper_hall() {
    let (map, radio) = paper::planner_maps();
    let se_of = |c: Cell| radio.se_cells()[map.geometry().index(c)];
    for (name, request) in paper::requests() {
        let plan = DpPlanner::default()
            .plan(&request, &map, &radio, &NoReservations)
            .expect(name);
        let (start, goal) = (plan.cells[0], plan.cells[plan.cells.len() - 1]);
        let slots = plan.cells.len();
        let general = max_reward_cells(&map, start, goal, slots, |_, c| se_of(c)).expect(name);
        assert_eq!(general.cells, plan.cells, "{name}");
        assert_eq!(general.value.to_bits(), plan.objective.to_bits(), "{name}");
        let outage =
            fewest_short_cells(&map, start, goal, slots, |_, c| (false, se_of(c))).expect(name);
        assert_eq!(outage.cells, plan.cells, "{name}");
        assert_eq!(
            outage.value,
            Shortfall {
                short: 0,
                se: plan.objective
            },
            "{name}"
        );
    }
}

/// A 3 x 1 corridor, start and goal at the left end, 3 slots: stay (no slot
/// short, SE 1 in the middle slot) or visit the middle cell (short, SE
/// `se`). Returns the lexicographic plan and the weighted sum's plan.
fn detour(se: f64, weight: f64) -> (Vec<Cell>, Vec<Cell>) {
    let g = GridGeometry::new(3.0, 1.0, 1.0).expect("a lattice");
    let map = RasterPlanningMap::new(g, vec![false; 3], 0.0);
    let (left, middle) = (Cell::new(0, 0), Cell::new(1, 0));
    let slot = |n: usize, c: Cell| {
        let short = n == 1 && c == middle;
        (short, if short { se } else { 1.0 })
    };
    let pair = fewest_short_cells(&map, left, left, 3, slot).expect("a plan");
    let weighted = max_reward_cells(&map, left, left, 3, |n, c| {
        let (short, se) = slot(n, c);
        se - weight * f64::from(u8::from(short))
    })
    .expect("a plan");
    assert_eq!(pair.value, Shortfall { short: 0, se: 3.0 });
    (pair.cells, weighted.cells)
}

/// Any weight of a weighted sum sells a short slot for enough SE; the pair
/// never does.
#[test]
fn a_weighted_sum_trades_a_short_slot_for_se_the_pair_does_not() {
    let stay = vec![Cell::new(0, 0); 3];
    let visit = vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(0, 0)];
    for weight in [1.0, 10.0, 100.0, 1e6] {
        let (pair, weighted) = detour(2.0 * weight + 2.0, weight);
        assert_eq!(pair, stay, "weight {weight}");
        assert_eq!(weighted, visit, "weight {weight}");
    }
    // And the pair still takes the SE when no slot is short.
    let (pair, _) = detour(1.0, 1.0);
    assert_eq!(pair, stay);
}

/// Among trajectories with equally few short slots the pair takes the
/// larger Σ SE, whatever the count.
#[test]
fn among_equally_short_trajectories_the_larger_se_wins() {
    let g = GridGeometry::new(3.0, 1.0, 1.0).expect("a lattice");
    let map = RasterPlanningMap::new(g, vec![false; 3], 0.0);
    let left = Cell::new(0, 0);
    // Every slot short; the middle cell has the better SE.
    let plan = fewest_short_cells(&map, left, left, 3, |_, c| (true, 1.0 + f64::from(c.i)))
        .expect("a plan");
    assert_eq!(plan.cells, [left, Cell::new(1, 0), left]);
    assert_eq!(
        plan.value,
        Shortfall {
            short: 3,
            se: 1.0 + (2.0 + 1.0)
        }
    );
}

fn open(nx: u32, ny: u32) -> RasterPlanningMap {
    let g = GridGeometry::new(f64::from(nx), f64::from(ny), 1.0).expect("a lattice");
    RasterPlanningMap::new(g, vec![false; g.len()], 0.0)
}

/// NaN and infinite values within reach are refused with the slot and the
/// cell; the same for the pair's SE.
#[test]
fn unusable_rewards_are_refused_with_slot_and_cell() {
    let map = open(3, 1);
    let (a, b) = (Cell::new(0, 0), Cell::new(2, 0));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let planned = max_reward_cells(
            &map,
            a,
            b,
            4,
            |n, c| if n == 1 && c.i == 1 { bad } else { 1.0 },
        );
        let Err(DpError::NonFiniteReward { slot, cell, value }) = planned else {
            panic!("{bad} accepted: {planned:?}");
        };
        assert_eq!((slot, cell), (1, Cell::new(1, 0)));
        assert_eq!(value.to_bits(), bad.to_bits());
        let message = DpError::NonFiniteReward { slot, cell, value }.to_string();
        assert!(
            message.contains("slot 1") && message.contains("(1, 0)"),
            "{message}"
        );
        let planned = fewest_short_cells(&map, a, b, 4, |n, _| {
            (false, if n == 2 { bad } else { 0.0 })
        });
        assert!(
            matches!(planned, Err(DpError::NonFiniteReward { slot: 2, .. })),
            "{planned:?}"
        );
    }
}

/// Tasks that cannot be planned are the Σ SE planner's typed errors, and a
/// plan too large is refused before it is allocated.
#[test]
fn bad_tasks_are_typed_errors() {
    let map = open(3, 3);
    let one = |_: usize, _: Cell| 1.0;
    let inside = Cell::new(0, 0);
    let outside = Cell::new(3, 0);
    assert!(matches!(
        max_reward_cells(&map, outside, inside, 3, one),
        Err(DpError::Plan(PlanError::StartOutside(_)))
    ));
    assert!(matches!(
        max_reward_cells(&map, inside, outside, 3, one),
        Err(DpError::Plan(PlanError::GoalOutside(_)))
    ));
    for slots in [0, 2] {
        assert_eq!(
            max_reward_cells(&map, inside, Cell::new(2, 2), slots, one),
            Err(DpError::Plan(PlanError::TooFewSlots { slots, needed: 3 }))
        );
    }
    let walled = RasterPlanningMap::new(*map.geometry(), (0..9).map(|k| k % 3 == 1).collect(), 0.0);
    assert_eq!(
        max_reward_cells(&walled, inside, Cell::new(2, 0), 9, one),
        Err(DpError::Plan(PlanError::Unreachable {
            from: inside,
            to: Cell::new(2, 0)
        }))
    );
    // One cell, start = goal: N slot-cells, one past the limit.
    let single = open(1, 1);
    let huge = max_reward_cells(&single, inside, inside, MAX_SLOT_CELLS + 1, one);
    assert_eq!(
        huge,
        Err(DpError::TooManySlotCells {
            slot_cells: MAX_SLOT_CELLS + 1,
            limit: MAX_SLOT_CELLS
        })
    );
    // One slot: the start is the goal or there is no trajectory.
    let plan = max_reward_cells(&map, inside, inside, 1, |_, _| 2.5).expect("a plan");
    assert_eq!(
        (plan.cells, plan.value, plan.slot_cells),
        (vec![inside], 2.5, 1)
    );
}

/// Ties: from the centre of a 3 x 3 lattice and back in 3 slots, with the
/// cells of the moves from the k-th on (in the tie order) better than the
/// others at the middle slot, the plan takes the k-th move; all equal, it
/// stays. Both objectives, and the generic engine with the pair.
#[test]
fn ties_follow_the_documented_order() {
    let map = open(3, 3);
    let centre = Cell::new(1, 1);
    let step = |(di, dj): (i32, i32)| {
        Cell::new(1u32.wrapping_add_signed(di), 1u32.wrapping_add_signed(dj))
    };
    let order = tie_order();
    for k in 0..order.len() {
        let better: Vec<Cell> = order[k..].iter().map(|&d| step(d)).collect();
        let good = |n: usize, c: Cell| n == 1 && better.contains(&c);
        let expected = [centre, step(order[k]), centre];
        let sum = max_reward_cells(
            &map,
            centre,
            centre,
            3,
            |n, c| if good(n, c) { 2.0 } else { 1.0 },
        )
        .expect("a plan");
        assert_eq!(sum.cells, expected, "move {k}");
        let pair =
            fewest_short_cells(&map, centre, centre, 3, |n, c| (!good(n, c), 0.0)).expect("a plan");
        assert_eq!(pair.cells, expected, "move {k}");
        let generic = best_cells_by(&map, centre, centre, 3, |n, c| {
            Shortfall::slot(!good(n, c), 0.0)
        })
        .expect("a plan");
        assert_eq!(generic, pair, "move {k}");
    }
}
