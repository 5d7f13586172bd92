//! One trial's radio map on the paper's 100 x 100 lattice: the shadowing
//! field (alone, and per trial when drawn in pairs), the SE map built from
//! it, and one query at a continuous position.

use criterion::{Criterion, criterion_group, criterion_main};
use nav_core::{DVec2, RadioMap};
use qosnav_fixtures::paper;
use radio::{RadioConfig, RadioGrid, ShadowingField, ShadowingGenerator};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let geometry = paper::geometry();
    let config = RadioConfig::default();
    let generator = ShadowingGenerator::for_config(&config, geometry).expect("torus");

    c.bench_function("generator_new_100x100", |b| {
        b.iter(|| ShadowingGenerator::for_config(&config, black_box(geometry)))
    });
    c.bench_function("field_100x100", |b| {
        b.iter(|| generator.field(black_box(0), black_box(3)))
    });
    c.bench_function("field_pair_100x100", |b| {
        b.iter(|| generator.field_pair(black_box(0), black_box(3)))
    });
    let field = generator.field(0, 3);
    c.bench_function("radio_grid_100x100", |b| {
        b.iter(|| RadioGrid::new(&config, geometry, black_box(&field)))
    });
    c.bench_function("trial_map_100x100", |b| {
        b.iter(|| {
            let field = generator.field(black_box(0), black_box(3));
            RadioGrid::new(&config, geometry, &field)
        })
    });
    c.bench_function("trial_map_per_trial_of_a_pair_100x100", |b| {
        // Two maps per iteration; criterion reports per iteration, so half
        // of this is the cost per trial.
        b.iter(|| {
            generator
                .field_pair(black_box(0), black_box(3))
                .map(|f: ShadowingField| RadioGrid::new(&config, geometry, &f))
        })
    });
    let map = RadioGrid::new(&config, geometry, &field).expect("map");
    let p = DVec2::new(12.34, 37.89);
    c.bench_function("se_at", |b| b.iter(|| map.se_at(black_box(p))));
    c.bench_function("snr_db_at", |b| b.iter(|| map.snr_db_at(black_box(p))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
