//! Wall time per mesh of what issue 2 targets: load (read, weld, validate), mass properties and
//! hull, stable poses (every hull face in its table frame, classified), and both pose
//! estimators (solid angle, Gauss map) — not the Lemma, plans or margins.
//!
//! Usage: `cargo run --release --example pose_timing [-- DIR [--repeat N] [--min] [--csv FILE]]`
//! with DIR a folder holding a `MANIFEST.csv` (first column: paths relative to DIR), by default
//! `../shared/datasets/real` next to the crate; without one the tool says so and exits 0. Each
//! mesh is timed `N` times (default 3) in a row and the run with the median total is kept (with
//! `--min`, the fastest: on a loaded machine, the run least disturbed by other work); the summary
//! gives the median, the 90th percentile and the total over meshes, per stage and in all, and the
//! slowest meshes. `--csv` writes one row per mesh (seconds).
//!
//! Serial on purpose (one mesh at a time, one thread): the numbers are latencies per part.

use std::path::{Path, PathBuf};
use std::time::Instant;

use sensorless::mesh::read_mesh;
use sensorless::part::{Part, PartOptions};
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::solid_angle_probabilities;

const STAGES: [&str; 5] = ["read", "mass+hull", "poses", "solid angle", "Gauss map"];

fn main() {
    let mut args = std::env::args().skip(1);
    let mut dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real");
    let mut repeat = 3usize;
    let mut csv: Option<PathBuf> = None;
    let mut fastest = false;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeat" => repeat = args.next().and_then(|n| n.parse().ok()).unwrap_or(3).max(1),
            "--csv" => csv = args.next().map(PathBuf::from),
            "--min" => fastest = true,
            _ => dir = PathBuf::from(a),
        }
    }
    let Ok(manifest) = std::fs::read_to_string(dir.join("MANIFEST.csv")) else {
        println!("skipped: no MANIFEST.csv in {}", dir.display());
        return;
    };
    let paths: Vec<String> = manifest
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').next().unwrap_or_default().to_string())
        .collect();
    let options = PartOptions::default();
    let mut rows: Vec<(String, usize, [f64; 5])> = Vec::new();
    let mut failures = 0;
    for name in &paths {
        let path = dir.join(name);
        let mut runs: Vec<[f64; 5]> = Vec::with_capacity(repeat);
        let mut faces = 0;
        for _ in 0..repeat {
            match time_one(&path, &options) {
                Ok((t, f)) => {
                    runs.push(t);
                    faces = f;
                }
                Err(e) => {
                    eprintln!("{name}: {e}");
                    failures += 1;
                    break;
                }
            }
        }
        if runs.len() == repeat {
            // A whole run, so that its stages add up: the median or the fastest.
            runs.sort_by(|a, b| a.iter().sum::<f64>().total_cmp(&b.iter().sum::<f64>()));
            rows.push((
                name.clone(),
                faces,
                runs[if fastest { 0 } else { repeat / 2 }],
            ));
        }
    }
    println!(
        "{} meshes timed ({} failed), {} of {repeat} runs each, release build: {}",
        rows.len(),
        failures,
        if fastest { "fastest" } else { "median" },
        if cfg!(debug_assertions) {
            "NO (debug build: numbers are meaningless)"
        } else {
            "yes"
        }
    );
    println!(
        "{:<12} {:>11} {:>11} {:>11}",
        "stage", "median ms", "p90 ms", "total s"
    );
    for (s, name) in STAGES.iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| r.2[s]).collect();
        summary(name, &v);
    }
    let totals: Vec<f64> = rows.iter().map(|r| r.2.iter().sum()).collect();
    summary("all", &totals);
    let mut slow: Vec<&(String, usize, [f64; 5])> = rows.iter().collect();
    slow.sort_by(|a, b| b.2.iter().sum::<f64>().total_cmp(&a.2.iter().sum::<f64>()));
    println!("slowest:");
    for (name, faces, t) in slow.iter().take(5) {
        println!(
            "  {:>8.2} ms  {name} ({faces} hull faces; {})",
            1e3 * t.iter().sum::<f64>(),
            STAGES
                .iter()
                .zip(t)
                .map(|(s, x)| format!("{s} {:.2}", 1e3 * x))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(file) = csv {
        let mut out = String::from(
            "path,hull_faces,read_s,mass_hull_s,poses_s,solid_angle_s,gauss_map_s,total_s\n",
        );
        for (name, faces, t) in &rows {
            out += &format!(
                "{name},{faces},{},{},{},{},{},{}\n",
                t[0],
                t[1],
                t[2],
                t[3],
                t[4],
                t.iter().sum::<f64>()
            );
        }
        std::fs::write(&file, out).expect("write the CSV");
    }
}

/// Times the stages of one mesh; returns the seconds per stage and the number of hull faces.
fn time_one(path: &Path, options: &PartOptions) -> Result<([f64; 5], usize), String> {
    let t0 = Instant::now();
    let mesh = read_mesh(path, options.units, &options.tolerances).map_err(|e| e.to_string())?;
    let t1 = Instant::now();
    let part = Part::from_mesh(mesh, options).map_err(|e| e.to_string())?;
    let t2 = Instant::now();
    let land = part.landscape();
    let t3 = Instant::now();
    let sa = solid_angle_probabilities(&land).map_err(|e| e.to_string())?;
    let t4 = Instant::now();
    let gm = gauss_map_probabilities(&land).map_err(|e| e.to_string())?;
    let t5 = Instant::now();
    std::hint::black_box((sa, gm));
    let s = |a: Instant, b: Instant| (b - a).as_secs_f64();
    Ok((
        [s(t0, t1), s(t1, t2), s(t2, t3), s(t3, t4), s(t4, t5)],
        part.hull.faces.len(),
    ))
}

fn summary(name: &str, v: &[f64]) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| {
        if s.is_empty() {
            f64::NAN
        } else {
            s[((p * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
        }
    };
    println!(
        "{name:<12} {:>11.3} {:>11.3} {:>11.3}",
        1e3 * q(0.5),
        1e3 * q(0.9),
        s.iter().sum::<f64>()
    );
}
