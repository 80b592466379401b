//! The paper's Lemma and Orientation-fixed Strategy (§II.A), and their verification by
//! simulation through the push function.
//!
//! # The Lemma, as stated
//! (a) for every face i, min_j φ_cij is unique, and for every vertex j
//!     min_j φ_cij > φ_cij + φ_aij + φ_ci(j−1) − π (the *no-skip* inequality: the push of the
//!     strategy moves edge j to edge j−1 and not farther, case c of Eq. 1);
//! (b) the same with φ_a: min_j φ_aij unique and min_j φ_aij > φ_aij + φ_cij + φ_ai(j+1) − π.
//! Both are evaluated with `Tolerances::angle`: a minimum within it of another, or an inequality
//! holding by less than it, fails (ties are data, never decided by rounding). Condition (b) is
//! condition (a) read in the mirrored view ([`super::phi_angles`]).
//!
//! # The Orientation-fixed Strategy (the Lemma's proof)
//! Faces sorted by min_j φ_cij ascending give S_b(1..n); ϕ_i = π/2 − min_j φ_cij; m_i the vertex
//! count. After the initial push P(0), for i = 1..n the jaw turns by α_i = −ϕ_i + ε and pushes,
//! m_i times (TABLE III: m_i "denotes the replications"; m_i − 1 already suffice). On its own face
//! S_b(i) that push keeps the minimum's edge E_b(ij*) = v_{j*}v_{j*+1} flush and moves every other
//! edge j to j−1, so after m_i pushes every start ends on E_b(ij*); on an earlier face k < i the
//! push keeps its fixed edge flush because |α_i| < ϕ_k. The faces later in the order are moved
//! arbitrarily but deterministically, which the proof does not need to control.
//!
//! **ε interval.** The proof needs, for each group i (in the view of each face, α_view = s·α):
//! * own face, fixed edge stays: 0 < ε < ϕ_i + π/2 − φ_a(j*+1);
//! * own face, other edges move by exactly one: ε < φ_cj − min φ_c and
//!   ε > ϕ_i − (3π/2 − φ_cj − φ_aj − φ_c(j−1));
//! * each earlier face k stays on its fixed edge: s·(−ϕ_i + ε) ∈ (−(π/2 − φ_ck(j*)), π/2 −
//!   φ_ak(j*+1)).
//!
//! The strategy uses one ε, the centre of the intersection of these intervals (the paper's
//! "ε"), reported with the interval.
//!
//! **Physical sense.** Each group's push is turned in the sense of the view of its own face
//! (α_table = sign(view) · α_view). For a consistent handedness (the physical [`LemmaReport`]) that is one
//! sense for all; for the paper's per-face listing ([`paper_handedness`]) it is the most charitable
//! reading of the paper, which does not say.
//!
//! # Verification
//! Independently of the inequalities, [`lemma_with`] applies the pushes through every face's
//! table-frame push function, from every stable edge and from `samples` evenly spaced continuous
//! jaw angles; ties branch into every candidate. A face is oriented when every start ends on one
//! edge. "Lemma conditions hold" and "strategy verified" are reported separately; where they
//! disagree, `disagreement` names the face and the push step.
//!
//! The simulation gives exactly the sets a push-by-push replay gives, but skips the pushes whose
//! outcome it knows: a part with thousands of stable faces has thousands of groups of pushes, and
//! each face sees them all. Most of them move no current edge of a face, or move its edges onto
//! the same set of edges as the previous group did (the groups' angles change little from one to
//! the next), so after one push-function call per current edge such a run of groups is skipped
//! up to the first push whose angle leaves every current edge's steady span (`simulate`).

use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeSet;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::fmt::Write as _;

use super::error::PlanarError;
use super::phi::{no_skip_rhs, FaceView, Handedness, MinPhi, PhiAngles};
use super::push::{push_function, relative_transfer, Breakpoint, PushFunction};
use super::squeeze::{squeeze_function, SqueezeFunction};
use super::wrap_tau;
use crate::hull::VertexId;
use crate::pose::{RestingFace, Stability};
use crate::tolerance::Tolerances;

/// Default number of evenly spaced continuous starting jaw angles per face in the verification.
pub const DEFAULT_SAMPLES: usize = 3600;

/// The planar mechanics of one resting face in its table frame (the `push` / `squeeze` JSON
/// objects of a stable pose). Build with [`PoseMechanics::new`].
#[derive(Debug, Clone, Serialize)]
pub struct PoseMechanics {
    /// Hull face id.
    pub face: usize,
    /// Push function summary and φ angles.
    pub push: PushReport,
    /// Squeeze function summary.
    pub squeeze: SqueezeReport,
}

/// JSON summary of a push function with the paper's φ angles (table sense).
#[derive(Debug, Clone, Serialize)]
pub struct PushReport {
    /// Stable edges (counter-clockwise).
    pub stable_edges: Vec<usize>,
    /// Breakpoints (jaw angles, vertex, neighbouring stable edges).
    pub breakpoints: Vec<Breakpoint>,
    /// Per stable edge: [lo, hi] of jaw angles.
    pub basins: Vec<[f64; 2]>,
    /// φ_c per vertex.
    pub phi_c: Vec<f64>,
    /// φ_a per vertex.
    pub phi_a: Vec<f64>,
    /// min_j φ_c.
    pub min_phi_c: MinPhi,
    /// min_j φ_a.
    pub min_phi_a: MinPhi,
    /// Degenerate cases.
    pub degenerate: Vec<String>,
}

/// JSON summary of a squeeze function.
#[derive(Debug, Clone, Serialize)]
pub struct SqueezeReport {
    /// Stable jaw orientations θ in [0, π) (local minima of the diameter function).
    pub stable_orientations: Vec<f64>,
    /// Breakpoints θ in [0, π) (local maxima).
    pub breakpoints: Vec<f64>,
    /// Per stable orientation: [lo, hi] basin.
    pub basins: Vec<[f64; 2]>,
    /// Width (diameter) at each stable orientation.
    pub widths: Vec<f64>,
    /// Degenerate cases.
    pub degenerate: Vec<String>,
}

impl PoseMechanics {
    /// Push and squeeze functions and φ angles of a resting face.
    pub fn new(face: &RestingFace, tol: &Tolerances) -> Result<Self, PlanarError> {
        let pf = push_function(&face.polygon, tol)?;
        let sq = squeeze_function(&face.polygon, tol)?;
        let phi = super::phi::phi_angles(&face.polygon);
        Ok(Self::from_parts(face.face.0, &pf, &sq, &phi, tol))
    }

    fn from_parts(
        face: usize,
        pf: &PushFunction,
        sq: &SqueezeFunction,
        phi: &PhiAngles,
        tol: &Tolerances,
    ) -> Self {
        PoseMechanics {
            face,
            push: PushReport {
                stable_edges: pf.stable_edges.clone(),
                breakpoints: pf.breakpoints.clone(),
                basins: pf.basins.clone(),
                phi_c: phi.phi_c.clone(),
                phi_a: phi.phi_a.clone(),
                min_phi_c: phi.min_phi_c(tol),
                min_phi_a: phi.min_phi_a(tol),
                degenerate: pf.degenerate.clone(),
            },
            squeeze: SqueezeReport {
                stable_orientations: sq.stable.iter().map(|s| s.angle).collect(),
                breakpoints: sq.breakpoints.clone(),
                basins: sq.basins.clone(),
                widths: sq.stable.iter().map(|s| s.width).collect(),
                degenerate: sq.degenerate.clone(),
            },
        }
    }
}

/// One of the Lemma's two conditions: (a) on φ_c, (b) on φ_a.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Condition {
    /// Condition (a).
    #[serde(rename = "a")]
    A,
    /// Condition (b).
    #[serde(rename = "b")]
    B,
}

impl Condition {
    /// The paper's letter.
    pub fn letter(&self) -> &'static str {
        match self {
            Condition::A => "a",
            Condition::B => "b",
        }
    }
}

impl std::fmt::Display for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.letter())
    }
}

/// How a Lemma condition fails at a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The smallest φ is not unique.
    MinNotUnique,
    /// A vertex cannot be skipped (φ_c + φ_a + φ_c(j−1) − π reaches the minimum).
    NoSkip,
}

impl FailureKind {
    /// The snake_case name (as in JSON).
    pub fn name(&self) -> &'static str {
        match self {
            FailureKind::MinNotUnique => "min_not_unique",
            FailureKind::NoSkip => "no_skip",
        }
    }

    /// In words.
    pub fn describe(&self) -> &'static str {
        match self {
            FailureKind::MinNotUnique => "the smallest φ is not unique",
            FailureKind::NoSkip => "a vertex cannot be skipped",
        }
    }
}

/// One failed Lemma condition, with the numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedCondition {
    /// The condition.
    pub condition: Condition,
    /// Hull face id.
    pub face: usize,
    /// Table-frame vertex index (None for a face-level failure).
    pub vertex: Option<usize>,
    /// How it fails.
    pub kind: FailureKind,
    /// Left-hand side (the minimum).
    pub lhs: f64,
    /// Right-hand side (the tied value, or φ_c + φ_a + φ_c(j−1) − π).
    pub rhs: f64,
}

/// Orientation-fixed Edge of one face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedEdge {
    /// Hull face id.
    pub face: usize,
    /// Table-frame edge index (`polygon[edge]` → `polygon[edge + 1]`).
    pub edge: usize,
    /// Hull vertex ids of the edge's end points.
    pub vertices: [VertexId; 2],
    /// Edges the simulation ended on (one element when verified).
    pub simulated: Vec<usize>,
}

/// The Orientation-fixed Strategy and its verification.
#[derive(Debug, Clone, Serialize)]
pub struct StrategyReport {
    /// Condition the strategy was built from ((a), or (b) when only (b) holds).
    pub built_from: Condition,
    /// Relative jaw rotations α in the table sense (counter-clockwise positive seen from above),
    /// one per push; `pushes[0] = 0` is the initial push P(D(α₀), 0).
    pub pushes: Vec<f64>,
    /// Valid ε interval [lo, hi] (empty when lo ≥ hi).
    pub epsilon_interval: [f64; 2],
    /// The ε used (centre of the interval; see `lemma` module doc when it is empty).
    pub epsilon: Option<f64>,
    /// D(α_f): the final jaw direction relative to the initial one, in [0, 2π).
    pub final_jaw_direction: f64,
    /// Every face ends on one edge from every start (simulation).
    pub verified: bool,
    /// Every face ends on the Orientation-fixed Edge the Lemma predicts (simulation).
    pub matches_prediction: bool,
    /// Where the Lemma and the simulation disagree: face and step.
    pub disagreement: Option<String>,
    /// Continuous starting angles per face used in the simulation.
    pub samples: usize,
}

/// Per-face numbers in the view the strategy uses.
#[derive(Debug, Clone, Serialize)]
pub struct FaceAnalysis {
    /// Hull face id.
    pub face: usize,
    /// The sense in which the face was read.
    pub handedness: Handedness,
    /// Hull vertex ids in view order (V_i1, V_i2, …).
    pub vertices: Vec<VertexId>,
    /// φ_c in view order.
    pub phi_c: Vec<f64>,
    /// φ_a in view order.
    pub phi_a: Vec<f64>,
    /// min_j φ_c (index in view order).
    pub min_phi_c: MinPhi,
    /// min_j φ_a (index in view order).
    pub min_phi_a: MinPhi,
}

/// The `lemma` JSON object.
#[derive(Debug, Clone, Serialize)]
pub struct LemmaReport {
    /// Condition (a) holds.
    pub condition_a: bool,
    /// Condition (b) holds.
    pub condition_b: bool,
    /// Every failure of (a) and (b).
    pub failed: Vec<FailedCondition>,
    /// Hull face ids in S_b order (ascending min φ of the condition used).
    pub order: Vec<usize>,
    /// ϕ_i = π/2 − min_j φ per face, in `order`.
    pub phi: Vec<f64>,
    /// m_i per face, in `order`.
    pub m: Vec<usize>,
    /// Faces of `order` whose minima are within the angle tolerance of the next face's.
    pub order_ties: Vec<[usize; 2]>,
    /// Orientation-fixed Edge per face, in `order`.
    pub orientation_fixed_edges: Vec<FixedEdge>,
    /// The strategy.
    pub strategy: StrategyReport,
    /// Faces given that were not stable (not analysed).
    pub skipped: Vec<usize>,
    /// Per-face φ numbers (in `order`), in the views of condition (a).
    pub faces: Vec<FaceAnalysis>,
}

/// The paper's per-face sense (see [`super::phi_angles`]): `Table` for a face whose outward normal
/// points against `up` (S1 of the hexahedron with up = +z), `Mirrored` for one pointing along
/// it; `None` when the normal is within `Tolerances::angle` of horizontal (undecided).
pub fn paper_handedness(
    faces: &[&RestingFace],
    up: &Vector3<f64>,
    tol: &Tolerances,
) -> Vec<Option<Handedness>> {
    let up = up.normalize();
    faces
        .iter()
        .map(|f| {
            let s = f.normal.normalize().dot(&up);
            if s.abs() <= tol.angle.sin() {
                None
            } else if s < 0.0 {
                Some(Handedness::Table)
            } else {
                Some(Handedness::Mirrored)
            }
        })
        .collect()
}

/// The Lemma and the Orientation-fixed Strategy in the physical sense (every face read
/// counter-clockwise seen from above), verified with [`DEFAULT_SAMPLES`] starts per face.
/// Faces that are not [`Stability::Stable`] are skipped and listed.
pub fn lemma(faces: &[&RestingFace], tol: &Tolerances) -> Result<LemmaReport, PlanarError> {
    let h = vec![Handedness::Table; faces.len()];
    lemma_with(faces, &h, DEFAULT_SAMPLES, tol)
}

struct Face<'a> {
    rf: &'a RestingFace,
    table: PushFunction,
    view: FaceView,
}

struct Built {
    order: Vec<usize>,
    mins: Vec<MinPhi>,
    phi: Vec<f64>,
    interval: [f64; 2],
    epsilon: Option<f64>,
    pushes: Vec<f64>,
    groups: Vec<(usize, usize)>,
    fixed_view_edge: Vec<usize>,
}

fn check_condition(
    name: Condition,
    faces: &[Face<'_>],
    tol: &Tolerances,
    failed: &mut Vec<FailedCondition>,
) -> bool {
    let mut ok = true;
    for f in faces {
        let phi = &f.view.phi;
        let min = phi.min_phi_c(tol);
        if !min.unique {
            ok = false;
            for &t in min.ties.iter().filter(|&&t| t != min.index) {
                failed.push(FailedCondition {
                    condition: name,
                    face: f.rf.face.0,
                    vertex: Some(f.view.table_vertex(t)),
                    kind: FailureKind::MinNotUnique,
                    lhs: min.value,
                    rhs: phi.phi_c[t],
                });
            }
        }
        for j in 0..f.view.len() {
            let rhs = no_skip_rhs(phi, j);
            if min.value - rhs <= tol.angle {
                ok = false;
                failed.push(FailedCondition {
                    condition: name,
                    face: f.rf.face.0,
                    vertex: Some(f.view.table_vertex(j)),
                    kind: FailureKind::NoSkip,
                    lhs: min.value,
                    rhs,
                });
            }
        }
    }
    ok
}

fn build(faces: &[Face<'_>], tol: &Tolerances) -> Built {
    let n = faces.len();
    let mins: Vec<MinPhi> = faces.iter().map(|f| f.view.phi.min_phi_c(tol)).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| mins[a].value.total_cmp(&mins[b].value).then(a.cmp(&b)));
    let phi: Vec<f64> = order.iter().map(|&i| FRAC_PI_2 - mins[i].value).collect();
    let fixed_view_edge: Vec<usize> = mins.iter().map(|m| m.index).collect();
    // Stay interval (view α) of every face's fixed edge, from the φ angles (the paper's bounds).
    let stay: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let p = &faces[i].view.phi;
            let j = mins[i].index;
            let m = p.phi_c.len();
            [-(FRAC_PI_2 - p.phi_c[j]), FRAC_PI_2 - p.phi_a[(j + 1) % m]]
        })
        .collect();
    let mut lo = 0.0_f64;
    let mut hi = f64::INFINITY;
    for (g, &i) in order.iter().enumerate() {
        let p = &faces[i].view.phi;
        let m = p.phi_c.len();
        let vphi = phi[g];
        hi = hi.min(stay[i][1] + vphi);
        for j in (0..m).filter(|&j| j != mins[i].index) {
            hi = hi.min(p.phi_c[j] - mins[i].value);
            let lower_edge = 3.0 * FRAC_PI_2 - p.phi_c[j] - p.phi_a[j] - p.phi_c[(j + m - 1) % m];
            lo = lo.max(vphi - lower_edge);
        }
        let sg = faces[i].view.handedness.alpha_sign();
        for &k in &order[..g] {
            let s = sg * faces[k].view.handedness.alpha_sign();
            if s > 0.0 {
                lo = lo.max(stay[k][0] + vphi);
                hi = hi.min(stay[k][1] + vphi);
            } else {
                lo = lo.max(vphi - stay[k][1]);
                hi = hi.min(vphi - stay[k][0]);
            }
        }
    }
    let interval = [lo, hi];
    let epsilon = if hi - lo > 2.0 * tol.angle {
        Some(0.5 * (lo + hi))
    } else {
        // The proof's interval is empty: fall back to half the smallest positive gap between a
        // face's two smallest φ_c, so that the simulation can still test the strategy.
        let gap = faces
            .iter()
            .map(|f| MinPhi::gap(&f.view.phi.phi_c))
            .filter(|&g| g > 2.0 * tol.angle)
            .fold(f64::INFINITY, f64::min);
        gap.is_finite().then_some(0.5 * gap)
    };
    let mut pushes = vec![0.0];
    let mut groups = Vec::with_capacity(n);
    if let Some(eps) = epsilon {
        for (g, &i) in order.iter().enumerate() {
            let start = pushes.len();
            let a = faces[i].view.handedness.alpha_sign() * (-phi[g] + eps);
            for _ in 0..faces[i].view.len() {
                pushes.push(a);
            }
            groups.push((start, pushes.len() - 1));
        }
    }
    Built {
        order,
        mins,
        phi,
        interval,
        epsilon,
        pushes,
        groups,
        fixed_view_edge,
    }
}

/// Margin beyond the tie tolerance inside which the simulation's shortcuts call the push function
/// instead of trusting an interval: far above the rounding of a sum of angles (~1e-15 rad), far
/// below any tolerance, so the shortcuts change no outcome (see [`simulate`]).
const SAFE: f64 = 1e-9;

/// The edges possible after each push of a sequence, run-length encoded: run `(last, lo, hi)`
/// covers the pushes after the previous run's `last` up to and including its own `last`, and its
/// set is `edges[lo..hi]` (sorted). One array holds every run's edges, so that a face the pushes
/// keep moving costs no allocation per push.
#[derive(Debug, Default, PartialEq)]
struct Trace {
    runs: Vec<(usize, usize, usize)>,
    edges: Vec<usize>,
}

impl Trace {
    fn set(&self, run: &(usize, usize, usize)) -> &[usize] {
        &self.edges[run.1..run.2]
    }

    /// Extends the trace so that the pushes up to `last` (inclusive) end on `set` (sorted,
    /// distinct).
    fn extend_sorted(&mut self, last: usize, set: &[usize]) {
        if let Some(r) = self.runs.last() {
            if self.set(r) == set {
                if let Some(r) = self.runs.last_mut() {
                    r.0 = last;
                }
                return;
            }
        }
        let lo = self.edges.len();
        self.edges.extend_from_slice(set);
        self.runs.push((last, lo, self.edges.len()));
    }

    /// The set after push `s` (empty past the end).
    fn at(&self, s: usize) -> BTreeSet<usize> {
        let r = self.runs.partition_point(|&(last, _, _)| last < s);
        self.runs
            .get(r)
            .map(|r| self.set(r).iter().copied().collect())
            .unwrap_or_default()
    }

    /// The set after the last push.
    fn last(&self) -> BTreeSet<usize> {
        self.runs
            .last()
            .map(|r| self.set(r).iter().copied().collect())
            .unwrap_or_default()
    }

    /// The first push after `after` whose set is not `want`.
    fn first_not(&self, after: usize, want: &BTreeSet<usize>) -> Option<usize> {
        let mut first = 0;
        for r in &self.runs {
            if r.0 > after && !self.set(r).iter().eq(want.iter()) {
                return Some(first.max(after + 1));
            }
            first = r.0 + 1;
        }
        None
    }
}

/// Minimum and maximum of the push angles over aligned blocks (a segment tree), to find the next
/// push outside an interval in O(log S) for S pushes. NaN propagates, so a NaN push is never
/// inside an interval.
struct PushTree {
    len: usize,
    size: usize,
    min: Vec<f64>,
    max: Vec<f64>,
}

impl PushTree {
    fn new(v: &[f64]) -> Self {
        let size = v.len().next_power_of_two().max(1);
        let mut min = vec![f64::INFINITY; 2 * size];
        let mut max = vec![f64::NEG_INFINITY; 2 * size];
        min[size..size + v.len()].copy_from_slice(v);
        max[size..size + v.len()].copy_from_slice(v);
        let nan_or = |a: f64, b: f64, f: fn(f64, f64) -> f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                f(a, b)
            }
        };
        for i in (1..size).rev() {
            min[i] = nan_or(min[2 * i], min[2 * i + 1], f64::min);
            max[i] = nan_or(max[2 * i], max[2 * i + 1], f64::max);
        }
        PushTree {
            len: v.len(),
            size,
            min,
            max,
        }
    }

    /// The first index ≥ `from` whose push is not strictly inside (lo, hi).
    fn first_outside(&self, from: usize, lo: f64, hi: f64) -> Option<usize> {
        self.descend(1, 0, self.size, from, lo, hi)
    }

    fn descend(
        &self,
        node: usize,
        l: usize,
        r: usize,
        from: usize,
        lo: f64,
        hi: f64,
    ) -> Option<usize> {
        if r <= from || l >= self.len || (self.min[node] > lo && self.max[node] < hi) {
            return None;
        }
        if r - l == 1 {
            return Some(l);
        }
        let mid = (l + r) / 2;
        self.descend(2 * node, l, mid, from, lo, hi)
            .or_else(|| self.descend(2 * node + 1, mid, r, from, lo, hi))
    }
}

/// Per polygon edge, the open interval of relative jaw rotations α that certainly keep it flush
/// (`relative_transfer(pf, edge, α)` is `Edge(edge)`): a stable edge's stay interval shrunk by
/// the tie tolerance and [`SAFE`]. None everywhere when the push function has contested
/// (marginal) edges or a basin narrower than that margin, where the basins alone do not decide
/// the outcome.
fn certain_stays(pf: &PushFunction, tie: f64) -> Vec<Option<(f64, f64)>> {
    let mut out = vec![None; pf.len()];
    let margin = tie + SAFE;
    let narrow = pf.basins.iter().any(|b| b[1] - b[0] <= 2.0 * margin);
    if !pf.contested.is_empty() || narrow {
        return out;
    }
    if let [e] = pf.stable_edges[..] {
        // One basin: every push ends on the one stable edge.
        out[e] = Some((f64::NEG_INFINITY, f64::INFINITY));
        return out;
    }
    for &e in &pf.stable_edges {
        if let Some([lo, hi]) = pf.stay_interval(e) {
            out[e] = Some((lo + margin, hi - margin));
        }
    }
    out
}

/// The distinct outcomes of pushes at `samples` evenly spaced jaw angles ψ_i = 2πi/samples.
///
/// The push function is a step function of ψ whose value changes only at the breakpoints, at
/// the breakpoints ± the tie tolerance and at the ends of contested intervals (and ψ wraps at
/// 0), so every sample farther than [`SAFE`] from all of these has the outcome of the first such
/// sample of its cell: one push-function call per cell, plus one per sample near a change point.
/// O(samples + k log k) for k breakpoints.
fn continuous_starts(pf: &PushFunction, samples: usize, tie: f64) -> BTreeSet<BTreeSet<usize>> {
    let mut change: Vec<f64> = pf
        .breakpoints
        .iter()
        .flat_map(|b| [b.jaw_angle - tie, b.jaw_angle, b.jaw_angle + tie])
        .chain(pf.contested.iter().flat_map(|&(_, lo, hi)| [lo, hi]))
        .map(wrap_tau)
        .chain([0.0, TAU])
        .collect();
    change.sort_by(f64::total_cmp);
    let mut out = BTreeSet::new();
    // The samples increase: `cell` (the first change point above ψ) only moves forward.
    let mut cell = 0;
    let mut done = None;
    for i in 0..samples {
        let psi = TAU * i as f64 / samples as f64;
        while change.get(cell).is_some_and(|&c| c <= psi) {
            cell += 1;
        }
        let near = |j: usize| change.get(j).is_some_and(|&c| (psi - c).abs() <= SAFE);
        let far = !(near(cell) || (cell > 0 && near(cell - 1)));
        if far {
            if done == Some(cell) {
                continue;
            }
            done = Some(cell);
        }
        out.insert(pf.outcome(psi).candidates().into_iter().collect());
    }
    out
}

/// One push at relative rotation `a` applied to a set of possible edges.
fn apply(pf: &PushFunction, cur: &BTreeSet<usize>, a: f64) -> BTreeSet<usize> {
    cur.iter()
        .flat_map(|&e| relative_transfer(pf, e, a).candidates())
        .collect()
}

/// Simulates `pushes` on one face from every stable edge and `samples` continuous jaw angles.
/// Returns the set of possible edges after each push (index s = after pushes[s]).
///
/// The pushes are deterministic on edges, so starts with the same set of possible edges share
/// their whole future: the simulation carries the distinct current sets in lockstep (the 3600
/// continuous starts collapse onto a handful of basins, and the starts merge as the pushes orient
/// the face), and the trace is their union after each push. Two shortcuts skip pushes whose
/// outcome is known, and so leave the trace exactly as a push-by-push replay makes it:
/// * when every current set is one edge with a certain stay interval ([`certain_stays`]), the
///   next push outside all of them is found in the [`PushTree`] and the pushes before it keep
///   every edge;
/// * a push that leaves the current sets as they were leaves them so for every following push
///   of the same angle, and of every angle inside the current edges' steady spans around it
///   ([`steady_until`]).
///
/// On parts with thousands of stable faces each face meets thousands of groups, and the starts
/// of a face before its own group are on several edges that the pushes permute (no certain stay
/// holds for all of them), so the second shortcut carries most of the skipping. While every
/// current set is one edge (the usual case) the loop runs on the edges alone ([`follow_edges`]);
/// otherwise each push calls the push function once per distinct current edge, not once per
/// set member; the trace keeps all its runs' edges in one array.
///
/// Complexity: O((c + r + k) · log S) push-function calls for S pushes, k stable edges and c
/// changes of the current sets (r ≤ the number of runs of pushes, within the current edges'
/// steady spans, where a shortcut does not apply), plus O(samples + k log k) for the continuous starts — instead of O(k · S). c is up to
/// S for a face that moves at every push; such a step allocates nothing while every set is one
/// edge.
fn simulate(pf: &PushFunction, pushes: &[f64], tree: &PushTree, samples: usize, tie: f64) -> Trace {
    let mut trace = Trace::default();
    let Some(&first) = pushes.first() else {
        return trace;
    };
    let stays = certain_stays(pf, tie);
    // Continuous starts already include the initial push; stable-edge starts make it.
    let mut starts = continuous_starts(pf, samples, tie);
    for &e in &pf.stable_edges {
        starts.insert(apply(pf, &BTreeSet::from([e]), first));
    }
    // The current sets as sorted vectors, in the order of the sets of sets they stand for.
    let mut live: Vec<Vec<usize>> = starts
        .into_iter()
        .map(|c| c.into_iter().collect())
        .collect();
    let union = |live: &[Vec<usize>]| -> Vec<usize> {
        let mut u: Vec<usize> = live.iter().flatten().copied().collect();
        u.sort_unstable();
        u.dedup();
        u
    };
    let mut now = union(&live);
    trace.extend_sorted(0, &now);
    // ψ_e of every edge, once: a push from edge e is `pf.outcome(flush[e] + α)`, which is
    // `relative_transfer(pf, e, α)`.
    let flush: Vec<f64> = (0..pf.len()).map(|e| pf.flush_jaw_angle(e)).collect();
    // The candidates of each current edge under the push being made.
    let mut image: Vec<Vec<usize>> = vec![Vec::new(); pf.len()];
    let mut s = 1;
    while s < pushes.len() {
        if live.iter().all(|c| c.len() == 1) {
            // Every start is on one known edge (`now`): follow the edges without sets, up to
            // the end or to a push that ties, which the step below then makes. (Only here can
            // the certain stays skip pushes: they need every set to be one edge.)
            s = follow_edges(pf, &flush, pushes, tree, &stays, &mut now, s, &mut trace);
            live = now.iter().map(|&e| vec![e]).collect();
            if s >= pushes.len() {
                break;
            }
        }
        // One push-function call per current edge, however many sets hold it.
        let a = pushes[s];
        for &e in &now {
            let img = &mut image[e];
            img.clear();
            match pf.outcome(flush[e] + a) {
                super::PushOutcome::Edge(f) => img.push(f),
                super::PushOutcome::Tie(c) => img.extend(c),
            }
        }
        let mut after: Vec<Vec<usize>> = live
            .iter()
            .map(|c| {
                let mut v: Vec<usize> = c.iter().flat_map(|&e| image[e].iter().copied()).collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        after.sort();
        after.dedup();
        if after == live {
            s = steady_until(pf, &flush, pushes, tree, &now, s);
            trace.extend_sorted(s - 1, &now);
            continue;
        }
        live = after;
        now = union(&live);
        trace.extend_sorted(s, &now);
        s += 1;
    }
    trace
}

/// After push `s` has left the current sets as they were: the first later push that may not.
///
/// Every push of the same angle leaves them so; and so does every push of an angle at which the
/// outcome from each current edge (`now`) is certainly the one at push `s`, i.e. inside the
/// intersection of the edges' [`PushFunction::steady_span`]s around it (the strategy's groups
/// turn by angles that change little from one group to the next, so on a part with thousands
/// of faces this skips most groups). The [`PushTree`] finds the first push outside.
fn steady_until(
    pf: &PushFunction,
    flush: &[f64],
    pushes: &[f64],
    tree: &PushTree,
    now: &[usize],
    s: usize,
) -> usize {
    let a = pushes[s];
    let bits = a.to_bits();
    let run = s + pushes[s..]
        .iter()
        .take_while(|p| p.to_bits() == bits)
        .count();
    let span = now
        .iter()
        .try_fold((f64::INFINITY, f64::INFINITY), |(b, h), &e| {
            pf.steady_span(flush[e] + a, SAFE)
                .map(|(below, above)| (b.min(below), h.min(above)))
        });
    match span {
        Some((below, above)) => {
            let next = tree
                .first_outside(s, a - below, a + above)
                .unwrap_or(pushes.len());
            next.max(run)
        }
        None => run,
    }
}

/// The loop of [`simulate`] while every current set is one edge, on the edges themselves
/// (`cur`, sorted, distinct; the union of the sets): the same steps and the same trace, without
/// a set per start (`flush` holds every edge's flush jaw angle). When every edge has a certain stay interval and push `s` lies inside all of
/// them, the next push outside their intersection is the first outside any of them. Returns the
/// push at which it stops: the end, or a push that moves some edge to a tie.
#[allow(clippy::too_many_arguments)]
fn follow_edges(
    pf: &PushFunction,
    flush: &[f64],
    pushes: &[f64],
    tree: &PushTree,
    stays: &[Option<(f64, f64)>],
    cur: &mut Vec<usize>,
    mut s: usize,
    trace: &mut Trace,
) -> usize {
    let mut after = Vec::with_capacity(cur.len());
    'push: while s < pushes.len() {
        let a = pushes[s];
        let within = cur
            .iter()
            .try_fold((f64::NEG_INFINITY, f64::INFINITY), |(lo, hi), &e| {
                stays[e].map(|(l, h)| (lo.max(l), hi.min(h)))
            });
        if let Some((lo, hi)) = within.filter(|&(lo, hi)| a > lo && a < hi) {
            let next = tree.first_outside(s, lo, hi).unwrap_or(pushes.len());
            trace.extend_sorted(next - 1, cur);
            s = next;
            continue;
        }
        after.clear();
        for &e in cur.iter() {
            match pf.outcome(flush[e] + a) {
                super::PushOutcome::Edge(f) => after.push(f),
                super::PushOutcome::Tie(_) => break 'push,
            }
        }
        after.sort_unstable();
        after.dedup();
        if after == *cur {
            s = steady_until(pf, flush, pushes, tree, cur, s);
            trace.extend_sorted(s - 1, cur);
            continue;
        }
        std::mem::swap(cur, &mut after);
        trace.extend_sorted(s, cur);
        s += 1;
    }
    s
}

/// The Lemma and Orientation-fixed Strategy with each face read in the given sense, verified by
/// simulation from every stable edge and `samples` continuous starts per face.
///
/// Arguments: the resting faces (non-stable ones are skipped), one [`Handedness`] per face (use
/// [`paper_handedness`] to reproduce the paper's tables), `samples` ≥ 1.
///
/// Returns: a [`LemmaReport`]; the strategy is built from condition (a), or from (b) when only
/// (b) holds.
///
/// Complexity of the verification: O(n · (samples + m log m)) for the continuous starts of n
/// faces of at most m edges, and O(Σ_faces (c + r) · log S) push-function calls for the S = 1 +
/// Σ m_i pushes, c the changes of a face's possible edges and r the runs of equal angles where
/// the shortcuts of the simulation do not apply, instead of the O(n · S) calls of a push-by-push
/// replay. Both are a handful for a face whose edges stay put, or keep the same set, under most
/// pushes (runs of groups whose angles keep every current edge's outcome are skipped whole); a
/// face that the pushes keep moving to new sets still costs up to one call per push and current
/// edge, so the worst case remains O(n · S).
pub fn lemma_with(
    faces: &[&RestingFace],
    handedness: &[Handedness],
    samples: usize,
    tol: &Tolerances,
) -> Result<LemmaReport, PlanarError> {
    let Views { va, vb, skipped } = views(faces, handedness, tol)?;
    let mut failed = Vec::new();
    let condition_a = check_condition(Condition::A, &va, tol, &mut failed);
    let condition_b = check_condition(Condition::B, &vb, tol, &mut failed);
    let (built_from, used) = if !condition_a && condition_b {
        (Condition::B, &vb)
    } else {
        (Condition::A, &va)
    };
    let b = build(used, tol);
    let samples = samples.max(1);
    let Verification {
        mut verified,
        mut matches,
        mut notes,
        fixed,
    } = verify(used, &b, samples, tol);
    if b.epsilon.is_none() {
        verified = false;
        matches = false;
        notes.push("no ε: no face has two distinct smallest φ_c".to_string());
    }
    let conditions = if built_from == Condition::A {
        condition_a
    } else {
        condition_b
    };
    if b.epsilon.is_some() && b.interval[1] - b.interval[0] <= 2.0 * tol.angle {
        notes.insert(
            0,
            format!(
                "the proof's ε interval [{:.4}, {:.4}] is empty; ε = {:.4} (half the smallest φ_c gap)",
                b.interval[0],
                b.interval[1],
                b.epsilon.unwrap_or(f64::NAN)
            ),
        );
    }
    if !conditions && verified {
        notes.insert(
            0,
            format!(
                "condition ({built_from}) fails but the simulation orients every face{}",
                if matches {
                    " onto the predicted edges"
                } else {
                    ""
                }
            ),
        );
    }
    if conditions && !verified {
        notes.insert(
            0,
            format!("condition ({built_from}) holds but the simulation does not orient every face"),
        );
    }
    let disagreement = (!notes.is_empty()).then(|| notes.join("; "));
    let order_ties = b
        .order
        .windows(2)
        .filter(|w| (b.mins[w[1]].value - b.mins[w[0]].value) <= tol.angle)
        .map(|w| [used[w[0]].rf.face.0, used[w[1]].rf.face.0])
        .collect();
    let final_jaw_direction = wrap_tau(b.pushes.iter().sum());
    Ok(LemmaReport {
        condition_a,
        condition_b,
        failed,
        order: b.order.iter().map(|&i| used[i].rf.face.0).collect(),
        phi: b.phi.clone(),
        m: b.order.iter().map(|&i| used[i].rf.len()).collect(),
        order_ties,
        orientation_fixed_edges: fixed,
        strategy: StrategyReport {
            built_from,
            pushes: b.pushes.clone(),
            epsilon_interval: b.interval,
            epsilon: b.epsilon,
            final_jaw_direction,
            verified,
            matches_prediction: matches,
            disagreement,
            samples,
        },
        skipped,
        faces: face_analyses(&va, &b, tol),
    })
}

/// The stable faces seen with the given handedness (condition A) and with the opposite one
/// (condition B), and the faces skipped as not stable.
fn views<'a>(
    faces: &[&'a RestingFace],
    handedness: &[Handedness],
    tol: &Tolerances,
) -> Result<Views<'a>, PlanarError> {
    if handedness.len() != faces.len() {
        return Err(PlanarError::LengthMismatch {
            what: "handedness",
            expected: faces.len(),
            got: handedness.len(),
        });
    }
    let mut skipped = Vec::new();
    let mut va = Vec::new();
    let mut vb = Vec::new();
    for (rf, &h) in faces.iter().zip(handedness) {
        if rf.stability != Stability::Stable {
            skipped.push(rf.face.0);
            continue;
        }
        let table = push_function(&rf.polygon, tol)?;
        va.push(Face {
            rf,
            table: table.clone(),
            view: FaceView::new(&rf.polygon, h, tol)?,
        });
        vb.push(Face {
            rf,
            table,
            view: FaceView::new(&rf.polygon, h.flipped(), tol)?,
        });
    }
    Ok(Views { va, vb, skipped })
}

/// The faces as [`views`] sees them.
struct Views<'a> {
    /// With the given handedness (condition A).
    va: Vec<Face<'a>>,
    /// With the opposite handedness (condition B).
    vb: Vec<Face<'a>>,
    /// Faces skipped as not stable.
    skipped: Vec<usize>,
}

/// What simulating the built strategy on every face found.
struct Verification {
    /// Every face ends on one edge.
    verified: bool,
    /// … and that edge is the predicted Orientation-fixed Edge.
    matches: bool,
    /// Where a face leaves the proof's mechanism.
    notes: Vec<String>,
    fixed: Vec<FixedEdge>,
}

/// Simulates the strategy's pushes on every face, in the order of the construction.
fn verify(used: &[Face<'_>], b: &Built, samples: usize, tol: &Tolerances) -> Verification {
    let tree = PushTree::new(&b.pushes);
    let mut verified = true;
    let mut matches = true;
    let mut notes: Vec<String> = Vec::new();
    let mut fixed = Vec::new();
    for (g, &i) in b.order.iter().enumerate() {
        let f = &used[i];
        let predicted = f.view.table_edge(b.fixed_view_edge[i]);
        let m = f.rf.len();
        let trace = if b.epsilon.is_some() {
            simulate(&f.table, &b.pushes, &tree, samples, tol.angle)
        } else {
            Trace::default()
        };
        let last = trace.last();
        let one = last.len() == 1;
        verified &= one;
        let on_pred = one && last.contains(&predicted);
        matches &= on_pred;
        if b.epsilon.is_some() {
            // The proof's mechanism: on the fixed edge after the face's own group, and kept.
            let (start, end) = b.groups[g];
            let want = BTreeSet::from([predicted]);
            if trace.at(end) != want {
                notes.push(format!(
                    "face {} (S_b({})): after its own pushes {}..={} (α = {:.4}) it is on edges {:?}, \
                     not its Orientation-fixed Edge {}",
                    f.rf.face.0,
                    g + 1,
                    start,
                    end,
                    b.pushes[end],
                    last_of(&trace.at(end)),
                    predicted
                ));
            } else if let Some(s) = trace.first_not(end, &want) {
                let owner = b
                    .groups
                    .iter()
                    .position(|&(a, z)| a <= s && s <= z)
                    .unwrap_or(0);
                notes.push(format!(
                    "face {} (S_b({})): push {} (α = {:.4}, group of S_b({})) moves it off its fixed \
                     edge {} to {:?}{}",
                    f.rf.face.0,
                    g + 1,
                    s,
                    b.pushes[s],
                    owner + 1,
                    predicted,
                    last_of(&trace.at(s)),
                    if on_pred {
                        "; a later push brings it back"
                    } else {
                        ""
                    }
                ));
            }
        }
        let a = f.rf.hull_vertices[predicted];
        let c = f.rf.hull_vertices[(predicted + 1) % m];
        fixed.push(FixedEdge {
            face: f.rf.face.0,
            edge: predicted,
            vertices: [a, c],
            simulated: last.into_iter().collect(),
        });
    }
    Verification {
        verified,
        matches,
        notes,
        fixed,
    }
}

/// The per-face table of the construction (φ_c, φ_a and the vertices in table order), in the
/// order of the construction, seen as condition A sees the faces.
fn face_analyses(va: &[Face<'_>], b: &Built, tol: &Tolerances) -> Vec<FaceAnalysis> {
    b.order
        .iter()
        .map(|&i| {
            let f = &va[i];
            FaceAnalysis {
                face: f.rf.face.0,
                handedness: f.view.handedness,
                vertices: (0..f.view.len())
                    .map(|j| f.rf.hull_vertices[f.view.table_vertex(j)])
                    .collect(),
                phi_c: f.view.phi.phi_c.clone(),
                phi_a: f.view.phi.phi_a.clone(),
                min_phi_c: f.view.phi.min_phi_c(tol),
                min_phi_a: f.view.phi.min_phi_a(tol),
            }
        })
        .collect()
}

fn last_of(s: &BTreeSet<usize>) -> Vec<usize> {
    s.iter().copied().collect()
}

/// Renders TABLE II (φ_c per vertex, the minimum starred) and TABLE III (S_b order, ϕ_i, m_i,
/// Orientation-fixed Edge) as plain text, like the paper's. `face_label` names a hull face id,
/// `vertex_label` a hull vertex id.
pub fn render_tables(
    report: &LemmaReport,
    face_label: &dyn Fn(usize) -> String,
    vertex_label: &dyn Fn(VertexId) -> String,
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "TABLE II  phi_c per vertex (* = min; radians)");
    let _ = writeln!(out, "{:<8} {:<8} {:>8}", "surface", "vertex", "phi_c");
    for f in &report.faces {
        for (j, v) in f.phi_c.iter().enumerate() {
            let star = if f.min_phi_c.ties.contains(&j) {
                "*"
            } else {
                ""
            };
            let _ = writeln!(
                out,
                "{:<8} {:<8} {:>8.4}{}",
                if j == 0 {
                    face_label(f.face)
                } else {
                    String::new()
                },
                vertex_label(f.vertices[j]),
                v,
                star
            );
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "TABLE III  sorted surfaces (condition {}), phi_i = pi/2 - min phi, m_i, Orientation-fixed Edge",
        report.strategy.built_from
    );
    let _ = writeln!(
        out,
        "{:<8} {:>8} {:<8} {:>8} {:>4}  edge",
        "surface", "min_phi", "S_b(i)", "phi_i", "m_i"
    );
    for (g, fe) in report.orientation_fixed_edges.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:<8} {:>8.4} {:<8} {:>8.4} {:>4}  {}{}",
            face_label(fe.face),
            FRAC_PI_2 - report.phi[g],
            format!("S_b({})", g + 1),
            report.phi[g],
            report.m[g],
            vertex_label(fe.vertices[0]),
            vertex_label(fe.vertices[1])
        );
    }
    let s = &report.strategy;
    let _ = writeln!(
        out,
        "conditions: (a) {}  (b) {}; strategy verified by simulation: {}; epsilon {} in [{:.4}, {:.4}]",
        report.condition_a,
        report.condition_b,
        s.verified,
        s.epsilon.map_or("none".to_string(), |e| format!("{e:.4}")),
        s.epsilon_interval[0],
        s.epsilon_interval[1]
    );
    if let Some(d) = &s.disagreement {
        let _ = writeln!(out, "disagreement: {d}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    /// The push-by-push replay the simulation replaces: every distinct start through every push.
    fn replay(pf: &PushFunction, pushes: &[f64], samples: usize) -> Vec<BTreeSet<usize>> {
        let mut starts: Vec<(usize, BTreeSet<usize>)> = pf
            .stable_edges
            .iter()
            .map(|&e| (0, BTreeSet::from([e])))
            .collect();
        for i in 0..samples {
            let psi = TAU * i as f64 / samples as f64;
            starts.push((1, pf.outcome(psi).candidates().into_iter().collect()));
        }
        let mut trace = vec![BTreeSet::new(); pushes.len()];
        for (first, mut cur) in starts {
            if first == 1 {
                trace[0].extend(cur.iter().copied());
            }
            for (s, &a) in pushes.iter().enumerate().skip(first) {
                cur = apply(pf, &cur, a);
                trace[s].extend(cur.iter().copied());
            }
        }
        trace
    }

    /// The simulation of `pushes` (360 dense starts) equals the replay push by push.
    fn assert_simulation_is_the_replay(pf: &PushFunction, pushes: &[f64], tol: f64, what: &str) {
        let tree = PushTree::new(pushes);
        let fast = simulate(pf, pushes, &tree, 360, tol);
        let slow = replay(pf, pushes, 360);
        for (s, want) in slow.iter().enumerate() {
            assert_eq!(&fast.at(s), want, "{what}, push {s}");
        }
    }

    /// A convex polygon: `n` points of an ellipse at sorted random angles, about a random origin
    /// inside.
    fn polygon(rng: &mut ChaCha8Rng, n: usize) -> Vec<Point2<f64>> {
        loop {
            let mut t: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TAU)).collect();
            t.sort_by(f64::total_cmp);
            let gaps_ok = t.windows(2).all(|w| w[1] - w[0] > 1e-3)
                && (t[0] + TAU - t[n - 1]) > 1e-3
                && t.windows(2).all(|w| w[1] - w[0] < 3.0)
                && (t[0] + TAU - t[n - 1]) < 3.0;
            if !gaps_ok {
                continue;
            }
            let (a, b) = (rng.random_range(0.5..2.0), rng.random_range(0.5..2.0));
            let o = (rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2));
            let p: Vec<Point2<f64>> = t
                .iter()
                .map(|&t| Point2::new(a * t.cos() - o.0, b * t.sin() - o.1))
                .collect();
            if crate::planar::push::validate_polygon(&p).is_ok() {
                return p;
            }
        }
    }

    /// Pushes like the strategy's (groups of one angle) with angles at and around the critical
    /// rotations of the face's edges (within the tie tolerance, within `SAFE`, just beyond both),
    /// where a shortcut that trusted the wrong interval would show.
    fn pushes(rng: &mut ChaCha8Rng, pf: &PushFunction, tie: f64) -> Vec<f64> {
        let critical: Vec<f64> = (0..pf.len()).flat_map(|e| pf.critical_alphas(e)).collect();
        let mut out = vec![0.0];
        for _ in 0..rng.random_range(1..30) {
            let a = if critical.is_empty() || rng.random_bool(0.4) {
                rng.random_range(-PI..PI)
            } else {
                let c = critical[rng.random_range(0..critical.len())];
                let d = [0.0, tie, tie + SAFE, 2.0 * SAFE, 1e-12, 1e-6, 0.05];
                c + d[rng.random_range(0..d.len())] * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
            };
            for _ in 0..rng.random_range(1..8) {
                out.push(a);
            }
        }
        out
    }

    #[test]
    fn simulation_equals_the_push_by_push_replay() {
        let tol = Tolerances::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for case in 0..400 {
            let n = rng.random_range(3..12);
            let p = polygon(&mut rng, n);
            let Ok(pf) = push_function(&p, &tol) else {
                continue;
            };
            let pushes = pushes(&mut rng, &pf, tol.angle);
            let tree = PushTree::new(&pushes);
            for samples in [1, 7, 360] {
                let fast = simulate(&pf, &pushes, &tree, samples, tol.angle);
                let slow = replay(&pf, &pushes, samples);
                for (s, want) in slow.iter().enumerate() {
                    assert_eq!(
                        &fast.at(s),
                        want,
                        "case {case}, samples {samples}, push {s}"
                    );
                }
                assert_eq!(fast.last(), slow.last().cloned().unwrap_or_default());
            }
        }
    }

    /// Groups like the strategy's on a part with many faces: angles that turn a little from one
    /// group to the next (so that most groups fall inside the current edges' steady spans, which
    /// the simulation skips), now and then landing on or beside a critical rotation.
    #[test]
    fn simulation_equals_the_replay_on_slowly_turning_groups() {
        let tol = Tolerances::default();
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        let quad =
            [(-1.0, -1.0), (5.0, -1.0), (5.2, 0.0), (-1.0, 1.0)].map(|(x, y)| Point2::new(x, y));
        for case in 0..150 {
            let p = if case % 5 == 0 {
                quad.to_vec()
            } else {
                let n = rng.random_range(3..10);
                polygon(&mut rng, n)
            };
            let Ok(pf) = push_function(&p, &tol) else {
                continue;
            };
            let critical: Vec<f64> = (0..pf.len()).flat_map(|e| pf.critical_alphas(e)).collect();
            let mut a = rng.random_range(-PI..0.0);
            let step = [1e-4, 1e-3, 1e-2][rng.random_range(0..3)];
            let mut pushes = vec![0.0];
            for _ in 0..rng.random_range(20..200) {
                a += step * rng.random_range(0.0..2.0);
                let angle = if rng.random_bool(0.05) && !critical.is_empty() {
                    let c = critical[rng.random_range(0..critical.len())];
                    c + [0.0, tol.angle, tol.angle + SAFE, 2.0 * SAFE][rng.random_range(0..4)]
                } else {
                    a
                };
                for _ in 0..rng.random_range(1..6) {
                    pushes.push(angle);
                }
            }
            assert_simulation_is_the_replay(&pf, &pushes, tol.angle, &format!("case {case}"));
        }
    }

    #[test]
    fn marginal_edges_simulate_like_the_replay() {
        // Edge 1 of this quadrilateral is marginal (the foot of O on its start vertex, see the
        // push module's tests): its push function has contested jaw angles and ties.
        let q =
            [(-1.0, -1.0), (5.0, -1.0), (5.2, 0.0), (-1.0, 1.0)].map(|(x, y)| Point2::new(x, y));
        let tol = Tolerances::default();
        let pf = push_function(&q, &tol).unwrap();
        assert!(!pf.contested.is_empty());
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..50 {
            let pushes = pushes(&mut rng, &pf, tol.angle);
            assert_simulation_is_the_replay(&pf, &pushes, tol.angle, "marginal");
        }
    }

    #[test]
    fn push_tree_finds_the_first_push_outside() {
        let v = [0.0, 0.5, -0.2, 0.1, 0.9, f64::NAN, 0.0];
        let t = PushTree::new(&v);
        let naive =
            |from: usize, lo: f64, hi: f64| (from..v.len()).find(|&i| !(v[i] > lo && v[i] < hi));
        for from in 0..=v.len() {
            for (lo, hi) in [(-1.0, 1.0), (-0.1, 0.6), (0.0, 0.2), (-0.3, 0.95)] {
                assert_eq!(
                    t.first_outside(from, lo, hi),
                    naive(from, lo, hi),
                    "{from} {lo} {hi}"
                );
            }
        }
    }
}
