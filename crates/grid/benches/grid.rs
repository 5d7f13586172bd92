//! Build of the paper's map and of generated big halls, one fast distance
//! query, one g(u) of a blocked point.

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main};
use grid::{OccupancyGrid, Shape};
use nav_core::{DVec2, PlanningMap};
use qosnav_fixtures::{halls, paper};
use std::hint::black_box;

fn paper_shapes() -> Vec<Shape> {
    paper::shapes(
        |min, max| Shape::Rectangle { min, max },
        |centre, radius_m| Shape::Circle { centre, radius_m },
    )
}

/// Generic rather than `dyn`, so that the query inlines as it would in a
/// planner.
fn per_query(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    points: &[DVec2],
    query: impl Fn(DVec2) -> f64,
) {
    group.bench_function(name, |b| {
        b.iter(|| points.iter().map(|&p| query(black_box(p))).sum::<f64>())
    });
}

/// The generated halls of `qosnav_fixtures::halls` as shapes: four walls
/// half a metre thick and the shelves.
fn hall_shapes(side: u32) -> (nav_core::GridGeometry, Vec<Shape>) {
    let hall = halls::Hall::new(side);
    let l = hall.side_m();
    let walls = [
        [0.0, 0.0, l, 0.5],
        [0.0, l - 0.5, l, l],
        [0.0, 0.0, 0.5, l],
        [l - 0.5, 0.0, l, l],
    ];
    let shapes = walls
        .into_iter()
        .chain(hall.shelf_rectangles())
        .map(|[x0, y0, x1, y1]| Shape::Rectangle {
            min: DVec2::new(x0, y0),
            max: DVec2::new(x1, y1),
        })
        .collect();
    (*hall.geometry(), shapes)
}

fn big_halls(c: &mut Criterion) {
    let mut group = c.benchmark_group("build_big_hall");
    group.sample_size(10);
    for side in [100, 200, 400] {
        let (geometry, shapes) = hall_shapes(side);
        group.bench_function(format!("{side}m"), |b| {
            b.iter(|| {
                OccupancyGrid::new(geometry, black_box(&shapes), paper::clearance_m())
                    .expect("valid")
            })
        });
    }
    group.finish();
}

fn bench(c: &mut Criterion) {
    let (geometry, shapes, clearance_m) = (paper::geometry(), paper_shapes(), paper::clearance_m());
    c.bench_function("build_paper_layout", |b| {
        b.iter(|| OccupancyGrid::new(geometry, black_box(&shapes), clearance_m).expect("valid"))
    });

    let map =
        OccupancyGrid::new(geometry, &shapes, clearance_m).expect("the paper's layout is valid");
    // Points spread over the hall, so that successive queries touch
    // different parts of the raster: no help from the cache.
    let points: Vec<DVec2> = (0..1024)
        .map(|k| {
            let t = f64::from(k) / 1024.0;
            DVec2::new(1.0 + 48.0 * t, 1.0 + 48.0 * ((7.0 * t) % 1.0))
        })
        .collect();
    // Per batch of 1024 queries: criterion's per-iteration overhead would
    // otherwise be as large as one query. Divide the time by 1024.
    let mut group = c.benchmark_group("per_1024_queries");
    group.throughput(Throughput::Elements(points.len() as u64));
    per_query(&mut group, "obstacle_distance", &points, |p| {
        map.obstacle_distance(p)
    });
    per_query(&mut group, "exact_obstacle_distance", &points, |p| {
        map.exact_obstacle_distance(p)
    });
    group.finish();

    // Inside a shelf: the nearest free centre is about 3.75 m away.
    let blocked = DVec2::new(8.6, 15.1);
    c.bench_function("discretize_blocked_point", |b| {
        b.iter(|| map.discretize(black_box(blocked)))
    });
}

criterion_group!(benches, bench, big_halls);
criterion_main!(benches);
