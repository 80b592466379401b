//! Shortest sensorless plans: the fewest pushes, tilts (and optionally squeezes) that bring a part from *any* resting
//! pose into one known pose (or one pose up to the part's symmetry), found by search in the space
//! of beliefs, then verified by replay.
//!
//! The paper (*A New Practical Strategy to Localize a 3D Object without Sensors*, §II) builds one
//! particular plan: the Orientation-fixed Strategy (repeated pushes, §II.A) followed by rotations
//! about the jaw-aligned edge along a loop of its transference graph G_S (§II.B). Its Theorem
//! gives sufficient conditions. Here we search instead for a **shortest** plan over the same
//! actions, in the style of Goldberg 1993 (*Orienting polygonal parts without sensors*: a
//! breadth-first search over sets of orientations) and Berretty, Overmars and van der Stappen
//! 2002 (*Orienting polyhedral parts by pushing*), which shows that a polyhedron with n stable
//! poses can always be oriented by O(n) pushes in their model.
//!
//! # Model and conventions
//! * A **state** is a stable face resting on the table with one of its edges flush with the jaw
//!   ([`PlanModel`]); after a tip that rolls on, a stable face with a known continuous turn. The
//!   part's initial pose is unknown (face and turn), so the plan opens with a push from any jaw
//!   angle, after which the **belief** is every (stable face, stable edge of its push function).
//! * **Push P(α)**: the jaw turns by α about the vertical, **relative to its current normal,
//!   positive counter-clockwise seen from above**, then pushes until an edge ends flush
//!   ([`crate::planar`], Mason's rule). α is reported in (−π, π] radians.
//! * **Tilt T(θ)**: the part is rotated by θ ∈ (0, `max_tilt`] **about the ground edge along the
//!   jaw, lifting the resting face**, and released ([`crate::tip`], the paper's Eq. 2). Radians.
//! * **Squeeze S(α)** (optional, [`ActionSet::squeeze`]): a parallel-jaw gripper whose
//!   **reference jaw** is turned by α like the flat jaw, then closes (Goldberg 1993 §3). The part
//!   turns to a minimum of its diameter function; afterwards the reference jaw is the current jaw
//!   ([`PlanModel`] says why this keeps every state of a belief in one frame). Radians.
//! * A restricted device ([`DeviceLimits`]: fences within ±`max_rotation`, indexed rotations,
//!   tilt resolution) only removes parameters; the search is otherwise the same.
//! * Each reported step carries the open **interval** of parameters with the same effect on every
//!   state (push intervals unwrapped around α, so they may extend past ±π). The parameter is the
//!   interval's centre and never within [`Tolerances::angle`](crate::Tolerances) of its ends, so no
//!   step of a plan is a tie. The initial push has α = 0 and interval [−π, π] (any angle).
//!
//! # Search
//! [`search::shortest`] (uniform-cost; breadth-first with unit costs) over canonical beliefs,
//! with the part's rotational symmetry group ([`symmetry_group`]) quotiented out: for a symmetric part
//! the goal is a single state **up to symmetry** ([`Goal::UniqueUpToSymmetry`]), since poses
//! related by a symmetry can never be told apart. Among plans of least cost the one whose
//! narrowest interval is widest is returned. An exhausted reachable belief space is a proof, in
//! this model, that no plan exists ([`PlanStatus::NotOrientable`]); a search stopped by its
//! budget says [`PlanStatus::BudgetExhausted`], never "impossible".
//!
//! The search is A* guided by [`PairBounds`] (the cheapest way to merge each pair of states, a
//! consistent lower bound; a pair that can never be merged proves `not_orientable` at once), and
//! drops images that have a cheaper, no narrower subset image among the same belief's successors.
//!
//! **Beyond the budget.** The search is exponential; merging pairs is not. When the budget runs
//! out, [`merge_pairs`] builds a plan by repeatedly merging the closest pair of the belief along
//! its cheapest pair plan (Eppstein 1990's greedy synchronisation), which exists whenever no pair
//! is dead and every pair's next action applies to the whole belief. If its replay verifies it is
//! reported as `found` with [`PlanResult::shortest`] false (true only if its cost meets the lower
//! bound) and [`PlanResult::cost_lower_bound`] from the search's frontier and the pair bounds; a
//! merged plan that fails its replay is never reported as a plan (the status stays
//! `budget_exhausted` and the reason says why).
//!
//! Where the pair bounds themselves are out of reach (they are quadratic in the states), the pairs
//! of initial states on congruent faces are first explored one at a time for a dead one, a proof
//! of `not_orientable`. Then, as where the global merge stalls, [`merge_lazily`] merges one pair at
//! a time, exploring only that pair's closure until it meets a goal; its plans are longer, and a
//! dead pair of the initial belief met on the way proves `not_orientable` too. Either merged plan
//! is then shortened by [`shortcut`] (one action in place of several wherever it leads into a
//! subset of a later belief). The hunt takes at most half the work budget, the lazy merge and the
//! shortcuts at most the whole budget each, on top of the search's. The budget has three limits:
//! beliefs expanded, wall time and **work** (state transitions, [`PlanOptions::budget_work`]), the
//! last reproducible on any machine and at any load.
//!
//! **Growth.** The belief space is bounded by 2^N for N states (Σ over stable faces of their
//! edge counts, plus rolled states), and the reachable part grows roughly exponentially in the
//! number of states after the first push. Measured (opt-level 2, a loaded 2-core machine): a cube
//! or regular tetrahedron (1 state up to symmetry) expands nothing; the 1 × 1 × 2 box (3 states)
//! a handful; real parts with 4–6 stable faces and 13, 16, 24 states expanded about 200, 1 000
//! and 9 400 beliefs (30 ms, 0.1 s, 1 s); the paper's hexahedron (6 faces, 22 states) about
//! 2·10^5 expanded and 1.3·10^6 reached, ~35 s, beyond the default budget. Parts with dozens of
//! stable faces are mostly settled by the pair bounds (a dead pair) in milliseconds or run out of
//! budget.
//!
//! # Verification
//! Every found plan is replayed ([`verify_plan`]) from every initial state and from 3600 continuous
//! initial jaw angles per stable face, through the push functions and [`crate::tip::tilt`]
//! directly; [`PlanResult::verified`] is that result.
//!
//! Files: `model.rs` (states and actions), `search.rs` (generic search), `symmetry.rs`
//! (rotation group), `verify.rs` (replay), `partial.rs` (what a device without a plan can still
//! do), `pareto.rs` (length against accuracy), `nearby.rs` (what one changed setting buys),
//! `error.rs`.

use std::time::Duration;

use serde::{Deserialize, Serialize};

mod error;
mod model;
mod nearby;
mod pareto;
mod partial;
mod search;
mod symmetry;
mod verify;

pub use error::PlanError;
pub use model::{Action, FaceModel, Margins, PlanModel, State, StateId, StateKind, MAX_RELEASES};
pub use nearby::{changes, nearby_devices, Change, NearbyDevice, Setting, JAW_HEIGHTS};
pub use pareto::{length_against_accuracy, AccuracyPoint, ACCURACIES_DEG};
pub use partial::{
    dead_pair, initial_probabilities, without_plan, ClosedClass, DeadPair, FinalPose,
    MostProbablePlan, PairActions, PairState, PartialMethod, PartialPlan, WithoutPlan,
    MAX_GRAPH_STATES,
};
pub use search::{
    canonical, image, merge_lazily, merge_pairs, merge_partially, shortcut, shortest,
    shortest_guided, BeliefModel, Budget, Choice, LazyMerge, MergeOutcome, MergePlan, PairBounds,
    SearchOutcome, SearchStatus,
};
pub use symmetry::{
    symmetry_group, symmetry_of, symmetry_tolerance, Symmetry, SymmetryGroup, MAX_ORDER,
};
pub use verify::{verify_plan, verify_plan_to, Verification, REPLAY_FRACTIONS};

use crate::device::Device;
pub use crate::device::DeviceLimits;
use crate::hull::FaceId;
use crate::lift::PlanLift;
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::pose::{Stability, Transform};
use crate::replay::Command;
use crate::tip::Tilts;

/// Which actions a plan may use after its initial push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActionSet {
    /// Flat-jaw pushes P(α). Default: on.
    pub push: bool,
    /// Tilts T(θ) about the jaw-aligned edge. Default: on.
    pub tilt: bool,
    /// Parallel-jaw squeezes S(α). Default: off (the paper's device has one flat jaw).
    #[serde(default)]
    pub squeeze: bool,
}

impl Default for ActionSet {
    fn default() -> Self {
        ActionSet {
            push: true,
            tilt: true,
            squeeze: false,
        }
    }
}

/// Integer cost per action kind (positive). Integers make "equally short" exact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Costs {
    /// Cost of one push. Default: 1.
    pub push: u32,
    /// Cost of one tilt. Default: 1.
    pub tilt: u32,
    /// Cost of one squeeze. Default: 1.
    #[serde(default = "one")]
    pub squeeze: u32,
}

fn one() -> u32 {
    1
}

impl Default for Costs {
    fn default() -> Self {
        Costs {
            push: 1,
            tilt: 1,
            squeeze: 1,
        }
    }
}

/// Planner settings. Build with [`PlanOptions::default`] and the builder methods; checked once by
/// [`PlanOptions::validate`] (called by [`shortest_plan`]).
///
/// | field | default | range |
/// |---|---|---|
/// | `device` | [`Device::default`] | [`Device::validate`]: tilt range and model, accuracy, jaw friction, command limits |
/// | `actions` | push and tilt | at least one kind; squeezes optional |
/// | `costs` | 1 each | ≥ 1 |
/// | `budget_beliefs` | 100 000 | ≥ 1 beliefs expanded |
/// | `budget_seconds` | 60 | > 0 s of wall time for the pair bounds (at most half) and the search; the pair-merging fallback may take a tenth more: a safety net, the work budget binds first |
/// | `budget_work` | [`DEFAULT_PLAN_BUDGET_WORK`] | ≥ 1 state transitions for the pair bounds (at most half) and the search (None: no limit) |
/// | `dense_samples` | 3600 | ≥ 1 continuous initial jaw angles per stable face in verification |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanOptions {
    /// The device the plan is for.
    pub device: Device,
    /// Actions allowed after the initial push.
    pub actions: ActionSet,
    /// Cost per action kind.
    pub costs: Costs,
    /// Largest number of beliefs the search may expand.
    pub budget_beliefs: usize,
    /// Wall-time limit of the search, seconds.
    pub budget_seconds: f64,
    /// Largest number of state transitions the pair bounds and the search may compute (None: no
    /// limit). Unlike the other two limits it does not depend on the machine or its load, so a
    /// result under it is reproducible; one transition costs roughly 20–60 ns.
    #[serde(default)]
    pub budget_work: Option<u64>,
    /// Continuous initial jaw angles per stable face replayed by the verification.
    pub dense_samples: usize,
}

/// The plan search's default work budget (state transitions, [`PlanOptions::budget_work`]), the
/// same for `plan`, `analyze`, `batch` and `sweep`, so that one part and one set of settings get
/// one answer from every command, on any machine and at any load. A part whose shortest plan
/// needs more gets the pair-merging plan, marked `shortest: false` with a lower bound on the
/// shortest cost.
pub const DEFAULT_PLAN_BUDGET_WORK: u64 = 1_000_000;

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            device: Device::default(),
            actions: ActionSet::default(),
            costs: Costs::default(),
            budget_beliefs: 100_000,
            budget_seconds: 60.0,
            budget_work: Some(DEFAULT_PLAN_BUDGET_WORK),
            dense_samples: 3600,
        }
    }
}

impl PlanOptions {
    /// Sets the device's largest tilt (radians).
    pub fn max_tilt(mut self, radians: f64) -> Self {
        self.device.max_tilt = radians;
        self
    }
    /// Allows or forbids pushes after the initial one.
    pub fn push(mut self, on: bool) -> Self {
        self.actions.push = on;
        self
    }
    /// Allows or forbids tilts.
    pub fn tilt(mut self, on: bool) -> Self {
        self.actions.tilt = on;
        self
    }
    /// Allows or forbids squeezes.
    pub fn squeeze(mut self, on: bool) -> Self {
        self.actions.squeeze = on;
        self
    }
    /// Sets the cost of pushes and tilts (squeezes keep theirs).
    pub fn costs(mut self, push: u32, tilt: u32) -> Self {
        self.costs = Costs {
            push,
            tilt,
            ..self.costs
        };
        self
    }
    /// Sets the cost of squeezes.
    pub fn squeeze_cost(mut self, cost: u32) -> Self {
        self.costs.squeeze = cost;
        self
    }
    /// Sets the device.
    pub fn device(mut self, device: Device) -> Self {
        self.device = device;
        self
    }
    /// Sets what the device can command (its limits only).
    pub fn limits(mut self, limits: DeviceLimits) -> Self {
        self.device.limits = limits;
        self
    }
    /// Sets the budget of beliefs expanded.
    pub fn budget_beliefs(mut self, n: usize) -> Self {
        self.budget_beliefs = n;
        self
    }
    /// Sets the wall-time budget (seconds).
    pub fn budget_seconds(mut self, s: f64) -> Self {
        self.budget_seconds = s;
        self
    }
    /// Sets the work budget (state transitions; see [`PlanOptions::budget_work`]).
    pub fn budget_work(mut self, n: u64) -> Self {
        self.budget_work = Some(n);
        self
    }
    /// Sets the dense samples per face of the verification.
    pub fn dense_samples(mut self, n: usize) -> Self {
        self.dense_samples = n;
        self
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |option, detail: String| Err(PlanError::InvalidOption { option, detail });
        if let Err((field, detail)) = self.device.validate() {
            return bad(field, detail);
        }
        if !self.actions.push && !self.actions.tilt && !self.actions.squeeze {
            return bad("actions", "no action kind is enabled".into());
        }
        if self.costs.push == 0 || self.costs.tilt == 0 || self.costs.squeeze == 0 {
            return bad("costs", format!("{:?}: costs must be ≥ 1", self.costs));
        }
        if self.budget_beliefs == 0 {
            return bad("budget_beliefs", "must be ≥ 1".into());
        }
        if !(self.budget_seconds > 0.0 && self.budget_seconds.is_finite()) {
            return bad(
                "budget_seconds",
                format!("{} is not > 0", self.budget_seconds),
            );
        }
        if self.budget_work == Some(0) {
            return bad("budget_work", "must be ≥ 1".into());
        }
        if self.dense_samples == 0 {
            return bad("dense_samples", "must be ≥ 1".into());
        }
        Ok(())
    }
}

/// How a plan search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A verified plan was found: a shortest one, or beyond the budget a pair-merging one
    /// ([`PlanResult::shortest`] says which).
    Found,
    /// Every reachable belief was explored: no plan exists in this model.
    NotOrientable,
    /// The budget ran out first; nothing is known about existence.
    BudgetExhausted,
    /// No resting face is stable at the part's tolerances (every one is marginal, or shallow
    /// with no deeper pose to drain to): the part has no pose to be oriented into. `reason`
    /// counts the faces of each kind.
    NoStablePose,
}

/// What "one known pose" means for this part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// A single state (the part has no rotational symmetry).
    Unique,
    /// A single state up to the part's rotational symmetry group.
    UniqueUpToSymmetry,
}

impl Goal {
    /// The goal a part with symmetry group `group` is oriented to.
    pub fn of(group: &SymmetryGroup) -> Goal {
        if group.order() > 1 {
            Goal::UniqueUpToSymmetry
        } else {
            Goal::Unique
        }
    }
}

/// Kind of a plan step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Flat-jaw push after turning the jaw by `angle`.
    Push,
    /// Tilt by `angle` about the jaw-aligned edge.
    Tilt,
    /// Parallel-jaw squeeze after turning the gripper by `angle`.
    Squeeze,
}

impl StepKind {
    /// The kind of `action`.
    pub fn of(action: &Action) -> StepKind {
        match action {
            Action::Push { .. } => StepKind::Push,
            Action::Tilt { .. } => StepKind::Tilt,
            Action::Squeeze { .. } => StepKind::Squeeze,
        }
    }
}

/// One step of a plan (angles in radians, see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// Push or tilt.
    pub action: StepKind,
    /// Jaw rotation α (push) or tilt θ (tilt).
    pub angle: f64,
    /// Interval [lo, hi] of parameters with the same effect.
    pub interval: [f64; 2],
}

impl Step {
    /// The device command of this step, at its printed angle.
    pub fn command(&self) -> Command {
        match self.action {
            StepKind::Push => Command::Push(self.angle),
            StepKind::Tilt => Command::Tilt(self.angle),
            StepKind::Squeeze => Command::Squeeze(self.angle),
        }
    }
}

impl From<&Action> for Step {
    fn from(a: &Action) -> Self {
        Step {
            action: StepKind::of(a),
            angle: a.angle(),
            interval: a.interval(),
        }
    }
}

/// Whether the wall-time budget `budget_seconds` may have stopped the search that gave `result`
/// after `elapsed`: it ended on a budget (no decision, or a pair-merging plan) and ran at least a
/// tenth of the time budget, the smallest slice any phase of the search gets (the pair-merging
/// fallback's); a search stopped sooner was stopped by its work or belief budget, which do not
/// depend on the machine.
pub fn clock_may_have_stopped(
    result: &PlanResult,
    budget_seconds: f64,
    elapsed: std::time::Duration,
) -> bool {
    let on_a_budget = result.status == PlanStatus::BudgetExhausted
        || (result.status == PlanStatus::Found && !result.shortest);
    on_a_budget && elapsed.as_secs_f64() >= budget_seconds / 10.0
}

impl From<&Step> for Action {
    /// The planner's action for a step, its interval kept.
    fn from(step: &Step) -> Self {
        match step.action {
            StepKind::Push => Action::Push {
                alpha: step.angle,
                interval: step.interval,
            },
            StepKind::Tilt => Action::Tilt {
                theta: step.angle,
                interval: step.interval,
            },
            StepKind::Squeeze => Action::Squeeze {
                alpha: step.angle,
                interval: step.interval,
            },
        }
    }
}

/// The pose a plan ends in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FinalState {
    /// Hull face resting on the table.
    pub face: FaceId,
    /// Edge of its table-frame polygon flush with the jaw.
    pub edge: EdgeId,
    /// The part's pose: the transform from the part frame to the jaw frame of `edge`
    /// ([`crate::pose`]: the table z = 0, the jaw's face y = 0).
    pub transform: Transform,
}

/// The answer of [`shortest_plan`], serialisable as the JSON of the issue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanResult {
    /// How the search ended.
    pub status: PlanStatus,
    /// Unique, or unique up to symmetry.
    pub goal: Goal,
    /// Order of the part's rotational symmetry group about its centre of mass.
    pub symmetry_order: usize,
    /// The Hausdorff distance τ within which the group's rotations map the hull onto itself
    /// (part units; [`symmetry_tolerance`]).
    pub symmetry_tolerance: f64,
    /// The largest Hausdorff distance of an element of the group (part units; 0 for an exact
    /// symmetry): the size of the part's near-symmetry.
    pub symmetry_deviation: f64,
    /// The plan, initial push first (empty unless found).
    pub steps: Vec<Step>,
    /// The pose the plan ends in (one representative when up to symmetry).
    #[serde(rename = "final")]
    pub final_state: Option<FinalState>,
    /// Number of steps, initial push included (None unless found).
    pub length: Option<usize>,
    /// Total cost of the steps after the initial push (None unless found).
    pub cost: Option<u64>,
    /// Whether no plan costs less: true for a plan the search found (which is also, among the
    /// cheapest, one whose narrowest interval is widest), and for a pair-merging plan whose cost
    /// meets `cost_lower_bound`.
    pub shortest: bool,
    /// A lower bound on the cost of every plan (the cost itself when `shortest`); None for
    /// `not_orientable`.
    pub cost_lower_bound: Option<u64>,
    /// Whether the replay of [`verify_plan`] confirmed the plan (false unless found).
    pub verified: bool,
    /// Length of the paper's strategy for this part, filled in by the caller.
    pub paper_length: Option<usize>,
    /// Why no plan exists (for `not_orientable`) or what the budget stopped (for
    /// `budget_exhausted`).
    pub reason: Option<String>,
    /// When the initial push lifts the part on the device's table, so that no plan exists: the
    /// initial state with the least lift friction ([`crate::lift`]; its `step` is 0). On a table
    /// with less friction than that the initial push slides the part from every initial state.
    pub initial_lift: Option<PlanLift>,
    /// Beliefs expanded by the search.
    pub beliefs_expanded: usize,
    /// Distinct beliefs reached by the search.
    pub beliefs_reached: usize,
    /// State transitions computed by the pair bounds and the search (the unit of
    /// [`PlanOptions::budget_work`]).
    pub state_transitions: u64,
    /// Number of stable faces.
    pub stable_faces: usize,
    /// Faces not stable at the nominal centre of mass on which a real part may still rest
    /// ([`crate::pose::Landscape::may_rest_on`]: within the centre of mass's uncertainty, or
    /// marginal): the plan starts from them too, and never ends on one.
    pub tentative_faces: usize,
    /// States in the belief after the initial push (orbit representatives).
    pub initial_states: usize,
    /// Details of the verification (None unless found).
    pub verification: Option<Verification>,
    /// When a pair of initial states proves that no plan exists: the pair, and what each kind
    /// of action does to it ([`partial::DeadPair`]); None otherwise.
    pub dead_pair: Option<partial::DeadPair>,
    /// For a part without a plan (`not_orientable`, or `budget_exhausted` without one): the
    /// partial plan, the most probable single pose and the closed classes ([`without_plan`]); None
    /// otherwise, and from [`shortest_plan`], which does not look for them.
    pub without_plan: Option<WithoutPlan>,
}

/// Finds a shortest sensorless plan for the part in `land`, and verifies it.
///
/// Arguments: the part's rolling landscape ([`crate::part::Part::landscape`]) and the options.
///
/// Returns: a [`PlanResult`] whose `status` says found / not orientable / budget exhausted.
/// Errors only for invalid options or a part the planner cannot model ([`PlanError`]).
///
/// Complexity: see the module doc; one [`crate::tip::tip_edge`] per (stable face, edge), the
/// symmetry group, the search, and the verification.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::hull::convex_hull;
/// use sensorless::plan::{shortest_plan, Goal, PlanOptions, PlanStatus};
/// use sensorless::pose::Landscape;
/// use sensorless::Tolerances;
/// let mut p = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { p.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let hull = convex_hull(&p, &tol).unwrap();
/// let land = Landscape::new(&hull, Point3::new(0.5, 0.5, 0.5), &tol);
/// let plan = shortest_plan(&land, &PlanOptions::default()).unwrap();
/// // Every pose of a cube is the same up to its 24 rotations: the initial push is the plan.
/// assert_eq!(plan.status, PlanStatus::Found);
/// assert_eq!((plan.goal, plan.symmetry_order, plan.length), (Goal::UniqueUpToSymmetry, 24, Some(1)));
/// assert!(plan.verified);
/// ```
pub fn shortest_plan(land: &Landscape, options: &PlanOptions) -> Result<PlanResult, PlanError> {
    options.validate()?;
    let group = symmetry_of(land);
    shortest_plan_in(land, &group, options)
}

/// [`shortest_plan`] with the part's symmetry group already computed (it must be
/// [`symmetry_group`] of the landscape's hull and centre of mass), for a caller that also needs
/// the group, as the margin does ([`crate::margin::plan_margin_in`]).
pub fn shortest_plan_in(
    land: &Landscape,
    group: &SymmetryGroup,
    options: &PlanOptions,
) -> Result<PlanResult, PlanError> {
    shortest_plan_with(&Tilts::new(land, &options.device), group, options)
}

/// [`shortest_plan_in`] with the part's tilt functions taken from `tilts`.
pub fn shortest_plan_with(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
) -> Result<PlanResult, PlanError> {
    plan_with(tilts, group, options, None)
}

/// [`shortest_plan_with`], and for a part without a plan the report of what the device can still
/// do ([`plan_or_partial`]; `face_probability` gives the drop probability per hull face, None when
/// it cannot be computed, and is called only for a part without a plan).
pub fn shortest_or_partial_plan(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    face_probability: &dyn Fn() -> Option<Vec<f64>>,
) -> Result<PlanResult, PlanError> {
    plan_with(tilts, group, options, Some(face_probability))
}

/// The model, then the search; the report without a plan when `partial` is given.
fn plan_with(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    partial: Option<&dyn Fn() -> Option<Vec<f64>>>,
) -> Result<PlanResult, PlanError> {
    options.validate()?;
    let model = match PlanModel::with_tilts(tilts, group, options) {
        Err(PlanError::NoStableFace) => return Ok(no_stable_pose(tilts.landscape(), group)),
        m => m?,
    };
    Ok(match partial {
        Some(p) => plan_or_partial(&model, group, options, p),
        None => plan_in(&model, group, options),
    })
}

/// The outcome for a part none of whose resting faces is stable, with the reason.
fn no_stable_pose(land: &Landscape, group: &SymmetryGroup) -> PlanResult {
    let band = land.band();
    let marginal: Vec<_> = land
        .faces
        .iter()
        .filter(|f| f.stability == Stability::Marginal)
        .collect();
    // Faces that clear the edge band but rise too little over their lowest pass: shallow, and
    // with no deeper pose to drain to they count as marginal.
    let shallow = marginal
        .iter()
        .filter(|f| f.stability_margin() > band.edge && f.barrier <= band.shallow)
        .count();
    let reason = format!(
        "no resting face is stable at the part's tolerances: {} faces are marginal, {} of them \
         because the centre of mass projects within {:.3e} of an edge and {} because tipping \
         off them raises the centre of mass by at most {:.3e} (below the part's height \
         tolerance) with no deeper pose within reach",
        marginal.len(),
        marginal.len() - shallow,
        band.edge,
        shallow,
        band.shallow
    );
    PlanResult {
        reason: Some(reason),
        ..PlanResult::undecided(PlanStatus::NoStablePose, group)
    }
}

impl PlanResult {
    /// A result of `status` for a part with symmetry group `group` and no plan (yet): no steps,
    /// nothing searched.
    fn undecided(status: PlanStatus, group: &SymmetryGroup) -> Self {
        PlanResult {
            status,
            goal: Goal::of(group),
            symmetry_order: group.order(),
            symmetry_tolerance: group.tolerance,
            symmetry_deviation: group.deviation(),
            steps: Vec::new(),
            final_state: None,
            length: None,
            cost: None,
            shortest: false,
            cost_lower_bound: None,
            verified: false,
            paper_length: None,
            reason: None,
            initial_lift: None,
            beliefs_expanded: 0,
            beliefs_reached: 0,
            state_transitions: 0,
            stable_faces: 0,
            tentative_faces: 0,
            initial_states: 0,
            verification: None,
            dead_pair: None,
            without_plan: None,
        }
    }
}

/// [`shortest_plan`] on an already built model and symmetry group (the group must be the one
/// the model was built with).
pub fn plan_in(model: &PlanModel, group: &SymmetryGroup, options: &PlanOptions) -> PlanResult {
    search_plan(model, group, options).0
}

/// [`plan_in`], and for a part without a plan the report of what the device can still do
/// ([`PlanResult::without_plan`], [`partial::without_plan`]) with the drop probability of each
/// hull face from `face_probability` (called only then; None when it cannot be computed: the
/// report then has no probabilities).
pub fn plan_or_partial(
    model: &PlanModel,
    group: &SymmetryGroup,
    options: &PlanOptions,
    face_probability: &dyn Fn() -> Option<Vec<f64>>,
) -> PlanResult {
    let (mut result, bounds) = search_plan(model, group, options);
    if let Some(lift) = result.initial_lift {
        // Every plan starts with the initial push: none, not even a partial one, runs.
        result.without_plan = Some(partial::WithoutPlan {
            partial: None,
            most_probable: None,
            closed_classes: Vec::new(),
            transient: None,
            note: Some(format!(
                "no partial plan either: the initial push lifts the part from face {} with {} flush",
                lift.face.0,
                lift.contact()
            )),
        });
    } else if matches!(
        result.status,
        PlanStatus::NotOrientable | PlanStatus::BudgetExhausted
    ) {
        result.without_plan = Some(partial::without_plan(
            model,
            group,
            bounds.as_ref(),
            face_probability().as_deref(),
            options,
        ));
    }
    result
}

/// The search of [`plan_in`], with the pair bounds it computed (None when they were out of
/// reach).
fn search_plan(
    model: &PlanModel,
    group: &SymmetryGroup,
    options: &PlanOptions,
) -> (PlanResult, Option<PairBounds<StateId>>) {
    let initial = model.initial_belief();
    let counts = PlanResult {
        stable_faces: model.faces.iter().filter(|f| !f.tentative).count(),
        tentative_faces: model.faces.iter().filter(|f| f.tentative).count(),
        initial_states: initial.len(),
        ..PlanResult::undecided(PlanStatus::NotOrientable, group)
    };
    if let Some(lift) = model.initial_lift() {
        let result = PlanResult {
            reason: Some(initial_lift_reason(model, &lift)),
            initial_lift: Some(lift),
            ..counts
        };
        return (result, None);
    }
    let work = options.budget_work.unwrap_or(u64::MAX);
    let budget = Budget {
        beliefs: options.budget_beliefs,
        time: Duration::from_secs_f64(options.budget_seconds),
        work,
    };
    // The pair bounds cost O(N²) memory for N states; beyond this the search runs unguided. They
    // may use half the time and work budgets; the search gets the rest (half the work when they
    // gave up, so that the split does not depend on where they stopped).
    const MAX_PAIR_STATES: usize = 3000;
    let started = std::time::Instant::now();
    let bounds = PairBounds::new(model, &initial, MAX_PAIR_STATES, budget.time / 2, work / 2);
    let bounds_work = match &bounds {
        Ok(b) => b.work(),
        Err(w) => *w,
    };
    let bounds = bounds.ok();
    let search_work = match &bounds {
        Some(b) => work - b.work(),
        None => work - work / 2,
    };
    let budget = Budget {
        time: budget.time.saturating_sub(started.elapsed()),
        work: search_work,
        ..budget
    };
    let out = match &bounds {
        Some(b) => shortest_guided(model, &initial, &budget, |belief| b.bound(belief)),
        None => shortest(model, &initial, &budget),
    };
    let mut result = PlanResult {
        status: PlanStatus::BudgetExhausted,
        beliefs_expanded: out.expanded,
        beliefs_reached: out.reached,
        state_transitions: bounds_work + out.work,
        ..counts
    };
    match out.status {
        SearchStatus::Found => {
            let actions: Vec<Action> = out.path.iter().map(|c| c.action).collect();
            record_plan(
                &mut result,
                model,
                group,
                &actions,
                out.goal[0],
                out.cost,
                options,
            );
            result.shortest = true;
            result.cost_lower_bound = Some(out.cost);
        }
        SearchStatus::Exhausted => {
            result.status = PlanStatus::NotOrientable;
            result.dead_pair = bounds
                .as_ref()
                .and_then(|b| b.dead_pair(&initial))
                .map(|pair| partial::dead_pair(model, pair));
            result.reason = Some(not_orientable_reason(
                model,
                group,
                &out.smallest,
                out.reached,
                bounds.as_ref(),
                &initial,
            ));
        }
        SearchStatus::BudgetExhausted => {
            result = beyond_budget(
                model,
                group,
                options,
                &initial,
                bounds.as_ref(),
                &out,
                result,
            );
        }
    }
    (result, bounds)
}

/// A search that ran out of budget: a lower bound on the shortest plan's cost, and a plan (not
/// proven shortest) or a dead pair from the polynomial fallbacks, which need no search.
fn beyond_budget(
    model: &PlanModel,
    group: &SymmetryGroup,
    options: &PlanOptions,
    initial: &[StateId],
    bounds: Option<&PairBounds<StateId>>,
    out: &SearchOutcome<StateId, Action>,
    mut result: PlanResult,
) -> PlanResult {
    let work = options.budget_work.unwrap_or(u64::MAX);
    let lower = out
        .lower_bound
        .max(bounds.and_then(|b| b.bound(initial)).unwrap_or(0));
    result.cost_lower_bound = Some(lower);
    let work_limit = options
        .budget_work
        .map_or(String::new(), |w| format!(", {w} state transitions"));
    let stopped = format!(
        "budget exhausted after expanding {} beliefs ({} reached; limits {} beliefs, {} s{})",
        out.expanded, out.reached, options.budget_beliefs, options.budget_seconds, work_limit,
    );
    // Polynomial, unlike the search: a plan (and so a proof of orientability) for parts
    // whose shortest plan is out of the budget's reach.
    // It may take a tenth of the time budget beyond it (milliseconds in practice).
    let left = Duration::from_secs_f64(options.budget_seconds / 10.0);
    let Fallback::Merged(merged) =
        fallback_merge(model, group, initial, bounds, work, left, &mut result)
    else {
        return result;
    };
    match merged {
        Some(merged) => {
            // Shortcuts first; the plan as merged stays the fallback should the shorter
            // one fail its replay (it cannot in the model, but the replay is the judge).
            let (short, shortcut_work) = shortcut(model, initial, merged.clone(), work);
            result.state_transitions += shortcut_work;
            let record = |m: &MergePlan<StateId, Action>| {
                let actions: Vec<Action> = m.path.iter().map(|c| c.action).collect();
                let mut r = result.clone();
                record_plan(&mut r, model, group, &actions, m.goal[0], m.cost, options);
                (r, actions)
            };
            let (mut merged_result, mut actions) = record(&short);
            let mut m = short;
            if !merged_result.verified && m.path.len() < merged.path.len() {
                (merged_result, actions) = record(&merged);
                m = merged;
            }
            if merged_result.verified {
                result = merged_result;
                result.shortest = m.cost <= lower;
                result.reason = Some(format!(
                    "{stopped} before a shortest plan was proven; this plan merges the \
                     states pair by pair and costs {}, a shortest plan costs at least {lower}",
                    m.cost
                ));
            } else {
                // Not a plan the replay confirms: reported, never offered as one.
                let why = merged_result
                    .verification
                    .and_then(|v| v.first_failure)
                    .unwrap_or_default();
                result.reason = Some(format!(
                    "{stopped}; a shortest plan costs at least {lower}; a plan merging the \
                     states pair by pair ({} steps) failed its replay: {why}",
                    actions.len() + 1
                ));
            }
        }
        None => {
            result.reason = Some(format!(
                "{stopped}; smallest belief reached has {} states; a shortest plan costs \
                 at least {lower}",
                out.smallest.len()
            ));
        }
    }
    result
}

/// What the fallbacks of [`beyond_budget`] found.
enum Fallback {
    /// A dead pair proves that no plan exists (the result says so).
    DeadPair,
    /// The plan, if one merged every state.
    Merged(Option<MergePlan<StateId, Action>>),
}

/// The fallbacks of [`beyond_budget`], in order: the merge of pairs by their bounds, the hunt for a
/// dead pair (without bounds), the lazy pair merge and the greedy partial merge.
fn fallback_merge(
    model: &PlanModel,
    group: &SymmetryGroup,
    initial: &[StateId],
    bounds: Option<&PairBounds<StateId>>,
    work: u64,
    left: Duration,
    result: &mut PlanResult,
) -> Fallback {
    let merge_start = std::time::Instant::now();
    let out_of_time = || merge_start.elapsed() > left;
    let mut merged = None;
    if let Some(b) = bounds {
        let (plan, merge_work) = merge_pairs(model, initial, b, MAX_MERGE_STEPS, out_of_time);
        result.state_transitions += merge_work;
        merged = plan;
    }
    if bounds.is_none() {
        // Too many states for every pair's bound: the pairs most likely dead, those on
        // congruent faces, one at a time.
        let hunt = hunt_dead_pair(model, initial, work / 2, left);
        result.state_transitions += hunt.1;
        if let Some(pair) = hunt.0 {
            return dead_after_budget(model, group, pair, result);
        }
    }
    if merged.is_none() {
        // Without every pair's bound (too many states, or the global merge stalled), one
        // pair at a time; it may also find a pair that proves no plan exists.
        let lazy = merge_lazily(
            model,
            initial,
            MAX_LAZY_PAIR_STATES,
            MAX_MERGE_STEPS,
            work,
            left.saturating_sub(merge_start.elapsed()),
        );
        result.state_transitions += lazy.work;
        if let Some(pair) = lazy.dead_pair {
            return dead_after_budget(model, group, pair, result);
        }
        merged = lazy.plan;
    }
    if merged.is_none() {
        // The greedy of the partial plans tries the next pair where a pair cannot move
        // (the pair merge gives up there): it may still merge everything.
        if let Some(b) = bounds {
            let (plan, partial_work) =
                merge_partially(model, initial, b, MAX_MERGE_STEPS, out_of_time);
            result.state_transitions += partial_work;
            merged = model.is_goal(&plan.goal).then_some(plan);
        }
    }
    Fallback::Merged(merged)
}

/// A dead pair found by a fallback of [`beyond_budget`]: no plan exists, whatever the search had
/// not reached.
fn dead_after_budget(
    model: &PlanModel,
    group: &SymmetryGroup,
    pair: (StateId, StateId),
    result: &mut PlanResult,
) -> Fallback {
    result.status = PlanStatus::NotOrientable;
    result.cost_lower_bound = None;
    result.dead_pair = Some(partial::dead_pair(model, pair));
    result.reason = Some(dead_pair_reason(
        model,
        group,
        pair,
        "every belief of at most two states reachable from this pair was explored, after the \
         search's budget ran out",
    ));
    Fallback::DeadPair
}

/// Longest plan the pair-merging fallback may build.
const MAX_MERGE_STEPS: usize = 10_000;

/// Most distinct states one pair's closure may hold in [`merge_lazily`] (its bounds take
/// O(N²) memory: 17 MB here).
const MAX_LAZY_PAIR_STATES: usize = 1000;

/// Fills `result` with a found plan ending in state `last`, and its verification.
fn record_plan(
    result: &mut PlanResult,
    model: &PlanModel,
    group: &SymmetryGroup,
    actions: &[Action],
    last: StateId,
    cost: u64,
    options: &PlanOptions,
) {
    let last = model.state(last);
    let edge = last.edge().expect("a goal state has an edge flush");
    let verification = verify_plan(
        model,
        group,
        actions,
        (last.face, edge),
        options.dense_samples,
    );
    result.status = PlanStatus::Found;
    result.steps = steps_of(actions);
    let land = model.landscape();
    result.final_state = Some(FinalState {
        face: last.face,
        edge,
        transform: land.faces[last.face.0].jaw_transform(&land.com, edge),
    });
    result.length = Some(result.steps.len());
    result.cost = Some(cost);
    result.verified = verification.ok;
    result.verification = Some(verification);
}

/// A plan's steps: the initial push (any angle), then `actions`.
fn steps_of(actions: &[Action]) -> Vec<Step> {
    std::iter::once(Step {
        action: StepKind::Push,
        angle: 0.0,
        interval: [-std::f64::consts::PI, std::f64::consts::PI],
    })
    .chain(actions.iter().map(Step::from))
    .collect()
}

/// Why the reachable belief space holds no goal: its size, a smallest reachable belief, and the
/// pairs of its states on faces whose polygons are congruent about the centre of mass at equal
/// heights (which no push can distinguish and whose tip angles coincide).
fn not_orientable_reason(
    model: &PlanModel,
    group: &SymmetryGroup,
    smallest: &[StateId],
    reached: usize,
    bounds: Option<&PairBounds<StateId>>,
    initial: &[StateId],
) -> String {
    let land = model.landscape();
    let describe = |s: &StateId| describe_state(model, *s);
    if let Some(pair) = bounds.and_then(|b| b.dead_pair(initial)) {
        return dead_pair_reason(
            model,
            group,
            pair,
            "every belief of at most two states reachable from the initial pairs was explored",
        );
    }
    let mut why = format!(
        "all {reached} reachable beliefs explored (symmetry order {}); a smallest reachable belief has {} states [{}] and no action maps it to fewer",
        group.order(),
        smallest.len(),
        smallest.iter().map(describe).collect::<Vec<_>>().join(", ")
    );
    let mut pairs = Vec::new();
    for (i, a) in smallest.iter().enumerate() {
        for b in &smallest[i + 1..] {
            let (fa, fb) = (model.state(*a).face, model.state(*b).face);
            if fa != fb && congruent(land, fa, fb) {
                pairs.push(format!("{} and {}", fa.0, fb.0));
            }
        }
    }
    pairs.sort();
    pairs.dedup();
    if !pairs.is_empty() {
        why.push_str(&format!(
            "; faces {} have congruent polygons about the centre of mass at equal heights, so \
             pushes cannot tell them apart and their tip angles coincide",
            pairs.join("; ")
        ));
    }
    why.push_str(&ambiguous_tips_caveat(model));
    why
}

/// Why the initial push, and so every plan, fails on this device: it lifts the part from the
/// initial state `lift` names (the one with the least lift friction, [`PlanModel::initial_lift`]).
fn initial_lift_reason(model: &PlanModel, lift: &PlanLift) -> String {
    let PlanLift { friction, face, .. } = *lift;
    let edge = lift.contact();
    let device = model.device();
    let lifting = model
        .faces
        .iter()
        .map(|f| f.starts().iter().filter(|x| x.lifts).count())
        .sum::<usize>();
    format!(
        "the initial push lifts the part over its far edge instead of sliding it: with {edge} \
         of face {} flush against a jaw {:.4} diagonals high, the lift friction is {friction:.3}, at \
         most the table's friction {} ({lifting} of {} initial states lift); on a table with \
         friction below {friction:.3} that push slides the part (another jaw height changes where \
         the jaw meets the part, and so its lift friction: `--jaw-height`)",
        face.0,
        device.jaw_height,
        device.table_friction,
        model.initial_states().count()
    )
}

/// Why the initial states `a` and `b` prove that no plan exists; `explored` says how that was
/// established.
fn dead_pair_reason(
    model: &PlanModel,
    group: &SymmetryGroup,
    (a, b): (StateId, StateId),
    explored: &str,
) -> String {
    let mut why = format!(
        "the initial states {} and {} can never be brought into one state: {explored} (symmetry \
         order {})",
        describe_state(model, a),
        describe_state(model, b),
        group.order()
    );
    let (fa, fb) = (model.state(a).face, model.state(b).face);
    if fa != fb && congruent(model.landscape(), fa, fb) {
        why.push_str(&format!(
            "; faces {} and {} have congruent polygons about the centre of mass at equal \
             heights, so pushes cannot tell them apart and their tip angles coincide",
            fa.0, fb.0
        ));
    }
    why.push_str(&ambiguous_tips_caveat(model));
    why
}

/// The caveat of a `not_orientable` verdict on a model whose symmetric states' tilts disagree
/// (empty without): how many, and the first, whose tilts the quotient left undecided.
fn ambiguous_tips_caveat(model: &PlanModel) -> String {
    if model.ambiguous_tips == 0 {
        return String::new();
    }
    let first = model.tilt_disagreement.map_or(String::new(), |d| {
        let outcome = |i: usize| match d.landings[i] {
            l if l == d.states[i] => "stays".to_string(),
            l => format!("lands on {}", describe_state(model, l)),
        };
        format!(
            " (the first: tilted by {:.2}°–{:.2}°, {} {}, while its symmetric state {} {})",
            d.range[0].to_degrees(),
            d.range[1].to_degrees(),
            describe_state(model, d.states[0]),
            outcome(0),
            describe_state(model, d.states[1]),
            outcome(1),
        )
    });
    format!(
        "; {} states' tilts land otherwise than those of the states symmetric to them{first}: \
         the part is symmetric within its tolerance, but these landings depend on its detail \
         below that tolerance, so those tilts were left undecided",
        model.ambiguous_tips
    )
}

/// A state as the reasons name it.
fn describe_state(model: &PlanModel, s: StateId) -> String {
    let st = model.state(s);
    match st.kind {
        StateKind::Flush { edge } if st.releases > 0 => format!(
            "face {} edge {edge} ({} tilts since a push)",
            st.face.0, st.releases
        ),
        StateKind::Flush { edge } => format!("face {} edge {edge}", st.face.0),
        StateKind::Rolled { turn, spread } if spread > 0.0 => format!(
            "face {} turn {:.3}° ± {:.3}°",
            st.face.0,
            turn.to_degrees(),
            spread.to_degrees()
        ),
        StateKind::Rolled { turn, .. } => {
            format!("face {} turn {:.3}°", st.face.0, turn.to_degrees())
        }
    }
}

/// Pairs of initial states on congruent faces tried by [`hunt_dead_pair`].
const MAX_HUNTED_PAIRS: usize = 64;

/// A pair of initial states that can never be brought together, looked for among the pairs on
/// different faces that are [`congruent`] — faces no push tells apart and whose tip angles
/// coincide, the usual reason a part without an exact symmetry still cannot be oriented. Each
/// pair's closure is explored alone ([`PairBounds::explore`], stopping at its first goal), the
/// first [`MAX_HUNTED_PAIRS`] such pairs in state order, within `max_work` state transitions
/// and `time` in all. Returns the dead pair if one was found, and the work spent.
///
/// For parts with too many states for the bounds of every pair (quadratic): on the 393 real
/// meshes, when written, it proved 3 parts not orientable that the budget had left undecided.
fn hunt_dead_pair(
    model: &PlanModel,
    initial: &[StateId],
    max_work: u64,
    time: Duration,
) -> (Option<(StateId, StateId)>, u64) {
    let start = std::time::Instant::now();
    let land = model.landscape();
    let candidates = initial.iter().enumerate().flat_map(|(i, &a)| {
        initial[i + 1..]
            .iter()
            .map(move |&b| (a, b))
            .filter(|&(a, b)| {
                let (fa, fb) = (model.state(a).face, model.state(b).face);
                fa != fb && congruent(land, fa, fb)
            })
    });
    let mut work = 0u64;
    for (a, b) in candidates.take(MAX_HUNTED_PAIRS) {
        if work >= max_work {
            break;
        }
        let left = time.saturating_sub(start.elapsed());
        match PairBounds::explore(
            model,
            &[(a, b)],
            MAX_LAZY_PAIR_STATES,
            left,
            max_work - work,
            true,
        ) {
            Ok(local) => {
                work += local.work();
                if local.complete() && local.pair(&a, &b).is_none() {
                    return (Some((a, b)), work);
                }
            }
            // Out of work or time: nothing left to try with.
            Err(w) => return (None, work + w),
        }
    }
    (None, work)
}

/// Whether two resting faces are congruent by a rotation about the vertical through the
/// projected centre of mass, at equal centre-of-mass heights.
fn congruent(land: &Landscape, a: FaceId, b: FaceId) -> bool {
    let eps = land.tolerances().marginal * land.hull.diagonal;
    let (fa, fb) = (&land.faces[a.0], &land.faces[b.0]);
    let m = fa.len();
    if m != fb.len() || (fa.com_height - fb.com_height).abs() > eps {
        return false;
    }
    // A rotation about O preserves each vertex's distance from O and each edge's length.
    (0..m).any(|shift| {
        (0..m).all(|k| {
            let j = (k + shift) % m;
            let (pa, qa) = (fa.polygon[k], fa.polygon[(k + 1) % m]);
            let (pb, qb) = (fb.polygon[j], fb.polygon[(j + 1) % m]);
            (pa.coords.norm() - pb.coords.norm()).abs() <= eps
                && ((qa - pa).norm() - (qb - pb).norm()).abs() <= eps
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::box_hull;
    use crate::margin::identity_group;
    use crate::Tolerances;
    use nalgebra::Point3;

    #[test]
    fn a_dead_pair_on_congruent_faces_is_found_where_one_exists_and_only_there() {
        // A 1 × 2 × 3 box about its centre. Without the symmetry quotient, states related by a
        // half-turn can never be merged: a dead pair on two opposite (congruent) faces.
        let h = box_hull(1.0, 2.0, 3.0);
        let land = Landscape::new(&h, Point3::new(0.5, 1.0, 1.5), &Tolerances::default());
        let options = PlanOptions::default();
        let concrete = PlanModel::new(&land, &identity_group(&h), &options).unwrap();
        let initial = concrete.initial_belief();
        let (pair, work) = hunt_dead_pair(&concrete, &initial, u64::MAX, Duration::from_secs(10));
        let (a, b) = pair.expect("half-turn images are a dead pair");
        let (fa, fb) = (concrete.state(a).face, concrete.state(b).face);
        assert!(fa != fb && congruent(&land, fa, fb));
        assert!(work > 0);
        // The full search agrees: no plan without the quotient.
        let full = plan_in(&concrete, &identity_group(&h), &options);
        assert_eq!(full.status, PlanStatus::NotOrientable);
        // With its symmetry group the box is orientable (up to symmetry): no pair is dead.
        let group = symmetry_of(&land);
        let quotient = PlanModel::new(&land, &group, &options).unwrap();
        let initial = quotient.initial_belief();
        let (pair, _) = hunt_dead_pair(&quotient, &initial, u64::MAX, Duration::from_secs(10));
        assert_eq!(pair, None);
        assert_eq!(
            plan_in(&quotient, &group, &options).status,
            PlanStatus::Found
        );
        // No work allowed: nothing tried, nothing claimed.
        assert_eq!(
            hunt_dead_pair(
                &concrete,
                &concrete.initial_belief(),
                0,
                Duration::from_secs(10)
            ),
            (None, 0)
        );
    }
}
