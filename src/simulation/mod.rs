//! The rigid-body simulator: a part, a table and (for plans) a flat jaw in rapier3d's f64 build,
//! to check the quasi-static models of [`crate::pose`], [`crate::planar`] and [`crate::tip`]
//! against dynamics (issue "physics in the loop").
//!
//! Every quasi-static answer rests on three idealisations: a dropped part comes to rest by
//! steepest descent of its centre of mass, a push turns it by Mason's rule, a tilt releases it at
//! rest. A real part bounces, slides and rocks. The simulator drops and handles the part as a
//! rigid body with Coulomb friction and restitution (rapier, on the same parry the hull uses) and
//! reports where it came to rest, so the tool's predictions can be compared with an independent
//! model of the mechanics rather than with themselves.
//!
//! **The part.** Its collider is the convex hull **as drawn** ([`Part::drawn`]: the real
//! geometry, not the hull merged at the part tolerance), with the tool's own mass properties
//! (centre of mass, inertia of uniform density, or the `--com` the user gave). A face of the
//! collider with more than four vertices also carries triangles on its corners, because parry
//! builds a polyhedron's contact from the first four vertices of a face (`face_pads`). Resting
//! faces are read off the hull at the part tolerance ([`Part::hull`]), the faces every other
//! answer of the tool names.
//!
//! **Scale.** Rigid-body dynamics with Coulomb friction and Newton restitution under gravity is
//! invariant under a change of length scale when heights and speeds scale with it (times scale
//! as √(L/g)), so the simulation is run on the part scaled to a diagonal of 1 m and every length
//! setting is relative to the part's diagonal. This also keeps rapier's length-dependent
//! tolerances (contact prediction, allowed penetration) at the size they are tuned for, whatever
//! the units of the file.
//!
//! **Rest is detected, never assumed.** A trial ends when the part's speed and spin have stayed
//! below [`RestCriterion`] for its dwell time while it lies flat on a hull face; a trial that has
//! not come to rest within the time limit is reported as such, never assigned a face.
//!
//! **Determinism.** Each trial builds its own world and draws from its own random stream (seed and
//! trial index), so the same seed gives the same results at any thread count.

mod drop;
mod execute;

pub use drop::{
    drop_distribution, drop_once, drop_trials, total_variation, uniform_rotation, wilson,
    DropDistribution, DropSettings, DynamicFace, Share, TotalVariation, DEFAULT_TRIALS,
};
pub use execute::{
    agrees, simulate_plan, ClearTopple, Divergence, Drift, ExecuteSettings, FailureKind,
    JawSettings, PlanSimulation, PushTopples, StepComparison, TrialOutcome, DEFAULT_GRIP,
    FLUSH_TOLERANCE, LOWEST_JAW,
};

use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    ActiveHooks, ColliderBuilder, ContactModificationContext, FrictionModel, Group,
    InteractionGroups, InteractionTestMode, MassProperties, PhysicsHooks, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use serde::Serialize;
use thiserror::Error;

use crate::hull::FaceId;
use crate::part::Part;
use crate::pose::contact_corners;

/// Gravity in the simulation's scaled frame (the part's diagonal is 1 m, [`crate::device::SPEED_SCALE`]).
pub use crate::device::GRAVITY;

/// Contact and integration settings of the simulated world. Lengths are relative to the part's
/// diagonal (the module doc says why); times in seconds of the scaled world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicsSettings {
    /// Coulomb friction coefficient between the part and the table.
    pub table_friction: f64,
    /// Coefficient of restitution of the part's contacts (0: no bounce).
    pub restitution: f64,
    /// Integration time step, seconds.
    pub time_step: f64,
    /// Substeps of rapier's constraint solver in each time step (its `num_solver_iterations`:
    /// the soft-constraint solver integrates each step in this many substeps). [`SOLVER_ITERATIONS`]
    /// by default; rapier's own default is 4.
    pub solver_iterations: usize,
    /// Impacts slower than this (diagonals per second, normal to the contact) do not bounce.
    /// Real materials lose their restitution at low impact speeds; rapier bounces every new
    /// contact point, which keeps a part rocking on a many-sided face indefinitely as its contact
    /// points move from vertex to vertex.
    pub bounce_speed: f64,
    /// Longest simulated time of one trial before it is reported as never at rest, seconds.
    pub max_time: f64,
    /// When the part counts as at rest.
    pub rest: RestCriterion,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            table_friction: 0.4,
            restitution: 0.3,
            bounce_speed: 0.1,
            time_step: 1.0 / 240.0,
            solver_iterations: SOLVER_ITERATIONS,
            max_time: 10.0,
            rest: RestCriterion::default(),
        }
    }
}

/// The default substeps of the constraint solver in each time step ([`PhysicsSettings`]): two,
/// against rapier's default of four. A part alone on a table, pushed by one jaw, is a small
/// system of contacts: with the time step of plans (1/240 s) two substeps resolve it as four do,
/// and the solver is most of the simulator's time. Measured with both (issue 17's note of stop
/// 41):
///
/// * 2,000 drops each of four bundled parts, the paper's hexahedron and the stone: the
///   distributions at two and at four are 0.002–0.025 apart in total variation, two seeds at four
///   0.004–0.037;
/// * `batch --simulate 20` on `datasets/` and the real set (1,260 trials of 63 plans): 1,178
///   successes at two, 1,174 at four. The rows that differ are the plans whose pushes exceed
///   their kick speed (large_block, octagonal_pocket, which topple by chance) and one trial each
///   of the cube and kitting 01;
/// * 400 trials each of the plans of the cube, the hexagonal prism and the hexahedron, errors
///   within the accuracy: 1,199 successes at two, 1,198 at four (the cube failed once at each,
///   both times from a start on the push breakpoint 45° from its edges).
pub const SOLVER_ITERATIONS: usize = 2;

/// The time step of drop studies (`drop`, `analyze --drops`), seconds: twice the default's. A
/// free fall and tumble onto the table resolve as well at this step: on eight bundled parts and
/// the paper's hexahedron, 1,000 drops each, the distributions at 1/120 s and 1/240 s are
/// 0.003–0.010 apart in total variation, well inside the sampling noise (bootstrap noise floor
/// 0.021–0.031). Plans keep the finer default step,
/// because a jaw pushing a part needs it (a hexagonal prism's plan lost 5 of 100 trials to a
/// wrong edge at 1/120 s).
pub const DROP_TIME_STEP: f64 = 1.0 / 120.0;

impl PhysicsSettings {
    /// The default settings with the drop studies' time step ([`DROP_TIME_STEP`]).
    pub fn for_drops() -> Self {
        PhysicsSettings {
            time_step: DROP_TIME_STEP,
            ..PhysicsSettings::default()
        }
    }

    /// Rejects settings no world can run with.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let bad =
            |what: &str, v: f64| SimulationError::Settings(format!("{what} {v} out of range"));
        if !(self.table_friction.is_finite() && self.table_friction >= 0.0) {
            return Err(bad("table friction", self.table_friction));
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(bad("restitution", self.restitution));
        }
        if !(self.bounce_speed.is_finite() && self.bounce_speed >= 0.0) {
            return Err(bad("bounce speed", self.bounce_speed));
        }
        if !(self.time_step > 0.0 && self.time_step <= 0.05) {
            return Err(bad("time step (s, at most 0.05)", self.time_step));
        }
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(SimulationError::Settings(format!(
                "solver iterations {} out of range (1 to 64)",
                self.solver_iterations
            )));
        }
        if !(self.max_time.is_finite() && self.max_time >= self.time_step) {
            return Err(bad("time limit (s)", self.max_time));
        }
        let r = &self.rest;
        for (what, v) in [
            ("rest speed", r.speed),
            ("rest spin", r.spin),
            ("rest dwell", r.dwell),
            ("rest tilt", r.tilt),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v));
            }
        }
        Ok(())
    }

    fn steps(&self, seconds: f64) -> usize {
        (seconds / self.time_step).ceil() as usize
    }
}

/// When a simulated part counts as at rest: its speed and spin below these for `dwell` seconds,
/// lying on a hull face (the face's normal within `tilt` of straight down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RestCriterion {
    /// Largest speed of the centre of mass, diagonals per second.
    pub speed: f64,
    /// Largest angular speed, rad/s.
    pub spin: f64,
    /// How long both must hold, seconds.
    pub dwell: f64,
    /// Largest angle between the resting face's normal and straight down, radians: a part at
    /// rest on a face lies flat on it up to the contact's allowed penetration.
    pub tilt: f64,
}

impl RestCriterion {
    /// Whether a part moving at `speed` (diagonals per second) and spinning at `spin` (rad/s) is
    /// calm: both below the criterion's. The one test of calm, for settling on a face (which
    /// adds lying flat) and for waiting until the part is still before a plan's next step.
    pub fn calm(&self, speed: f64, spin: f64) -> bool {
        speed < self.speed && spin < self.spin
    }
}

impl Default for RestCriterion {
    fn default() -> Self {
        RestCriterion {
            speed: 5e-3,
            spin: 2e-2,
            dwell: 0.25,
            tilt: 2f64.to_radians(),
        }
    }
}

/// Why a simulation could not be set up.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum SimulationError {
    /// A setting is out of its range.
    #[error("simulation settings: {0}")]
    Settings(String),
    /// rapier could not build a collider from the hull's points.
    #[error(
        "the simulator could not build a convex collider from the part's {points} hull points"
    )]
    Collider {
        /// Hull points given.
        points: usize,
    },
}

impl SimulationError {
    /// Stable snake_case name of the error.
    pub fn kind(&self) -> &'static str {
        match self {
            SimulationError::Settings(_) => "settings",
            SimulationError::Collider { .. } => "collider",
        }
    }
}

/// The part prepared for the simulator: its drawn hull as a shared collider shape in the scaled
/// frame (centre of mass at the origin), its mass properties, and the normals of the faces that
/// resting poses are named by.
#[derive(Clone)]
pub struct SimPart {
    shape: SharedShape,
    /// The faces of `shape` with more than four vertices, as triangles on them ([`face_pads`]).
    pads: Option<SharedShape>,
    /// Hull points, scaled, relative to the centre of mass.
    points: Vec<Vector3<f64>>,
    /// The vertices of the hull at tolerance, scaled, relative to the centre of mass (the pivot
    /// edges of tilts are named by them).
    hull_vertices: Vec<Vector3<f64>>,
    mass: MassProperties,
    /// Outward normals of the drawn hull's faces, each with the face of the hull at tolerance it
    /// belongs to.
    normals: Vec<(Vector3<f64>, FaceId)>,
    /// Per face: the height of the centre of mass resting on it and its barrier (how far the
    /// centre of mass must rise to tip off it; not positive for a face it cannot rest on), scaled.
    basins: Vec<(f64, f64)>,
    /// The inertia tensor per unit mass about the centre of mass, scaled, part frame.
    inertia: Matrix3<f64>,
    /// The length one scaled unit stands for, in part units (the diagonal).
    scale: f64,
}

impl std::fmt::Debug for SimPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimPart")
            .field("points", &self.points.len())
            .field("faces", &self.normals.len())
            .field("scale", &self.scale)
            .finish()
    }
}

impl SimPart {
    /// Prepares `part` for simulation, with its centre of mass at `com` (part frame).
    pub fn new(part: &Part, com: Point3<f64>) -> Result<SimPart, SimulationError> {
        let scale = part.hull.diagonal;
        let land = part.landscape().with_com(com);
        let basins = land
            .faces
            .iter()
            .map(|f| (f.com_height / scale, f.barrier / scale))
            .collect();
        let points: Vec<Vector3<f64>> = part
            .drawn
            .vertices
            .iter()
            .map(|p| (p - com) / scale)
            .collect();
        let glam: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
        let shape = SharedShape::convex_hull(&glam)
            .ok_or(SimulationError::Collider { points: glam.len() })?;
        let pads = face_pads(&shape, land.band().simplify / scale);
        // Unit mass: mass cancels out of rigid-body motion under gravity and contact. The inertia
        // per unit mass scales with the square of the length; it is taken about `com` (parallel
        // axis theorem from the tool's tensor about its own centre of mass).
        let m = &part.mass;
        let d = m.center_of_mass - com;
        let parallel = Matrix3::identity() * d.norm_squared() - d * d.transpose();
        let inertia = (m.inertia / m.volume + parallel) / (scale * scale);
        let mass = MassProperties::with_inertia_matrix(
            Vector::ZERO,
            1.0,
            Matrix::from_cols_array(&[
                inertia[(0, 0)],
                inertia[(1, 0)],
                inertia[(2, 0)],
                inertia[(0, 1)],
                inertia[(1, 1)],
                inertia[(2, 1)],
                inertia[(0, 2)],
                inertia[(1, 2)],
                inertia[(2, 2)],
            ]),
        );
        Ok(SimPart {
            shape,
            pads,
            points,
            hull_vertices: part
                .hull
                .vertices
                .iter()
                .map(|p| (p - com) / scale)
                .collect(),
            mass,
            normals: drawn_faces(part),
            basins,
            inertia,
            scale,
        })
    }

    /// The lowest point of the part turned by `rotation`, in the scaled frame.
    fn lowest(&self, rotation: &UnitQuaternion<f64>) -> f64 {
        self.points
            .iter()
            .map(|p| (rotation * p).z)
            .fold(f64::INFINITY, f64::min)
    }

    /// The face a part turned by `rotation` lies on: the drawn hull face whose outward normal is
    /// closest to straight down, named by the face of the hull at tolerance it belongs to, and
    /// the angle between that drawn face's normal and straight down. (A part at rest on a small
    /// facet merged into a larger face at the part tolerance lies flat on the facet, not on the
    /// merged face's mean plane.)
    pub fn face_down(&self, rotation: &UnitQuaternion<f64>) -> (FaceId, f64) {
        let down = rotation.inverse() * -Vector3::z();
        let (face, cos) = self.normals.iter().map(|(n, f)| (*f, n.dot(&down))).fold(
            (FaceId(0), f64::NEG_INFINITY),
            |best, x| {
                if x.1 > best.1 {
                    x
                } else {
                    best
                }
            },
        );
        (face, cos.clamp(-1.0, 1.0).acos())
    }
}

/// The faces of the collider with more than four vertices, each as triangles that lie on it and
/// together have every corner of its contact polygon at accuracy `simplify` (scaled; the
/// landscape's [`crate::pose::StabilityBand::simplify`]), as one triangle mesh (none when every
/// face has at most four vertices).
///
/// parry (0.31) builds the contact of two polyhedra from the face of each that faces the other,
/// but keeps the first four vertices of that face in its order
/// (`ConvexPolyhedron::local_support_feature`, whose comment says that choosing them is left to
/// do): on a face of more vertices, four neighbouring corners. A part resting on such a face is
/// then held up by those corners and the deepest point of the face, not by the face. The tray
/// bottom of the real set (a plate whose faces have filleted corners) rested on three points
/// within 3 mm of each other at one corner and one on the far side, sank into the table by most
/// of its thickness, and was pushed across the table without turning. A triangle's face has three
/// vertices, so triangles laid on such a face give the table (and the jaw) its corners, from which
/// rapier picks the four it solves for on each plane. They change no geometry: they lie on the
/// hull's surface.
///
/// Each face is reduced to its contact polygon first: a fillet's or a rounded rim's many vertices
/// cost contact computations every step without moving the polygon by more than the tolerance.
fn face_pads(shape: &SharedShape, simplify: f64) -> Option<SharedShape> {
    let hull = shape.as_convex_polyhedron()?;
    let ring = hull.vertices_adj_to_face();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for f in hull.faces().iter().filter(|f| f.num_vertices_or_edges > 4) {
        let first = f.first_vertex_or_edge as usize;
        let face = &ring[first..first + f.num_vertices_or_edges as usize];
        let ring: Vec<Vector3<f64>> = face
            .iter()
            .map(|&v| {
                let p = hull.points()[v as usize];
                Vector3::new(p.x, p.y, p.z)
            })
            .collect();
        let n = Vector3::new(f.normal.x, f.normal.y, f.normal.z);
        let kept = contact_corners(&ring, &n, simplify);
        // The triangles need only lie on the face (it is convex), so each takes three corners
        // (the last may reuse the first two): fewer triangles, fewer contacts to compute.
        let at = |j: usize| face[kept[j % kept.len()]];
        triangles.extend(
            (0..kept.len())
                .step_by(3)
                .map(|j| [at(j), at(j + 1), at(j + 2)]),
        );
    }
    if triangles.is_empty() {
        return None;
    }
    // A triangle mesh, not a compound of triangles: rapier sweeps a body for continuous collision
    // detection whenever it may move by half its thinnest collider in a step, and a triangle is
    // infinitely thin; a mesh is left out of that test (rapier 0.36, `shape_never_ccd_swept`).
    SharedShape::trimesh(hull.points().to_vec(), triangles).ok()
}

/// Every face of the part's hull as drawn, with the face of the hull at tolerance it belongs to:
/// the merged face that lists it, else the face of the hull at tolerance with its normal (faces
/// not merged are kept as they are).
fn drawn_faces(part: &Part) -> Vec<(Vector3<f64>, FaceId)> {
    let mut owner = vec![None; part.drawn.faces.len()];
    for m in &part.merged {
        for d in &m.hull_faces {
            owner[d.0] = Some(m.face);
        }
    }
    part.drawn
        .faces
        .iter()
        .zip(owner)
        .map(|(d, owner)| {
            let face = owner.unwrap_or_else(|| {
                part.hull
                    .faces
                    .iter()
                    .max_by(|a, b| a.normal.dot(&d.normal).total_cmp(&b.normal.dot(&d.normal)))
                    .map_or(FaceId(0), |f| f.id)
            });
            (d.normal, face)
        })
        .collect()
}

/// A world with a table (the plane z = 0) and the part, dropped so that its lowest point is
/// `height` (diagonals) above the table.
pub(crate) struct World {
    world: PhysicsWorld,
    body: RigidBodyHandle,
    hooks: SlowImpacts,
}

/// The damping, per second, of the part's motion while a device waits for it to be still
/// ([`World::wait_still`]): a rocking amplitude falls by e in a tenth of a second.
const STILL_DAMPING: f64 = 10.0;

/// What [`World::settle`] waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Until {
    /// The face the part comes to rest on is decided: it is calm, or trapped in the face's
    /// basin (a drop).
    Face,
    /// The part is still, as a device waits before its next action (a plan's steps): calm, or
    /// trapped and then waited for ([`World::wait_still`]).
    Still,
}

/// Contacts with the jaw below this height (diagonals) are with its underside: half the lowest
/// jaw's height ([`LOWEST_JAW`]), so a contact with the top edge of any jaw is above it.
const UNDERSIDE: f64 = LOWEST_JAW / 2.0;

/// The collision group of the table.
pub(crate) const TABLE: Group = Group::GROUP_1;
/// The collision group of the part's colliders.
pub(crate) const PART: Group = Group::GROUP_2;
/// The collision group of a gripper's jaws: they touch the part alone, so that they slide over
/// the table and past each other freely.
pub(crate) const GRIPPER: Group = Group::GROUP_3;

/// The contact hook of the part's colliders: it takes the bounce out of slow impacts
/// ([`PhysicsSettings::bounce_speed`]) and drops contacts with the jaw's underside.
struct SlowImpacts {
    bounce_speed: f64,
    /// The part's body; every other body that is not the table is a jaw.
    part: RigidBodyHandle,
}

impl PhysicsHooks for SlowImpacts {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (h1, h2) = (context.rigid_body1, context.rigid_body2);
        let part_first = h1 == Some(self.part);
        if !part_first && h2 != Some(self.part) {
            return;
        }
        let part = &context.bodies[self.part];
        let (v, w, c) = (part.linvel(), part.angvel(), part.translation());
        let other = if part_first { h2 } else { h1 };
        let jaw = other.is_some_and(|h| !context.bodies[h].is_fixed());
        let jaw_first = jaw && !part_first;
        // A jaw's box faces its push direction along its own x axis (`jaw_pose`).
        let jaw_axis = other
            .filter(|_| jaw)
            .map(|h| context.bodies[h].rotation() * Vector::X);
        let Some(m) = context.rigid_mut() else { return };
        let mut n = *m.normal;
        // The jaw stands on the table, so nothing of the part lies under it. But the pads on the
        // part's resting face (`face_pads`) lie at the table's level, and where the jaw presses
        // into the part by its contact tolerance, parry gives the pad under the jaw's edge a
        // contact with the jaw's underside, which would hold the part's near edge down and keep a
        // pushed part from tipping. Such a contact is at the table's level and its normal points
        // down from the jaw (the manifold's normal points from the first collider to the
        // second); a contact with the jaw's top edge is at the jaw's height.
        let towards_part = if jaw_first { n } else { -n };
        if jaw && towards_part.z < -0.5 {
            m.solver_contacts
                .retain(|k| k.anchor1.z.max(k.anchor2.z) > UNDERSIDE);
        }
        // Nor does a rigid jaw press the part down anywhere else: its top edge meets only faces
        // leaning out over it, which it pushes upwards (`crate::lift`), and its face pushes
        // horizontally. A contact normal pointing down into the part is an artefact of the
        // contact's penetration where the jaw's face meets a sharp edge (the thin 33.7° edge of
        // the bundled wedge, squeezed with 20 part weights, got normals 25–46° below the
        // horizontal, whose downward share held the part on the table by friction so that it
        // did not turn): such a contact is the jaw's face's, its normal the face's.
        if let Some(axis) = jaw_axis.filter(|_| towards_part.z < 0.0) {
            let face = if axis.dot(towards_part) >= 0.0 {
                axis
            } else {
                -axis
            };
            n = if jaw_first { face } else { -face };
            *m.normal = n;
        }
        let fastest = m
            .solver_contacts
            .iter()
            .map(|k| (v + w.cross(k.anchor1 - c)).dot(n).abs())
            .fold(0.0, f64::max);
        if fastest < self.bounce_speed {
            *m.restitution = 0.0;
        }
    }
}

impl World {
    pub(crate) fn new(
        part: &SimPart,
        settings: &PhysicsSettings,
        rotation: UnitQuaternion<f64>,
        height: f64,
    ) -> World {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY);
        world.integration_parameters.dt = settings.time_step;
        world.integration_parameters.num_solver_iterations = settings.solver_iterations;
        // One Coulomb friction constraint per contact point. rapier's default "simplified" model
        // adds a twist constraint that stops rotation in the contact plane, so a part pushed at a
        // vertex slid along with the jaw without turning, against Mason's rule.
        world.integration_parameters.friction_model = FrictionModel::Coulomb;
        let table = world.insert_body(RigidBodyBuilder::fixed());
        // The table is a thick box, not a half-space: parry's half-space contact with a convex
        // polyhedron keeps one contact point, so a prism set flat on its hexagonal cap rolled off
        // it (seen with rapier3d-f64 0.36); the box–polyhedron manifold holds the whole face.
        // Friction and restitution combine by the average: the same value on both colliders
        // gives the contact exactly that value.
        world.insert_collider(
            ColliderBuilder::cuboid(50.0, 50.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(settings.table_friction)
                .restitution(settings.restitution)
                .collision_groups(InteractionGroups::new(
                    TABLE,
                    Group::ALL,
                    InteractionTestMode::And,
                )),
            Some(table),
        );
        let z = height - part.lowest(&rotation);
        let q = rotation.quaternion();
        let pose = Pose::from_parts(
            Vector::new(0.0, 0.0, z),
            Rotation::from_xyzw(q.i, q.j, q.k, q.w),
        );
        let body = world.insert_body(RigidBodyBuilder::dynamic().pose(pose).can_sleep(false));
        let part_groups = InteractionGroups::new(PART, Group::ALL, InteractionTestMode::And);
        world.insert_collider(
            ColliderBuilder::new(part.shape.clone())
                .mass_properties(part.mass)
                .friction(settings.table_friction)
                .restitution(settings.restitution)
                .collision_groups(part_groups)
                .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
            Some(body),
        );
        if let Some(pads) = &part.pads {
            // Massless: the part's mass properties are the hull collider's.
            world.insert_collider(
                ColliderBuilder::new(pads.clone())
                    .mass_properties(MassProperties::default())
                    .friction(settings.table_friction)
                    .restitution(settings.restitution)
                    .collision_groups(part_groups)
                    .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
                Some(body),
            );
        }
        World {
            world,
            body,
            hooks: SlowImpacts {
                bounce_speed: settings.bounce_speed,
                part: body,
            },
        }
    }

    pub(crate) fn set_velocity(&mut self, linear: Vector3<f64>, angular: Vector3<f64>) {
        let b = &mut self.world.bodies[self.body];
        b.set_linvel(Vector::new(linear.x, linear.y, linear.z), true);
        b.set_angvel(Vector::new(angular.x, angular.y, angular.z), true);
    }

    pub(crate) fn rotation(&self) -> UnitQuaternion<f64> {
        let q = self.world.bodies[self.body].rotation();
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
    }

    fn speeds(&self) -> (f64, f64) {
        let b = &self.world.bodies[self.body];
        (b.linvel().length(), b.angvel().length())
    }

    /// Steps the world until the part rests on a face or the time limit passes.
    ///
    /// Two criteria detect rest, each held for the dwell time: the part is **calm** (speed and
    /// spin below [`RestCriterion`]) while flat on a face, or it is **trapped** on a face: it was
    /// flat on it and its mechanical energy (kinetic, and potential above its rest on the face)
    /// stays below half the face's barrier, so it cannot tip off the face and, as it loses
    /// energy, comes to rest there. The second ends trials whose part keeps rocking within a
    /// face's basin: rapier's soft contacts dissipate little energy in the edge-to-edge impacts
    /// of a rocking block, and its contact points moving between the vertices of a many-sided
    /// face keep a small rocking alive long after a real part would be still.
    ///
    /// Before a plan's next step the part must be still, not only on its face ([`Until::Still`]):
    /// a trapped part then gets [`World::wait_still`] before this returns.
    pub(crate) fn settle(
        &mut self,
        part: &SimPart,
        settings: &PhysicsSettings,
        until: Until,
    ) -> Settled {
        let dwell = settings.steps(settings.rest.dwell).max(1);
        let limit = settings.steps(settings.max_time);
        let mut calm = 0;
        let mut trapped: Option<(FaceId, usize)> = None;
        for step in 1..=limit {
            self.world.step_with_events(&self.hooks, &());
            let rotation = self.rotation();
            let (face, tilt) = part.face_down(&rotation);
            let flat = tilt <= settings.rest.tilt;
            let (v, w) = self.speeds();
            calm = if flat && settings.rest.calm(v, w) {
                calm + 1
            } else {
                0
            };
            // Once trapped, the part stays in the face's basin whichever face is nearest while
            // it rocks, as long as its energy stays below the bound.
            trapped = match trapped {
                Some((f, n)) if self.trapped(part, f, &rotation) => Some((f, n + 1)),
                _ if flat && self.trapped(part, face, &rotation) => Some((face, 1)),
                _ => None,
            };
            if calm >= dwell {
                return Settled::AtRest {
                    face,
                    time: step as f64 * settings.time_step,
                };
            }
            if let Some((face, _)) = trapped.filter(|&(_, n)| n >= dwell) {
                let waited = match until {
                    Until::Face => 0.0,
                    Until::Still => self.wait_still(settings),
                };
                return Settled::AtRest {
                    face,
                    time: step as f64 * settings.time_step + waited,
                };
            }
        }
        let (face, tilt) = part.face_down(&self.rotation());
        Settled::NeverAtRest {
            nearest_face: face,
            tilt,
        }
    }

    /// Waits, after [`World::settle`] found the part trapped on a face, until it is still: calm
    /// ([`RestCriterion`]'s speed and spin) for the dwell time, as a device waits before its next
    /// action. A trapped part may still rock with up to half the face's barrier; a slender
    /// stance rocks a long time (a rocking block loses little energy in each edge impact, and
    /// rapier's soft contacts lose less), and a jaw meeting it mid-rock tips it over. While the
    /// device waits, the part's motion is damped ([`STILL_DAMPING`]) in place of the material
    /// damping rapier lacks; its face cannot change, since its energy is below the barrier and
    /// damping only removes energy. A part whose contact points keep jittering between the
    /// vertices of a many-sided face may never stay calm for the whole dwell: after the time
    /// limit the wait ends anyway, the face being decided. Returns the seconds waited.
    fn wait_still(&mut self, settings: &PhysicsSettings) -> f64 {
        let dwell = settings.steps(settings.rest.dwell).max(1);
        let limit = settings.steps(settings.max_time);
        let set_damping = |world: &mut PhysicsWorld, body: RigidBodyHandle, d: f64| {
            let b = &mut world.bodies[body];
            b.set_linear_damping(d);
            b.set_angular_damping(d);
        };
        set_damping(&mut self.world, self.body, STILL_DAMPING);
        let mut calm = 0;
        let mut waited = 0;
        while calm < dwell && waited < limit {
            self.world.step_with_events(&self.hooks, &());
            waited += 1;
            let (v, w) = self.speeds();
            calm = if settings.rest.calm(v, w) {
                calm + 1
            } else {
                0
            };
        }
        set_damping(&mut self.world, self.body, 0.0);
        waited as f64 * settings.time_step
    }

    /// Whether the part's mechanical energy keeps it on `face` (per unit mass, scaled).
    fn trapped(&self, part: &SimPart, face: FaceId, rotation: &UnitQuaternion<f64>) -> bool {
        let (rest_height, barrier) = part.basins[face.0];
        if barrier <= 0.0 {
            return false;
        }
        let b = &self.world.bodies[self.body];
        let v = b.linvel();
        let w = b.angvel();
        // ω in the part frame, where the inertia tensor is known.
        let w = rotation.inverse() * Vector3::new(w.x, w.y, w.z);
        let kinetic = 0.5 * v.length_squared() + 0.5 * w.dot(&(part.inertia * w));
        let potential = GRAVITY * (b.translation().z - rest_height);
        kinetic + potential < 0.5 * GRAVITY * barrier
    }
}

/// How one simulated trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Settled {
    /// At rest on a hull face (at the part tolerance).
    AtRest {
        /// The face.
        face: FaceId,
        /// Simulated seconds it took.
        time: f64,
    },
    /// Still moving (or not flat on a face) at the time limit.
    NeverAtRest {
        /// The face closest to lying flat at the time limit.
        nearest_face: FaceId,
        /// Its angle from lying flat, radians.
        tilt: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    /// `ring` in the plane z = 0, counter-clockwise about the normal +z.
    fn flat(ring: &[Point2<f64>]) -> Vec<Vector3<f64>> {
        ring.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect()
    }

    fn polygon(n: usize) -> Vec<Point2<f64>> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Point2::new(a.cos(), a.sin())
            })
            .collect()
    }

    #[test]
    fn settings_out_of_range_are_rejected_and_the_defaults_pass() {
        assert_eq!(PhysicsSettings::default().validate(), Ok(()));
        assert_eq!(PhysicsSettings::for_drops().validate(), Ok(()));
        let with = |f: fn(&mut PhysicsSettings)| {
            let mut s = PhysicsSettings::default();
            f(&mut s);
            s.validate()
        };
        for bad in [
            with(|s| s.solver_iterations = 0),
            with(|s| s.solver_iterations = 65),
            with(|s| s.time_step = 0.0),
            with(|s| s.restitution = 1.5),
            with(|s| s.max_time = f64::NAN),
            with(|s| s.rest.dwell = 0.0),
        ] {
            assert!(matches!(bad, Err(SimulationError::Settings(_))), "{bad:?}");
        }
        assert_eq!(with(|s| s.solver_iterations = 1), Ok(()));
        assert_eq!(with(|s| s.solver_iterations = 64), Ok(()));
    }

    #[test]
    fn contact_corners_drop_vertices_on_a_side_and_keep_the_corners() {
        // A unit square with a vertex halfway along every side.
        let ring: Vec<Point2<f64>> = [(0., 0.), (0.5, 0.), (1., 0.), (1., 0.5), (1., 1.)]
            .into_iter()
            .chain([(0.5, 1.), (0., 1.), (0., 0.5)])
            .map(|(x, y)| Point2::new(x, y))
            .collect();
        assert_eq!(
            contact_corners(&flat(&ring), &Vector3::z(), 0.0),
            vec![0, 2, 4, 6]
        );
    }

    #[test]
    fn contact_corners_keep_a_circle_within_the_accuracy() {
        // A regular 64-gon of radius 1. A chord over two sides passes 1 − cos(π/32) = 0.0048
        // from the vertex it drops; one over three sides passes cos(π/64) − cos(3π/64) = 0.0096
        // from the two it drops. So at 0.005 no kept side spans more than two sides: at least 32
        // vertices are kept. Where no kept vertex can be dropped, two neighbouring kept sides span
        // at least three sides: at most 64 / 1.5 are kept.
        let ring = polygon(64);
        assert_eq!(contact_corners(&flat(&ring), &Vector3::z(), 0.0).len(), 64);
        let kept = contact_corners(&flat(&ring), &Vector3::z(), 0.005);
        assert!((32..=42).contains(&kept.len()), "{} kept", kept.len());
        // Every vertex lies within the accuracy of the kept polygon's boundary.
        for (k, p) in ring.iter().enumerate() {
            let near = (0..kept.len())
                .map(|i| {
                    let (a, b) = (ring[kept[i]], ring[kept[(i + 1) % kept.len()]]);
                    let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                    (p - a - (b - a) * t).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(near <= 0.005, "vertex {k} is {near} from the kept polygon");
        }
    }

    /// A prism over `base` (counter-clockwise, in the plane z = 0), 0.5 high.
    fn prism(base: &[Point2<f64>]) -> SharedShape {
        let points: Vec<Vector> = base
            .iter()
            .flat_map(|p| [Vector::new(p.x, p.y, 0.0), Vector::new(p.x, p.y, 0.5)])
            .collect();
        SharedShape::convex_hull(&points).unwrap()
    }

    #[test]
    fn a_face_of_more_than_four_vertices_gets_pads_on_its_contact_corners() {
        // A hexagonal prism: its two caps have six vertices, its sides four. Every corner once:
        // two triangles a cap, on all 12 cap vertices.
        let hexagon = polygon(6);
        let pads = face_pads(&prism(&hexagon), 0.0).expect("the caps get pads");
        let mesh = pads.as_trimesh().unwrap();
        assert_eq!(mesh.indices().len(), 4);
        let mut used: Vec<u32> = mesh.indices().iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len(), 12, "every vertex of both caps");
        // With a point 0.001 outside the middle of every side, each cap has 12 vertices; at an
        // accuracy of 0.01 the pads take the hexagon's six corners alone, and lie on the caps.
        let bumped: Vec<Point2<f64>> = (0..6)
            .flat_map(|k| {
                let (a, b) = (hexagon[k], hexagon[(k + 1) % 6]);
                let mid = nalgebra::center(&a, &b);
                [a, mid + mid.coords.normalize() * 0.001]
            })
            .collect();
        let shape = prism(&bumped);
        let mesh = face_pads(&shape, 0.01).unwrap();
        let mesh = mesh.as_trimesh().unwrap();
        assert_eq!(mesh.indices().len(), 4);
        for t in mesh.indices() {
            let z: Vec<f64> = t.iter().map(|&i| mesh.vertices()[i as usize].z).collect();
            assert!(
                z.iter().all(|&h| h == z[0]) && (z[0] == 0.0 || z[0] == 0.5),
                "on a cap"
            );
            for &i in t {
                let p = mesh.vertices()[i as usize];
                let r = (p.x * p.x + p.y * p.y).sqrt();
                assert!(
                    (r - 1.0).abs() < 1e-12,
                    "a hexagon corner, not a bump: {p:?}"
                );
            }
        }
        // A cube's faces have four vertices: parry's own contact has them all.
        let square = [(0., 0.), (1., 0.), (1., 1.), (0., 1.)].map(|(x, y)| Point2::new(x, y));
        assert!(face_pads(&prism(&square), 0.0).is_none());
    }
}
