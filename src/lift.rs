//! Lifting under the jaw: when a push slides a part, as the paper's model assumes, and when the
//! jaw lifts it over its far edge instead.
//!
//! The paper's jaw touches only the resting face's polygon (a jaw of zero height). A real jaw has
//! a height, and when the hull face G across the pushed edge e leans out over it — the angle β
//! between the resting face F and G (the tilt limit of [`crate::tip`], acos(n_F · n_G)) is below
//! 90° — the jaw meets G before e: it pushes along G's inward normal, forwards and upwards. In the
//! rigid-body simulator ([`crate::simulation`]) such pushes topple the part in most trials: a
//! chamfer or a facet a few degrees above the table is enough (issue 17's findings).
//!
//! # The condition (quasi-static, in the vertical plane of the push)
//! Along the push direction u (against e's outward normal) let d be the distance from the
//! projected centre of mass to e's line and F its distance to the far side of the face (the
//! largest extent of the polygon along u). The jaw's force N acts near e at the angle β from the
//! vertical: N sin β forwards, N cos β upwards. While the part slides, the table carries
//! R = m g − N cos β with friction μ_t R, so N sin β = μ_t (m g − N cos β). It lifts over its far
//! edge when N cos β · (d + F) > m g · F (moments about that edge). Both together:
//!
//! ```text
//! the part lifts instead of sliding  ⇔  μ_t > μ* = (F / d) · tan β
//! ```
//!
//! μ* is the **lift friction** of the edge: on a table with less friction the push slides the
//! part; with more, the jaw lifts it. A box (β = 90°) and a part whose sides lean inwards
//! (β > 90°, the jaw touches only e and pushes horizontally) never lift. The jaw's own friction
//! and the height of the contact are neglected: both are small against the part (the device's
//! μ_j and a jaw a few hundredths of the part high); the push while the part still turns towards
//! e, and a narrower jaw, are not covered.

use serde::Serialize;

use crate::hull::FaceId;
use crate::pose::rolling::Landscape;
use crate::replay::{Command, Pose, Replay};
use crate::tip::{edge_outward_normal, transitional};

/// The lift friction μ* of pushing `edge` of resting face `face` flush (module doc): None when
/// the face across the edge does not lean out over the jaw (β ≥ 90°), so the jaw never lifts the
/// part, or when the centre of mass does not project inside the edge's line.
pub fn lift_friction(land: &Landscape, face: FaceId, edge: usize) -> Option<f64> {
    let rf = &land.faces[face.0];
    let (_, beta, _) = transitional(land, face, edge);
    let d = rf.edge_distances[edge];
    if beta >= std::f64::consts::FRAC_PI_2 || d <= 0.0 {
        return None;
    }
    // The polygon's origin is the projected centre of mass; the push moves along −ν.
    let nu = edge_outward_normal(rf, edge);
    let far = rf
        .polygon
        .iter()
        .map(|p| -(p.coords.dot(&nu)))
        .fold(f64::NEG_INFINITY, f64::max);
    Some(far / d * beta.tan())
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
    pub edge: usize,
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
                edge: Some(e),
            }));
        }
    }
    let mut least: Option<PlanLift> = None;
    let mut consider = |step: usize, pose: &Pose| {
        let Some(edge) = pose.edge else { return };
        if let Some(friction) = lift_friction(land, pose.face, edge) {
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
        consider(0, &start);
        let mut pose = start;
        for (i, &command) in commands.iter().enumerate().skip(1) {
            let Ok(next) = replay.step(pose, command) else {
                break;
            };
            pose = next;
            if matches!(command, Command::Push(_)) {
                consider(i, &pose);
            }
        }
    }
    least
}
