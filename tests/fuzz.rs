//! A seeded fuzz harness over the mesh readers and the part's geometric stages (issue 20, item 4):
//! valid seed files of every format (binary and ASCII STL, OBJ, OFF, ASCII and binary PLY, and
//! the PLY files of `tests/data`) are mutated with a fixed-seed generator (bytes flipped,
//! replaced, inserted and deleted, runs duplicated, the file cut short, numbers rewritten), and
//! every mutant is read and, when it reads, taken through mass properties and the hull.
//!
//! A mutant may be accepted or refused; it must never panic or hang, and a refusal must be an
//! error of a known kind whose message names the file. Each case runs on its own thread with a
//! time limit, so a hang fails the test (with the mutant kept for a rerun) instead of stalling
//! the suite. Runs on the stable toolchain with no fuzzing engine: the generator and the seed
//! list make it reproducible, and the mutant count keeps it to seconds; a wall-clock cap
//! ([`BUDGET`]) stops it early on a slow machine (it bounds the run, it asserts nothing).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorless::mesh::{
    read_mesh, write_obj, write_off, write_ply, write_stl_ascii, write_stl_binary, PlyEncoding,
    UnitsChoice,
};
use sensorless::part::{Part, PartOptions};
use sensorless::shapes::{box_, prism, random_convex, wedge};
use sensorless::Tolerances;

/// Mutants per seed file.
const MUTANTS: usize = 400;

/// The harness's wall-clock cap.
const BUDGET: Duration = Duration::from_secs(40);

/// How long one case may take before it counts as a hang.
const HANG: Duration = Duration::from_secs(20);

/// The kinds a mesh or part error may have (`MeshError::kind`, `PartError::kind`, hull errors).
const KINDS: &[&str] = &[
    "io",
    "not_a_file",
    "unknown_format",
    "parse",
    "index_out_of_range",
    "truncated",
    "non_finite",
    "too_large",
    "empty",
    "out_of_range",
    "too_few_points",
    "coplanar",
    "open_mesh",
    "non_manifold",
    "inconsistent_orientation",
    "zero_volume",
    "mass",
    "com_outside_hull",
    "overlapping_shells",
    "flat_hull",
    "hull_failed",
    "hull_merge",
    "hull_not_convex",
];

/// The seed files: (name with its extension, bytes).
fn seeds() -> Vec<(String, Vec<u8>)> {
    let shapes = [
        box_(1.0, 2.0, 3.0).unwrap(),
        prism(6, 1.0, 0.5).unwrap(),
        wedge(2.0, 1.0, 1.0).unwrap(),
        random_convex(7, 12).unwrap(),
    ];
    let mut out = Vec::new();
    for (k, s) in shapes.iter().enumerate() {
        let (v, t) = (&s.vertices, &s.triangles);
        let mut files: Vec<(&str, Vec<u8>)> = Vec::new();
        let mut b = Vec::new();
        write_stl_binary(v, t, "seed", &mut b).unwrap();
        files.push(("stl", b));
        let mut b = Vec::new();
        write_stl_ascii(v, t, "seed", &mut b).unwrap();
        files.push(("stl", b));
        let mut b = Vec::new();
        write_obj(v, t, "seed", &mut b).unwrap();
        files.push(("obj", b));
        let mut b = Vec::new();
        write_off(v, t, "seed", &mut b).unwrap();
        files.push(("off", b));
        let mut b = Vec::new();
        write_ply(v, t, "seed", PlyEncoding::Ascii, &mut b).unwrap();
        files.push(("ply", b));
        let mut b = Vec::new();
        write_ply(v, t, "seed", PlyEncoding::BinaryLittleEndian, &mut b).unwrap();
        files.push(("ply", b));
        for (j, (ext, bytes)) in files.into_iter().enumerate() {
            out.push((format!("seed{k}_{j}.{ext}"), bytes));
        }
    }
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for name in ["cube_big_endian.ply", "cube_little_endian.ply"] {
        out.push((name.to_string(), std::fs::read(data.join(name)).unwrap()));
    }
    out
}

/// One mutation of `bytes`, chosen and placed by `rng`.
fn mutate(rng: &mut ChaCha8Rng, bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let rounds = rng.random_range(1..=4);
    for _ in 0..rounds {
        let n = b.len().max(1);
        let at = rng.random_range(0..n);
        match rng.random_range(0..8) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] ^= 1 << rng.random_range(0..8);
            }
            1 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = rng.random();
            }
            2 => b.insert(at.min(b.len()), rng.random()),
            3 if !b.is_empty() => {
                let end = (at + rng.random_range(1..64)).min(b.len());
                b.drain(at.min(b.len())..end);
            }
            4 if !b.is_empty() => {
                let start = at.min(b.len() - 1);
                let end = (start + rng.random_range(1..256)).min(b.len());
                let run = b[start..end].to_vec();
                let to = rng.random_range(0..=b.len());
                b.splice(to..to, run);
            }
            5 => b.truncate(at),
            6 => {
                // A number rewritten: the digits after `at` replaced by an extreme value.
                let extreme: &[u8] = match rng.random_range(0..6) {
                    0 => b"1e308",
                    1 => b"-1e-320",
                    2 => b"nan",
                    3 => b"4294967295",
                    4 => b"-1",
                    _ => b"0",
                };
                let start = at.min(b.len());
                let end = b[start..]
                    .iter()
                    .position(|c| !(c.is_ascii_digit() || *c == b'.' || *c == b'-'))
                    .map_or(b.len(), |p| start + p);
                b.splice(start..end, extreme.iter().copied());
            }
            _ if b.len() >= 4 => {
                // A 32-bit field (a binary count or index) set to an extreme.
                let start = at.min(b.len() - 4);
                let v: u32 = [0, 1, u32::MAX, 1 << 31, rng.random()][rng.random_range(0..5)];
                b[start..start + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ => {}
        }
    }
    b
}

/// What reading and loading one file came to: `Ok` or the error's kind and message.
fn load(path: &Path) -> Result<(), (String, String)> {
    let tol = Tolerances::default();
    let mesh = read_mesh(path, UnitsChoice::default(), &tol)
        .map_err(|e| (e.kind().to_string(), e.to_string()))?;
    Part::from_mesh(mesh, &PartOptions::default())
        .map(|_| ())
        .map_err(|e| (e.kind().to_string(), e.to_string()))
}

#[test]
fn mutated_meshes_of_every_format_are_read_or_refused_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let (mut cases, mut accepted) = (0, 0);
    let mut kinds: std::collections::BTreeMap<String, usize> = Default::default();
    'seeds: for (name, bytes) in seeds() {
        // Every seed itself reads: the mutants start from valid files.
        let path = dir.path().join(&name);
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(load(&path), Ok(()), "seed {name}");
        for m in 0..MUTANTS {
            if started.elapsed() > BUDGET {
                break 'seeds;
            }
            let mutant = mutate(&mut rng, &bytes);
            let path: PathBuf = dir.path().join(format!("m{m}_{name}"));
            std::fs::write(&path, &mutant).unwrap();
            let (tx, rx) = mpsc::channel();
            let p = path.clone();
            std::thread::spawn(move || {
                let r = std::panic::catch_unwind(|| load(&p));
                let _ = tx.send(r);
            });
            // A failing mutant is kept outside the temporary directory for a rerun.
            let keep = |what: &str| -> ! {
                let kept = std::env::temp_dir().join(format!("sensorless-fuzz-m{m}_{name}"));
                std::fs::copy(&path, &kept).unwrap();
                panic!("reading a mutant {what}; kept as {}", kept.display());
            };
            let outcome = match rx.recv_timeout(HANG) {
                Ok(Ok(outcome)) => outcome,
                Ok(Err(_)) => keep("panicked"),
                Err(_) => keep("hung"),
            };
            cases += 1;
            match outcome {
                Ok(()) => accepted += 1,
                Err((kind, message)) => {
                    assert!(KINDS.contains(&kind.as_str()), "{kind}: {message}");
                    assert!(
                        message.contains(&path.display().to_string()),
                        "{kind}: {message}"
                    );
                    *kinds.entry(kind).or_default() += 1;
                }
            }
            std::fs::remove_file(&path).unwrap();
        }
    }
    // The mutations reach both outcomes: some mutants still read, most are refused.
    assert!(cases >= 100, "only {cases} cases within the budget");
    assert!(accepted > 0 && accepted < cases, "{accepted} of {cases}");
    eprintln!("{cases} mutants: {accepted} read, refused by kind {kinds:?}");
}
