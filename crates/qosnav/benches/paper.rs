//! Benchmarks on the real paper scenario, through the façade: the maps and
//! planners exactly as `cargo xtask reproduce` uses them.

use criterion::{Criterion, criterion_group, criterion_main};
use nav_core::{AgentId, DVec2, NoReservations, PlanRequest};
use qosnav::{Method, Scenario, World};
use std::hint::black_box;
use std::path::Path;

fn world() -> World {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.json");
    World::new(Scenario::load(&path).expect("paper.json loads")).expect("paper.json builds")
}

fn planners(c: &mut Criterion) {
    let world = world();
    let radio = world.radio_map(0, 0, true).expect("a radio map");
    let tasks = [
        (
            "corner_to_corner",
            DVec2::new(5.0, 5.0),
            DVec2::new(45.0, 45.0),
        ),
        ("short", DVec2::new(12.5, 15.0), DVec2::new(5.0, 5.0)),
    ];
    for method in Method::ALL {
        let planner = world.global_planner(method.global);
        for (name, start, goal) in tasks {
            let request = PlanRequest {
                start,
                goal,
                t0_s: 0.0,
                agent: AgentId(0),
            };
            c.bench_function(&format!("paper/plan/{}/{name}", planner.name()), |b| {
                b.iter(|| {
                    planner.plan(
                        black_box(&request),
                        world.planning_map(),
                        &radio,
                        &NoReservations,
                    )
                })
            });
        }
    }
}

fn radio(c: &mut Criterion) {
    let world = world();
    // Builds the shadowing generator once, outside the timing, as a run does.
    world.radio_map(0, 0, true).expect("a radio map");
    let mut pair = 0;
    c.bench_function("paper/radio_maps_of_a_trial_pair", |b| {
        b.iter(|| {
            pair += 1;
            world.radio_map_pair(0, pair)
        })
    });
}

fn trials(c: &mut Criterion) {
    let world = world();
    let radio = world.radio_map(0, 0, true).expect("a radio map");
    let fleet = world.fleet_config(false);
    let mut group = c.benchmark_group("paper/trial_3600s_3agv");
    group.sample_size(10);
    for method in Method::ALL {
        group.bench_function(method.name, |b| {
            b.iter(|| {
                fleet_sim::run_trial(
                    &fleet,
                    world.planning_map(),
                    &radio,
                    world.global_planner(method.global),
                    world.local_planner(method),
                    0,
                    0,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, planners, radio, trials);
criterion_main!(benches);
