//! Push and squeeze function construction against polygon size (regular-ish random convex
//! polygons about their centre, up to 10⁴ vertices).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorless::planar::{plan_push_2d, push_function, squeeze_function};
use sensorless::Tolerances;
use std::f64::consts::TAU;

/// n vertices on a circle with jittered angles (sorted) and radius jitter small enough to stay
/// strictly convex: a regular-ish convex polygon about the origin.
fn polygon(n: usize, seed: u64) -> Vec<Point2<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let a = TAU * (k as f64 + 0.3 * (rng.random::<f64>() - 0.5)) / n as f64;
            Point2::new(a.cos(), a.sin())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let tol = Tolerances::default();
    let mut g = c.benchmark_group("planar");
    for &n in &[10usize, 100, 1_000, 10_000] {
        let p = polygon(n, 7);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("push_function", n), &p, |b, p| {
            b.iter(|| push_function(p, &tol).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("squeeze_function", n), &p, |b, p| {
            b.iter(|| squeeze_function(p, &tol).unwrap())
        });
        if n <= 1_000 {
            g.bench_with_input(BenchmarkId::new("plan_push_2d", n), &p, |b, p| {
                b.iter(|| plan_push_2d(p, &tol).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
