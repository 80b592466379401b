//! How many stable poses are shallow (their barrier below c · 2δ, δ = part + COM tolerance) over
//! some folders, for a few c: a diagnostic of the shallow-pose criterion.
//!
//! Usage: `cargo run --release --example shallow_poses -- DIR...`.

use std::path::PathBuf;

use sensorless::batch::discover;
use sensorless::part::{Part, PartOptions};
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::Stability;

fn main() {
    let dirs: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let paths = discover(&dirs).expect("readable folders");
    let factors = [0.25, 0.5, 1.0];
    let mut parts = 0;
    let mut none_left = [0usize; 3];
    let mut mass_lost = [0.0f64; 3];
    let mut faces = 0;
    let mut shallow = [0usize; 3];
    for p in &paths {
        let Ok(part) = Part::load(p, &PartOptions::default()) else {
            continue;
        };
        let land = part.landscape();
        let Ok(probs) = gauss_map_probabilities(&land) else {
            continue;
        };
        parts += 1;
        let band = land.band().shallow;
        for (i, c) in factors.iter().enumerate() {
            let mut left = 0;
            for rf in land
                .faces
                .iter()
                .filter(|f| f.stability == Stability::Stable)
            {
                if i == 0 {
                    faces += 1;
                }
                if rf.barrier <= c * band {
                    shallow[i] += 1;
                    mass_lost[i] += probs.per_face[rf.face.0];
                } else {
                    left += 1;
                }
            }
            if left == 0 {
                none_left[i] += 1;
            }
        }
    }
    for (i, c) in factors.iter().enumerate() {
        println!(
            "barrier ≤ {c} × 2δ: {} of {faces} stable faces shallow, mean probability lost {:.3}, parts left without a stable face {} of {parts}",
            shallow[i],
            mass_lost[i] / parts as f64,
            none_left[i]
        );
    }
}
