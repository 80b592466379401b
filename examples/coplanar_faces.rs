//! Diagnostic: adjacent hull faces that the merge tolerances call one plane.
//!
//! For every mesh of a dataset folder, builds the part's hull with the default tolerances and
//! lists the pairs of faces that share an edge, have normals within `coplanar_angle` of each other
//! and have every vertex within `coplanar_distance × diagonal` of the other face's plane — faces
//! that face merging should have made one (the check is `tests/common/mod.rs`'s
//! `coplanar_neighbours`, shared with `tests/real_meshes.rs`).
//!
//! Usage: `cargo run --release --example coplanar_faces [-- DIR]`, with DIR a folder holding a
//! `MANIFEST.csv` (first column: paths relative to DIR), by default `../shared/datasets/real` next
//! to the crate. Prints one line per affected mesh (pairs, the largest angle and offset among
//! them, hull faces) and a summary; exits 0 either way.

use std::path::{Path, PathBuf};

use sensorless::part::{Part, PartOptions};

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real"));
    let Ok(manifest) = std::fs::read_to_string(dir.join("MANIFEST.csv")) else {
        println!("skipped: no MANIFEST.csv in {}", dir.display());
        return;
    };
    let options = PartOptions::default();
    let (mut meshes, mut affected, mut pairs_total, mut failed) = (0, 0, 0, 0);
    for name in manifest
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').next().unwrap_or_default())
    {
        let part = match Part::load(&dir.join(name), &options) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("{name}: {e}");
                failed += 1;
                continue;
            }
        };
        meshes += 1;
        let pairs = common::coplanar_neighbours(&part.hull, &options.tolerances);
        if pairs.is_empty() {
            continue;
        }
        affected += 1;
        pairs_total += pairs.len();
        let angle = pairs.iter().map(|p| p.angle).fold(0.0, f64::max);
        let offset = pairs.iter().map(|p| p.offset).fold(0.0, f64::max);
        let list: Vec<String> = pairs
            .iter()
            .map(|p| format!("{}-{}", p.a.0, p.b.0))
            .collect();
        println!(
            "{name}: {} coplanar neighbour pairs (max angle {angle:.2e} rad, max offset {offset:.2e} × diagonal; {} hull faces): {}",
            pairs.len(),
            part.hull.faces.len(),
            list.join(" ")
        );
    }
    println!(
        "{affected} of {meshes} meshes have adjacent coplanar hull faces, {pairs_total} pairs in all ({failed} meshes failed to load)"
    );
}
