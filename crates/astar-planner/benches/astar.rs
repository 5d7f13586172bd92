//! A* on the paper scenario: corner to corner and a short task.

#[path = "paper_map.rs"]
mod paper_map;

use astar_planner::AStar;
use criterion::{Criterion, criterion_group, criterion_main};
use nav_core::{GlobalPlanner, NoReservations};
use paper_map::{CORNER_TO_CORNER, SHORT, paper_maps};
use std::hint::black_box;

fn astar(c: &mut Criterion) {
    let (map, radio) = paper_maps();
    let planner = AStar::default();
    for (name, request) in [("corner_to_corner", CORNER_TO_CORNER), ("short", SHORT)] {
        let t = planner
            .plan(&request, &map, &radio, &NoReservations)
            .expect("a feasible task");
        eprintln!(
            "astar {name}: P = {} cells, objective {:.3}",
            t.slots(),
            t.objective
        );
        c.bench_function(&format!("astar/{name}"), |b| {
            b.iter(|| planner.plan(black_box(&request), &map, &radio, &NoReservations))
        });
    }
}

criterion_group!(benches, astar);
criterion_main!(benches);
