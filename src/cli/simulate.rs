//! `sensorless simulate`: a plan executed in the rigid-body simulator from random drops.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use sensorless::analysis::{ErrorDocument, ToleranceInfo, SCHEMA_VERSION};
use sensorless::hull::FaceId;
use sensorless::part::Part;
use sensorless::plan::{shortest_plan_with, symmetry_of, Goal, PlanOptions, Step, StepKind};
use sensorless::replay::Command;
use sensorless::report::render_simulation;
use sensorless::simulation::drop::DropSettings;
use sensorless::simulation::execute::{
    simulate_plan, ExecuteSettings, JawSettings, PlanSimulation,
};
use sensorless::tip::Tilts;

use super::args::SimulateArgs;

/// The plan as run: its steps (radians), and the pose it claims.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct PlanToRun {
    steps: Vec<Step>,
    #[serde(rename = "final")]
    final_state: FinalClaim,
    goal: Goal,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct FinalClaim {
    face: FaceId,
    edge: usize,
}

/// The `simulate --json` document.
#[derive(Serialize)]
struct SimulateDocument {
    schema_version: u32,
    path: String,
    /// Where the plan came from: `shortest` or the file.
    plan_source: String,
    plan: PlanToRun,
    tolerances: ToleranceInfo,
    #[serde(flatten)]
    simulation: PlanSimulation,
}

pub fn run(a: &SimulateArgs) -> Result<ExitCode> {
    let options = a.part.options()?;
    let device = a.device.device()?;
    let physics = a.physics.settings(device.table_friction)?;
    let part = match Part::load(&a.part.path, &options) {
        Ok(p) => p,
        Err(e) => {
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&ErrorDocument::new(&a.part.path, &e))?
                );
            }
            eprintln!("rejected: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let land = part.landscape();
    let group = symmetry_of(&land);
    let (plan, source) = match &a.plan {
        Some(file) => (read_plan(file)?, file.display().to_string()),
        None => {
            let options = PlanOptions {
                device,
                ..Default::default()
            };
            let tilts = Tilts::new(&land, &device);
            let r = shortest_plan_with(&tilts, &group, &options)
                .with_context(|| format!("{}: planning", a.part.path.display()))?;
            let Some(f) = r.final_state.filter(|_| r.verified) else {
                bail!(
                    "{}: no verified plan to simulate ({}); give one with --plan",
                    a.part.path.display(),
                    r.reason.as_deref().unwrap_or("none found")
                );
            };
            let plan = PlanToRun {
                steps: r.steps.clone(),
                final_state: FinalClaim {
                    face: f.face,
                    edge: f.edge,
                },
                goal: r.goal,
            };
            (plan, "shortest".to_string())
        }
    };
    let n_faces = land.faces.len();
    if plan.final_state.face.0 >= n_faces
        || plan.final_state.edge >= land.faces[plan.final_state.face.0].polygon.len()
    {
        bail!(
            "the plan's final pose (face {}, edge {}) is not a pose of this part",
            plan.final_state.face.0,
            plan.final_state.edge
        );
    }
    let commands: Vec<Command> = plan.steps.iter().map(Step::command).collect();
    let claimed = group.claimed_poses(
        &land.faces,
        plan.goal,
        plan.final_state.face,
        plan.final_state.edge,
    );
    let goal = |f: FaceId, e: usize| claimed.contains(&(f, e));
    let mut jaw = JawSettings::for_device(&device);
    jaw.width = a.jaw_width;
    jaw.speed = a.jaw_speed;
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
    let simulation = pool
        .install(|| simulate_plan(&part, &land, &device, &commands, &goal, &physics, &settings))?;
    let doc = SimulateDocument {
        schema_version: SCHEMA_VERSION,
        path: a.part.path.display().to_string(),
        plan_source: source,
        plan,
        tolerances: ToleranceInfo::of(&part, &device),
        simulation,
    };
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

fn read_plan(file: &Path) -> Result<PlanToRun> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a plan document (needs `steps` [{{action, angle, interval}}], `final` \
             {{face, edge}} and `goal`, as `plan --json` writes)",
            file.display()
        )
    })
}

fn human(doc: &SimulateDocument) -> String {
    use std::fmt::Write as _;
    let s_ = &doc.simulation;
    let mut s = String::new();
    let steps: Vec<String> = doc
        .plan
        .steps
        .iter()
        .map(|p| {
            let kind = match p.action {
                StepKind::Push => "push",
                StepKind::Tilt => "tilt",
                StepKind::Squeeze => "squeeze",
            };
            format!("{kind} {:.2}°", p.angle.to_degrees())
        })
        .collect();
    let _ = writeln!(
        s,
        "{}: plan ({}) of {} steps: {}",
        doc.path,
        doc.plan_source,
        steps.len(),
        steps.join(", ")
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
    s
}
