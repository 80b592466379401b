//! Load + hull + stable poses at a few mesh sizes (10² … 10⁵ triangles), on UV spheres squashed into
//! ellipsoids (every hull triangle is a face, the worst case for face merging and rolling).
//!
//! Run with `cargo bench -p sensorless-benches --bench analyze`; criterion prints the median of
//! each size.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Point3;
use sensorless::analysis::analyze_file;
use sensorless::mesh::write_obj;
use sensorless::part::PartOptions;

/// A closed UV ellipsoid with `rings` × `segments` quads plus two caps: 2·segments·(rings − 1)
/// triangles.
fn ellipsoid(rings: usize, segments: usize) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut v = vec![Point3::new(0.0, 0.0, 1.5)];
    for r in 1..rings {
        let phi = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let t = std::f64::consts::TAU * s as f64 / segments as f64;
            v.push(Point3::new(
                2.0 * phi.sin() * t.cos(),
                phi.sin() * t.sin(),
                1.5 * phi.cos(),
            ));
        }
    }
    v.push(Point3::new(0.0, 0.0, -1.5));
    let idx = |r: usize, s: usize| (1 + (r - 1) * segments + s % segments) as u32;
    let south = (v.len() - 1) as u32;
    let mut t = Vec::new();
    for s in 0..segments {
        t.push([0, idx(1, s), idx(1, s + 1)]);
        t.push([south, idx(rings - 1, s + 1), idx(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            t.push([idx(r, s), idx(r + 1, s), idx(r + 1, s + 1)]);
            t.push([idx(r, s), idx(r + 1, s + 1), idx(r, s + 1)]);
        }
    }
    (v, t)
}

fn bench_analyze(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("sensorless-bench-analyze");
    std::fs::create_dir_all(&dir).unwrap();
    let mut group = c.benchmark_group("load_hull_poses");
    group.sample_size(10);
    for (rings, segments) in [(6, 10), (18, 30), (56, 90), (180, 280)] {
        let (v, t) = ellipsoid(rings, segments);
        let path = dir.join(format!("ellipsoid_{}.obj", t.len()));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        write_obj(&v, &t, "benchmark ellipsoid", &mut f).unwrap();
        drop(f);
        group.bench_with_input(BenchmarkId::from_parameter(t.len()), &path, |b, p| {
            b.iter(|| black_box(analyze_file(p, &PartOptions::default()).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_analyze);
criterion_main!(benches);
