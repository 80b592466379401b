//! `sensorless sweep`: feeder designs compared over part libraries.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};

use sensorless::batch::BatchOptions;
use sensorless::sweep::{run_sweep, Design, DesignFile, DesignSpec, Jaw, SweepOptions};

use super::args::{jobs, timeout_per_part, SweepArgs};

pub fn run(a: &SweepArgs, progress: bool) -> Result<ExitCode> {
    let designs = match &a.design {
        Some(path) => DesignFile::read(path)?,
        None => designs_from_flags(a)?,
    };
    let options = options(a, progress)?;
    let report = run_sweep(&a.dirs, &designs, &options)?;
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(&a.csv).with_context(|| format!("creating {}", a.csv.display()))?,
    );
    report
        .write_csv(&mut csv)
        .and_then(|_| csv.flush())
        .with_context(|| format!("writing {}", a.csv.display()))?;
    if let Some(path) = &a.report {
        let title: Vec<String> = a.dirs.iter().map(|d| d.display().to_string()).collect();
        let html = sensorless::report::sweep_report(&title.join(", "), &report);
        sensorless::output::write_atomically(path, |w| w.write_all(html.as_bytes()))
            .with_context(|| format!("writing the sweep report {}", path.display()))?;
    }
    let out = std::io::stdout();
    let mut out = out.lock();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        write!(out, "{report}")?;
        writeln!(out, "per part and design: {}", a.csv.display())?;
    }
    Ok(ExitCode::SUCCESS)
}

fn options(a: &SweepArgs, progress: bool) -> Result<SweepOptions> {
    if a.part.com.is_some() {
        bail!("--com gives one part's centre of mass; it cannot apply to a whole library");
    }
    let mut o = SweepOptions::default();
    let mut batch = BatchOptions::new()
        .part(a.part.options()?)
        .progress(progress);
    if let Some(n) = jobs(a.jobs)? {
        batch = batch.jobs(n);
    }
    if let Some(limit) = timeout_per_part(a.timeout_per_part)? {
        batch = batch.timeout_per_part(limit);
    }
    o.batch = batch;
    if let Some(n) = a.budget {
        o.plan = o.plan.budget_beliefs(n);
    }
    if let Some(s) = a.budget_seconds {
        o.plan = o.plan.budget_seconds(s);
    }
    if let Some(n) = a.budget_work {
        o.plan = o.plan.budget_work(n);
    }
    if let Err(e) = o.plan.validate() {
        bail!("{e}");
    }
    if a.no_margin {
        o.margin = None;
    }
    Ok(o)
}

/// The Cartesian product of the list flags, in flag order (jaw slowest).
fn designs_from_flags(a: &SweepArgs) -> Result<Vec<Design>> {
    let jaws = list(&a.jaw, "--jaw", |s| match s {
        "pusher" => Ok(Jaw::Pusher),
        "gripper" => Ok(Jaw::Gripper),
        other => bail!("--jaw takes pusher or gripper, got {other:?}"),
    })?;
    let tilts = list(&a.tilt, "--tilt", |s| match s {
        "on" => Ok(true),
        "off" => Ok(false),
        other => bail!("--tilt takes on or off, got {other:?}"),
    })?;
    let number = |flag: &'static str| {
        move |s: &str| -> Result<f64> {
            s.parse::<f64>()
                .with_context(|| format!("{flag} takes degrees, got {s:?}"))
        }
    };
    let step = |flag: &'static str| {
        move |s: &str| -> Result<Option<f64>> {
            if s == "free" {
                return Ok(None);
            }
            number(flag)(s).map(Some)
        }
    };
    let rotations = list(&a.max_rotation, "--max-rotation", number("--max-rotation"))?;
    let rotation_steps = list(&a.rotation_step, "--rotation-step", step("--rotation-step"))?;
    let max_tilts = list(&a.max_tilt, "--max-tilt", number("--max-tilt"))?;
    let tilt_steps = list(&a.tilt_step, "--tilt-step", step("--tilt-step"))?;
    let mut designs = Vec::new();
    for &jaw in &jaws {
        for &max_rotation_deg in &rotations {
            for &rotation_step_deg in &rotation_steps {
                for &tilt in &tilts {
                    // Without a tilt device the tilt limits and steps do not matter: one design.
                    let tilt_grid: Vec<(f64, Option<f64>)> = if tilt {
                        max_tilts
                            .iter()
                            .flat_map(|&m| tilt_steps.iter().map(move |&s| (m, s)))
                            .collect()
                    } else {
                        vec![(90.0, None)]
                    };
                    for (max_tilt_deg, tilt_step_deg) in tilt_grid {
                        let spec = DesignSpec {
                            name: None,
                            jaw,
                            tilt,
                            max_tilt_deg,
                            tilt_step_deg,
                            max_rotation_deg,
                            rotation_step_deg,
                            tilt_model: None,
                            jaw_after_tilt: None,
                            jaw_accuracy_deg: None,
                            tilt_accuracy_deg: None,
                            jaw_friction: None,
                            jaw_height: None,
                            jaw_width: None,
                            table_friction: None,
                            release_yaw_deg: None,
                            jaw_speed: None,
                        };
                        designs.push(spec.design()?);
                    }
                }
            }
        }
    }
    Ok(designs)
}

fn list<T>(raw: &str, flag: &str, parse: impl Fn(&str) -> Result<T>) -> Result<Vec<T>> {
    let v = raw
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(parse)
        .collect::<Result<Vec<T>>>()?;
    if v.is_empty() {
        bail!("{flag} needs at least one value");
    }
    Ok(v)
}
