//! A plan executed in the simulator: the part dropped in a random orientation, then every step of
//! the plan done by a flat jaw and a tilt (issue "physics in the loop", item 3).
//!
//! **The device.** The jaw is a kinematic box whose face is a vertical plane of
//! [`JawSettings::height`] above the table: it starts clear of the part, is driven slowly along
//! its push direction until the part has stopped turning against it (or a largest travel is
//! reached), slows to a stop, backs off and is removed, and the part settles. A push command
//! P(α) turns the jaw by α counter-clockwise seen from above before it drives; the first jaw
//! direction is along the world's x axis (the drop's orientation is uniformly random, so no
//! direction is special). A tilt T(θ) turns the part by θ about the horizontal axis through the
//! edge flush with the jaw, lifting its resting face, keeping its lowest point on the table (the
//! rolling tilt of [`crate::tip`]: the device turns the part, whatever facet meets the table on
//! the way), and releases it at rest; after it, the jaw keeps its direction or turns by π, as the
//! device's convention says ([`crate::device::JawAfterTilt`]). A squeeze S(α) turns a
//! parallel-jaw gripper by α as a push turns the jaw, with its reference jaw where the jaw was,
//! and closes both jaws on the part until it is held (`World::squeeze`); the part settles after
//! the gripper opens.
//!
//! **Errors.** Each commanded angle is perturbed by an error drawn uniformly within ±
//! [`ExecuteSettings::noise_angle`], and the part's centre of mass by one drawn uniformly in a
//! ball of radius [`ExecuteSettings::noise_com`] (relative to the diagonal) for the whole trial.
//!
//! **Success and failure.** A trial succeeds when the part ends on the plan's final face with
//! the plan's edge flush with the jaw (or on an image of them under the part's symmetry group
//! when the goal is up to symmetry). After every step the simulated pose is compared with what
//! the quasi-static replay ([`crate::replay`]) predicts for that step from the simulated pose
//! before it, so a failed trial names the step where it left the predicted state and how.
//!
//! **Topples against the impact rule.** A push the quasi-static model says slides the part may
//! tip it over all the same when the jaw meets it faster than the kick speed of the face it
//! rests on ([`crate::impact`]); the plan's `kick` warns of that. [`PushTopples`] sorts the
//! trials a push toppled by that rule, so that a topple on a face the rule calls clear (a miss
//! of the rule, or another cause) is told apart from the impact the model warns of.

use nalgebra::{Rotation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rapier3d_f64::math::{Pose as RapierPose, Rotation, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, InteractionGroups, InteractionTestMode, LockedAxes,
    RigidBodyBuilder, RigidBodyHandle,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::drop::{trial_rng, uniform_rotation, DropSettings, Share};
use super::{
    PhysicsSettings, Settled, SimPart, SimulationError, Until, World, GRAVITY, GRIPPER, PART,
};
use crate::device::{Device, JawAfterTilt};
use crate::hull::FaceId;
use crate::impact::{exceeds, kick_speed};
use crate::part::Part;
use crate::planar::{wrap_pi, wrap_tau};
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::replay::{Command, Pose, Replay};

/// The simulated jaw. Lengths in part diagonals, speeds in diagonals per second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JawSettings {
    /// Height of the jaw's face above the table: it touches the part's points below it.
    pub height: f64,
    /// Width of the jaw's face.
    pub width: f64,
    /// Coulomb friction between jaw and part (the device's jaw friction by default).
    pub friction: f64,
    /// Speed the jaw is driven at.
    pub speed: f64,
    /// Largest travel of the jaw after it first reaches the part.
    pub travel: f64,
    /// The force a squeezing gripper's jaws press with, in the part's weights.
    pub grip: f64,
}

impl JawSettings {
    /// The jaw of `device`: its height, width, friction and speed (a jaw of zero height, the
    /// paper's, is simulated [`LOWEST_JAW`] high: a simulated jaw needs a face to push with),
    /// driven for at most two diagonals; a gripper presses with [`DEFAULT_GRIP`].
    pub fn for_device(device: &Device) -> Self {
        JawSettings {
            height: device.jaw_height.max(LOWEST_JAW),
            width: device.jaw_width,
            friction: device.jaw_friction,
            speed: device.jaw_speed,
            travel: 2.0,
            grip: DEFAULT_GRIP,
        }
    }
}

/// The default grip force of a squeezing gripper, in the part's weights: a small parallel
/// gripper presses with tens to hundreds of newtons on parts of tenths of a kilogram to a few
/// kilograms. The squeeze function assumes a grip strong enough to turn the part against the
/// table's friction; near a maximum of the diameter function the turning moment is small, so a
/// weaker grip stalls there.
pub const DEFAULT_GRIP: f64 = 20.0;

/// The height of the simulated jaw of a device whose jaw has zero height, in diagonals: a face
/// not well above rapier's contact tolerances (about a millimetre at the simulated scale of a 1 m
/// diagonal) would not hold the part.
pub const LOWEST_JAW: f64 = 0.005;

/// How a plan is executed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExecuteSettings {
    /// Trials.
    pub trials: usize,
    /// Seed: trial i draws its drop and errors from stream i.
    pub seed: u64,
    /// Each commanded angle is off by an error uniform within ± this, radians.
    pub noise_angle: f64,
    /// The centre of mass is off by an offset uniform in a ball of this radius, relative to the
    /// diagonal.
    pub noise_com: f64,
    /// The jaw.
    pub jaw: JawSettings,
    /// How the part is dropped before the plan starts (its `trials` and `seed` are not used).
    pub drop: DropSettings,
}

impl ExecuteSettings {
    /// The executions of `analyze --simulate N` and `batch --simulate N` (and the Python
    /// package's `simulate=N`): `trials` trials from seed 1, every commanded angle off by an error
    /// uniform within the device's accuracy (the smaller of jaw and tilt), the device's jaw, the
    /// default drops.
    pub fn for_device(trials: usize, device: &Device) -> Self {
        ExecuteSettings {
            trials,
            seed: 1,
            noise_angle: device.jaw_accuracy.min(device.tilt_accuracy),
            noise_com: 0.0,
            jaw: JawSettings::for_device(device),
            drop: DropSettings::default(),
        }
    }
}

/// Why a simulated trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The part ended on another face than the plan's.
    WrongFace,
    /// On the plan's face, with another edge (or none) flush with the jaw.
    WrongEdge,
    /// A push turned the part onto another face.
    ToppledDuringPush,
    /// The part left the jaw's face sideways during a push.
    SlidOffJaw,
    /// The part was not at rest within the time limit (after the drop or a step).
    NeverAtRest,
    /// A squeeze turned the part onto another face (the gripper lifted or tipped it).
    ToppledDuringSqueeze,
}

/// How the simulated pose after a step differs from the quasi-static prediction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Divergence {
    /// Step index (0: the initial push).
    pub step: usize,
    /// The predicted face and edge (null: the model has no decided outcome from the simulated
    /// pose before the step, a tie or a face it does not call stable).
    pub predicted: Option<(FaceId, Option<EdgeId>)>,
    /// The simulated face and flush edge.
    pub simulated: (FaceId, Option<EdgeId>),
    /// The simulated pose before the step: its face, and the jaw's push direction as the step
    /// commanded it (after a push's turn, error included), polar angle in that face's table frame.
    pub before: (FaceId, f64),
}

/// One step of a trial: the quasi-static prediction from the simulated pose before it, next to
/// the simulated outcome (issue "physics in the loop", "compare and learn").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepComparison {
    /// The prediction (null: the model has no decided outcome from that pose).
    pub predicted: Option<Pose>,
    /// The simulated pose after the step.
    pub simulated: Pose,
    /// Whether they agree ([`agrees`]).
    pub agrees: bool,
}

/// Whether a simulated pose is the predicted one: the same face, and the same flush edge where the
/// prediction has one. A landing the model predicts with no edge flush (a tilt that rolled the
/// part) is told by the jaw's direction: the replay predicts it for the tilt as executed, and the
/// part may land turned from it by the device's release yaw. The simulator may find an edge
/// within its flush tolerance there, or none where the jaw has turned further.
pub fn agrees(predicted: &Pose, simulated: &Pose, device: &Device) -> bool {
    if predicted.face != simulated.face {
        return false;
    }
    match predicted.edge {
        Some(e) => simulated.edge == Some(e),
        None => wrap_pi(simulated.jaw - predicted.jaw).abs() <= device.release_yaw,
    }
}

/// One simulated execution of the plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialOutcome {
    /// Trial index.
    pub trial: usize,
    /// Whether it ended in the plan's final pose.
    pub success: bool,
    /// Why not.
    pub failure: Option<FailureKind>,
    /// The step at which a push or squeeze toppled the part, it slid off or was never at rest.
    pub failed_step: Option<usize>,
    /// For a trial a push or squeeze toppled: the face the part rested on when that step began.
    pub toppled_from: Option<FaceId>,
    /// The first step whose simulated outcome differs from the quasi-static prediction.
    pub diverged: Option<Divergence>,
    /// The face and flush edge it ended on (null when it was never at rest).
    pub ended: Option<(FaceId, Option<EdgeId>)>,
    /// The largest sideways offset of the centre of mass from the jaw's centre line in its
    /// pushes and squeezes, diagonals: each jaw meets the part centred on it, so this is how far
    /// the part drifted along the jaw ([`crate::reach`] does not bound it).
    pub drift: f64,
    /// Every step that ended in a pose, prediction next to outcome (a step that slid the part off
    /// the jaw or never came to rest has none).
    pub steps: Vec<StepComparison>,
}

/// The simulated plan: success rate, failure modes, where the model and the dynamics part.
#[derive(Debug, Clone, Serialize)]
pub struct PlanSimulation {
    /// The physics.
    pub physics: PhysicsSettings,
    /// The execution settings.
    pub settings: ExecuteSettings,
    /// Trials run.
    pub trials: usize,
    /// Trials ending in the plan's final pose, with the 95 % Wilson interval.
    pub success: Share,
    /// Failed trials by cause, most frequent first.
    pub failures: Vec<(FailureKind, usize)>,
    /// Per step: the trials whose first divergence from the quasi-static prediction is there.
    pub diverged_at_step: Vec<usize>,
    /// The trials a push toppled, by the impact rule (module doc).
    pub push_topples: PushTopples,
    /// How far the part drifted along the jaw in the trials' pushes and squeezes.
    pub drift: Drift,
    /// Every failed trial (and its first divergence).
    pub failed_trials: Vec<TrialOutcome>,
}

/// How far the part drifted along the jaw: each trial's largest sideways offset of the centre of
/// mass from the jaw's centre line in its pushes and squeezes ([`TrialOutcome::drift`]), over the
/// trials, diagonals. The model's reach ([`crate::reach`]) holds throughout the pushes for a jaw at
/// least `plan.jaw_reach.needed` plus twice this wide.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Drift {
    /// The median over the trials.
    pub median: f64,
    /// The largest.
    pub max: f64,
    /// The trial with the largest.
    pub trial: usize,
}

impl Drift {
    /// The drift of `outcomes` (zeros for none).
    fn of(outcomes: &[TrialOutcome]) -> Self {
        let mut d: Vec<f64> = outcomes.iter().map(|o| o.drift).collect();
        d.sort_by(f64::total_cmp);
        let median = match d.len() {
            0 => 0.0,
            n if n % 2 == 1 => d[n / 2],
            n => (d[n / 2 - 1] + d[n / 2]) / 2.0,
        };
        let (trial, max) = outcomes
            .iter()
            .map(|o| (o.trial, o.drift))
            .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
        Drift { median, max, trial }
    }
}

/// The trials a push toppled, against the model's impact rule ([`crate::impact`]): whether the
/// face the part rested on when the push began has a kick speed (of the part as the model has
/// it) below the speed the simulated jaw was driven at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PushTopples {
    /// Trials a push toppled ([`FailureKind::ToppledDuringPush`]).
    pub trials: usize,
    /// Of those, the trials whose push began on a face whose kick speed is below the jaw's
    /// speed: the impact the model warns of (`plan.kick`).
    pub kick_exceeded: usize,
    /// The others by face, most trials first: pushes on faces the rule calls clear of their
    /// impact that tipped the part all the same (a miss of the rule, or another cause).
    pub clear: Vec<ClearTopple>,
}

/// Trials a push toppled from one face whose kick speed is above the jaw's speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClearTopple {
    /// The face the part rested on when the push began.
    pub face: FaceId,
    /// Its kick speed, scaled diagonals per second ([`crate::impact::kick_speed`]).
    pub kick_speed: f64,
    /// Trials.
    pub trials: usize,
}

impl PushTopples {
    /// Sorts the push topples of `outcomes` by the kick speeds of `land`'s faces against a jaw
    /// driven at `jaw_speed` (scaled diagonals per second).
    fn of(outcomes: &[TrialOutcome], land: &Landscape, jaw_speed: f64) -> PushTopples {
        let mut topples = PushTopples {
            trials: 0,
            kick_exceeded: 0,
            clear: Vec::new(),
        };
        let faces = outcomes
            .iter()
            .filter(|o| o.failure == Some(FailureKind::ToppledDuringPush))
            .filter_map(|o| o.toppled_from);
        for face in faces {
            topples.trials += 1;
            let speed = kick_speed(&land.faces[face.0], land.hull.diagonal);
            if exceeds(jaw_speed, speed) {
                topples.kick_exceeded += 1;
            } else {
                match topples.clear.iter_mut().find(|c| c.face == face) {
                    Some(c) => c.trials += 1,
                    None => topples.clear.push(ClearTopple {
                        face,
                        kick_speed: speed,
                        trials: 1,
                    }),
                }
            }
        }
        topples
            .clear
            .sort_by_key(|c| (std::cmp::Reverse(c.trials), c.face));
        topples
    }
}

/// Executes `commands` (the plan, initial push first) `settings.trials` times; `goal` says
/// whether a final face and flush edge are the plan's claim.
#[allow(clippy::too_many_arguments)]
pub fn simulate_plan(
    part: &Part,
    land: &Landscape,
    device: &Device,
    commands: &[Command],
    goal: &(dyn Fn(FaceId, EdgeId) -> bool + Sync),
    physics: &PhysicsSettings,
    settings: &ExecuteSettings,
) -> Result<PlanSimulation, SimulationError> {
    physics.validate()?;
    settings.drop.validate()?;
    if settings.trials == 0 {
        return Err(SimulationError::Settings("at least one trial".into()));
    }
    for (what, v) in [
        ("angle noise", settings.noise_angle),
        ("centre-of-mass noise", settings.noise_com),
        ("jaw friction", settings.jaw.friction),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimulationError::Settings(format!(
                "{what} {v} out of range"
            )));
        }
    }
    for (what, v) in [
        ("jaw height", settings.jaw.height),
        ("jaw width", settings.jaw.width),
        ("jaw speed", settings.jaw.speed),
        ("jaw travel", settings.jaw.travel),
        ("grip force", settings.jaw.grip),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(SimulationError::Settings(format!(
                "{what} {v} out of range"
            )));
        }
    }
    let nominal = SimPart::new(part, part.mass.center_of_mass)?;
    let outcomes: Vec<Result<TrialOutcome, SimulationError>> = (0..settings.trials)
        .into_par_iter()
        .map(|t| {
            let mut rng = trial_rng(settings.seed, t);
            let rotation = uniform_rotation(&mut rng);
            let sim = if settings.noise_com > 0.0 {
                let offset = ball(&mut rng) * settings.noise_com * part.hull.diagonal;
                SimPart::new(part, part.mass.center_of_mass + offset)?
            } else {
                nominal.clone()
            };
            let errors: Vec<f64> = commands
                .iter()
                .map(|_| rng.random_range(-1.0..=1.0) * settings.noise_angle)
                .collect();
            Ok(trial(
                &sim, land, device, commands, &errors, goal, physics, settings, rotation, t,
            ))
        })
        .collect();
    let outcomes: Vec<TrialOutcome> = outcomes.into_iter().collect::<Result<_, _>>()?;
    let successes = outcomes.iter().filter(|o| o.success).count();
    let mut failures: Vec<(FailureKind, usize)> = Vec::new();
    for kind in outcomes.iter().filter_map(|o| o.failure) {
        match failures.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => failures.push((kind, 1)),
        }
    }
    failures.sort_by_key(|f| std::cmp::Reverse(f.1));
    let mut diverged_at_step = vec![0; commands.len()];
    for d in outcomes.iter().filter_map(|o| o.diverged) {
        diverged_at_step[d.step] += 1;
    }
    Ok(PlanSimulation {
        physics: *physics,
        settings: *settings,
        trials: outcomes.len(),
        success: Share::new(successes, outcomes.len()),
        failures,
        diverged_at_step,
        push_topples: PushTopples::of(&outcomes, land, settings.jaw.speed),
        drift: Drift::of(&outcomes),
        failed_trials: outcomes.into_iter().filter(|o| !o.success).collect(),
    })
}

/// A point uniform in the unit ball.
fn ball(rng: &mut impl Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0));
        if v.norm_squared() <= 1.0 {
            return v;
        }
    }
}

/// Depth of a simulated jaw's box behind its face, diagonals.
const THICKNESS: f64 = 0.1;

/// How far from the part a simulated jaw starts, diagonals.
const GAP: f64 = 0.02;

/// A jaw's collider: a box [`THICKNESS`] deep behind its face, of the jaw's friction, without
/// bounce.
fn jaw_collider(settings: &JawSettings) -> ColliderBuilder {
    ColliderBuilder::cuboid(THICKNESS / 2.0, settings.width / 2.0, settings.height / 2.0)
        .friction(settings.friction)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(0.0)
        .restitution_combine_rule(CoefficientCombineRule::Min)
}

/// The pose of a jaw whose push direction is world polar angle `jaw`, at a centre.
fn jaw_pose(jaw: f64) -> impl Fn(Vector3<f64>) -> RapierPose {
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), jaw);
    let rot = Rotation::from_xyzw(q.i, q.j, q.k, q.w);
    move |c: Vector3<f64>| RapierPose::from_parts(Vector::new(c.x, c.y, c.z), rot)
}

/// Where a jaw moves: along `u` (horizontal), centred across it on the part's centre of mass.
struct JawLine {
    /// The push direction.
    u: Vector3<f64>,
    /// Along the jaw's face, horizontal.
    side: Vector3<f64>,
    /// The centre of mass along `side`.
    lateral: f64,
    /// The jaw's height.
    height: f64,
}

impl JawLine {
    /// The centre of a jaw's box whose face is at `front` along `u`, facing `u` (`facing` 1) or
    /// −u (−1): the box lies [`THICKNESS`] behind its face.
    fn centre(&self, front: f64, facing: f64) -> Vector3<f64> {
        self.u * (front - facing * THICKNESS / 2.0)
            + self.side * self.lateral
            + Vector3::z() * (self.height / 2.0)
    }
}

/// Largest angle between an edge's outward normal and the direction towards the jaw for the
/// edge to count as the one along the jaw, radians. A part that tips lands with the edge next to
/// its pivot parallel to the jaw only up to the yaw its landing gives it (a few degrees), which
/// the next push takes out; a push ends with the edge flush to well within this.
pub const FLUSH_TOLERANCE: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The edge of `pose`'s face whose flush jaw angle is nearest to its jaw.
fn nearest_edge(replay: &mut Replay, pose: Pose) -> EdgeId {
    let Some(pf) = replay.push_function(pose.face) else {
        return EdgeId(0);
    };
    let off = |e: usize| wrap_pi(pose.jaw - pf.flush_jaw_angle(e)).abs();
    EdgeId(
        (0..pf.normals.len())
            .min_by(|&a, &b| off(a).total_cmp(&off(b)))
            .unwrap_or(0),
    )
}

#[allow(clippy::too_many_arguments)]
fn trial(
    sim: &SimPart,
    land: &Landscape,
    device: &Device,
    commands: &[Command],
    errors: &[f64],
    goal: &(dyn Fn(FaceId, EdgeId) -> bool + Sync),
    physics: &PhysicsSettings,
    settings: &ExecuteSettings,
    rotation: UnitQuaternion<f64>,
    t: usize,
) -> TrialOutcome {
    let mut outcome = TrialOutcome {
        trial: t,
        success: false,
        failure: None,
        failed_step: None,
        toppled_from: None,
        diverged: None,
        ended: None,
        drift: 0.0,
        steps: Vec::with_capacity(commands.len()),
    };
    let mut world = World::new(sim, physics, rotation, settings.drop.height);
    if let Settled::NeverAtRest { .. } = world.settle(sim, physics, Until::Still) {
        outcome.failure = Some(FailureKind::NeverAtRest);
        return outcome;
    }
    let mut replay = Replay::new(land, device);
    let mut jaw = 0.0_f64;
    for (i, (&command, &error)) in commands.iter().zip(errors).enumerate() {
        let before = world.pose_against(sim, land, &mut replay, jaw);
        let executed = match command {
            Command::Push(a) => Command::Push(a + error),
            Command::Tilt(th) => Command::Tilt(th + error),
            Command::Squeeze(a) => Command::Squeeze(a + error),
        };
        let predicted = replay.step(before, executed).ok();
        let step = match executed {
            Command::Push(a) => {
                jaw += a;
                world.push(sim, physics, &settings.jaw, jaw, &mut outcome.drift)
            }
            Command::Tilt(th) => {
                // The model tilts only about an edge along the jaw; without one flush the device
                // still turns the part about the edge nearest to flush (and the step diverges).
                let edge = before
                    .edge
                    .unwrap_or_else(|| nearest_edge(&mut replay, before));
                let r = world.tilt(sim, land, physics, before, edge, th);
                if device.jaw_after_tilt == JawAfterTilt::FarSide {
                    jaw += std::f64::consts::PI;
                }
                r
            }
            Command::Squeeze(a) => {
                jaw += a;
                world.squeeze(sim, physics, &settings.jaw, jaw, &mut outcome.drift)
            }
        };
        if let Err(kind) = step {
            outcome.failure = Some(kind);
            outcome.failed_step = Some(i);
            return outcome;
        }
        let after = world.pose_against(sim, land, &mut replay, jaw);
        let simulated = (after.face, after.edge);
        let agree = predicted.is_some_and(|p| agrees(&p, &after, device));
        outcome.steps.push(StepComparison {
            predicted,
            simulated: after,
            agrees: agree,
        });
        if outcome.diverged.is_none() && !agree {
            let predicted = predicted.map(|p| (p.face, p.edge));
            let commanded = match executed {
                Command::Push(a) | Command::Squeeze(a) => before.jaw + a,
                Command::Tilt(_) => before.jaw,
            };
            outcome.diverged = Some(Divergence {
                step: i,
                predicted,
                simulated,
                before: (before.face, wrap_tau(commanded)),
            });
        }
        let toppled = match executed {
            Command::Push(_) => Some(FailureKind::ToppledDuringPush),
            Command::Squeeze(_) => Some(FailureKind::ToppledDuringSqueeze),
            Command::Tilt(_) => None,
        };
        if let Some(kind) = toppled.filter(|_| after.face != before.face) {
            outcome.failure = Some(kind);
            outcome.failed_step = Some(i);
            outcome.toppled_from = Some(before.face);
            outcome.ended = Some(simulated);
            return outcome;
        }
    }
    let end = world.pose_against(sim, land, &mut replay, jaw);
    outcome.ended = Some((end.face, end.edge));
    outcome.success = end.edge.is_some_and(|e| goal(end.face, e));
    if !outcome.success {
        let face_reached = land.faces[end.face.0].edges().any(|e| goal(end.face, e));
        outcome.failure = Some(if face_reached {
            FailureKind::WrongEdge
        } else {
            FailureKind::WrongFace
        });
    }
    outcome
}

impl World {
    fn part_body(&self) -> &rapier3d_f64::prelude::RigidBody {
        &self.world.bodies[self.body]
    }

    /// The part's world position of a point given in the scaled frame about its centre of mass.
    fn to_world(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let t = self.part_body().translation();
        self.rotation() * p + Vector3::new(t.x, t.y, t.z)
    }

    /// The simulated pose in the model's terms: the face down, the jaw's push direction `jaw`
    /// (world polar angle) in that face's table frame, and the edge flush with the jaw.
    fn pose_against(&self, sim: &SimPart, land: &Landscape, replay: &mut Replay, jaw: f64) -> Pose {
        let rotation = self.rotation();
        let (face, _) = sim.face_down(&rotation);
        let rf = &land.faces[face.0];
        // The table frame's x axis in the world gives the yaw between the two frames.
        let x = rotation * (rf.rotation.inverse() * Vector3::x());
        let yaw = x.y.atan2(x.x);
        let table_jaw = wrap_tau(jaw - yaw);
        // The nearest edge within the tolerance: on a face with neighbouring edges a few
        // degrees apart, the first within it may not be the one along the jaw.
        let edge = replay.push_function(face).and_then(|pf| {
            let off = |e: usize| wrap_pi(table_jaw - pf.flush_jaw_angle(e)).abs();
            (0..pf.normals.len())
                .filter(|&e| off(e) <= FLUSH_TOLERANCE)
                .min_by(|&a, &b| off(a).total_cmp(&off(b)))
        });
        Pose {
            face,
            jaw: table_jaw,
            edge: edge.map(EdgeId),
        }
    }

    /// Drives a jaw along world direction `jaw` against the part, then removes it and lets the
    /// part settle. The jaw starts [`GAP`] short of the part's slab below its top
    /// ([`World::slab_extent`]), the points it can touch, as a squeeze's jaws do: a part wider
    /// above the jaw than below it overhangs the jaw's top.
    fn push(
        &mut self,
        sim: &SimPart,
        physics: &PhysicsSettings,
        settings: &JawSettings,
        jaw: f64,
        drift: &mut f64,
    ) -> Result<(), FailureKind> {
        let line = self.jaw_line(jaw, settings.height);
        let (u, side) = (line.u, line.side);
        let (reach, _) = self.slab_extent(sim, &u, settings.height);
        let centre = |front: f64| line.centre(front, 1.0);
        let at = jaw_pose(jaw);
        let mut front = reach - GAP;
        let body = self.insert_jaw(settings, at(centre(front)));
        let dt = physics.time_step;
        let dwell = physics.steps(physics.rest.dwell).max(1);
        let mut still = 0;
        let limit = physics.steps((GAP + settings.travel) / settings.speed);
        let mut result = Ok(());
        // Drive until the part has stopped turning with an edge flush against the jaw for the
        // dwell time (a part stopped on a vertex, at a breakpoint, is pushed on), or to the
        // largest travel.
        for _ in 0..limit {
            front += settings.speed * dt;
            self.move_kinematic(body, at(centre(front)));
            self.world.step_with_events(&self.hooks, &());
            if self.slid_off(&line, settings.width, drift) {
                result = Err(FailureKind::SlidOffJaw);
                break;
            }
            let b = self.part_body();
            let pushed = front > reach + 0.01;
            let moving_with = (b.linvel().dot(Vector::new(u.x, u.y, 0.0)) - settings.speed).abs()
                < 0.2 * settings.speed;
            still = if pushed
                && moving_with
                && b.angvel().z.abs() < physics.rest.spin
                && self.flush_against(sim, &u, &side)
            {
                still + 1
            } else {
                0
            };
            if still >= dwell {
                break;
            }
        }
        // Slow to a stop over the dwell time, so the part is not thrown forward, then back off.
        for k in 0..dwell {
            let v = settings.speed * (1.0 - (k + 1) as f64 / dwell as f64);
            front += v * dt;
            self.move_kinematic(body, at(centre(front)));
            self.world.step_with_events(&self.hooks, &());
        }
        // The part is at rest against the jaw: backing off faster than it pushed cannot drag it,
        // and a quarter of the steps clears the same distance.
        let back = dwell.div_ceil(4);
        let back_speed = settings.speed * dwell as f64 / back as f64;
        for _ in 0..back {
            front -= back_speed * dt;
            self.move_kinematic(body, at(centre(front)));
            self.world.step_with_events(&self.hooks, &());
        }
        self.world.remove_body(body);
        result?;
        self.settled(sim, physics)
    }

    /// Lets the part settle after a step: an error when it does not come to rest.
    fn settled(&mut self, sim: &SimPart, physics: &PhysicsSettings) -> Result<(), FailureKind> {
        match self.settle(sim, physics, Until::Still) {
            Settled::AtRest { .. } => Ok(()),
            Settled::NeverAtRest { .. } => Err(FailureKind::NeverAtRest),
        }
    }

    /// A kinematic jaw of `settings` at `pose` ([`jaw_collider`]).
    fn insert_jaw(&mut self, settings: &JawSettings, pose: RapierPose) -> RigidBodyHandle {
        let body = self
            .world
            .insert_body(RigidBodyBuilder::kinematic_position_based().pose(pose));
        self.world
            .insert_collider(jaw_collider(settings), Some(body));
        body
    }

    /// The extent along world direction `u` of the part's points below `height` (the slab a jaw
    /// of that height touches): the least and greatest. A part resting on the table has points
    /// at its level; should none lie below `height`, the slab is that of the lowest point.
    ///
    /// The slab is the hull cut by a horizontal plane, so its extremes are hull points below the
    /// plane or points where the plane crosses a hull edge. Every segment between a point below
    /// and one above lies in the hull, and the hull's own edges are among them, so the extremes
    /// over all such crossings are the slab's.
    fn slab_extent(&self, sim: &SimPart, u: &Vector3<f64>, height: f64) -> (f64, f64) {
        let world: Vec<Vector3<f64>> = sim.points.iter().map(|p| self.to_world(p)).collect();
        let lowest = world.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let height = height.max(lowest);
        let (below, above): (Vec<&Vector3<f64>>, Vec<&Vector3<f64>>) =
            world.iter().partition(|p| p.z <= height);
        let crossings = below.iter().flat_map(|b| {
            above.iter().map(move |a| {
                let t = (height - b.z) / (a.z - b.z);
                *b + (*a - *b) * t
            })
        });
        below
            .iter()
            .map(|p| **p)
            .chain(crossings)
            .map(|p| p.dot(u))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    }

    /// Whether the part's centre of mass has passed the end of a jaw `width` wide on `line`,
    /// centred where it met the part; `drift` keeps the largest sideways offset so far.
    fn slid_off(&self, line: &JawLine, width: f64, drift: &mut f64) -> bool {
        let t = self.part_body().translation();
        let offset = (Vector3::new(t.x, t.y, t.z).dot(&line.side) - line.lateral).abs();
        *drift = drift.max(offset);
        offset > width / 2.0
    }

    /// The horizontal line a jaw pushing along world polar angle `jaw` moves on, through the
    /// part's centre of mass, for a jaw `height` high.
    fn jaw_line(&self, jaw: f64, height: f64) -> JawLine {
        let u = Vector3::new(jaw.cos(), jaw.sin(), 0.0);
        let side = Vector3::new(-u.y, u.x, 0.0);
        let com = self.part_body().translation();
        let lateral = Vector3::new(com.x, com.y, com.z).dot(&side);
        JawLine {
            u,
            side,
            lateral,
            height,
        }
    }

    /// Closes a parallel-jaw gripper on the part, its reference jaw moving along world direction
    /// `jaw` and the other jaw against it, then opens it, removes it and lets the part settle.
    ///
    /// The gripper is centred on the part's extent along `jaw` below the jaws' top, so both jaws
    /// meet the part at once, as the squeeze function assumes (Goldberg 1993 §3: a push before
    /// the second jaw arrives would turn the part by the push function instead). Each jaw is a
    /// body that only slides along `jaw` (its turns and height locked), driven by the grip force
    /// ([`JawSettings::grip`]) and damped so that it closes at the jaw's speed while free: on the
    /// part it presses with the whole force, as a force-limited gripper does. Its mass is the
    /// grip force over g, so the drive accelerates it by g at any grip: a jaw of the part's mass
    /// gained grip × g × Δt (4 diagonals/s at 100 part weights) in each step before its damping
    /// took the speed back, so the solver met a jaw striking the part at every step, and a
    /// stronger grip toppled more parts (the bundled wedge's squeeze plan succeeded in 20, 16 and
    /// 1 of 20 trials at 20, 50 and 100 part weights; in 20 of 20 at each with this mass). The
    /// jaws touch the part alone, not the table or each other. The squeeze ends when both
    /// jaws have stopped and the part has stopped turning for the dwell time, or at the largest
    /// travel.
    ///
    /// The squeeze function is quasi-static; the jaws' impact is not. Within several degrees of
    /// a maximum of the diameter function, jaws closing at the default speed turn a triangular
    /// face past it into the neighbouring basin (the real-set `tet.ply`: 3 of 40 trials of its
    /// squeeze plan end with the wrong edge at a quarter diagonal per second, none at a tenth),
    /// so `--jaw-speed` is a device parameter worth sweeping.
    fn squeeze(
        &mut self,
        sim: &SimPart,
        physics: &PhysicsSettings,
        settings: &JawSettings,
        jaw: f64,
        drift: &mut f64,
    ) -> Result<(), FailureKind> {
        let line = self.jaw_line(jaw, settings.height);
        let u = line.u;
        let (lo, hi) = self.slab_extent(sim, &u, settings.height);
        let mass = sim.mass.mass();
        let force = settings.grip * mass * GRAVITY;
        // The drive accelerates the jaw by g (see above).
        let jaw_mass = force / GRAVITY;
        let at = jaw_pose(jaw);
        let jaws = [(lo - GAP, 1.0), (hi + GAP, -1.0)].map(|(front, sign)| {
            let body = self.world.insert_body(
                RigidBodyBuilder::dynamic()
                    // Jaw A's box lies behind its face (towards −u), jaw B's beyond it.
                    .pose(at(line.centre(front, sign)))
                    .locked_axes(LockedAxes::ROTATION_LOCKED | LockedAxes::TRANSLATION_LOCKED_Z)
                    .gravity_scale(0.0)
                    .linear_damping(force / (jaw_mass * settings.speed))
                    .can_sleep(false),
            );
            self.world.insert_collider(
                jaw_collider(settings)
                    .mass(jaw_mass)
                    .collision_groups(InteractionGroups::new(
                        GRIPPER,
                        PART,
                        InteractionTestMode::And,
                    )),
                Some(body),
            );
            (body, u * sign)
        });
        let dwell = physics.steps(physics.rest.dwell).max(1);
        let limit = physics.steps((GAP + settings.travel) / settings.speed);
        let mut still = 0;
        let mut result = Ok(());
        for _ in 0..limit {
            for &(body, towards) in &jaws {
                let b = &mut self.world.bodies[body];
                b.reset_forces(true);
                b.add_force(Vector::new(towards.x, towards.y, 0.0) * force, true);
            }
            self.world.step_with_events(&self.hooks, &());
            if self.slid_off(&line, settings.width, drift) {
                result = Err(FailureKind::SlidOffJaw);
                break;
            }
            let part = self.part_body();
            let stopped = jaws
                .iter()
                .all(|&(body, _)| self.world.bodies[body].linvel().length() < 0.1 * settings.speed);
            still = if stopped && part.angvel().length() < physics.rest.spin {
                still + 1
            } else {
                0
            };
            if still >= dwell {
                break;
            }
        }
        // Open at the jaw's speed until both jaws are clear of the part's contact distance.
        for _ in 0..physics.steps(GAP / settings.speed) {
            for &(body, towards) in &jaws {
                let b = &mut self.world.bodies[body];
                b.reset_forces(true);
                let v = -towards * settings.speed;
                b.set_linvel(Vector::new(v.x, v.y, 0.0), true);
            }
            self.world.step_with_events(&self.hooks, &());
        }
        for (body, _) in jaws {
            self.world.remove_body(body);
        }
        result?;
        self.settled(sim, physics)
    }

    /// Whether the part touches a plane facing direction `u` along a segment rather than at a
    /// point: hull points within a thousandth of the diagonal of its nearest point along `u`
    /// spread at least a fiftieth of the diagonal sideways (an edge flush with the jaw; a vertex,
    /// or a vertical edge, spreads nothing).
    fn flush_against(&self, sim: &SimPart, u: &Vector3<f64>, side: &Vector3<f64>) -> bool {
        let world: Vec<Vector3<f64>> = sim.points.iter().map(|p| self.to_world(p)).collect();
        let near = world.iter().map(|p| p.dot(u)).fold(f64::INFINITY, f64::min);
        let (lo, hi) = world
            .iter()
            .filter(|p| p.dot(u) < near + 1e-3)
            .map(|p| p.dot(side))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        hi - lo > 0.02
    }

    fn move_kinematic(&mut self, body: RigidBodyHandle, pose: RapierPose) {
        self.world.bodies[body].set_next_kinematic_position(pose);
    }

    /// Turns the part by `theta` about `edge` of the face of `pose` (the edge along the jaw),
    /// lifting its resting face, with its lowest point kept on the table, and releases it at rest
    /// to settle.
    fn tilt(
        &mut self,
        sim: &SimPart,
        land: &Landscape,
        physics: &PhysicsSettings,
        pose: Pose,
        edge: EdgeId,
        theta: f64,
    ) -> Result<(), FailureKind> {
        let rf = &land.faces[pose.face.0];
        let [a, b] = rf.edge_vertices(edge);
        let pa = self.to_world(&sim.hull_vertices[a.0]);
        let pb = self.to_world(&sim.hull_vertices[b.0]);
        let t = self.part_body().translation();
        let com = Vector3::new(t.x, t.y, t.z);
        let mut axis = (pb - pa).normalize();
        axis.z = 0.0;
        let mut axis = axis.normalize();
        // Lifting the face raises the centre of mass at first.
        if axis.cross(&(com - pa)).z < 0.0 {
            axis = -axis;
        }
        let turn = Rotation3::from_axis_angle(&Unit::new_normalize(axis), theta);
        let turn = UnitQuaternion::from_rotation_matrix(&turn);
        let rotation = turn * self.rotation();
        let com = pa + turn * (com - pa);
        let lowest = sim
            .points
            .iter()
            .map(|p| (rotation * p).z + com.z)
            .fold(f64::INFINITY, f64::min);
        let q = rotation.quaternion();
        let pose = RapierPose::from_parts(
            Vector::new(com.x, com.y, com.z - lowest),
            Rotation::from_xyzw(q.i, q.j, q.k, q.w),
        );
        let b = &mut self.world.bodies[self.body];
        b.set_position(pose, true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
        self.settled(sim, physics)
    }
}
