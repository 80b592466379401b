//! Tilting a resting part about the edge along the jaw: transitional angles, the tilt rule and the
//! tilt function (the paper's §II.B, "Transitional Angle" and the Stable-state Transference
//! Mapping f, Eq. 2), for the device's tilt model ([`TiltModel`]).
//!
//! The part rests on face F with edge e of F along the jaw line. With d the distance from the
//! projected centre of mass to e's line and h the centre-of-mass height, the centre of mass passes
//! vertically over e at the **transitional angle** θ = atan(d / h) (paper, after Erdmann et al.
//! 1993). The face G across e reaches the table at the **limit** acos(n_F · n_G).
//!
//! # The tilt rule ([`tilt`])
//! A tilt by θ turns the part about the horizontal axis along the jaw, lifting F over e, and
//! releases it:
//! * below θ and below the limit, the part falls back onto F;
//! * past θ and up to the limit (possible only when θ < limit), it lands on G and, if G is not a
//!   stable face, keeps rolling quasi-statically ([`crate::pose::Landscape`], the implementation the
//!   pose estimators use) to a stable face (Eq. 2);
//! * past the limit: with the **pivot** model nothing more happens (the paper's device pivots on
//!   e only, and a tilt cannot go beyond the face that meets the table, so it is as a tilt to the
//!   limit); with the **rolling** model (the default) the device keeps turning the part by the
//!   full θ about the same axis, the part rolling over whatever hull edges and faces meet the
//!   table on the way (a jaw lifting a part keeps rotating it after a chamfer touches down); the
//!   part is released in the orientation whose down direction is n_F turned by θ towards the jaw,
//!   and quasi-static rolling from there decides where it rests;
//! * a tilt within [`Tolerances::angle`](crate::Tolerances) of θ is a tie: the outcome is noise.
//!
//! # One jaw for every state
//! The device has one jaw, so where it is after a tilt is what the device did, the same for every
//! state of a belief ([`JawAfterTilt`]); each state's relation to it follows from its own motion.
//! Every rotation of the tilt and of the rolling that follows is about a horizontal axis, so the
//! direction the jaw pushes in, a fixed horizontal direction of the world, is carried into the
//! landing face's table frame by composing them: [`Landing::jaw`] is that direction's polar angle
//! there, and [`Landing::edge`] the landing face's edge flush with the jaw when the jaw next
//! approaches (its outward normal against the jaw's direction), when one is. A part that falls
//! back keeps its edge along the jaw (`stays`), or has the jaw on its far side (`far_side`).
//!
//! # The tilt function ([`tilt_function`])
//! What a tilt about one edge does, for every θ in (0, max_tilt + [`TILT_BEYOND`]] (capped at
//! π): pieces of equal outcome between breakpoints. The function reaches past the device's
//! largest tilt because a breakpoint just beyond it bounds the tilts the device can make: an error
//! of the tilt or a shift of the centre of mass brings it within reach. Up to the limit the function is exact (θ is the one breakpoint). Beyond it (rolling
//! model) the outcome is the rule applied at θ sampled every [`TILT_SAMPLE_STEP`], each change
//! located by bisection to [`TILT_BISECTION_WIDTH`]; a piece narrower than the sampling step can
//! be missed there (it is then unusable by a device of ±0.5° anyway, and a replay or Monte Carlo
//! draw that meets it, which applies the rule itself, fails). Where the release lies in the region
//! of a hull vertex (the part pivots on a vertex after release) the landing's jaw direction varies
//! continuously with θ; a piece records the range it takes, [`TiltPiece::Lands`] `jaw` and
//! `spread`.

use std::sync::{Arc, Mutex};

use nalgebra::{Matrix3, Rotation3, Unit, Vector2, Vector3};
use serde::Serialize;

use crate::device::Device;
pub use crate::device::{JawAfterTilt, TiltModel};
use crate::hull::{FaceId, VertexId};
use crate::planar::wrap_pi;
use crate::pose::EdgeId;
use crate::pose::RestingFace;
use crate::pose::{Balance, Landscape, Rest, Start, Waypoint};
use crate::FastMap;

/// Tipping about one edge of a resting face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipEdge {
    /// Edge index in the resting face's table-frame polygon.
    pub edge: EdgeId,
    /// Transitional angle atan(d / h), radians.
    pub theta: f64,
    /// Tilt at which the face across the edge reaches the table.
    pub limit: f64,
    /// Whether tipping over the edge is possible within the limit (θ below the limit).
    pub reachable: bool,
    /// The hull face across the edge, which touches the table first.
    pub over: FaceId,
    /// Where the part rests after tipping past θ (or on the original face if not reachable).
    pub destination: Landing,
}

/// Where, and how turned relative to the jaw, a part comes to rest after a tilt.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landing {
    /// The end of the rolling trace.
    pub rest: Rest,
    /// The stable face it rests on (None when the trace ended marginal).
    pub face: Option<FaceId>,
    /// Edge of `face` flush with the jaw when it next approaches, when one edge's outward normal
    /// points against the jaw's push direction.
    pub edge: Option<EdgeId>,
    /// The jaw's push direction after the tilt, as a polar angle in `face`'s table frame (the
    /// convention of [`crate::planar`]: the direction the jaw moves when it pushes).
    pub jaw: Option<f64>,
    /// The part kept rolling after landing on the face across the pivot edge.
    pub rolled_on: bool,
}

/// Outward unit normal of edge k of a counter-clockwise polygon.
pub fn edge_outward_normal(rf: &RestingFace, k: EdgeId) -> Vector2<f64> {
    let e = rf.edge_direction(k);
    Vector2::new(e.y, -e.x)
}

/// Transitional angle θ, tilt limit and whether tipping within the limit is possible about `edge`
/// of `face` (cheap).
pub fn transitional(land: &Landscape, face: FaceId, edge: EdgeId) -> (f64, f64, bool) {
    let rf = &land.faces[face.0];
    let theta = rf.tip_angle(edge);
    let nf = land.hull.face(face).normal;
    let ng = land.hull.face(rf.across(edge)).normal;
    let limit = nf.dot(&ng).clamp(-1.0, 1.0).acos();
    (theta, limit, theta < limit - land.tolerances().angle)
}

/// Tipping data for every edge of resting face `face` (the jaw convention of `device`).
pub fn tip_edges(land: &Landscape, face: FaceId, device: &Device) -> Vec<TipEdge> {
    land.faces[face.0]
        .edges()
        .map(|k| tip_edge(land, face, k, device))
        .collect()
}

/// Tipping data for edge `edge` of resting face `face`: what a tilt just past θ, within the limit,
/// does (the landing of Eq. 2).
pub fn tip_edge(land: &Landscape, face: FaceId, edge: EdgeId, device: &Device) -> TipEdge {
    let rf = &land.faces[face.0];
    let over = rf.across(edge);
    let (theta, limit, reachable) = transitional(land, face, edge);
    let destination = if reachable {
        land_after_tip(land, face, edge, device.jaw_after_tilt)
    } else {
        fell_back(land, face, edge, device.jaw_after_tilt)
    };
    TipEdge {
        edge,
        theta,
        limit,
        reachable,
        over,
        destination,
    }
}

/// The landing of a part that fell back onto `face`, with `edge` along the jaw line (the jaw where
/// `after` says).
pub fn fell_back(land: &Landscape, face: FaceId, edge: EdgeId, after: JawAfterTilt) -> Landing {
    let rf = &land.faces[face.0];
    let jaw = flush_jaw(rf, edge);
    let (jaw, edge) = match after {
        JawAfterTilt::Stays => (jaw, Some(edge)),
        JawAfterTilt::FarSide => {
            let jaw = wrap_tau(jaw + std::f64::consts::PI);
            (jaw, facing_edge(land, rf, jaw))
        }
    };
    Landing {
        rest: Rest::Face { face },
        face: Some(face),
        edge,
        jaw: Some(jaw),
        rolled_on: false,
    }
}

/// The jaw (push) direction with edge k flush: its outward normal turned by π.
fn flush_jaw(rf: &RestingFace, k: EdgeId) -> f64 {
    polar(&-edge_outward_normal(rf, k))
}

/// The edge of `rf` whose outward normal points against push direction `jaw`, if any: within the
/// angle tolerance (or the merging angle, for a merged face whose normal is a mean), or within
/// what the part tolerance may turn the edge ([`RestingFace::edge_turn`]): the part cannot tell
/// apart jaw directions closer than that, so a landing that close to flush is flush.
fn facing_edge(land: &Landscape, rf: &RestingFace, jaw: f64) -> Option<EdgeId> {
    facing_edge_within(land, rf, jaw, 0.0)
}

/// [`facing_edge`] for every jaw direction within `spread` of `jaw`.
fn facing_edge_within(land: &Landscape, rf: &RestingFace, jaw: f64, spread: f64) -> Option<EdgeId> {
    let tols = land.tolerances();
    let numerical = tols.angle.max(tols.coplanar_angle);
    let eps = land.part_tolerance().surface;
    let toward = -Vector2::new(jaw.cos(), jaw.sin());
    rf.edges().find(|&k| {
        let nv = edge_outward_normal(rf, k);
        let off = (nv.x * toward.y - nv.y * toward.x).abs().min(1.0).asin();
        off + spread <= numerical.max(rf.edge_turn(k, eps)) && nv.dot(&toward) > 0.0
    })
}

/// Follows the part from tipping over `edge` of `face` onto the face across it, to rest,
/// carrying the jaw along.
pub fn land_after_tip(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    after: JawAfterTilt,
) -> Landing {
    let rf = &land.faces[face.0];
    let over = rf.across(edge);
    let trace = land.descend(Start::Face(over));
    let rolled_on = trace.waypoints.len() > 1;
    let mut waypoints = Vec::with_capacity(trace.waypoints.len() + 1);
    waypoints.push(Waypoint {
        down: land.hull.face(face).normal,
        face: Some(face),
    });
    waypoints.extend(trace.waypoints);
    let mut landing = carry(land, face, edge, &waypoints, trace.rest, rolled_on, after);
    // Landed on the face across the pivot without rolling on, with the jaw on that side: the
    // pivot edge itself is flush, found by its hull vertices (exact, also when the two faces'
    // copies of the edge no longer have parallel normals).
    if let (false, Some(g), JawAfterTilt::FarSide) = (rolled_on, landing.face, after) {
        if g == over {
            let target = &land.faces[g.0];
            let pivot = rf.edge_vertices(edge);
            let by_identity = target.edges().find(|&k| {
                let e = target.edge_vertices(k);
                e == [pivot[1], pivot[0]] || e == pivot
            });
            if let Some(k) = by_identity {
                landing.edge = Some(k);
                landing.jaw = Some(flush_jaw(target, k));
            }
        }
    }
    landing
}

/// The landing at `rest` after the part, resting on `face` with `edge` along the jaw, went through
/// `waypoints` (its down direction, starting at `face`'s normal, each leg a rotation about a
/// horizontal axis): the jaw's world direction carried into the landing face's frame.
fn carry(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    waypoints: &[Waypoint],
    rest: Rest,
    rolled_on: bool,
    after: JawAfterTilt,
) -> Landing {
    let rf = &land.faces[face.0];
    let Rest::Face { face: rest_face } = rest else {
        return Landing {
            rest,
            face: None,
            edge: None,
            jaw: None,
            rolled_on,
        };
    };
    // A landing that a centre of mass elsewhere within its uncertainty would not share is
    // undecided (the landscape's "Hysteresis"): the faces after the one the part started on.
    let rest_checked = (rest_face != face).then_some(rest_face);
    if !land.decided_within_com(&waypoints[1..], rest_checked) {
        return Landing {
            rest: Rest::Marginal {
                on: Balance::Face { face: rest_face },
            },
            face: None,
            edge: None,
            jaw: None,
            rolled_on,
        };
    }
    // World = the table frame of `face`; the jaw pushes against the edge's outward normal.
    let nu = edge_outward_normal(rf, edge);
    let push = Vector3::new(-nu.x, -nu.y, 0.0);
    let r = compose(rf.rotation.matrix(), waypoints);
    let target = &land.faces[rest_face.0];
    // world = Rz(γ)·T_D  ⇒  a world direction w has table-frame coordinates T_D·Rᵀ·w.
    let in_target = target.rotation.matrix() * r.transpose() * push;
    let mut jaw = polar(&Vector2::new(in_target.x, in_target.y));
    if after == JawAfterTilt::FarSide {
        jaw = wrap_tau(jaw + std::f64::consts::PI);
    }
    Landing {
        rest,
        face: Some(rest_face),
        edge: facing_edge(land, target, jaw),
        jaw: Some(jaw),
        rolled_on,
    }
}

/// The rotation from the part frame to the world after the legs of `waypoints`, starting from
/// `start` (the world is the table frame the part started in): each leg turns the part by the
/// smallest rotation taking its down direction to the world's down.
fn compose(start: &Matrix3<f64>, waypoints: &[Waypoint]) -> Matrix3<f64> {
    let down = -Vector3::z();
    let mut r = *start;
    for wp in waypoints {
        let a = r * wp.down;
        if let Some(axis) = Unit::try_new(a.cross(&down), 1e-300) {
            let angle = a.dot(&down).clamp(-1.0, 1.0).acos();
            r = *Rotation3::from_axis_angle(&axis, angle).matrix() * r;
        }
    }
    r
}

/// Polar angle in [0, 2π).
pub fn polar(v: &Vector2<f64>) -> f64 {
    wrap_tau(v.y.atan2(v.x))
}

fn wrap_tau(a: f64) -> f64 {
    crate::planar::wrap_tau(a)
}

/// Outcome of tilting by θ and releasing.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum TiltOutcome {
    /// The part falls back: same face, same edge along the jaw line (with the jaw where
    /// [`JawAfterTilt`] says).
    Stays(Landing),
    /// The part comes to rest elsewhere, or on the same face turned.
    Tips(Landing),
    /// Within tolerance of a transitional angle, or a release from which rolling ends marginal:
    /// undecided.
    Tie,
}

impl TiltOutcome {
    /// The landing, when decided.
    pub fn landing(&self) -> Option<&Landing> {
        match self {
            TiltOutcome::Stays(l) | TiltOutcome::Tips(l) => Some(l),
            TiltOutcome::Tie => None,
        }
    }
}

/// The tilt rule (module doc): where the part resting on `face`, with `edge` along the jaw, rests
/// after a tilt by `theta` with `device`'s tilt model and jaw convention.
pub fn tilt(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    theta: f64,
    device: &Device,
) -> TiltOutcome {
    let (critical, limit, reachable) = transitional(land, face, edge);
    let tol = land.tolerances().angle;
    let after = device.jaw_after_tilt;
    if theta <= limit || device.tilt_model == TiltModel::Pivot {
        if !reachable || theta < critical - tol {
            return TiltOutcome::Stays(fell_back(land, face, edge, after));
        }
        if theta <= critical + tol {
            return TiltOutcome::Tie;
        }
        return tipped(land_after_tip(land, face, edge, after));
    }
    released(land, face, edge, theta, after)
}

/// A landing as an outcome: a tie when it ended marginal.
fn tipped(l: Landing) -> TiltOutcome {
    if l.face.is_some() {
        TiltOutcome::Tips(l)
    } else {
        TiltOutcome::Tie
    }
}

/// The rolling tilt past the limit: turned by `theta` about the jaw axis, released, rolling.
fn released(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    theta: f64,
    after: JawAfterTilt,
) -> TiltOutcome {
    let rf = &land.faces[face.0];
    let nu = edge_outward_normal(rf, edge);
    let (s, c) = theta.sin_cos();
    let down_table = Vector3::new(nu.x * s, nu.y * s, -c);
    let down = rf.rotation.inverse() * down_table;
    let trace = land.descend(Start::Direction(down));
    let mut waypoints = Vec::with_capacity(trace.waypoints.len() + 1);
    waypoints.push(Waypoint {
        down: land.hull.face(face).normal,
        face: Some(face),
    });
    waypoints.extend(trace.waypoints);
    let landing = carry(land, face, edge, &waypoints, trace.rest, true, after);
    match landing.face {
        None => TiltOutcome::Tie,
        Some(g) if g == face => {
            let back = fell_back(land, face, edge, after);
            let same_jaw = landing
                .jaw
                .zip(back.jaw)
                .is_some_and(|(a, b)| wrap_pi(a - b).abs() <= land.tolerances().angle.max(1e-9));
            if same_jaw {
                TiltOutcome::Stays(back)
            } else {
                TiltOutcome::Tips(landing)
            }
        }
        Some(_) => TiltOutcome::Tips(landing),
    }
}

/// Sampling step of the tilt function beyond the limit, radians (1°: a piece narrower than a
/// device of ±0.5° can use).
pub const TILT_SAMPLE_STEP: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Width to which a breakpoint beyond the limit is bisected, radians.
pub const TILT_BISECTION_WIDTH: f64 = 1e-10;
/// Jaw directions of two samples of one piece differ by less than this (2°); a larger jump at
/// the same landing face is a breakpoint.
const TILT_JAW_JUMP: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// Where a breakpoint of a tilt function comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BreakKind {
    /// The transitional angle atan(d / h) of the jaw edge.
    Transitional,
    /// The limit, where the face across the jaw edge meets the table.
    Limit,
    /// Beyond the limit, located by bisection; `support` is the hull vertex of largest support
    /// in the release direction there, `reach` its distance from the centre of mass.
    Released {
        /// The lowest hull vertex at the breakpoint.
        support: VertexId,
        /// Its distance from the centre of mass.
        reach: f64,
    },
}

/// One breakpoint of a tilt function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TiltBreak {
    /// The tilt, radians.
    pub theta: f64,
    /// Where it comes from.
    pub kind: BreakKind,
}

/// The outcome of every tilt of one piece of a tilt function.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum TiltPiece {
    /// The part falls back.
    Stays,
    /// The part comes to rest on `face`, the jaw's push direction within `spread` of `jaw` (polar
    /// angles in `face`'s table frame; `spread` 0 when the jaw direction does not vary with θ).
    Lands {
        /// The stable face.
        face: FaceId,
        /// Centre of the jaw directions over the piece.
        jaw: f64,
        /// Half-width of their range.
        spread: f64,
        /// The edge flush with the jaw, when the jaw direction is fixed and one edge faces it.
        edge: Option<EdgeId>,
    },
    /// Undecided: rolling ends marginal.
    Undecided,
}

/// How far past the device's largest tilt a tilt function reaches (10°; module doc).
pub const TILT_BEYOND: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// What a tilt about one edge does for every tilt in (0, `reach`] (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TiltFunction {
    /// Breakpoints in (0, `reach`), increasing.
    pub breakpoints: Vec<TiltBreak>,
    /// `pieces[i]` holds between breakpoint i − 1 and i (piece 0 from 0; the last up to `reach`).
    pub pieces: Vec<TiltPiece>,
    /// The device's largest tilt.
    pub max_tilt: f64,
    /// How far the function reaches: `max_tilt` + [`TILT_BEYOND`], at most π.
    pub reach: f64,
}

impl TiltFunction {
    /// The piece that holds at `theta`, or None within `tie` of a breakpoint.
    pub fn at(&self, theta: f64, tie: f64) -> Option<&TiltPiece> {
        let i = self.breakpoints.partition_point(|b| b.theta < theta);
        let near = |j: usize| {
            self.breakpoints
                .get(j)
                .is_some_and(|b| (b.theta - theta).abs() <= tie)
        };
        if near(i) || (i > 0 && near(i - 1)) {
            return None;
        }
        Some(&self.pieces[i])
    }

    /// The first breakpoint, where the part stops falling back, if the device can tilt past it.
    pub fn first_break(&self) -> Option<&TiltBreak> {
        self.breakpoints.first().filter(|b| b.theta < self.max_tilt)
    }
}

/// The tilt functions of one part and device, each computed once when first asked for: the
/// transference graph, the planner's model, the margins and the tipping report all need them,
/// and each is rolling traces. Shareable between threads.
pub struct Tilts<'l, 'h> {
    land: &'l Landscape<'h>,
    device: Device,
    functions: Mutex<FastMap<(FaceId, EdgeId), Arc<TiltFunction>>>,
}

impl<'l, 'h> Tilts<'l, 'h> {
    /// An empty cache for the part of `land` and `device`.
    pub fn new(land: &'l Landscape<'h>, device: &Device) -> Self {
        Tilts {
            land,
            device: *device,
            functions: Mutex::new(FastMap::default()),
        }
    }

    /// The landscape.
    pub fn landscape(&self) -> &'l Landscape<'h> {
        self.land
    }

    /// The device the functions are for.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Whether the functions of this cache are those of `device` (its tilt model, jaw convention
    /// and largest tilt; accuracy and friction do not enter a tilt function).
    pub fn serves(&self, device: &Device) -> bool {
        self.device.max_tilt == device.max_tilt
            && self.device.tilt_model == device.tilt_model
            && self.device.jaw_after_tilt == device.jaw_after_tilt
    }

    /// The tilt function about `edge` of `face` ([`tilt_function`]).
    pub fn get(&self, face: FaceId, edge: EdgeId) -> Arc<TiltFunction> {
        if let Some(f) = self.lock().get(&(face, edge)) {
            return Arc::clone(f);
        }
        // Computed outside the lock: another thread may compute it too, with the same result.
        let f = Arc::new(tilt_function(self.land, face, edge, &self.device));
        Arc::clone(self.lock().entry((face, edge)).or_insert(f))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, FastMap<(FaceId, EdgeId), Arc<TiltFunction>>> {
        // A panic while holding the lock leaves complete entries only: keep using them.
        self.functions.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A sampled outcome of [`tilt`] beyond the limit, for the tilt function.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sample {
    Stays,
    Lands { face: FaceId, jaw: f64 },
    Undecided,
}

impl Sample {
    fn of(out: &TiltOutcome) -> Sample {
        match out {
            TiltOutcome::Stays(_) => Sample::Stays,
            TiltOutcome::Tips(l) => match (l.face, l.jaw) {
                (Some(face), Some(jaw)) => Sample::Lands { face, jaw },
                _ => Sample::Undecided,
            },
            TiltOutcome::Tie => Sample::Undecided,
        }
    }

    /// Same piece: same outcome, and for landings on one face a jaw direction within the jump.
    fn same(&self, other: &Sample) -> bool {
        match (self, other) {
            (Sample::Stays, Sample::Stays) | (Sample::Undecided, Sample::Undecided) => true,
            (Sample::Lands { face: f, jaw: a }, Sample::Lands { face: g, jaw: b }) => {
                f == g && wrap_pi(a - b).abs() <= TILT_JAW_JUMP
            }
            _ => false,
        }
    }
}

/// A piece being built: its outcome and the jaw directions met (unwrapped around the first).
struct Building {
    sample: Sample,
    jaw_lo: f64,
    jaw_hi: f64,
}

impl Building {
    fn new(sample: Sample) -> Self {
        let j = match sample {
            Sample::Lands { jaw, .. } => jaw,
            _ => 0.0,
        };
        Building {
            sample,
            jaw_lo: j,
            jaw_hi: j,
        }
    }

    fn meet(&mut self, s: &Sample) {
        if let (Sample::Lands { jaw: first, .. }, Sample::Lands { jaw, .. }) = (self.sample, s) {
            let j = first + wrap_pi(jaw - first);
            self.jaw_lo = self.jaw_lo.min(j);
            self.jaw_hi = self.jaw_hi.max(j);
        }
    }

    fn piece(&self, land: &Landscape) -> TiltPiece {
        match self.sample {
            Sample::Stays => TiltPiece::Stays,
            Sample::Undecided => TiltPiece::Undecided,
            Sample::Lands { face, .. } => {
                let jaw = wrap_tau(0.5 * (self.jaw_hi + self.jaw_lo));
                let spread = 0.5 * (self.jaw_hi - self.jaw_lo);
                lands(land, face, jaw, spread)
            }
        }
    }
}

/// A landing piece on `face` with jaw directions within `spread` of `jaw`: flush on an edge (one
/// jaw direction, the edge's) when every direction of the range faces it ([`facing_edge`]), else
/// the range itself (a spread within the tie tolerance is rounding: one direction).
fn lands(land: &Landscape, face: FaceId, jaw: f64, spread: f64) -> TiltPiece {
    let rf = &land.faces[face.0];
    match facing_edge_within(land, rf, jaw, spread) {
        Some(k) => TiltPiece::Lands {
            face,
            jaw: if spread > 0.0 { flush_jaw(rf, k) } else { jaw },
            spread: 0.0,
            edge: Some(k),
        },
        None if spread <= land.tolerances().angle => TiltPiece::Lands {
            face,
            jaw,
            spread: 0.0,
            edge: None,
        },
        None => TiltPiece::Lands {
            face,
            jaw,
            spread,
            edge: None,
        },
    }
}

/// The tilt function about `edge` of `face` for `device` (module doc).
///
/// Complexity: O(1) up to the limit; beyond it (rolling model) one rolling trace per
/// [`TILT_SAMPLE_STEP`] of the range and about 30 per breakpoint.
pub fn tilt_function(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    device: &Device,
) -> TiltFunction {
    let (critical, limit, reachable) = transitional(land, face, edge);
    let max_tilt = (device.max_tilt + TILT_BEYOND).min(std::f64::consts::PI);
    let after = device.jaw_after_tilt;
    let mut breakpoints = Vec::new();
    let mut pieces = vec![TiltPiece::Stays];
    let to_piece = |l: &Landing| match (l.face, l.jaw) {
        (Some(f), Some(jaw)) => TiltPiece::Lands {
            face: f,
            jaw,
            spread: 0.0,
            edge: l.edge,
        },
        _ => TiltPiece::Undecided,
    };
    // Up to the limit: exact.
    if reachable && critical < max_tilt {
        breakpoints.push(TiltBreak {
            theta: critical,
            kind: BreakKind::Transitional,
        });
        pieces.push(to_piece(&land_after_tip(land, face, edge, after)));
    }
    if device.tilt_model == TiltModel::Pivot || limit >= max_tilt {
        return TiltFunction {
            breakpoints,
            pieces,
            max_tilt: device.max_tilt,
            reach: max_tilt,
        };
    }
    // Beyond the limit: sampled, changes bisected. The piece just below the limit is exact; the
    // first sample just past it decides whether the limit is a breakpoint.
    let sample = |theta: f64| Sample::of(&tilt(land, face, edge, theta, device));
    let below = if reachable {
        match pieces.last() {
            Some(TiltPiece::Lands { face, jaw, .. }) => Sample::Lands {
                face: *face,
                jaw: *jaw,
            },
            Some(TiltPiece::Undecided) => Sample::Undecided,
            _ => Sample::Stays,
        }
    } else {
        Sample::Stays
    };
    let steps = ((max_tilt - limit) / TILT_SAMPLE_STEP).ceil().max(1.0) as usize;
    let grid: Vec<f64> = (1..=steps)
        .map(|i| (limit + (max_tilt - limit) * i as f64 / steps as f64).min(max_tilt))
        .collect();
    let start = limit + TILT_BISECTION_WIDTH;
    let first = sample(start);
    // The piece being built continues the last exact one until the first change.
    let mut continuing = below.same(&first);
    let mut current = Building::new(if continuing { below } else { first });
    if !continuing {
        breakpoints.push(TiltBreak {
            theta: limit,
            kind: BreakKind::Limit,
        });
    }
    current.meet(&first);
    let close = |pieces: &mut Vec<TiltPiece>, current: &Building, continuing: bool| {
        let p = current.piece(land);
        match (continuing, pieces.last_mut()) {
            (true, Some(last)) => *last = widen(land, last, &p, land.tolerances().angle),
            _ => pieces.push(p),
        }
    };
    let (mut prev_theta, mut prev) = (start, first);
    for &theta in &grid {
        let s = sample(theta);
        if !prev.same(&s) {
            // Bisect between prev_theta (like prev) and theta (like s).
            let (mut lo, mut hi) = (prev_theta, theta);
            let (mut s_lo, mut s_hi) = (prev, s);
            while hi - lo > TILT_BISECTION_WIDTH {
                let mid = 0.5 * (lo + hi);
                let m = sample(mid);
                if m.same(&s_lo) {
                    lo = mid;
                    current.meet(&m);
                    s_lo = m;
                } else {
                    hi = mid;
                    s_hi = m;
                }
            }
            close(&mut pieces, &current, continuing);
            continuing = false;
            let at = 0.5 * (lo + hi);
            let support = land.support_vertex(&released_down(land, face, edge, at));
            breakpoints.push(TiltBreak {
                theta: at,
                kind: BreakKind::Released {
                    support,
                    reach: (land.hull.vertices[support] - land.com).norm(),
                },
            });
            // The piece beyond has the grid sample's outcome; the sample at the bracket's upper
            // end can be a tie at the breakpoint itself.
            current = Building::new(s);
            if s_hi.same(&s) {
                current.meet(&s_hi);
            }
        } else {
            current.meet(&s);
        }
        prev_theta = theta;
        prev = s;
    }
    close(&mut pieces, &current, continuing);
    TiltFunction {
        breakpoints,
        pieces,
        max_tilt: device.max_tilt,
        reach: max_tilt,
    }
}

/// The exact piece below the limit widened by the sampled piece that continues it (a jaw range
/// within `tie` is rounding: the piece keeps its exact jaw and edge).
fn widen(land: &Landscape, exact: &TiltPiece, sampled: &TiltPiece, tie: f64) -> TiltPiece {
    match (exact, sampled) {
        (
            TiltPiece::Lands { face, jaw, .. },
            TiltPiece::Lands {
                jaw: j2,
                spread: s2,
                ..
            },
        ) => {
            let lo = (0.0f64).min(wrap_pi(j2 - jaw) - s2);
            let hi = (0.0f64).max(wrap_pi(j2 - jaw) + s2);
            let spread = 0.5 * (hi - lo);
            if spread <= tie {
                return exact.clone();
            }
            let widened = lands(land, *face, wrap_tau(jaw + 0.5 * (lo + hi)), spread);
            // Still flush on the exact piece's edge: the exact piece, whose jaw is exact.
            match (exact, &widened) {
                (
                    TiltPiece::Lands { edge: Some(e), .. },
                    TiltPiece::Lands { edge: Some(w), .. },
                ) if e == w => exact.clone(),
                _ => widened,
            }
        }
        _ => exact.clone(),
    }
}

/// The breakpoint of the tilt function about `edge` of `face` between `lo` and `hi`, when the tilt
/// rule's outcomes at the two differ: bisected to [`TILT_BISECTION_WIDTH`] (one rolling trace per
/// halving). For following a known breakpoint as the part or its centre of mass is moved a little
/// (the margins' finite differences), without the whole function.
pub fn locate_break(
    land: &Landscape,
    face: FaceId,
    edge: EdgeId,
    device: &Device,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let sample = |theta: f64| Sample::of(&tilt(land, face, edge, theta, device));
    let (mut lo, mut hi) = (lo, hi);
    let s_lo = sample(lo);
    if s_lo.same(&sample(hi)) {
        return None;
    }
    while hi - lo > TILT_BISECTION_WIDTH {
        let mid = 0.5 * (lo + hi);
        if sample(mid).same(&s_lo) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The part-frame down direction of the rolling tilt's release at `theta`.
fn released_down(land: &Landscape, face: FaceId, edge: EdgeId, theta: f64) -> Vector3<f64> {
    let rf = &land.faces[face.0];
    let nu = edge_outward_normal(rf, edge);
    let (s, c) = theta.sin_cos();
    rf.rotation.inverse() * Vector3::new(nu.x * s, nu.y * s, -c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::{box_hull, chamfered_box_hull, convex_hull};
    use crate::Tolerances;
    use nalgebra::Point3;

    fn pivot() -> Device {
        Device::default().tilt_model(TiltModel::Pivot)
    }

    #[test]
    fn box_tips_onto_the_neighbour_with_hand_derived_angles() {
        let (a, b, c) = (1.0, 2.0, 3.0);
        let h = box_hull(a, b, c);
        let land = Landscape::new(
            &h,
            Point3::new(a / 2.0, b / 2.0, c / 2.0),
            &Tolerances::default(),
        );
        let bottom = h.faces.iter().find(|f| f.normal.z < -0.5).unwrap().id;
        for after in [JawAfterTilt::Stays, JawAfterTilt::FarSide] {
            let device = Device {
                jaw_after_tilt: after,
                ..pivot()
            };
            for t in tip_edges(&land, bottom, &device) {
                let rf = &land.faces[bottom.0];
                let len = rf.edge_length(t.edge);
                // An edge of length b lies at distance a/2 from the centre, and vice versa.
                let d = if (len - b).abs() < 1e-9 {
                    a / 2.0
                } else {
                    b / 2.0
                };
                assert!((t.theta - (d / (c / 2.0)).atan()).abs() < 1e-12);
                assert!((t.limit - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
                assert!(t.reachable);
                let landing = &t.destination;
                assert_eq!(landing.face, Some(t.over));
                assert!(!landing.rolled_on);
                let g = &land.faces[t.over.0];
                let k = landing.edge.expect("an edge of the box faces the jaw");
                let glen = g.edge_length(k);
                assert!((glen - len).abs() < 1e-12);
                let [p0, p1] = rf.edge_vertices(t.edge);
                let pivot = (p0, p1);
                let [g0, g1] = g.edge_vertices(k);
                let gk = (g0, g1);
                match after {
                    // The jaw moved to the side the part tipped from: the pivot edge is flush.
                    JawAfterTilt::FarSide => assert_eq!(gk, (pivot.1, pivot.0)),
                    // The jaw kept its direction: it meets the box's opposite edge, which shares
                    // no vertex with the pivot.
                    JawAfterTilt::Stays => {
                        assert!(![pivot.0, pivot.1].contains(&gk.0));
                        assert!(![pivot.0, pivot.1].contains(&gk.1));
                    }
                }
                // The jaw's push direction is the same world direction: in G's frame the pivot
                // edge's outward normal points along it (Stays) or against it (FarSide).
                let jaw = landing.jaw.unwrap();
                let kp = g
                    .edges()
                    .find(|&j| g.edge_vertices(j) == [pivot.1, pivot.0])
                    .unwrap();
                let nu = edge_outward_normal(g, kp);
                let along = nu.dot(&Vector2::new(jaw.cos(), jaw.sin()));
                let want = if after == JawAfterTilt::Stays {
                    1.0
                } else {
                    -1.0
                };
                assert!((along - want).abs() < 1e-12, "{after:?}: {along}");
            }
        }
    }

    #[test]
    fn tilt_below_theta_stays_and_past_theta_tips() {
        let h = box_hull(1.0, 1.0, 1.0);
        let land = Landscape::new(&h, Point3::new(0.5, 0.5, 0.5), &Tolerances::default());
        let f = FaceId(0);
        let quarter = std::f64::consts::FRAC_PI_4;
        for device in [pivot(), Device::default()] {
            assert!(matches!(
                tilt(&land, f, EdgeId(0), quarter - 0.01, &device),
                TiltOutcome::Stays(_)
            ));
            assert_eq!(
                tilt(&land, f, EdgeId(0), quarter, &device),
                TiltOutcome::Tie
            );
            assert!(matches!(
                tilt(&land, f, EdgeId(0), quarter + 0.01, &device),
                TiltOutcome::Tips(_)
            ));
        }
    }

    #[test]
    fn unreachable_tip_falls_back_under_the_pivot_model() {
        // Obtuse prism (see pose::rolling tests): the short side face is unstable, so from the base
        // the tilt about the edge shared with it would land the part on an unstable face with the
        // centre of mass still on the base side: θ exceeds the limit.
        let p = [
            (0.0, 0.0, 0.0),
            (4.0, 0.0, 0.0),
            (5.0, 0.0, 1.0),
            (0.0, 1.0, 0.0),
            (4.0, 1.0, 0.0),
            (5.0, 1.0, 1.0),
        ]
        .map(|(x, y, z)| Point3::new(x, y, z));
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        let land = Landscape::new(&h, Point3::new(3.0, 0.5, 1.0 / 3.0), &Tolerances::default());
        let base = h.faces.iter().find(|f| f.normal.z < -0.99).unwrap().id;
        let side_n = Vector3::new(1.0, 0.0, -1.0).normalize();
        let tips = tip_edges(&land, base, &pivot());
        let to_side = tips
            .iter()
            .find(|t| (h.face(t.over).normal - side_n).norm() < 1e-9)
            .unwrap();
        // θ = atan(1 / (1/3)) = atan 3 ≈ 71.6°, limit = 45°.
        assert!((to_side.theta - 3.0f64.atan()).abs() < 1e-12);
        assert!((to_side.limit - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(!to_side.reachable);
        assert_eq!(to_side.destination.face, Some(base));
        let f = tilt_function(&land, base, to_side.edge, &pivot());
        assert!(f.breakpoints.is_empty());
        assert_eq!(f.pieces, vec![TiltPiece::Stays]);
        // The rolling tilt keeps turning the prism past 45°: resting on the short side face (its
        // centre of mass beyond the edge at (4, ·, 0), so it would roll back to the base), then
        // pivoting on the edge at (5, ·, 1) until the centre of mass is vertically above it. In
        // the (x, z) section the up direction after a tilt θ towards +x is (−sin θ, cos θ); it
        // is along (3, 1/3) − (5, 1) = (−2, −2/3) at θ = π − atan 3. Past it the part falls onto
        // the slanted top, (0, 0)→(5, 1), stable (the centre of mass's foot at t = 0.59).
        let rolling = Device::default().max_tilt(std::f64::consts::PI);
        let f = tilt_function(&land, base, to_side.edge, &rolling);
        let top = h.faces.iter().find(|f| f.normal.z > 0.5).unwrap().id;
        let want = std::f64::consts::PI - 3.0f64.atan();
        assert_eq!(f.breakpoints.len(), 1, "{f:?}");
        // Found to the edge of the tie band around the arc's top (the angle tolerance).
        assert!((f.breakpoints[0].theta - want).abs() < 2e-7, "{f:?}");
        assert!(matches!(f.pieces[1], TiltPiece::Lands { face, .. } if face == top));
    }

    #[test]
    fn a_chamfered_box_tilted_past_the_chamfer_lands_on_the_face_beyond_it() {
        // A 1 × 2 × 3 box with 0.1 chamfers resting on its 1 × 2 face, tilted about a long edge:
        // the pivot model stops at the chamfer (45°) and, the centre of mass not yet over the
        // edge (atan((0.5 − 0.1) / 1.5) = 15° < 45°), lands on the chamfer and rolls on to the
        // side; tilted about the same edge from the 2 × 3 face (θ = atan(0.9 / 0.5) = 61° > 45°)
        // the pivot model is stuck below the chamfer, the rolling tilt of 80° goes over it.
        let (a, b, c) = (1.0, 2.0, 3.0);
        let h = chamfered_box_hull(a, b, c, 0.1);
        let land = Landscape::new(
            &h,
            Point3::new(a / 2.0, b / 2.0, c / 2.0),
            &Tolerances::default(),
        );
        let face_with = |n: Vector3<f64>| {
            h.faces
                .iter()
                .max_by(|f, g| f.normal.dot(&n).total_cmp(&g.normal.dot(&n)))
                .unwrap()
                .id
        };
        // Resting on −x (the 2 × 3 face), tilt about its edge along z at y = 0 towards −y.
        let rest = face_with(-Vector3::x());
        let beyond = face_with(-Vector3::y());
        let rf = &land.faces[rest.0];
        let edge = rf
            .edges()
            .find(|&k| {
                let n = rf.rotation.inverse()
                    * Vector3::new(
                        edge_outward_normal(rf, k).x,
                        edge_outward_normal(rf, k).y,
                        0.0,
                    );
                n.dot(&-Vector3::y()) > 0.99
            })
            .unwrap();
        let (theta, limit, reachable) = transitional(&land, rest, edge);
        assert!((limit - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        assert!((theta - (0.9f64 / 0.5).atan()).abs() < 1e-9);
        assert!(!reachable);
        let tilt80 = 80f64.to_radians();
        assert!(matches!(
            tilt(&land, rest, edge, tilt80, &pivot()),
            TiltOutcome::Stays(_)
        ));
        let landed = tilt(&land, rest, edge, tilt80, &Device::default());
        let TiltOutcome::Tips(l) = landed else {
            panic!("{landed:?}")
        };
        assert_eq!(l.face, Some(beyond));
        // The tilt's axis is along the chamfer's edges: the jaw direction does not turn, and the
        // face beyond has an edge facing it.
        assert!(l.edge.is_some());
        let f = tilt_function(&land, rest, edge, &Device::default());
        let pieces_beyond: Vec<_> = f
            .pieces
            .iter()
            .filter(|p| matches!(p, TiltPiece::Lands { face, .. } if *face == beyond))
            .collect();
        assert_eq!(pieces_beyond.len(), 1, "{f:?}");
        assert!(matches!(pieces_beyond[0], TiltPiece::Lands { spread, .. } if *spread < 1e-9));
        // It falls back (rolling off the unstable chamfer onto the resting face) until the centre
        // of mass passes over the chamfer's far edge. In the (x, y) section the up direction
        // after a tilt θ towards −y is (cos θ, sin θ); from that edge, at (0.1, 0), the centre
        // of mass (0.5, 1) lies along (0.4, 1): θ* = atan2(1, 0.4) ≈ 68.2°, the one breakpoint.
        let want = 1.0f64.atan2(0.4);
        assert_eq!(f.breakpoints.len(), 1, "{f:?}");
        assert!((f.breakpoints[0].theta - want).abs() < 2e-7, "{f:?}");
        assert_eq!(f.pieces[0], TiltPiece::Stays);
    }
}
