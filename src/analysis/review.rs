//! The review document: everything an engineering review of one part looks at, as one value —
//! the [`Analysis`], the input file's identity and the options it was computed with, the α_T
//! sweep of the paper's Theorem interval by interval, the transference graph G_S(α_T) at the
//! chosen α_T, and the plan as a storyboard (the belief after every step, and one start's
//! trajectory through it).
//!
//! `sensorless report --json` writes it; the HTML report ([`crate::report::html`]) is a view of
//! it in which every number shown carries the JSON pointer of the field it comes from.

use std::path::Path;

use serde::Serialize;

use crate::margin::MarginOptions;
use crate::part::Part;
use crate::plan::{PlanOptions, Step, StepKind};
use crate::pose::EdgeId;
use crate::replay::{Pose, Replay};
use crate::tip::Tilts;
use crate::transfer::{sweep, TransferGraph};

use super::{graph_holding, Analysis, AnalyzeOptions, Mechanics, SCHEMA_VERSION};

/// The `report --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct ReviewDocument {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The tool that wrote it.
    pub tool: ToolInfo,
    /// The input file.
    pub source: SourceInfo,
    /// The options the analysis ran with.
    pub options: ReviewOptions,
    /// The analysis (as `analyze --json`).
    pub analysis: Analysis,
    /// The α_T sweep of the Theorem, one entry per interval of α_T (empty when the push
    /// functions cannot be computed).
    pub alpha_t_sweep: Vec<SweepInterval>,
    /// G_S(α_T) at the α_T asked for, else the Theorem's, else on the interval holding 0 (null
    /// without a sweep, or when the α_T lies on a critical value).
    pub graph: Option<TransferGraph>,
    /// The found plan (or, without one, the partial plan) step by step (null when there is no
    /// plan or its replay from every start is not decided).
    pub storyboard: Option<Storyboard>,
}

/// The tool.
#[derive(Debug, Clone, Serialize)]
pub struct ToolInfo {
    /// `sensorless`.
    pub name: &'static str,
    /// The crate version.
    pub version: &'static str,
}

/// The input file's identity.
#[derive(Debug, Clone, Serialize)]
pub struct SourceInfo {
    /// The path as given.
    pub path: String,
    /// SHA-256 of its bytes, hex (null when it cannot be read again).
    pub sha256: Option<String>,
    /// Its size in bytes (null likewise).
    pub bytes: Option<u64>,
}

/// The options of the analysis (the tolerances and the device are in
/// `analysis.tolerances`).
#[derive(Debug, Clone, Serialize)]
pub struct ReviewOptions {
    /// The plan search.
    pub plan: PlanOptions,
    /// The margins (null when not computed).
    pub margin: Option<MarginOptions>,
    /// Perturbed copies of the verdict stability.
    pub stability_copies: usize,
    /// Drops simulated for the dynamic distribution (null: none).
    pub drops: Option<usize>,
    /// Trials of the plan in the simulator (null: none).
    pub simulate: Option<usize>,
}

/// One interval of the α_T sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepInterval {
    /// [lo, hi) of α_T, radians.
    pub interval: [f64; 2],
    /// Loops of G_S on it (0 when undefined).
    pub loops: usize,
    /// The graph is not defined on it (a push tie or a marginal landing).
    pub undefined: bool,
    /// The Theorem's conditions hold on it (one loop with a unique largest θ).
    pub satisfies: bool,
}

/// A plan step by step.
#[derive(Debug, Clone, Serialize)]
pub struct Storyboard {
    /// `plan` (the found plan) or `partial` (the partial plan of a part without one).
    pub kind: StoryKind,
    /// The start followed in the pictures: the first stable edge of the most probable face, as
    /// the initial push leaves it.
    pub start: Pose,
    /// Distinct (face, edge) states the initial push leaves.
    pub initial_states: usize,
    /// The steps after the initial push.
    pub steps: Vec<StoryStep>,
}

/// Which plan a storyboard shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StoryKind {
    /// The found plan.
    Plan,
    /// The partial plan.
    Partial,
}

/// One step of a storyboard.
#[derive(Debug, Clone, Serialize)]
pub struct StoryStep {
    /// The step's index in the plan (the initial push is 0).
    pub index: usize,
    /// The command.
    pub action: StepKind,
    /// Its angle, radians (the jaw's turn, counter-clockwise seen from above, or the tilt).
    pub angle: f64,
    /// The interval of angles with the same effect, radians.
    pub interval: [f64; 2],
    /// Distinct (face, edge) states of the belief after the step.
    pub states_after: usize,
    /// The followed start's pose after the step.
    pub pose: Pose,
}

/// The review document of `part`, analysed as `analysis` with `options`, read from `path`; the
/// graph drawn at `alpha_t` (radians, any turn; default the Theorem's α_T, else 0).
pub fn review_document(
    part: &Part,
    path: &Path,
    options: &AnalyzeOptions,
    analysis: Analysis,
    alpha_t: Option<f64>,
) -> ReviewDocument {
    let bytes = std::fs::read(path).ok();
    let sha256 = bytes.as_deref().map(|b| {
        use sha2::{Digest, Sha256};
        Sha256::digest(b)
            .iter()
            .map(|x| format!("{x:02x}"))
            .collect()
    });
    let (alpha_t_sweep, graph) = alpha_t_sweep(part, options, &analysis, alpha_t);
    let storyboard = storyboard(part, options, &analysis);
    ReviewDocument {
        schema_version: SCHEMA_VERSION,
        tool: ToolInfo {
            name: env!("CARGO_PKG_NAME"),
            version: env!("CARGO_PKG_VERSION"),
        },
        source: SourceInfo {
            path: path.display().to_string(),
            sha256,
            bytes: bytes.map(|b| b.len() as u64),
        },
        options: ReviewOptions {
            plan: options.plan,
            margin: options.margin.clone(),
            stability_copies: options.stability_copies,
            drops: options.drops.map(|(_, d)| d.trials),
            simulate: options.simulate.map(|(_, s)| s.trials),
        },
        analysis,
        alpha_t_sweep,
        graph,
        storyboard,
    }
}

/// Every interval of the exact α_T sweep, and the graph at the Theorem's α_T (else on the interval
/// holding 0).
fn alpha_t_sweep(
    part: &Part,
    options: &AnalyzeOptions,
    analysis: &Analysis,
    alpha_t: Option<f64>,
) -> (Vec<SweepInterval>, Option<TransferGraph>) {
    let land = part.landscape();
    let Ok(mech) = Mechanics::new(&land) else {
        return (Vec::new(), None);
    };
    let faces = mech.faces_after();
    let tilts = Tilts::new(&land, &options.plan.device);
    let graphs = sweep(&land, &faces, &tilts);
    let satisfying: &[[f64; 2]] = analysis
        .theorem
        .as_ref()
        .map_or(&[], |t| t.alpha_t_intervals.as_slice());
    let intervals = graphs
        .iter()
        .map(|g| SweepInterval {
            interval: g.interval,
            loops: if g.undefined.is_some() {
                0
            } else {
                g.loops.len()
            },
            undefined: g.undefined.is_some(),
            satisfies: satisfying.contains(&g.interval),
        })
        .collect();
    let wanted = alpha_t
        .or_else(|| analysis.theorem.as_ref().and_then(|t| t.alpha_t))
        .unwrap_or(0.0);
    let graph = graph_holding(graphs, wanted);
    (intervals, graph)
}

/// The storyboard of the found plan, else of the partial plan; None when neither exists or a
/// replay from some start is not decided.
fn storyboard(part: &Part, options: &AnalyzeOptions, analysis: &Analysis) -> Option<Storyboard> {
    let plan = analysis.plan.as_ref()?;
    let (kind, steps): (StoryKind, &[Step]) = if plan.result.final_state.is_some() {
        (StoryKind::Plan, &plan.result.steps)
    } else {
        let partial = plan.result.without_plan.as_ref()?.partial.as_ref()?;
        (StoryKind::Partial, &partial.steps)
    };
    let land = part.landscape();
    let mut replay = Replay::new(&land, &options.plan.device);
    let mut belief = replay.initial_poses().ok()?;
    let most_probable = analysis.stable_poses.iter().max_by(|a, b| {
        let p = |x: &super::PoseInfo| x.probability.solid_angle.unwrap_or(0.0);
        p(a).total_cmp(&p(b))
    })?;
    let mut followed = *belief.iter().find(|p| p.face == most_probable.face)?;
    let start = followed;
    let initial_states = distinct(&belief);
    let mut story = Vec::new();
    // The initial push is the first step: the replay's initial poses are its outcome.
    for (index, step) in steps.iter().enumerate().skip(1) {
        let command = step.command();
        belief = belief
            .iter()
            .map(|&p| replay.step(p, command))
            .collect::<Result<_, _>>()
            .ok()?;
        followed = replay.step(followed, command).ok()?;
        story.push(StoryStep {
            index,
            action: step.action,
            angle: step.angle,
            interval: step.interval,
            states_after: distinct(&belief),
            pose: followed,
        });
    }
    Some(Storyboard {
        kind,
        start,
        initial_states,
        steps: story,
    })
}

/// Distinct (face, edge) states among `poses`.
fn distinct(poses: &[Pose]) -> usize {
    let mut keys: Vec<(usize, Option<EdgeId>)> = poses.iter().map(|p| (p.face.0, p.edge)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}
