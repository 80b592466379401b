//! `sensorless simulate`: a plan executed in the rigid-body simulator from random drops.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};

use sensorless::analysis::{simulation_report, SimulationReport};
use sensorless::plan::Goal;
use sensorless::report::{render_jaw_sizing, render_simulation, render_steps};
use sensorless::simulation::DropSettings;
use sensorless::simulation::{ExecuteSettings, JawSettings};

use super::args::SimulateArgs;

pub fn run(a: &SimulateArgs) -> Result<ExitCode> {
    let options = a.part.options()?;
    let device = a.device.device()?;
    let physics = a.physics.settings(device.table_friction)?;
    let Some(part) = super::load_part(&a.part.path, &options, a.json)? else {
        return Ok(ExitCode::from(1));
    };
    let plan = match &a.plan {
        Some(file) => Some((super::read_plan(file)?, file.display().to_string())),
        None => None,
    };
    let mut jaw = JawSettings::for_device(&device);
    jaw.grip = a.grip_force;
    let settings = ExecuteSettings {
        trials: a.trials,
        seed: a.seed,
        noise_angle: a.noise_angle.to_radians(),
        noise_com: a.noise_com,
        jaw,
        drop: DropSettings::default(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let doc = pool
        .install(|| simulation_report(&part, &device, plan, &physics, &settings))
        .map_err(|e| anyhow!("{}: {e}", a.part.path.display()))?;
    let out = std::io::stdout();
    let mut out = out.lock();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &doc)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", human(&doc))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn human(doc: &SimulationReport) -> String {
    use std::fmt::Write as _;
    let s_ = &doc.simulation;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: plan ({}) of {}",
        doc.path,
        doc.plan_source,
        render_steps(&doc.plan.steps)
    );
    let _ = writeln!(
        s,
        "  claim: face {} with edge {} along the jaw{}",
        doc.plan.final_state.face.0,
        doc.plan.final_state.edge,
        if doc.plan.goal == Goal::UniqueUpToSymmetry {
            " (or an image under the part's symmetry)"
        } else {
            ""
        }
    );
    s.push_str(&render_simulation(s_));
    s.push_str(&render_jaw_sizing(doc.jaw_reach.as_ref(), &s_.drift));
    s
}
