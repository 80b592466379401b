//! The `analyze` document: everything `sensorless` knows about one part, as one serialisable value.
//!
//! [`analyze`] runs every stage on a [`Part`] and returns an [`Analysis`], whose JSON form is the
//! versioned schema documented in `docs/schema.md` ([`SCHEMA_VERSION`]). The human summary
//! ([`crate::report`]) is a view of the same value, so the two never disagree.
//!
//! Conventions: angles in radians, lengths in the part's units, part-frame coordinates unless a field
//! says "table frame" (see [`crate::pose`] for how a face's table frame is fixed).

mod dynamics;
mod export;
mod review;

pub use dynamics::{
    drop_report, simulation_report, DropReport, DropTolerances, FinalClaim, PlanToRun,
    SimulationReport,
};
pub use export::{export_pose, ExportReport, Frame, PoseChoice};
pub use review::{
    review_document, ReviewDocument, ReviewOptions, SourceInfo, StoryKind, StoryStep, Storyboard,
    SweepInterval, ToolInfo,
};

use std::path::Path;

use serde::Serialize;

use crate::deadline::{Deadline, Interrupted, Stage};
use crate::device::Device;
use crate::hull::{FaceId, MergedFace};
use crate::impact::{plan_kick, PlanKick};
use crate::lift::{
    jaw_overhangs, lift_frictions, plan_jaw_contact, plan_lift, JawContact, PlanLift,
};
use crate::margin::{plan_margin_with, Margin, MarginError, MarginOptions};
use crate::mass::MassProperties;
use crate::mesh::Units;
use crate::part::{Part, PartError, PartOptions};
use crate::plan::{length_against_accuracy, AccuracyPoint, ACCURACIES_DEG};
use crate::plan::{nearby_devices, NearbyDevice};
use crate::plan::{
    shortest_or_partial_plan, shortest_plan_with, symmetry_of, symmetry_tolerance, FinalState,
    PlanOptions, PlanResult, PlanStatus, Step, SymmetryGroup,
};
use crate::planar::{
    lemma, push_function, LemmaReport, PlanarError, PoseMechanics, PushFunction, PushReport,
    SqueezeReport,
};
use crate::pose::gauss_map_probabilities_until;
use crate::pose::solid_angle_probabilities;
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::pose::{perturbed, Estimator, PerturbedProbabilities};
use crate::pose::{PoseProbabilities, RestingFace, Stability, StabilityBand, Transform};
use crate::reach::{plan_jaw_reach, JawReach};
use crate::replay::{Command, Replay};
use crate::simulation::{drop_distribution, DropDistribution, DropSettings};
use crate::simulation::{simulate_plan, ExecuteSettings, PlanSimulation};
use crate::simulation::{PhysicsSettings, SimPart, SimulationError};
use crate::stability::{verdict_stability, VerdictStability, DEFAULT_COPIES};
use crate::thinning::Thinning;
use crate::tip::{tip_edges, TiltFunction, Tilts};
use crate::tolerance::{PartTolerance, PhysicalTolerances, Tolerances};
use crate::transfer::{
    sweep, theorem as transfer_theorem, FaceAfterStrategy, TheoremReport, TransferGraph,
};

/// Version of the JSON schema of [`Analysis`] and [`ErrorDocument`].
pub const SCHEMA_VERSION: u32 = 2;

/// What `analyze` computes beyond the fixed stages.
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// Perturbed-COM probabilities: σ relative to the hull diagonal, samples, seed.
    pub perturb: Option<(f64, usize, u64)>,
    /// Shortest-plan search settings, with the device (whose tilt range the paper's plan uses
    /// too).
    pub plan: PlanOptions,
    /// Robustness margins of the shortest plan; None skips them.
    pub margin: Option<MarginOptions>,
    /// Perturbed copies the plan verdict is re-derived on ([`crate::stability`]); 0 skips it.
    pub stability_copies: usize,
    /// Also the shortest plan at each accuracy of [`ACCURACIES_DEG`] (length against accuracy,
    /// [`crate::plan::length_against_accuracy`]).
    pub pareto: bool,
    /// Also, for a part without a verified plan, the plan search on each nearby device
    /// ([`crate::plan::nearby_devices`]).
    pub nearby: bool,
    /// Also the dynamic resting-pose distribution from simulated drops
    /// ([`crate::simulation::drop_distribution`]).
    pub drops: Option<(PhysicsSettings, DropSettings)>,
    /// Also the shortest plan executed in the simulator ([`crate::simulation::simulate_plan`]), when
    /// one is found and verified.
    pub simulate: Option<(PhysicsSettings, ExecuteSettings)>,
}

/// Monte Carlo draws per factor in `analyze` and `batch` (the `plan` command uses the margin
/// module's default of 10 000): each draw rebuilds the part's landscape, so 10 000 draws per part
/// would dominate a library run.
pub const ANALYZE_MONTE_CARLO_DRAWS: usize = 200;

impl Default for AnalyzeOptions {
    fn default() -> Self {
        AnalyzeOptions {
            perturb: None,
            plan: PlanOptions::default(),
            margin: Some(MarginOptions::default().draws(ANALYZE_MONTE_CARLO_DRAWS)),
            stability_copies: DEFAULT_COPIES,
            pareto: false,
            nearby: false,
            drops: None,
            simulate: None,
        }
    }
}

/// The whole analysis of one part.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The input.
    pub part: PartInfo,
    /// The tolerances every result below was computed at.
    pub tolerances: ToleranceInfo,
    /// Mass properties.
    pub mass: MassInfo,
    /// The convex hull.
    pub hull: HullInfo,
    /// Stable (and marginal) resting faces, by decreasing solid-angle probability.
    pub stable_poses: Vec<PoseInfo>,
    /// Shares of the probability that no face receives (rolling ends marginal or cycles).
    pub probabilities: ProbabilitySummary,
    /// Tipping data for every edge of every stable face.
    pub tipping: Vec<TippingInfo>,
    /// The paper's Lemma and Orientation-fixed Strategy (null when a face's push function failed).
    pub lemma: Option<LemmaReport>,
    /// The paper's Theorem over the exact α_T sweep, with its plan.
    pub theorem: Option<TheoremReport>,
    /// The shortest sensorless plan (null when the planner could not model the part; see warnings).
    pub plan: Option<PlanDocument>,
    /// The plan verdict re-derived on perturbed copies within the physical tolerances (null
    /// without a plan or when not asked for).
    pub stability: Option<VerdictStability>,
    /// The shortest plan at each accuracy of [`ACCURACIES_DEG`] (only when asked for: absent
    /// otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pareto: Option<Vec<AccuracyPoint>>,
    /// For a part without a verified plan, what each nearby device does (only when asked for:
    /// absent otherwise; empty for a part with a plan).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearby: Option<Vec<NearbyDevice>>,
    /// The plan executed in the simulator (only when asked for and a verified plan exists).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<PlanSimulation>,
    /// Non-fatal findings.
    pub warnings: Vec<String>,
}

/// The `plan` object: the shortest plan, the paper's length beside it, and its margins.
#[derive(Debug, Clone, Serialize)]
pub struct PlanDocument {
    /// The search result (status, goal, steps, final pose, verification, …).
    #[serde(flatten)]
    pub result: PlanResult,
    /// Shortest length / paper length, where both exist.
    pub ratio_to_paper: Option<f64>,
    /// The paper's conditions fail but a plan exists.
    pub beyond_the_paper: bool,
    /// Robustness margins of the plan (null when not computed).
    pub margin: Option<PlanMargin>,
    /// For a found plan: its push with the smallest lift friction over every state (null when no
    /// push of the plan can lift the part; [`crate::lift`]). On a table with more friction than
    /// this, that push lifts the part over its far edge instead of sliding it.
    pub lift: Option<PlanLift>,
    /// For a found plan: where the device's jaw meets the part in its pushes over every state
    /// ([`crate::lift::plan_jaw_contact`]): the largest overhang of a flush edge, and the pushes
    /// whose outcome the jaw's footprint gives otherwise than the model, which ignores the part
    /// outside the resting face (null without a found plan).
    pub jaw_contact: Option<JawContact>,
    /// For a found plan: its push with the smallest kick speed over every state
    /// ([`crate::impact`]): a jaw driven faster may tip the part over in that push (null without a
    /// found plan).
    pub kick: Option<PlanKick>,
    /// For a found plan: whether the device's jaw is wide enough to reach every point of the
    /// part its pushes and squeezes touch in the model ([`crate::reach`]; null without a found
    /// plan).
    pub jaw_reach: Option<JawReach>,
}

/// The margins of a found plan, or why they could not be computed.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum PlanMargin {
    /// The margins.
    Computed(Box<Margin>),
    /// The margin programs failed: `status` is always `error`.
    Failed {
        /// [`MarginFailure::Error`].
        status: MarginFailure,
        /// What failed.
        reason: String,
    },
}

/// The `status` of a [`PlanMargin::Failed`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MarginFailure {
    /// The margin could not be computed.
    Error,
}

impl PlanMargin {
    /// The margins, when they were computed.
    pub fn computed(&self) -> Option<&Margin> {
        match self {
            PlanMargin::Computed(m) => Some(m),
            PlanMargin::Failed { .. } => None,
        }
    }
}

/// Shortest plan of a part plus margins, with the paper's plan length for comparison: for the
/// part of `tilts` (its tilt functions for `options.device`) with symmetry group `group`
/// ([`symmetry_of`] of the landscape), which the caller may reuse (`plan --pareto` does).
pub fn plan_document(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    margin: Option<&MarginOptions>,
    theorem: Option<&TheoremReport>,
    units: &str,
) -> Result<PlanDocument, String> {
    let land = tilts.landscape();
    let face_probability = || solid_angle_probabilities(land).ok().map(|p| p.per_face);
    match plan_document_until(
        tilts,
        group,
        options,
        margin,
        theorem,
        units,
        &face_probability,
        &Deadline::none(),
    ) {
        Ok(doc) => doc,
        Err(_) => unreachable!("no deadline, no interruption"),
    }
}

/// [`plan_document`] within `deadline`: the search gets at most the time left as its
/// `budget_seconds`, and the Monte Carlo check stops at the deadline. A search that ran out of
/// such a shortened budget, or a margin stopped by the deadline, is an [`Interrupted`] (the
/// outer error), never a `budget_exhausted` or pair-merging plan or a margin from fewer draws.
/// `face_probability` gives the drop probability per hull face for a part without a plan.
#[allow(clippy::too_many_arguments)] // one phase's inputs, each passed through once
fn plan_document_until(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    margin: Option<&MarginOptions>,
    theorem: Option<&TheoremReport>,
    units: &str,
    face_probability: &dyn Fn() -> Option<Vec<f64>>,
    deadline: &Deadline,
) -> Result<Result<PlanDocument, String>, Interrupted> {
    let stop = |stage| Interrupted { stage };
    deadline.check().map_err(|_| stop(Stage::Plan))?;
    let capped = deadline.cap_seconds(options.budget_seconds);
    if capped <= 0.0 {
        return Err(stop(Stage::Plan));
    }
    let shortened = capped < options.budget_seconds;
    let searched = PlanOptions {
        budget_seconds: capped,
        ..*options
    };
    // One symmetry group and one set of tilt functions for the plan and its margin.
    let search_started = std::time::Instant::now();
    let mut result = match shortest_or_partial_plan(tilts, group, &searched, face_probability) {
        Ok(r) => r,
        Err(e) => return Ok(Err(e.to_string())),
    };
    // What a time budget cut short by the deadline decides depends on the machine's speed: a
    // search the clock may have stopped (with or without a pair-merging plan) is a timeout, not
    // a result. One stopped by its work or belief budget is a result like any other.
    if shortened && crate::plan::clock_may_have_stopped(&result, capped, search_started.elapsed()) {
        return Err(stop(Stage::Plan));
    }
    let paper = theorem.and_then(|t| t.paper_plan.as_ref().map(|p| (t.holds, p)));
    // The paper's plan length counts every push and tilt, the initial push included.
    result.paper_length = paper.map(|(_, p)| p.pushes + p.tilts);
    let found = result.status == PlanStatus::Found;
    let ratio_to_paper = match (result.length, result.paper_length) {
        (Some(l), Some(p)) if found && p > 0 => Some(l as f64 / p as f64),
        _ => None,
    };
    let beyond_the_paper = found && !theorem.is_some_and(|t| t.holds);
    let margin = match margin {
        Some(m) if found => {
            deadline.check().map_err(|_| stop(Stage::Margin))?;
            let mut m = m.clone();
            m.device = options.device;
            m.units = units.to_string();
            Some(
                match plan_margin_with(tilts, group, &result.steps, &m, deadline) {
                    Ok(v) => PlanMargin::Computed(Box::new(v)),
                    Err(MarginError::DeadlinePassed) => return Err(stop(Stage::MonteCarlo)),
                    Err(e) => PlanMargin::Failed {
                        status: MarginFailure::Error,
                        reason: e.to_string(),
                    },
                },
            )
        }
        _ => None,
    };
    let (lift, jaw_contact, kick, jaw_reach) = if found {
        let commands: Vec<Command> = result.steps.iter().map(Step::command).collect();
        let land = tilts.landscape();
        let mut replay = Replay::new(land, &options.device);
        (
            plan_lift(land, &mut replay, &commands),
            plan_jaw_contact(
                land,
                &mut replay,
                &commands,
                options.device.jaw_height_for(land.hull.diagonal),
                land.part_tolerance().surface,
                options.device.jaw_accuracy,
            ),
            plan_kick(land, &mut replay, &commands, &options.device),
            plan_jaw_reach(land, &mut replay, &commands, &options.device),
        )
    } else {
        (None, None, None, None)
    };
    Ok(Ok(PlanDocument {
        result,
        ratio_to_paper,
        beyond_the_paper,
        margin,
        lift,
        jaw_contact,
        kick,
        jaw_reach,
    }))
}

/// The `plan --json` document: the plan of [`plan_document`] with the schema version, the
/// tolerances it was computed at and, when asked, the shortest plan at each accuracy.
#[derive(Debug, Clone, Serialize)]
pub struct PlanReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The plan, its margins and the paper's plan beside it.
    #[serde(flatten)]
    pub doc: PlanDocument,
    /// The shortest plan at each accuracy of [`ACCURACIES_DEG`] (absent unless asked for).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pareto: Option<Vec<AccuracyPoint>>,
    /// For a part without a verified plan, what each nearby device does (absent unless asked
    /// for; empty for a part with a plan).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearby: Option<Vec<NearbyDevice>>,
    /// The tolerances and the device.
    pub tolerances: ToleranceInfo,
}

/// What [`plan_report`] computes besides the plan.
#[derive(Debug, Clone, Default)]
pub struct PlanReportOptions {
    /// The margins of the plan (None: none).
    pub margin: Option<MarginOptions>,
    /// Also the shortest plan at each accuracy of [`ACCURACIES_DEG`].
    pub pareto: bool,
    /// Also, for a part without a verified plan, the plan on each nearby device.
    pub nearby: bool,
    /// Print each step at the centre of the re-centred margin's interval (`plan --robust`).
    pub recentre: bool,
}

/// The `plan` command's document for `part` (the CLI and the Python package share it): one
/// symmetry group and one set of tilt functions for the plan and the other accuracies.
///
/// Errors: the planner's, as text.
pub fn plan_report(
    part: &Part,
    options: &PlanOptions,
    report: &PlanReportOptions,
) -> Result<PlanReport, String> {
    let land = part.landscape();
    let theorem = Mechanics::new(&land)
        .ok()
        .map(|m| m.theorem(&land, &options.device));
    let units = part.mesh.units.name();
    let group = symmetry_of(&land);
    let tilts = Tilts::new(&land, &options.device);
    let margin = report.margin.clone().map(|m| m.device(options.device));
    let mut doc = plan_document(
        &tilts,
        &group,
        options,
        margin.as_ref(),
        theorem.as_ref(),
        units,
    )
    .map_err(|e| e.to_string())?;
    if report.recentre {
        doc.recentre();
    }
    let pareto = if report.pareto {
        let probability = || solid_angle_probabilities(&land).ok().map(|p| p.per_face);
        Some(
            length_against_accuracy(&tilts, &group, options, &ACCURACIES_DEG, &probability)
                .map_err(|e| format!("--pareto: {e}"))?,
        )
    } else {
        None
    };
    let nearby = if report.nearby {
        let probability = || solid_angle_probabilities(&land).ok().map(|p| p.per_face);
        Some(
            nearby_devices(&tilts, &group, options, &doc.result, &probability)
                .map_err(|e| format!("--nearby: {e}"))?,
        )
    } else {
        None
    };
    Ok(PlanReport {
        schema_version: SCHEMA_VERSION,
        doc,
        pareto,
        nearby,
        tolerances: ToleranceInfo::of(part, &options.device),
    })
}

/// The shortest plan for `options` when it is found and its replay confirms it, with its final
/// pose: the plan `margin`, `simulate` and `export` take when given none. Otherwise why not, as
/// text.
fn verified_shortest(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
) -> Result<(PlanResult, FinalState), String> {
    let r = shortest_plan_with(tilts, group, options).map_err(|e| format!("planning: {e}"))?;
    match r.final_state {
        Some(f) if r.status == PlanStatus::Found && r.verified => Ok((r, f)),
        _ => Err(format!(
            "no verified plan ({})",
            r.reason.as_deref().unwrap_or("none found")
        )),
    }
}

/// The `margin --json` document: the robustness margins of one plan.
#[derive(Debug, Clone, Serialize)]
pub struct MarginReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The part's file (or the name of an in-memory mesh).
    pub path: String,
    /// Where the plan came from: `shortest`, or what the caller names (the CLI: the plan file).
    pub plan_source: String,
    /// The plan's steps, as given (radians).
    pub steps: Vec<Step>,
    /// Its margins: each error kind alone, jointly, re-centred, and the Monte Carlo check.
    pub margin: Margin,
    /// The tolerances and the device.
    pub tolerances: ToleranceInfo,
}

/// The `margin` command's document for `part`: the margins of `steps` (with `source` naming
/// them), or of the shortest plan for `options` when None, on the device of `options`.
///
/// Errors, as text: no plan found, or the margin programs failed.
pub fn margin_report(
    part: &Part,
    options: &PlanOptions,
    steps: Option<(Vec<Step>, String)>,
    margin: &MarginOptions,
) -> Result<MarginReport, String> {
    let land = part.landscape();
    let group = symmetry_of(&land);
    let tilts = Tilts::new(&land, &options.device);
    let (steps, source) = match steps {
        Some(given) => given,
        None => {
            let (r, _) = verified_shortest(&tilts, &group, options)
                .map_err(|e| format!("{e}; give a plan"))?;
            (r.steps, "shortest".to_string())
        }
    };
    let m = MarginOptions {
        device: options.device,
        units: part.mesh.units.name().to_string(),
        ..margin.clone()
    };
    let margin = plan_margin_with(&tilts, &group, &steps, &m, &Deadline::none())
        .map_err(|e| format!("margin: {e}"))?;
    Ok(MarginReport {
        schema_version: SCHEMA_VERSION,
        path: part.mesh.path.display().to_string(),
        plan_source: source,
        steps,
        margin,
        tolerances: ToleranceInfo::of(part, &options.device),
    })
}

impl PlanDocument {
    /// Puts each step at the centre of its interval in the re-centred margin (`plan --robust`),
    /// when the margin has one for every step.
    pub fn recentre(&mut self) {
        let angles = self
            .margin
            .as_ref()
            .and_then(PlanMargin::computed)
            .map(|m| &m.recentred.steps);
        if let Some(angles) = angles {
            if angles.len() == self.result.steps.len() {
                for (s, a) in self.result.steps.iter_mut().zip(angles) {
                    s.angle = *a;
                }
            }
        }
    }
}

/// The `graph --json` document: G_S(α_T) for one α_T, with the schema version and the tolerances
/// it was computed at.
#[derive(Debug, Clone, Serialize)]
pub struct GraphReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The graph.
    #[serde(flatten)]
    pub graph: TransferGraph,
    /// The tolerances and the device.
    pub tolerances: ToleranceInfo,
}

/// The `graph` command's document for `part` on `device` (the CLI and the Python package share
/// it): G_S(α_T) at `alpha_t` (radians, any turn), else at the α_T the Theorem chooses, else in
/// the interval holding 0.
///
/// Errors, as text: the part's push functions cannot be computed, or `alpha_t` lies on a
/// critical value of the sweep (the graph is not defined there).
pub fn graph_report(
    part: &Part,
    device: &Device,
    alpha_t: Option<f64>,
) -> Result<GraphReport, String> {
    let land = part.landscape();
    let mech = Mechanics::new(&land).map_err(|e| format!("push functions not available: {e}"))?;
    let faces = mech.faces_after();
    let tilts = Tilts::new(&land, device);
    let graphs = sweep(&land, &faces, &tilts);
    let wanted = alpha_t.unwrap_or_else(|| mech.theorem_with(&land, &tilts).alpha_t.unwrap_or(0.0));
    let wanted = wanted.rem_euclid(std::f64::consts::TAU);
    let graph = graph_holding(graphs, wanted).ok_or_else(|| {
        format!(
            "α_T = {wanted} lies on a critical value of the sweep: the graph is not defined \
                 there"
        )
    })?;
    Ok(GraphReport {
        schema_version: SCHEMA_VERSION,
        graph,
        tolerances: ToleranceInfo::of(part, device),
    })
}

/// The graph of the sweep `graphs` whose interval holds `alpha_t` (any turn), if one does (none
/// when it lies on a critical value).
fn graph_holding(graphs: Vec<TransferGraph>, alpha_t: f64) -> Option<TransferGraph> {
    let tau = std::f64::consts::TAU;
    let a = alpha_t.rem_euclid(tau);
    graphs.into_iter().find(|g| {
        let [lo, hi] = g.interval;
        (lo..hi).contains(&a) || (lo..hi).contains(&(a + tau))
    })
}

/// `result` executed in the simulator when it is a found, verified plan (None otherwise): success
/// is ending in its final pose, or an image of it under `group` when its goal is up to symmetry.
fn simulate_found_plan(
    part: &Part,
    land: &Landscape,
    group: &SymmetryGroup,
    result: &PlanResult,
    device: &Device,
    physics: &PhysicsSettings,
    settings: &ExecuteSettings,
) -> Result<Option<PlanSimulation>, SimulationError> {
    let Some(f) = result.final_state.filter(|_| result.verified) else {
        return Ok(None);
    };
    let claimed = group.claimed_poses(&land.faces, result.goal, f.face, f.edge);
    let goal = |face: FaceId, e: EdgeId| claimed.contains(&(face, e));
    let commands: Vec<Command> = result.steps.iter().map(Step::command).collect();
    simulate_plan(part, land, device, &commands, &goal, physics, settings).map(Some)
}

/// Probability mass not given to any face, per estimator.
#[derive(Debug, Clone, Serialize)]
pub struct ProbabilitySummary {
    /// Solid-angle estimator: undecided share.
    pub solid_angle_undecided: Option<f64>,
    /// Gauss-map estimator: undecided share.
    pub gauss_map_undecided: Option<f64>,
    /// Faces whose share went undecided (either estimator).
    pub undecided_faces: Vec<FaceId>,
    /// Perturbed-COM averages, when asked for.
    pub perturbed: Option<PerturbedSummary>,
    /// The dynamic distribution from simulated drops (`analyze --drops N`; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic: Option<DropDistribution>,
}

impl ProbabilitySummary {
    /// The summary of the two quasi-static estimates (either absent when it failed), with the
    /// perturbed averages and the dynamic distribution when they were asked for.
    fn of(
        estimates: [Option<&PoseProbabilities>; 2],
        perturbed: Option<PerturbedSummary>,
        dynamic: Option<DropDistribution>,
    ) -> Self {
        let [solid, gauss] = estimates;
        let mut undecided_faces: Vec<FaceId> = estimates
            .iter()
            .flatten()
            .flat_map(|p| p.undecided_faces.iter().copied())
            .collect();
        undecided_faces.sort();
        undecided_faces.dedup();
        ProbabilitySummary {
            solid_angle_undecided: solid.map(|p| p.undecided),
            gauss_map_undecided: gauss.map(|p| p.undecided),
            undecided_faces,
            perturbed,
            dynamic,
        }
    }
}

/// The perturbed-centre-of-mass averages of `analyze --perturb-com`, one per estimator.
#[derive(Debug, Clone, Serialize)]
pub struct PerturbedSummary {
    /// The solid-angle estimator's average.
    pub solid_angle: PerturbedOutcome,
    /// The Gauss-map estimator's average.
    pub gauss_map: PerturbedOutcome,
}

/// One estimator's perturbed average, or why it was not computed (`{"error": …}`).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum PerturbedOutcome {
    /// The average and the settings that produced it.
    Computed(Box<PerturbedProbabilities>),
    /// Why the average was not computed.
    Failed {
        /// The estimator's error.
        error: String,
    },
}

impl From<Result<PerturbedProbabilities, String>> for PerturbedOutcome {
    fn from(r: Result<PerturbedProbabilities, String>) -> Self {
        match r {
            Ok(p) => PerturbedOutcome::Computed(Box::new(p)),
            Err(error) => PerturbedOutcome::Failed { error },
        }
    }
}

/// Per-face probabilities.
#[derive(Debug, Clone, Serialize)]
pub struct FaceProbability {
    /// Solid-angle quasi-static estimator (Goldberg, Mirtich et al. 1999).
    pub solid_angle: Option<f64>,
    /// Gauss-map quasi-static estimator (Baktash et al. 2025).
    pub gauss_map: Option<f64>,
    /// Share of simulated drops at rest on the face (`analyze --drops N`; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic: Option<f64>,
}

/// Tipping about each edge of one stable face.
#[derive(Debug, Clone, Serialize)]
pub struct TippingInfo {
    /// The resting face.
    pub face: FaceId,
    /// Per edge of its table-frame polygon.
    pub edges: Vec<TipEdgeInfo>,
}

/// Tipping about one edge (see [`crate::tip`]).
#[derive(Debug, Clone, Serialize)]
pub struct TipEdgeInfo {
    /// Edge index in the face's table-frame polygon.
    pub edge: EdgeId,
    /// Transitional angle atan(d/h).
    pub theta: f64,
    /// Largest physically possible tilt about the edge.
    pub limit: f64,
    /// θ < limit: tipping over this edge is possible.
    pub reachable: bool,
    /// Where the part rests after tipping past θ within the limit (the paper's Eq. 2).
    pub destination: Destination,
    /// What a tilt about the edge does for every tilt up to the device's largest, with the
    /// device's tilt model ([`crate::tip::tilt_function`]).
    pub tilt: TiltFunction,
}

/// A landing place.
#[derive(Debug, Clone, Serialize)]
pub struct Destination {
    /// Stable face (null when the landing is undecided).
    pub face: Option<FaceId>,
    /// Edge of that face flush with the jaw when it next approaches (null if none is).
    pub edge: Option<EdgeId>,
    /// The jaw's push direction afterwards, polar angle in the face's table frame (one jaw for
    /// every state: the device's convention, [`crate::device::JawAfterTilt`]).
    pub jaw: Option<f64>,
    /// The part rolled on after landing on the face across the pivot.
    pub rolled_on: bool,
}

/// The input file and mesh.
#[derive(Debug, Clone, Serialize)]
pub struct PartInfo {
    /// File path as given.
    pub path: String,
    /// Length unit.
    pub units: Units,
    /// Welded vertices.
    pub n_vertices: usize,
    /// Triangles.
    pub n_triangles: usize,
    /// Closed shells.
    pub shells: usize,
}

/// Where the centre of mass of a document comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ComSource {
    /// The solid's centroid at uniform density.
    UniformDensity,
    /// Given by the user (`--com`).
    Given,
}

impl std::fmt::Display for ComSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ComSource::UniformDensity => "uniform_density",
            ComSource::Given => "given",
        })
    }
}

/// Mass properties (uniform density unless `com_source` is `given`).
#[derive(Debug, Clone, Serialize)]
pub struct MassInfo {
    /// Volume.
    pub volume: f64,
    /// Centre of mass.
    pub center_of_mass: [f64; 3],
    /// `uniform_density` or `given` (`--com`).
    pub com_source: ComSource,
    /// Inertia tensor about the centre of mass, unit density, row-major.
    pub inertia: [[f64; 3]; 3],
    /// Principal moments, ascending.
    pub principal_moments: [f64; 3],
    /// Principal axes (unit vectors), matching `principal_moments`.
    pub principal_axes: [[f64; 3]; 3],
}

/// Convex hull summary.
#[derive(Debug, Clone, Serialize)]
pub struct HullInfo {
    /// Hull vertices.
    pub n_vertices: usize,
    /// Merged planar faces.
    pub n_faces: usize,
    /// Triangles before merging.
    pub n_triangles: usize,
    /// Hull volume.
    pub volume: f64,
    /// Diagonal of the part's bounding box, the length relative tolerances scale with.
    pub diagonal: f64,
    /// Faces of the hull as drawn (coplanar triangles merged at numerical tolerance), before the
    /// faces that are one face within the part tolerance were merged into the `n_faces`.
    pub n_drawn_faces: usize,
    /// The faces made of several drawn faces, with those faces and their flatness.
    pub merged: Vec<MergedFace>,
    /// For a dense mesh, how its points were thinned before the hull was taken
    /// ([`crate::thinning`]); null when the hull is that of all points.
    pub thinned: Option<Thinning>,
}

/// The tolerances of a document: numerical ones decide floating-point ties, physical ones what
/// a real part and device can tell apart ([`crate::tolerance`], [`crate::device`]).
#[derive(Debug, Clone, Serialize)]
pub struct ToleranceInfo {
    /// Numerical tolerances, relative to the diagonal (and radians).
    pub numerical: Tolerances,
    /// Physical tolerances of the part as given (relative to the diagonal or absolute).
    pub physical: PhysicalTolerances,
    /// The same in the part's units.
    pub part: PartTolerance,
    /// What a resting face must clear to be stable, in the part's units.
    pub stability_band: StabilityBand,
    /// The Hausdorff distance within which a rotation is a symmetry (part units).
    pub symmetry: f64,
    /// The device: tilt range and model, jaw convention, accuracies (radians), jaw friction.
    pub device: Device,
}

impl ToleranceInfo {
    /// The tolerances `part` is analysed at, with `device`.
    pub fn of(part: &Part, device: &Device) -> Self {
        ToleranceInfo {
            numerical: part.tolerances,
            physical: part.physical,
            part: part.tolerance,
            stability_band: part.stability_band(),
            symmetry: symmetry_tolerance(&part.hull, &part.tolerances, &part.tolerance),
            device: *device,
        }
    }
}

/// One resting face.
#[derive(Debug, Clone, Serialize)]
pub struct PoseInfo {
    /// Hull face id.
    pub face: FaceId,
    /// Outward normal, part frame.
    pub normal: [f64; 3],
    /// Area of the hull face (part units squared): with the normal, what the face is on the part.
    pub area: f64,
    /// Probabilities of coming to rest on this face.
    pub probability: FaceProbability,
    /// Height of the centre of mass.
    pub com_height: f64,
    /// Distance from the projected centre of mass to the nearest edge.
    pub stability_margin: f64,
    /// How far the centre of mass must rise to tip the part over the nearest edge line,
    /// √(d² + h²) − h ([`crate::pose`]).
    pub barrier: f64,
    /// The barrier is below twice the part's height tolerance: a part within its tolerances (a
    /// face domed by the part tolerance) may not rest on this face.
    pub shallow: bool,
    /// Smallest transitional angle atan(d/h) over the edges.
    pub min_tip_angle: f64,
    /// The centre of mass projects within tolerance of an edge.
    pub marginal: bool,
    /// Face polygon in its table frame, counter-clockwise seen from above, origin at the projected
    /// centre of mass.
    pub polygon: Vec<[f64; 2]>,
    /// The pose: the transform from the part frame to the face's table frame ([`crate::pose`]).
    pub transform: Transform,
    /// Flat-jaw push function and the paper's φ angles (null for a marginal face or on failure).
    pub push: Option<PushReport>,
    /// Parallel-jaw squeeze function.
    pub squeeze: Option<SqueezeReport>,
    /// Per polygon edge: the table friction above which a push with that edge flush lifts the
    /// part over its far edge instead of sliding it, for the device's jaw height (null: never;
    /// [`crate::lift`]). Pushes ending on an edge whose lift friction is at most the device's
    /// table friction have no outcome: plans do not use them.
    pub lift_friction: Vec<Option<f64>>,
    /// Per edge of `polygon`: how far beyond the edge the device's jaw first meets the part when
    /// the edge is flush (part units; 0 where it meets the edge itself; [`crate::lift`]).
    pub jaw_overhang: Vec<f64>,
}

/// The document written instead of an [`Analysis`] when a part is rejected.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorDocument {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The input.
    pub part: ErrorPart,
    /// What went wrong.
    pub error: ErrorInfo,
}

/// The rejected input.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorPart {
    /// File path as given.
    pub path: String,
}

/// A typed error in a document.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorInfo {
    /// Stable snake_case error kind (e.g. `open_mesh`, `truncated`, `flat_hull`).
    pub kind: String,
    /// Human-readable message naming the file and the defect.
    pub message: String,
}

impl ErrorDocument {
    /// The document for `error` on `path`.
    pub fn new(path: &Path, error: &PartError) -> Self {
        ErrorDocument::of_kind(path, error.kind(), error)
    }

    /// The document for an input rejected with error kind `kind` (an input that is not a part,
    /// such as `plan2d`'s polygon file).
    pub fn of_kind(path: &Path, kind: &str, message: impl std::fmt::Display) -> Self {
        ErrorDocument {
            schema_version: SCHEMA_VERSION,
            part: ErrorPart {
                path: path.display().to_string(),
            },
            error: ErrorInfo {
                kind: kind.to_string(),
                message: message.to_string(),
            },
        }
    }
}

/// Reads and analyses the part at `path` with default [`AnalyzeOptions`].
pub fn analyze_file(path: &Path, options: &PartOptions) -> Result<Analysis, PartError> {
    let part = Part::load(path, options)?;
    Ok(analyze(&part))
}

/// Analyses a loaded part with default [`AnalyzeOptions`].
pub fn analyze(part: &Part) -> Analysis {
    analyze_with(part, &AnalyzeOptions::default())
}

/// The stable faces' push functions, the Lemma and the faces as the transference stage sees them
/// (Orientation-fixed Edge = the simulated end edge where the simulation found one).
pub struct Mechanics {
    /// Stable faces, by face id.
    pub stable: Vec<FaceId>,
    /// Their push functions (same order).
    pub pushes: Vec<PushFunction>,
    /// The Lemma report.
    pub lemma: LemmaReport,
}

impl Mechanics {
    /// Push functions and the Lemma for the stable faces of `land`.
    pub fn new(land: &Landscape) -> Result<Mechanics, PlanarError> {
        Mechanics::with_lemma(land, lemma)
    }

    /// Like [`Mechanics::new`], with the Lemma evaluated by `lemma_of` (e.g.
    /// [`crate::planar::lemma_with`] in the paper's per-face reading).
    pub fn with_lemma(
        land: &Landscape,
        lemma_of: impl FnOnce(&[&RestingFace], &Tolerances) -> Result<LemmaReport, PlanarError>,
    ) -> Result<Mechanics, PlanarError> {
        let tol = land.tolerances();
        let refs: Vec<&RestingFace> = land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
            .collect();
        let pushes = refs
            .iter()
            .map(|f| push_function(&f.polygon, tol))
            .collect::<Result<Vec<_>, _>>()?;
        let lemma = lemma_of(&refs, tol)?;
        Ok(Mechanics {
            stable: refs.iter().map(|f| f.face).collect(),
            pushes,
            lemma,
        })
    }

    /// The faces after the Orientation-fixed Strategy, for [`crate::transfer`].
    pub fn faces_after(&self) -> Vec<FaceAfterStrategy<'_>> {
        self.lemma
            .orientation_fixed_edges
            .iter()
            .filter_map(|fe| {
                let i = self.stable.iter().position(|f| f.0 == fe.face)?;
                // Where the paper's sufficient condition is not tight the simulation's end edge
                // differs from the prediction; the simulated one is what the pushes really give.
                let fixed_edge = match fe.simulated.as_slice() {
                    [e] => *e,
                    _ => fe.edge,
                };
                Some(FaceAfterStrategy {
                    face: FaceId(fe.face),
                    push: &self.pushes[i],
                    fixed_edge,
                })
            })
            .collect()
    }

    /// The Theorem over the exact α_T sweep on these faces, with the paper's plan, for `device`
    /// (its tilt model, jaw convention and largest tilt).
    pub fn theorem(&self, land: &Landscape, device: &Device) -> TheoremReport {
        self.theorem_with(land, &Tilts::new(land, device))
    }

    /// [`Mechanics::theorem`] with the tilt functions taken from `tilts`.
    pub fn theorem_with(&self, land: &Landscape, tilts: &Tilts) -> TheoremReport {
        let (holds, reason) = self.lemma_holds();
        transfer_theorem(
            land,
            &self.faces_after(),
            holds,
            &reason,
            &self.lemma.strategy.pushes,
            tilts,
        )
    }

    /// Whether the Lemma's conditions hold, and if not why.
    pub fn lemma_holds(&self) -> (bool, String) {
        let l = &self.lemma;
        let holds = l.condition_a || l.condition_b;
        let reason = match l.failed.first() {
            Some(f) => format!(
                "condition ({}) fails on face {}: {} ({:.6} vs {:.6}){}",
                f.condition,
                f.face,
                f.kind.name(),
                f.lhs,
                f.rhs,
                if l.failed.len() > 1 {
                    format!(", and {} more", l.failed.len() - 1)
                } else {
                    String::new()
                }
            ),
            None => String::new(),
        };
        (holds, reason)
    }
}

/// A plan search beside the part's own (`--pareto`, `--nearby`) within `deadline`: `search` gets
/// `options` with the time left as its budget, and a search the deadline cut short is a timeout
/// ([`Interrupted`]), not an answer.
fn beside_the_plan<T>(
    deadline: &Deadline,
    options: &PlanOptions,
    search: impl FnOnce(&PlanOptions) -> T,
) -> Result<T, Interrupted> {
    let stop = || Interrupted { stage: Stage::Plan };
    deadline.check().map_err(|_| stop())?;
    let capped = PlanOptions {
        budget_seconds: deadline.cap_seconds(options.budget_seconds),
        ..*options
    };
    let out = search(&capped);
    deadline.check().map_err(|_| stop())?;
    Ok(out)
}

/// Analyses a loaded part.
pub fn analyze_with(part: &Part, options: &AnalyzeOptions) -> Analysis {
    match analyze_until(part, options, &Deadline::none()) {
        Ok(a) => a,
        Err(_) => unreachable!("no deadline, no interruption"),
    }
}

/// [`analyze_with`] within `deadline`: the deadline is checked after every stage, inside the plan
/// search (as its time budget) and before every Monte Carlo draw ([`crate::deadline`]); once it
/// has passed the analysis stops and says in which [`Stage`]. Without a deadline, or when it is
/// not reached, the result is that of [`analyze_with`].
pub fn analyze_until(
    part: &Part,
    options: &AnalyzeOptions,
    deadline: &Deadline,
) -> Result<Analysis, Interrupted> {
    let at = |stage| deadline.check().map_err(|_| Interrupted { stage });
    at(Stage::Load)?;
    let land = part.landscape();
    let tilts = Tilts::new(&land, &options.plan.device);
    let mut warnings = part.mesh.warnings.clone();
    if let Some(t) = &part.thinning {
        warnings.push(format!(
            "dense mesh: the hull is that of {} of its {} vertices, within {:.3e} of the hull of all of them (limit {:.3e}, a quarter of the part tolerance)",
            t.kept, t.points, t.distance, t.limit
        ));
    }
    let solid = solid_angle_probabilities(&land);
    let gauss = gauss_map_probabilities_until(&land, deadline).map_err(|_| Interrupted {
        stage: Stage::Poses,
    })?;
    for (name, r) in [("solid-angle", &solid), ("Gauss-map", &gauss)] {
        if let Err(e) = r {
            warnings.push(format!("{name} probabilities not computed: {e}"));
        }
    }
    let estimates = [solid.as_ref().ok(), gauss.as_ref().ok()];
    at(Stage::Poses)?;
    let dynamic = options.drops.and_then(|(physics, drop)| {
        dropped(part, &land, estimates, &physics, &drop, &mut warnings)
    });
    let dynamic_share = |f: FaceId| {
        dynamic.as_ref().map(|d| {
            d.faces
                .iter()
                .find(|x| x.face == f)
                .map_or(0.0, |x| x.dynamic.share)
        })
    };
    let stable_poses = pose_infos(
        part,
        &land,
        estimates,
        &dynamic_share,
        &options.plan.device,
        &mut warnings,
    );
    let perturbed = options.perturb.map(|(sigma, samples, seed)| {
        let one = |est| perturbed(&land, est, sigma, samples, seed).map_err(|e| e.to_string());
        PerturbedSummary {
            solid_angle: one(Estimator::SolidAngle).into(),
            gauss_map: one(Estimator::GaussMap).into(),
        }
    });
    at(Stage::Mechanics)?;
    let probabilities = ProbabilitySummary::of(estimates, perturbed, dynamic);
    let (lemma, theorem) = lemma_and_theorem(&land, &tilts, &mut warnings, deadline)?;
    let units = part.mesh.units.name();
    let plan_options = options.plan;
    // One symmetry group for the plan, its margin and the plans at other accuracies.
    let group = symmetry_of(&land);
    let plan = match plan_document_until(
        &tilts,
        &group,
        &plan_options,
        options.margin.as_ref(),
        theorem.as_ref(),
        units,
        // The drop probabilities weigh the final poses of a partial plan.
        &|| solid.as_ref().ok().map(|p| p.per_face.clone()),
        deadline,
    )? {
        Ok(p) => Some(p),
        Err(e) => {
            warnings.push(format!("shortest plan not computed: {e}"));
            None
        }
    };
    if let Some((c, d)) = plan
        .as_ref()
        .and_then(|p| p.jaw_contact)
        .and_then(|c| Some((c, c.first_disagreement?)))
    {
        warnings.push(format!(
            "{} of the plan's {} pushes (over every start) end otherwise for the jaw's footprint \
             at the numerical tolerance than for the model, which pushes it reduced at the part \
             tolerance; the first at step {} (counted from 1) on face {} (plan.jaw_contact)",
            c.disagree,
            c.pushes,
            d.step + 1,
            d.face.0
        ));
    }
    if let Some(k) = plan.as_ref().and_then(|p| p.kick).filter(|k| k.exceeded) {
        warnings.push(format!(
            "the jaw's impact may tip the part over in the push at step {} (counted from 1) on \
             face {}: the face's kick speed, {:.3} diagonals/s, is below the device's jaw speed, \
             {:.3} (speeds of the part scaled to a 1 m diagonal; plan.kick)",
            k.step + 1,
            k.face.0,
            k.speed,
            k.jaw_speed
        ));
    }
    if let Some(k) = plan.as_ref().and_then(|p| p.kick).filter(|k| k.fragile) {
        warnings.push(format!(
            "the jaw's impact may tip a part within the physical tolerances over: the device's \
             jaw speed, {:.3} diagonals/s, is below the plan's least kick speed, {:.3}, but above \
             its least kick speed over the tolerances, {:.3} (speeds of the part scaled to a 1 m \
             diagonal; plan.kick.fragile)",
            k.jaw_speed, k.speed, k.speed_at_tolerance
        ));
    }
    if let Some(r) = plan.as_ref().and_then(|p| p.jaw_reach).filter(|r| r.narrow) {
        warnings.push(format!(
            "the jaw, {:.3} diagonals wide, is narrower than the part's footprint is across on face \
             {} at step {} (counted from 1), {:.3} diagonals: met centred on the centre of mass it \
             may miss points the model's push or squeeze touches, and the model does not describe \
             that push (plan.jaw_reach)",
            r.width,
            r.face.0,
            r.step + 1,
            r.needed
        ));
    }
    if let Some(r) = plan
        .as_ref()
        .and_then(|p| p.jaw_reach)
        .filter(|r| r.fragile)
    {
        warnings.push(format!(
            "the jaw, {:.3} diagonals wide, reaches across the part's footprint as drawn, {:.3} \
             diagonals, but not across every part within the physical tolerances, {:.3} \
             (plan.jaw_reach.fragile)",
            r.width, r.needed, r.needed_at_tolerance
        ));
    }
    let beside = Beside::of(
        part,
        &tilts,
        &group,
        plan.as_ref(),
        options,
        estimates[0],
        &mut warnings,
        deadline,
    )?;
    let tipping = tipping_infos(&land, &tilts, &options.plan.device);
    at(Stage::Tipping)?;
    Ok(Analysis {
        schema_version: SCHEMA_VERSION,
        part: PartInfo::of(part),
        tolerances: ToleranceInfo::of(part, &options.plan.device),
        mass: MassInfo::of(&part.mass),
        hull: HullInfo::of(part),
        stable_poses,
        probabilities,
        tipping,
        lemma,
        theorem,
        plan,
        stability: beside.stability,
        pareto: beside.pareto,
        nearby: beside.nearby,
        simulation: beside.simulation,
        warnings,
    })
}

/// The dynamic pose distribution of `analyze --drops N`, or `None` with a warning when the
/// simulation cannot run.
fn dropped(
    part: &Part,
    land: &Landscape,
    [solid, gauss]: [Option<&PoseProbabilities>; 2],
    physics: &PhysicsSettings,
    drop: &DropSettings,
    warnings: &mut Vec<String>,
) -> Option<DropDistribution> {
    SimPart::new(part, part.mass.center_of_mass)
        .and_then(|sim| drop_distribution(&sim, land, solid, gauss, physics, drop))
        .map_err(|e| warnings.push(format!("simulated drops not run: {e}")))
        .ok()
}

/// The paper's Lemma and Theorem, or neither with a warning when the part's mechanics cannot be
/// built.
fn lemma_and_theorem(
    land: &Landscape,
    tilts: &Tilts,
    warnings: &mut Vec<String>,
    deadline: &Deadline,
) -> Result<(Option<LemmaReport>, Option<TheoremReport>), Interrupted> {
    let at = |stage| deadline.check().map_err(|_| Interrupted { stage });
    match Mechanics::new(land) {
        Ok(m) => {
            at(Stage::Lemma)?;
            let t = m.theorem_with(land, tilts);
            at(Stage::Theorem)?;
            Ok((Some(m.lemma), Some(t)))
        }
        Err(e) => {
            warnings.push(format!("Lemma and Theorem not evaluated: {e}"));
            Ok((None, None))
        }
    }
}

/// What the analysis computes beside the shortest plan, each when asked for: the verdict's
/// stability, the simulated plan, the length against accuracy and the nearby devices.
struct Beside {
    stability: Option<VerdictStability>,
    simulation: Option<PlanSimulation>,
    pareto: Option<Vec<AccuracyPoint>>,
    nearby: Option<Vec<NearbyDevice>>,
}

impl Beside {
    #[allow(clippy::too_many_arguments)]
    fn of(
        part: &Part,
        tilts: &Tilts,
        group: &SymmetryGroup,
        plan: Option<&PlanDocument>,
        options: &AnalyzeOptions,
        solid: Option<&PoseProbabilities>,
        warnings: &mut Vec<String>,
        deadline: &Deadline,
    ) -> Result<Beside, Interrupted> {
        let land = tilts.landscape();
        let plan_options = options.plan;
        let stability = match plan {
            Some(p) if options.stability_copies > 0 => Some(verdict_stability(
                part,
                &p.result,
                &plan_options,
                options.stability_copies,
                deadline,
            )?),
            _ => None,
        };
        let simulation = match (&options.simulate, plan) {
            (Some((physics, settings)), Some(p)) => {
                deadline
                    .check()
                    .map_err(|_| Interrupted { stage: Stage::Plan })?;
                simulate_found_plan(
                    part,
                    land,
                    group,
                    &p.result,
                    &plan_options.device,
                    physics,
                    settings,
                )
                .map_err(|e| warnings.push(format!("plan not simulated: {e}")))
                .ok()
                .flatten()
            }
            _ => None,
        };
        let probability = || solid.map(|p| p.per_face.clone());
        let pareto = if options.pareto {
            let points = beside_the_plan(deadline, &plan_options, |capped| {
                length_against_accuracy(tilts, group, capped, &ACCURACIES_DEG, &probability)
            })?;
            points
                .map_err(|e| warnings.push(format!("length against accuracy not computed: {e}")))
                .ok()
        } else {
            None
        };
        let nearby = match plan {
            Some(p) if options.nearby => {
                let devices = beside_the_plan(deadline, &plan_options, |capped| {
                    nearby_devices(tilts, group, capped, &p.result, &probability)
                })?;
                devices
                    .map_err(|e| warnings.push(format!("nearby devices not tried: {e}")))
                    .ok()
            }
            _ => None,
        };
        if let Some(s) = stability.as_ref().filter(|s| s.fragile) {
            warnings.push(format!(
                "the plan verdict is fragile: {} of {} copies within the part's tolerances agree with it",
                s.agree, s.copies
            ));
        }
        Ok(Beside {
            stability,
            simulation,
            pareto,
            nearby,
        })
    }
}

impl PartInfo {
    /// The mesh of `part`, as the document describes it.
    fn of(part: &Part) -> Self {
        PartInfo {
            path: part.mesh.path.display().to_string(),
            units: part.mesh.units,
            n_vertices: part.mesh.vertices.len(),
            n_triangles: part.mesh.triangles.len(),
            shells: part.mesh.shells,
        }
    }
}

impl MassInfo {
    /// `m` as the document lists it (tensors row-major).
    fn of(m: &MassProperties) -> Self {
        MassInfo {
            volume: m.volume,
            center_of_mass: m.center_of_mass.coords.into(),
            com_source: if m.com_overridden {
                ComSource::Given
            } else {
                ComSource::UniformDensity
            },
            inertia: m.inertia.transpose().into(),
            principal_moments: m.principal_moments.into(),
            principal_axes: m.principal_axes.transpose().into(),
        }
    }
}

impl HullInfo {
    /// The hull of `part` at its tolerance, as the document summarises it.
    fn of(part: &Part) -> Self {
        HullInfo {
            n_vertices: part.hull.vertices.len(),
            n_faces: part.hull.faces.len(),
            n_triangles: part.hull.n_triangles,
            volume: part.hull.volume,
            diagonal: part.hull.diagonal,
            n_drawn_faces: part.drawn.faces.len(),
            merged: part.merged.clone(),
            thinned: part.thinning,
        }
    }
}

/// The resting faces that are not unstable, as the document lists them (by decreasing solid-angle
/// probability), with the warnings their push functions and marginal classes give.
fn pose_infos(
    part: &Part,
    land: &Landscape<'_>,
    estimates: [Option<&PoseProbabilities>; 2],
    dynamic_share: &dyn Fn(FaceId) -> Option<f64>,
    device: &Device,
    warnings: &mut Vec<String>,
) -> Vec<PoseInfo> {
    let [solid, gauss] = estimates;
    let prob = |r: Option<&PoseProbabilities>, f: FaceId| r.map(|p| p.per_face[f.0]);
    let mut poses: Vec<PoseInfo> = land
        .faces
        .iter()
        .filter(|rf| rf.stability != Stability::Unstable)
        .map(|rf| {
            let mech = if rf.stability == Stability::Stable {
                match PoseMechanics::new(rf, &part.tolerances) {
                    Ok(m) => Some(m),
                    Err(e) => {
                        warnings.push(format!(
                            "face {}: push/squeeze functions not computed: {e}",
                            rf.face.0
                        ));
                        None
                    }
                }
            } else {
                None
            };
            let (push, squeeze) = match mech {
                Some(m) => (Some(m.push), Some(m.squeeze)),
                None => (None, None),
            };
            PoseInfo {
                face: rf.face,
                normal: rf.normal.into(),
                area: part.hull.face(rf.face).area,
                probability: FaceProbability {
                    solid_angle: prob(solid, rf.face),
                    gauss_map: prob(gauss, rf.face),
                    dynamic: dynamic_share(rf.face),
                },
                com_height: rf.com_height,
                stability_margin: rf.stability_margin(),
                barrier: rf.barrier,
                shallow: rf.barrier <= land.band().shallow,
                min_tip_angle: rf.min_tip_angle(),
                marginal: rf.stability == Stability::Marginal,
                polygon: rf.polygon.iter().map(|p| [p.x, p.y]).collect(),
                transform: rf.table_transform(&land.com),
                push,
                squeeze,
                lift_friction: lift_frictions(
                    land,
                    rf.face,
                    device.jaw_height_for(land.hull.diagonal),
                    0.0,
                ),
                jaw_overhang: jaw_overhangs(
                    land,
                    rf.face,
                    device.jaw_height_for(land.hull.diagonal),
                ),
            }
        })
        .collect();
    for p in poses.iter().filter(|p| p.marginal) {
        warnings.push(format!(
            "face {} is marginal: the centre of mass projects {:.3e} from its nearest edge",
            p.face.0, p.stability_margin
        ));
    }
    // By decreasing solid-angle probability; face id breaks exact ties so the order is stable.
    poses.sort_by(|a, b| {
        let pa = a.probability.solid_angle.unwrap_or(-1.0);
        let pb = b.probability.solid_angle.unwrap_or(-1.0);
        pb.total_cmp(&pa).then(a.face.cmp(&b.face))
    });
    poses
}

/// The tipping data of every stable face: each edge's transitional angle, where a tilt over it
/// lands, and its tilt function.
fn tipping_infos(land: &Landscape<'_>, tilts: &Tilts, device: &Device) -> Vec<TippingInfo> {
    land.faces
        .iter()
        .filter(|rf| rf.stability == Stability::Stable)
        .map(|rf| TippingInfo {
            face: rf.face,
            edges: tip_edges(land, rf.face, device)
                .into_iter()
                .map(|t| TipEdgeInfo {
                    edge: t.edge,
                    theta: t.theta,
                    limit: t.limit,
                    reachable: t.reachable,
                    destination: Destination {
                        face: t.destination.face,
                        edge: t.destination.edge,
                        jaw: t.destination.jaw,
                        rolled_on: t.destination.rolled_on,
                    },
                    tilt: (*tilts.get(rf.face, t.edge)).clone(),
                })
                .collect(),
        })
        .collect()
}
