//! One trial's radio map on the paper's 100 x 100 lattice: the shadowing
//! field (alone, and per trial when drawn in pairs), the SE map built from
//! it, and one query at a continuous position.

use criterion::{Criterion, criterion_group, criterion_main};
use nav_core::{DVec2, RadioMap};
use qosnav_fixtures::paper;
use radio::{
    Interference, Link, Network, RadioConfig, RadioGrid, ShadowingField, ShadowingGenerator,
};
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
    // Four co-channel stations in the quarters of the hall: four fields and
    // the SINR of every cell (docs/model.md §1, "Several base stations").
    let four = Network::new(
        [(12.5, 12.5), (37.5, 12.5), (12.5, 37.5), (37.5, 37.5)]
            .map(|(x, y)| Link {
                config: RadioConfig {
                    bs_position: DVec2::new(x, y),
                    ..config
                },
                channel: 0,
            })
            .to_vec(),
        Interference::CoChannel,
    )
    .expect("four stations");
    c.bench_function("trial_map_4bs_100x100", |b| {
        b.iter(|| {
            let fields: Vec<ShadowingField> = (0..4)
                .map(|s| generator.station_field(black_box(0), black_box(3), s))
                .collect();
            RadioGrid::with_network(&four, geometry, &fields)
        })
    });
    c.bench_function("trial_map_4bs_per_trial_of_a_pair_100x100", |b| {
        // Two maps per iteration, as a run makes them.
        b.iter(|| {
            let pairs: Vec<[ShadowingField; 2]> = (0..4)
                .map(|s| generator.station_field_pair(black_box(0), black_box(1), s))
                .collect();
            [0, 1].map(|h| {
                let fields: Vec<ShadowingField> = pairs.iter().map(|p| p[h].clone()).collect();
                RadioGrid::with_network(&four, geometry, &fields)
            })
        })
    });
    let map = RadioGrid::new(&config, geometry, &field).expect("map");
    let p = DVec2::new(12.34, 37.89);
    c.bench_function("se_at", |b| b.iter(|| map.se_at(black_box(p))));
    c.bench_function("snr_db_at", |b| b.iter(|| map.snr_db_at(black_box(p))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
