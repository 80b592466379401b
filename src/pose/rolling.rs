//! Quasi-static rolling: where a part released in some orientation comes to rest.
//!
//! Let d be the part-frame unit vector pointing straight down. The height of the centre of mass c
//! above the table is the hull's support function about c, h(d) = max_v (v − c)·d. Quasi-static
//! rolling (no inertia, no bouncing, no sliding on the table) is the **steepest descent of h on the
//! sphere of down directions** (Baktash et al., "Putting rigid bodies to rest", SIGGRAPH 2025). The
//! sphere is partitioned by the Gauss map of the hull: one spherical polygon per hull vertex (where
//! that vertex touches the table), one great-circle arc per hull edge, one point per face normal.
//! On that partition the descent is piecewise exact and is traced here in closed form:
//!
//! * **on a face normal** n_F (the part rests on face F): if the centre of mass projects strictly
//!   inside F the part is at rest. Otherwise the steepest descent moves towards the point q of F
//!   nearest to the projected centre of mass: if q lies inside an edge the part **rolls about that
//!   edge** onto the face across it; if q is a vertex the part **pivots on that vertex**. (This is
//!   the rule of the quasi-static estimator of Goldberg, Mirtich et al. 1999: an unstable face hands
//!   its probability to the face it rolls to.)
//! * **pivoting on vertex v** (d inside v's region): h = (v − c)·d, and d follows the great circle
//!   away from (v − c) until it reaches the arc of an incident edge (v, w). There the part either
//!   **crosses** into w's region (pivoting on w) — exactly when (w − v)·(w − c) < 0, i.e. the centre
//!   of mass projects onto the edge's line beyond w — or **rolls about the edge** (v, w), sliding
//!   along its arc downhill to one of the two faces sharing the edge.
//! * **rolling about edge (v, w)** ends on the face normal the descent direction points to.
//!
//! h strictly decreases along the trace, so it cannot revisit a state; a trace longer than the
//! number of hull features is reported as a [`Rest::Cycle`] (only numerical trouble can cause one).
//! Equilibria that are not minima stop the trace as [`Rest::Marginal`]: the centre of mass on the
//! boundary of a face or above a vertex (within [`Tolerances::marginal`] × diagonal), or above an
//! edge at the arrival on its arc — the arrival's angle from the arc's top within
//! [`Tolerances::angle`]. Which way the part falls is then decided by noise, and we say so instead
//! of guessing. (The arc-top test is an angle tie because it compares two points of one arc; the
//! set of directions whose descent reaches an arc's top is a curve, and a band in length there
//! would make it a strip of positive area.)
//!
//! # Merged faces
//! Hull faces are merged from near-coplanar triangles ([`crate::hull`]), so a face is planar only
//! to within `Tolerances::coplanar_*`, and the face normals are means. The tracer works with the
//! merged faces throughout, like the Gauss-map estimator: the arc of edge (v, w) is the great arc
//! between the normals of its two faces, whose circle has normal n_left × n_right (∝ w − v when
//! the faces are planar), and all the arcs of a face's edges meet at its normal. (Planes ⊥ (v − w)
//! miss a warped face's normal by the warp, and descents converging on that normal, pivoting from
//! rim vertex to rim vertex, then left a region unseen.) The circle's orientation comes from the
//! faces' order around the edge, never from the edge's direction: the rim two merged faces share
//! zigzags across their crease, and an edge of it may point against it. An arc shorter than
//! `Tolerances::coplanar_angle` takes the edge direction instead, since its end normals do not
//! fix its direction. A leg that ends within an angle tie of a face normal arrives on that face.
//! A trace from a direction starts in the region of the merged map that holds it, which on warped
//! faces need not be the support vertex's ([`Landscape::region_of`]). Where the map and the
//! supports disagree by more than a face's warp, a leg can still climb: a vertex leg may leave
//! through an arc's circle beyond the arc's end (`tests/descent.rs` names the bundled meshes).
//!
//! # Hysteresis at the centre-of-mass uncertainty
//! A landscape at a part tolerance classifies faces at the nominal centre of mass, but the real
//! part's may lie anywhere within ρ (`PartTolerance::com`) of it, and a face whose class flips
//! inside that ball (a stable face within ρ of the edge band or near the shallow limit, a shallow
//! face near its limit, an unstable face within ρ of the band) stops or passes a rolling part
//! depending on where the centre of mass really is. [`Landscape::decided_within_com`] tells
//! whether a trace's faces all keep their class for every centre of mass within ρ; the tilt rule
//! ([`crate::tip`]) leaves a landing that fails it undecided, so that the planner only offers tilts
//! whose landing every such part shares. A moved centre of mass changes each edge distance by at
//! most ρ, and a pass height √(d² + h²) − h by at most 2ρ·sin(φ/2) for the tip angle φ = atan(d/h)
//! (its gradient in (d, h) has that norm). The landscape of one executed part (a Monte Carlo
//! draw: [`Landscape::as_executed`]) has no such slack: its centre of mass is known.

use std::sync::{Arc, OnceLock};

use nalgebra::{Point2, Point3, Vector3};
use serde::Serialize;

use super::{
    diamond_angle, resting_faces, resting_faces_like, RestingFace, Stability, StabilityBand,
};
use crate::hull::{FaceId, Polyhedron, SupportWalk, VertexId};
use crate::pose::EdgeId;
use crate::tolerance::{PartTolerance, Tolerances};

/// Where a trace of quasi-static rolling stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Rest {
    /// At rest on a stable face.
    Face {
        /// The face.
        face: FaceId,
    },
    /// At an equilibrium that is not a minimum, or on a marginal face: the outcome is undecided.
    Marginal {
        /// What the part balances on.
        on: Balance,
    },
    /// The trace did not terminate (numerical trouble).
    Cycle,
}

/// An equilibrium the part can balance on without being at rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "feature", rename_all = "snake_case")]
pub enum Balance {
    /// A face whose projected centre of mass lies on its boundary (within tolerance).
    Face {
        /// The face.
        face: FaceId,
    },
    /// An edge with the centre of mass vertically above it.
    Edge {
        /// One end.
        a: VertexId,
        /// The other end.
        b: VertexId,
    },
    /// A vertex with the centre of mass vertically above it.
    Vertex {
        /// The hull vertex.
        vertex: VertexId,
    },
}

/// One leg of a rolling trace: the part turned about a fixed horizontal axis so that its down
/// direction moved along a great circle from the previous waypoint to `down`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Waypoint {
    /// Part-frame down direction at the end of the leg.
    pub down: Vector3<f64>,
    /// Face the part rests on at this waypoint, if it is a face normal.
    pub face: Option<FaceId>,
}

/// A complete trace of quasi-static rolling.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Descent {
    /// Where it ended.
    pub rest: Rest,
    /// Down directions visited, starting with the initial one; consecutive waypoints are joined by
    /// great-circle legs.
    pub waypoints: Vec<Waypoint>,
}

/// The first face normal a trace reaches, or where it stopped before reaching one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// The trace reached this face's normal (the part rests on the face, at least for a moment).
    Face(FaceId),
    /// The trace stopped first, at this outcome.
    Stopped(Rest),
}

/// Where a trace starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// Released resting on a hull face.
    Face(FaceId),
    /// Released with this part-frame down direction (need not be unit).
    Direction(Vector3<f64>),
    /// Released with down direction `down` (need not be unit) inside the Gauss region of hull
    /// vertex `vertex` — the spherical polygon of the normals of its faces, where it is the lowest
    /// point. The caller vouches for that (the Gauss-map estimator knows the region of every
    /// direction it traces), which saves [`Start::Direction`]'s O(V) search for the lowest vertex.
    Vertex {
        /// The hull vertex touching the table.
        vertex: VertexId,
        /// The down direction.
        down: Vector3<f64>,
    },
}

/// The hull, centre of mass and the per-face and per-vertex data the tracer needs, computed once.
#[derive(Debug, Clone)]
pub struct Landscape<'a> {
    /// The hull.
    pub hull: &'a Polyhedron,
    /// The centre of mass.
    pub com: Point3<f64>,
    /// Every face in its table frame, indexed by face id.
    pub faces: Vec<RestingFace>,
    /// The edges and arcs around each vertex: they do not depend on the centre of mass, so the
    /// landscapes of one hull at other centres of mass ([`Landscape::with_com`], one per Monte
    /// Carlo draw) share them instead of rebuilding two vectors per vertex.
    adjacency: Arc<Adjacency>,
    tol: Tolerances,
    part: PartTolerance,
    band: StabilityBand,
    /// Each face's descent ([`Landscape::descend`] from [`Start::Face`]) with its step count,
    /// traced on first use. A step depends on the current state alone, so every trace that
    /// arrives at a face continues as that face's descent: a tilt function's releases, which
    /// mostly arrive at a few faces, share the long part of their traces.
    face_descents: Vec<OnceLock<(Descent, usize)>>,
    /// The centre-of-mass uncertainty a trace's classes must hold over (module doc, "Hysteresis");
    /// 0 for the mesh as drawn and for an executed part.
    com_slack: f64,
}

/// The per-vertex data of a [`Landscape`] that depends on the hull alone.
#[derive(Debug)]
struct Adjacency {
    /// For each hull vertex: (other vertex, face left of v→w, face right of v→w) per incident edge.
    vertex_edges: Vec<Vec<(VertexId, FaceId, FaceId)>>,
    /// Parallel to `vertex_edges`: the unit normal of the great circle of the edge's arc,
    /// n_left × n_right (along w − v for planar faces): the circle through the normals of its two
    /// faces, or the edge direction for an arc shorter than `Tolerances::coplanar_angle`. See
    /// "Merged faces" in the module doc.
    arcs: Vec<Vec<Vector3<f64>>>,
    /// The support vertex of a direction, by a climb over the edges.
    support: SupportWalk,
}

impl Adjacency {
    fn new(hull: &Polyhedron, tol: &Tolerances) -> Self {
        let mut vertex_edges = vec![Vec::new(); hull.vertices.len()];
        let mut arcs = vec![Vec::new(); hull.vertices.len()];
        let short_arc = tol.coplanar_angle.sin();
        for f in &hull.faces {
            let m = f.vertices.len();
            for k in 0..m {
                let (a, b) = (f.vertices[k], f.vertices[(k + 1) % m]);
                // Face f is left of a→b seen from outside; the neighbour is right of it.
                let g = f.neighbours[k];
                vertex_edges[a.0].push((b, f.id, g));
                let normal = f.normal.cross(&hull.face(g).normal);
                // With f left of a→b, n_f × n_g points along b − a for planar faces, and it keeps
                // that orientation for merged ones, whose shared rim may zigzag across the crease
                // (an edge of it may even point against the crease: the orientation is the
                // faces' order, not the edge's direction). An arc shorter than the merging angle
                // has no direction its end normals can be trusted for (they are each good to
                // about that angle): the edge gives it.
                let arc = if normal.norm() > short_arc {
                    normal.normalize()
                } else {
                    (hull.vertices[b] - hull.vertices[a]).normalize()
                };
                arcs[a.0].push(arc);
            }
        }
        // A vertex on two faces only (a rim vertex of merged faces) has a region of no width: its
        // two arcs lie on one circle, facing each other. The faces' order gives that for creases;
        // two edge directions (short arcs) of a bent rim would open a lune between them.
        for arcs in arcs.iter_mut().filter(|a| a.len() == 2) {
            arcs[1] = -arcs[0];
        }
        Adjacency {
            vertex_edges,
            arcs,
            support: SupportWalk::new(hull),
        }
    }
}

impl<'a> Landscape<'a> {
    /// Prepares the tracer for `hull` as drawn with centre of mass `com`: faces are classified
    /// at numerical tolerance ([`StabilityBand::numerical`]).
    pub fn new(hull: &'a Polyhedron, com: Point3<f64>, tol: &Tolerances) -> Self {
        Landscape::at_tolerance(hull, com, tol, PartTolerance::exact())
    }

    /// Prepares the tracer for the part at its physical tolerances `part`: faces are classified
    /// against [`StabilityBand::physical`] (what [`crate::part::Part::landscape`] does), and the
    /// planner and margins read the tolerances from here.
    pub fn at_tolerance(
        hull: &'a Polyhedron,
        com: Point3<f64>,
        tol: &Tolerances,
        part: PartTolerance,
    ) -> Self {
        let band = if part == PartTolerance::exact() {
            StabilityBand::numerical(hull, tol)
        } else {
            StabilityBand::physical(hull, tol, &part)
        };
        let mut land = Landscape {
            hull,
            com,
            faces: resting_faces(hull, &com, &band),
            adjacency: Arc::new(Adjacency::new(hull, tol)),
            tol: *tol,
            part,
            band,
            face_descents: Vec::new(),
            com_slack: part.com,
        };
        land.drain_shallow_faces();
        land.face_descents = (0..hull.faces.len()).map(|_| OnceLock::new()).collect();
        land
    }

    /// Marks the stable faces whose barrier is within [`StabilityBand::shallow`] as shallow,
    /// draining over their lowest pass into a deeper basin, or marginal where none is within it
    /// ([`crate::pose`]). The basins are those of the faces as classified before: each stable
    /// face's, and where every other face's descent ends.
    fn drain_shallow_faces(&mut self) {
        let limit = self.band.shallow;
        if !self
            .faces
            .iter()
            .any(|f| f.stability == Stability::Stable && f.barrier <= limit)
        {
            return;
        }
        // Only the neighbours behind a low enough pass are traced: a Monte Carlo draw rebuilds
        // the landscape, and tracing every face's rest dominated it.
        let mut rests = FaceRests::new(self.hull.faces.len());
        let mut changes = Vec::new();
        for rf in self
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable && f.barrier <= limit)
        {
            // The lowest pass within the limit into a deeper basin.
            let drain = (0..rf.len())
                .filter_map(|k| {
                    let pass = rf.pass(k);
                    if pass > limit {
                        return None;
                    }
                    let Rest::Face { face: basin } = rests.rest(self, rf.neighbours[k]) else {
                        return None;
                    };
                    let deeper = basin != rf.face && self.faces[basin.0].com_height < rf.com_height;
                    (deeper && pass <= limit).then_some((pass, k))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            changes.push((rf.face, drain.map(|d| EdgeId(d.1))));
        }
        for (face, drain) in changes {
            let rf = &mut self.faces[face.0];
            rf.drain = drain;
            rf.stability = if drain.is_some() {
                Stability::Shallow
            } else {
                Stability::Marginal
            };
        }
    }

    /// The landscape of the same hull and tolerances with centre of mass `com`: equal to
    /// `Landscape::at_tolerance(self.hull, com, self.tolerances(), *self.part_tolerance())`,
    /// sharing the per-vertex data.
    pub fn with_com(&self, com: Point3<f64>) -> Self {
        let mut land = Landscape {
            hull: self.hull,
            com,
            faces: resting_faces_like(self.hull, &self.faces, &com, &self.band),
            adjacency: Arc::clone(&self.adjacency),
            tol: self.tol,
            part: self.part,
            band: self.band,
            face_descents: Vec::new(),
            com_slack: self.com_slack,
        };
        land.drain_shallow_faces();
        land.face_descents = (0..self.hull.faces.len())
            .map(|_| OnceLock::new())
            .collect();
        land
    }

    /// The same landscape for one executed part, whose centre of mass is the landscape's: no
    /// slack for its uncertainty (module doc, "Hysteresis"). What a Monte Carlo draw replays.
    pub fn as_executed(mut self) -> Self {
        self.com_slack = 0.0;
        self
    }

    /// Whether every face of a trace keeps its class for every centre of mass within the
    /// part's uncertainty (module doc, "Hysteresis"): the faces it `passed` (waypoints after the
    /// first: unstable faces rolled over, shallow ones drained) and the stable face it rests on
    /// (None: the face it started on, whose class is the state's own). Always true without slack.
    pub fn decided_within_com(&self, passed: &[Waypoint], rest: Option<FaceId>) -> bool {
        let rho = self.com_slack;
        if rho <= 0.0 {
            return true;
        }
        let band = &self.band;
        let pass_slack = |rf: &RestingFace| self.pass_slack(rf);
        let keeps = |f: FaceId| {
            let rf = &self.faces[f.0];
            let m = rf.stability_margin();
            match rf.stability {
                Stability::Stable => {
                    m > band.edge + rho && rf.barrier > band.shallow + pass_slack(rf)
                }
                Stability::Shallow => {
                    m > band.edge + rho && rf.barrier < band.shallow - pass_slack(rf)
                }
                Stability::Unstable => m < -(band.edge + rho),
                // A trace stops on a marginal face: undecided already.
                Stability::Marginal => false,
            }
        };
        rest.is_none_or(keeps)
            && passed
                .iter()
                .filter_map(|w| w.face)
                // A stable face on the way is the rest (checked above) or the start.
                .filter(|&f| self.faces[f.0].stability != Stability::Stable)
                .all(keeps)
    }

    /// How far a centre of mass moved within the uncertainty can move face `rf`'s lowest pass
    /// (module doc, "Hysteresis").
    fn pass_slack(&self, rf: &RestingFace) -> f64 {
        let rho = self.com_slack;
        let d = rf.stability_margin().abs() + rho;
        let h = (rf.com_height - rho).max(f64::MIN_POSITIVE);
        2.0 * rho * ((d / h).atan() / 2.0).sin()
    }

    /// Whether face `f`, not stable at the nominal centre of mass (marginal or shallow), is stable
    /// for some centre of mass within the uncertainty: a real part may then come to rest on it,
    /// and a plan must bring it from there too (module doc, "Hysteresis"). Always false without
    /// slack.
    pub fn may_be_stable(&self, f: FaceId) -> bool {
        let rho = self.com_slack;
        let rf = &self.faces[f.0];
        rho > 0.0
            && matches!(rf.stability, Stability::Marginal | Stability::Shallow)
            && rf.stability_margin() + rho > self.band.edge
            && rf.barrier + self.pass_slack(rf) > self.band.shallow
    }

    /// Whether a real part may come to rest on face `f`: it is stable, or stable for some centre
    /// of mass within its uncertainty ([`Landscape::may_be_stable`]), or it is where a chain of
    /// shallow faces ends with no deeper basin beyond (marginal, shallow itself, the centre of
    /// mass projecting inside it beyond the numerical band: the tessellated side of a cylinder,
    /// the bottom of a ball). The real part rests in that region in an orientation the drop
    /// probabilities leave undecided ([`crate::pose`]), so a plan must start from there too.
    pub fn may_rest_on(&self, f: FaceId) -> bool {
        let rf = &self.faces[f.0];
        let inside = self.tol.marginal * self.hull.diagonal;
        rf.stability == Stability::Stable
            || self.may_be_stable(f)
            || (rf.stability == Stability::Marginal
                && rf.stability_margin() > inside
                && rf.barrier <= self.band.shallow)
    }

    /// The band faces are classified against.
    pub fn band(&self) -> &StabilityBand {
        &self.band
    }

    /// The physical tolerances the landscape was built at (zero for the mesh as drawn).
    pub fn part_tolerance(&self) -> &PartTolerance {
        &self.part
    }

    /// For hull vertex `v`: (other vertex w, face left of v→w, face right of v→w) per incident
    /// edge.
    pub fn vertex_edges(&self, v: VertexId) -> &[(VertexId, FaceId, FaceId)] {
        &self.adjacency.vertex_edges[v.0]
    }

    /// The tolerances the landscape was built with.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Height of the centre of mass for down direction `d` (unit).
    pub fn height(&self, d: &Vector3<f64>) -> f64 {
        self.hull.support(&self.com, d)
    }

    /// Traces quasi-static rolling from `start` until the part rests.
    pub fn descend(&self, start: Start) -> Descent {
        if let Start::Face(f) = start {
            return self.face_descent(f).0.clone();
        }
        self.trace(start, true).0
    }

    /// The trace from `start` and its step count (past the limit: a cycle). With `share`, a
    /// trace that arrives at a face continues as that face's descent ([`Landscape::face_descent`]).
    fn trace(&self, start: Start, share: bool) -> (Descent, usize) {
        let mut waypoints = vec![self.start_waypoint(start)];
        let mut state = self.initial(start);
        let limit = self.step_limit();
        for steps in 1..=limit {
            match self.step(state) {
                Next::Done(rest) => return (Descent { rest, waypoints }, steps),
                Next::Move(next, waypoint) => {
                    if let Some(w) = waypoint {
                        waypoints.push(w);
                    }
                    if let (true, State::Face(g)) = (share, next) {
                        // The rest of the trace is g's descent, whose first waypoint is g's
                        // normal.
                        let (rest, more) = self.face_descent(g);
                        waypoints.extend_from_slice(&rest.waypoints[1..]);
                        let total = steps.saturating_add(*more);
                        let rest = if total <= limit {
                            rest.rest
                        } else {
                            Rest::Cycle
                        };
                        return (Descent { rest, waypoints }, total);
                    }
                    state = next;
                }
            }
        }
        let descent = Descent {
            rest: Rest::Cycle,
            waypoints,
        };
        (descent, usize::MAX / 2)
    }

    /// The most steps a trace takes before it is declared a cycle.
    fn step_limit(&self) -> usize {
        4 * (self.hull.vertices.len() + self.hull.faces.len()) + 8
    }

    /// Face `f`'s descent and its step count, traced once ([`Landscape::face_descents`]); its own
    /// trace does not share, so that no face's descent waits on itself.
    fn face_descent(&self, f: FaceId) -> &(Descent, usize) {
        self.face_descents[f.0].get_or_init(|| self.trace(Start::Face(f), false))
    }

    fn start_waypoint(&self, start: Start) -> Waypoint {
        match start {
            Start::Face(f) => Waypoint {
                down: self.hull.face(f).normal,
                face: Some(f),
            },
            Start::Direction(d) | Start::Vertex { down: d, .. } => Waypoint {
                down: d.normalize(),
                face: None,
            },
        }
    }

    fn initial(&self, start: Start) -> State {
        match start {
            Start::Face(f) => State::Face(f),
            Start::Direction(d) => {
                let d = d.normalize();
                State::Vertex {
                    v: self.region_of(&d),
                    d,
                }
            }
            Start::Vertex { vertex, down } => State::Vertex {
                v: vertex,
                d: down.normalize(),
            },
        }
    }

    /// Traces from `start` only until it reaches a face normal: the first face the part comes to
    /// rest on, however briefly (for [`Start::Face`] of an unstable face, the first one after it),
    /// or where the trace stopped before reaching one. What follows an arrival on face g is
    /// `descend(Start::Face(g))`, so with [`Landscape::face_rests`] this gives a trace's final
    /// rest at the cost of its first leg.
    pub fn first_arrival(&self, start: Start) -> Arrival {
        let mut state = self.initial(start);
        let limit = self.step_limit();
        for _ in 0..limit {
            match self.step(state) {
                Next::Done(rest) => return Arrival::Stopped(rest),
                Next::Move(State::Face(g), _) => return Arrival::Face(g),
                Next::Move(next, _) => state = next,
            }
        }
        Arrival::Stopped(Rest::Cycle)
    }

    /// Where `descend(Start::Face(f))` rests, for every face f, indexed by face id: each face's
    /// first arrival is traced once and the chains of arrivals are shared.
    ///
    /// # Complexity
    /// O(F) first legs, instead of F whole traces.
    pub fn face_rests(&self) -> Vec<Rest> {
        let mut memo = FaceRests::new(self.hull.faces.len());
        (0..self.hull.faces.len())
            .map(|f| memo.rest(self, FaceId(f)))
            .collect()
    }

    /// Hull vertex of largest support in direction `d` (lowest index among exact ties).
    pub fn support_vertex(&self, d: &Vector3<f64>) -> VertexId {
        self.adjacency.support.vertex(self.hull, &self.com, d)
    }

    /// The vertex whose region of the merged faces' Gauss map holds `d` (module doc, "Merged
    /// faces"). It is the support vertex of `d` for planar faces; on a warped pair of faces the
    /// support vertex's region can miss `d` (a rim vertex of two faces has a region of no width
    /// there, yet is lowest over a band of directions), and a trace started there would leave it
    /// at once for a face normal far from `d`. So the search starts at the support vertex and
    /// crosses the arc `d` lies most beyond until `d` lies beyond none. Such a walk need not end on
    /// a map that is not the exact Gauss map of a convex polyhedron, so it stops after visiting
    /// every vertex once at most; and a vertex it ends on must lie within the faces' warp of the
    /// lowest point, else the support vertex is kept (a trace from it is no worse than before).
    fn region_of(&self, d: &Vector3<f64>) -> VertexId {
        let start = self.support_vertex(d);
        let mut v = start;
        for _ in 0..self.hull.vertices.len() {
            let beyond = self.adjacency.arcs[v.0]
                .iter()
                .zip(&self.adjacency.vertex_edges[v.0])
                .map(|(arc, &(w, _, _))| (arc.dot(d), w))
                .filter(|&(out, _)| out > 0.0)
                .max_by(|a, b| a.0.total_cmp(&b.0));
            match beyond {
                Some((_, w)) => v = w,
                None => {
                    let low = |x: VertexId| (self.hull.vertices[x] - self.com).dot(d);
                    return if low(start) - low(v) <= self.warp() {
                        v
                    } else {
                        start
                    };
                }
            }
        }
        start
    }

    /// How far a merged face's vertices may lie off its plane: its region of the Gauss map and the
    /// supports disagree by about this much in height.
    fn warp(&self) -> f64 {
        2.0 * self
            .part
            .surface
            .max(self.tol.coplanar_distance * self.hull.diagonal)
    }

    fn length_tol(&self) -> f64 {
        self.tol.marginal * self.hull.diagonal
    }

    fn step(&self, state: State) -> Next {
        match state {
            State::Face(f) => self.leave_face(f),
            State::Vertex { v, d } => self.leave_vertex(v, d),
            State::Arc {
                v,
                w,
                left,
                right,
                d,
                arc,
            } => self.along_arc(v, w, left, right, d, arc),
        }
    }

    fn leave_face(&self, f: FaceId) -> Next {
        let rf = &self.faces[f.0];
        match rf.stability {
            Stability::Stable => return Next::Done(Rest::Face { face: f }),
            Stability::Marginal => {
                return Next::Done(Rest::Marginal {
                    on: Balance::Face { face: f },
                })
            }
            Stability::Shallow => {
                // Over its lowest pass, into the deeper basin beyond (crate::pose).
                let k = rf.drain.expect("a shallow face drains over an edge");
                let to = rf.across(k);
                return Next::Move(
                    State::Face(to),
                    Some(Waypoint {
                        down: self.hull.face(to).normal,
                        face: Some(to),
                    }),
                );
            }
            Stability::Unstable => {}
        }
        // Nearest point of the polygon to the projected centre of mass (the table-frame origin).
        let m = rf.len();
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for k in 0..m {
            let a = rf.polygon[k];
            let b = rf.polygon[(k + 1) % m];
            let (dist, t) = point_segment(&Point2::origin(), &a, &b);
            if dist < best.0 {
                best = (dist, k, t);
            }
        }
        let (_, k, t) = best;
        let a = rf.polygon[k];
        let b = rf.polygon[(k + 1) % m];
        let along = t * (b - a).norm();
        let len = (b - a).norm();
        let lt = self.length_tol();
        let d = self.hull.face(f).normal;
        if along > lt && along < len - lt {
            let to = rf.neighbours[k];
            Next::Move(
                State::Face(to),
                Some(Waypoint {
                    down: self.hull.face(to).normal,
                    face: Some(to),
                }),
            )
        } else {
            let v = if along <= lt {
                rf.hull_vertices[k]
            } else {
                rf.hull_vertices[(k + 1) % m]
            };
            Next::Move(State::Vertex { v, d }, None)
        }
    }

    fn leave_vertex(&self, v: VertexId, d: Vector3<f64>) -> Next {
        let u = self.hull.vertices[v] - self.com;
        let tangent = -(u - d * u.dot(&d));
        if tangent.norm() <= self.length_tol() {
            return Next::Done(Rest::Marginal {
                on: Balance::Vertex { vertex: v },
            });
        }
        let delta = tangent.normalize();
        // Exit through the first arc crossed while decreasing: the great circle g·d(t) = 0 of an
        // incident edge, g pointing into v's region (g ∝ v − w for planar faces).
        let arcs = &self.adjacency.arcs[v.0];
        let legs = arcs.iter().map(|arc| {
            let g = -arc;
            (g.dot(&d), g.dot(&delta))
        });
        let exit = first_exit(legs).map(|(i, t)| {
            let (w, left, right) = self.adjacency.vertex_edges[v.0][i];
            (t, w, left, right, arcs[i])
        });
        let Some((t, w, left, right, arc)) = exit else {
            return Next::Done(Rest::Cycle);
        };
        let d1 = (d * t.cos() + delta * t.sin()).normalize();
        // Arriving at an end of the arc is arriving on that face. Within an angle tie of the
        // corner every arc of the face passes through, the side tests that would pick the next
        // region are noise; a leg that started there (leaving an unstable face) is not an arrival.
        let tie = self.tol.angle.sin();
        for f in [left, right] {
            let n = self.hull.face(f).normal;
            if d1.cross(&n).norm() <= tie && d1.dot(&n) > 0.0 && d.cross(&n).norm() > tie {
                return Next::Move(
                    State::Face(f),
                    Some(Waypoint {
                        down: n,
                        face: Some(f),
                    }),
                );
            }
        }
        let wp = Some(Waypoint {
            down: d1,
            face: None,
        });
        let pv = self.hull.vertices[v];
        let pw = self.hull.vertices[w];
        if (pw - pv).dot(&(pw - self.com)) < -self.length_tol() * (pw - pv).norm() {
            Next::Move(State::Vertex { v: w, d: d1 }, wp)
        } else {
            Next::Move(
                State::Arc {
                    v,
                    w,
                    left,
                    right,
                    d: d1,
                    arc,
                },
                wp,
            )
        }
    }

    /// Rolling about edge (v, w): `d` on its arc, the great circle with unit normal `arc`.
    fn along_arc(
        &self,
        v: VertexId,
        w: VertexId,
        left: FaceId,
        right: FaceId,
        d: Vector3<f64>,
        arc: Vector3<f64>,
    ) -> Next {
        let u = self.hull.vertices[v] - self.com;
        let t_arc = arc.cross(&d);
        let slope = u.dot(&t_arc);
        // The centre of mass above the edge line: the top of the arc, not a resting place. The
        // arrival is a point of the arc, and it is at the top when its angle from the top
        // (atan2(slope, u·d)) is an angle tie; a band in length there would turn a strip of
        // width marginal × diagonal / |u| around every arc top into balancing, a positive share
        // of the sphere for what is a curve of directions.
        if slope.atan2(u.dot(&d)).abs() <= self.tol.angle {
            return Next::Done(Rest::Marginal {
                on: Balance::Edge { a: v, b: w },
            });
        }
        let delta = -t_arc * slope.signum();
        let (nl, nr) = (self.hull.face(left).normal, self.hull.face(right).normal);
        let to = if nl.dot(&delta) > nr.dot(&delta) {
            left
        } else {
            right
        };
        Next::Move(
            State::Face(to),
            Some(Waypoint {
                down: self.hull.face(to).normal,
                face: Some(to),
            }),
        )
    }
}

#[derive(Debug, Clone, Copy)]
enum State {
    Face(FaceId),
    Vertex {
        v: VertexId,
        d: Vector3<f64>,
    },
    Arc {
        v: VertexId,
        w: VertexId,
        left: FaceId,
        right: FaceId,
        d: Vector3<f64>,
        arc: Vector3<f64>,
    },
}

enum Next {
    Done(Rest),
    Move(State, Option<Waypoint>),
}

/// Distance from `p` to segment `ab`, and the parameter t ∈ [0, 1] of the nearest point.
fn point_segment(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).norm(), t)
}

/// The first arc a vertex leg crosses: of legs g·d(t) = a cos t + b sin t given by their (a, b),
/// the first (in order) with the smallest exit angle t = atan2(b, a) + π/2 in [0, 2π), and that
/// angle. On the arc or past it (a ≤ 0, just entered, or by rounding) and moving out (b < 0), a
/// leg leaves at once: t = 0, never the next zero a turn later. This is every leg through a
/// vertex on only two faces, whose region has no width.
///
/// Only the first arc is wanted, so the others need only be known later: the `atan2` is taken
/// only for arcs whose cheap monotone [`exit_key`] is within [`EXIT_KEY_SLACK`] of the least key,
/// which picks the arc and angle the `atan2` of every arc picks, bit for bit. A third of the
/// Gauss map's time went to those `atan2`s. No angle wraps: t < 2π needs a < 0 and b < 0, an
/// immediate exit, so t ≤ 3π/2 otherwise.
fn first_exit(legs: impl Iterator<Item = (f64, f64)> + Clone) -> Option<(usize, f64)> {
    let least = legs.clone().map(exit_key).fold(f64::INFINITY, f64::min);
    let mut first: Option<(usize, f64)> = None;
    for (i, leg) in legs.enumerate() {
        let key = exit_key(leg);
        // A NaN key compares false both ways, so its arc is never skipped.
        if key > least + EXIT_KEY_SLACK {
            continue;
        }
        let t = exit_angle(leg);
        if first.is_none_or(|(_, best)| t < best) {
            first = Some((i, t));
        }
    }
    first
}

/// The exit angle t = atan2(b, a) + π/2 in [0, 2π) of a vertex leg, 0 when it leaves at once
/// (see [`first_exit`]).
fn exit_angle((a, b): (f64, f64)) -> f64 {
    if a <= 0.0 && b < 0.0 {
        0.0
    } else {
        (b.atan2(a) + std::f64::consts::FRAC_PI_2).rem_euclid(std::f64::consts::TAU)
    }
}

/// How much larger than the least key an arc's [`exit_key`] must be to be certainly not the
/// first arc crossed. A key grows by at most one per radian of its angle, so a key larger by
/// this is an angle larger by more than this, far above the rounding of `atan2` (1e-16 rad)
/// and of the key itself.
const EXIT_KEY_SLACK: f64 = 1e-9;

/// A cheap key increasing with a vertex leg's exit angle t = atan2(b, a) + π/2 in [0, 2π) (see
/// [`first_exit`]): 0 for an immediate exit (a ≤ 0 and b < 0, t = 0), else the
/// [`diamond_angle`] of the direction (−b, a), whose polar angle is t. NaN, which selects the arc
/// for the exact angle, where a and b are both zero (`atan2`'s answer then depends on their
/// signs).
fn exit_key((a, b): (f64, f64)) -> f64 {
    if a <= 0.0 && b < 0.0 {
        return 0.0;
    }
    if a == 0.0 && b == 0.0 {
        return f64::NAN;
    }
    diamond_angle(-b, a)
}

/// Where `descend(Start::Face(f))` rests, traced on demand: each face's first arrival is traced
/// once and the chains of arrivals are shared between the faces asked for.
struct FaceRests {
    rests: Vec<Option<Rest>>,
    on_path: Vec<bool>,
}

impl FaceRests {
    fn new(faces: usize) -> Self {
        FaceRests {
            rests: vec![None; faces],
            on_path: vec![false; faces],
        }
    }

    fn rest(&mut self, land: &Landscape<'_>, face: FaceId) -> Rest {
        let mut path = Vec::new();
        let mut cur = face.0;
        let rest = loop {
            if let Some(r) = self.rests[cur] {
                break r;
            }
            if self.on_path[cur] {
                // The height drops along a trace, so only numerical trouble closes a loop.
                break Rest::Cycle;
            }
            self.on_path[cur] = true;
            path.push(cur);
            match land.first_arrival(Start::Face(FaceId(cur))) {
                Arrival::Stopped(r) => break r,
                Arrival::Face(g) => cur = g.0,
            }
        };
        for g in path {
            self.on_path[g] = false;
            self.rests[g] = Some(rest);
        }
        rest
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull;

    fn hull_of(points: &[(f64, f64, f64)]) -> Polyhedron {
        let p: Vec<_> = points
            .iter()
            .map(|&(x, y, z)| Point3::new(x, y, z))
            .collect();
        convex_hull(&p, &Tolerances::default()).unwrap()
    }

    #[test]
    fn the_first_exit_is_the_one_the_atan2_of_every_leg_picks() {
        use crate::pose::special_or_uniform;
        use rand::{Rng, SeedableRng};
        let full = |legs: &[(f64, f64)]| {
            let mut first: Option<(usize, f64)> = None;
            for (i, &leg) in legs.iter().enumerate() {
                let t = exit_angle(leg);
                if first.is_none_or(|(_, best)| t < best) {
                    first = Some((i, t));
                }
            }
            first
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // Zeros of both signs, values a hair off zero (exit angles a hair off 0, π/2, …),
        // repeats and near-repeats, and legs at random.
        let special = [
            0.0, -0.0, 1e-300, -1e-300, 1e-17, -1e-17, 1e-10, -1e-10, 1.0, -1.0,
        ];
        for case in 0..20_000 {
            let n = case % 8;
            let mut legs: Vec<(f64, f64)> = (0..n)
                .map(|_| {
                    (
                        special_or_uniform(&mut rng, &special),
                        special_or_uniform(&mut rng, &special),
                    )
                })
                .collect();
            if n > 1 && rng.random_bool(0.3) {
                let (a, b) = legs[0];
                legs[n - 1] = (a, b * (1.0 + 1e-15));
            }
            let got = first_exit(legs.iter().copied());
            let want = full(&legs);
            assert_eq!(
                got.map(|(i, t)| (i, t.to_bits())),
                want.map(|(i, t)| (i, t.to_bits())),
                "{legs:?}"
            );
        }
    }

    fn face_with_normal(h: &Polyhedron, n: Vector3<f64>) -> FaceId {
        h.faces
            .iter()
            .max_by(|a, b| a.normal.dot(&n).total_cmp(&b.normal.dot(&n)))
            .unwrap()
            .id
    }

    #[test]
    fn stable_face_rests_immediately() {
        let h = hull_of(&[
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, 1.0, 0.0),
            (1.0, 1.0, 0.0),
            (0.0, 0.0, 1.0),
            (1.0, 0.0, 1.0),
            (0.0, 1.0, 1.0),
            (1.0, 1.0, 1.0),
        ]);
        let land = Landscape::new(&h, Point3::new(0.5, 0.5, 0.5), &Tolerances::default());
        for f in &h.faces {
            assert_eq!(
                land.descend(Start::Face(f.id)).rest,
                Rest::Face { face: f.id }
            );
        }
    }

    #[test]
    fn steep_wedge_has_four_stable_faces() {
        // Base 1 (x) by 1 (y), height 4 (z); centroid (1/3, 1/2, 4/3). Base: x = 1/3 ∈ (0, 1).
        // Back (x = 0): (y, z) = (1/2, 4/3) inside [0,1]×[0,4]. Ends: (x, z) = (1/3, 4/3) with
        // x + z/4 = 2/3 < 1. Slope 4x + z = 4: the foot of the centroid is at x = 1/3 + 16/51 ∈ (0, 1).
        let h = hull_of(&[
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, 0.0, 4.0),
            (0.0, 1.0, 0.0),
            (1.0, 1.0, 0.0),
            (0.0, 1.0, 4.0),
        ]);
        let land = Landscape::new(
            &h,
            Point3::new(1.0 / 3.0, 0.5, 4.0 / 3.0),
            &Tolerances::default(),
        );
        assert_eq!(h.faces.len(), 5);
        assert!(land.faces.iter().all(|f| f.stability == Stability::Stable));
    }

    #[test]
    fn obtuse_prism_side_rolls_about_its_edge_onto_the_base() {
        // Cross-section (0,0), (4,0), (5,1) in (x, z), extruded over y ∈ [0, 1]; centroid
        // (3, 1/2, 1/3). On the short side (4,0)→(5,1) the centroid's foot has parameter
        // ((3−4)·1 + (1/3)·1)/2 = −1/3 < 0: beyond the prism edge at (4, ·, 0), whose nearest
        // point is inside that edge (y = 1/2), so the part rolls about it onto the base z = 0.
        let h = hull_of(&[
            (0.0, 0.0, 0.0),
            (4.0, 0.0, 0.0),
            (5.0, 0.0, 1.0),
            (0.0, 1.0, 0.0),
            (4.0, 1.0, 0.0),
            (5.0, 1.0, 1.0),
        ]);
        let land = Landscape::new(&h, Point3::new(3.0, 0.5, 1.0 / 3.0), &Tolerances::default());
        let side = face_with_normal(&h, Vector3::new(1.0, 0.0, -1.0).normalize());
        let base = face_with_normal(&h, -Vector3::z());
        assert_eq!(land.faces[side.0].stability, Stability::Unstable);
        let trace = land.descend(Start::Face(side));
        assert_eq!(trace.rest, Rest::Face { face: base });
        assert_eq!(trace.waypoints.len(), 2);
    }

    #[test]
    fn every_direction_comes_to_rest_on_a_stable_face_of_a_tetrahedron() {
        let h = hull_of(&[
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.2, 1.3, 0.0),
            (0.3, 0.4, 2.0),
        ]);
        let com = Point3::new(1.5 / 4.0, 1.7 / 4.0, 0.5);
        let land = Landscape::new(&h, com, &Tolerances::default());
        let mut heights_drop = true;
        for i in 0..200 {
            let t = i as f64 * 0.7;
            let d = Vector3::new(
                t.cos() * (i as f64 * 0.31).sin(),
                t.sin(),
                (i as f64 * 0.13).cos(),
            );
            let trace = land.descend(Start::Direction(d));
            match trace.rest {
                Rest::Face { face } => assert_eq!(land.faces[face.0].stability, Stability::Stable),
                other => panic!("direction {d:?} ended {other:?}"),
            }
            let hs: Vec<f64> = trace
                .waypoints
                .iter()
                .map(|w| land.height(&w.down))
                .collect();
            heights_drop &= hs.windows(2).all(|w| w[1] <= w[0] + 1e-12);
        }
        assert!(heights_drop, "the centre of mass never rises along a trace");
    }

    fn box_and_corner() -> (Polyhedron, VertexId) {
        let h = hull_of(&[
            (-1.0, -0.5, -0.25),
            (1.0, -0.5, -0.25),
            (-1.0, 0.5, -0.25),
            (1.0, 0.5, -0.25),
            (-1.0, -0.5, 0.25),
            (1.0, -0.5, 0.25),
            (-1.0, 0.5, 0.25),
            (1.0, 0.5, 0.25),
        ]);
        let v = h
            .vertices
            .iter()
            .position(|p| (p - Point3::new(-1.0, -0.5, -0.25)).norm() == 0.0)
            .map(VertexId)
            .unwrap();
        (h, v)
    }

    #[test]
    fn an_arrival_near_the_top_of_an_arc_rolls_and_only_a_tie_balances() {
        // Box [−1, 1] × [−½, ½] × [−¼, ¼], centre of mass at the centre; pivoting on the corner
        // (−1, −½, −¼) with the down direction on the arc of its edge along x, at angle δ from the
        // arc's top (the centre of mass above the edge). The part rolls about the edge onto the
        // side δ points to; only δ within the angle tie balances. A band of marginal × diagonal
        // in length (2.3e-6 here, 4.1e-6 rad at this arc) made δ = ±1e-6 balance too.
        let (h, v) = box_and_corner();
        let tol = Tolerances::default();
        let land = Landscape::new(&h, Point3::origin(), &tol);
        let top = (0.25f64).atan2(0.5);
        let on_arc = |phi: f64| Vector3::new(0.0, -phi.cos(), -phi.sin());
        let minus_y = face_with_normal(&h, -Vector3::y());
        let minus_z = face_with_normal(&h, -Vector3::z());
        let rest = |delta: f64| {
            land.descend(Start::Vertex {
                vertex: v,
                down: on_arc(top + delta),
            })
            .rest
        };
        assert_eq!(rest(1e-6), Rest::Face { face: minus_z });
        assert_eq!(rest(-1e-6), Rest::Face { face: minus_y });
        let edge = Rest::Marginal {
            on: Balance::Edge {
                a: v,
                b: h.vertices
                    .iter()
                    .position(|p| (p - Point3::new(1.0, -0.5, -0.25)).norm() == 0.0)
                    .map(VertexId)
                    .unwrap(),
            },
        };
        assert_eq!(rest(0.1 * tol.angle), edge);
        assert_eq!(rest(-0.1 * tol.angle), edge);
    }

    #[test]
    fn a_vertex_start_traces_like_a_direction_start_from_the_lowest_vertex() {
        let h = hull_of(&[
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.2, 1.3, 0.0),
            (0.3, 0.4, 2.0),
            (0.9, 0.8, 0.7),
            (0.1, 0.9, 1.1),
        ]);
        let land = Landscape::new(&h, Point3::new(0.4, 0.5, 0.6), &Tolerances::default());
        for i in 0..500 {
            let t = i as f64 * 0.7;
            let d = Vector3::new(
                t.cos() * (i as f64 * 0.31).sin(),
                t.sin(),
                (i as f64 * 0.13).cos(),
            );
            let from_vertex = land.descend(Start::Vertex {
                vertex: land.support_vertex(&d),
                down: d,
            });
            assert_eq!(from_vertex, land.descend(Start::Direction(d)));
        }
    }

    #[test]
    fn face_rests_and_first_arrivals_agree_with_whole_traces() {
        // Twenty points on a squashed, tilted ellipsoid: most hull faces are unstable and roll on.
        let pts: Vec<(f64, f64, f64)> = (0..20)
            .map(|i| {
                let (t, p) = (i as f64 * 2.399, (i as f64 * 0.77).sin() * 1.4);
                (
                    2.0 * t.cos() * p.cos(),
                    t.sin() * p.cos() + 0.3 * p.sin(),
                    0.6 * p.sin(),
                )
            })
            .collect();
        let h = hull_of(&pts);
        let land = Landscape::new(&h, Point3::new(0.1, 0.05, 0.02), &Tolerances::default());
        let rests = land.face_rests();
        assert!(land
            .faces
            .iter()
            .any(|f| f.stability == Stability::Unstable));
        for f in &h.faces {
            assert_eq!(rests[f.id.0], land.descend(Start::Face(f.id)).rest);
        }
        for i in 0..300 {
            let t = i as f64 * 0.7;
            let d = Vector3::new(
                t.cos() * (i as f64 * 0.31).sin(),
                t.sin(),
                (i as f64 * 0.13).cos(),
            );
            let whole = land.descend(Start::Direction(d));
            match land.first_arrival(Start::Direction(d)) {
                Arrival::Face(g) => {
                    assert_eq!(whole.waypoints.iter().find_map(|w| w.face), Some(g));
                    assert_eq!(rests[g.0], whole.rest);
                }
                Arrival::Stopped(r) => assert_eq!(r, whole.rest),
            }
        }
    }
}
