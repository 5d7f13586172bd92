//! The DP over a value per slot and cell (docs/model.md §3, "Objectives for
//! QoS") against the Σ SE DP, on the paper scenario corner to corner with
//! the planner's N: `max_reward_cells` with SE as every slot's reward (the
//! same plan as `optimal_cells`) and with a reward that varies by slot, and
//! `fewest_short_cells` with a requirement that some cells miss.

use criterion::{Criterion, criterion_group, criterion_main};
use dp_planner::{DpPlanner, DpTuning, fewest_short_cells, max_reward_cells, optimal_cells};
use nav_core::{Cell, GlobalPlanner, NoReservations, PlanningMap, RadioMap};
use qosnav_fixtures::paper;
use std::hint::black_box;

fn objectives(c: &mut Criterion) {
    let (map, radio) = paper::planner_maps();
    let se = radio.se_cells();
    let geometry = *map.geometry();
    let (_, request) = paper::requests()[0];
    // The planner's own task: its cells give the ends and N.
    let planned = DpPlanner::default()
        .plan(&request, &map, &radio, &NoReservations)
        .expect("a plan");
    let (start, goal) = (planned.cells[0], planned.cells[planned.cells.len() - 1]);
    let slots = planned.cells.len();
    let fresh = DpTuning::default().without_memos();
    let se_of = |c: Cell| se[geometry.index(c)];
    let plan = optimal_cells(&map, se, start, goal, slots).expect("a plan");
    let general = max_reward_cells(&map, start, goal, slots, |_, c| se_of(c)).expect("a plan");
    eprintln!(
        "corner_to_corner: N = {slots}, slot-cells {} (optimal_cells) and {} (reward)",
        plan.slot_cells, general.slot_cells
    );
    assert_eq!(general.cells, plan.cells, "the same plan");

    c.bench_function("objectives/optimal_cells/corner_to_corner", |b| {
        b.iter(|| fresh.optimal_cells(&map, se, black_box(start), goal, slots))
    });
    c.bench_function("objectives/optimal_cells_memo_warm/corner_to_corner", |b| {
        b.iter(|| optimal_cells(&map, se, black_box(start), goal, slots))
    });
    c.bench_function("objectives/max_reward_se/corner_to_corner", |b| {
        b.iter(|| max_reward_cells(&map, black_box(start), goal, slots, |_, c| se_of(c)))
    });
    // A log rate whose share of the station changes with the slot, as
    // dp-load's will: log(SE / N_b) with N_b from 1 to 3.
    c.bench_function("objectives/max_reward_by_slot/corner_to_corner", |b| {
        b.iter(|| {
            max_reward_cells(&map, black_box(start), goal, slots, |n, c| {
                (se_of(c) / (1 + n % 3) as f64).ln()
            })
        })
    });
    // Short where the SE is below 8 bit/s/Hz, part of the hall.
    c.bench_function("objectives/fewest_short/corner_to_corner", |b| {
        b.iter(|| {
            fewest_short_cells(&map, black_box(start), goal, slots, |_, c| {
                let se = se_of(c);
                (se < 8.0, se)
            })
        })
    });
}

criterion_group!(benches, objectives);
criterion_main!(benches);
