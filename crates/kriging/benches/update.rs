//! What an update of the estimate costs (docs/performance.md): conditioning
//! on n measurements (the Cholesky factor and α), then the posterior mean,
//! or mean and std, at the 10⁴ cell centres of the paper's lattice; and
//! local kriging's whole update above exact kriging's limit.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::DVec2;
use kriging::{Gudmundson, Kriging, Local, LocalConfig};
use std::hint::black_box;

const COV: Gudmundson = Gudmundson {
    std_db: 5.9,
    decorrelation_m: 20.0,
};

/// n points on a quasi-random sequence over the 50 m hall (Roberts' R2, of
/// the plastic number), with residuals of a smooth pattern.
fn measurements(n: usize) -> (Vec<DVec2>, Vec<f64>) {
    let (a1, a2) = (0.754_877_666_246_692_7, 0.569_840_290_998_053_3);
    let points: Vec<DVec2> = (0..n)
        .map(|k| {
            let k = k as f64;
            DVec2::new(50.0 * ((0.5 + k * a1) % 1.0), 50.0 * ((0.5 + k * a2) % 1.0))
        })
        .collect();
    let values = points
        .iter()
        .map(|p| 4.0 * (p.x / 7.0).sin() + 2.0 * (p.y / 5.0).cos())
        .collect();
    (points, values)
}

fn cells() -> Vec<DVec2> {
    (0..10_000)
        .map(|k| DVec2::new((k % 100) as f64 * 0.5 + 0.25, (k / 100) as f64 * 0.5 + 0.25))
        .collect()
}

fn update(c: &mut Criterion) {
    let mut group = c.benchmark_group("kriging");
    group.sample_size(10);
    let cells = cells();
    for n in [100usize, 300, 1000, 2000] {
        let (points, values) = measurements(n);
        group.bench_with_input(BenchmarkId::new("condition", n), &n, |b, _| {
            b.iter(|| Kriging::new(COV, 1.0, black_box(&points), black_box(&values)))
        });
        let k = Kriging::new(COV, 1.0, &points, &values).expect("a valid set");
        group.bench_with_input(BenchmarkId::new("mean_at_10k_cells", n), &n, |b, _| {
            b.iter(|| k.mean_all(black_box(&cells)))
        });
        if n <= 1000 {
            group.bench_with_input(
                BenchmarkId::new("mean_and_std_at_10k_cells", n),
                &n,
                |b, _| b.iter(|| k.at_all(black_box(&cells))),
            );
        }
    }
    // Above exact kriging's limit: local kriging, which conditions tile by
    // tile as it answers, so one bench is the whole update.
    for n in [4096usize, 10_000] {
        let (points, values) = measurements(n);
        let var = vec![1.0; n];
        let local =
            Local::new(COV, &var, &points, &values, LocalConfig::DEFAULT).expect("a valid set");
        group.bench_with_input(
            BenchmarkId::new("local_mean_at_10k_cells", n),
            &n,
            |b, _| b.iter(|| local.at_all(black_box(&cells), false)),
        );
        group.bench_with_input(
            BenchmarkId::new("local_mean_and_std_at_10k_cells", n),
            &n,
            |b, _| b.iter(|| local.at_all(black_box(&cells), true)),
        );
    }
    group.finish();
}

criterion_group!(benches, update);
criterion_main!(benches);
