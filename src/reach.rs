//! The jaw's reach: whether the device's jaw is wide enough for the push and squeeze functions
//! the model uses.
//!
//! The paper's push function (Mason's rule on the resting face, [`crate::planar`]) and the
//! squeeze function (Goldberg 1993) are those of a jaw without ends: it touches the part wherever
//! the part's footprint ([`crate::lift::jaw_footprint`], the resting face for the paper's jaw of
//! zero height) meets its line. A real jaw's face is W wide ([`Device::jaw_width`]). While every
//! point of the footprint it touches lies on its face, a finite jaw exerts the same contact forces
//! as the line, so the part moves as modelled. A point beyond its end is not pushed at all: the
//! jaw's corner then pushes the part's side, the part may turn the other way or slide off the
//! jaw, and the model does not describe that push (issue 17, item 5: "a jaw narrower than the
//! part pushes a vertex, not an edge").
//!
//! # The rule
//! The jaw meets the part centred on its centre of mass, as the simulator's jaw does
//! ([`crate::simulation`]). Every point of the footprint lies within its **radius** r (the largest
//! distance of the footprint's vertices from the projected centre of mass, the origin of the
//! face's table frame, [`crate::pose::RestingFace::polygon`]) of that centre in every turn of the
//! part about the vertical, so a jaw of width W ≥ 2r reaches every point it can touch when it
//! meets the part. [`plan_jaw_reach`] takes the largest radius over the faces the plan pushes or
//! squeezes the part on, from every start; a jaw narrower than twice that is **narrow**: the
//! plan's pushes may not be the model's.
//!
//! **Tolerances.** A part within its physical tolerances ([`crate::tolerance::PartTolerance`]: a
//! surface within ε of the mesh, a centre of mass within ρ of the computed one) has its
//! footprint's points within r + ε + ρ of its centre of mass, so a jaw between 2r and
//! 2(r + ε + ρ) wide reaches them on the part as drawn and not on every part within its
//! tolerances: the verdict is **fragile**.
//!
//! **Not covered.** The rule is sufficient as the jaw meets the part, not for the whole push: a
//! part turning against the jaw slides along it, and its centre of mass drifts sideways by an
//! amount that depends on how its weight is spread over the table (Peshkin and Sanderson 1988,
//! *The motion of a pushed, sliding workpiece*), which the rule does not bound. A jaw that is not
//! narrow is one the model applies to where each push starts; the simulator measures what drift
//! does. Nor does the rule model the pushes of a narrow jaw (a corner on the part's side): it
//! says where the model stops applying.

use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
use crate::lift::{each_step, jaw_footprint};
use crate::pose::Landscape;
use crate::replay::{Command, Replay};

/// Whether the device's jaw reaches every point of the part the plan's pushes and squeezes
/// touch in the model (module doc). Widths are relative to the part's diagonal, as the device's
/// [`Device::jaw_width`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JawReach {
    /// The device's jaw width.
    pub width: f64,
    /// The width the jaw needs: twice the largest footprint radius over the plan's pushes and
    /// squeezes from every start.
    pub needed: f64,
    /// The width it needs for every part within the physical tolerances: `needed` plus twice the
    /// surface tolerance and the centre-of-mass uncertainty.
    pub needed_at_tolerance: f64,
    /// The step of the push or squeeze with the largest radius (0: the initial push).
    pub step: usize,
    /// The face the part rests on in that step.
    pub face: FaceId,
    /// Whether the jaw is narrower than `needed`: it may miss points the model's push or
    /// squeeze function lets it touch.
    pub narrow: bool,
    /// Whether the jaw is at least `needed` wide but narrower than `needed_at_tolerance`.
    pub fragile: bool,
}

/// The radius of the footprint of resting face `face` under a jaw `jaw_height` high (part
/// units): the largest distance of its vertices from the projected centre of mass.
pub fn footprint_radius(land: &Landscape, face: FaceId, jaw_height: f64) -> f64 {
    jaw_footprint(land, face, jaw_height)
        .iter()
        .map(|p| p.coords.norm())
        .fold(0.0, f64::max)
}

/// The reach of `device`'s jaw over the pushes and squeezes of `commands` (the initial push
/// first) from every state the initial push can leave, as the plan's verification starts. None
/// for a plan that cannot start.
pub fn plan_jaw_reach(
    land: &Landscape,
    replay: &mut Replay,
    commands: &[Command],
    device: &Device,
) -> Option<JawReach> {
    let diagonal = land.hull.diagonal;
    let height = device.jaw_height_for(diagonal);
    let mut radii: Vec<Option<f64>> = vec![None; land.faces.len()];
    let mut widest: Option<(f64, usize, FaceId)> = None;
    each_step(land, replay, commands, |_, step, before, after| {
        if matches!(before, Some((_, Command::Tilt(_)))) {
            return;
        }
        // A push or squeeze leaves the part on the face it met it on.
        let face = after.face;
        let r = *radii[face.0].get_or_insert_with(|| footprint_radius(land, face, height));
        if widest.is_none_or(|(w, _, _)| r > w) {
            widest = Some((r, step, face));
        }
    });
    let slack = land.part_tolerance().height();
    widest.map(|(r, step, face)| {
        let needed = 2.0 * r / diagonal;
        let needed_at_tolerance = 2.0 * (r + slack) / diagonal;
        JawReach {
            width: device.jaw_width,
            needed,
            needed_at_tolerance,
            step,
            face,
            narrow: device.jaw_width < needed,
            fragile: device.jaw_width >= needed && device.jaw_width < needed_at_tolerance,
        }
    })
}
