//! Lifting under the jaw: when a push slides a part, as the paper's model assumes, and when the
//! jaw lifts it over its far edge instead.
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

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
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
    // A contact closer than the numerical length tolerance to the table, or to the extreme, is
    // one contact: the hull's vertices are only known to that precision.
    let eps = land.tolerances().coplanar_distance * land.hull.diagonal;
    let table: Vec<Point3<f64>> = land
        .hull
        .vertices
        .iter()
        .map(|v| rf.to_table(&land.com, v))
        .collect();
    // The slab's points at the jaw's top: where hull edges cross the height H, with the edge's
    // direction (each edge is met twice, once from each of its faces).
    let mut cut = Vec::new();
    for f in &land.hull.faces {
        let n = f.vertices.len();
        for i in 0..n {
            let (a, b) = (table[f.vertices[i]], table[f.vertices[(i + 1) % n]]);
            if (a.z - jaw_height) * (b.z - jaw_height) < 0.0 {
                let t = (jaw_height - a.z) / (b.z - a.z);
                cut.push((a + (b - a) * t, b - a));
            }
        }
    }
    rf.edges()
        .map(|edge| {
            if rf.edge_distances[edge.0] <= 0.0 {
                return None;
            }
            let nu = edge_outward_normal(rf, edge);
            let nu3 = Vector3::new(nu.x, nu.y, 0.0);
            let along = |p: &Point3<f64>| p.coords.dot(&nu3);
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
            let below = table
                .iter()
                .filter(|p| p.z <= jaw_height)
                .map(|p| (along(p), p.z))
                .fold((f64::NEG_INFINITY, 0.0), |best, (s, z)| {
                    if s > best.0 + eps || (s > best.0 - eps && z < best.1) {
                        (s.max(best.0), z)
                    } else {
                        best
                    }
                });
            let top = cut
                .iter()
                .map(|(p, _)| along(p))
                .fold(f64::NEG_INFINITY, f64::max);
            if below.0 > top - eps {
                // The jaw's face on the part: a horizontal push at the lowest contact.
                let (s, h) = below;
                return (h > eps && s + slack > 0.0).then(|| far / h);
            }
            // The jaw's top edge, along t, on the hull edges crossing H at the extreme: the
            // contact normal of two edges is their cross product, which lies in the vertical
            // plane of the push (for the whole of a face G through the jaw's edge, G's normal).
            let t = Vector3::new(-nu.y, nu.x, 0.0);
            cut.iter()
                .filter(|(p, _)| along(p) > top - eps)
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

/// The smallest lift friction over the pushes of `commands` (the initial push first) from every
/// state the initial push can leave: every stable face with every stable edge of its push
/// function flush, as the plan's verification starts. None when no push of the plan can lift
/// the part. A replay that meets an undecided step stops there (such a plan is not verified).
pub fn plan_lift(land: &Landscape, replay: &mut Replay, commands: &[Command]) -> Option<PlanLift> {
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
    let mut least: Option<PlanLift> = None;
    let mut consider = |replay: &mut Replay, step: usize, pose: &Pose| {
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
    };
    for start in starts {
        consider(replay, 0, &start);
        let mut pose = start;
        for (i, &command) in commands.iter().enumerate().skip(1) {
            let Ok(next) = replay.step(pose, command) else {
                break;
            };
            pose = next;
            if matches!(command, Command::Push(_)) {
                consider(replay, i, &pose);
            }
        }
    }
    least
}
