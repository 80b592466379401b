//! Stable resting poses of a part on a horizontal table.
//!
//! A part at rest on a table rests on a face of its convex hull. Hull face F is a **stable resting
//! face** iff the centre of mass projects strictly inside F (Goldberg et al. 1999, the paper's §I,
//! ref. 13). Where that is not decided the face is **marginal**: reported as such, never silently
//! counted as stable or unstable. What "decided" means is a [`StabilityBand`]:
//!
//! * for the mesh as drawn ([`StabilityBand::numerical`]), the projection must lie farther than
//!   [`Tolerances::marginal`] × diagonal from every edge (a floating-point tie);
//! * for the real part ([`StabilityBand::physical`]), the decision must hold for every part
//!   within its physical tolerances ([`crate::tolerance::PartTolerance`]): a surface within ε of
//!   the mesh moves a face's edges by up to ε, and the centre of mass may lie anywhere within ρ of
//!   the computed one, so a projection within ε + ρ of an edge is marginal. (Facets too small or
//!   too thin to rest on are already one face with their neighbours there,
//!   [`crate::hull::mechanics_hull`].)
//!
//! Every face also reports its **barrier**, how far the centre of mass must rise to tip the part
//! over the nearest edge line: √(d² + h²) − h for edge distance d and centre-of-mass height h.
//! A facet of the mesh whose barrier is at most the part tolerance ε can be replaced, within ε,
//! by a surface curved more than the centre of mass's height (its sagitta over the distance d is
//! d²/2h ≈ the barrier), on which the part rolls instead of resting: the tessellated side of a
//! ball or a cylinder, a fillet's facets. Such a face is **shallow** ([`Stability::Shallow`]): not
//! a pose of the real part. The part drains through the lowest pass out of it
//! ([`RestingFace::drain`], the edge over which the centre of mass rises least, at most ε) into
//! the deeper basin beyond — the shallow basin merges into the deeper one, as in a persistence
//! simplification of the potential — and where no pass within ε leads to a deeper basin the face
//! is marginal (a ball's lowest facet). Draining only downhill, every chain of drains ends.
//!
//! # The table frame of a face
//! With the part resting on face F (outward normal n), the table frame has
//! * z up, that is z = −n, and the face on z = 0;
//! * origin at O, the projection of the centre of mass onto the table;
//! * x along the projection onto the table of the **first part axis among (x, y, z) with
//!   |axis · n| < 0.9** (so the projection has length > 0.43 and the choice never flips with
//!   rounding); y = z × x.
//!
//! Seen from above the face polygon is listed counter-clockwise, starting at the vertex of smallest
//! polar angle about O in [0, 2π). Edge k joins polygon vertices k and k + 1.
//!
//! # The jaw frame of an edge
//! With edge k of the resting polygon flush against the jaw (a plan's final pose), the jaw frame
//! has z up as the table frame, x along edge k (from polygon vertex k to k + 1), y = z × x into
//! the part (the direction the jaw pushes), and its origin at polygon vertex k: the table is
//! z = 0 and the jaw's face the plane y = 0, the resting face in y ≥ 0 (a part that overhangs
//! its resting face may reach across y = 0 above the table).
//!
//! Both frames are given as a [`Transform`] from the part frame ([`RestingFace::table_transform`],
//! [`RestingFace::jaw_transform`]), so a simulator or a viewer can place the part as it rests.
//!
//! Submodules: [`Landscape`] (quasi-static rolling, the steepest descent of the centre of mass used by
//! both estimators and by tipping), [`solid_angle_probabilities`] and [`gauss_map_probabilities`] (pose probabilities), and
//! [`perturbed`] (their averages over an uncertain centre of mass).

use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::hull::{FaceId, Polyhedron, VertexId};
use crate::tolerance::{PartTolerance, Tolerances};

mod gauss_map;
mod perturbed;
mod rolling;
mod solid_angle;

pub use gauss_map::{gauss_map_probabilities, gauss_map_probabilities_until};
pub use perturbed::{
    check_perturbation, perturbed, Estimator, PerturbedProbabilities, MAX_DRAWS_PER_SAMPLE,
};
pub use rolling::{Arrival, Balance, Descent, Landscape, Rest, Start, Waypoint};
pub use solid_angle::{face_solid_angle, solid_angle_probabilities, triangle_solid_angle};

/// Probability of coming to rest on each hull face, from one estimator ([`solid_angle_probabilities`],
/// [`gauss_map_probabilities`], or their [`perturbed`] averages).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseProbabilities {
    /// Indexed by face id; zero for every face that is not stable.
    pub per_face: Vec<f64>,
    /// Share whose quasi-static rolling ends [`Rest::Marginal`] or [`Rest::Cycle`]: reported, never
    /// assigned to a face. `per_face` plus `undecided` sums to 1.
    pub undecided: f64,
    /// Faces whose share went into `undecided`: the released face (solid angle) or the face the
    /// rolling reached before it stalled (Gauss map), in increasing id order.
    pub undecided_faces: Vec<FaceId>,
    /// Where the undecided share balances, with its probability, in order of first appearance.
    pub undecided_outcomes: Vec<UndecidedShare>,
    /// Part of `undecided` that the estimator's pieces did not cover (the Gauss-map regions of
    /// faces merged at a part tolerance, [`MAX_UNCOVERED`]); 0 for the mesh as drawn.
    pub uncovered: f64,
}

/// The largest share of the sphere an estimator may leave uncovered on a hull merged at a part
/// tolerance before it is an error: its merged faces are planar only to the tolerance, and the
/// Gauss region of a vertex around such a face can leave the hemisphere of the vertex, where the
/// exact construction does not apply ([`gauss_map_probabilities`]); that share is reported, never assigned.
pub const MAX_UNCOVERED: f64 = 1e-2;

/// One undecided outcome of quasi-static rolling and the probability that ends there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UndecidedShare {
    /// The marginal equilibrium (or cycle) the rolling stopped at.
    pub rest: Rest,
    /// Its probability.
    pub probability: f64,
}

/// Why pose probabilities could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbabilityError {
    /// The centre of mass is not strictly inside the hull (a user-given COM off the part, or a
    /// perturbation pushed it out): support heights would not be positive. Check `--com`.
    #[error("centre of mass is {depth:.3e} inside face {face:?}, not deeper than the marginal band {band:.3e}")]
    ComNotInside {
        /// The face whose plane the centre of mass is on or beyond.
        face: FaceId,
        /// Depth of the centre of mass below that face's plane (negative: outside).
        depth: f64,
        /// The marginal band, `Tolerances::marginal × diagonal`.
        band: f64,
    },
    /// The estimator's pieces do not cover the sphere of directions to within
    /// [`Tolerances::coverage`]: an inconsistent hull (its faces do not close into a surface, so
    /// neither its face solid angles nor its vertex regions tile the sphere) or a defect of the
    /// estimator. Rebuild the hull with tighter merging tolerances, and report the part.
    #[error("estimator covers {covered:.12} of the sphere of directions, not 1 (allowed: ±{allowed:.1e})")]
    Uncovered {
        /// Fraction of 4π covered.
        covered: f64,
        /// The bound it missed, [`Tolerances::coverage`].
        allowed: f64,
    },
    /// `sigma` is negative or not finite, or no samples were asked for.
    #[error("perturbation needs sigma >= 0 and finite and samples >= 1, got sigma {sigma}, samples {samples}")]
    InvalidPerturbation {
        /// The σ given (relative to the hull diagonal).
        sigma: f64,
        /// The sample count given.
        samples: usize,
    },
    /// Too many perturbed centres of mass fell outside the hull: σ is too large for this part.
    #[error(
        "only {accepted} of {draws} perturbed centres of mass fell inside the hull; reduce sigma"
    )]
    PerturbationOutside {
        /// Samples inside the hull.
        accepted: usize,
        /// Draws made.
        draws: usize,
    },
}

impl PoseProbabilities {
    /// Sum of all face probabilities and the undecided share (1 up to rounding).
    pub fn total(&self) -> f64 {
        self.per_face.iter().sum::<f64>() + self.undecided
    }

    /// Routes shares to where quasi-static rolling takes them. `arrivals[f]` is the share that
    /// arrives on face f (its own solid angle, or the directions whose descent reaches its normal);
    /// it goes to `rests[f]`, the face where `descend(Start::Face(f))` rests
    /// ([`Landscape::face_rests`]), or into `undecided`. `stalled` are shares whose descent
    /// stopped before reaching any face.
    fn route(rests: &[Rest], arrivals: &[f64], stalled: &[(Rest, f64)]) -> Self {
        let mut out = PoseProbabilities {
            per_face: vec![0.0; rests.len()],
            undecided: 0.0,
            undecided_faces: Vec::new(),
            undecided_outcomes: Vec::new(),
            uncovered: 0.0,
        };
        for (f, &share) in arrivals.iter().enumerate() {
            if share == 0.0 {
                continue;
            }
            match rests[f] {
                Rest::Face { face } => out.per_face[face.0] += share,
                rest => {
                    out.undecided_faces.push(FaceId(f));
                    out.add_undecided(rest, share);
                }
            }
        }
        for &(rest, share) in stalled {
            out.add_undecided(rest, share);
        }
        out
    }

    fn add_undecided(&mut self, rest: Rest, share: f64) {
        self.undecided += share;
        match self.undecided_outcomes.iter_mut().find(|u| u.rest == rest) {
            Some(u) => u.probability += share,
            None => self.undecided_outcomes.push(UndecidedShare {
                rest,
                probability: share,
            }),
        }
    }
}

/// The estimators need support heights h(d) > 0 everywhere: the centre of mass strictly inside.
fn com_strictly_inside(land: &Landscape) -> Result<(), ProbabilityError> {
    let band = land.tolerances().marginal * land.hull.diagonal;
    for f in &land.hull.faces {
        let depth = land.hull.depth_below(f.id, &land.com);
        // NaN depths fail too.
        if depth.partial_cmp(&band) != Some(std::cmp::Ordering::Greater) {
            return Err(ProbabilityError::ComNotInside {
                face: f.id,
                depth,
                band,
            });
        }
    }
    Ok(())
}

/// Fails when the shares do not add up to the whole sphere: a defect larger than
/// [`Tolerances::coverage`] cannot be rounding, and is reported rather than normalised away. On a
/// hull merged at a part tolerance (`merged`), a shortfall of at most [`MAX_UNCOVERED`] is added
/// to the undecided share as `uncovered` instead.
fn check_covered(
    p: &mut PoseProbabilities,
    tol: &Tolerances,
    merged: bool,
) -> Result<(), ProbabilityError> {
    let covered = p.total();
    if (covered - 1.0).abs() <= tol.coverage {
        Ok(())
    } else if merged && covered < 1.0 && 1.0 - covered <= MAX_UNCOVERED {
        p.uncovered = 1.0 - covered;
        p.undecided += p.uncovered;
        Ok(())
    } else {
        Err(ProbabilityError::Uncovered {
            covered,
            allowed: if merged { MAX_UNCOVERED } else { tol.coverage },
        })
    }
}

/// How the centre of mass projects onto a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stability {
    /// Strictly inside, clear of the [`StabilityBand`].
    Stable,
    /// Within the band: the decision is left to the user.
    Marginal,
    /// Outside: the part rolls off this face.
    Unstable,
    /// Inside, but the barrier is within the part tolerance: the part drains over
    /// [`RestingFace::drain`] into a deeper basin (module doc).
    Shallow,
}

/// What a resting face must clear to be stable (module doc), and the length below which a
/// face polygon's vertex is not a corner. Absolute lengths, in the part's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StabilityBand {
    /// The projected centre of mass must lie farther than this from every edge line.
    pub edge: f64,
    /// A pose whose barrier (module doc) is at most this is shallow.
    pub shallow: f64,
    /// A face-polygon vertex within this of the chord of its neighbours is dropped (the contact
    /// polygon at this accuracy).
    pub simplify: f64,
}

impl StabilityBand {
    /// The mesh as drawn: floating-point ties only ([`Tolerances::marginal`],
    /// [`Tolerances::collinear_distance`]).
    pub fn numerical(hull: &Polyhedron, tol: &Tolerances) -> Self {
        StabilityBand {
            edge: tol.marginal * hull.diagonal,
            shallow: 0.0,
            simplify: tol.collinear_distance * hull.diagonal,
        }
    }

    /// The real part at its physical tolerances (module doc); never tighter than
    /// [`StabilityBand::numerical`].
    pub fn physical(hull: &Polyhedron, tol: &Tolerances, part: &PartTolerance) -> Self {
        let n = StabilityBand::numerical(hull, tol);
        let delta = part.height();
        StabilityBand {
            edge: n.edge.max(delta),
            shallow: part.surface,
            simplify: n.simplify.max(part.surface),
        }
    }
}

/// A hull face seen in its table frame (see the module doc).
#[derive(Debug, Clone, Serialize)]
pub struct RestingFace {
    /// The hull face the part rests on.
    pub face: FaceId,
    /// Outward normal of the face in the part frame.
    pub normal: Vector3<f64>,
    /// Rotation taking part-frame vectors to table-frame vectors.
    pub rotation: Rotation3<f64>,
    /// Height of the centre of mass above the table.
    pub com_height: f64,
    /// Face polygon in the table frame (z = 0 dropped), counter-clockwise seen from above, origin at
    /// the projected centre of mass.
    pub polygon: Vec<Point2<f64>>,
    /// `hull_vertices[k]` is the hull vertex at `polygon[k]`.
    pub hull_vertices: Vec<VertexId>,
    /// `neighbours[k]` is the hull face across edge k (`polygon[k] → polygon[k + 1]`).
    pub neighbours: Vec<FaceId>,
    /// Signed distance from the projected centre of mass to each edge's line, positive inside.
    pub edge_distances: Vec<f64>,
    /// How far the centre of mass must rise to tip the part over the nearest edge line,
    /// √(d² + h²) − h (negative when it projects outside).
    pub barrier: f64,
    /// Whether the centre of mass projects inside, clear of the band.
    pub stability: Stability,
    /// For a shallow face, the edge the part drains over (module doc).
    pub drain: Option<EdgeId>,
}

/// An edge of a [`RestingFace`]: edge k runs from `polygon[k]` to `polygon[k + 1]`
/// (counter-clockwise seen from above the table). Its ids are local to the face; the JSON
/// documents write it as the bare number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct EdgeId(pub usize);

impl std::fmt::Display for EdgeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl RestingFace {
    /// The face's edges, in polygon order.
    pub fn edges(&self) -> impl Iterator<Item = EdgeId> {
        (0..self.polygon.len()).map(EdgeId)
    }

    /// The polygon indices of edge `e`'s two ends, in order.
    pub fn ends(&self, e: EdgeId) -> (usize, usize) {
        (e.0, (e.0 + 1) % self.polygon.len())
    }

    /// The edge that starts at hull vertex `v` (its polygon index is `v`'s), if `v` is on the
    /// face. A resting face's polygon may start at another vertex when the centre of mass moves,
    /// so edges are carried between landscapes by their first hull vertex.
    pub fn edge_from(&self, v: VertexId) -> Option<EdgeId> {
        self.hull_vertices.iter().position(|&w| w == v).map(EdgeId)
    }

    /// The hull face across edge `e`.
    pub fn across(&self, e: EdgeId) -> FaceId {
        self.neighbours[e.0]
    }

    /// The hull vertices of edge `e`'s two ends, in order.
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let (a, b) = self.ends(e);
        [self.hull_vertices[a], self.hull_vertices[b]]
    }

    /// Number of edges (= vertices) of the polygon.
    pub fn len(&self) -> usize {
        self.polygon.len()
    }

    /// Always false: a face has at least three edges.
    pub fn is_empty(&self) -> bool {
        self.polygon.is_empty()
    }

    /// How far the centre of mass rises when the part tips over edge k: to its distance from the
    /// edge segment (above its nearer end when its foot lies beyond the edge).
    pub fn pass(&self, k: usize) -> f64 {
        self.pass_foot(k).coords.norm().hypot(self.com_height) - self.com_height
    }

    /// The point of edge k's segment nearest to O, the projected centre of mass, where the part
    /// tipping over edge k passes ([`RestingFace::pass`]).
    pub fn pass_foot(&self, k: usize) -> Point2<f64> {
        let a = self.polygon[k];
        let b = self.polygon[(k + 1) % self.len()];
        let ab = b - a;
        let t = ((Point2::origin() - a).dot(&ab) / ab.norm_squared().max(f64::MIN_POSITIVE))
            .clamp(0.0, 1.0);
        a + ab * t
    }

    /// Stability margin: distance from the projected centre of mass to the nearest edge line
    /// (negative when it projects outside).
    pub fn stability_margin(&self) -> f64 {
        self.edge_distances
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// Transitional (tipping) angle about edge k: atan(d/h), the tilt at which the centre of mass
    /// passes over the edge (the paper's §II.B).
    pub fn tip_angle(&self, edge: EdgeId) -> f64 {
        self.edge_distances[edge.0].atan2(self.com_height)
    }

    /// Smallest tipping angle over the edges.
    pub fn min_tip_angle(&self) -> f64 {
        self.edges()
            .map(|k| self.tip_angle(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// The same face with its table-frame polygon replaced by `polygon` (same vertices, each
    /// moved: a toleranced part), its edge distances and stability recomputed with `band`. The
    /// face plane, rotation, centre-of-mass height and neighbours are kept.
    pub fn with_polygon(&self, polygon: Vec<Point2<f64>>, band: &StabilityBand) -> RestingFace {
        let edge_distances = edge_distances(&polygon);
        let (barrier, stability) = classify(&edge_distances, self.com_height, band);
        RestingFace {
            stability,
            barrier,
            drain: None,
            polygon,
            edge_distances,
            ..self.clone()
        }
    }

    /// Length of edge k.
    pub fn edge_length(&self, edge: EdgeId) -> f64 {
        let (a, b) = self.ends(edge);
        (self.polygon[b] - self.polygon[a]).norm()
    }

    /// How far a part tolerance `eps` may turn edge k's normal, radians: each end of the edge
    /// may move by `eps` (0 for the mesh as drawn).
    pub fn edge_turn(&self, k: EdgeId, eps: f64) -> f64 {
        if eps == 0.0 {
            return 0.0;
        }
        (2.0 * eps / self.edge_length(k).max(f64::MIN_POSITIVE)).min(std::f64::consts::PI)
    }

    /// How far a part tolerance `eps` may turn the face's table frame, radians: the turn of its
    /// longest edge, the one a real part's outline fixes best (0 for the mesh as drawn).
    pub fn frame_turn(&self, eps: f64) -> f64 {
        self.edges()
            .map(|k| self.edge_turn(k, eps))
            .fold(std::f64::consts::PI, f64::min)
    }

    /// Unit direction of edge k in the table frame.
    pub fn edge_direction(&self, edge: EdgeId) -> Vector2<f64> {
        let (a, b) = self.ends(edge);
        let (a, b) = (self.polygon[a], self.polygon[b]);
        (b - a).normalize()
    }

    /// Maps a part-frame point into the table frame (z is the height above the table).
    pub fn to_table(&self, com: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
        let q = self.rotation * (p - com);
        Point3::new(q.x, q.y, q.z + self.com_height)
    }
}

/// A rigid transform as a 4×4 matrix, row-major (`m[row][column]`), acting on column vectors
/// `[x, y, z, 1]`: `p' = R p + t` with R in the top-left 3×3 block and t in the last column.
pub type Transform = [[f64; 4]; 4];

/// `m` applied to point `p`.
pub fn transform_point(m: &Transform, p: &Point3<f64>) -> Point3<f64> {
    let row = |r: usize| m[r][0] * p.x + m[r][1] * p.y + m[r][2] * p.z + m[r][3];
    Point3::new(row(0), row(1), row(2))
}

/// The [`Transform`] of `p ↦ rotation · p + translation`.
fn transform(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Transform {
    let mut m = [[0.0; 4]; 4];
    for (r, row) in m.iter_mut().take(3).enumerate() {
        for (c, x) in row.iter_mut().take(3).enumerate() {
            *x = rotation[(r, c)];
        }
        row[3] = translation[r];
    }
    m[3][3] = 1.0;
    m
}

impl RestingFace {
    /// The rigid transform from the part frame to this face's table frame (module doc), for
    /// centre of mass `com`: `p ↦ R (p − com) + h e_z`, as [`RestingFace::to_table`] maps points.
    pub fn table_transform(&self, com: &Point3<f64>) -> Transform {
        let r = self.rotation.matrix();
        let t = Vector3::new(0.0, 0.0, self.com_height) - r * com.coords;
        transform(r, &t)
    }

    /// The rigid transform from the part frame to the jaw frame of edge `edge` (module doc): the
    /// table frame turned about z so that the edge runs along +x, shifted to the edge's first
    /// vertex.
    pub fn jaw_transform(&self, com: &Point3<f64>, edge: EdgeId) -> Transform {
        let d = self.edge_direction(edge);
        let turn = Matrix3::new(d.x, d.y, 0.0, -d.y, d.x, 0.0, 0.0, 0.0, 1.0);
        let a = self.polygon[edge.0];
        let r = turn * self.rotation.matrix();
        let t = turn * (Vector3::new(-a.x, -a.y, self.com_height) - self.rotation * com.coords);
        transform(&r, &t)
    }
}

/// The table-frame x axis for a face with outward normal `n` (see the module doc).
pub fn table_x_axis(n: &Vector3<f64>) -> Vector3<f64> {
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let up = -n;
    let e = axes
        .into_iter()
        .find(|e| e.dot(n).abs() < 0.9)
        .expect("|n·e| ≥ 0.9 holds for at most one axis of a unit vector");
    (e - up * e.dot(&up)).normalize()
}

/// Expresses hull face `face` in its table frame and classifies it against `band`.
pub fn resting_face(
    hull: &Polyhedron,
    com: &Point3<f64>,
    face: FaceId,
    band: &StabilityBand,
) -> RestingFace {
    resting_face_in(
        hull,
        com,
        face,
        table_rotation(&hull.face(face).normal),
        band,
        &mut Vec::new(),
    )
}

/// The rotation from the part frame to the table frame of a face with outward normal `n`: rows
/// x = [`table_x_axis`], y = z × x, z = −n.
fn table_rotation(n: &Vector3<f64>) -> Rotation3<f64> {
    let z = -n;
    let x = table_x_axis(n);
    let y = z.cross(&x);
    Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
        x.transpose(),
        y.transpose(),
        z.transpose(),
    ]))
}

/// [`resting_face`] with the face's table rotation given (it depends on the face alone, so a
/// landscape at another centre of mass takes it from the first) and a buffer for the boundary.
fn resting_face_in(
    hull: &Polyhedron,
    com: &Point3<f64>,
    face: FaceId,
    rotation: Rotation3<f64>,
    band: &StabilityBand,
    pts: &mut Vec<(Point2<f64>, VertexId, FaceId)>,
) -> RestingFace {
    let f = hull.face(face);
    let n = f.normal;
    let com_height = f.offset - n.dot(&com.coords);
    // Outside-counter-clockwise is clockwise seen from above: reverse the loop.
    let m = f.vertices.len();
    pts.clear();
    pts.extend((0..m).map(|i| {
        let k = m - 1 - i;
        let v = f.vertices[k];
        let q = rotation * (hull.vertices[v] - com);
        // Reversed edge k → k+1 in the table is face edge (k−1 → k) reversed.
        (Point2::new(q.x, q.y), v, f.neighbours[(k + m - 1) % m])
    }));
    convexify(pts, band.simplify);
    let start = first_by_polar(pts.iter().map(|p| &p.0));
    pts.rotate_left(start);
    let polygon: Vec<Point2<f64>> = pts.iter().map(|p| p.0).collect();
    let edge_distances = edge_distances(&polygon);
    let (barrier, stability) = classify(&edge_distances, com_height, band);
    RestingFace {
        face,
        normal: n,
        rotation,
        com_height,
        hull_vertices: pts.iter().map(|p| p.1).collect(),
        neighbours: pts.iter().map(|p| p.2).collect(),
        polygon,
        edge_distances,
        barrier,
        stability,
        drain: None,
    }
}

/// Reduces a face's table-frame boundary to its strictly convex support polygon.
///
/// The part rests on the convex hull of the face's contact points. A merged hull face is convex
/// only up to the merging tolerances, so its projected boundary can have vertices a hair inside the
/// line of their neighbours, or (where near-coplanar triangles were merged around a slightly lower
/// one) a reflex corner; push functions and stability are defined on the strictly convex polygon.
/// A reflex vertex is always dropped. A convex vertex is dropped when it, and every vertex dropped
/// before between its two neighbours, lies within `limit` outside the segment joining them: the
/// polygon then stays within `limit` of the contact points however many vertices go (a finely
/// faceted curve is not flattened step by step). The merged edge keeps the neighbouring face of
/// the longer of the two edges it replaces (the one the part tips over when it tips about that
/// side).
fn convexify(pts: &mut Vec<(Point2<f64>, VertexId, FaceId)>, limit: f64) {
    // dropped[i]: the vertices dropped between pts[i] and pts[i + 1].
    let mut dropped: Vec<Vec<Point2<f64>>> = vec![Vec::new(); pts.len()];
    // Signed distance of q to the left of a→c: negative outside a counter-clockwise polygon.
    let left = |a: Point2<f64>, c: Point2<f64>, q: Point2<f64>| {
        let ac = c - a;
        let len = ac.norm();
        if len > 0.0 {
            (ac.x * (q.y - a.y) - ac.y * (q.x - a.x)) / len
        } else {
            0.0
        }
    };
    let mut k = 0;
    let mut since_change = 0;
    while pts.len() > 3 && since_change < pts.len() {
        let m = pts.len();
        let i = k % m;
        let prev = (i + m - 1) % m;
        let (a, b, c) = (pts[prev].0, pts[i].0, pts[(i + 1) % m].0);
        let offset = left(a, c, b);
        let drop = offset >= 0.0
            || (-offset <= limit
                && dropped[prev]
                    .iter()
                    .chain(&dropped[i])
                    .all(|&q| -left(a, c, q) <= limit));
        if drop {
            // Edge prev→i and edge i→i+1 become prev→i+1.
            if (b - a).norm() < (c - b).norm() {
                pts[prev].2 = pts[i].2;
            }
            let mut moved = std::mem::take(&mut dropped[i]);
            dropped[prev].push(b);
            dropped[prev].append(&mut moved);
            pts.remove(i);
            dropped.remove(i);
            since_change = 0;
            k = if i == 0 { 0 } else { i - 1 };
        } else {
            since_change += 1;
            k = (k + 1) % pts.len();
        }
    }
}

/// The corners of a convex face that its contact polygon keeps at accuracy `limit`, by
/// [`convexify`]'s rule: `ring` is the face's boundary, counter-clockwise about its outward normal
/// `normal`. Indices into `ring`, in its order. The simulator lays its face pads on them
/// (`simulation::face_pads`).
pub(crate) fn contact_corners(
    ring: &[Vector3<f64>],
    normal: &Vector3<f64>,
    limit: f64,
) -> Vec<usize> {
    // The face seen from outside (the table frame of the opposite face), where the ring runs
    // counter-clockwise as it is.
    let rotation = table_rotation(&-normal);
    let mut pts: Vec<(Point2<f64>, VertexId, FaceId)> = ring
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let q = rotation * p;
            (Point2::new(q.x, q.y), VertexId(k), FaceId(0))
        })
        .collect();
    convexify(&mut pts, limit);
    pts.iter().map(|p| p.1 .0).collect()
}

/// Index of the point with the smallest [`polar`] angle (the first of equal ones; 0 for none).
///
/// The same as taking the minimum of every point's angle, with fewer `atan2`s (a third of the time
/// of a landscape went to them): a point strictly inside quadrant q has an angle in
/// (q·π/2, (q + 1)·π/2), so when the lowest occupied quadrant's minimum lies clearly below its
/// upper end, no point of a later quadrant can reach it, nor tie with it. Within that quadrant
/// only the points whose [`diamond_angle`] is within `CLEAR` of the least are measured (the key
/// grows by at most one per radian, so the others lie more than `CLEAR` above the minimum).
/// Points on an axis are always measured.
fn first_by_polar<'p>(points: impl Iterator<Item = &'p Point2<f64>> + Clone) -> usize {
    // Far above the rounding of atan2 and of adding 2π, far below a quarter turn.
    const CLEAR: f64 = 1e-9;
    let quadrant = |p: &Point2<f64>| match (p.x > 0.0, p.y > 0.0, p.x < 0.0, p.y < 0.0) {
        (true, true, _, _) => Some(0),
        (_, true, true, _) => Some(1),
        (_, _, true, true) => Some(2),
        (true, _, _, true) => Some(3),
        _ => None,
    };
    let first = |keep: &dyn Fn(&Point2<f64>) -> bool| {
        points
            .clone()
            .enumerate()
            .filter(|(_, p)| keep(p))
            .map(|(i, p)| (polar(p), i))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
    };
    if let Some(q) = points.clone().filter_map(quadrant).min() {
        let least = points
            .clone()
            .filter(|p| quadrant(p) == Some(q))
            .map(|p| diamond_angle(p.x, p.y))
            .fold(f64::INFINITY, f64::min);
        let upper = f64::from(q + 1) * std::f64::consts::FRAC_PI_2 - CLEAR;
        let candidate = |p: &Point2<f64>| {
            quadrant(p).is_none_or(|r| r == q && diamond_angle(p.x, p.y) <= least + CLEAR)
        };
        if let Some((angle, i)) = first(&candidate) {
            if angle < upper {
                return i;
            }
        }
    }
    first(&|_| true).map_or(0, |(_, i)| i)
}

/// The "diamond angle" of a nonzero direction (x, y): a cheap key in [0, 4) increasing with its
/// polar angle in [0, 2π), q + (its position in quadrant q), with slope between 1/2 and 1 per
/// radian. Used to rule out candidates for a smallest angle without an `atan2` each.
pub(crate) fn diamond_angle(x: f64, y: f64) -> f64 {
    let sum = x.abs() + y.abs();
    if y >= 0.0 {
        if x >= 0.0 {
            y / sum
        } else {
            1.0 - x / sum
        }
    } else if x < 0.0 {
        2.0 - y / sum
    } else {
        3.0 + x / sum
    }
}

fn polar(p: &Point2<f64>) -> f64 {
    let a = p.y.atan2(p.x);
    if a < 0.0 {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

/// Every hull face in its table frame, indexed by face id, classified against `band`.
pub fn resting_faces(
    hull: &Polyhedron,
    com: &Point3<f64>,
    band: &StabilityBand,
) -> Vec<RestingFace> {
    let mut pts = Vec::new();
    hull.faces
        .iter()
        .map(|f| resting_face_in(hull, com, f.id, table_rotation(&f.normal), band, &mut pts))
        .collect()
}

/// [`resting_faces`] at centre of mass `com` of the hull whose faces at some centre of mass are
/// `faces` (in face order). Moving the centre of mass translates each face's table-frame polygon
/// (the table frame's origin is the projected centre of mass) and leaves its table rotation and
/// its support polygon's vertices as they were (the reduction to a strictly convex polygon does
/// not depend on where the origin is), so only those vertices are placed again; only the
/// first vertex, the one of least polar angle about the new origin, is chosen again. A Monte
/// Carlo draw of the centre of mass builds one such landscape, and reducing every polygon again
/// dominated it.
pub(crate) fn resting_faces_like(
    hull: &Polyhedron,
    faces: &[RestingFace],
    com: &Point3<f64>,
    band: &StabilityBand,
) -> Vec<RestingFace> {
    faces
        .iter()
        .map(|rf| resting_face_moved(hull, rf, com, band))
        .collect()
}

/// Face `rf` of the hull with the centre of mass moved to `com` ([`resting_faces_like`]).
fn resting_face_moved(
    hull: &Polyhedron,
    rf: &RestingFace,
    com: &Point3<f64>,
    band: &StabilityBand,
) -> RestingFace {
    let f = hull.face(rf.face);
    let com_height = f.offset - f.normal.dot(&com.coords);
    // The support polygon's vertices in the frame whose origin is `com` projected, computed as
    // `resting_face_in` computes them.
    let moved: Vec<Point2<f64>> = rf
        .hull_vertices
        .iter()
        .map(|&v| {
            let q = rf.rotation * (hull.vertices[v] - com);
            Point2::new(q.x, q.y)
        })
        .collect();
    let start = first_by_polar(moved.iter());
    let rotated = |v: &[Point2<f64>]| {
        let mut v = v.to_vec();
        v.rotate_left(start);
        v
    };
    let polygon = rotated(&moved);
    let mut hull_vertices = rf.hull_vertices.clone();
    hull_vertices.rotate_left(start);
    let mut neighbours = rf.neighbours.clone();
    neighbours.rotate_left(start);
    let edge_distances = edge_distances(&polygon);
    let (barrier, stability) = classify(&edge_distances, com_height, band);
    RestingFace {
        face: rf.face,
        normal: rf.normal,
        rotation: rf.rotation,
        com_height,
        hull_vertices,
        neighbours,
        polygon,
        edge_distances,
        barrier,
        stability,
        drain: None,
    }
}

/// Signed distance from the origin (the projected centre of mass) to each edge's line of a
/// counter-clockwise polygon, positive inside.
fn edge_distances(polygon: &[Point2<f64>]) -> Vec<f64> {
    let m = polygon.len();
    (0..m)
        .map(|k| {
            let a = polygon[k];
            let e = polygon[(k + 1) % m] - a;
            // Inward normal of a counter-clockwise polygon is the edge rotated left.
            (Vector2::new(-e.y, e.x) / e.norm()).dot(&(Point2::origin() - a))
        })
        .collect()
}

/// The barrier √(d² + h²) − h over the nearest edge line (negative outside), and the face's
/// stability: stable when the projection lies inside by more than `band.edge`, unstable when it
/// lies outside by more than that, marginal between.
fn classify(edge_distances: &[f64], com_height: f64, band: &StabilityBand) -> (f64, Stability) {
    let min_d = edge_distances.iter().copied().fold(f64::INFINITY, f64::min);
    let barrier = min_d.signum() * (min_d.hypot(com_height) - com_height);
    let stability = if min_d > band.edge {
        Stability::Stable
    } else if min_d >= -band.edge {
        Stability::Marginal
    } else {
        Stability::Unstable
    };
    (barrier, stability)
}

/// One of `special` (with probability 0.4) or a value uniform in [−1, 1): the coordinates of the
/// unit tests of the cheap angle keys, which must meet zeros, near-zeros and repeats.
#[cfg(test)]
pub(crate) fn special_or_uniform(rng: &mut impl rand::Rng, special: &[f64]) -> f64 {
    if rng.random_bool(0.4) {
        special[rng.random_range(0..special.len())]
    } else {
        rng.random_range(-1.0..1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::box_hull;

    #[test]
    fn the_first_point_by_polar_angle_is_the_one_a_full_scan_finds() {
        use rand::{Rng, SeedableRng};
        let full = |pts: &[Point2<f64>]| {
            (0..pts.len())
                .min_by(|&a, &b| polar(&pts[a]).total_cmp(&polar(&pts[b])).then(a.cmp(&b)))
                .unwrap_or(0)
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        // Points on the axes (signed zeros too), a hair off them, repeated, and at random.
        let special = [0.0, -0.0, 1e-300, -1e-300, 1e-12, -1e-12, 1.0, -1.0];
        for case in 0..4000 {
            let n = 1 + case % 9;
            let mut pts: Vec<Point2<f64>> = (0..n)
                .map(|_| {
                    Point2::new(
                        special_or_uniform(&mut rng, &special),
                        special_or_uniform(&mut rng, &special),
                    )
                })
                .collect();
            // Scaled copies: equal angles whose keys and atan2s round apart.
            if n > 1 && rng.random_bool(0.3) {
                pts[n - 1] = pts[0] * rng.random_range(0.3..3.0);
            }
            assert_eq!(first_by_polar(pts.iter()), full(&pts), "{pts:?}");
        }
        assert_eq!(first_by_polar([].iter()), 0);
    }

    #[test]
    fn box_faces_are_stable_with_hand_derived_frames() {
        let (a, b, c) = (1.0, 2.0, 3.0);
        let h = box_hull(a, b, c);
        let com = Point3::new(a / 2.0, b / 2.0, c / 2.0);
        let faces = resting_faces(
            &h,
            &com,
            &StabilityBand::numerical(&h, &Tolerances::default()),
        );
        for rf in &faces {
            assert_eq!(rf.stability, Stability::Stable);
            // The face lies on z = 0 and the COM above it at the half-extent along the normal.
            let ext = Vector3::new(a, b, c).dot(&rf.normal.abs()) / 2.0;
            assert!((rf.com_height - ext).abs() < 1e-12);
            for &v in &rf.hull_vertices {
                assert!(rf.to_table(&com, &h.vertices[v]).z.abs() < 1e-12);
            }
            // Counter-clockwise seen from above: positive signed area.
            let m = rf.len();
            let area: f64 = (0..m)
                .map(|k| {
                    let (p, q) = (rf.polygon[k], rf.polygon[(k + 1) % m]);
                    p.x * q.y - p.y * q.x
                })
                .sum::<f64>()
                / 2.0;
            assert!((area - h.face(rf.face).area).abs() < 1e-12);
            // Margin = half the smaller in-plane extent; tip angle atan(margin / height).
            let mut inplane: Vec<f64> = [a, b, c]
                .iter()
                .zip(rf.normal.iter())
                .filter(|(_, n)| n.abs() < 0.5)
                .map(|(e, _)| e / 2.0)
                .collect();
            inplane.sort_by(f64::total_cmp);
            assert!((rf.stability_margin() - inplane[0]).abs() < 1e-12);
            assert!((rf.min_tip_angle() - (inplane[0] / ext).atan()).abs() < 1e-12);
        }
    }

    #[test]
    fn com_outside_and_on_edge_are_classified() {
        let h = box_hull(1.0, 1.0, 1.0);
        let tol = Tolerances::default();
        // COM exactly above the edge x = 1 of the bottom face: marginal there.
        let com = Point3::new(1.0, 0.5, 0.5);
        let bottom = h.faces.iter().find(|f| f.normal.z < -0.5).unwrap().id;
        assert_eq!(
            resting_face(&h, &com, bottom, &StabilityBand::numerical(&h, &tol)).stability,
            Stability::Marginal
        );
        let com = Point3::new(1.2, 0.5, 0.5);
        assert_eq!(
            resting_face(&h, &com, bottom, &StabilityBand::numerical(&h, &tol)).stability,
            Stability::Unstable
        );
    }

    #[test]
    fn x_axis_choice_is_the_documented_one() {
        // Bottom face of a box: normal −z, x axis = part x.
        assert!((table_x_axis(&-Vector3::z()) - Vector3::x()).norm() < 1e-15);
        // Face with normal +x: part x is excluded (|x·n| = 1), so part y projected.
        assert!((table_x_axis(&Vector3::x()) - Vector3::y()).norm() < 1e-15);
    }
}
