//! Every found plan of the given parts executed N times with every command's error uniform within
//! the default device's accuracy (±0.5°) and the centre of mass uniform in its uncertainty ball
//! (radius ρ, the part's `--com-uncertainty`): the parts whose plan fails some execution, and how
//! many of the found plans do.
//!
//! `cargo run --release --example com_monte_carlo -- N PART...`, e.g. with
//! `$(ls ../shared/datasets/real/*/*.{obj,stl,ply,off})`.

use rand::SeedableRng;
use sensorless::device::Device;
use sensorless::margin::{succeeds, uniform_draw};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{shortest_plan, symmetry_of, PlanOptions, PlanStatus};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let draws: usize = args[0].parse().unwrap();
    let (mut parts, mut failing) = (0, 0);
    for name in &args[1..] {
        let Ok(part) = Part::load(std::path::Path::new(name), &PartOptions::default()) else {
            continue;
        };
        let land = part.landscape();
        let group = symmetry_of(&land);
        let Ok(plan) = shortest_plan(&land, &PlanOptions::default()) else {
            continue;
        };
        if plan.status != PlanStatus::Found || !plan.verified {
            continue;
        }
        parts += 1;
        let f = plan.final_state.unwrap();
        let goal = (f.face, land.faces[f.face.0].edge_vertices(f.edge)[0]);
        let device = Device::default();
        let rho = part.tolerance.com;
        let (aj, at) = (device.jaw_accuracy, device.tilt_accuracy);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut failed = 0;
        for _ in 0..draws {
            let draw = uniform_draw(&plan.steps, aj, at, rho, &mut rng);
            if !succeeds(&land, &plan.steps, goal, &group, &draw, &device) {
                failed += 1;
            }
        }
        if failed > 0 {
            failing += 1;
            println!("{name}: length {:?}, failed {failed}/{draws}", plan.length);
        }
    }
    println!("SUMMARY {failing} of {parts} found plans fail some of {draws} draws");
}
