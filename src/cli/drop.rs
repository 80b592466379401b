//! `sensorless drop`: the dynamic resting-pose distribution of one part from simulated drops.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};
use serde::Serialize;

use sensorless::analysis::{ErrorDocument, SCHEMA_VERSION};
use sensorless::mesh::Units;
use sensorless::part::Part;
use sensorless::pose::gauss_map::gauss_map_probabilities;
use sensorless::pose::solid_angle::solid_angle_probabilities;
use sensorless::pose::StabilityBand;
use sensorless::simulation::drop::{drop_distribution, DropDistribution, DropSettings};
use sensorless::simulation::SimPart;
use sensorless::tolerance::{PartTolerance, PhysicalTolerances};
use sensorless::Tolerances;

use super::args::DropArgs;

/// The `drop --json` document.
#[derive(Serialize)]
struct DropDocument {
    schema_version: u32,
    path: String,
    units: Units,
    /// The tolerances the faces were named at (the simulator itself uses the drawn hull).
    tolerances: DropTolerances,
    #[serde(flatten)]
    distribution: DropDistribution,
}

#[derive(Serialize)]
struct DropTolerances {
    numerical: Tolerances,
    physical: PhysicalTolerances,
    part: PartTolerance,
    stability_band: StabilityBand,
}

pub fn run(d: &DropArgs) -> Result<ExitCode> {
    let options = d.part.options()?;
    let physics = d.physics.drop_settings(d.table_friction)?;
    let settings = DropSettings {
        trials: d.trials,
        seed: d.seed,
        height: d.height,
        speed: d.speed,
        spin: d.spin,
    };
    settings.validate()?;
    let part = match Part::load(&d.part.path, &options) {
        Ok(p) => p,
        Err(e) => {
            if d.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&ErrorDocument::new(&d.part.path, &e))?
                );
            }
            eprintln!("rejected: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let land = part.landscape();
    let solid = solid_angle_probabilities(&land).ok();
    let gauss = gauss_map_probabilities(&land).ok();
    let sim = SimPart::new(&part, part.mass.center_of_mass)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(d.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let distribution = pool.install(|| {
        drop_distribution(
            &sim,
            &land,
            solid.as_ref(),
            gauss.as_ref(),
            &physics,
            &settings,
        )
    })?;
    let doc = DropDocument {
        schema_version: SCHEMA_VERSION,
        path: d.part.path.display().to_string(),
        units: part.mesh.units,
        tolerances: DropTolerances {
            numerical: part.tolerances,
            physical: part.physical,
            part: part.tolerance,
            stability_band: part.stability_band(),
        },
        distribution,
    };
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
