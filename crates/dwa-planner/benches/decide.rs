//! One decision of the planner: the default sample counts with two other AGVs
//! and K = 3 (its target in docs/performance.md: at most 20 µs), alone, without pruning, and
//! across sample counts; and the same with the safety filter on, where the
//! scene is one the filter must refuse every candidate of (brake), and one
//! with the other AGVs out of reach.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dwa_planner::{Dwa, DwaConfig};
use nav_core::{AgvState, Control, DVec2, LocalPlanner, Pose};
use qosnav_fixtures::pillar::pillar_scene;

/// This AGV passing over the pillar of the example's map, one AGV coming the
/// other way and one crossing, all moving.
fn fleet() -> [AgvState; 3] {
    let agv = |x: f64, y: f64, theta: f64, v: f64, omega: f64| AgvState {
        pose: Pose::new(x, y, theta),
        control: Control { v, omega },
    };
    [
        agv(7.0, 9.5, 0.3, 0.8, 0.1),
        agv(11.0, 10.5, std::f64::consts::PI, 0.7, 0.0),
        agv(13.0, 8.0, 1.2, 0.5, -0.2),
    ]
}

fn bench(c: &mut Criterion) {
    let (map, _) = pillar_scene();
    let fleet = fleet();
    let target = DVec2::new(8.25, 10.75);
    let dwa = Dwa::new(DwaConfig::default()).expect("default is valid");

    c.bench_function("decide/default_two_others_k3", |b| {
        b.iter(|| dwa.decide(0, black_box(&fleet), black_box(target), &map))
    });
    c.bench_function("decide/default_alone", |b| {
        b.iter(|| dwa.decide(0, black_box(&fleet[..1]), black_box(target), &map))
    });
    c.bench_function("evaluate_every_candidate/default_two_others_k3", |b| {
        b.iter(|| {
            let mut best = f64::NEG_INFINITY;
            dwa.for_each_candidate(0, black_box(&fleet), black_box(target), &map, |c| {
                best = best.max(c.score)
            })
            .expect("valid query");
            best
        })
    });
    let filtered = Dwa::new(DwaConfig {
        safety_filter: true,
        ..DwaConfig::default()
    })
    .expect("default is valid");
    c.bench_function("decide/filter_two_others_k3", |b| {
        b.iter(|| filtered.decide(0, black_box(&fleet), black_box(target), &map))
    });
    c.bench_function("decide/filter_alone", |b| {
        b.iter(|| filtered.decide(0, black_box(&fleet[..1]), black_box(target), &map))
    });
    let mut apart = fleet;
    apart[1].pose.position.x = 19.5;
    apart[2].pose.position.y = 1.0;
    c.bench_function("decide/filter_two_others_out_of_reach", |b| {
        b.iter(|| filtered.decide(0, black_box(&apart), black_box(target), &map))
    });

    let mut group = c.benchmark_group("decide/samples_two_others_k3");
    for n in [5, 7, 9, 11, 15, 21] {
        let dwa = Dwa::new(DwaConfig {
            v_samples: n,
            omega_samples: n,
            ..DwaConfig::default()
        })
        .expect("valid counts");
        group.bench_function(format!("{n}x{n}"), |b| {
            b.iter(|| dwa.decide(0, black_box(&fleet), black_box(target), &map))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
