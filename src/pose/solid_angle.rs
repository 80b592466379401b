//! The solid-angle quasi-static estimator of pose probabilities.
//!
//! Goldberg, Mirtich, Zhuang, Craig, Carlisle and Canny, "Part pose statistics: estimators and
//! experiments", IEEE Trans. Robotics and Automation 15(5), 1999 (the estimator trimesh's
//! `compute_stable_poses` evaluates on hull triangles). A part dropped in a uniformly random
//! orientation first touches the table with the hull face that the downward ray from the centre of
//! mass c crosses, so hull face F **arrives** with probability Ω_F / 4π, where Ω_F is the solid
//! angle F subtends at c. A stable face keeps its arrivals. An unstable face hands its share on to
//! the face where quasi-static rolling from it comes to rest, `Landscape::descend(Start::Face(F))`
//! ([`super::rolling`]): the part rolls **about the edge** of F whose point is nearest to the
//! projected centre of mass when that nearest point lies inside the edge (farther than
//! [`Tolerances::marginal`] × diagonal from its ends), and otherwise **pivots on the nearest
//! vertex** and follows the steepest descent of the centre of mass through the vertex's Gauss
//! region (crossing to a neighbouring vertex or rolling about an edge) until it reaches a face
//! normal; this repeats until a stable face is reached.
//!
//! A rolling that ends [`Rest::Marginal`](super::rolling::Rest::Marginal) (a marginal face, or the
//! centre of mass above an edge or a vertex) or [`Rest::Cycle`](super::rolling::Rest::Cycle) is not
//! followed further, nor assigned: its share is reported in [`PoseProbabilities::undecided`] with
//! the faces it came from.
//!
//! # Exact solid angles
//! Ω_F is exact up to rounding: the face polygon (vertices relative to c) is fan-triangulated and
//! the triangles' solid angles summed, each by Van Oosterom and Strackee's formula ("The solid angle
//! of a plane triangle", IEEE Trans. Biomedical Eng. 30(2), 1983):
//! tan(Ω/2) = a·(b×c) / (abc + (a·b)c + (a·c)b + (b·c)a).
//!
//! # Assumptions
//! Quasi-static rolling (no bouncing, no inertia); every initial orientation equally likely; the
//! centre of mass strictly inside the hull.
//!
//! # Complexity
//! O(Σ face sizes) for the solid angles plus, per face, the first leg of its rolling (to the next
//! face it reaches; the chains of faces are shared, `Landscape::face_rests`).

use nalgebra::{Point3, Vector3};

use super::rolling::Landscape;
use super::{check_covered, com_strictly_inside, PoseProbabilities, ProbabilityError};
use crate::hull::{FaceId, Polyhedron};
#[cfg(doc)]
use crate::tolerance::Tolerances;

/// Signed solid angle of the spherical triangle (a, b, c) seen from the origin (Van Oosterom and
/// Strackee 1983): positive when a, b, c turn counter-clockwise seen from outside, in (−2π, 2π).
/// The vectors need not be unit.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use sensorless::pose::triangle_solid_angle;
/// // One octant of the sphere: 4π / 8.
/// let o = triangle_solid_angle(&Vector3::x(), &Vector3::y(), &Vector3::z());
/// assert!((o - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// ```
pub fn triangle_solid_angle(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// Solid angle hull face `face` subtends at `point` (which must lie strictly inside the hull).
///
/// # Complexity
/// O(number of face vertices).
pub fn face_solid_angle(hull: &Polyhedron, point: &Point3<f64>, face: FaceId) -> f64 {
    let vs = &hull.face(face).vertices;
    let p = |k: usize| hull.vertices[vs[k]] - point;
    let a = p(0);
    // A convex face seen from inside: every fan triangle has the same orientation, so the signed
    // sum is the face's solid angle (and stays right for a slightly non-convex merged face).
    (1..vs.len() - 1)
        .map(|k| triangle_solid_angle(&a, &p(k), &p(k + 1)))
        .sum::<f64>()
        .abs()
}

/// Solid-angle quasi-static pose probabilities (see the module doc).
///
/// # Arguments
/// * `land` — the hull, centre of mass and rolling tracer.
///
/// # Returns
/// Per-face probabilities (zero for unstable and marginal faces) and the undecided share, summing to
/// 1; [`ProbabilityError::ComNotInside`] when the centre of mass is not strictly inside the hull,
/// [`ProbabilityError::Uncovered`] when the face solid angles do not add up to 4π.
///
/// # Complexity
/// O(Σ face sizes + F·L), F faces, L the cost of the first leg of a rolling trace.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::{hull::convex_hull, pose::Landscape, Tolerances};
/// use sensorless::pose::solid_angle_probabilities;
/// let mut pts = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { pts.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let cube = convex_hull(&pts, &tol).unwrap();
/// let land = Landscape::new(&cube, Point3::new(0.5, 0.5, 0.5), &tol);
/// let p = solid_angle_probabilities(&land).unwrap();
/// assert!(p.per_face.iter().all(|&q| (q - 1.0 / 6.0).abs() < 1e-12));
/// ```
pub fn solid_angle_probabilities(land: &Landscape) -> Result<PoseProbabilities, ProbabilityError> {
    com_strictly_inside(land)?;
    let four_pi = 4.0 * std::f64::consts::PI;
    let arrivals: Vec<f64> = land
        .hull
        .faces
        .iter()
        .map(|f| face_solid_angle(land.hull, &land.com, f.id) / four_pi)
        .collect();
    let mut p = PoseProbabilities::route(&land.face_rests(), &arrivals, &[]);
    check_covered(
        &mut p,
        land.tolerances(),
        land.part_tolerance().surface > 0.0,
    )?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull;
    use crate::tolerance::Tolerances;
    use std::f64::consts::PI;

    #[test]
    fn triangle_solid_angle_is_signed_and_matches_the_octant() {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        assert!((triangle_solid_angle(&x, &y, &z) - PI / 2.0).abs() < 1e-15);
        assert!((triangle_solid_angle(&x, &z, &y) + PI / 2.0).abs() < 1e-15);
        // Scaling the vectors leaves the solid angle unchanged.
        assert!(
            (triangle_solid_angle(&(x * 3.0), &(y * 0.5), &(z * 7.0)) - PI / 2.0).abs() < 1e-15
        );
    }

    #[test]
    fn square_seen_from_the_cube_centre_is_a_sixth_of_the_sphere() {
        let mut pts = Vec::new();
        for x in [0.0, 2.0] {
            for y in [0.0, 2.0] {
                for z in [0.0, 2.0] {
                    pts.push(Point3::new(x, y, z));
                }
            }
        }
        let h = convex_hull(&pts, &Tolerances::default()).unwrap();
        let c = Point3::new(1.0, 1.0, 1.0);
        for f in &h.faces {
            assert!((face_solid_angle(&h, &c, f.id) - 4.0 * PI / 6.0).abs() < 1e-14);
        }
    }
}
