//! Build of the paper's map, one fast distance query, one g(u) of a blocked
//! point.

use criterion::{Criterion, criterion_group, criterion_main};
use grid::OccupancyGrid;
use nav_core::{DVec2, PlanningMap};
use std::hint::black_box;

#[allow(dead_code)]
#[path = "../tests/support/paper.rs"]
mod paper;

fn paper_map() -> OccupancyGrid {
    OccupancyGrid::new(paper::geometry(), &paper::shapes(), paper::CLEARANCE_M)
        .expect("the paper's layout is valid")
}

fn bench(c: &mut Criterion) {
    let shapes = paper::shapes();
    c.bench_function("build_paper_layout", |b| {
        b.iter(|| {
            OccupancyGrid::new(paper::geometry(), black_box(&shapes), paper::CLEARANCE_M)
                .expect("valid")
        })
    });

    let map = paper_map();
    // Points along a diagonal sweep, so that successive queries hit
    // different raster squares as a moving AGV's would.
    let points: Vec<DVec2> = (0..1024)
        .map(|k| {
            let t = f64::from(k) / 1024.0;
            DVec2::new(1.0 + 48.0 * t, 1.0 + 48.0 * ((7.0 * t) % 1.0))
        })
        .collect();
    let mut k = 0;
    c.bench_function("obstacle_distance", |b| {
        b.iter(|| {
            k = (k + 1) % points.len();
            map.obstacle_distance(black_box(points[k]))
        })
    });
    c.bench_function("exact_obstacle_distance", |b| {
        b.iter(|| {
            k = (k + 1) % points.len();
            map.exact_obstacle_distance(black_box(points[k]))
        })
    });

    // Inside a shelf: the nearest free centre is about 3.75 m away.
    let blocked = DVec2::new(8.6, 15.1);
    c.bench_function("discretize_blocked_point", |b| {
        b.iter(|| map.discretize(black_box(blocked)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
