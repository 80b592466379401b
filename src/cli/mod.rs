//! Command-line interface. Arguments are parsed in two stages, as ripgrep does: clap's raw
//! structures ([`args`]), then validated library objects ([`PartOptions`]) built once; each
//! command writes JSON (`--json`, schema in `docs/schema.md`) or a human view of the same data.
//!
//! Exit codes: 0 success, 1 a part was rejected (message on stderr; with `--json` an error document
//! on stdout), 2 usage error. `batch`, `merge` and `sweep` exit 0 when the run completes, whatever their
//! rows say (rejected parts are rows), and 2 on a run-level failure.

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use sensorless::analysis::{analyze_with, ErrorDocument};
use sensorless::batch::{
    read_rows, run_batch, run_batch_with, BatchSummary, CsvWriter, JsonlWriter, MergedRows,
    OpenMode,
};
use sensorless::part::Part;

mod args;
mod drop;
mod export;
mod graph;
mod margin;
mod plan;
mod plan2d;
mod report;
mod simulate;
mod sweep;

use args::{BatchArgs, Cli, Command, MergeArgs};

/// Parses arguments, runs the command, maps the outcome to an exit code.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Analyze(a) => {
            let (options, analyze) = a.options()?;
            let out = std::io::stdout();
            let mut out = out.lock();
            match Part::load(&a.part.path, &options).map(|p| analyze_with(&p, &analyze)) {
                Ok(analysis) => {
                    if a.json {
                        serde_json::to_writer_pretty(&mut out, &analysis)?;
                        writeln!(out)?;
                    } else {
                        write!(out, "{}", sensorless::report::render_analysis(&analysis))?;
                    }
                    Ok(ExitCode::SUCCESS)
                }
                Err(e) => {
                    if a.json {
                        serde_json::to_writer_pretty(
                            &mut out,
                            &ErrorDocument::new(&a.part.path, &e),
                        )?;
                        writeln!(out)?;
                    }
                    eprintln!("rejected: {e}");
                    Ok(ExitCode::from(1))
                }
            }
        }
        Command::Report(r) => report::run(&r),
        Command::Generate(g) => {
            let dir = g.dir.join("bundled");
            let written = sensorless::shapes::write_bundle(&dir)
                .with_context(|| format!("writing the bundled shapes into {}", dir.display()))?;
            if g.json {
                /// The `generate --json` document.
                #[derive(serde::Serialize)]
                struct Generated<'a> {
                    schema_version: u32,
                    dir: &'a std::path::Path,
                    files: &'a [std::path::PathBuf],
                }
                let doc = Generated {
                    schema_version: sensorless::analysis::SCHEMA_VERSION,
                    dir: &dir,
                    files: &written,
                };
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                println!("wrote {} files into {}", written.len(), dir.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Graph(g) => graph::run(&g),
        Command::Plan(p) => plan::run(&p),
        Command::Plan2d(p) => plan2d::run(&p),
        Command::Batch(b) => batch(&b),
        Command::Merge(m) => merge(&m),
        Command::Sweep(s) => sweep::run(&s, std::io::stderr().is_terminal()),
        Command::Drop(d) => drop::run(&d),
        Command::Simulate(s) => simulate::run(&s),
        Command::Margin(m) => margin::run(&m),
        Command::Export(e) => export::run(&e),
    }
}

fn batch(b: &BatchArgs) -> Result<ExitCode> {
    let options = b.options()?;
    let mode = if b.resume {
        OpenMode::Resume
    } else if b.overwrite {
        OpenMode::Overwrite
    } else {
        OpenMode::New
    };
    let (jsonl, previous) = JsonlWriter::open(&b.output, mode)?;
    if previous.partial_bytes > 0 {
        eprintln!(
            "warning: {}: dropped a partial last line ({} bytes) left by an interrupted run",
            b.output.display(),
            previous.partial_bytes
        );
    }
    // The CSV is rewritten whole: the rows kept from the earlier run first (the batch hands them
    // to every sink before the new ones), as in the JSONL.
    let csv = b.csv.as_deref().map(CsvWriter::create).transpose()?;
    let options = options
        .progress(std::io::stderr().is_terminal())
        .already_done(previous.rows)
        .recompute(b.recompute);
    let mut sinks = (jsonl, csv);
    let summary = match &b.report {
        Some(report) => {
            let dir = sensorless::report::parts_dir(report);
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("creating the part reports' folder {}", dir.display()))?;
            let analyzer = sensorless::report::part_report_analyzer(options.analyze.clone(), dir);
            run_batch_with(&b.dirs, &options, &mut sinks, analyzer)?
        }
        None => run_batch(&b.dirs, &options, &mut sinks)?,
    };
    drop(sinks);
    if let Some(report) = &b.report {
        let rows = read_rows(&b.output)?.rows;
        let title: Vec<String> = b.dirs.iter().map(|d| d.display().to_string()).collect();
        sensorless::report::write_library_report(report, &title.join(", "), &rows, &summary)
            .with_context(|| format!("writing the library report {}", report.display()))?;
    }
    print_summary(&summary, b.json)?;
    Ok(ExitCode::SUCCESS)
}

fn merge(m: &MergeArgs) -> Result<ExitCode> {
    let merged = MergedRows::read(&m.inputs)?;
    for (path, bytes) in &merged.partial {
        eprintln!(
            "warning: {}: dropped a partial last line ({bytes} bytes)",
            path.display()
        );
    }
    for path in &merged.duplicates {
        eprintln!("warning: {path}: present more than once; kept the first row");
    }
    let (jsonl, _) = JsonlWriter::open(&m.output, OpenMode::Overwrite)?;
    let csv = m.csv.as_deref().map(CsvWriter::create).transpose()?;
    merged.write(&mut (jsonl, csv))?;
    print_summary(&merged.summary(), m.json)?;
    Ok(ExitCode::SUCCESS)
}

fn print_summary(summary: &BatchSummary, json: bool) -> Result<()> {
    let out = std::io::stdout();
    let mut out = out.lock();
    if json {
        serde_json::to_writer_pretty(&mut out, summary)?;
        writeln!(out)?;
    } else {
        write!(out, "{summary}")?;
    }
    Ok(())
}

/// The part of a one-part command, or None when it is rejected: then the rejection is reported
/// as every command reports it (with `--json` an error document on stdout; the message on
/// stderr), and the command exits 1. The mesh's warnings (an inside-out mesh, unreferenced
/// vertices) go to stderr.
fn load_part(
    path: &std::path::Path,
    options: &sensorless::part::PartOptions,
    json: bool,
) -> Result<Option<Part>> {
    match Part::load(path, options) {
        Ok(p) => {
            // `analyze` carries these in its document; every other one-part command says them
            // here, on stderr, so that a JSON document on stdout stays one document.
            for w in &p.mesh.warnings {
                eprintln!("warning: {}: {w}", path.display());
            }
            Ok(Some(p))
        }
        Err(e) => {
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&ErrorDocument::new(path, &e))?
                );
            }
            eprintln!("rejected: {e}");
            Ok(None)
        }
    }
}

/// A plan file for `simulate --plan` and `margin --plan`: a `plan --json` document.
fn read_plan(file: &std::path::Path) -> Result<sensorless::analysis::PlanToRun> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    sensorless::analysis::PlanToRun::from_json(&text)
        .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))
}
