//! Command-line interface. Arguments are parsed in two stages, as ripgrep does: clap's raw
//! structures ([`args`]), then validated library objects ([`PartOptions`]) built once; each
//! command writes JSON (`--json`, schema in `docs/schema.md`) or a human view of the same data.
//!
//! Exit codes: 0 success, 1 a part was rejected (message on stderr; with `--json` an error document
//! on stdout), 2 usage error.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use sensorless::analysis::{analyze_file, ErrorDocument};

mod args;

use args::{Cli, Command};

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
            let options = a.part.options()?;
            let out = std::io::stdout();
            let mut out = out.lock();
            match analyze_file(&a.part.path, &options) {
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
        Command::Generate(g) => {
            let dir = g.dir.join("bundled");
            let written = sensorless::shapes::write_bundle(&dir)
                .with_context(|| format!("writing the bundled shapes into {}", dir.display()))?;
            println!("wrote {} files into {}", written.len(), dir.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}
