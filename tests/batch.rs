//! Batch classification: determinism across thread counts, resume after a kill, shards and merge,
//! and that every failing part becomes its own row while the others succeed.
//!
//! Fixtures are written into temporary folders: boxes and tetrahedra (exact closed solids with few
//! faces, so that the growing analysis stays fast on them), a fine UV sphere (a mesh slow enough to
//! overrun a 1 ms limit), and broken entries.

use std::fs;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;
use std::time::Duration;

use nalgebra::Point3;
use serde_json::Value;

use sensorless::batch::{
    default_analyzer, run_batch, run_batch_with, Analyzer, BatchError, BatchOptions, JsonlWriter,
    OpenMode, Row, Shard, Status,
};
use sensorless::mesh::write_obj;

const BIN: &str = env!("CARGO_BIN_EXE_sensorless");

fn write_mesh(path: &Path, vertices: &[Point3<f64>], triangles: &[[u32; 3]]) {
    let mut w = std::io::BufWriter::new(fs::File::create(path).unwrap());
    write_obj(vertices, triangles, "batch test fixture", &mut w).unwrap();
}

/// An `a × b × c` box with a corner at the origin, triangles counter-clockwise from outside.
fn write_box(path: &Path, a: f64, b: f64, c: f64) {
    // Vertex i has x = a·bit0, y = b·bit1, z = c·bit2.
    let v: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                a * f64::from(i & 1),
                b * f64::from((i >> 1) & 1),
                c * f64::from((i >> 2) & 1),
            )
        })
        .collect();
    let t = [
        [0, 2, 3],
        [0, 3, 1], // z = 0
        [4, 5, 7],
        [4, 7, 6], // z = c
        [0, 1, 5],
        [0, 5, 4], // y = 0
        [2, 6, 7],
        [2, 7, 3], // y = b
        [0, 4, 6],
        [0, 6, 2], // x = 0
        [1, 3, 7],
        [1, 7, 5], // x = a
    ];
    write_mesh(path, &v, &t);
}

fn write_tetrahedron(path: &Path, s: f64) {
    let v = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(s, 0.0, 0.0),
        Point3::new(0.0, s, 0.0),
        Point3::new(0.0, 0.0, s),
    ];
    write_mesh(path, &v, &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
}

/// A UV sphere of `rings × segments` quads (triangulated), outward.
fn write_sphere(path: &Path, rings: u32, segments: u32) {
    let mut v = vec![Point3::new(0.0, 0.0, 10.0)];
    for i in 1..rings {
        let theta = std::f64::consts::PI * f64::from(i) / f64::from(rings);
        for j in 0..segments {
            let phi = std::f64::consts::TAU * f64::from(j) / f64::from(segments);
            v.push(Point3::new(
                10.0 * theta.sin() * phi.cos(),
                10.0 * theta.sin() * phi.sin(),
                10.0 * theta.cos(),
            ));
        }
    }
    let south = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, -10.0));
    let ring = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    let mut t = Vec::new();
    for j in 0..segments {
        t.push([0, ring(1, j), ring(1, j + 1)]);
        t.push([ring(rings - 1, j), south, ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            t.push([a, c, d]);
            t.push([a, d, b]);
        }
    }
    write_mesh(path, &v, &t);
}

/// A binary STL whose header promises 12 triangles but that holds 2.
fn write_truncated_stl(path: &Path) {
    let mut data = vec![b' '; 80];
    data.extend_from_slice(&12u32.to_le_bytes());
    data.extend(std::iter::repeat_n(0u8, 2 * 50));
    fs::write(path, data).unwrap();
}

/// Seven valid parts in nested folders, with mixed-case extensions.
fn library(root: &Path) -> PathBuf {
    let lib = root.join("lib");
    fs::create_dir_all(lib.join("sub/deeper")).unwrap();
    write_box(&lib.join("cube.obj"), 10.0, 10.0, 10.0);
    write_box(&lib.join("box_123.OBJ"), 10.0, 20.0, 30.0);
    write_box(&lib.join("sub/plate.obj"), 40.0, 30.0, 2.0);
    write_box(&lib.join("sub/bar.Obj"), 5.0, 6.0, 50.0);
    write_tetrahedron(&lib.join("sub/deeper/tetra.obj"), 10.0);
    write_tetrahedron(&lib.join("sub/deeper/tetra_big.obj"), 25.0);
    write_box(&lib.join("slab.obj"), 10.0, 10.0, 1.0);
    // Not a mesh by name: ignored.
    fs::write(lib.join("notes.txt"), "not a part").unwrap();
    lib
}

fn run(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "sensorless {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The lines of a JSONL file with each row's `seconds` removed: the rest must be byte-identical
/// between runs.
fn without_timing(path: &Path) -> Vec<String> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|line| {
            let mut v: Value = serde_json::from_str(line).unwrap();
            let seconds = v.as_object_mut().unwrap().remove("seconds");
            assert!(seconds.is_some_and(|x| x.is_f64()), "no seconds in {line}");
            serde_json::to_string(&v).unwrap()
        })
        .collect()
}

/// The CSV lines without the last (`seconds`) column.
fn csv_without_timing(path: &Path) -> Vec<String> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

fn rows(path: &Path) -> Vec<Row> {
    sensorless::batch::read_rows(path).unwrap().rows
}

#[test]
fn one_and_two_threads_give_identical_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    let (j1, j2) = (tmp.path().join("j1.jsonl"), tmp.path().join("j2.jsonl"));
    let (c1, c2) = (tmp.path().join("j1.csv"), tmp.path().join("j2.csv"));
    run(&[
        "batch",
        s(&lib),
        "-o",
        s(&j1),
        "--csv",
        s(&c1),
        "--jobs",
        "1",
    ]);
    run(&[
        "batch",
        s(&lib),
        "-o",
        s(&j2),
        "--csv",
        s(&c2),
        "--jobs",
        "2",
    ]);

    let one = without_timing(&j1);
    assert_eq!(one.len(), 7, "every mesh-named file, and only those");
    assert_eq!(one, without_timing(&j2));
    assert_eq!(csv_without_timing(&c1), csv_without_timing(&c2));
    assert_eq!(fs::read_to_string(&c1).unwrap().lines().count(), 8);

    let rows = rows(&j1);
    let paths: Vec<&str> = rows.iter().map(|r| r.path.as_str()).collect();
    let mut sorted = paths.clone();
    sorted.sort();
    assert_eq!(paths, sorted, "rows are in path order");
    for r in &rows {
        assert_eq!(r.status, Status::Ok, "{}: {:?}", r.path, r.error);
        let a = r.analysis.as_ref().unwrap();
        // The row carries the analyze document of its own file.
        assert_eq!(
            a.pointer("/part/path").and_then(Value::as_str),
            Some(r.path.as_str())
        );
    }
    // A box rests stably on all six faces.
    let cube = rows.iter().find(|r| r.path.ends_with("cube.obj")).unwrap();
    assert_eq!(cube.findings.as_ref().unwrap().stable_poses, 6);
}

#[test]
fn resume_after_a_killed_run_loses_and_duplicates_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    let full = tmp.path().join("full.jsonl");
    run(&["batch", s(&lib), "-o", s(&full), "--jobs", "2"]);
    let text = fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.lines().collect();

    // A run killed while writing its fourth row: three whole lines and half of the fourth.
    let killed = tmp.path().join("killed.jsonl");
    let fourth = lines[3];
    let kept = format!(
        "{}\n{}\n{}\n{}",
        lines[0],
        lines[1],
        lines[2],
        &fourth[..fourth.len() / 2]
    );
    fs::write(&killed, &kept).unwrap();
    let csv = tmp.path().join("killed.csv");
    let out = run(&[
        "batch",
        s(&lib),
        "-o",
        s(&killed),
        "--csv",
        s(&csv),
        "--resume",
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("partial last line"), "{stderr}");
    assert_eq!(without_timing(&killed), without_timing(&full));
    // The kept rows are untouched, timing included.
    assert!(fs::read_to_string(&killed)
        .unwrap()
        .starts_with(&format!("{}\n{}\n{}\n", lines[0], lines[1], lines[2])));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["parts"], 7);
    assert_eq!(summary["skipped"], 3);
    assert_eq!(summary["ran"], 4);
    // The CSV lists the kept rows too.
    assert_eq!(fs::read_to_string(&csv).unwrap().lines().count(), 1 + 7);

    // Resuming a finished run analyses nothing and changes nothing.
    let before = fs::read(&killed).unwrap();
    let out = run(&["batch", s(&lib), "-o", s(&killed), "--resume", "--json"]);
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (summary["ran"].as_u64(), summary["parts"].as_u64()),
        (Some(0), Some(7))
    );
    assert_eq!(fs::read(&killed).unwrap(), before);
}

#[test]
fn merged_shards_equal_an_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    let full = tmp.path().join("full.jsonl");
    run(&["batch", s(&lib), "-o", s(&full), "--jobs", "1"]);
    let shards: Vec<PathBuf> = (0..3)
        .map(|k| {
            let out = tmp.path().join(format!("shard{k}.jsonl"));
            let spec = format!("{k}/3");
            run(&[
                "batch",
                s(&lib),
                "-o",
                s(&out),
                "--shard",
                &spec,
                "--jobs",
                "2",
            ]);
            out
        })
        .collect();
    // Every third part, 0-based: 7 parts split 3 + 2 + 2.
    let sizes: Vec<usize> = shards.iter().map(|p| rows(p).len()).collect();
    assert_eq!(sizes, [3, 2, 2]);
    let all = rows(&full);
    assert_eq!(rows(&shards[1])[0].path, all[1].path);

    let merged = tmp.path().join("merged.jsonl");
    // In reverse order, to show that merging sorts.
    let out = run(&[
        "merge",
        s(&merged),
        s(&shards[2]),
        s(&shards[1]),
        s(&shards[0]),
    ]);
    assert_eq!(without_timing(&merged), without_timing(&full));
    assert!(String::from_utf8_lossy(&out.stdout).contains("parts: 7"));

    // A shard given twice: its rows are kept once, with a warning.
    let again = tmp.path().join("again.jsonl");
    let out = run(&[
        "merge",
        s(&again),
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[2]),
        s(&shards[0]),
    ]);
    assert_eq!(without_timing(&again), without_timing(&full));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("present more than once").count(),
        3,
        "{stderr}"
    );
}

#[test]
fn bad_parts_become_rows_and_the_rest_succeed() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    fs::create_dir(lib.join("x.stl")).unwrap();
    std::os::unix::fs::symlink(lib.join("missing_target.obj"), lib.join("gone.obj")).unwrap();
    write_truncated_stl(&lib.join("sub/cut.stl"));
    fs::write(
        lib.join("sub/flat.off"),
        "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    )
    .unwrap();
    // A good part whose name needs quoting in the CSV.
    write_box(&lib.join("odd, \"name\".obj"), 3.0, 4.0, 5.0);

    let out_path = tmp.path().join("out.jsonl");
    let csv = tmp.path().join("out.csv");
    let out = run(&[
        "batch",
        s(&lib),
        "-o",
        s(&out_path),
        "--csv",
        s(&csv),
        "--json",
    ]);
    let rows = rows(&out_path);
    assert_eq!(rows.len(), 8 + 4);
    let row = |suffix: &str| rows.iter().find(|r| r.path.ends_with(suffix)).unwrap();
    // A folder named like a mesh is named as a folder; a dangling link cannot be read.
    for (bad, kind) in [("x.stl", "not_a_file"), ("gone.obj", "io")] {
        let r = row(bad);
        assert_eq!(r.status, Status::Error);
        assert_eq!(r.error.as_ref().unwrap().kind, kind, "{bad}: {:?}", r.error);
    }
    assert_eq!(row("cut.stl").error.as_ref().unwrap().kind, "truncated");
    assert_eq!(row("flat.off").status, Status::Error);
    let ok = rows.iter().filter(|r| r.status == Status::Ok).count();
    assert_eq!(ok, 8);

    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["status"]["ok"]["count"], 8);
    assert_eq!(summary["status"]["error"]["count"], 4);
    assert_eq!(summary["rejected"]["io"]["count"], 1);
    assert_eq!(summary["rejected"]["not_a_file"]["count"], 1);
    assert_eq!(summary["rejected"]["truncated"]["count"], 1);
    let fraction = summary["status"]["error"]["fraction"].as_f64().unwrap();
    assert!((fraction - 4.0 / 12.0).abs() < 1e-12);
    // Boxes 6 (six poses each), tetrahedra 2 (four each).
    assert_eq!(summary["stable_poses"]["6"], 6);
    assert_eq!(summary["stable_poses"]["4"], 2);
    let csv = fs::read_to_string(&csv).unwrap();
    assert!(
        csv.lines().any(|l| l.contains("cut.stl,error,truncated,")),
        "{csv}"
    );
    let odd = format!("\"{}\",ok,,6,", lib.join("odd, \"\"name\"\".obj").display());
    assert!(csv.lines().any(|l| l.starts_with(&odd)), "{odd} in {csv}");
}

#[test]
fn a_part_over_its_time_limit_is_a_timeout_row() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("big");
    fs::create_dir(&dir).unwrap();
    // 80 000 triangles: reading and welding alone take far more than 1 ms.
    write_sphere(&dir.join("ball.obj"), 200, 200);
    let out_path = tmp.path().join("out.jsonl");
    run(&[
        "batch",
        s(&dir),
        "-o",
        s(&out_path),
        "--timeout-per-part",
        "0.001",
    ]);
    let rows = rows(&out_path);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, Status::Timeout);
    let e = rows[0].error.as_ref().unwrap();
    assert_eq!(e.kind, "timeout");
    // It stopped by itself at the first checkpoint of loading (after reading the mesh), not
    // abandoned by the watchdog, whose rows name no stage.
    assert_eq!(
        e.stage,
        Some(sensorless::deadline::Stage::Load),
        "{}",
        e.message
    );
    assert!(rows[0].analysis.is_none());
}

/// The default analyzer, except that parts named `slow*` sleep and `boom*` panic.
fn sabotaged() -> Analyzer {
    let inner = default_analyzer();
    Arc::new(move |path, options, deadline| {
        let name = path.file_name().unwrap().to_str().unwrap();
        if name.starts_with("slow") {
            std::thread::sleep(Duration::from_secs(60));
        }
        if name.starts_with("boom") {
            panic!("injected failure in {name}");
        }
        inner(path, options, deadline)
    })
}

#[test]
fn a_panic_and_a_timeout_are_rows_among_successes() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    write_box(&lib.join("boom.obj"), 1.0, 2.0, 3.0);
    write_box(&lib.join("sub/slow.obj"), 1.0, 2.0, 3.0);
    let options = BatchOptions::new()
        .jobs(NonZeroUsize::new(2).unwrap())
        // Generous: the limit also covers the panic hook, which with RUST_BACKTRACE=1 symbolises a
        // backtrace and can take most of a second on a loaded machine.
        .timeout_per_part(Duration::from_secs(3));
    let mut rows: Vec<Row> = Vec::new();
    let summary =
        run_batch_with(std::slice::from_ref(&lib), &options, &mut rows, sabotaged()).unwrap();

    assert_eq!(rows.len(), 9);
    let row = |suffix: &str| rows.iter().find(|r| r.path.ends_with(suffix)).unwrap();
    let boom = row("boom.obj");
    assert_eq!(boom.status, Status::Panic);
    assert!(boom
        .error
        .as_ref()
        .unwrap()
        .message
        .contains("injected failure in boom.obj"));
    let slow = row("slow.obj");
    assert_eq!(slow.status, Status::Timeout);
    assert!(
        slow.seconds >= 3.0 && slow.seconds < 60.0,
        "{}",
        slow.seconds
    );
    assert_eq!(summary.status.ok.count, 7);
    assert_eq!(summary.status.panic.count, 1);
    assert_eq!(summary.status.timeout.count, 1);

    // The same without a time limit: the panic is caught on the pool thread itself.
    let mut rows: Vec<Row> = Vec::new();
    fs::remove_file(lib.join("sub/slow.obj")).unwrap();
    let options = BatchOptions::new().jobs(NonZeroUsize::new(1).unwrap());
    run_batch_with(&[lib], &options, &mut rows, sabotaged()).unwrap();
    assert_eq!(rows.iter().filter(|r| r.status == Status::Panic).count(), 1);
    assert_eq!(rows.iter().filter(|r| r.status == Status::Ok).count(), 7);
}

#[test]
fn the_library_api_and_the_binary_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    let cli = tmp.path().join("cli.jsonl");
    run(&["batch", s(&lib), "-o", s(&cli)]);
    let api = tmp.path().join("api.jsonl");
    let (mut writer, previous) = JsonlWriter::open(&api, OpenMode::New).unwrap();
    assert!(previous.rows.is_empty());
    let summary = run_batch(&[lib], &BatchOptions::new(), &mut writer).unwrap();
    drop(writer);
    assert_eq!(summary.parts, 7);
    assert_eq!(summary.ran, 7);
    assert_eq!(without_timing(&api), without_timing(&cli));
}

#[test]
fn run_level_failures_are_errors_not_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    assert!(matches!(
        "3/3".parse::<Shard>(),
        Err(BatchError::BadShard { .. })
    ));
    assert!(matches!(
        "1/0".parse::<Shard>(),
        Err(BatchError::BadShard { .. })
    ));
    assert!(matches!(
        "x".parse::<Shard>(),
        Err(BatchError::BadShard { .. })
    ));
    assert_eq!("2/3".parse::<Shard>().unwrap(), Shard::new(2, 3).unwrap());

    // An output that exists is refused unless resumed or overwritten.
    let out = tmp.path().join("out.jsonl");
    fs::write(&out, "precious\n").unwrap();
    let refused = Command::new(BIN)
        .args(["batch", s(&lib), "-o", s(&out)])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert_eq!(fs::read_to_string(&out).unwrap(), "precious\n");
    // Resuming a file that is not a results file is refused too, naming the line.
    let corrupt = Command::new(BIN)
        .args(["batch", s(&lib), "-o", s(&out), "--resume"])
        .output()
        .unwrap();
    assert_eq!(corrupt.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&corrupt.stderr).contains("line 1"));
    run(&["batch", s(&lib), "-o", s(&out), "--overwrite"]);
    assert_eq!(rows(&out).len(), 7);

    // An output in a missing folder.
    let mut sink: Vec<Row> = Vec::new();
    let missing = tmp.path().join("no/such/dir/out.jsonl");
    assert!(matches!(
        JsonlWriter::open(&missing, OpenMode::New),
        Err(BatchError::Output { .. })
    ));
    // A missing input folder.
    let e = run_batch(&[tmp.path().join("nope")], &BatchOptions::new(), &mut sink).unwrap_err();
    assert!(matches!(e, BatchError::Input { .. }), "{e}");
    for bad in [
        &["--shard", "5/2"][..],
        &["--jobs", "0"],
        &["--timeout-per-part", "0"],
    ] {
        let mut args = vec!["batch", s(&lib), "-o", s(&out), "--overwrite"];
        args.extend_from_slice(bad);
        let r = Command::new(BIN).args(&args).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn a_part_stops_at_its_deadline_and_its_row_names_the_stage() {
    // The paper's hexahedron: without a work limit its plan search runs out of the 10 s budget
    // of `analyze`, so a 1 s limit stops it inside the plan stage, well before the watchdog's
    // grace runs out.
    let part = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/paper/hexahedron.obj");
    let mut options = BatchOptions::new()
        .jobs(NonZeroUsize::new(1).unwrap())
        .timeout_per_part(Duration::from_secs(1));
    options.analyze.plan.budget_work = None;
    let mut rows: Vec<Row> = Vec::new();
    run_batch(&[part], &options, &mut rows).unwrap();
    assert_eq!(rows.len(), 1);
    let row = &rows[0];
    assert_eq!(row.status, Status::Timeout);
    let e = row.error.as_ref().unwrap();
    assert_eq!(e.kind, "timeout");
    assert_eq!(
        e.stage,
        Some(sensorless::deadline::Stage::Plan),
        "{}",
        e.message
    );
    assert!(e.message.contains("stage plan"), "{}", e.message);
    // A stage is named only when the part stopped by itself: the watchdog's rows have none.
    assert!(row.seconds >= 1.0 && row.seconds < 30.0, "{}", row.seconds);
}

/// Runs the binary and returns its output whether or not it succeeded.
fn run_any(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

#[test]
fn a_second_writer_of_one_output_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rows.jsonl");
    let (first, _) = JsonlWriter::open(&out, OpenMode::New).unwrap();
    // In this process and in another: both are refused while the first writer lives.
    let second = JsonlWriter::open(&out, OpenMode::Resume);
    assert!(
        matches!(second, Err(BatchError::OutputLocked { .. })),
        "{second:?}"
    );
    let lib = library(tmp.path());
    let other = run_any(&["batch", s(&lib), "-o", s(&out), "--overwrite"]);
    assert!(!other.status.success());
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(
        stderr.contains("being written by another batch"),
        "{stderr}"
    );
    drop(first);
    run(&["batch", s(&lib), "-o", s(&out), "--overwrite"]);
    assert_eq!(rows(&out).len(), 7);
}

#[test]
fn resume_matches_parts_by_canonical_path_content_and_options() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    let out = tmp.path().join("rows.jsonl");
    run(&["batch", s(&lib), "-o", s(&out)]);
    let before = without_timing(&out);
    assert!(rows(&out)
        .iter()
        .all(|r| r.content.is_some() && r.options.is_some()));

    // `batch INPUT -o out --resume --json EXTRA…`: its summary.
    let resume = |input: &str, extra: &[&str]| -> Value {
        let mut args = vec!["batch", input, "-o", s(&out), "--resume", "--json"];
        args.extend_from_slice(extra);
        serde_json::from_slice(&run(&args).stdout).unwrap()
    };

    // The same library by another path string: nothing is analysed again.
    let summary = resume(&pathdiff(&lib), &[]);
    assert_eq!(
        (&summary["ran"], &summary["skipped"]),
        (&0.into(), &7.into())
    );
    assert_eq!(without_timing(&out), before);

    // A duplicated row and a row of a part not in the input are dropped from the file.
    let text = fs::read_to_string(&out).unwrap();
    let first = text.lines().next().unwrap().to_string();
    let mut stranger: Value = serde_json::from_str(&first).unwrap();
    stranger["path"] = Value::from(s(&lib.join("gone.obj")));
    let stranger = stranger.to_string();
    fs::write(&out, format!("{text}{first}\n{stranger}\n")).unwrap();
    let summary = resume(s(&lib), &[]);
    assert_eq!(summary["resume"]["duplicates"], 1);
    assert_eq!(summary["resume"]["not_in_input"], 1);
    assert_eq!(summary["parts"], 7);
    assert_eq!(without_timing(&out), before);

    // A part whose file changed is analysed again.
    write_box(&lib.join("slab.obj"), 10.0, 10.0, 2.0);
    let summary = resume(s(&lib), &[]);
    assert_eq!(
        (&summary["ran"], &summary["resume"]["changed"]),
        (&1.into(), &1.into())
    );
    assert_eq!(rows(&out).len(), 7);

    // Other options: refused, or analysed again with --recompute.
    let refused = run_any(&[
        "batch",
        s(&lib),
        "-o",
        s(&out),
        "--resume",
        "--max-tilt",
        "60",
    ]);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("other options"), "{stderr}");
    assert_eq!(rows(&out).len(), 7, "a refused resume changes nothing");
    let summary = resume(s(&lib), &["--max-tilt", "60", "--recompute"]);
    assert_eq!(
        (&summary["ran"], &summary["resume"]["recomputed"]),
        (&7.into(), &7.into())
    );
    let rows = rows(&out);
    assert_eq!(rows.len(), 7);
    let options: std::collections::HashSet<_> = rows.iter().map(|r| r.options.clone()).collect();
    assert_eq!(options.len(), 1, "one set of options in the file");
}

/// `path` relative to the current directory, through `..` as needed.
fn pathdiff(path: &Path) -> String {
    let cwd = std::env::current_dir().unwrap();
    let up = cwd.components().count() - 1;
    let mut s = "../".repeat(up);
    s.push_str(path.strip_prefix("/").unwrap().to_str().unwrap());
    s
}

/// A folder `lib` in `dir` holding a 1×2×3 box, `box.obj`.
fn library_with_a_box(dir: &Path) -> PathBuf {
    let lib = dir.join("lib");
    fs::create_dir(&lib).unwrap();
    write_box(&lib.join("box.obj"), 1.0, 2.0, 3.0);
    lib
}

/// `batch --simulate N` runs every part's verified plan in the simulator: each row carries its
/// success rate and the summary counts them (a 1×2×3 box's plan, whose pushes keep far from every
/// breakpoint, succeeds in every trial; `tests/simulation.rs` checks the simulator itself).
#[test]
fn batch_simulate_adds_a_success_rate_to_every_row_and_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library_with_a_box(tmp.path());
    write_box(&lib.join("slab.obj"), 10.0, 10.0, 1.0);
    let out = tmp.path().join("out.jsonl");
    let summary = run(&["batch", s(&lib), "-o", s(&out), "--simulate", "8", "--json"]);
    let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
    let mut shares = Vec::new();
    let (mut failed_trials, mut diverged) = (Vec::new(), Vec::new());
    for line in fs::read_to_string(&out).unwrap().lines() {
        let row: Value = serde_json::from_str(line).unwrap();
        let sim = &row["analysis"]["simulation"];
        assert_eq!(sim["settings"]["trials"], 8, "{}", row["path"]);
        assert_eq!(sim["trials"], 8);
        assert_eq!(
            sim["success"]["count"],
            8 - sim["failed_trials"].as_array().unwrap().len()
        );
        let share = sim["success"]["share"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&share));
        if row["path"].as_str().unwrap().ends_with("box.obj") {
            assert_eq!(share, 1.0);
        }
        shares.push(share);
        failed_trials.push(sim["failed_trials"].as_array().unwrap().len() as u64);
        diverged.extend(
            sim["diverged_at_step"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_u64().unwrap()),
        );
    }
    assert_eq!(shares.len(), 2);
    let sim = &summary["simulation"];
    assert_eq!(sim["parts"], 2);
    let at_99 = shares.iter().filter(|&&x| x >= 0.99).count();
    assert_eq!(sim["at_least_99_percent"]["count"], at_99);
    assert_eq!(sim["trials"], 16);
    // Every failed trial has one cause, and every trial that left the prediction one first step.
    let total = |v: &Value| -> u64 {
        v.as_object()
            .unwrap()
            .values()
            .map(|n| n.as_u64().unwrap())
            .sum()
    };
    let failed: u64 = failed_trials.iter().sum();
    assert_eq!(total(&sim["failures"]), failed);
    assert_eq!(
        total(&sim["first_divergence"]),
        diverged.iter().sum::<u64>()
    );
    // `analyze --simulate N` shows the same run in its plain-language view.
    let human = run(&["analyze", s(&lib.join("box.obj")), "--simulate", "4"]);
    let human = String::from_utf8(human.stdout).unwrap();
    assert!(
        human.contains("the plan in the rigid-body simulator:")
            && human.contains("success: 4 of 4 (100.0%"),
        "{human}"
    );
    // Without the flag neither rows nor summary mention the simulator.
    let plain = tmp.path().join("plain.jsonl");
    let summary = run(&["batch", s(&lib), "-o", s(&plain), "--json"]);
    let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
    assert!(summary.get("simulation").is_none());
    assert!(!fs::read_to_string(&plain)
        .unwrap()
        .contains("\"simulation\""));
}

/// The summary counts the found plans whose pushes never lift the part (a box) and gives the
/// lift friction of the others from their rows (`random_007`, whose plan pushes faces with
/// neighbours a few degrees above the table, on a table without friction); on the default table
/// (friction 0.4) the initial push lifts `random_007`, which the summary counts apart.
#[test]
fn the_summary_counts_plans_by_their_lift_friction() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library_with_a_box(tmp.path());
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/random_007.obj");
    fs::copy(bundled, lib.join("random_007.obj")).unwrap();
    let out = tmp.path().join("out.jsonl");
    let rows = |out: &Path| -> Vec<Value> {
        fs::read_to_string(out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let summary = run(&[
        "batch",
        s(&lib),
        "-o",
        s(&out),
        "--json",
        "--table-friction",
        "0",
    ]);
    let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
    let mut lifts = Vec::new();
    for row in rows(&out) {
        assert_eq!(
            row["analysis"]["plan"]["status"], "found",
            "{}",
            row["path"]
        );
        lifts.push(row["analysis"]["plan"]["lift"]["friction"].as_f64());
    }
    lifts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(lifts[0], None, "the box never lifts");
    let friction = lifts[1].expect("random_007 lifts");
    assert_eq!(summary["lift"]["never_lifts"]["count"], 1);
    assert_eq!(summary["lift"]["friction"]["n"], 1);
    assert_eq!(
        summary["lift"]["friction"]["median"].as_f64(),
        Some(friction)
    );
    assert_eq!(summary["lift"]["initial_push_lifts"]["count"], 0);

    let out = tmp.path().join("default.jsonl");
    let summary = run(&["batch", s(&lib), "-o", s(&out), "--json"]);
    let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
    let lifted: Vec<f64> = rows(&out)
        .iter()
        .filter_map(|r| r["analysis"]["plan"]["initial_lift"]["friction"].as_f64())
        .collect();
    assert_eq!(lifted.len(), 1, "random_007's initial push lifts it");
    assert!(lifted[0] <= 0.4 && lifted[0] <= friction);
    assert_eq!(summary["lift"]["initial_push_lifts"]["count"], 1);
    assert_eq!(
        summary["lift"]["initial_friction"]["median"].as_f64(),
        Some(lifted[0])
    );
    assert_eq!(summary["plan"]["not_orientable"]["count"], 1);
}

/// `batch --nearby`: the row of a part without a plan lists the nearby devices, the row of a part
/// with one an empty list, and the summary counts the parts a change orients, per setting
/// (`random_007` on a smoother table; `tests/nearby.rs` checks the devices themselves).
#[test]
fn batch_nearby_counts_the_parts_a_device_one_setting_away_orients() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library_with_a_box(tmp.path());
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/random_007.obj");
    fs::copy(bundled, lib.join("random_007.obj")).unwrap();
    let out = tmp.path().join("out.jsonl");
    let summary = run(&["batch", s(&lib), "-o", s(&out), "--json", "--nearby"]);
    let summary: Value = serde_json::from_slice(&summary.stdout).unwrap();
    let rows: Vec<Value> = fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let nearby = |name: &str| -> Vec<Value> {
        let row = rows
            .iter()
            .find(|r| r["path"].as_str().unwrap().ends_with(name))
            .unwrap();
        row["analysis"]["nearby"].as_array().unwrap().clone()
    };
    assert!(nearby("box.obj").is_empty());
    let devices = nearby("random_007.obj");
    let table = devices
        .iter()
        .find(|d| d["change"]["setting"] == "table_friction")
        .expect("a smoother table");
    assert_eq!(table["status"], "found");
    let n = &summary["nearby"];
    assert_eq!(n["tried"], 1);
    assert_eq!(n["oriented"]["count"], 1);
    assert_eq!(n["by_setting"]["table_friction"]["count"], 1);
    assert_eq!(n["by_setting"]["max_tilt"]["count"], 0);
    assert_eq!(n["by_setting"]["max_tilt"]["fraction"], 0.0);
}

/// Issue 20: a kill throws away no finished work. The first part in input order (`0_waits.obj`)
/// does not finish until every other part's row is on disk: with rows held back for input order
/// it would wait forever (here: until its 60 s patience runs out, and the test fails). A kill at
/// that moment would keep every finished row. At the end the rows, CSV included, are in input
/// order, equal to a one-thread run's.
#[test]
fn rows_are_written_as_their_parts_finish_and_left_in_input_order() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = library(tmp.path());
    write_box(&lib.join("0_waits.obj"), 3.0, 4.0, 5.0);
    let out = tmp.path().join("rows.jsonl");
    let csv = tmp.path().join("rows.csv");
    let inner = default_analyzer();
    let watched = out.clone();
    let saw_the_others = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let saw = saw_the_others.clone();
    let analyzer: Analyzer = Arc::new(move |path, options, deadline| {
        if path.file_name().is_some_and(|n| n == "0_waits.obj") {
            let started = std::time::Instant::now();
            while started.elapsed() < Duration::from_secs(60) {
                let lines = fs::read_to_string(&watched).map_or(0, |t| t.lines().count());
                if lines == 7 {
                    saw.store(true, std::sync::atomic::Ordering::SeqCst);
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        inner(path, options, deadline)
    });
    let options = BatchOptions::new().jobs(NonZeroUsize::new(2).unwrap());
    {
        let (writer, _) = JsonlWriter::open(&out, OpenMode::New).unwrap();
        let mut sink = (
            writer,
            Some(sensorless::batch::CsvWriter::create(&csv).unwrap()),
        );
        run_batch_with(std::slice::from_ref(&lib), &options, &mut sink, analyzer).unwrap();
    }
    assert!(
        saw_the_others.load(std::sync::atomic::Ordering::SeqCst),
        "the other parts' rows were not on disk while the first part ran"
    );
    let one = tmp.path().join("one.jsonl");
    let one_csv = tmp.path().join("one.csv");
    run(&[
        "batch",
        s(&lib),
        "-o",
        s(&one),
        "--csv",
        s(&one_csv),
        "-j",
        "1",
    ]);
    assert_eq!(without_timing(&out), without_timing(&one));
    let paths = |p: &Path| -> Vec<String> {
        fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect()
    };
    assert_eq!(paths(&csv), paths(&one_csv));
    assert!(paths(&csv)[1].ends_with("0_waits.obj"));
}

/// A row's findings are the analysis document's own values — read here by name, the one place
/// that reads the document so, against the findings taken from the typed analysis — and come
/// back unchanged from the row file. Two documents between them fill in every optional part.
#[test]
fn findings_are_the_analysis_documents_values_and_survive_the_row_file() {
    use sensorless::analysis::{analyze_with, AnalyzeOptions};
    use sensorless::batch::{Analyzed, Findings};
    use sensorless::output::json_name as name;
    use sensorless::part::{Part, PartOptions};
    use sensorless::simulation::ExecuteSettings;
    use sensorless::simulation::PhysicsSettings;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets");
    let mut options = AnalyzeOptions {
        pareto: true,
        nearby: true,
        ..AnalyzeOptions::default()
    };
    options.simulate = Some((
        PhysicsSettings::default(),
        ExecuteSettings::for_device(2, &options.plan.device),
    ));
    // A found plan with a margin and a lifting push; a part without a plan, with a partial one.
    let mut filled = [false; 4];
    for p in ["bundled/hexagonal_prism.obj", "real/ravens/kitting__14.obj"] {
        let path = root.join(p);
        let part = Part::load(&path, &PartOptions::default()).unwrap();
        let analysis = analyze_with(&part, &options);
        let Analyzed {
            document: d,
            findings,
        } = Analyzed::analysis(&path, &analysis).unwrap();
        let f = findings.unwrap();
        assert_eq!(f, Findings::of(&analysis));
        let at = |pointer: &str| {
            d.pointer(pointer)
                .unwrap_or_else(|| panic!("{p}: {pointer}"))
        };
        assert_eq!(
            f.stable_poses,
            at("/stable_poses").as_array().unwrap().len()
        );
        assert_eq!(Some(f.diagonal), at("/hull/diagonal").as_f64());
        let lemma = f.lemma.unwrap();
        assert_eq!(Some(lemma.condition_a), at("/lemma/condition_a").as_bool());
        assert_eq!(Some(lemma.condition_b), at("/lemma/condition_b").as_bool());
        assert_eq!(f.theorem, at("/theorem/holds").as_bool());
        let plan = f.plan.as_ref().unwrap();
        assert_eq!(name(&plan.status), at("/plan/status").as_str().unwrap());
        assert_eq!(name(&plan.goal), at("/plan/goal").as_str().unwrap());
        assert_eq!(Some(plan.verified), at("/plan/verified").as_bool());
        assert_eq!(Some(plan.shortest), at("/plan/shortest").as_bool());
        assert_eq!(plan.length.map(|n| n as u64), at("/plan/length").as_u64());
        assert_eq!(
            plan.paper_length.map(|n| n as u64),
            at("/plan/paper_length").as_u64()
        );
        assert_eq!(
            Some(plan.stable_faces as u64),
            at("/plan/stable_faces").as_u64()
        );
        let steps: Vec<String> = plan.steps.iter().map(name).collect();
        let doc_steps: Vec<&str> = at("/plan/steps")
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["action"].as_str().unwrap())
            .collect();
        assert_eq!(steps, doc_steps);
        assert_eq!(plan.lift_friction, at("/plan/lift")["friction"].as_f64());
        assert_eq!(
            plan.initial_lift_friction,
            at("/plan/initial_lift")["friction"].as_f64()
        );
        let margin = |key: &str| {
            d.pointer(&format!("/plan/margin/{key}"))
                .and_then(|v| v.as_f64())
        };
        assert_eq!(plan.margin_angle_deg, margin("angle_deg"));
        assert_eq!(plan.margin_com, margin("com"));
        filled[0] |= plan.margin_angle_deg.is_some() && plan.lift_friction.is_some();
        let partial = d
            .pointer("/plan/without_plan/partial")
            .filter(|v| !v.is_null());
        assert_eq!(plan.partial.is_some(), partial.is_some());
        if let (Some(pf), Some(pd)) = (plan.partial, partial) {
            assert_eq!(Some(pf.k as u64), pd["k"].as_u64());
            assert_eq!(Some(pf.fewest), pd["fewest"].as_bool());
            assert_eq!(Some(pf.verified), pd["verified"].as_bool());
            filled[1] = true;
        }
        let stability = f.stability.unwrap();
        assert_eq!(Some(stability.fragile), at("/stability/fragile").as_bool());
        assert_eq!(
            Some(stability.copies as u64),
            at("/stability/copies").as_u64()
        );
        let pareto = f.pareto.as_ref().unwrap();
        let doc_pareto = at("/pareto").as_array().unwrap();
        assert_eq!(pareto.len(), doc_pareto.len());
        for (a, b) in pareto.iter().zip(doc_pareto) {
            assert_eq!(Some(a.accuracy_deg), b["accuracy_deg"].as_f64());
            assert_eq!(name(&a.status), b["status"].as_str().unwrap());
            assert_eq!(Some(a.verified), b["verified"].as_bool());
        }
        let nearby = f.nearby.as_ref().unwrap();
        let doc_nearby = at("/nearby").as_array().unwrap();
        assert_eq!(nearby.len(), doc_nearby.len());
        for (a, b) in nearby.iter().zip(doc_nearby) {
            assert_eq!(name(&a.setting), b["change"]["setting"].as_str().unwrap());
            let orients = b["status"] == "found" && b["verified"] == true;
            assert_eq!(a.orients, orients);
        }
        filled[2] |= !nearby.is_empty();
        if let Some(sim) = &f.simulation {
            assert_eq!(Some(sim.trials as u64), at("/simulation/trials").as_u64());
            assert_eq!(Some(sim.success), at("/simulation/success/share").as_f64());
            let failures: Vec<(String, u64)> = sim
                .failures
                .iter()
                .map(|(k, n)| (name(k), *n as u64))
                .collect();
            let doc_failures: Vec<(String, u64)> = at("/simulation/failures")
                .as_array()
                .unwrap()
                .iter()
                .map(|p| (p[0].as_str().unwrap().to_string(), p[1].as_u64().unwrap()))
                .collect();
            assert_eq!(failures, doc_failures);
            let diverged: Vec<u64> = sim.diverged_at_step.iter().map(|&n| n as u64).collect();
            let doc_diverged: Vec<u64> = at("/simulation/diverged_at_step")
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_u64().unwrap())
                .collect();
            assert_eq!(diverged, doc_diverged);
            filled[3] = true;
        }
        // Through a row file and back.
        let row = Row {
            path: p.to_string(),
            status: Status::Ok,
            seconds: 0.0,
            analysis: Some(d.clone()),
            findings: Some(f.clone()),
            error: None,
            content: None,
            options: None,
        };
        let back: Row = serde_json::from_slice(&row.to_line()).unwrap();
        assert_eq!(back.findings, Some(f));
    }
    assert_eq!(
        filled, [true; 4],
        "margin and lift, partial plan, nearby, simulation"
    );
}

/// The summary counts the verified plans whose pushes the jaw's impact may tip over at the
/// device's jaw speed: at 1 scaled diagonal per second, the 1 × 2 × 3 box's (its least kick speed
/// on its 10 × 20 face, the centre of mass 15 high and 5 from the nearest edge, of a diagonal
/// 10 √14: 0.65) and not the cube's (side s: s/2 high and from every edge, diagonal s √3: 1.53).
#[test]
fn the_summary_counts_the_plans_whose_jaw_impact_may_tip_the_part() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["cube.obj", "box_1x2x3.obj"] {
        let from = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("datasets/bundled")
            .join(name);
        fs::copy(from, tmp.path().join(name)).unwrap();
    }
    let mut options = BatchOptions::new().jobs(NonZeroUsize::new(1).unwrap());
    options.analyze.plan.device = sensorless::device::Device::default().jaw_speed(1.0);
    options.analyze.stability_copies = 0;
    let mut rows: Vec<Row> = Vec::new();
    let summary = run_batch(&[tmp.path().to_path_buf()], &options, &mut rows).unwrap();
    assert_eq!(summary.kick.exceeded.count, 1);
    assert_eq!(summary.kick.exceeded.fraction, Some(0.5));
    let g = sensorless::device::GRAVITY;
    let by_hand = |d: f64, h: f64, diagonal: f64| (2.0 * g * (d.hypot(h) - h) / diagonal).sqrt();
    let box_kick = by_hand(5.0, 15.0, 10.0 * 14f64.sqrt());
    let cube_kick = by_hand(0.5, 0.5, 3f64.sqrt());
    assert!(box_kick < 1.0 && cube_kick > 1.0);
    let speed = summary.kick.speed.expect("two verified plans");
    assert!(
        (speed.min - box_kick).abs() < 1e-9,
        "{speed:?} against {box_kick}"
    );
    assert!(
        (speed.max - cube_kick).abs() < 1e-9,
        "{speed:?} against {cube_kick}"
    );
}
