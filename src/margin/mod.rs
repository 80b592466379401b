//! Robustness margins: how large the execution and model errors may be before a sensorless plan
//! stops working, computed as linear/conic programs on a linearisation of the plan's mechanics.
//!
//! # Error model
//! * **Jaw rotations.** Every commanded jaw rotation is executed within its own error e_k,
//!   |e_k| ≤ ε_α (the device's accuracy, [`crate::device`]: a turn, not an absolute direction).
//!   The part aligned with the jaw as it really was, so the relative rotation the part sees at push
//!   i is α_i + e_i: each push condition carries ‖b‖₁ = 1.
//! * **Tilts.** Every tilt is off by η_k, |η_k| ≤ ε_θ. A tilt does not move the jaw.
//! * **Landings.** A part released from a tilt lands turned by up to the device's release yaw δ
//!   ([`crate::device::Device::release_yaw`]), and the turns add up until a push or squeeze
//!   squares it: a push or squeeze after n tilts sees its relative jaw angle off by up to n·δ.
//!   That is a physical tolerance of the device, not an error the margin scales: each such
//!   condition loses n·δ of its slack, and the margin is what the other errors may add on top.
//! * **Centre of mass.** The centre of mass is anywhere in a ball of radius ρ about its nominal
//!   position (density variation, manufacturing tolerance): one shift Δc for the whole plan.
//! * **Vertex displacements** (toleranced parts; Akella & Mason, *Orienting toleranced polygonal
//!   parts*, IJRR 19(12), 2000), optional (`weight_vertex`, default off): every vertex of every
//!   resting polygon moves in its face plane by at most δ, independently (the polygon model of
//!   the paper's pushes, per face). This moves push breakpoints (a vertex's polar angle, by
//!   ≤ δ/|v|), flush jaw angles (an edge's normal, by ≤ 2δ/L), edge distances and so tip angles
//!   and the faces' stability; it enters each condition as its worst case (a sum of gradient
//!   norms, [`Linear::vertex`]). The hull used for rolling after a tip, the face planes and the
//!   centre-of-mass height are not moved: a tip's landing face and a rolled-on turn stay those
//!   of the nominal hull.
//!
//! # Conditions
//! A plan's outcome is unchanged while, for every state of every belief along the plan (concrete
//! states, no symmetry quotient, from every stable edge of every stable face after the initial
//! push):
//! * at a push, the relative jaw angle stays strictly inside the basin it is in — between the two
//!   breakpoints β_v + π that bound it ([`crate::planar::push_function`]; of the jaw's footprint
//!   where the device's jaw reaches beyond the face, [`crate::lift`]); a breakpoint moves with the
//!   centre of mass (the polar angle of a vertex about O), a flush jaw angle does not;
//! * and clear of the edges the jaw's friction may hold
//!   ([`crate::planar::PushFunction::with_jaw_friction`], [`crate::planar::Hold`]): an unstable
//!   edge of the basin the push turns the part over stays unheld (its miss above the friction
//!   angle); before one it does not reach, the push stays short of where a hold would begin (the
//!   missed vertex's direction + π ∓ the friction angle, or the neighbouring edge's flush angle
//!   where the friction spans the vertex's cone), or, where that allows larger errors, the edge
//!   stays unheld;
//! * at a tilt, the tilt stays on the same side of the state's transitional angle
//!   θ = atan(d/h) ([`crate::tip`]), a reachable tip stays below its limit, and the commanded tilt
//!   within the device's `max_tilt`;
//! * the structure the transitions rely on stays: faces a tip lands on and the final face stay
//!   stable (d_k > 0) and deeper than shallow (every pass above the part tolerance, else the
//!   part drains off it), every unstable face stays unstable, every push-unstable edge of a stable
//!   face stays push-unstable (the signs of δ⁻_k, δ⁺_k), and the edges pushes end on stay
//!   push-stable, and every shallow face stays shallow (its pass within the part tolerance, the
//!   basin it drains into deeper: otherwise it may become a face the part rests on, a start) —
//!   so the initial belief gains no state, and the breakpoint vertices and tip
//!   landings are those of the nominal part. (A stable face or edge nothing relies on may
//!   vanish: that only removes initial states.) The executed tilt stays positive.
//!
//! These conditions are sufficient, not necessary: for a goal up to symmetry (a cube) the plan
//! may survive larger errors than the margin (`tests/margin.rs` shows one).
//!
//! Each condition is linearised in the errors ([`Linear`]: analytic gradients in Δc) and
//! written as a robust linear/second-order-cone constraint ([`solve`]). A pass (the rise over an
//! edge, which decides shallow faces) is convex in Δc, so its tangent would overstate how far a
//! shallow face may move: its conditions take the pass's worst case on the ball instead
//! (`linearise::pass_bounded`). We solve, with Clarabel:
//! (a) the largest uniform scale t such that all errors within t·(w_α, w_θ, w_ρ) keep the plan
//! valid, angles fixed; (b) the same with the nominal angles free — the **re-centred** plan.
//! The criteria of the paper's Lemma and Theorem get their centre-of-mass margins from the same
//! gradients ([`lemma_margins`]).
//!
//! # Checking the linearisation
//! [`succeeds`] replays the plan through the real push and tip functions (a new
//! [`Landscape`] and [`PlanModel`] per draw, and the planner's [`crate::plan::verify_plan`]) with errors drawn
//! on the boundary of 0.99 × and 1.2 × the margin.
//!
//! On a face whose jaw's footprint decides the pushes, the push conditions and the push-stability
//! of edges are the footprint polygon's: its vertices are points of the part, whose polar angles
//! about O move with the centre of mass as the face's vertices do.
//!
//! Limitations: a tip that rolls on after landing is checked for its final face's stability and
//! its turn's dependence on the centre of mass (exact zero when the rolling only passes through
//! faces, central differences otherwise), but not for a change of the rolling path itself; the
//! Monte Carlo check covers it.
//!
//! Files: `linearise.rs` (gradients), `lp.rs` (Clarabel layer), `criteria.rs` (Lemma/Theorem
//! margins), `monte_carlo.rs`, `error.rs`.

use std::collections::{BTreeSet, HashMap};
use std::f64::consts::PI;
use std::path::PathBuf;

use nalgebra::Vector3;
use serde::Serialize;

mod criteria;
mod error;
mod linearise;
mod lp;
mod monte_carlo;

pub use criteria::{lemma_margins, theorem_margin, FaceLemmaMargin, LemmaAngle, TheoremMargin};
pub use error::MarginError;
pub use linearise::Linear;
use linearise::Side;
pub use lp::{
    solve, AngleMode, BallForm, LpSolution, MarginStatus, RobustRow, SolverOptions, Weights,
};
pub use monte_carlo::{
    draws, succeeds, succeeds_by_verification, uniform_draw, Draw, ErrorSize, MonteCarlo,
};

use crate::deadline::Deadline;
use crate::device::Device;
use crate::hull::{FaceId, Polyhedron};
use crate::plan::{
    symmetry_of, Action, PlanModel, PlanOptions, StateId, StateKind, Step, StepKind, SymmetryGroup,
};
use crate::planar::{wrap_period, wrap_pi, wrap_tau, PushFunction};
use crate::pose::Landscape;
use crate::pose::Stability;
use crate::pose::{EdgeId, RestingFace};
use crate::replay::LandingTurn;
use crate::tip::{locate_break, tilt, transitional, BreakKind, Tilts};

/// Margin settings. Build with [`MarginOptions::default`] and the builder methods; checked once by
/// [`MarginOptions::validate`] (called by [`plan_margin`]).
///
/// | field | default | range / meaning |
/// |---|---|---|
/// | `weight_alpha` | 1° | ≥ 0 rad: unit weight w_α of jaw-rotation errors |
/// | `weight_theta` | 1° | ≥ 0 rad: unit weight w_θ of tilt errors |
/// | `weight_com` | 0.01 | ≥ 0, × hull diagonal: unit weight w_ρ of the centre-of-mass ball |
/// | `weight_vertex` | 0 (not modelled) | ≥ 0, × hull diagonal: unit weight w_δ of the in-plane displacement of each resting-polygon vertex |
/// | `device` | [`Device::default`] | the device the plan is for (its tilt model, jaw convention and largest tilt; as in `PlanOptions`) |
/// | `ball` | linear | how the ball enters the problem ([`BallForm`]; both forms give the same margin, the linear one ~4× faster) |
/// | `solver` | see [`SolverOptions`] | Clarabel settings |
/// | `draws` | 10 000 | Monte Carlo draws per factor (0: no check) |
/// | `seed` | 2000 | ChaCha8 seed of the draws |
/// | `inside`, `outside` | 0.99, 1.2 | factors of the margin for the two checks |
/// | `finite_difference_step` | 1e-6 | × diagonal, for turns after a rolling tip through a vertex |
/// | `dump_dir` | none | where problems that do not end `Solved` are written (Clarabel JSON) |
/// | `units` | `"model units"` | the part's length unit, copied to `com_units` |
///
/// At least one weight must be positive; at least one of the weighted kinds must occur in the
/// plan for the margin to be finite (otherwise the status is `unlimited`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginOptions {
    /// w_α, radians.
    pub weight_alpha: f64,
    /// w_θ, radians.
    pub weight_theta: f64,
    /// w_ρ relative to the hull diagonal.
    pub weight_com: f64,
    /// w_δ relative to the hull diagonal (0: vertices exact).
    pub weight_vertex: f64,
    /// The device the plan is for.
    pub device: Device,
    /// Form of the ball constraint.
    pub ball: BallForm,
    /// Solver settings.
    pub solver: SolverOptions,
    /// Monte Carlo draws per factor.
    pub draws: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Factor of the inside check.
    pub inside: f64,
    /// Factor of the outside check.
    pub outside: f64,
    /// Finite-difference step relative to the diagonal.
    pub finite_difference_step: f64,
    /// Directory for dumps of failing problems.
    pub dump_dir: Option<PathBuf>,
    /// Length unit label.
    pub units: String,
}

impl Default for MarginOptions {
    fn default() -> Self {
        MarginOptions {
            weight_alpha: 1f64.to_radians(),
            weight_theta: 1f64.to_radians(),
            weight_com: 0.01,
            weight_vertex: 0.0,
            device: Device::default(),
            ball: BallForm::Linear,
            solver: SolverOptions::default(),
            draws: 10_000,
            seed: 2000,
            inside: 0.99,
            outside: 1.2,
            finite_difference_step: 1e-6,
            dump_dir: None,
            units: "model units".into(),
        }
    }
}

impl MarginOptions {
    /// Sets the unit weights: w_α and w_θ in radians, w_ρ relative to the hull diagonal.
    pub fn weights(mut self, alpha: f64, theta: f64, com: f64) -> Self {
        self.weight_alpha = alpha;
        self.weight_theta = theta;
        self.weight_com = com;
        self
    }

    /// Sets w_δ, the unit weight of vertex displacements, relative to the hull diagonal (0 turns
    /// the toleranced-part model off).
    pub fn vertex_weight(mut self, relative: f64) -> Self {
        self.weight_vertex = relative;
        self
    }

    /// Sets the device's largest tilt (radians).
    pub fn max_tilt(mut self, radians: f64) -> Self {
        self.device.max_tilt = radians;
        self
    }

    /// Sets the device.
    pub fn device(mut self, device: Device) -> Self {
        self.device = device;
        self
    }

    /// Sets the form of the ball constraint.
    pub fn ball(mut self, form: BallForm) -> Self {
        self.ball = form;
        self
    }

    /// Sets the solver settings.
    pub fn solver(mut self, s: SolverOptions) -> Self {
        self.solver = s;
        self
    }

    /// Sets the number of Monte Carlo draws per factor (0 disables the check).
    pub fn draws(mut self, n: usize) -> Self {
        self.draws = n;
        self
    }

    /// Sets the seed of the draws.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the directory where failing problems are written.
    pub fn dump_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.dump_dir = Some(dir.into());
        self
    }

    /// Sets the length unit label.
    pub fn units(mut self, units: impl Into<String>) -> Self {
        self.units = units.into();
        self
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), MarginError> {
        let bad = |option: &'static str, detail: String| {
            Err(MarginError::InvalidOption { option, detail })
        };
        for (name, v) in [
            ("weight_alpha", self.weight_alpha),
            ("weight_theta", self.weight_theta),
            ("weight_com", self.weight_com),
            ("weight_vertex", self.weight_vertex),
        ] {
            if !v.is_finite() || v < 0.0 {
                return bad(name, format!("must be finite and ≥ 0, got {v}"));
            }
        }
        if self.weight_alpha + self.weight_theta + self.weight_com + self.weight_vertex == 0.0 {
            return bad("weight_*", "at least one weight must be positive".into());
        }
        if let Err((field, detail)) = self.device.validate() {
            return bad(field, detail);
        }
        if !(self.inside > 0.0 && self.inside < 1.0) {
            return bad("inside", format!("must be in (0, 1), got {}", self.inside));
        }
        if !(self.outside > 1.0 && self.outside.is_finite()) {
            return bad("outside", format!("must be > 1, got {}", self.outside));
        }
        if !(self.finite_difference_step > 0.0 && self.finite_difference_step < 1e-2) {
            return bad(
                "finite_difference_step",
                format!("must be in (0, 0.01), got {}", self.finite_difference_step),
            );
        }
        let s = &self.solver;
        if s.max_iter == 0 || !(s.max_scale > 0.0 && s.max_scale.is_finite()) {
            return bad(
                "solver",
                "max_iter must be ≥ 1 and max_scale finite and > 0".into(),
            );
        }
        Ok(())
    }
}

/// One margin: the scale and what it means per error kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginValues {
    /// ε_α = t·w_α in degrees (None without a solution).
    pub angle_deg: Option<f64>,
    /// ε_θ = t·w_θ in degrees.
    pub tilt_deg: Option<f64>,
    /// ρ = t·w_ρ in the part's units.
    pub com: Option<f64>,
    /// δ = t·w_δ in the part's units: how far each resting-polygon vertex may move in its face
    /// plane (None when vertex displacements are not modelled or without a solution).
    pub vertex: Option<f64>,
    /// The part's length unit.
    pub com_units: String,
    /// The scale t.
    pub scale: Option<f64>,
    /// How the solve ended.
    pub status: MarginStatus,
    /// The condition that limits the margin.
    pub binding: Option<String>,
}

/// The re-centred plan: the same steps with the angles that maximise the margin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recentred {
    /// The margin of the re-centred plan.
    #[serde(flatten)]
    pub margin: MarginValues,
    /// The re-centred angles (radians), one per plan step, the initial push's included.
    pub steps: Vec<f64>,
}

/// The margin of each error alone, the others zero, for the plan as given: the largest error of
/// every jaw turn, of every tilt, and the largest displacement of the centre of mass under which
/// every linearised condition still holds. Each is `min_j c_j / k_j` over the conditions that
/// depend on it (with one error the conic program is that minimum); None when no condition
/// depends on it (a plan without tilts has no tilt margin to speak of).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeparateMargins {
    /// Every jaw turn's error alone, degrees.
    pub jaw_deg: Option<f64>,
    /// Every tilt's error alone, degrees.
    pub tilt_deg: Option<f64>,
    /// The centre of mass's displacement alone, part units.
    pub com: Option<f64>,
    /// The same over the hull's diagonal.
    pub com_rel: Option<f64>,
}

impl SeparateMargins {
    /// The separate margins of `rows` (conditions at fixed angles).
    fn of(rows: &[lp::RobustRow], diagonal: f64) -> Self {
        // A condition violated at zero error leaves no margin to any error.
        let violated = rows.iter().any(|r| r.constant < 0.0);
        let alone = |coefficient: &dyn Fn(&lp::RobustRow) -> f64| -> Option<f64> {
            rows.iter()
                .filter_map(|r| {
                    let k = coefficient(r);
                    (k > 0.0).then(|| if violated { 0.0 } else { r.constant / k })
                })
                .reduce(f64::min)
        };
        let com = alone(&|r| r.com.norm());
        SeparateMargins {
            jaw_deg: alone(&|r| r.push_l1).map(f64::to_degrees),
            tilt_deg: alone(&|r| r.tilt_l1).map(f64::to_degrees),
            com,
            com_rel: com.map(|c| c / diagonal),
        }
    }
}

/// Robustness margins of one plan (the `margin` object of `plan --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// The joint margin of the plan as given: every error kind scaled together.
    #[serde(flatten)]
    pub margin: MarginValues,
    /// Each error kind's margin alone (None without a margin).
    pub separate: Option<SeparateMargins>,
    /// The re-centred plan.
    pub recentred: Recentred,
    /// The check against the non-linearised model (None when disabled or without margin).
    pub monte_carlo: Option<MonteCarlo>,
    /// Whether the nominal plan puts the part into one pose (up to symmetry).
    pub orients: bool,
    /// Why the plan has no margin, when it fails nominally.
    pub reason: Option<String>,
    /// Linearised conditions before pruning.
    pub conditions: usize,
    /// Conditions the solver saw after exact pruning (fixed-angle problem).
    pub solver_rows: usize,
}

/// The trivial symmetry group of `hull` (the identity alone): concrete states, no quotient.
pub fn identity_group(hull: &Polyhedron) -> SymmetryGroup {
    SymmetryGroup::identity(hull)
}

/// The planner's action for a step (its interval kept).
pub fn step_action(step: &Step) -> Action {
    Action::from(step)
}

/// The concrete replay of a plan at the nominal part: every state each step sees, and the end.
pub struct Trace<'l, 'h> {
    /// The model (identity symmetry: concrete states; no bands: nominal outcomes).
    pub model: PlanModel<'l, 'h>,
    /// (step index, state before the step), each once, step ≥ 1.
    pub visits: BTreeSet<(usize, StateId)>,
    /// States the plan ends in.
    pub ends: BTreeSet<StateId>,
    /// Rolled states, with the tilt (face, edge, θ) that produced them.
    pub rolled_from: HashMap<StateId, (FaceId, EdgeId, f64)>,
    /// A nominal failure (a tie), if any.
    pub failure: Option<String>,
}

/// Whether a plan squeezes: its models must then build the states squeezes end in
/// ([`PlanModel::new`]).
pub(crate) fn squeezes(steps: &[Step]) -> bool {
    steps.iter().any(|s| s.action == StepKind::Squeeze)
}

/// Replays `steps` from every initial state of `land` through the planner's nominal model
/// ([`PlanModel::nominal`]) for `device`.
pub fn trace<'l, 'h>(
    land: &'l Landscape<'h>,
    steps: &[Step],
    device: &Device,
) -> Result<Trace<'l, 'h>, MarginError> {
    trace_with(&Tilts::new(land, device), steps, device)
}

/// [`trace`] with the tilt functions taken from `tilts`.
pub fn trace_with<'l, 'h>(
    tilts: &Tilts<'l, 'h>,
    steps: &[Step],
    device: &Device,
) -> Result<Trace<'l, 'h>, MarginError> {
    let land = tilts.landscape();
    // The commands as given: a tilt beyond the device's range is replayed as commanded (the
    // range is a condition of its own, `conditions`).
    let widest = steps
        .iter()
        .filter(|s| s.action == StepKind::Tilt)
        .map(|s| s.angle)
        .fold(device.max_tilt, f64::max)
        .min(PI);
    let model = PlanModel::nominal_with_tilts(
        tilts,
        &identity_group(land.hull),
        &PlanOptions::default()
            .device(device.max_tilt(widest))
            .squeeze(squeezes(steps)),
    )?;
    let actions: Vec<Action> = steps.iter().map(step_action).collect();
    let mut visits = BTreeSet::new();
    let mut ends = BTreeSet::new();
    let mut rolled_from = HashMap::new();
    let mut failure = None;
    let starts: Vec<StateId> = model.initial_states().collect();
    'start: for s0 in starts {
        let mut s = s0;
        for (i, a) in actions.iter().enumerate().skip(1) {
            visits.insert((i, s));
            match model.step(a, s) {
                Some(n) => {
                    if let (Action::Tilt { theta, .. }, StateKind::Rolled { .. }) =
                        (a, model.state(n).kind)
                    {
                        let st = model.state(s);
                        if let Some(e) = st.edge() {
                            rolled_from.entry(n).or_insert((st.face, e, *theta));
                        }
                    }
                    s = n;
                }
                None => {
                    failure.get_or_insert(format!(
                        "step {} is undecided (a tie) from face {} ({:?})",
                        i + 1,
                        model.state(s).face.0,
                        model.state(s).kind
                    ));
                    continue 'start;
                }
            }
        }
        ends.insert(s);
    }
    Ok(Trace {
        model,
        visits,
        ends,
        rolled_from,
        failure,
    })
}

/// The jaw angle of a state as a linear function of the centre of mass, and how fast it turns
/// with the tilt that produced it (radians per radian; 0 but for a landing released on a vertex).
fn jaw_linear(
    land: &Landscape,
    t: &Trace,
    s: StateId,
    fd_step: f64,
    cache: &mut HashMap<StateId, (Linear, f64)>,
) -> (Linear, f64) {
    let st = t.model.state(s);
    let StateKind::Rolled { .. } = st.kind else {
        // A flush jaw angle is the edge's normal + π: independent of the centre of mass, turned
        // by displacements of the edge's ends.
        let edge = st.edge().expect("a state that is not rolled is flush");
        return (
            linearise::edge_normal(&land.faces[st.face.0], st.jaw, edge.0),
            0.0,
        );
    };
    if let Some(&j) = cache.get(&s) {
        return j;
    }
    // The turn after a tilt that rolled on comes from the hull, which in-plane displacements of
    // the resting polygons do not move: no vertex sensitivity. Its value is the one the tilt as
    // commanded gives (a state whose jaw depends on the tilt stands for a range of them).
    let j = match t.rolled_from.get(&s) {
        Some(&from) => rolled_jaw(land, from, t.model.device(), fd_step).unwrap_or((
            Linear {
                value: st.jaw,
                grad: Vector3::zeros(),
                vertex: 0.0,
            },
            0.0,
        )),
        None => (
            Linear {
                value: st.jaw,
                grad: Vector3::zeros(),
                vertex: 0.0,
            },
            0.0,
        ),
    };
    cache.insert(s, j);
    j
}

/// The jaw of the pose a tilt by `theta` about `edge` of `face` lands in: its value, ∂jaw/∂c and
/// |∂jaw/∂θ|, by central differences of [`tilt`] (a rolling that only pivots on hull edges does
/// not depend on the centre of mass or the tilt; one that pivots on a vertex does).
fn rolled_jaw(
    land: &Landscape,
    (face, edge, theta): (FaceId, EdgeId, f64),
    device: &Device,
    fd_step: f64,
) -> Option<(Linear, f64)> {
    let hv = land.faces[face.0].edge_vertices(edge)[0];
    let h = fd_step * land.hull.diagonal;
    let jaw_at = |dc: Vector3<f64>, theta: f64| -> Option<f64> {
        let l = land.with_com(land.com + dc).as_executed();
        let k = l.faces[face.0].edge_from(hv)?;
        tilt(&l, face, k, theta, device).landing()?.jaw
    };
    let value = tilt(land, face, edge, theta, device).landing()?.jaw?;
    let grad = Vector3::from_fn(|k, _| {
        let mut e = Vector3::zeros();
        e[k] = h;
        match (jaw_at(e, theta), jaw_at(-e, theta)) {
            (Some(p), Some(m)) => wrap_pi(p - m) / (2.0 * h),
            _ => 0.0,
        }
    });
    let dt = fd_step;
    let dtheta = match (
        tilt(land, face, edge, theta + dt, device)
            .landing()
            .and_then(|l| l.jaw),
        tilt(land, face, edge, theta - dt, device)
            .landing()
            .and_then(|l| l.jaw),
    ) {
        (Some(p), Some(m)) => (wrap_pi(p - m) / (2.0 * dt)).abs(),
        _ => 0.0,
    };
    Some((
        Linear {
            value,
            grad,
            vertex: 0.0,
        },
        dtheta,
    ))
}

/// A tilt breakpoint of `kind` about `edge` of `face` as a linear function of the centre of mass:
/// the transitional angle analytically ([`linearise::tip_angle`]), the limit (a dihedral angle)
/// as a constant, a breakpoint beyond the limit by central differences of the tilt function.
fn break_linear(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    (theta, kind): (f64, BreakKind),
    device: &Device,
    fd_step: f64,
) -> Linear {
    match kind {
        BreakKind::Transitional => linearise::tip_angle(&land.faces[face.0], edge.0),
        BreakKind::Limit => Linear {
            value: theta,
            grad: Vector3::zeros(),
            vertex: 0.0,
        },
        BreakKind::Released { .. } => {
            // Followed by bisection near where it is, at the centre of mass moved along each
            // axis and with the jaw edge turned (in-plane vertex displacements turn it by up to
            // 2/L per unit, and the tilt's axis with it).
            let hv = land.faces[face.0].edge_vertices(edge)[0];
            let h = fd_step * land.hull.diagonal;
            // The finite differences move it by far less than this, and no other breakpoint of
            // the function lies as near.
            let window = 1e-4;
            let near = |l: &Landscape, k: EdgeId| {
                locate_break(l, face, k, device, theta - window, theta + window)
            };
            let at = |dc: Vector3<f64>| -> Option<f64> {
                let l = land.with_com(land.com + dc).as_executed();
                let k = l.faces[face.0].edge_from(hv)?;
                near(&l, k)
            };
            let grad = Vector3::from_fn(|k, _| {
                let mut e = Vector3::zeros();
                e[k] = h;
                match (at(e), at(-e)) {
                    (Some(p), Some(m)) => (p - m) / (2.0 * h),
                    _ => 0.0,
                }
            });
            let rf = &land.faces[face.0];
            let turned = |phi: f64| -> Option<f64> {
                let mut l = land.clone();
                l.faces[face.0] = turn_edge(rf, edge, phi, land.band());
                near(&l, edge)
            };
            let dphi = fd_step;
            let vertex = match (turned(dphi), turned(-dphi)) {
                (Some(p), Some(m)) => ((p - m) / (2.0 * dphi)).abs() * 2.0 / rf.edge_length(edge),
                _ => 0.0,
            };
            Linear {
                value: theta,
                grad,
                vertex,
            }
        }
    }
}

/// `rf` with edge `edge` turned by `phi` about its midpoint in the face plane (its ends moved
/// apart along the edge's normal), the rest of the polygon as it is.
fn turn_edge(
    rf: &crate::pose::RestingFace,
    edge: EdgeId,
    phi: f64,
    band: &crate::pose::StabilityBand,
) -> crate::pose::RestingFace {
    let (ia, ib) = rf.ends(edge);
    let (a, b) = (rf.polygon[ia], rf.polygon[ib]);
    let mid = nalgebra::center(&a, &b);
    let half = (b - a) / 2.0;
    let (s, c) = phi.sin_cos();
    let turned = nalgebra::Vector2::new(c * half.x - s * half.y, s * half.x + c * half.y);
    let mut polygon = rf.polygon.clone();
    polygon[ia] = mid - turned;
    polygon[ib] = mid + turned;
    rf.with_polygon(polygon, band)
}

/// Every linearised condition of the plan (see the module doc), deviations indexed by step − 1.
pub fn conditions(
    land: &Landscape,
    t: &Trace,
    steps: &[Step],
    options: &MarginOptions,
) -> Vec<RobustRow> {
    // The landings since the last push or squeeze turned the part by up to the device's
    // release yaw each ([`crate::device`]), a physical tolerance taken at its bound.
    let mut turn = LandingTurn::new(options.device.release_yaw);
    let landed: Vec<f64> = steps
        .iter()
        .map(|s| {
            let before = turn.so_far;
            turn = turn.after(s.command());
            before
        })
        .collect();
    let mut c = ConditionRows {
        land,
        t,
        landed,
        fd_step: options.finite_difference_step,
        rows: Vec::new(),
        weights: weights(land, options),
        jaw_cache: HashMap::new(),
        break_cache: HashMap::new(),
        must_stay_stable: BTreeSet::new(),
        push_stable: BTreeSet::new(),
    };
    for &(i, s) in &t.visits {
        let step = &steps[i];
        match step.action {
            StepKind::Push => c.push(i, step, s),
            StepKind::Squeeze => c.squeeze(i, step, s),
            StepKind::Tilt => c.tilt(i, step, s),
        }
    }
    c.device_range(steps, &options.device);
    let ConditionRows {
        mut rows,
        mut must_stay_stable,
        mut push_stable,
        ..
    } = c;
    for &e in &t.ends {
        let st = t.model.state(e);
        must_stay_stable.insert(st.face);
        // The final edge, as an edge of the push function that decides the face's pushes (the
        // footprint's stops that leave it, where the footprint decides).
        let slot = t.model.slot_of[st.face.0].expect("states rest on stable faces");
        let f = &t.model.faces[slot];
        match &f.footprint {
            None => push_stable.extend(st.edge().map(|k| (st.face, k))),
            Some(_) => push_stable.extend(
                f.footprint_stops
                    .iter()
                    .filter(|x| x.state == e)
                    .map(|x| (st.face, EdgeId(x.edge))),
            ),
        }
    }
    structural_rows(
        land,
        t,
        (&must_stay_stable, &push_stable),
        options.weight_vertex == 0.0,
        &mut rows,
    );
    rows
}

/// The rows of [`conditions`] as the trace's visits add them, with the linearisations they share.
struct ConditionRows<'a, 'l, 'h> {
    land: &'a Landscape<'h>,
    t: &'a Trace<'l, 'h>,
    /// Per step, how far the landings since the last push or squeeze may have turned the part.
    landed: Vec<f64>,
    fd_step: f64,
    rows: Vec<RobustRow>,
    /// The error set's unit weights, to choose between sufficient conditions.
    weights: lp::Weights,
    jaw_cache: HashMap<StateId, (Linear, f64)>,
    break_cache: HashMap<(FaceId, EdgeId, u64), Linear>,
    /// Faces whose stability some transition relies on.
    must_stay_stable: BTreeSet<FaceId>,
    /// Edges whose push-stability some transition relies on.
    push_stable: BTreeSet<(FaceId, EdgeId)>,
}

impl ConditionRows<'_, '_, '_> {
    /// A push of step `i` on state `s` stays in the basin of the edge it aligns.
    fn push(&mut self, i: usize, step: &Step, s: StateId) {
        let (land, t) = (self.land, self.t);
        let st = t.model.state(s);
        let rf = &land.faces[st.face.0];
        let var = i - 1;
        let slot = t.model.slot_of[st.face.0].expect("states rest on stable faces");
        let Some(next) = t.model.step(&step_action(step), s) else {
            return;
        };
        let Some(e) = t.model.state(next).edge() else {
            return;
        };
        // The push function that decides the push: the jaw's footprint's where it reaches beyond
        // the face (`crate::lift`, "The footprint in the model"), the face's otherwise. The
        // footprint's vertices are points of the part as the face's are.
        let f = &t.model.faces[slot];
        let Some(pf) = f.deciding_push() else {
            return;
        };
        let (polygon, footprint) = match &f.footprint {
            Some(fp) => (&fp.polygon, true),
            None => (&rf.polygon, false),
        };
        let k = if footprint {
            match pf.outcome(st.jaw + step.angle).edge() {
                Some(k) => k,
                None => return,
            }
        } else {
            e.0
        };
        let Some(idx) = pf.stable_edges.iter().position(|&x| x == k) else {
            return;
        };
        // Keyed by the deciding push function's edge (the footprint's, where it decides).
        self.push_stable.insert((st.face, EdgeId(k)));
        let m = pf.stable_edges.len();
        let lo_v = pf.breakpoints[(idx + m - 1) % m].vertex;
        let hi_v = pf.breakpoints[idx].vertex;
        let basin = pf.basins[idx];
        let width = basin[1] - basin[0];
        let (jaw, dtheta) = jaw_linear(land, t, s, self.fd_step, &mut self.jaw_cache);
        let s_lo = wrap_tau(jaw.value + step.angle - basin[0]);
        let yaw = self.landed[i];
        let b_lo = linearise::point_angle(rf, polygon[lo_v]);
        let b_hi = linearise::point_angle(rf, polygon[hi_v]);
        // α_i + e_i: each turn is executed within its own error ([`crate::device`]); the
        // part aligned with the jaw as it really was, so an earlier error does not add.
        let coupling = 1.0;
        let prefix = format!("step {} (push): face {} to edge {e},", i + 1, st.face.0);
        let what = |side: &str, v: usize| {
            let at = if footprint {
                let p = polygon[v];
                format!("the jaw's footprint's vertex ({:.4}, {:.4})", p.x, p.y)
            } else {
                format!("hull vertex {}", rf.hull_vertices[v])
            };
            format!("{prefix} {side} breakpoint at {at}")
        };
        // The tilt that produced a landing turned by its error turns the jaw it left.
        self.rows.push(RobustRow {
            angle: Some((var, 1.0)),
            constant: s_lo - yaw,
            push_l1: coupling,
            tilt_l1: dtheta,
            com: jaw.grad - b_lo.grad,
            vertex: jaw.vertex + b_lo.vertex,
            label: what("lower", lo_v),
        });
        self.rows.push(RobustRow {
            angle: Some((var, -1.0)),
            constant: width - s_lo - yaw,
            push_l1: coupling,
            tilt_l1: dtheta,
            com: b_hi.grad - jaw.grad,
            vertex: jaw.vertex + b_hi.vertex,
            label: what("upper", hi_v),
        });
        let on = if footprint {
            " of the jaw's footprint"
        } else {
            ""
        };
        self.friction_holds(
            (var, s_lo, yaw),
            (rf, pf, &prefix, on),
            [basin[0], width],
            (jaw, dtheta),
        );
    }

    /// The rows that keep a push clear of the edges the jaw's friction may hold
    /// ([`crate::planar::PushFunction::with_jaw_friction`]) in its basin (start and width): the
    /// push's deviation variable `var`, its jaw angle `s_psi` past the basin's start and the turn
    /// `yaw` the landings before it may add, as the basin rows have them. An
    /// unstable edge the part turns over on its way stays unheld, its miss above the friction
    /// angle; before an edge it does not reach, the push stays short of where that edge's contest
    /// begins or would begin ([`crate::planar::Hold::contest_start`]). Without these a centre of
    /// mass that makes an edge hold leaves the push a tie the margin did not see.
    fn friction_holds(
        &mut self,
        (var, s_psi, yaw): (usize, f64, f64),
        (rf, pf, prefix, on): (&RestingFace, &PushFunction, &str, &str),
        [lo_b, width]: [f64; 2],
        (jaw, dtheta): (Linear, f64),
    ) {
        let friction = self.t.model.device().friction_band();
        if friction.is_nan() || friction <= pf.tie_tolerance() {
            return;
        }
        for h in pf.holds() {
            let f_rel = wrap_tau(h.flush - lo_b);
            if f_rel >= width {
                continue;
            }
            let k = h.edge;
            let label = |what: &str| format!("{prefix} {what} edge {k}{on}");
            // The push turns the part over edge k when ψ lies beyond it from the stable edge,
            // on the side its contest would cover.
            let beyond = if h.toward_start {
                s_psi > f_rel
            } else {
                s_psi < f_rel
            };
            let miss = if h.toward_start {
                linearise::lead(rf, pf, k).neg()
            } else {
                linearise::trail(rf, pf, k).neg()
            };
            let unheld = plain_row(
                &miss.minus(&Linear::constant(friction)),
                label("the jaw's friction holds no"),
            );
            if beyond {
                self.rows.push(unheld);
                continue;
            }
            // Where the contest would begin (`Hold::contest_start`): the neighbour's flush angle
            // when the friction reaches across the whole cone, which the centre of mass does not
            // move; else the missed vertex's direction + π ∓ friction, which it turns as it turns
            // that vertex's polar angle.
            let inner = Linear {
                value: h.contest_start(friction),
                ..if h.spans_cone(friction) {
                    linearise::push_flush(pf, h.neighbour)
                } else {
                    linearise::point_angle(rf, pf.polygon[h.vertex])
                }
            };
            // ψ stays below the contest's start (above its end for a contest below ψ), in the
            // basin's unwrapped angles (a basin may be wider than π).
            let sign = if h.toward_start { -1.0 } else { 1.0 };
            let inner_rel = f_rel + wrap_pi(inner.value - h.flush);
            let short = RobustRow {
                angle: Some((var, sign)),
                constant: sign * (s_psi - inner_rel) - yaw,
                push_l1: 1.0,
                tilt_l1: dtheta,
                com: (jaw.grad - inner.grad) * sign,
                vertex: jaw.vertex + inner.vertex,
                label: label("short of the jaw angles the jaw's friction holds"),
            };
            // Short of an edge that does not hold, either keeps the push decided: it stays
            // unheld, or the push stays short of where a hold would begin. The one that allows
            // the larger errors at the error set's unit weights is kept (each is sufficient; the
            // margins of one error alone and the re-centred plan's inherit the choice, so they
            // may be smaller than the other row would allow).
            let scale = |r: &RobustRow| r.constant / r.worst_case(&self.weights);
            let keep = if h.miss >= friction && scale(&unheld) > scale(&short) {
                unheld
            } else {
                short
            };
            self.rows.push(keep);
        }
    }

    /// A squeeze of step `i` on state `s` stays in the basin of the orientation it settles in.
    fn squeeze(&mut self, i: usize, step: &Step, s: StateId) {
        let (land, t) = (self.land, self.t);
        let st = t.model.state(s);
        let var = i - 1;
        let slot = t.model.slot_of[st.face.0].expect("states rest on stable faces");
        let Some(sq) = t.model.faces[slot].squeeze.as_ref().map(|q| &q.function) else {
            return;
        };
        let Some((idx, _)) = sq.settle(st.jaw + step.angle) else {
            return;
        };
        // The diameter function's maxima are chord directions of the polygon: they do
        // not move with the centre of mass, only the incoming jaw angle may.
        let basin = sq.basins[idx];
        let width = basin[1] - basin[0];
        // A maximum is the direction of a chord v − w, turned by at most 2/|v − w| per
        // unit of displacement; a chord at a maximum is at least the smallest width long.
        let min_width = sq
            .stable
            .iter()
            .map(|x| x.width)
            .fold(f64::INFINITY, f64::min);
        let chord = 2.0 / min_width;
        let (jaw, dtheta) = jaw_linear(land, t, s, self.fd_step, &mut self.jaw_cache);
        let s_lo = wrap_period(jaw.value + step.angle - basin[0], PI);
        // The jaws' friction holds the part within its angle of either maximum
        // ([`crate::planar::SqueezeFunction::with_jaw_friction`]).
        let off = self.landed[i] + t.model.device().friction_band();
        let what = |side: &str| {
            format!(
                "step {} (squeeze): face {} into orientation {idx}, {side} maximum of the diameter function",
                i + 1,
                st.face.0
            )
        };
        self.rows.push(RobustRow {
            angle: Some((var, 1.0)),
            constant: s_lo - off,
            push_l1: 1.0,
            tilt_l1: dtheta,
            com: jaw.grad,
            vertex: jaw.vertex + chord,
            label: what("lower"),
        });
        self.rows.push(RobustRow {
            angle: Some((var, -1.0)),
            constant: width - s_lo - off,
            push_l1: 1.0,
            tilt_l1: dtheta,
            com: -jaw.grad,
            vertex: jaw.vertex + chord,
            label: what("upper"),
        });
    }

    /// A tilt of step `i` on state `s` stays within the piece of its tilt function it is on, on
    /// the same side of the transitional angle, and its landing face stays stable.
    fn tilt(&mut self, i: usize, step: &Step, s: StateId) {
        let (land, t) = (self.land, self.t);
        let st = t.model.state(s);
        let rf = &land.faces[st.face.0];
        let var = i - 1;
        let Some(edge) = st.edge() else { return };
        let breaks = t.model.tilt_breaks(s);
        let piece = breaks.partition_point(|b| b.0 < step.angle);
        let what = |s: &str| format!("step {} (tilt): face {} edge {edge} {s}", i + 1, st.face.0);
        let linear = |b: &(f64, f64, BreakKind), cache: &mut HashMap<_, Linear>| {
            *cache
                .entry((st.face, edge, b.0.to_bits()))
                .or_insert_with(|| {
                    break_linear(
                        land,
                        st.face,
                        edge,
                        (b.0, b.2),
                        t.model.device(),
                        self.fd_step,
                    )
                })
        };
        if piece > 0 {
            let b = linear(&breaks[piece - 1], &mut self.break_cache);
            self.rows.push(RobustRow {
                angle: Some((var, 1.0)),
                constant: step.angle - b.value,
                push_l1: 0.0,
                tilt_l1: 1.0,
                com: -b.grad,
                vertex: b.vertex,
                label: what(&format!(
                    "stays past its breakpoint at {:.3}°",
                    b.value.to_degrees()
                )),
            });
        }
        if let Some(up) = breaks.get(piece) {
            let b = linear(up, &mut self.break_cache);
            self.rows.push(RobustRow {
                angle: Some((var, -1.0)),
                constant: b.value - step.angle,
                push_l1: 0.0,
                tilt_l1: 1.0,
                com: b.grad,
                vertex: b.vertex,
                label: what(&format!(
                    "stays below its breakpoint at {:.3}°",
                    b.value.to_degrees()
                )),
            });
        }
        let (theta_k, limit, reachable) = transitional(land, st.face, edge);
        let th = linearise::tip_angle(rf, edge.0);
        if reachable && step.angle > theta_k {
            // Tipped past the transitional angle within the limit: that stays so.
            self.rows.push(RobustRow {
                angle: None,
                constant: limit - th.value,
                push_l1: 0.0,
                tilt_l1: 0.0,
                com: -th.grad,
                vertex: th.vertex,
                label: what("stays reachable (θ below the tilt limit)"),
            });
        } else if !reachable && step.angle < limit {
            // Below the limit, with the transitional angle beyond it: it must not come
            // down to the tilt.
            self.rows.push(RobustRow {
                angle: Some((var, -1.0)),
                constant: th.value - step.angle,
                push_l1: 0.0,
                tilt_l1: 1.0,
                com: th.grad,
                vertex: th.vertex,
                label: what("stays below its transitional angle"),
            });
        }
        if let Some(next) = t.model.step(&step_action(step), s) {
            let g = t.model.state(next).face;
            if g != st.face {
                self.must_stay_stable.insert(g);
            }
        }
    }

    /// The device's range: the command within max_tilt (the device refuses larger commands).
    fn device_range(&mut self, steps: &[Step], device: &Device) {
        for (i, step) in steps.iter().enumerate().skip(1) {
            if step.action == StepKind::Tilt {
                self.rows.push(RobustRow {
                    angle: Some((i - 1, -1.0)),
                    constant: device.max_tilt - step.angle,
                    push_l1: 0.0,
                    tilt_l1: 0.0,
                    com: Vector3::zeros(),
                    vertex: 0.0,
                    label: format!("step {} (tilt): within the device's max_tilt", i + 1),
                });
                // A tilt lifts the face: the executed tilt θ + η must stay positive.
                self.rows.push(RobustRow {
                    angle: Some((i - 1, 1.0)),
                    constant: step.angle,
                    push_l1: 0.0,
                    tilt_l1: 1.0,
                    com: Vector3::zeros(),
                    vertex: 0.0,
                    label: format!("step {} (tilt): positive", i + 1),
                });
            }
        }
    }
}

/// The row keeping `l` positive, a condition on the centre of mass (and vertices) alone.
fn plain_row(l: &Linear, label: String) -> RobustRow {
    RobustRow {
        angle: None,
        constant: l.value,
        push_l1: 0.0,
        tilt_l1: 0.0,
        com: l.grad,
        vertex: l.vertex,
        label,
    }
}

/// The structure the transitions rely on (module doc): faces in `must_stay_stable` stay stable
/// and deeper than shallow (a landing face that became unstable or shallow would roll or drain
/// on; the final face must exist); every
/// unstable face stays unstable and every push-unstable edge of a stable face stays unstable (a
/// new stable face or edge adds initial states the plan was not made for, or splits a basin);
/// the edges in `push_stable` (push outcomes, the final edge) stay push-stable. A stable face or
/// edge no transition relies on may disappear: it only removes initial states. `com_alone`:
/// the centre of mass is the only error the margin scales in these rows (no vertex
/// displacements), which a pass's bound on the ball may use ([`linearise::pass_bounded`]).
fn structural_rows(
    land: &Landscape,
    t: &Trace,
    (must_stay_stable, push_stable): (&BTreeSet<FaceId>, &BTreeSet<(FaceId, EdgeId)>),
    com_alone: bool,
    rows: &mut Vec<RobustRow>,
) {
    // Where each shallow face drains to ([`crate::pose`]), traced only for a part that has one.
    let rests = land
        .faces
        .iter()
        .any(|f| f.stability == Stability::Shallow)
        .then(|| land.face_rests());
    for rf in &land.faces {
        let f = rf.face.0;
        let dist: Vec<Linear> = (0..rf.len())
            .map(|k| linearise::edge_distance(rf, k))
            .collect();
        let nearest = (0..rf.len())
            .min_by(|&a, &b| dist[a].value.total_cmp(&dist[b].value))
            .expect("a face has edges");
        match rf.stability {
            Stability::Stable if !must_stay_stable.contains(&rf.face) => {}
            Stability::Stable => {
                for (k, d) in dist.iter().enumerate() {
                    rows.push(plain_row(d, format!("face {f} stays stable (edge {k})")));
                }
                // A stable face whose barrier sinks to the shallow limit is shallow, one the part
                // drains off (`crate::pose` module doc): a plate standing on its narrow end, its
                // centre of mass moved towards one side, falls back off that end. The pass's
                // tangent bounds it from below everywhere; its bound on the ball is exact at its
                // root only, so it serves where the centre of mass is the row's only error.
                let limit = Linear::constant(land.band().shallow);
                if limit.value > 0.0 {
                    for k in 0..rf.len() {
                        let pass = if com_alone {
                            linearise::pass_bounded(rf, k, limit.value, Side::AtLeast)
                        } else {
                            linearise::pass(rf, k)
                        };
                        rows.push(plain_row(
                            &pass.minus(&limit),
                            format!("face {f} stays deeper than shallow (pass over edge {k})"),
                        ));
                    }
                }
            }
            Stability::Unstable => {
                let d = dist[nearest].neg();
                rows.push(plain_row(
                    &d,
                    format!("face {f} stays unstable (edge {nearest})"),
                ));
            }
            Stability::Marginal => {
                // A tie is data: the margin is the distance to deciding it either way.
                let d = &dist[nearest];
                let d = if d.value >= 0.0 { *d } else { d.neg() };
                rows.push(plain_row(
                    &d,
                    format!("face {f} is marginal (edge {nearest})"),
                ));
            }
            // A shallow face keeps draining: its pass stays within the shallow limit and the
            // basin it drains into stays deeper. Otherwise it would be a marginal face, one a
            // real part may rest on and so a start of every plan (`Landscape::may_rest_on`).
            Stability::Shallow => {
                if let Some(k) = rf.drain {
                    // Bounded by the pass's worst case, not its tangent, which the pass's
                    // curvature overtakes on so shallow a face.
                    let limit = Linear::constant(land.band().shallow);
                    let pass = linearise::pass_bounded(rf, k.0, limit.value, Side::AtMost);
                    rows.push(plain_row(
                        &limit.minus(&pass),
                        format!("face {f} stays shallow (pass over edge {k})"),
                    ));
                }
                if let Some(crate::pose::Rest::Face { face: g }) = rests.as_ref().map(|r| r[f]) {
                    let below =
                        linearise::com_height(rf).minus(&linearise::com_height(&land.faces[g.0]));
                    rows.push(plain_row(
                        &below,
                        format!("face {f} stays shallow (face {} below it)", g.0),
                    ));
                }
            }
        }
        let Some(slot) = t.model.slot_of[f] else {
            continue;
        };
        // The push function that decides the face's pushes: a new stable edge of the jaw's
        // footprint splits a basin as one of the face's would.
        let Some(pf) = t.model.faces[slot].deciding_push() else {
            continue;
        };
        let on = if t.model.faces[slot].footprint.is_some() {
            "footprint "
        } else {
            ""
        };
        for k in 0..pf.len() {
            let lead = linearise::lead(rf, pf, k);
            let trail = linearise::trail(rf, pf, k);
            let label = |s: &str| format!("face {f} {on}edge {k}: {s}");
            if lead.value > 0.0 && trail.value > 0.0 {
                if !push_stable.contains(&(rf.face, EdgeId(k))) {
                    continue;
                }
                rows.push(plain_row(&lead, label("stays push-stable (δ⁻)")));
                rows.push(plain_row(&trail, label("stays push-stable (δ⁺)")));
            } else {
                let neg = if lead.value <= trail.value {
                    lead
                } else {
                    trail
                };
                rows.push(plain_row(&neg.neg(), label("stays push-unstable")));
            }
        }
    }
}

fn weights(land: &Landscape, options: &MarginOptions) -> Weights {
    Weights {
        alpha: options.weight_alpha,
        theta: options.weight_theta,
        com: options.weight_com * land.hull.diagonal,
        vertex: options.weight_vertex * land.hull.diagonal,
    }
}

fn values(sol: &lp::LpSolution, w: &Weights, units: &str) -> MarginValues {
    let t = if sol.status.has_solution() {
        sol.scale
    } else {
        None
    };
    MarginValues {
        angle_deg: t.map(|t| (t * w.alpha).to_degrees()),
        tilt_deg: t.map(|t| (t * w.theta).to_degrees()),
        com: t.map(|t| t * w.com),
        vertex: t.filter(|_| w.vertex > 0.0).map(|t| t * w.vertex),
        com_units: units.to_string(),
        scale: t,
        status: sol.status.clone(),
        binding: sol.binding.clone(),
    }
}

fn no_margin(units: &str, reason: String, steps: &[Step]) -> Margin {
    let v = MarginValues {
        angle_deg: None,
        tilt_deg: None,
        com: None,
        vertex: None,
        com_units: units.to_string(),
        scale: None,
        status: MarginStatus::NoMargin,
        binding: None,
    };
    Margin {
        margin: v.clone(),
        separate: None,
        recentred: Recentred {
            margin: v,
            steps: steps.iter().map(|s| s.angle).collect(),
        },
        monte_carlo: None,
        orients: false,
        reason: Some(reason),
        conditions: 0,
        solver_rows: 0,
    }
}

/// Robustness margins of a plan: the largest uniform scale of jaw, tilt and centre-of-mass
/// errors under which the plan still works, for the plan as given and re-centred, checked by
/// Monte Carlo against the real mechanics.
///
/// Arguments: the part's landscape, the plan's steps ([`crate::plan::PlanResult::steps`],
/// initial push first), the options.
///
/// Returns: a [`Margin`]. A plan that does not orient the part nominally (a tie, or several
/// final poses not related by a symmetry) has status `no_margin` with the reason.
///
/// Errors: invalid options or steps, a part the planner cannot model, a dump that cannot be
/// written ([`MarginError`]).
///
/// Complexity: one replay per initial state, O(1) rows per visited state, two conic solves of a
/// few rows per step (after pruning), and 2 × `draws` Monte Carlo replays, each building a
/// landscape and a plan model.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::hull::convex_hull;
/// use sensorless::margin::{plan_margin, MarginOptions, MarginStatus};
/// use sensorless::plan::{Step, StepKind};
/// use sensorless::pose::Landscape;
/// use sensorless::Tolerances;
/// let mut p = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { p.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let hull = convex_hull(&p, &tol).unwrap();
/// let land = Landscape::new(&hull, Point3::new(0.5, 0.5, 0.5), &tol);
/// // A cube is oriented (up to its rotations) by the initial push; only the centre of mass
/// // matters: it may move by half a side before a face stops being stable.
/// let steps = [Step { action: StepKind::Push, angle: 0.0, interval: [-3.14, 3.14] }];
/// let m = plan_margin(&land, &steps, &MarginOptions::default().weights(0.0, 0.0, 1.0).draws(0)).unwrap();
/// assert_eq!(m.margin.status, MarginStatus::Solved);
/// assert!((m.margin.com.unwrap() - 0.5).abs() < 1e-6);
/// ```
pub fn plan_margin(
    land: &Landscape,
    steps: &[Step],
    options: &MarginOptions,
) -> Result<Margin, MarginError> {
    plan_margin_until(land, steps, options, &Deadline::none())
}

/// [`plan_margin`] that gives up once `deadline` passes: the Monte Carlo check looks at it before
/// every draw and, once it has passed, stops with [`MarginError::DeadlinePassed`] (never with
/// rates from fewer draws than asked for).
pub fn plan_margin_until(
    land: &Landscape,
    steps: &[Step],
    options: &MarginOptions,
    deadline: &Deadline,
) -> Result<Margin, MarginError> {
    let group = symmetry_of(land);
    plan_margin_in(land, &group, steps, options, deadline)
}

/// [`plan_margin_until`] with the part's symmetry group already computed (it must be
/// [`crate::plan::symmetry_group`] of the landscape's hull and centre of mass), for a caller that has it from
/// the plan ([`crate::plan::shortest_plan_in`]).
pub fn plan_margin_in(
    land: &Landscape,
    group: &SymmetryGroup,
    steps: &[Step],
    options: &MarginOptions,
    deadline: &Deadline,
) -> Result<Margin, MarginError> {
    plan_margin_with(
        &Tilts::new(land, &options.device),
        group,
        steps,
        options,
        deadline,
    )
}

/// [`plan_margin_in`] with the part's tilt functions taken from `tilts` (the nominal model's
/// are the same functions as the planner's).
pub fn plan_margin_with(
    tilts: &Tilts,
    group: &SymmetryGroup,
    steps: &[Step],
    options: &MarginOptions,
    deadline: &Deadline,
) -> Result<Margin, MarginError> {
    let land = tilts.landscape();
    let (mut m, tr, fixed_scale) = margins(tilts, steps, options)?;
    if m.reason.is_some() {
        return Ok(m);
    }
    let first = *tr.ends.iter().next().expect("at least one initial state");
    m.orients = tr.model.state(first).edge().is_some()
        && tr
            .ends
            .iter()
            .all(|&s| tr.model.equivalent(group, first, s));
    if !m.orients {
        return Ok(no_margin(
            &options.units,
            format!(
                "the nominal plan ends in {} poses not related by a symmetry",
                tr.ends.len()
            ),
            steps,
        ));
    }
    if let (MarginStatus::Solved | MarginStatus::AlmostSolved, Some(t)) =
        (&m.margin.status, fixed_scale)
    {
        if options.draws > 0 && t > 0.0 {
            let w = weights(land, options);
            let st = tr.model.state(first);
            let edge = st.edge().expect("orients: the end has an edge flush");
            let goal = (st.face, land.faces[st.face.0].edge_vertices(edge)[0]);
            let eps = monte_carlo::ErrorSize {
                alpha: t * w.alpha,
                theta: t * w.theta,
                com: t * w.com,
                vertex: t * w.vertex,
            };
            let mc = monte_carlo::check(land, steps, goal, group, &eps, options, deadline)
                .map_err(|_| MarginError::DeadlinePassed)?;
            m.monte_carlo = Some(mc);
        }
    }
    Ok(m)
}

/// The margins of keeping every state's outcome of every step (module doc), whether or not the
/// plan orients the part: [`plan_margin`] without its orientation requirement and without the
/// Monte Carlo check (`orients` is false, `monte_carlo` None). Useful for partial plans.
///
/// Errors: as [`plan_margin`].
pub fn outcome_margin(
    land: &Landscape,
    steps: &[Step],
    options: &MarginOptions,
) -> Result<Margin, MarginError> {
    margins(&Tilts::new(land, &options.device), steps, options).map(|(m, _, _)| m)
}

fn margins<'l, 'h>(
    tilts: &Tilts<'l, 'h>,
    steps: &[Step],
    options: &MarginOptions,
) -> Result<(Margin, Trace<'l, 'h>, Option<f64>), MarginError> {
    let land = tilts.landscape();
    options.validate()?;
    if steps.first().is_none_or(|s| s.action != StepKind::Push) {
        return Err(MarginError::InvalidPlan {
            detail: "a plan opens with its initial push".into(),
        });
    }
    let tr = trace_with(tilts, steps, &options.device)?;
    if let Some(why) = &tr.failure {
        return Ok((no_margin(&options.units, why.clone(), steps), tr, None));
    }
    let rows = conditions(land, &tr, steps, options);
    let w = weights(land, options);
    let n = steps.len() - 1;
    let dump = |stem: &'static str| options.dump_dir.as_deref().map(|d| (d, stem));
    let fixed = lp::solve(
        n,
        &rows,
        &w,
        lp::AngleMode::Fixed,
        options.ball,
        &options.solver,
        dump("margin-fixed"),
    )?;
    let free = lp::solve(
        n,
        &rows,
        &w,
        lp::AngleMode::Free,
        options.ball,
        &options.solver,
        dump("margin-recentred"),
    )?;
    let recentred_steps: Vec<f64> = steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let d = if i == 0 { 0.0 } else { free.deltas[i - 1] };
            match s.action {
                StepKind::Push | StepKind::Squeeze if i > 0 => wrap_pi(s.angle + d),
                _ => s.angle + d,
            }
        })
        .collect();
    let m = Margin {
        margin: values(&fixed, &w, &options.units),
        separate: Some(SeparateMargins::of(&rows, land.hull.diagonal)),
        recentred: Recentred {
            margin: values(&free, &w, &options.units),
            steps: recentred_steps,
        },
        monte_carlo: None,
        orients: false,
        reason: None,
        conditions: rows.len(),
        solver_rows: fixed.rows,
    };
    Ok((m, tr, fixed.scale))
}
