//! The documents of a part under dynamics: `drop` (the resting-pose distribution of simulated
//! drops) and `simulate` (a plan executed in the simulator), built here so that the CLI and the
//! Python package write the same documents ([`crate::simulation`] runs the physics).

use serde::{Deserialize, Serialize};

use crate::device::Device;
use crate::hull::FaceId;
use crate::mesh::Units;
use crate::part::Part;
use crate::plan::{symmetry_of, Goal, PlanOptions, Step};
use crate::pose::gauss_map_probabilities;
use crate::pose::solid_angle_probabilities;
use crate::pose::EdgeId;
use crate::pose::StabilityBand;
use crate::reach::{plan_jaw_reach, JawReach};
use crate::replay::{Command, Replay};
use crate::simulation::{drop_distribution, DropDistribution, DropSettings};
use crate::simulation::{simulate_plan, ExecuteSettings, PlanSimulation};
use crate::simulation::{PhysicsSettings, SimPart};
use crate::tip::Tilts;
use crate::tolerance::{PartTolerance, PhysicalTolerances, Tolerances};

use super::{verified_shortest, ToleranceInfo, SCHEMA_VERSION};

/// The `drop --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct DropReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The part's file (or the name of an in-memory mesh).
    pub path: String,
    /// The part's units.
    pub units: Units,
    /// The tolerances the faces were named at (the simulator itself uses the drawn hull).
    pub tolerances: DropTolerances,
    /// The distribution, matched to the stable poses, with its distance to the quasi-static
    /// estimators.
    #[serde(flatten)]
    pub distribution: DropDistribution,
}

/// The tolerances of a [`DropReport`] (a drop uses no device).
#[derive(Debug, Clone, Serialize)]
pub struct DropTolerances {
    /// Floating-point ties.
    pub numerical: Tolerances,
    /// The physical tolerances as given.
    pub physical: PhysicalTolerances,
    /// The part tolerance resolved to lengths.
    pub part: PartTolerance,
    /// The band that decides which faces are stable.
    pub stability_band: StabilityBand,
}

/// The `drop` command's document for `part`: `settings.trials` drops under `physics`, in the
/// current rayon pool (one world and one random stream per trial, so any pool gives the same
/// document).
///
/// Errors, as text: bad settings, or a part the simulator cannot model.
pub fn drop_report(
    part: &Part,
    physics: &PhysicsSettings,
    settings: &DropSettings,
) -> Result<DropReport, String> {
    settings.validate().map_err(|e| e.to_string())?;
    let land = part.landscape();
    let solid = solid_angle_probabilities(&land).ok();
    let gauss = gauss_map_probabilities(&land).ok();
    let sim = SimPart::new(part, part.mass.center_of_mass).map_err(|e| e.to_string())?;
    let distribution = drop_distribution(
        &sim,
        &land,
        solid.as_ref(),
        gauss.as_ref(),
        physics,
        settings,
    )
    .map_err(|e| e.to_string())?;
    Ok(DropReport {
        schema_version: SCHEMA_VERSION,
        path: part.mesh.path.display().to_string(),
        units: part.mesh.units,
        tolerances: DropTolerances {
            numerical: part.tolerances,
            physical: part.physical,
            part: part.tolerance,
            stability_band: part.stability_band(),
        },
        distribution,
    })
}

/// A plan as `simulate` runs it: its steps (radians) and the pose it claims. This is the part of
/// a `plan --json` document that `simulate --plan FILE` reads.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanToRun {
    /// The commands in order; each step's `angle` is the one executed.
    pub steps: Vec<Step>,
    /// The pose the plan claims to end in.
    #[serde(rename = "final")]
    pub final_state: FinalClaim,
    /// Unique, or unique up to the part's symmetry.
    pub goal: Goal,
}

/// The final pose a plan claims: a face with one of its edges along the jaw.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct FinalClaim {
    /// The resting face.
    pub face: FaceId,
    /// The edge of its table-frame polygon along the jaw.
    pub edge: EdgeId,
}

impl PlanToRun {
    /// Reads a plan from JSON text (a `plan --json` document, or any object with `steps`, `final`
    /// and `goal`).
    pub fn from_json(text: &str) -> Result<PlanToRun, String> {
        serde_json::from_str(text).map_err(|e| {
            format!(
                "not a plan document (needs `steps` [{{action, angle, interval}}], `final` \
                 {{face, edge}} and `goal`, as `plan --json` writes): {e}"
            )
        })
    }
}

/// The `simulate --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The part's file (or the name of an in-memory mesh).
    pub path: String,
    /// Where the plan came from: `shortest`, or what the caller names (the CLI: the plan file).
    pub plan_source: String,
    /// The plan as run.
    pub plan: PlanToRun,
    /// The tolerances and the device.
    pub tolerances: ToleranceInfo,
    /// Whether the device's jaw reaches every point of the part the plan's pushes and squeezes
    /// touch in the model ([`crate::reach`]; null for a plan that cannot start).
    pub jaw_reach: Option<JawReach>,
    /// The trials' outcome.
    #[serde(flatten)]
    pub simulation: PlanSimulation,
}

/// The `simulate` command's document for `part` on `device`: `plan` (the shortest verified plan
/// when None; `source` names a given plan) executed `settings.trials` times under `physics`, in
/// the current rayon pool.
///
/// Errors, as text: no verified plan to run, a plan whose final pose is not one of this part,
/// or bad settings.
pub fn simulation_report(
    part: &Part,
    device: &Device,
    plan: Option<(PlanToRun, String)>,
    physics: &PhysicsSettings,
    settings: &ExecuteSettings,
) -> Result<SimulationReport, String> {
    let land = part.landscape();
    let group = symmetry_of(&land);
    let (plan, source) = match plan {
        Some(given) => given,
        None => {
            let options = PlanOptions {
                device: *device,
                ..Default::default()
            };
            let tilts = Tilts::new(&land, device);
            let (r, f) = verified_shortest(&tilts, &group, &options)
                .map_err(|e| format!("{e} to simulate; give a plan document to run"))?;
            let plan = PlanToRun {
                steps: r.steps,
                final_state: FinalClaim {
                    face: f.face,
                    edge: f.edge,
                },
                goal: r.goal,
            };
            (plan, "shortest".to_string())
        }
    };
    let claim = plan.final_state;
    if claim.face.0 >= land.faces.len() || claim.edge.0 >= land.faces[claim.face.0].polygon.len() {
        return Err(format!(
            "the plan's final pose (face {}, edge {}) is not a pose of this part",
            claim.face.0, claim.edge
        ));
    }
    let commands: Vec<Command> = plan.steps.iter().map(Step::command).collect();
    let claimed = group.claimed_poses(&land.faces, plan.goal, claim.face, claim.edge);
    let goal = |f: FaceId, e: EdgeId| claimed.contains(&(f, e));
    let simulation = simulate_plan(part, &land, device, &commands, &goal, physics, settings)
        .map_err(|e| e.to_string())?;
    let jaw_reach = plan_jaw_reach(&land, &mut Replay::new(&land, device), &commands, device);
    Ok(SimulationReport {
        schema_version: SCHEMA_VERSION,
        path: part.mesh.path.display().to_string(),
        plan_source: source,
        plan,
        tolerances: ToleranceInfo::of(part, device),
        jaw_reach,
        simulation,
    })
}
