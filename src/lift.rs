//! Lifting under the jaw: when a push slides a part, as the paper's model assumes, and when the
//! jaw lifts it over its far edge instead; and where the jaw first meets the part.
//!
//! The paper's jaw touches only the resting face's polygon (a jaw of zero height). A real jaw
//! has a height H ([`crate::device::Device::jaw_height`]) and touches the hull points within H
//! of the table. Where the hull face G across the pushed edge e leans out over the jaw (the angle
//! β between the resting face F and G, the tilt limit of [`crate::tip`], is below 90°), the jaw
//! meets G above e and pushes along G's inward normal, forwards and upwards; where the part is
//! widest below H (a ridge, a vertical side), the jaw's face meets it and pushes horizontally,
//! at the height of that contact. In the rigid-body simulator ([`crate::simulation`]) pushes that
//! lift topple the part in most trials: a chamfer or a facet a few degrees above the table is
//! enough when it reaches above the jaw's top (issue 17's findings).
//!
//! # The contact
//! With the edge flush, the jaw touches the slab of the hull between the table and height H at
//! its extreme along the edge's outward normal ν: a hull vertex below H, or the points where hull
//! edges cross the height H. When the extreme is reached below H, the contact is the jaw's face
//! on the part (horizontal force, β = 90°) at the lowest height at which it is reached: a flat jaw
//! on a vertical side carries the part from the bottom, as a wall does a box. When it is reached
//! only at H, the jaw's top edge presses on the hull edges that cross the height H there, along
//! the normal common to both edges (G's inward normal where the jaw's edge lies on a face G); where
//! several edges meet the jaw, the least favourable is taken.
//!
//! # The overhang
//! The paper's push function is that of the resting face's polygon (a jaw of zero height): when
//! it leaves edge e flush, the jaw is on e. A jaw of height H is stopped by the
//! slab's extreme along e's outward normal ν instead, which lies beyond e where a neighbouring
//! facet rises slowly from the table (the slab's points below H reach out past e) or the part
//! widens above its resting face. The **overhang** of e is how far beyond e, along ν, that
//! extreme is ([`jaw_overhangs`]); where it exceeds the part's tolerance the jaw touches the part
//! outside the face, so the push's outcome (which edge ends flush, and whether one does) is the
//! face's only as far as that contact leaves it. An even overhang (the slanted sides of a
//! prism) widens the polygon the jaw pushes without changing where its pushes end; a facet rising
//! slowly on one side does change it.
//!
//! # The footprint in the model
//! A jaw of height H pushes the part's **footprint** ([`jaw_footprint`]): the slab below H
//! projected onto the table. Where it reaches beyond the resting face by more than the part's
//! surface tolerance ([`Footprint::of`]; never for the paper's jaw of zero height), the plan model
//! ([`crate::plan`]) and the replay ([`crate::replay`]) push the footprint (reduced at that
//! tolerance) instead of the face: a push ends at a stable edge of the footprint's push function,
//! and so does the initial push. The pose it leaves ([`Footprint::start_at`]) has the face's edge
//! along the jaw where one lies within the device's jaw accuracy of that footprint edge's
//! direction (the tilt then pivots on it, as before), and no edge along the jaw otherwise (a state
//! a push or squeeze may follow, not a tilt). Only the initial push may end so: a later push that
//! would stop the jaw against a footprint edge no edge of the face lies along is undecided. In
//! the rigid-body simulator such pushes, against points above the table only, rock or topple the
//! part, or end with a face edge flush after all. An initial push that stops there lifts the
//! part by the rule below, with that edge's direction for ν.
//!
//! # Squeezes
//! A parallel-jaw gripper's jaws are as high as the flat jaw, so they too touch the footprint:
//! where it reaches beyond the face, a squeeze turns the part by the footprint's diameter
//! function (Goldberg 1993 §3) instead of the face's, and leaves the face's edge along the
//! reference jaw where one lies within the jaw's accuracy of it ([`Footprint::start_at`]), no
//! edge along it otherwise (a rolled state). The squeeze's force is not bounded by the table's
//! friction, as a push's is: the gripper closes until it holds the part, far harder than the
//! part weighs. So a jaw whose top edge presses on a face leaning out over it (β < 90°) pushes
//! the part upwards with a share of that force, and the gripper lifts the part off the table
//! unless the jaws' friction holds it down: each jaw's force may lean down from its contact
//! normal by atan(μ_j), so the squeeze lifts the part when the two forces' angles above the
//! horizontal (90° − β, 0 for a jaw's face on the part) add up to more than 2 atan(μ_j)
//! ([`FaceSqueeze`]; the part's weight is neglected against the grip). It is decided where the
//! squeeze ends, with the aligned edge on a jaw; the contacts while the part still turns are not
//! checked. Where the footprint reaches no further than the part's surface tolerance beyond the
//! face, the jaws touch the face itself, as for pushes, and the squeeze never lifts the part. In
//! the rigid-body simulator a hexagonal prism squeezed on a side, its neighbouring faces leaning
//! out at 60°, rises between the jaws and falls back turned.
//!
//! [`plan_jaw_contact`] replays the pushes of a plan on the footprint at the numerical tolerance,
//! unreduced, as an audit of that reduction: a push whose unreduced footprint ends with the jaw
//! in another direction than the model's, by more than the jaw's accuracy, disagrees.

//! # The condition (quasi-static, in the vertical plane of the push)
//! Measure along ν from the projected centre of mass: the contact is at s, height h, and the far
//! side of the resting face (the edge the part would lift over) at distance X behind the centre of
//! mass. The jaw's force N acts at the angle β from the vertical: N sin β forwards, N cos β
//! upwards. While the part slides, the table carries R = m g − N cos β with friction μ_t R, so
//! N sin β = μ_t (m g − N cos β). It lifts over its far edge when the moments about that edge of
//! the jaw's force, N cos β (s + X) + N sin β h, exceed m g X. Both together:
//!
//! ```text
//! the part lifts instead of sliding  ⇔  μ_t > μ* = X sin β / (s cos β + h sin β)
//! ```
//!
//! μ* is the **lift friction** of the edge: on a table with less friction the push slides the
//! part; with more, the jaw lifts it. At H → 0 on a face that leans out (s = d, the edge's
//! distance, h = 0) it is (X / d) tan β; for a horizontal push at height h it is X / h, the
//! tipping rule of a pushed box. A contact on the table (h = 0, horizontal) never lifts: a box,
//! a part whose sides lean inwards, any part under a jaw of zero height. The jaw's own friction is
//! neglected (the device's μ_j is small against the part's weight); the push while the part
//! still turns towards e, and a narrower jaw, are not covered.

use std::f64::consts::PI;

use nalgebra::{Point2, Point3, Vector2, Vector3};
use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
use crate::planar::{
    push_function, squeeze_function, wrap_pi, wrap_tau, PushFunction, SqueezeFunction,
};
use crate::pose::EdgeId;
use crate::pose::{Landscape, RestingFace};
use crate::replay::{Command, Pose, Replay};
use crate::tip::edge_outward_normal;

/// The lift friction μ* of pushing each edge of resting face `face` flush with a jaw of height
/// `jaw_height` (part units; module doc): None for an edge the jaw never lifts the part over
/// (a contact on the table, or a centre of mass that does not project inside the edge's line).
///
/// `slack` (part units, 0 for the part as given) is how far the centre of mass and the hull may
/// be from where `land` has them: μ* is then the least over that uncertainty, with the centre of
/// mass `slack` closer to the far side and the contact `slack` farther from it.
pub fn lift_frictions(
    land: &Landscape,
    face: FaceId,
    jaw_height: f64,
    slack: f64,
) -> Vec<Option<f64>> {
    let rf = &land.faces[face.0];
    if jaw_height.is_nan() || jaw_height <= 0.0 {
        return vec![None; rf.len()];
    }
    let slab = Slab::new(land, face, jaw_height);
    rf.edges()
        .map(|edge| {
            if rf.edge_distances[edge.0] <= 0.0 {
                return None;
            }
            lift_friction_along(&slab, rf, edge_outward_normal(rf, edge), slack)
        })
        .collect()
}

/// The lift friction μ* of a push that stops with the jaw across outward direction `nu` (a unit
/// vector in the table frame of resting face `rf`) against the slab (module doc, "The
/// condition"): None when the jaw never lifts the part in that direction.
fn lift_friction_along(slab: &Slab, rf: &RestingFace, nu: Vector2<f64>, slack: f64) -> Option<f64> {
    let eps = slab.eps;
    let jaw_height = slab.height;
    let nu3 = Vector3::new(nu.x, nu.y, 0.0);
    let far = rf
        .polygon
        .iter()
        .map(|p| -(p.coords.dot(&nu)))
        .fold(f64::NEG_INFINITY, f64::max)
        - slack;
    if far <= 0.0 {
        // The centre of mass may be over the far edge: any push may lift the part.
        return Some(0.0);
    }
    let Extreme { below, top } = slab.extreme(&nu3);
    if below.0 > top - eps {
        // The jaw's face on the part: a horizontal push at the lowest contact.
        let (s, h) = below;
        return (h > eps && s + slack > 0.0).then(|| far / h);
    }
    top_contacts(slab, nu, top)
        .filter_map(|(sin_b, cos_b)| {
            let denominator = (top + slack) * cos_b + jaw_height * sin_b;
            (denominator > 0.0).then(|| far * sin_b / denominator)
        })
        .min_by(f64::total_cmp)
}

/// The jaw's top edge, along t, on the hull edges crossing H at the slab's extreme `top` along
/// `nu`: each contact that pushes the part upwards, as (sin β, cos β) of its force (module doc,
/// "The condition"). The contact normal of two edges is their cross product, which lies in the
/// vertical plane of the push (for the whole of a face G through the jaw's edge, G's normal).
fn top_contacts(slab: &Slab, nu: Vector2<f64>, top: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    let nu3 = Vector3::new(nu.x, nu.y, 0.0);
    let t = Vector3::new(-nu.y, nu.x, 0.0);
    slab.cut
        .iter()
        .filter(move |(p, _)| p.coords.dot(&nu3) > top - slab.eps)
        .filter_map(move |(_, d)| {
            let n = t.cross(d).try_normalize(0.0)?;
            let n = if n.dot(&nu3) < 0.0 { -n } else { n };
            let (sin_b, cos_b) = (n.dot(&nu3), -n.z);
            // Pushed downwards or horizontally: no lift from this contact.
            (cos_b > 0.0).then_some((sin_b, cos_b))
        })
}

/// How steeply a jaw meeting the slab's extreme along `nu` pushes the part upwards: the angle
/// of its force above the horizontal, 90° − β, radians (module doc, "Squeezes"). 0 for the jaw's
/// face on the part, the least favourable of its top-edge contacts otherwise.
fn inclination(slab: &Slab, nu: Vector2<f64>) -> f64 {
    let Extreme { below, top } = slab.extreme(&Vector3::new(nu.x, nu.y, 0.0));
    if below.0 > top - slab.eps {
        return 0.0;
    }
    top_contacts(slab, nu, top)
        .map(|(sin_b, cos_b)| cos_b.atan2(sin_b))
        .fold(0.0, f64::max)
}

/// The jaw's overhang on each edge of resting face `face` (part units; module doc, "The
/// overhang"): how far beyond the edge, along its outward normal, a jaw of height `jaw_height`
/// first meets the part when that edge is flush in the model. 0 where the jaw meets the edge
/// itself (a jaw of zero height, a box, sides that lean inwards).
pub fn jaw_overhangs(land: &Landscape, face: FaceId, jaw_height: f64) -> Vec<f64> {
    let rf = &land.faces[face.0];
    if jaw_height.is_nan() || jaw_height <= 0.0 {
        return vec![0.0; rf.len()];
    }
    let slab = Slab::new(land, face, jaw_height);
    rf.edges()
        .map(|edge| {
            let nu = edge_outward_normal(rf, edge);
            let Extreme { below, top } = slab.extreme(&Vector3::new(nu.x, nu.y, 0.0));
            let reach = below.0.max(top) - rf.edge_distances[edge.0];
            // Within the numerical length tolerance the extreme is the edge itself.
            if reach > slab.eps {
                reach
            } else {
                0.0
            }
        })
        .collect()
}

/// The part between the table and the jaw's top, in the table frame of a resting face: the
/// hull's vertices (those below the top are the slab's) and the points where hull edges cross
/// the top (with the edge's direction; each edge is met twice, once from each of its faces).
#[derive(Debug, Clone)]
struct Slab {
    table: Vec<Point3<f64>>,
    cut: Vec<(Point3<f64>, Vector3<f64>)>,
    height: f64,
    /// A contact closer than the numerical length tolerance to the table, or to the extreme, is
    /// one contact: the hull's vertices are only known to that precision.
    eps: f64,
}

/// Where the slab reaches farthest along a horizontal direction ν, measured from the projected
/// centre of mass.
struct Extreme {
    /// Among the hull vertices below the jaw's top: the farthest reach along ν, and the lowest
    /// height at which it is reached.
    below: (f64, f64),
    /// Among the points at the jaw's top: the farthest reach.
    top: f64,
}

impl Slab {
    fn new(land: &Landscape, face: FaceId, height: f64) -> Slab {
        let rf = &land.faces[face.0];
        let table: Vec<Point3<f64>> = land
            .hull
            .vertices
            .iter()
            .map(|v| rf.to_table(&land.com, v))
            .collect();
        let mut cut = Vec::new();
        for f in &land.hull.faces {
            let n = f.vertices.len();
            for i in 0..n {
                let (a, b) = (table[f.vertices[i]], table[f.vertices[(i + 1) % n]]);
                if (a.z - height) * (b.z - height) < 0.0 {
                    let t = (height - a.z) / (b.z - a.z);
                    cut.push((a + (b - a) * t, b - a));
                }
            }
        }
        Slab {
            table,
            cut,
            height,
            eps: land.tolerances().coplanar_distance * land.hull.diagonal,
        }
    }

    /// The slab's points projected onto the table: the hull vertices below the top and the
    /// points where hull edges cross it.
    fn footprint_points(&self) -> Vec<Point2<f64>> {
        self.table
            .iter()
            .filter(|p| p.z <= self.height)
            .chain(self.cut.iter().map(|(p, _)| p))
            .map(|p| Point2::new(p.x, p.y))
            .collect()
    }

    fn extreme(&self, nu3: &Vector3<f64>) -> Extreme {
        let eps = self.eps;
        let along = |p: &Point3<f64>| p.coords.dot(nu3);
        let below = self
            .table
            .iter()
            .filter(|p| p.z <= self.height)
            .map(|p| (along(p), p.z))
            .fold((f64::NEG_INFINITY, 0.0), |best, (s, z)| {
                if s > best.0 + eps || (s > best.0 - eps && z < best.1) {
                    (s.max(best.0), z)
                } else {
                    best
                }
            });
        let top = self
            .cut
            .iter()
            .map(|(p, _)| along(p))
            .fold(f64::NEG_INFINITY, f64::max);
        Extreme { below, top }
    }
}

/// Whether a push that leaves `edge` of `face` flush lifts the part on `device`'s table: its lift
/// friction (for the device's jaw height) is at most the table's friction. The one rule the
/// planner, the replay and the reports share.
pub fn lifts(friction: Option<f64>, device: &Device) -> bool {
    friction.is_some_and(|mu| mu <= device.table_friction)
}

/// The push of a plan with the smallest lift friction over every state it pushes (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanLift {
    /// The smallest lift friction: on a table with more friction this push lifts the part.
    pub friction: f64,
    /// The step (0: the initial push).
    pub step: usize,
    /// The face the part rests on during that push.
    pub face: FaceId,
    /// The edge flush against the jaw (null: a footprint edge of the initial push that no edge of
    /// the face lies along, [`Footprint::starts`]).
    pub edge: Option<EdgeId>,
}

impl PlanLift {
    /// What the jaw stops against, in words: "edge k", or "a footprint edge" for a start of the
    /// jaw's footprint that no edge of the face lies along.
    pub fn contact(&self) -> String {
        self.edge
            .map_or("a footprint edge".to_string(), |e| format!("edge {e}"))
    }
}

/// Visits every push of `commands` (the initial push first) from every state the initial push
/// can leave: every stable face with every stable edge of its push function flush, as the plan's
/// verification starts. `visit` gets the step, the pose before the push with the push's turn
/// (None for the initial push, whose starts are the poses it leaves) and the pose the push
/// leaves. A replay that meets an undecided step stops there (such a plan is not verified).
pub(crate) fn each_push(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    mut visit: impl FnMut(&mut Replay, usize, Option<(&Pose, f64)>, &Pose),
) {
    each_step(
        land,
        replay,
        commands,
        |replay, step, before, after| match before {
            None => visit(replay, step, None, after),
            Some((pose, Command::Push(alpha))) => visit(replay, step, Some((pose, alpha)), after),
            Some(_) => {}
        },
    );
}

/// Visits every step of `commands` as [`each_push`] visits the pushes: `visit` gets the step,
/// the pose before it with its command (None for the initial push) and the pose it leaves.
pub(crate) fn each_step(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    mut visit: impl FnMut(&mut Replay, usize, Option<(&Pose, Command)>, &Pose),
) {
    let starts: Vec<Pose> = (0..land.faces.len())
        .filter_map(|f| replay.starts_on(FaceId(f)))
        .flatten()
        .collect();
    for start in starts {
        visit(replay, 0, None, &start);
        let mut pose = start;
        for (i, &command) in commands.iter().enumerate().skip(1) {
            let Ok(next) = replay.step(pose, command) else {
                break;
            };
            visit(replay, i, Some((&pose, command)), &next);
            pose = next;
        }
    }
}

/// The smallest lift friction over the pushes of `commands` (the initial push first) from every
/// state the initial push can leave (each stable face with each stable edge flush, as the plan's
/// verification starts). None when no push of the plan can lift the part.
pub fn plan_lift(land: &Landscape, replay: &mut Replay, commands: &[Command]) -> Option<PlanLift> {
    let mut least: Option<PlanLift> = None;
    each_push(land, replay, commands, |replay, step, _, pose| {
        let Some(edge) = pose.edge else { return };
        if let Some(friction) = replay.lift_frictions(pose.face)[edge.0] {
            if least.is_none_or(|l| friction < l.friction) {
                least = Some(PlanLift {
                    friction,
                    step,
                    face: pose.face,
                    edge: Some(edge),
                });
            }
        }
    });
    least
}

/// Where the device's jaw meets the part in the pushes of a plan, over every state it pushes
/// (module doc, "The overhang"): the push whose flush edge the jaw overhangs most, and the pushes
/// whose outcome the jaw's footprint gives otherwise than the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JawContact {
    /// The largest overhang of a flush edge ([`jaw_overhangs`]), part units.
    pub overhang: f64,
    /// Whether that is more than the part's surface tolerance (the jaw then touches the part
    /// outside the resting face).
    pub beyond_tolerance: bool,
    /// Its step (0: the initial push).
    pub step: usize,
    /// The face the part rests on during that push.
    pub face: FaceId,
    /// The edge flush against the jaw in the model.
    pub edge: EdgeId,
    /// Pushes checked against the footprint (every push from every start).
    pub pushes: usize,
    /// Of those, the pushes the footprint's push function ends with another direction of the
    /// jaw against the part than the model's (by more than the device's jaw accuracy), or
    /// leaves undecided: the footprint at the numerical tolerance, where the model pushes it
    /// reduced at the part's surface tolerance (module doc, "The footprint in the model").
    pub disagree: usize,
    /// The first push that disagrees.
    pub first_disagreement: Option<FootprintDisagreement>,
}

/// A push whose outcome the jaw's footprint gives otherwise than the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootprintDisagreement {
    /// The step (0: the initial push).
    pub step: usize,
    /// The face the part rests on.
    pub face: FaceId,
    /// The jaw's direction after the push in the model (table frame of the face, radians;
    /// null for an initial push ending on a footprint edge the model lacks).
    pub model_jaw: Option<f64>,
    /// The jaw's direction after the push by the footprint's push function (null: undecided,
    /// or no footprint edge there).
    pub footprint_jaw: Option<f64>,
}

/// The jaw's footprint on resting face `face`: the slab below `jaw_height` projected onto the
/// table, as its convex hull counter-clockwise in the face's table frame (the resting face's
/// polygon at height 0).
pub fn jaw_footprint(land: &Landscape, face: FaceId, jaw_height: f64) -> Vec<Point2<f64>> {
    let rf = &land.faces[face.0];
    if jaw_height.is_nan() || jaw_height <= 0.0 {
        return rf.polygon.clone();
    }
    let slab = Slab::new(land, face, jaw_height);
    convex_polygon(slab.footprint_points(), slab.eps)
}

/// The jaw's footprint on one resting face as the plan model and the replay use it (module
/// doc, "The footprint in the model"): where it reaches beyond the face, its push function says
/// where pushes end.
#[derive(Debug, Clone)]
pub struct Footprint {
    /// The footprint (table frame of the face, counter-clockwise), reduced at the part's surface
    /// tolerance.
    pub polygon: Vec<Point2<f64>>,
    /// Its push function; None when it has none (every push on the face is then undecided).
    pub push: Option<PushFunction>,
    /// Two directions of the jaw closer than this are one (radians): the device's jaw accuracy
    /// and the numerical angle tolerance.
    pub agree: f64,
    slab: Slab,
}

impl Footprint {
    /// The footprint of resting face `face` under `device`'s jaw; None when nothing of the part
    /// below the jaw's top lies beyond the resting face by more than the part's surface tolerance
    /// (a jaw of zero height, the paper's, always): the face's own push function then says all.
    pub fn of(land: &Landscape, face: FaceId, device: &Device) -> Option<Footprint> {
        let height = device.jaw_height_for(land.hull.diagonal);
        if height.is_nan() || height <= 0.0 {
            return None;
        }
        let rf = &land.faces[face.0];
        let slab = Slab::new(land, face, height);
        let points = slab.footprint_points();
        let reach = land.part_tolerance().surface.max(slab.eps);
        // How far a point lies beyond the face's edge lines: p · ν_k − d_k, the face's own edge
        // distances d_k from the projected centre of mass.
        let beyond = |p: &Point2<f64>| {
            rf.edges()
                .map(|e| p.coords.dot(&edge_outward_normal(rf, e)) - rf.edge_distances[e.0])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        if points.iter().all(|p| beyond(p) <= reach) {
            return None;
        }
        let polygon = convex_polygon(points, reach);
        let push = push_function(&polygon, land.tolerances())
            .ok()
            .map(|pf| pf.with_jaw_friction(device.friction_band()));
        Some(Footprint {
            polygon,
            push,
            agree: device.jaw_accuracy + land.tolerances().angle,
            slab,
        })
    }

    /// Where the model has the part after a push that the footprint ends with the jaw along `jaw`,
    /// for the resting face's push function `face`: the jaw and edge of the face's
    /// stable edge within [`agree`](Self::agree) of it, else of any edge of the face within it,
    /// else `jaw` with no edge along the jaw.
    pub fn start_at(&self, face: &PushFunction, jaw: f64) -> (f64, Option<EdgeId>) {
        let d = |e: usize| wrap_pi(face.flush_jaw_angle(e) - jaw).abs();
        let nearest = |edges: &mut dyn Iterator<Item = usize>| {
            edges
                .filter(|&e| d(e) <= self.agree)
                .min_by(|&x, &y| d(x).total_cmp(&d(y)))
        };
        nearest(&mut face.stable_edges.iter().copied())
            .or_else(|| nearest(&mut (0..face.normals.len())))
            .map_or((jaw, None), |e| (face.flush_jaw_angle(e), Some(EdgeId(e))))
    }

    /// Where the initial push may leave the part: the starts ([`start_at`](Self::start_at)) of
    /// the footprint's stable edges, each once. None when the footprint has no push function.
    pub fn starts(&self, face: &PushFunction) -> Option<Vec<(f64, Option<EdgeId>)>> {
        let fp = self.push.as_ref()?;
        let mut out: Vec<(f64, Option<EdgeId>)> = Vec::new();
        for &k in &fp.stable_edges {
            let start = self.start_at(face, fp.flush_jaw_angle(k));
            if !out.iter().any(|s| s.1.is_some() && s.1 == start.1) {
                out.push(start);
            }
        }
        Some(out)
    }

    /// Where a push with the jaw moving along `jaw` leaves the part
    /// ([`start_at`](Self::start_at) of the footprint's outcome); None when the footprint leaves
    /// it undecided.
    pub fn push_ends(&self, face: &PushFunction, jaw: f64) -> Option<(f64, Option<EdgeId>)> {
        let fp = self.push.as_ref()?;
        let k = fp.outcome(jaw).edge()?;
        Some(self.start_at(face, fp.flush_jaw_angle(k)))
    }

    /// The lift friction of a push that stops with the jaw moving along `jaw` against a
    /// footprint edge no edge of resting face `rf` lies along, with the centre of mass and hull
    /// `slack` from where they are (as [`lift_frictions`]).
    pub fn lift_at(&self, rf: &RestingFace, jaw: f64, slack: f64) -> Option<f64> {
        let nu = -Vector2::new(jaw.cos(), jaw.sin());
        lift_friction_along(&self.slab, rf, nu, slack)
    }
}

/// Where a squeeze leaves the part on its face: the reference jaw's angle in the face's table
/// frame and the face's edge along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqueezeEnd {
    /// The reference jaw's push direction, radians.
    pub jaw: f64,
    /// The face's edge along it; None when the edge the squeeze aligns lies on the other jaw, or
    /// is a footprint edge no edge of the face lies along (a rolled state).
    pub edge: Option<EdgeId>,
}

/// The squeezes of one resting face as the plan model and the replay use them (module doc,
/// "Squeezes"): the diameter function of what the gripper's jaws touch, and where each of its
/// stable orientations leaves the part.
#[derive(Debug, Clone)]
pub struct FaceSqueeze {
    /// The squeeze function of the jaw's footprint where it reaches beyond the face
    /// ([`Footprint::of`]), of the face's polygon otherwise.
    pub function: SqueezeFunction,
    /// `ends[i][side]`: where a squeeze into stable orientation i leaves the part when the
    /// reference jaw ends along `function.stable[i].angle + side · π`; None when the gripper
    /// lifts the part there (only where the footprint reaches beyond the face).
    pub ends: Vec<[Option<SqueezeEnd>; 2]>,
}

impl FaceSqueeze {
    /// The squeezes of resting face `face` (push function `push`, the jaw's footprint
    /// `footprint`) with `device`'s gripper; None when its squeeze function is degenerate (flat to
    /// first order somewhere, so the outcome depends on friction and noise) or there is none.
    pub fn of(
        land: &Landscape,
        face: FaceId,
        device: &Device,
        push: &PushFunction,
        footprint: Option<&Footprint>,
    ) -> Option<FaceSqueeze> {
        let rf = &land.faces[face.0];
        let polygon = footprint.map_or(&rf.polygon, |f| &f.polygon);
        let function = squeeze_function(polygon, land.tolerances())
            .ok()
            .filter(|sq| sq.degenerate.is_empty())?
            .with_jaw_friction(device.friction_band());
        // Both jaws press far harder than the part weighs; their frictions can hold it down by
        // atan(μ_j) each.
        let hold = 2.0 * device.jaw_friction.atan();
        let ends = function
            .stable
            .iter()
            .enumerate()
            .map(|(i, st)| {
                [0.0, PI].map(|turn| {
                    let jaw = wrap_tau(st.angle + turn);
                    let u = Vector2::new(jaw.cos(), jaw.sin());
                    let (jaw, edge) = match footprint {
                        Some(fp) if inclination(&fp.slab, -u) + inclination(&fp.slab, u) > hold => {
                            return None
                        }
                        Some(fp) => fp.start_at(push, jaw),
                        None => function
                            .edge_on_jaw(i, jaw, &push.normals)
                            .map_or((jaw, None), |e| (push.flush_jaw_angle(e), Some(EdgeId(e)))),
                    };
                    Some(SqueezeEnd { jaw, edge })
                })
            })
            .collect();
        Some(FaceSqueeze { function, ends })
    }

    /// Where a squeeze with the reference jaw closing along `jaw` leaves the part: the stable
    /// orientation it settles in, and its [`ends`](Self::ends) entry. None within the tie
    /// tolerance of a breakpoint.
    pub fn end(&self, jaw: f64) -> Option<(usize, Option<SqueezeEnd>)> {
        let (i, settled) = self.function.settle(jaw)?;
        Some((i, self.ends[i][self.side(i, settled)]))
    }

    /// Which of `ends[i]` the reference jaw at `jaw` (from [`SqueezeFunction::settle`]) is.
    pub fn side(&self, i: usize, jaw: f64) -> usize {
        usize::from((jaw - self.function.stable[i].angle).cos() < 0.0)
    }
}

/// The convex hull of `points`, counter-clockwise, without points within `eps` of the line of
/// their neighbours. Andrew's monotone chain, by hand: parry's planar hull is in `parry2d`, a
/// second copy of parry for a few dozen points.
fn convex_polygon(mut points: Vec<Point2<f64>>, eps: f64) -> Vec<Point2<f64>> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup_by(|a, b| (*a - *b).norm() <= eps);
    if points.len() < 3 {
        return points;
    }
    // Left of a → b by more than eps (a turn the hull keeps).
    let left = |a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>| {
        let ab = b - a;
        ab.perp(&(c - a)) > eps * ab.norm()
    };
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(points.len() + 1);
    for pass in [points.clone(), points.into_iter().rev().collect()] {
        let start = hull.len();
        for p in pass {
            while hull.len() >= start + 2 && !left(&hull[hull.len() - 2], &hull[hull.len() - 1], &p)
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Where the jaw of height `jaw_height` (part units) meets the part in the pushes of `commands`
/// from every state the initial push can leave (as [`plan_lift`]), for a part of surface tolerance
/// `surface` on a device of jaw accuracy `accuracy` (radians); None when the plan pushes no flush
/// edge.
pub fn plan_jaw_contact(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    jaw_height: f64,
    surface: f64,
    accuracy: f64,
) -> Option<JawContact> {
    let tol = land.tolerances();
    let mut overhangs: Vec<Option<Vec<f64>>> = vec![None; land.faces.len()];
    let mut footprints: Vec<Option<Option<PushFunction>>> = vec![None; land.faces.len()];
    let mut contact: Option<JawContact> = None;
    let mut pushes = 0;
    let mut disagree = 0;
    let mut first: Option<FootprintDisagreement> = None;
    let mut record = |d: FootprintDisagreement| {
        disagree += 1;
        if first.is_none_or(|f| d.step < f.step) {
            first = Some(d);
        }
    };
    each_push(land, replay, commands, |_, step, before, pose| {
        let Some(edge) = pose.edge else { return };
        let face = pose.face;
        let overhang =
            overhangs[face.0].get_or_insert_with(|| jaw_overhangs(land, face, jaw_height))[edge.0];
        if contact.is_none_or(|c| overhang > c.overhang) {
            contact = Some(JawContact {
                overhang,
                beyond_tolerance: overhang > surface,
                step,
                face,
                edge,
                pushes: 0,
                disagree: 0,
                first_disagreement: None,
            });
        }
        pushes += 1;
        let footprint = footprints[face.0]
            .get_or_insert_with(|| push_function(&jaw_footprint(land, face, jaw_height), tol).ok());
        let disagreement =
            |model_jaw: Option<f64>, footprint_jaw: Option<f64>| FootprintDisagreement {
                step,
                face,
                model_jaw,
                footprint_jaw,
            };
        let Some(fp) = footprint else {
            record(disagreement(Some(pose.jaw), None));
            return;
        };
        let same = |a: f64, b: f64| wrap_pi(a - b).abs() <= accuracy + tol.angle;
        let footprint_jaw = match before {
            // A push from a known pose: where the footprint's push function takes the jaw.
            Some((from, alpha)) => fp
                .outcome(from.jaw + alpha)
                .edge()
                .map(|k| fp.flush_jaw_angle(k)),
            // The initial push from any orientation: some stable footprint edge at this one.
            None => fp
                .stable_edges
                .iter()
                .map(|&k| fp.flush_jaw_angle(k))
                .find(|&a| same(a, pose.jaw)),
        };
        if !footprint_jaw.is_some_and(|a| same(a, pose.jaw)) {
            record(disagreement(Some(pose.jaw), footprint_jaw));
        }
    });
    contact.map(|c| JawContact {
        pushes,
        disagree,
        first_disagreement: first,
        ..c
    })
}
