//! The jaw's impact: the jaw speed above which a push may tip the part over.
//!
//! [`crate::lift`] decides whether a push slides the part or lifts it over its far side for a jaw
//! moving infinitely slowly. A real jaw is driven at a speed v and meets a part at rest: its first
//! contact is an impact that brings the part up to the jaw's speed almost at once, with a kinetic
//! energy of about ½ m v², and the jaw meets it at an angle, so the kick has a share across the
//! push too. A part tips over only if its centre of mass rises over an edge of its resting face,
//! by at least the face's **barrier** Δh = √(d² + h²) − h (d the nearest edge's distance from the
//! projected centre of mass, h the centre of mass's height; [`crate::pose::RestingFace`]). The
//! kick cannot raise the centre of mass by more than v² / 2g, so every push on the face is clear
//! of its impact while the jaw is slower than the face's **kick speed**
//!
//! ```text
//! v* = √(2 g Δh)
//! ```
//!
//! and above it a push may tip the part. This is an energy estimate, not a bound: the jaw keeps
//! doing work while it pushes, and part of the kick goes into sliding and spin rather than into
//! the rise. It is checked against the rigid-body simulator ([`crate::simulation`]) over the
//! default plans of the bundled and real parts at several jaw speeds (issue 17, the note of stop
//! 39): the pushes it tips rest on faces whose kick speed is below the jaw's speed, with rare
//! exceptions just above it, and many pushes on such faces slide as the model says. It is the
//! least over the
//! face's edges, not the one ahead of the push: a slender stance pushed along its length tips
//! sideways (the jaw meets it at an angle before it turns flush, and the part turns under it).
//!
//! **Scale.** v* grows with the square root of the part's size, as every speed of rigid-body
//! motion under gravity does. Speeds here, like the device's jaw speed
//! ([`crate::device::Device::jaw_speed`]) and the simulator's, are in part diagonals per second
//! of the part scaled to a diagonal of 1 m ([`crate::device::SPEED_SCALE`]): a part of diagonal
//! D metres pushed at V m/s has the scaled speed V / √(D / 1 m).
//!
//! **Tolerances.** The barrier is the part's as drawn. A part within its physical tolerances
//! ([`crate::tolerance::PartTolerance`]: a surface within ε of the mesh, a centre of mass within
//! ρ of the computed one) has its centre of mass within s = ε + ρ of where the mesh has it
//! relative to each edge, as the stability band and the lift rule take them. The barrier over an
//! edge at distance d, f = √(d² + h²) − h, is a convex function of the centre of mass's position
//! (a distance to the edge's line less its height), with gradient (d / r, h / r − 1), r = √(d² +
//! h²), so over that ball it is at least
//!
//! ```text
//! f − s √(2 − 2h / r)
//! ```
//!
//! (a convex function lies above its tangent plane). The least of these over the face's edges
//! gives the face's kick speed at the tolerances ([`kick_speed_within`]); a plan whose verdict
//! (the jaw faster than the least kick speed, or not) differs between the two is **fragile**.
//!
//! Not covered: a squeeze's jaws closing on the part (they hold it between them), and the jaw's
//! impact on a part still rocking from its last landing (the simulator waits until it is still,
//! as a device must: a slender stance rocks for a long time).

use serde::Serialize;

use crate::device::{Device, GRAVITY, SPEED_SCALE};
use crate::hull::FaceId;
use crate::lift::each_push;
use crate::pose::{Landscape, RestingFace};
use crate::replay::{Command, Replay};

/// The kick speed of resting face `rf` of a part of diagonal `diagonal`, in scaled diagonals
/// per second (module doc): 0 where the centre of mass does not project inside the face.
pub fn kick_speed(rf: &RestingFace, diagonal: f64) -> f64 {
    speed_over(rf.barrier, diagonal)
}

/// The least kick speed of resting face `rf` of a part of diagonal `diagonal` over every centre
/// of mass within `slack` (part units) of where `rf` has it relative to each edge (module doc,
/// "Tolerances"), in scaled diagonals per second: at most [`kick_speed`], equal to it at a slack
/// of 0.
pub fn kick_speed_within(rf: &RestingFace, diagonal: f64, slack: f64) -> f64 {
    let h = rf.com_height;
    let barrier = rf
        .edge_distances
        .iter()
        .map(|&d| {
            if d <= 0.0 {
                return 0.0;
            }
            let r = d.hypot(h);
            // The barrier's gradient with respect to the centre of mass (module doc).
            let gradient = (2.0 - 2.0 * h / r).max(0.0).sqrt();
            r - h - slack * gradient
        })
        .fold(f64::INFINITY, f64::min);
    speed_over(barrier.min(rf.barrier), diagonal)
}

/// Whether a jaw driven at `jaw_speed` may tip over a part whose face has kick speed `kick`
/// (both in scaled diagonals per second): the one rule the plan's kick, its fragility and the
/// simulator's count of push topples share.
pub fn exceeds(jaw_speed: f64, kick: f64) -> bool {
    jaw_speed > kick
}

/// The kick speed over a barrier of `barrier` (part units) of a part of diagonal `diagonal`.
fn speed_over(barrier: f64, diagonal: f64) -> f64 {
    // The barrier of the part scaled to a diagonal of SPEED_SCALE metres, then that speed in
    // diagonals per second.
    let barrier = barrier.max(0.0) / diagonal * SPEED_SCALE;
    (2.0 * GRAVITY * barrier).sqrt() / SPEED_SCALE
}

/// The push of a plan with the smallest kick speed over every state it pushes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanKick {
    /// The smallest kick speed, scaled diagonals per second (module doc): a jaw driven faster may
    /// tip the part over in this push.
    pub speed: f64,
    /// The step (0: the initial push).
    pub step: usize,
    /// The face the part rests on when the jaw meets it.
    pub face: FaceId,
    /// The device's jaw speed it is compared with ([`Device::jaw_speed`]), scaled diagonals per
    /// second.
    pub jaw_speed: f64,
    /// Whether the device's jaw is faster: this push may tip the part.
    pub exceeded: bool,
    /// The least kick speed of the plan's pushes over every part within the physical tolerances
    /// (module doc, "Tolerances": the centre of mass anywhere within the part's surface tolerance
    /// plus its centre-of-mass uncertainty of where the mesh has it), scaled diagonals per
    /// second; at most `speed`, and possibly another push's.
    pub speed_at_tolerance: f64,
    /// Whether `exceeded` flips inside the tolerances: the jaw is slower than `speed` but faster
    /// than `speed_at_tolerance`, so the pushes are clear of their impact on the part as drawn
    /// and not on every part within its tolerances.
    pub fragile: bool,
}

/// The smallest kick speed over the pushes of `commands` (the initial push first) from every
/// state the initial push can leave, as the plan's verification starts. None for a plan without
/// a push that meets a part (a plan that cannot start).
pub fn plan_kick(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    device: &Device,
) -> Option<PlanKick> {
    let slack = land.part_tolerance().height();
    let mut least: Option<PlanKick> = None;
    let mut at_tolerance = f64::INFINITY;
    each_push(land, replay, commands, |_, step, before, after| {
        // The face the jaw meets: the initial push's starts are the poses it leaves, on the
        // faces it pushed.
        let face = before.map_or(after.face, |(pose, _)| pose.face);
        let rf = &land.faces[face.0];
        let speed = kick_speed(rf, land.hull.diagonal);
        at_tolerance = at_tolerance.min(kick_speed_within(rf, land.hull.diagonal, slack));
        if least.is_none_or(|k| speed < k.speed) {
            least = Some(PlanKick {
                speed,
                step,
                face,
                jaw_speed: device.jaw_speed,
                exceeded: exceeds(device.jaw_speed, speed),
                speed_at_tolerance: speed,
                fragile: false,
            });
        }
    });
    least.map(|k| PlanKick {
        speed_at_tolerance: at_tolerance,
        fragile: !k.exceeded && exceeds(device.jaw_speed, at_tolerance),
        ..k
    })
}
