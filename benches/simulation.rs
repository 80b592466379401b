//! The rigid-body simulator: 1,000 drops of a part of 100 hull faces (a UV ellipsoid whose every
//! triangle is a hull face), and the 10-step shortest plan of the stone in `datasets/real`
//! (`pybullet_data/stone.obj`) executed 100 times.
//!
//! Run with `cargo bench -p sensorless-benches --bench simulation`; criterion prints the median
//! of each.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Point3;
use sensorless::device::Device;
use sensorless::hull::FaceId;
use sensorless::mesh::write_obj;
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{shortest_plan, PlanOptions, Step};
use sensorless::replay::Command;
use sensorless::simulation::{drop_trials, DropSettings};
use sensorless::simulation::{simulate_plan, ExecuteSettings, JawSettings};
use sensorless::simulation::{PhysicsSettings, SimPart};

/// A closed UV ellipsoid with `rings` × `segments` quads plus two caps.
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

fn bench_drops(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("sensorless-bench-simulation");
    std::fs::create_dir_all(&dir).unwrap();
    let (v, t) = ellipsoid(6, 10);
    let path = dir.join("ellipsoid_100.obj");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    write_obj(&v, &t, "benchmark ellipsoid", &mut f).unwrap();
    drop(f);
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let sim = SimPart::new(&part, part.mass.center_of_mass).unwrap();
    let settings = DropSettings {
        trials: 1000,
        ..Default::default()
    };
    let mut group = c.benchmark_group("simulation");
    group.sample_size(10);
    group.bench_function("drops_1000_of_100_faces", |b| {
        b.iter(|| black_box(drop_trials(&sim, &PhysicsSettings::for_drops(), &settings)))
    });
    let stone =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/real/pybullet_data/stone.obj");
    let part = Part::load(&stone, &PartOptions::default()).unwrap();
    let land = part.landscape();
    let plan = shortest_plan(&land, &PlanOptions::default()).unwrap();
    let commands: Vec<Command> = plan.steps.iter().map(Step::command).collect();
    assert_eq!(commands.len(), 10);
    let device = Device::default();
    let execute = ExecuteSettings {
        trials: 100,
        seed: 1,
        noise_angle: 0.0,
        noise_com: 0.0,
        jaw: JawSettings::for_device(&device),
        drop: DropSettings::default(),
    };
    let any = |_: FaceId, _: sensorless::pose::EdgeId| true;
    group.bench_function("plan_10_steps_100_trials", |b| {
        b.iter(|| {
            black_box(
                simulate_plan(
                    &part,
                    &land,
                    &device,
                    &commands,
                    &any,
                    &PhysicsSettings::default(),
                    &execute,
                )
                .unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench_drops);
criterion_main!(benches);
