//! A concrete pose of the part and one command of the device applied to it: the one replay of
//! the mechanics, used by the planner's verification, the margins' Monte Carlo check and the
//! paper's plan.
//!
//! A [`Pose`] is a stable face resting on the table, the direction the jaw pushes in (a polar
//! angle in the face's table frame, the convention of [`crate::planar`]) and the edge flush with
//! the jaw, if one is. A [`Command`] is what the device does: turn the jaw by α and push, turn the
//! gripper by α and squeeze, or tilt by θ about the edge along the jaw. [`Replay::step`] applies a
//! command through the primitives, never through a planner's tables:
//!
//! * **push** P(α): the part ends with edge `push(F).outcome(ψ + α)` flush ([`crate::planar`],
//!   Mason's rule; the paper's f_r, Eq. 1), unless the jaw lifts the part over its far edge on the
//!   device's table ([`crate::lift`]), which has no quasi-static outcome;
//! * **squeeze** S(α): the part turns to the nearest minimum of its diameter function, the jaw's
//!   footprint's where it reaches beyond the face ([`crate::lift::FaceSqueeze`]); a face whose
//!   diameter function is flat somewhere has undecided squeezes, and a squeeze whose jaws lift
//!   the part has no quasi-static outcome;
//! * **tilt** T(θ): the tilt rule of [`crate::tip::tilt`] for the device's tilt model and jaw
//!   convention (needs an edge along the jaw).
//!
//! A tie anywhere (a push on a breakpoint, a tilt at a transitional angle, a rolling that ends
//! marginal) is a [`StepFailure`], never guessed. The replay computes each face's push and
//! squeeze function and each (face, edge, θ)'s tilt outcome once, when first met.

use std::fmt;

use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
use crate::lift::{lift_frictions, lifts, FaceSqueeze, Footprint};
use crate::planar::{push_function, PushFunction};
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::pose::Stability;
use crate::tip::{tilt, TiltOutcome};
use crate::FastMap;

/// A concrete pose of the part relative to the jaw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// The stable face resting on the table.
    pub face: FaceId,
    /// The edge flush with the jaw, if one is (null: none).
    pub edge: Option<EdgeId>,
    /// The jaw's push direction, polar angle in the face's table frame, radians.
    pub jaw: f64,
}

/// One command of the device (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Turn the jaw by α (counter-clockwise seen from above) and push.
    Push(f64),
    /// Tilt by θ about the edge along the jaw, lifting the resting face, and release.
    Tilt(f64),
    /// Turn the gripper's reference jaw by α and squeeze.
    Squeeze(f64),
}

/// Why a command has no decided outcome from a pose.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The pose's face is not a stable face of this part (or its push function failed).
    NotStable {
        /// The face.
        face: FaceId,
    },
    /// The push leaves an edge flush against which the jaw lifts the part on the device's table
    /// (its lift friction is at most the table's, [`crate::lift`]).
    PushLifts {
        /// The face.
        face: FaceId,
        /// The edge flush with the jaw.
        edge: EdgeId,
        /// The edge's lift friction.
        friction: f64,
    },
    /// A push after the initial one stops against an edge of the jaw's footprint that no edge of
    /// the resting face lies along: undecided, as the rigid-body simulator finds such pushes
    /// rock or topple the part (`src/lift.rs`, "The footprint in the model").
    PushRolled {
        /// The face.
        face: FaceId,
        /// The jaw's direction at that footprint edge.
        jaw: f64,
    },
    /// The initial push stops against an edge of the jaw's footprint that no edge of the resting
    /// face lies along, and lifts the part there on the device's table.
    FootprintLifts {
        /// The face.
        face: FaceId,
        /// The jaw's direction at that footprint edge.
        jaw: f64,
        /// The lift friction there.
        friction: f64,
    },
    /// The push's jaw angle is on a breakpoint of the push function.
    PushTie {
        /// The face.
        face: FaceId,
        /// The jaw angle pushed at.
        jaw: f64,
    },
    /// The squeeze is undecided (on a maximum of the diameter function, or a degenerate face).
    SqueezeTie {
        /// The face.
        face: FaceId,
        /// The reference jaw angle.
        jaw: f64,
    },
    /// The squeeze ends with the gripper lifting the part (`crate::lift`, "Squeezes").
    SqueezeLifts {
        /// The face.
        face: FaceId,
        /// The reference jaw angle.
        jaw: f64,
    },
    /// A tilt from a pose with no edge along the jaw.
    NoJawEdge {
        /// The face.
        face: FaceId,
    },
    /// The tilt is at a transitional angle, or the rolling after it ends marginal.
    TiltTie {
        /// The face.
        face: FaceId,
        /// The edge along the jaw.
        edge: EdgeId,
        /// The tilt.
        theta: f64,
    },
}

impl fmt::Display for StepFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepFailure::NotStable { face } => write!(f, "face {} is not a stable face", face.0),
            StepFailure::PushLifts {
                face,
                edge,
                friction,
            } => write!(
                f,
                "the push with edge {edge} of face {} flush lifts the part (lift friction {friction:.3})",
                face.0
            ),
            StepFailure::PushTie { face, jaw } => write!(
                f,
                "the push at jaw angle {:.4}° on face {} is a tie",
                jaw.to_degrees(),
                face.0
            ),
            StepFailure::PushRolled { face, jaw } => write!(
                f,
                "the push stops the jaw at {:.4}° against the footprint on face {}, where no edge of the face lies along it",
                jaw.to_degrees(),
                face.0
            ),
            StepFailure::FootprintLifts {
                face,
                jaw,
                friction,
            } => write!(
                f,
                "the initial push that stops the jaw at {:.4}° against the footprint on face {} lifts the part (lift friction {friction:.3})",
                jaw.to_degrees(),
                face.0
            ),
            StepFailure::SqueezeTie { face, jaw } => write!(
                f,
                "the squeeze at jaw angle {:.4}° on face {} is undecided",
                jaw.to_degrees(),
                face.0
            ),
            StepFailure::SqueezeLifts { face, jaw } => write!(
                f,
                "the squeeze at jaw angle {:.4}° on face {} lifts the part between the jaws",
                jaw.to_degrees(),
                face.0
            ),
            StepFailure::NoJawEdge { face } => {
                write!(f, "a tilt on face {} with no edge along the jaw", face.0)
            }
            StepFailure::TiltTie { face, edge, theta } => write!(
                f,
                "the tilt by {:.4}° about edge {edge} of face {} is undecided",
                theta.to_degrees(),
                face.0
            ),
        }
    }
}

/// The replay of commands on one part (module doc).
pub struct Replay<'l, 'h> {
    land: &'l Landscape<'h>,
    device: Device,
    push: Vec<Option<Option<PushFunction>>>,
    footprint: Vec<Option<Option<Footprint>>>,
    lift: Vec<Option<Vec<Option<f64>>>>,
    squeeze: FastMap<usize, Option<FaceSqueeze>>,
    tilts: FastMap<(usize, usize, u64), TiltOutcome>,
}

impl<'l, 'h> Replay<'l, 'h> {
    /// A replay on the part of `land` with `device`'s tilt model and jaw convention.
    pub fn new(land: &'l Landscape<'h>, device: &Device) -> Self {
        Replay {
            land,
            device: *device,
            push: vec![None; land.faces.len()],
            footprint: vec![None; land.faces.len()],
            lift: vec![None; land.faces.len()],
            squeeze: FastMap::default(),
            tilts: FastMap::default(),
        }
    }

    /// The landscape replayed on.
    pub fn landscape(&self) -> &'l Landscape<'h> {
        self.land
    }

    /// The push function of `face`, when it is a face a real part may rest on
    /// ([`Landscape::may_rest_on`], the faces the plan model has states on) whose push function
    /// exists.
    pub fn push_function(&mut self, face: FaceId) -> Option<&PushFunction> {
        let land = self.land;
        let friction = self.device.friction_band();
        self.push[face.0]
            .get_or_insert_with(|| {
                let rf = &land.faces[face.0];
                land.may_rest_on(face)
                    .then(|| push_function(&rf.polygon, land.tolerances()).ok())
                    .flatten()
                    .map(|pf| pf.with_jaw_friction(friction))
            })
            .as_ref()
    }

    /// The squeezes of stable face `face` ([`FaceSqueeze::of`]; None when they are undecided),
    /// an error when it is not stable.
    pub fn squeeze(&mut self, face: FaceId) -> Result<Option<&FaceSqueeze>, StepFailure> {
        if !self.squeeze.contains_key(&face.0) {
            let push = self
                .push_function(face)
                .ok_or(StepFailure::NotStable { face })?
                .clone();
            self.footprint(face);
            let (land, device) = (self.land, self.device);
            let footprint = self.footprint[face.0].as_ref().and_then(Option::as_ref);
            let sq = FaceSqueeze::of(land, face, &device, &push, footprint);
            self.squeeze.insert(face.0, sq);
        }
        Ok(self.squeeze[&face.0].as_ref())
    }

    /// The jaw's footprint on `face` where it reaches beyond the resting face
    /// ([`Footprint::of`]).
    pub fn footprint(&mut self, face: FaceId) -> Option<&Footprint> {
        let (land, device) = (self.land, self.device);
        self.footprint[face.0]
            .get_or_insert_with(|| Footprint::of(land, face, &device))
            .as_ref()
    }

    /// The lift friction of each edge of `face` for the device's jaw height ([`crate::lift`]).
    pub fn lift_frictions(&mut self, face: FaceId) -> &[Option<f64>] {
        let (land, height) = (
            self.land,
            self.device.jaw_height_for(self.land.hull.diagonal),
        );
        self.lift[face.0].get_or_insert_with(|| lift_frictions(land, face, height, 0.0))
    }

    /// Whether a push that left `edge` of `face` flush slid the part there: an error when the jaw
    /// lifts it instead on the device's table ([`crate::lift::lifts`]).
    pub fn push_slides(&mut self, face: FaceId, edge: EdgeId) -> Result<(), StepFailure> {
        let device = self.device;
        match self.lift_frictions(face)[edge.0] {
            Some(friction) if lifts(Some(friction), &device) => Err(StepFailure::PushLifts {
                face,
                edge,
                friction,
            }),
            _ => Ok(()),
        }
    }

    /// Every pose the initial push can leave on `face`: the starts of its footprint's stable edges
    /// where the jaw's footprint reaches beyond the face ([`Footprint::starts`]), each stable
    /// edge of its push function flush otherwise. None when the face (or its footprint) has no
    /// push function.
    pub fn starts_on(&mut self, face: FaceId) -> Option<Vec<Pose>> {
        let pf = self.push_function(face)?.clone();
        let starts = match self.footprint(face) {
            Some(fp) => fp.starts(&pf)?,
            None => pf
                .stable_edges
                .iter()
                .map(|&e| (pf.flush_jaw_angle(e), Some(EdgeId(e))))
                .collect(),
        };
        Some(
            starts
                .into_iter()
                .map(|(jaw, edge)| Pose { face, jaw, edge })
                .collect(),
        )
    }

    /// Every pose the initial push can leave ([`starts_on`](Self::starts_on) each stable face,
    /// in face order); None when some stable face has no push function. These are the starts of
    /// one executed part; a plan also starts from the faces a real part may rest on but for its
    /// nominal centre of mass and surface ([`Landscape::may_rest_on`]), which its verification
    /// takes from the plan model.
    pub fn starts(&mut self) -> Option<Vec<Pose>> {
        let land = self.land;
        let stable: Vec<FaceId> = land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
            .map(|f| f.face)
            .collect();
        let mut out = Vec::new();
        for face in stable {
            out.extend(self.starts_on(face)?);
        }
        Some(out)
    }

    /// The pose the initial push leaves on `face` when the jaw moves along `jaw` (the face's
    /// table frame), as [`step`](Self::step) ends a push but without its checks; None when
    /// undecided or the face has no push function.
    pub fn initial_push(&mut self, face: FaceId, jaw: f64) -> Option<Pose> {
        self.push_end(face, jaw).ok().flatten()
    }

    /// Where a push with the jaw moving along `jaw` (the face's table frame) leaves the part on
    /// `face`: by the footprint's push function where the footprint reaches beyond the face
    /// ([`Footprint::push_ends`]), by the face's otherwise; None when undecided, an error when the
    /// face has no push function. Borrows the cached functions rather than cloning them: every
    /// replayed push comes here.
    fn push_end(&mut self, face: FaceId, jaw: f64) -> Result<Option<Pose>, StepFailure> {
        if self.push_function(face).is_none() {
            return Err(StepFailure::NotStable { face });
        }
        self.footprint(face);
        let pf = self.push[face.0].as_ref().and_then(Option::as_ref);
        let pf = pf.expect("computed above");
        let end = match self.footprint[face.0].as_ref().and_then(Option::as_ref) {
            Some(fp) => fp.push_ends(pf, jaw),
            None => pf
                .outcome(jaw)
                .edge()
                .map(|e| (pf.flush_jaw_angle(e), Some(EdgeId(e)))),
        };
        Ok(end.map(|(jaw, edge)| Pose { face, jaw, edge }))
    }

    /// Every pose the initial push can leave ([`starts`](Self::starts)). An error when some
    /// stable face's push function, or its footprint's, fails (the part cannot be modelled:
    /// [`StepFailure::NotStable`], naming the first such face) or when the initial push lifts the
    /// part into one of them ([`StepFailure::PushLifts`]).
    pub fn initial_poses(&mut self) -> Result<Vec<Pose>, StepFailure> {
        let Some(poses) = self.starts() else {
            let land = self.land;
            let face = land
                .faces
                .iter()
                .filter(|f| f.stability == Stability::Stable)
                .map(|f| f.face)
                .find(|&f| self.starts_on(f).is_none())
                .expect("a stable face without starts");
            return Err(StepFailure::NotStable { face });
        };
        for p in &poses {
            self.slid_to(p)?;
        }
        Ok(poses)
    }

    /// Whether the push that left `pose` slid the part there: [`push_slides`](Self::push_slides)
    /// for a pose with an edge flush, the footprint's lift for one without (a start of the
    /// initial push).
    pub fn slid_to(&mut self, start: &Pose) -> Result<(), StepFailure> {
        let face = start.face;
        match start.edge {
            Some(edge) => self.push_slides(face, edge),
            None => {
                let (land, device) = (self.land, self.device);
                let friction = self
                    .footprint(face)
                    .and_then(|fp| fp.lift_at(&land.faces[face.0], start.jaw, 0.0));
                match friction {
                    Some(friction) if lifts(Some(friction), &device) => {
                        Err(StepFailure::FootprintLifts {
                            face,
                            jaw: start.jaw,
                            friction,
                        })
                    }
                    _ => Ok(()),
                }
            }
        }
    }

    /// The pose after `command` from `pose` (module doc).
    pub fn step(&mut self, pose: Pose, command: Command) -> Result<Pose, StepFailure> {
        let face = pose.face;
        match command {
            Command::Push(alpha) => {
                let jaw = pose.jaw + alpha;
                let end = self
                    .push_end(face, jaw)?
                    .ok_or(StepFailure::PushTie { face, jaw })?;
                if end.edge.is_none() {
                    return Err(StepFailure::PushRolled { face, jaw: end.jaw });
                }
                self.slid_to(&end)?;
                Ok(end)
            }
            Command::Squeeze(alpha) => {
                let jaw = pose.jaw + alpha;
                let (_, end) = self
                    .squeeze(face)?
                    .ok_or(StepFailure::SqueezeTie { face, jaw })?
                    .end(jaw)
                    .ok_or(StepFailure::SqueezeTie { face, jaw })?;
                let end = end.ok_or(StepFailure::SqueezeLifts { face, jaw })?;
                Ok(Pose {
                    face,
                    jaw: end.jaw,
                    edge: end.edge,
                })
            }
            Command::Tilt(theta) => {
                let edge = pose.edge.ok_or(StepFailure::NoJawEdge { face })?;
                let (land, device) = (self.land, self.device);
                let out = self
                    .tilts
                    .entry((face.0, edge.0, theta.to_bits()))
                    .or_insert_with(|| tilt(land, face, edge, theta, &device))
                    .clone();
                let tie = StepFailure::TiltTie { face, edge, theta };
                let landing = out.landing().ok_or(tie.clone())?;
                let (Some(to), Some(jaw)) = (landing.face, landing.jaw) else {
                    return Err(tie);
                };
                // A pose with an edge along the jaw has that edge's flush angle, as the initial
                // and pushed poses do.
                let jaw = match landing.edge {
                    Some(e) => match self.push_function(to) {
                        Some(pf) => pf.flush_jaw_angle(e.0),
                        None => return Err(StepFailure::NotStable { face: to }),
                    },
                    None => jaw,
                };
                if self.push_function(to).is_none() {
                    return Err(StepFailure::NotStable { face: to });
                }
                Ok(Pose {
                    face: to,
                    jaw,
                    edge: landing.edge,
                })
            }
        }
    }

    /// The pose after every command of `commands` in turn from `pose`.
    pub fn run(&mut self, pose: Pose, commands: &[Command]) -> Result<Pose, StepFailure> {
        commands.iter().try_fold(pose, |p, &c| self.step(p, c))
    }

    /// [`step`](Self::step) with the landings of `turn` turned: after a tilt the jaw's angle in
    /// the landing face's frame is off by the turns of every tilt since the last push or squeeze
    /// ([`LandingTurn`]). The edge along the jaw stays the landing's: a tilt turns the part about
    /// it. `turn` must have seen the commands before this one, as every pose it is used for has.
    pub fn step_turned(
        &mut self,
        pose: Pose,
        command: Command,
        turn: LandingTurn,
    ) -> Result<Pose, StepFailure> {
        let mut next = self.step(pose, command)?;
        next.jaw = crate::planar::wrap_tau(next.jaw + turn.after(command).so_far);
        Ok(next)
    }

    /// [`run`](Self::run) with every landing after a tilt turned by `per_landing` about the
    /// vertical ([`LandingTurn`]).
    pub fn run_released(
        &mut self,
        pose: Pose,
        commands: &[Command],
        per_landing: f64,
    ) -> Result<Pose, StepFailure> {
        let mut turn = LandingTurn::new(per_landing);
        commands.iter().try_fold(pose, |p, &c| {
            let next = self.step_turned(p, c, turn)?;
            turn = turn.after(c);
            Ok(next)
        })
    }
}

/// How far the landings after tilts have turned the part about the vertical since the last push
/// or squeeze, which square it again ([`crate::device::Device::release_yaw`]): each landing by
/// `per_landing` (counter-clockwise seen from above, radians), the turns of tilts in a row adding
/// up. Every pose of a belief has seen the same commands, so one turn serves them all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingTurn {
    per_landing: f64,
    /// The turn so far, radians.
    pub so_far: f64,
}

impl LandingTurn {
    /// No landing yet, each to come turned by `per_landing`.
    pub fn new(per_landing: f64) -> Self {
        LandingTurn {
            per_landing,
            so_far: 0.0,
        }
    }

    /// The turns per landing a check replays besides the model's own landings: the whole
    /// `release_yaw` one way and the other (the turns of tilts in a row add up, so these are the
    /// extremes); none without a release yaw.
    pub fn extremes(release_yaw: f64) -> Vec<f64> {
        if release_yaw > 0.0 {
            vec![release_yaw, -release_yaw]
        } else {
            Vec::new()
        }
    }

    /// The turn after `command`: one landing more after a tilt, none after a push or squeeze.
    pub fn after(self, command: Command) -> Self {
        let so_far = match command {
            Command::Tilt(_) => self.so_far + self.per_landing,
            Command::Push(_) | Command::Squeeze(_) => 0.0,
        };
        LandingTurn { so_far, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::box_hull;
    use crate::Tolerances;
    use nalgebra::Point3;

    #[test]
    fn a_box_is_pushed_flush_and_tilted_onto_its_neighbour_with_one_jaw() {
        let h = box_hull(1.0, 2.0, 3.0);
        let land = Landscape::new(&h, Point3::new(0.5, 1.0, 1.5), &Tolerances::default());
        let device = Device::default();
        let mut r = Replay::new(&land, &device);
        let starts = r.initial_poses().unwrap();
        assert_eq!(starts.len(), 24);
        for p in starts {
            // A push straight on keeps the flush edge.
            let q = r.step(p, Command::Push(0.0)).unwrap();
            assert_eq!(q, p);
            // A tilt far below every transitional angle of a box (≥ 18.4°) falls back.
            assert_eq!(r.step(p, Command::Tilt(0.1)).unwrap(), p);
            // A tilt of 80° tips every pose of the 1 × 2 × 3 box (transitional angles ≤ 71.6°)
            // onto the face across its jaw edge; the jaw keeps its direction, so the box's edge
            // opposite the pivot is flush with it.
            let t = r.step(p, Command::Tilt(80f64.to_radians())).unwrap();
            let rf = &land.faces[p.face.0];
            assert_eq!(t.face, rf.across(p.edge.unwrap()));
            assert!(t.edge.is_some());
        }
        let p = r.initial_poses().unwrap()[0];
        let rolled = Pose { edge: None, ..p };
        assert_eq!(
            r.step(rolled, Command::Tilt(0.5)),
            Err(StepFailure::NoJawEdge { face: p.face })
        );
    }
}
