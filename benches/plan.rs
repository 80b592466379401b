//! Shortest-plan search (symmetry group, model, search, verification) on bundled parts with known
//! behaviour: the cube (settled by its symmetry), the 1 × 2 × 3 box (4 steps), the L-bracket
//! (8 steps) and two random polyhedra. The median over real parts is measured by the ignored
//! test `real_parts_sample_plans_verify_and_are_timed` in `tests/plan.rs`.
//! `pareto` is `plan --pareto` (six accuracies from 0.1 to 5°) on the 1 × 2 × 3 box and the
//! paper's hexahedron (6 stable faces; the target is under 1 s for ≤ 8 stable faces).
//!
//! Run with `cargo bench -p sensorless-benches --bench plan`.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sensorless::part::Part;
use sensorless::plan::{length_against_accuracy, ACCURACIES_DEG};
use sensorless::plan::{shortest_plan, symmetry_of, PlanOptions};
use sensorless::pose::solid_angle_probabilities;
use sensorless::tip::Tilts;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/bundled");
    for name in ["cube", "box_1x2x3", "l_bracket", "random_001", "random_007"] {
        let part = Part::load(&dir.join(format!("{name}.obj")), &Default::default()).unwrap();
        let land = part.landscape();
        let options = PlanOptions::default();
        g.bench_with_input(BenchmarkId::new("shortest_plan", name), &land, |b, land| {
            b.iter(|| black_box(shortest_plan(land, &options).unwrap()))
        });
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets");
    for path in ["bundled/box_1x2x3.obj", "paper/hexahedron.obj"] {
        let part = Part::load(&root.join(path), &Default::default()).unwrap();
        let land = part.landscape();
        let group = symmetry_of(&land);
        let options = PlanOptions::default();
        let probability = || solid_angle_probabilities(&land).ok().map(|p| p.per_face);
        g.bench_with_input(BenchmarkId::new("pareto", path), &land, |b, land| {
            b.iter(|| {
                black_box(
                    length_against_accuracy(
                        &Tilts::new(land, &options.device),
                        &group,
                        &options,
                        &ACCURACIES_DEG,
                        &probability,
                    )
                    .unwrap(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
