//! `sensorless drop`: the dynamic resting-pose distribution of one part from simulated drops.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};

use sensorless::analysis::drop_report;
use sensorless::simulation::DropSettings;

use super::args::DropArgs;

pub fn run(d: &DropArgs) -> Result<ExitCode> {
    let options = d.part.options()?;
    let physics = d.physics.drop_settings(d.table_friction)?;
    let settings = DropSettings {
        trials: d.trials,
        seed: d.seed,
        height: d.height,
        speed: d.speed,
        spin: d.spin.to_radians(),
    };
    settings.validate()?;
    let Some(part) = super::load_part(&d.part.path, &options, d.json)? else {
        return Ok(ExitCode::from(1));
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(d.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let doc = pool
        .install(|| drop_report(&part, &physics, &settings))
        .map_err(|e| anyhow!("{}: {e}", d.part.path.display()))?;
    let out = std::io::stdout();
    let mut out = out.lock();
    if d.json {
        serde_json::to_writer_pretty(&mut out, &doc)?;
        writeln!(out)?;
    } else {
        write!(
            out,
            "{}",
            sensorless::report::render_drop(&doc.path, &doc.distribution)
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
