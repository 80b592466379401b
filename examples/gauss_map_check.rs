//! Diagnostic: the exact Gauss-map estimator against an independent quadrature of the tracer.
//!
//! For every mesh of a dataset folder, computes the Gauss-map pose probabilities and, separately,
//! the share of a Fibonacci lattice of N down directions whose traced descent
//! (`Landscape::descend`) rests on each face. The two answer the same question by different
//! means (closed-form basin boundaries and one trace per piece, against one trace per sample), so
//! their largest per-face difference measures the estimator's error down to the quadrature's
//! noise, about √(p(1 − p)/N) for a face of probability p (3e-4 for p = 0.1 at N = 10⁶).
//!
//! Usage: `cargo run --release --example gauss_map_check [-- DIR [N]]`, with DIR a folder holding
//! a `MANIFEST.csv` (first column: paths relative to DIR), by default `../shared/datasets/real`
//! next to the crate, and N samples per mesh (default 200 000). Prints one line per mesh (the
//! largest difference, the face it is on, that face's two values and the noise level there), the
//! meshes sorted by difference at the end; exits 0 either way. Samples run on rayon's pool.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rayon::prelude::*;
use sensorless::part::{Part, PartOptions};
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::{Landscape, Rest, Start};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real"));
    let n: usize = args
        .next()
        .map_or(200_000, |s| s.parse().expect("N is a count"));
    let Ok(manifest) = std::fs::read_to_string(dir.join("MANIFEST.csv")) else {
        println!("skipped: no MANIFEST.csv in {}", dir.display());
        return;
    };
    let mut results: Vec<(f64, String)> = Vec::new();
    for name in manifest
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').next().unwrap_or_default())
    {
        let part = match Part::load(&dir.join(name), &PartOptions::default()) {
            Ok(p) => p,
            Err(e) => {
                println!("{name}\terror: {e}");
                continue;
            }
        };
        let land = Landscape::new(&part.hull, part.mass.center_of_mass, &part.tolerances);
        let exact = match gauss_map_probabilities(&land) {
            Ok(p) => p.per_face,
            Err(e) => {
                println!("{name}\terror: {e}");
                continue;
            }
        };
        let sampled = quadrature(&land, n);
        let (face, diff) = exact
            .iter()
            .zip(&sampled)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (f, d)| if d > best.1 { (f, d) } else { best },
            );
        let p = exact[face];
        let noise = (p * (1.0 - p) / n as f64).sqrt();
        println!(
            "{name}\t{diff:.2e}\tface {face}\tgauss map {p:.6}\tquadrature {:.6}\tnoise {noise:.1e}",
            sampled[face]
        );
        results.push((diff, name.to_string()));
    }
    results.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("\nlargest differences ({} meshes, N = {n}):", results.len());
    for (d, name) in results.iter().take(10) {
        println!("{d:.2e}\t{name}");
    }
}

/// Share of a Fibonacci lattice of `n` down directions resting on each face.
fn quadrature(land: &Landscape, n: usize) -> Vec<f64> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let rests: Vec<Option<usize>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let d = Vector3::new(r * phi.cos(), r * phi.sin(), z);
            match land.descend(Start::Direction(d)).rest {
                Rest::Face { face } => Some(face.0),
                _ => None,
            }
        })
        .collect();
    let mut per_face = vec![0.0; land.hull.faces.len()];
    for f in rests.into_iter().flatten() {
        per_face[f] += 1.0 / n as f64;
    }
    per_face
}
