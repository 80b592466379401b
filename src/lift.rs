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
//! The push function of the model is that of the resting face's polygon (the paper's jaw of zero
//! height): when it leaves edge e flush, the jaw is on e. A jaw of height H is stopped by the
//! slab's extreme along e's outward normal ν instead, which lies beyond e where a neighbouring
//! facet rises slowly from the table (the slab's points below H reach out past e) or the part
//! widens above its resting face. The **overhang** of e is how far beyond e, along ν, that
//! extreme is ([`jaw_overhangs`]); where it exceeds the part's tolerance the jaw touches the part
//! where the model does not, so the push's outcome (which edge ends flush, and whether one does)
//! is the model's only as far as that contact leaves it. An even overhang (the slanted sides of a
//! prism) widens the polygon the jaw pushes without changing where its pushes end; a facet rising
//! slowly on one side does change it. So the pushes of a plan are also replayed on the jaw's
//! **footprint** ([`jaw_footprint`], the slab projected onto the table): a push whose footprint
//! ends with the jaw in another direction against the part than the model's, by more than the
//! jaw's accuracy, disagrees. Plans are not changed by it: the analysis reports and warns
//! ([`JawContact`]), and the simulator is the check.
//!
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

use nalgebra::{Point2, Point3, Vector3};
use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
use crate::planar::{push_function, wrap_pi, PushFunction};
use crate::pose::EdgeId;
use crate::pose::Landscape;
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
    let eps = slab.eps;
    rf.edges()
        .map(|edge| {
            if rf.edge_distances[edge.0] <= 0.0 {
                return None;
            }
            let nu = edge_outward_normal(rf, edge);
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
            // The jaw's top edge, along t, on the hull edges crossing H at the extreme: the
            // contact normal of two edges is their cross product, which lies in the vertical
            // plane of the push (for the whole of a face G through the jaw's edge, G's normal).
            let t = Vector3::new(-nu.y, nu.x, 0.0);
            slab.cut
                .iter()
                .filter(|(p, _)| p.coords.dot(&nu3) > top - eps)
                .filter_map(|(_, d)| {
                    let n = t.cross(d).try_normalize(0.0)?;
                    let n = if n.dot(&nu3) < 0.0 { -n } else { n };
                    let (sin_b, cos_b) = (n.dot(&nu3), -n.z);
                    if cos_b <= 0.0 {
                        // Pushed downwards or horizontally: no lift from this contact.
                        return None;
                    }
                    let denominator = (top + slack) * cos_b + jaw_height * sin_b;
                    (denominator > 0.0).then(|| far * sin_b / denominator)
                })
                .min_by(f64::total_cmp)
        })
        .collect()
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
    /// The edge flush against the jaw.
    pub edge: EdgeId,
}

/// Visits every push of `commands` (the initial push first) from every state the initial push
/// can leave: every stable face with every stable edge of its push function flush, as the plan's
/// verification starts. `visit` gets the step, the pose before the push with the push's turn
/// (None for the initial push, whose starts are the poses it leaves) and the pose the push
/// leaves. A replay that meets an undecided step stops there (such a plan is not verified).
fn each_push(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    mut visit: impl FnMut(&mut Replay, usize, Option<(&Pose, f64)>, &Pose),
) {
    let mut starts = Vec::new();
    for f in 0..land.faces.len() {
        let face = FaceId(f);
        if let Some(pf) = replay.push_function(face) {
            starts.extend(pf.stable_edges.iter().map(|&e| Pose {
                face,
                jaw: pf.flush_jaw_angle(e),
                edge: Some(EdgeId(e)),
            }));
        }
    }
    for start in starts {
        visit(replay, 0, None, &start);
        let mut pose = start;
        for (i, &command) in commands.iter().enumerate().skip(1) {
            let Ok(next) = replay.step(pose, command) else {
                break;
            };
            if let Command::Push(alpha) = command {
                visit(replay, i, Some((&pose, alpha)), &next);
            }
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
                    edge,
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
    /// leaves undecided; for the initial push, a face whose footprint has a stable edge the
    /// resting face lacks counts once.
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
    let points: Vec<Point2<f64>> = slab
        .table
        .iter()
        .filter(|p| p.z <= jaw_height)
        .chain(slab.cut.iter().map(|(p, _)| p))
        .map(|p| Point2::new(p.x, p.y))
        .collect();
    convex_polygon(points, slab.eps)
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
    let mut initial_checked = vec![false; land.faces.len()];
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
    each_push(land, replay, commands, |replay, step, before, pose| {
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
        // The initial push may also end on a footprint edge the resting face has no stable
        // counterpart of: a state the model does not know.
        if before.is_none() && !std::mem::replace(&mut initial_checked[face.0], true) {
            if let Some(pf) = replay.push_function(face) {
                let model: Vec<f64> = pf
                    .stable_edges
                    .iter()
                    .map(|&k| pf.flush_jaw_angle(k))
                    .collect();
                if let Some(a) = fp
                    .stable_edges
                    .iter()
                    .map(|&k| fp.flush_jaw_angle(k))
                    .find(|&a| !model.iter().any(|&m| same(a, m)))
                {
                    pushes += 1;
                    record(disagreement(None, Some(a)));
                }
            }
        }
    });
    contact.map(|c| JawContact {
        pushes,
        disagree,
        first_disagreement: first,
        ..c
    })
}
