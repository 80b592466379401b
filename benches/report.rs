//! The HTML review reports beyond the analysis: one part's report (the review document's α_T
//! sweep and storyboard, and the page) for a small and a large part, and a library report of 400
//! rows (the bundled parts' rows repeated under distinct paths).
//!
//! Run with `cargo bench -p sensorless-benches --bench report`; criterion prints the median of
//! each.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use sensorless::analysis::{analyze_with, review_document, AnalyzeOptions};
use sensorless::batch::{run_batch, BatchOptions, JsonlWriter, MergedRows, OpenMode, Row};
use sensorless::part::{Part, PartOptions};
use sensorless::report::{library_report, part_report, LibraryPart};

fn bench_part(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets");
    let mut group = c.benchmark_group("part_report");
    group.sample_size(20);
    for name in [
        "paper/hexahedron.obj",
        "bundled/l_bracket.obj",
        "real/trimesh_models/cylinder.stl",
        "real/robosuite/grippers__meshes__fourier_hands__L_index_intermediate_link.stl",
    ] {
        let path = root.join(name);
        let Ok(part) = Part::load(&path, &PartOptions::default()) else {
            continue;
        };
        let options = AnalyzeOptions::default();
        let analysis = analyze_with(&part, &options);
        group.bench_function(name, |b| {
            b.iter(|| {
                let doc = review_document(&part, &path, &options, analysis.clone(), None);
                black_box(part_report(&doc, &part.hull))
            })
        });
    }
    group.finish();
}

fn bench_library(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/bundled");
    let dir = std::env::temp_dir().join(format!("sensorless-bench-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("rows.jsonl");
    let (mut sink, _) = JsonlWriter::open(&out, OpenMode::Overwrite).unwrap();
    run_batch(&[root], &BatchOptions::new(), &mut sink).unwrap();
    drop(sink);
    let rows = MergedRows::read(std::slice::from_ref(&out)).unwrap();
    let base: Vec<Row> = rows.rows.clone();
    let many: Vec<Row> = (0..400)
        .map(|i| {
            let mut r = base[i % base.len()].clone();
            r.path = PathBuf::from(&r.path)
                .with_file_name(format!(
                    "copy{i}_{}",
                    Path::new(&r.path).file_name().unwrap().to_string_lossy()
                ))
                .display()
                .to_string();
            r
        })
        .collect();
    let summary = rows.summary();
    let parts: Vec<LibraryPart> = many
        .iter()
        .map(|row| LibraryPart { row, link: None })
        .collect();
    c.bench_function("library_report_400", |b| {
        b.iter(|| black_box(library_report("bench", &summary, &parts)))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench_part, bench_library);
criterion_main!(benches);
