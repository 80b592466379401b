//! Feeder-design sweeps: how well candidate devices orient a whole part library.
//!
//! A feeder designer compares devices, not parts. A [`Design`] is one candidate device: its jaw
//! (a single flat pushing jaw, or a parallel-jaw gripper, which can also push with one jaw), the
//! rotations it can command (a fence limited to ±`max_rotation`, or indexed in steps), whether it
//! can tilt, its tilt limit and resolution ([`crate::plan::DeviceLimits`]). [`run_sweep`] plans
//! every part for every design — the shortest plan of [`crate::plan`] with that design's actions
//! and limits, and its robustness margin ([`crate::margin`], angles fixed) — and for the paper's
//! method the fraction of α_T ∈ [0, 2π) for which its Theorem holds at the design's tilt limit
//! ([`crate::transfer`]; the paper's device is a free flat jaw, so that fraction ignores fence
//! restrictions). [`SweepReport`] gives per design: the fraction of parts orientable (uniquely,
//! up to symmetry), the median and p90 plan length, the median margins and the mean α_T
//! fraction.
//!
//! # Execution
//! The sweep runs on the batch engine ([`crate::batch::run_batch_with`]) with its own analyzer:
//! parts are loaded once and evaluated for every design on one worker, parts in parallel on
//! rayon, in input order for any thread count; a part that cannot be read, panics or exceeds the
//! time limit becomes one row with its error (counted as `rejected` for every design). Plan
//! searches run under a small budget by default ([`SweepOptions::default`]): a design whose search
//! runs out is counted `budget_exhausted`, never "not orientable". Monte Carlo checks of the
//! margins are off by default (the linearised margin is what is compared; [`crate::margin`]
//! documents how it was checked).
//!
//! # Designs from a file
//! [`DesignFile`] is JSON, angles in degrees:
//!
//! ```json
//! {"designs": [
//!   {"name": "free pusher", "jaw": "pusher"},
//!   {"name": "fence ±45°, 15° steps", "jaw": "pusher", "max_rotation_deg": 45, "rotation_step_deg": 15},
//!   {"name": "gripper, 60° tilt", "jaw": "gripper", "max_tilt_deg": 60, "tilt_step_deg": 5},
//!   {"name": "pusher without tilt", "jaw": "pusher", "tilt": false},
//!   {"name": "narrow fence, half a diagonal wide", "jaw": "pusher", "jaw_width": 0.5}
//! ]}
//! ```
//!
//! Omitted fields take the paper's device: any rotation, tilting up to 90°, continuous. The jaw's
//! width does not change the plans (the model's pushes are those of a jaw that reaches the whole
//! footprint); each design counts the plans whose pushes need a wider jaw ([`crate::reach`]).

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::output::json_name;
use thiserror::Error;

use crate::analysis::Mechanics;
use crate::batch::{
    csv_quote, run_batch_with, Analyzed, Analyzer, BatchError, BatchOptions, Quantiles, Row,
    RowError,
};
use crate::deadline::{Deadline, Expired};
use crate::device::{Device, DeviceLimits, JawAfterTilt, TiltModel};
use crate::impact::plan_kick;
use crate::margin::{plan_margin_until, MarginOptions};
use crate::part::Part;
use crate::plan::{shortest_plan, ActionSet, Goal, PlanOptions, PlanStatus, Step};
use crate::reach::plan_jaw_reach;
use crate::replay::{Command, Replay};

/// Version of the JSON of [`SweepReport`].
pub const SWEEP_SCHEMA_VERSION: u32 = 1;

/// A sweep failure before or around the runs (a part's failure is a row, not an error).
#[derive(Debug, Error)]
pub enum SweepError {
    /// The design file could not be read.
    #[error("{path}: cannot read the design file: {message}")]
    ReadDesigns {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The design file is not valid JSON of the documented form.
    #[error("{path}: not a design file: {message}")]
    ParseDesigns {
        /// The file.
        path: PathBuf,
        /// The cause, with line and column.
        message: String,
    },
    /// A design is out of range.
    #[error("design {name:?}: {message}")]
    InvalidDesign {
        /// The design's name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// No design to evaluate.
    #[error("no design given")]
    NoDesign,
    /// The batch engine failed (input folder, thread pool).
    #[error(transparent)]
    Batch(#[from] BatchError),
}

/// The jaw of a design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Jaw {
    /// A single flat pushing jaw: pushes.
    Pusher,
    /// A parallel-jaw gripper: squeezes, and pushes with one jaw.
    Gripper,
}

/// One candidate device, angles in radians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Name shown in the table and the CSV.
    pub name: String,
    /// The jaw.
    pub jaw: Jaw,
    /// Whether the device can tilt.
    pub tilt: bool,
    /// The device: tilt range and model, accuracy, jaw friction, rotation range and steps, tilt
    /// resolution.
    pub device: Device,
}

impl Design {
    /// The paper's device: a free flat jaw tilting continuously up to 90°.
    pub fn paper() -> Design {
        let mut d = Design {
            name: String::new(),
            jaw: Jaw::Pusher,
            tilt: true,
            device: Device::default(),
        };
        d.name = d.auto_name();
        d
    }

    /// The actions the design offers after the initial push.
    pub fn actions(&self) -> ActionSet {
        ActionSet {
            push: true,
            tilt: self.tilt,
            squeeze: self.jaw == Jaw::Gripper,
        }
    }

    /// The planner options of this design on top of `base` (budgets, costs).
    pub fn plan_options(&self, base: &PlanOptions) -> PlanOptions {
        let mut o = base.device(self.device);
        o.actions = self.actions();
        o
    }

    /// A name from the design's parameters, e.g. `pusher ±45° /15° tilt≤90°`.
    pub fn auto_name(&self) -> String {
        let mut s = match self.jaw {
            Jaw::Pusher => "pusher".to_string(),
            Jaw::Gripper => "gripper".to_string(),
        };
        let limits = &self.device.limits;
        if limits.max_rotation < PI {
            s.push_str(&format!(" ±{}°", deg(limits.max_rotation)));
        }
        if let Some(st) = limits.rotation_step {
            s.push_str(&format!(" /{}°", deg(st)));
        }
        if self.tilt {
            s.push_str(&format!(" tilt≤{}°", deg(self.device.max_tilt)));
            if self.device.tilt_model != TiltModel::Rolling {
                s.push_str(&format!(" ({})", self.device.tilt_model.name()));
            }
            if let Some(st) = limits.tilt_step {
                s.push_str(&format!(" /{}°", deg(st)));
            }
        } else {
            s.push_str(" no tilt");
        }
        let base = Device::default();
        if self.device.jaw_height != base.jaw_height {
            s.push_str(&format!(" jaw {}d high", self.device.jaw_height));
        }
        if self.device.jaw_width != base.jaw_width {
            s.push_str(&format!(" jaw {}d wide", self.device.jaw_width));
        }
        if self.device.table_friction != base.table_friction {
            s.push_str(&format!(" table μ {}", self.device.table_friction));
        }
        if self.device.release_yaw != base.release_yaw {
            s.push_str(&format!(" release yaw {}°", deg(self.device.release_yaw)));
        }
        if self.device.jaw_speed != base.jaw_speed {
            s.push_str(&format!(" jaw {} d/s", self.device.jaw_speed));
        }
        s
    }

    /// Checks the design through the planner's option checks.
    pub fn validate(&self) -> Result<(), SweepError> {
        self.plan_options(&PlanOptions::default())
            .validate()
            .map_err(|e| SweepError::InvalidDesign {
                name: self.name.clone(),
                message: e.to_string(),
            })
    }
}

/// Degrees, printed without trailing zeros.
fn deg(radians: f64) -> String {
    let d = radians.to_degrees();
    let r = (d * 1000.0).round() / 1000.0;
    format!("{r}")
}

/// One design as written in a design file (degrees; omitted fields take the paper's device).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Name (default: built from the parameters).
    #[serde(default)]
    pub name: Option<String>,
    /// `pusher` (default) or `gripper`.
    #[serde(default = "default_jaw")]
    pub jaw: Jaw,
    /// Whether the device can tilt (default true).
    #[serde(default = "default_true")]
    pub tilt: bool,
    /// Largest tilt, degrees (default 90).
    #[serde(default = "default_max_tilt")]
    pub max_tilt_deg: f64,
    /// Tilt resolution, degrees (default continuous).
    #[serde(default)]
    pub tilt_step_deg: Option<f64>,
    /// Largest rotation between actions, degrees (default 180: any).
    #[serde(default = "default_max_rotation")]
    pub max_rotation_deg: f64,
    /// Rotation steps, degrees (default continuous).
    #[serde(default)]
    pub rotation_step_deg: Option<f64>,
    /// `rolling` (default) or `pivot` (the paper's Eq. 2).
    #[serde(default)]
    pub tilt_model: Option<TiltModel>,
    /// `stays` (default) or `far_side`.
    #[serde(default)]
    pub jaw_after_tilt: Option<JawAfterTilt>,
    /// Accuracy of every jaw turn, degrees (default 0.5).
    #[serde(default)]
    pub jaw_accuracy_deg: Option<f64>,
    /// Accuracy of every tilt, degrees (default 0.5).
    #[serde(default)]
    pub tilt_accuracy_deg: Option<f64>,
    /// Friction coefficient between jaw and part (default 0.03).
    #[serde(default)]
    pub jaw_friction: Option<f64>,
    /// Height of the jaw above the table, relative to the part's diagonal (default 0.02; 0 is the
    /// paper's jaw).
    #[serde(default)]
    pub jaw_height: Option<f64>,
    /// Width of the jaw's face, relative to the part's diagonal (default 4: wider than any part).
    #[serde(default)]
    pub jaw_width: Option<f64>,
    /// Friction coefficient between part and table (default 0.4).
    #[serde(default)]
    pub table_friction: Option<f64>,
    /// How far a part released from a tilt may land turned about the vertical, degrees (default
    /// 3.5).
    #[serde(default)]
    pub release_yaw_deg: Option<f64>,
    /// Speed the jaw is driven at, diagonals per second of the part scaled to a 1 m diagonal
    /// (default 0.25; [`crate::device::SPEED_SCALE`]).
    #[serde(default)]
    pub jaw_speed: Option<f64>,
}

fn default_jaw() -> Jaw {
    Jaw::Pusher
}
fn default_true() -> bool {
    true
}
fn default_max_tilt() -> f64 {
    90.0
}
fn default_max_rotation() -> f64 {
    180.0
}

impl DesignSpec {
    /// The design in radians, checked.
    pub fn design(&self) -> Result<Design, SweepError> {
        let base = Device::default();
        let mut d = Design {
            name: String::new(),
            jaw: self.jaw,
            tilt: self.tilt,
            device: Device {
                max_tilt: self.max_tilt_deg.to_radians(),
                tilt_model: self.tilt_model.unwrap_or(base.tilt_model),
                jaw_after_tilt: self.jaw_after_tilt.unwrap_or(base.jaw_after_tilt),
                jaw_accuracy: self
                    .jaw_accuracy_deg
                    .map_or(base.jaw_accuracy, f64::to_radians),
                tilt_accuracy: self
                    .tilt_accuracy_deg
                    .map_or(base.tilt_accuracy, f64::to_radians),
                jaw_friction: self.jaw_friction.unwrap_or(base.jaw_friction),
                jaw_height: self.jaw_height.unwrap_or(base.jaw_height),
                jaw_width: self.jaw_width.unwrap_or(base.jaw_width),
                table_friction: self.table_friction.unwrap_or(base.table_friction),
                release_yaw: self
                    .release_yaw_deg
                    .map_or(base.release_yaw, f64::to_radians),
                jaw_speed: self.jaw_speed.unwrap_or(base.jaw_speed),
                limits: DeviceLimits {
                    max_rotation: self.max_rotation_deg.to_radians(),
                    rotation_step: self.rotation_step_deg.map(f64::to_radians),
                    tilt_step: self.tilt_step_deg.map(f64::to_radians),
                },
            },
        };
        d.name = self.name.clone().unwrap_or_else(|| d.auto_name());
        d.validate()?;
        Ok(d)
    }
}

/// A design file: `{"designs": [DesignSpec, …]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// The designs, in table order.
    pub designs: Vec<DesignSpec>,
}

impl DesignFile {
    /// Reads and checks a design file.
    pub fn read(path: &Path) -> Result<Vec<Design>, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::ReadDesigns {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let file: DesignFile =
            serde_json::from_str(&text).map_err(|e| SweepError::ParseDesigns {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        let designs = file
            .designs
            .iter()
            .map(DesignSpec::design)
            .collect::<Result<Vec<_>, _>>()?;
        if designs.is_empty() {
            return Err(SweepError::NoDesign);
        }
        Ok(designs)
    }
}

/// How a sweep runs. Defaults: the plan search's default budget ([`PlanOptions::default`]:
/// [`crate::plan::DEFAULT_PLAN_BUDGET_WORK`] state transitions, 100 000 beliefs, a 60 s safety
/// net) per design and part, as every command — the work and belief counts are what bind, so
/// results do not depend on the machine's load or the thread count (beyond the budget a part gets
/// the pair-merging plan, `shortest: false`); margins by the linearised programs only (no Monte
/// Carlo); the batch defaults otherwise.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Parts, threads, time limit per part (all designs of a part count against it), progress.
    pub batch: BatchOptions,
    /// Budgets and costs of every plan search (actions and limits come from the design).
    pub plan: PlanOptions,
    /// Margin settings; `None` skips margins.
    pub margin: Option<MarginOptions>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            batch: BatchOptions::new(),
            plan: PlanOptions::default(),
            margin: Some(MarginOptions::default().draws(0)),
        }
    }
}

/// The result of one design on one part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Plan status (`found`, `not_orientable`, `budget_exhausted`); `None` when the planner
    /// could not model the part (`error` says why).
    pub status: Option<PlanStatus>,
    /// Unique or up to symmetry.
    pub goal: Option<Goal>,
    /// Plan length, initial push included.
    pub length: Option<usize>,
    /// Whether the plan verified.
    pub verified: bool,
    /// Whether the plan is proven shortest (false for a pair-merging plan found after the search
    /// ran out of budget, see [`crate::plan::PlanResult::shortest`]).
    #[serde(default)]
    pub shortest: bool,
    /// Jaw-angle margin, degrees.
    pub angle_margin_deg: Option<f64>,
    /// Centre-of-mass margin relative to the hull diagonal.
    pub com_margin_rel: Option<f64>,
    /// Fraction of α_T ∈ [0, 2π) for which the paper's Theorem holds at this design's tilt limit
    /// (`None` when the paper's mechanics could not be evaluated).
    pub alpha_t_fraction: Option<f64>,
    /// For a found plan: whether the device's jaw is faster than the least kick speed of the
    /// faces its pushes meet, so that the jaw's impact may tip the part over
    /// ([`crate::impact`]; null without a found plan).
    #[serde(default)]
    pub kick_exceeded: Option<bool>,
    /// For a found plan: whether that verdict flips inside the part's physical tolerances
    /// ([`crate::impact::PlanKick::fragile`]; null without a found plan).
    #[serde(default)]
    pub kick_fragile: Option<bool>,
    /// For a found plan: whether the design's jaw is narrower than its pushes and squeezes need
    /// to reach every point the model touches ([`crate::reach`]; null without a found plan).
    #[serde(default)]
    pub jaw_narrow: Option<bool>,
    /// For a found plan: whether that verdict flips inside the part's physical tolerances
    /// ([`crate::reach::JawReach::fragile`]; null without a found plan).
    #[serde(default)]
    pub jaw_reach_fragile: Option<bool>,
    /// Why the planner or the paper's mechanics failed on this part.
    pub error: Option<String>,
}

/// The analyzer of a sweep: every design on one part, as a JSON array of [`Cell`]s.
fn sweep_analyzer(designs: Arc<Vec<Design>>, options: SweepOptions) -> Analyzer {
    Arc::new(move |path, part_options, deadline| {
        let part =
            Part::load_until(path, part_options, deadline).map_err(|e| RowError::part(path, e))?;
        let cells = evaluate_until(&part, &designs, &options, deadline).map_err(|Expired| {
            RowError::new(
                "timeout",
                format!(
                    "{}: sweep stopped at its time limit per part",
                    path.display()
                ),
            )
        })?;
        serde_json::to_value(&cells)
            .map(Analyzed::document)
            .map_err(|e| {
                RowError::new(
                    "serialize",
                    format!(
                        "{}: sweep cells could not be serialised: {e}",
                        path.display()
                    ),
                )
            })
    })
}

/// Every design on one loaded part (the paper's Theorem once per distinct tilt limit).
pub fn evaluate(part: &Part, designs: &[Design], options: &SweepOptions) -> Vec<Cell> {
    match evaluate_until(part, designs, options, &Deadline::none()) {
        Ok(cells) => cells,
        Err(Expired) => unreachable!("no deadline"),
    }
}

/// [`evaluate`] that stops once `deadline` passes: it is looked at before every design, caps
/// every plan search's wall-time budget and bounds the margins' Monte Carlo check.
pub fn evaluate_until(
    part: &Part,
    designs: &[Design],
    options: &SweepOptions,
    deadline: &Deadline,
) -> Result<Vec<Cell>, Expired> {
    let land = part.landscape();
    let mechanics = Mechanics::new(&land);
    let mut theorem_fraction: BTreeMap<(u64, TiltModel, JawAfterTilt), Result<f64, String>> =
        BTreeMap::new();
    designs
        .iter()
        .map(|d| {
            deadline.check()?;
            let fraction = theorem_fraction
                .entry((
                    d.device.max_tilt.to_bits(),
                    d.device.tilt_model,
                    d.device.jaw_after_tilt,
                ))
                .or_insert_with(|| match &mechanics {
                    Ok(m) => {
                        let t = m.theorem(&land, &d.device);
                        // A fold from +0.0: an empty f64 sum is −0.0.
                        let covered = t
                            .alpha_t_intervals
                            .iter()
                            .fold(0.0, |a, iv| a + (iv[1] - iv[0]).max(0.0));
                        Ok(covered.min(TAU) / TAU)
                    }
                    Err(e) => Err(format!("paper's mechanics: {e}")),
                })
                .clone();
            let mut cell = Cell {
                status: None,
                goal: None,
                length: None,
                verified: false,
                shortest: false,
                angle_margin_deg: None,
                com_margin_rel: None,
                alpha_t_fraction: fraction.as_ref().ok().copied(),
                kick_exceeded: None,
                kick_fragile: None,
                jaw_narrow: None,
                jaw_reach_fragile: None,
                error: fraction.err(),
            };
            let mut plan_options = d.plan_options(&options.plan);
            plan_options.budget_seconds = deadline.cap_seconds(plan_options.budget_seconds);
            if plan_options.budget_seconds <= 0.0 {
                return Err(Expired);
            }
            match shortest_plan(&land, &plan_options) {
                Ok(r) => {
                    cell.status = Some(r.status);
                    cell.goal = Some(r.goal);
                    cell.length = r.length;
                    cell.verified = r.verified;
                    cell.shortest = r.shortest;
                    if r.status == PlanStatus::Found {
                        let commands: Vec<Command> = r.steps.iter().map(Step::command).collect();
                        let mut replay = Replay::new(&land, &d.device);
                        let kick = plan_kick(&land, &mut replay, &commands, &d.device);
                        cell.kick_exceeded = kick.map(|k| k.exceeded);
                        cell.kick_fragile = kick.map(|k| k.fragile);
                        let reach = plan_jaw_reach(&land, &mut replay, &commands, &d.device);
                        cell.jaw_narrow = reach.map(|r| r.narrow);
                        cell.jaw_reach_fragile = reach.map(|r| r.fragile);
                    }
                    if let (PlanStatus::Found, Some(m)) = (r.status, &options.margin) {
                        let m = m.clone().device(d.device);
                        if let Ok(margin) = plan_margin_until(&land, &r.steps, &m, deadline) {
                            cell.angle_margin_deg = margin.margin.angle_deg;
                            cell.com_margin_rel = margin.margin.com.map(|c| c / land.hull.diagonal);
                        }
                    }
                }
                Err(e) => cell.error = Some(format!("planner: {e}")),
            }
            Ok(cell)
        })
        .collect()
}

/// One part of a sweep: its cells, or why it has none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartRow {
    /// The part's path.
    pub path: String,
    /// Wall-clock seconds for all designs.
    pub seconds: f64,
    /// One cell per design, in design order (empty when the part was rejected).
    pub cells: Vec<Cell>,
    /// Why the part was rejected (unreadable, invalid, panic, timeout).
    pub error: Option<RowError>,
}

/// The summary of one design over the library.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSummary {
    /// The design.
    pub design: Design,
    /// Parts in the sweep.
    pub parts: usize,
    /// Parts rejected before planning (for every design alike).
    pub rejected: usize,
    /// Parts the planner could not model.
    pub planner_errors: usize,
    /// Plans found with a unique goal.
    pub unique: usize,
    /// Plans found up to symmetry.
    pub up_to_symmetry: usize,
    /// Proven not orientable with this design.
    pub not_orientable: usize,
    /// Search budget exhausted.
    pub budget_exhausted: usize,
    /// (unique + up to symmetry) / analysed parts (parts not rejected).
    pub fraction_orientable: Option<f64>,
    /// unique / analysed parts.
    pub fraction_unique: Option<f64>,
    /// up to symmetry / analysed parts.
    pub fraction_up_to_symmetry: Option<f64>,
    /// Plan lengths of the found plans.
    pub length: Option<Quantiles>,
    /// Jaw-angle margins (degrees) of the found plans.
    pub angle_margin_deg: Option<Quantiles>,
    /// Centre-of-mass margins (relative to the hull diagonal) of the found plans.
    pub com_margin_rel: Option<Quantiles>,
    /// Mean over analysed parts of the fraction of α_T for which the paper's Theorem holds.
    pub mean_alpha_t_fraction: Option<f64>,
    /// Analysed parts for which the Theorem holds for some α_T.
    pub theorem_parts: usize,
    /// Found plans in which the jaw's impact may tip the part over at the design's jaw speed
    /// ([`Cell::kick_exceeded`]).
    pub kick_exceeded: usize,
    /// Found plans whose jaw is clear of the impact on the part as drawn but not on every part
    /// within its tolerances ([`Cell::kick_fragile`]).
    pub kick_fragile: usize,
    /// Found plans whose pushes or squeezes need a wider jaw than the design's
    /// ([`Cell::jaw_narrow`]).
    pub jaw_narrow: usize,
    /// Found plans whose jaw reaches across the part as drawn but not across every part within
    /// its tolerances ([`Cell::jaw_reach_fragile`]).
    pub jaw_reach_fragile: usize,
}

/// The whole sweep: per-design summaries (the table) and per-part rows (the CSV).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// Always [`SWEEP_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// One summary per design, in design order.
    pub designs: Vec<DesignSummary>,
    /// One row per part, in path order.
    pub parts: Vec<PartRow>,
    /// Wall-clock seconds of the whole sweep.
    pub seconds: f64,
}

/// Runs every design on every part under `inputs` (module doc).
///
/// Errors: no design, an invalid design, or a run-level batch failure (an unreadable input
/// folder). Part failures are rows.
pub fn run_sweep(
    inputs: &[PathBuf],
    designs: &[Design],
    options: &SweepOptions,
) -> Result<SweepReport, SweepError> {
    if designs.is_empty() {
        return Err(SweepError::NoDesign);
    }
    for d in designs {
        d.validate()?;
    }
    let started = std::time::Instant::now();
    let analyzer = sweep_analyzer(Arc::new(designs.to_vec()), options.clone());
    let mut rows: Vec<Row> = Vec::new();
    run_batch_with(inputs, &options.batch, &mut rows, analyzer)?;
    let parts: Vec<PartRow> = rows.into_iter().map(part_row).collect();
    let summaries = designs
        .iter()
        .enumerate()
        .map(|(i, d)| summarise(d, i, &parts))
        .collect();
    Ok(SweepReport {
        schema_version: SWEEP_SCHEMA_VERSION,
        designs: summaries,
        parts,
        seconds: started.elapsed().as_secs_f64(),
    })
}

fn part_row(r: Row) -> PartRow {
    let mut error = r.error;
    let cells = match r.analysis.map(serde_json::from_value::<Vec<Cell>>) {
        Some(Ok(c)) => c,
        Some(Err(e)) => {
            error.get_or_insert(RowError::new(
                "serialize",
                format!("{}: sweep cells unreadable: {e}", r.path),
            ));
            Vec::new()
        }
        None => Vec::new(),
    };
    PartRow {
        path: r.path,
        seconds: r.seconds,
        cells,
        error,
    }
}

fn summarise(design: &Design, i: usize, parts: &[PartRow]) -> DesignSummary {
    let cells: Vec<&Cell> = parts.iter().filter_map(|p| p.cells.get(i)).collect();
    let analysed = cells.len();
    let count = |f: &dyn Fn(&Cell) -> bool| cells.iter().filter(|c| f(c)).count();
    let found = |c: &Cell, g: Goal| c.status == Some(PlanStatus::Found) && c.goal == Some(g);
    let unique = count(&|c| found(c, Goal::Unique));
    let up_to_symmetry = count(&|c| found(c, Goal::UniqueUpToSymmetry));
    let frac = |n: usize| (analysed > 0).then(|| n as f64 / analysed as f64);
    let values = |f: &dyn Fn(&Cell) -> Option<f64>| -> Vec<f64> {
        cells
            .iter()
            .filter(|c| c.status == Some(PlanStatus::Found))
            .filter_map(|c| f(c))
            .collect()
    };
    let fractions: Vec<f64> = cells.iter().filter_map(|c| c.alpha_t_fraction).collect();
    DesignSummary {
        design: design.clone(),
        parts: parts.len(),
        rejected: parts.len() - analysed,
        planner_errors: count(&|c| c.status.is_none()),
        unique,
        up_to_symmetry,
        not_orientable: count(&|c| c.status == Some(PlanStatus::NotOrientable)),
        budget_exhausted: count(&|c| c.status == Some(PlanStatus::BudgetExhausted)),
        fraction_orientable: frac(unique + up_to_symmetry),
        fraction_unique: frac(unique),
        fraction_up_to_symmetry: frac(up_to_symmetry),
        length: Quantiles::of(&values(&|c| c.length.map(|l| l as f64))),
        angle_margin_deg: Quantiles::of(&values(&|c| c.angle_margin_deg)),
        com_margin_rel: Quantiles::of(&values(&|c| c.com_margin_rel)),
        mean_alpha_t_fraction: (!fractions.is_empty())
            .then(|| fractions.iter().sum::<f64>() / fractions.len() as f64),
        theorem_parts: fractions.iter().filter(|&&f| f > 0.0).count(),
        kick_exceeded: count(&|c| c.kick_exceeded == Some(true)),
        kick_fragile: count(&|c| c.kick_fragile == Some(true)),
        jaw_narrow: count(&|c| c.jaw_narrow == Some(true)),
        jaw_reach_fragile: count(&|c| c.jaw_reach_fragile == Some(true)),
    }
}

/// The columns of [`SweepReport::write_csv`]: one line per (part, design).
pub const SWEEP_CSV_COLUMNS: [&str; 12] = [
    "path",
    "design",
    "status",
    "goal",
    "length",
    "verified",
    "shortest",
    "angle_margin_deg",
    "com_margin_rel",
    "alpha_t_fraction",
    "seconds",
    "error",
];

impl SweepReport {
    /// Writes the CSV: a header, then one line per part and design in path then design order; a
    /// rejected part has one line per design with its error.
    pub fn write_csv(&self, out: &mut dyn std::io::Write) -> std::io::Result<()> {
        writeln!(out, "{}", SWEEP_CSV_COLUMNS.join(","))?;
        let opt = |v: Option<String>| v.unwrap_or_default();
        for p in &self.parts {
            for (i, d) in self.designs.iter().enumerate() {
                let cell = p.cells.get(i);
                let error = p
                    .error
                    .as_ref()
                    .map(|e| format!("{}: {}", e.kind, e.message))
                    .or_else(|| cell.and_then(|c| c.error.clone()));
                let status = match (cell.and_then(|c| c.status), &p.error) {
                    (Some(s), _) => json_name(&s),
                    (None, Some(e)) => e.kind.clone(),
                    (None, None) => "planner_error".into(),
                };
                let fields = [
                    p.path.clone(),
                    d.design.name.clone(),
                    status,
                    opt(cell.and_then(|c| c.goal).map(|g| json_name(&g))),
                    opt(cell.and_then(|c| c.length).map(|l| l.to_string())),
                    opt(cell.map(|c| c.verified.to_string())),
                    opt(cell.map(|c| c.shortest.to_string())),
                    opt(cell
                        .and_then(|c| c.angle_margin_deg)
                        .map(|v| format!("{v:.6}"))),
                    opt(cell
                        .and_then(|c| c.com_margin_rel)
                        .map(|v| format!("{v:.6}"))),
                    opt(cell
                        .and_then(|c| c.alpha_t_fraction)
                        .map(|v| format!("{v:.6}"))),
                    format!("{:.3}", p.seconds),
                    opt(error),
                ];
                let line: Vec<String> = fields.iter().map(|f| csv_quote(f)).collect();
                writeln!(out, "{}", line.join(","))?;
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for SweepReport {
    /// The design table: one line per design.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pct = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.1}%", 100.0 * v));
        let q = |x: &Option<Quantiles>, p: fn(&Quantiles) -> f64, digits: usize| {
            x.as_ref()
                .map_or("-".to_string(), |q| format!("{:.*}", digits, p(q)))
        };
        let width = self
            .designs
            .iter()
            .map(|d| d.design.name.chars().count())
            .max()
            .unwrap_or(6)
            .max(6);
        writeln!(
            f,
            "{:<width$}  {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>8} {:>8} {:>7} {:>6}",
            "design",
            "parts",
            "orient",
            "unique",
            "symm",
            "no",
            "budget",
            "len50",
            "len90",
            "ε_α°50",
            "α_T",
            "narrow"
        )?;
        for d in &self.designs {
            writeln!(
                f,
                "{:<width$}  {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>8} {:>8} {:>7} {:>6}",
                d.design.name,
                d.parts - d.rejected,
                pct(d.fraction_orientable),
                pct(d.fraction_unique),
                pct(d.fraction_up_to_symmetry),
                d.not_orientable,
                d.budget_exhausted,
                q(&d.length, |q| q.median, 1),
                q(&d.length, |q| q.p90, 1),
                q(&d.angle_margin_deg, |q| q.median, 3),
                pct(d.mean_alpha_t_fraction),
                d.jaw_narrow,
            )?;
        }
        let rejected = self.designs.first().map_or(0, |d| d.rejected);
        writeln!(
            f,
            "{} parts ({rejected} rejected), {} designs, {:.1} s. orient = found plans (unique + up to symmetry) per analysed part; no = not orientable; budget = search budget exhausted; len = plan length median/p90; ε_α°50 = median jaw-angle margin; α_T = mean fraction of α_T where the paper's Theorem holds; narrow = found plans whose pushes or squeezes need a wider jaw than the design's (the model does not describe them).",
            self.parts.len(),
            self.designs.len(),
            self.seconds
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_specs_default_to_the_paper_device() {
        let f: DesignFile = serde_json::from_str(r#"{"designs": [{}]}"#).unwrap();
        let d = f.designs[0].design().unwrap();
        assert_eq!(d, Design::paper());
        assert_eq!(d.name, "pusher tilt≤90°");
    }

    #[test]
    fn bad_designs_are_errors_naming_the_design() {
        let spec = DesignSpec {
            name: Some("fence".into()),
            rotation_step_deg: Some(-5.0),
            ..serde_json::from_str("{}").unwrap()
        };
        let e = spec.design().unwrap_err().to_string();
        assert!(e.contains("fence") && e.contains("rotation_step"), "{e}");
        let unknown: Result<DesignFile, _> =
            serde_json::from_str(r#"{"designs": [{"max_tilt": 60}]}"#);
        assert!(unknown.is_err(), "unknown fields are refused, not ignored");
    }

    #[test]
    fn auto_names_show_the_limits() {
        let d = DesignSpec {
            jaw: Jaw::Gripper,
            max_rotation_deg: 45.0,
            rotation_step_deg: Some(15.0),
            tilt_step_deg: Some(5.0),
            max_tilt_deg: 60.0,
            jaw_height: Some(0.05),
            jaw_width: Some(0.5),
            table_friction: Some(0.2),
            ..serde_json::from_str("{}").unwrap()
        }
        .design()
        .unwrap();
        assert_eq!(
            d.name,
            "gripper ±45° /15° tilt≤60° /5° jaw 0.05d high jaw 0.5d wide table μ 0.2"
        );
        assert_eq!(d.device.jaw_height, 0.05);
        assert_eq!(d.device.jaw_width, 0.5);
        assert_eq!(d.device.table_friction, 0.2);
        assert!(d.actions().squeeze && d.actions().push && d.actions().tilt);
    }
}
