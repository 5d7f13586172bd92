//! What an update of the estimate costs (docs/performance.md): conditioning
//! on n measurements (the Cholesky factor and α), then the posterior mean,
//! or mean and std, at the 10⁴ cell centres of the paper's lattice.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::DVec2;
use kriging::{Gudmundson, Kriging};
use std::hint::black_box;

const COV: Gudmundson = Gudmundson {
    std_db: 5.9,
    decorrelation_m: 20.0,
};

/// n points on a quasi-random (golden-ratio) sequence over the 50 m hall,
/// with residuals of a smooth pattern.
fn measurements(n: usize) -> (Vec<DVec2>, Vec<f64>) {
    let g = 0.618_033_988_749_895;
    let points: Vec<DVec2> = (0..n)
        .map(|k| {
            let k = k as f64;
            DVec2::new(50.0 * ((k * g) % 1.0), 50.0 * ((k * g * g + 0.5) % 1.0))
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
    group.finish();
}

criterion_group!(benches, update);
criterion_main!(benches);
