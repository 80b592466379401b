//! Every mesh of `../shared/datasets/real` (393 real parts made outside this project, listed in its
//! MANIFEST.csv) goes through the whole analysis without a panic or an error, and its results obey
//! the invariants that hold for any part. Skipped, with a notice, where the folder is absent.

use std::path::{Path, PathBuf};

use sensorless::analysis::analyze;
use sensorless::part::{Part, PartOptions};
use sensorless::pose::Stability;

fn real_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real");
    dir.join("MANIFEST.csv").exists().then_some(dir)
}

fn manifest_paths(dir: &Path) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.csv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| dir.join(l.split(',').next().unwrap()))
        .collect()
}

#[test]
fn every_real_mesh_is_analysed() {
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real not found");
        return;
    };
    let paths = manifest_paths(&dir);
    assert_eq!(paths.len(), 393, "MANIFEST.csv lists 393 meshes");
    let mut failures = Vec::new();
    for p in &paths {
        let part = match Part::load(p, &PartOptions::default()) {
            Ok(part) => part,
            Err(e) => {
                failures.push(format!("{}: {e}", p.display()));
                continue;
            }
        };
        let land = part.landscape();
        // A convex body always has a stable face (the minimum of the centre-of-mass height).
        let stable = land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
            .count();
        if stable == 0 {
            failures.push(format!("{}: no stable face", p.display()));
        }
        // The hull contains every mesh vertex.
        let slack = 1e-9 * part.hull.diagonal;
        if !part
            .mesh
            .vertices
            .iter()
            .all(|v| part.hull.contains(v, slack))
        {
            failures.push(format!("{}: hull misses a mesh vertex", p.display()));
        }
        let a = analyze(&part);
        if a.stable_poses.is_empty() {
            failures.push(format!("{}: no stable pose reported", p.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
