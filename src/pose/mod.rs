//! Stable resting poses of a part on a horizontal table.
//!
//! A part at rest on a table rests on a face of its convex hull. Hull face F is a **stable resting
//! face** iff the centre of mass projects strictly inside F (Goldberg et al. 1999, the paper's §I,
//! ref. 13). Where the projection lies within [`Tolerances::marginal`] × diagonal of an edge the
//! face is **marginal**: reported as such, never silently counted as stable or unstable.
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
//! Submodules: [`rolling`] (quasi-static rolling, the steepest descent of the centre of mass used by
//! both estimators and by tipping), [`solid_angle`] and [`gauss_map`] (pose probabilities), and
//! [`perturbed`] (their averages over an uncertain centre of mass).

use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector2, Vector3};
use serde::Serialize;

use crate::hull::{FaceId, Polyhedron};
use crate::tolerance::Tolerances;

pub mod gauss_map;
pub mod perturbed;
pub mod rolling;
pub mod solid_angle;

use rolling::{Landscape, Rest};

/// Probability of coming to rest on each hull face, from one estimator ([`solid_angle`],
/// [`gauss_map`], or their [`perturbed`] averages).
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
}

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
/// [`Tolerances::coverage`] cannot be rounding, and is reported rather than normalised away.
fn check_covered(p: &PoseProbabilities, tol: &Tolerances) -> Result<(), ProbabilityError> {
    let covered = p.total();
    if (covered - 1.0).abs() <= tol.coverage {
        Ok(())
    } else {
        Err(ProbabilityError::Uncovered {
            covered,
            allowed: tol.coverage,
        })
    }
}

/// How the centre of mass projects onto a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stability {
    /// Strictly inside, farther than the marginal band from every edge.
    Stable,
    /// Within the marginal band of an edge: the decision is left to the user.
    Marginal,
    /// Outside: the part rolls off this face.
    Unstable,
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
    pub hull_vertices: Vec<usize>,
    /// `neighbours[k]` is the hull face across edge k (`polygon[k] → polygon[k + 1]`).
    pub neighbours: Vec<FaceId>,
    /// Signed distance from the projected centre of mass to each edge's line, positive inside.
    pub edge_distances: Vec<f64>,
    /// Whether the centre of mass projects inside.
    pub stability: Stability,
}

impl RestingFace {
    /// Number of edges (= vertices) of the polygon.
    pub fn len(&self) -> usize {
        self.polygon.len()
    }

    /// Always false: a face has at least three edges.
    pub fn is_empty(&self) -> bool {
        self.polygon.is_empty()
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
    pub fn tip_angle(&self, edge: usize) -> f64 {
        self.edge_distances[edge].atan2(self.com_height)
    }

    /// Smallest tipping angle over the edges.
    pub fn min_tip_angle(&self) -> f64 {
        (0..self.len())
            .map(|k| self.tip_angle(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// The same face with its table-frame polygon replaced by `polygon` (same vertices, each
    /// moved: a toleranced part), its edge distances and stability recomputed with the marginal
    /// band `band` (absolute length). The face plane, rotation, centre-of-mass height and
    /// neighbours are kept.
    pub fn with_polygon(&self, polygon: Vec<Point2<f64>>, band: f64) -> RestingFace {
        let edge_distances = edge_distances(&polygon);
        RestingFace {
            stability: classify(&edge_distances, band),
            polygon,
            edge_distances,
            ..self.clone()
        }
    }

    /// Unit direction of edge k in the table frame.
    pub fn edge_direction(&self, edge: usize) -> Vector2<f64> {
        let a = self.polygon[edge];
        let b = self.polygon[(edge + 1) % self.len()];
        (b - a).normalize()
    }

    /// Maps a part-frame point into the table frame (z is the height above the table).
    pub fn to_table(&self, com: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
        let q = self.rotation * (p - com);
        Point3::new(q.x, q.y, q.z + self.com_height)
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

/// Expresses hull face `face` in its table frame and classifies it.
pub fn resting_face(
    hull: &Polyhedron,
    com: &Point3<f64>,
    face: FaceId,
    tol: &Tolerances,
) -> RestingFace {
    resting_face_in(
        hull,
        com,
        face,
        table_rotation(&hull.face(face).normal),
        tol,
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
    tol: &Tolerances,
    pts: &mut Vec<(Point2<f64>, usize, FaceId)>,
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
    convexify(pts, tol.collinear_distance * hull.diagonal);
    let start = first_by_polar(pts.iter().map(|p| &p.0));
    pts.rotate_left(start);
    let polygon: Vec<Point2<f64>> = pts.iter().map(|p| p.0).collect();
    let edge_distances = edge_distances(&polygon);
    let stability = classify(&edge_distances, tol.marginal * hull.diagonal);
    RestingFace {
        face,
        normal: n,
        rotation,
        com_height,
        hull_vertices: pts.iter().map(|p| p.1).collect(),
        neighbours: pts.iter().map(|p| p.2).collect(),
        polygon,
        edge_distances,
        stability,
    }
}

/// Reduces a face's table-frame boundary to its strictly convex support polygon.
///
/// The part rests on the convex hull of the face's contact points. A merged hull face is convex
/// only up to the merging tolerances, so its projected boundary can have vertices a hair inside the
/// line of their neighbours, or (where near-coplanar triangles were merged around a slightly lower
/// one) a reflex corner; push functions and stability are defined on the strictly convex polygon.
/// A vertex is dropped while it is reflex or within `limit` of the segment joining its neighbours;
/// the merged edge keeps the neighbouring face of the longer of the two edges it replaces (the one
/// the part tips over when it tips about that side).
fn convexify(pts: &mut Vec<(Point2<f64>, usize, FaceId)>, limit: f64) {
    let mut k = 0;
    let mut since_change = 0;
    while pts.len() > 3 && since_change < pts.len() {
        let m = pts.len();
        let (a, b, c) = (pts[(k + m - 1) % m].0, pts[k % m].0, pts[(k + 1) % m].0);
        let ac = c - a;
        let len = ac.norm();
        // Signed distance of b to the left of a→c: negative for a strictly convex corner.
        let offset = if len > 0.0 {
            (ac.x * (b.y - a.y) - ac.y * (b.x - a.x)) / len
        } else {
            0.0
        };
        if -offset <= limit {
            let i = k % m;
            let prev = (i + m - 1) % m;
            // Edge prev→i and edge i→i+1 become prev→i+1.
            if (b - a).norm() < (c - b).norm() {
                pts[prev].2 = pts[i].2;
            }
            pts.remove(i);
            since_change = 0;
            k = if i == 0 { 0 } else { i - 1 };
        } else {
            since_change += 1;
            k = (k + 1) % pts.len();
        }
    }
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

/// Every hull face in its table frame, indexed by face id.
pub fn resting_faces(hull: &Polyhedron, com: &Point3<f64>, tol: &Tolerances) -> Vec<RestingFace> {
    let mut pts = Vec::new();
    hull.faces
        .iter()
        .map(|f| resting_face_in(hull, com, f.id, table_rotation(&f.normal), tol, &mut pts))
        .collect()
}

/// [`resting_faces`] at centre of mass `com` of the hull whose faces at some centre of mass are
/// `faces` (in face order): the table rotations, which do not depend on the centre of mass, are
/// taken from them.
pub(crate) fn resting_faces_like(
    hull: &Polyhedron,
    faces: &[RestingFace],
    com: &Point3<f64>,
    tol: &Tolerances,
) -> Vec<RestingFace> {
    let mut pts = Vec::new();
    faces
        .iter()
        .map(|rf| resting_face_in(hull, com, rf.face, rf.rotation, tol, &mut pts))
        .collect()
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

/// Stable when the centre of mass projects inside by more than `band`, marginal within it.
fn classify(edge_distances: &[f64], band: f64) -> Stability {
    let min_d = edge_distances.iter().copied().fold(f64::INFINITY, f64::min);
    if min_d > band {
        Stability::Stable
    } else if min_d >= -band {
        Stability::Marginal
    } else {
        Stability::Unstable
    }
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
        let faces = resting_faces(&h, &com, &Tolerances::default());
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
            resting_face(&h, &com, bottom, &tol).stability,
            Stability::Marginal
        );
        let com = Point3::new(1.2, 0.5, 0.5);
        assert_eq!(
            resting_face(&h, &com, bottom, &tol).stability,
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
