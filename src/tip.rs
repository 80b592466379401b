//! Tipping a resting part over one edge of its resting face: transitional angles, tilt limits and
//! where the part comes to rest (the paper's §II.B, "Transitional Angle" and the Stable-state
//! Transference Mapping f, Eq. 2).
//!
//! The part rests on face F and is tilted about edge e of F (the edge lying along the jaw), lifting F
//! off the table. With d the distance from the projected centre of mass to e's line and h the
//! centre-of-mass height, the centre of mass passes vertically over e at the **transitional angle**
//! θ = atan(d / h) (paper, after Erdmann et al. 1993). The tilt cannot exceed the **limit** at which
//! the face G across e reaches the table, acos(n_F · n_G). Then, as in Eq. 2:
//!
//! * tilted by less than θ and released, the part falls back onto F, e still along the jaw;
//! * tilted past θ (possible only when θ < limit) it falls onto G; if G is not a stable face it keeps
//!   rolling quasi-statically ([`crate::pose::rolling`], the same implementation the pose estimators
//!   use) until it rests on a stable face;
//! * a tilt within [`Tolerances::angle`](crate::Tolerances) of θ is a tie: the outcome is noise.
//!
//! **The turn after a tip.** The pivot edge lies along the jaw line. Straight after falling onto G,
//! that edge is an edge of G whose outward normal (in G's table frame) points back where F was,
//! opposite the jaw-side normal e had on F. We carry this direction through any further rolling by
//! composing the rotations of the rolling trace (each leg turns the part about a fixed horizontal
//! axis), so after the tip the **jaw direction** is known in the final face's table frame as the
//! polar angle `turn`; `edge` names the final face's edge whose outward normal has that direction,
//! when one does (always, when the part does not roll on after landing on G).

use nalgebra::{Rotation3, Unit, Vector2, Vector3};
use serde::Serialize;

use crate::hull::FaceId;
use crate::pose::rolling::{Landscape, Rest, Start};
use crate::pose::RestingFace;

/// Tipping about one edge of a resting face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipEdge {
    /// Edge index in the resting face's table-frame polygon.
    pub edge: usize,
    /// Transitional angle atan(d / h), radians.
    pub theta: f64,
    /// Largest physically possible tilt about this edge (the face across it reaches the table).
    pub limit: f64,
    /// Whether tipping over is possible at all (θ below the limit).
    pub reachable: bool,
    /// The hull face across the edge, which touches the table first.
    pub over: FaceId,
    /// Where the part rests after tipping past θ (or the original face if not reachable).
    pub destination: Landing,
}

/// Where, and how turned, a part comes to rest after a tip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landing {
    /// The end of the rolling trace.
    pub rest: Rest,
    /// The stable face it rests on (None when the trace ended marginal).
    pub face: Option<FaceId>,
    /// Edge of `face` along the jaw line afterwards, when one edge has the jaw direction.
    pub edge: Option<usize>,
    /// Polar angle, in `face`'s table frame, of the outward normal of the jaw line's edge.
    pub turn: Option<f64>,
    /// The part kept rolling after landing on the face across the pivot edge.
    pub rolled_on: bool,
}

/// Outward unit normal of edge k of a counter-clockwise polygon.
pub fn edge_outward_normal(rf: &RestingFace, k: usize) -> Vector2<f64> {
    let e = rf.edge_direction(k);
    Vector2::new(e.y, -e.x)
}

/// Tipping data for every edge of resting face `face`.
pub fn tip_edges(land: &Landscape, face: FaceId) -> Vec<TipEdge> {
    (0..land.faces[face.0].len())
        .map(|k| tip_edge(land, face, k))
        .collect()
}

/// Transitional angle θ, tilt limit and whether tipping is possible about `edge` of `face`,
/// without tracing the landing (cheap).
pub fn transitional(land: &Landscape, face: FaceId, edge: usize) -> (f64, f64, bool) {
    let rf = &land.faces[face.0];
    let theta = rf.tip_angle(edge);
    let nf = land.hull.face(face).normal;
    let ng = land.hull.face(rf.neighbours[edge]).normal;
    let limit = nf.dot(&ng).clamp(-1.0, 1.0).acos();
    (theta, limit, theta < limit - land.tolerances().angle)
}

/// Tipping data for edge `edge` of resting face `face`.
pub fn tip_edge(land: &Landscape, face: FaceId, edge: usize) -> TipEdge {
    let rf = &land.faces[face.0];
    let over = rf.neighbours[edge];
    let (theta, limit, reachable) = transitional(land, face, edge);
    let destination = if reachable {
        land_after_tip(land, face, edge)
    } else {
        Landing {
            rest: Rest::Face { face },
            face: Some(face),
            edge: Some(edge),
            turn: Some(polar(&edge_outward_normal(rf, edge))),
            rolled_on: false,
        }
    };
    TipEdge {
        edge,
        theta,
        limit,
        reachable,
        over,
        destination,
    }
}

/// Follows the part from tipping over `edge` of `face` to rest, carrying the jaw direction along.
pub fn land_after_tip(land: &Landscape, face: FaceId, edge: usize) -> Landing {
    let rf = &land.faces[face.0];
    let over = rf.neighbours[edge];
    let trace = land.descend(Start::Face(over));
    // World = the table frame of `face`. The jaw-side outward normal of the pivot edge, flipped,
    // is the direction the landed face's edge normal takes.
    let nu = edge_outward_normal(rf, edge);
    let jaw_dir = Vector3::new(-nu.x, -nu.y, 0.0);
    let down = -Vector3::z();
    let mut r = *rf.rotation.matrix();
    // First leg: from the face normal of `face` to that of `over`, then the rolling legs.
    for wp in &trace.waypoints {
        let a = r * wp.down;
        if let Some(axis) = Unit::try_new(a.cross(&down), 1e-300) {
            let angle = a.dot(&down).clamp(-1.0, 1.0).acos();
            r = *Rotation3::from_axis_angle(&axis, angle).matrix() * r;
        }
    }
    let Rest::Face { face: rest_face } = trace.rest else {
        return Landing {
            rest: trace.rest,
            face: None,
            edge: None,
            turn: None,
            rolled_on: trace.waypoints.len() > 1,
        };
    };
    let target = &land.faces[rest_face.0];
    // world = Rz(γ)·T_D  ⇒  a world direction w has table-frame coordinates T_D·Rᵀ·w.
    let in_target = target.rotation.matrix() * r.transpose() * jaw_dir;
    let dir = Vector2::new(in_target.x, in_target.y).normalize();
    let turn = polar(&dir);
    // The landed polygon comes from a merged face whose normal may deviate from its triangles by
    // up to `coplanar_angle`, so the carried jaw direction matches an edge normal only to that
    // accuracy (the paper's hexahedron, coordinates rounded to 1e-6, is off by 1.4e-7 rad).
    let tols = land.tolerances();
    let tol = tols.angle.max(tols.coplanar_angle);
    // Landed on the face across the pivot without rolling on: the pivot edge itself lies along
    // the jaw, found by its hull vertices (exact, also when the polygons are toleranced and the
    // two faces' copies of the edge no longer have parallel normals). Otherwise by direction.
    let rolled_on = trace.waypoints.len() > 1;
    let m = rf.len();
    let pivot = [rf.hull_vertices[edge], rf.hull_vertices[(edge + 1) % m]];
    let n = target.len();
    let by_identity = (!rolled_on && rest_face == over)
        .then(|| {
            (0..n).find(|&k| {
                let e = [target.hull_vertices[k], target.hull_vertices[(k + 1) % n]];
                e == [pivot[1], pivot[0]] || e == pivot
            })
        })
        .flatten();
    let edge = by_identity.or_else(|| {
        (0..n).find(|&k| {
            let nv = edge_outward_normal(target, k);
            (nv.x * dir.y - nv.y * dir.x).abs() <= tol.sin().max(tol) && nv.dot(&dir) > 0.0
        })
    });
    Landing {
        rest: trace.rest,
        face: Some(rest_face),
        edge,
        turn: Some(turn),
        rolled_on,
    }
}

/// Polar angle in [0, 2π).
pub fn polar(v: &Vector2<f64>) -> f64 {
    let a = v.y.atan2(v.x);
    if a < 0.0 {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

/// Outcome of tilting by `tilt` about `edge` of `face` and releasing (Eq. 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum TiltOutcome {
    /// Below θ (or tipping impossible): back on the same face, same edge along the jaw.
    Stays,
    /// Past θ: the part tips and lands.
    Tips(Landing),
    /// Within tolerance of θ: undecided.
    Tie,
}

/// The Stable-state Transference Mapping f (paper Eq. 2) for one tilt.
pub fn tilt(land: &Landscape, face: FaceId, edge: usize, tilt: f64) -> TiltOutcome {
    let (theta, _, reachable) = transitional(land, face, edge);
    tilt_past(theta, reachable, tilt, land.tolerances().angle, || {
        land_after_tip(land, face, edge)
    })
}

/// [`tilt`] from the edge's transitional angle `theta` and reachability ([`transitional`]), with
/// the landing computed by `landing` only when the part tips: the landing does not depend on the
/// tilt, so a caller replaying many tilts about one edge computes it once.
pub fn tilt_past(
    theta: f64,
    reachable: bool,
    tilt: f64,
    angle_tol: f64,
    landing: impl FnOnce() -> Landing,
) -> TiltOutcome {
    if !reachable || tilt < theta - angle_tol {
        TiltOutcome::Stays
    } else if tilt <= theta + angle_tol {
        TiltOutcome::Tie
    } else {
        TiltOutcome::Tips(landing())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::{box_hull, convex_hull};
    use crate::Tolerances;
    use nalgebra::Point3;

    #[test]
    fn box_tips_onto_the_neighbour_with_hand_derived_angles() {
        let (a, b, c) = (1.0, 2.0, 3.0);
        let h = box_hull(a, b, c);
        let land = Landscape::new(
            &h,
            Point3::new(a / 2.0, b / 2.0, c / 2.0),
            &Tolerances::default(),
        );
        let bottom = h.faces.iter().find(|f| f.normal.z < -0.5).unwrap().id;
        for t in tip_edges(&land, bottom) {
            let rf = &land.faces[bottom.0];
            let len = (rf.polygon[(t.edge + 1) % 4] - rf.polygon[t.edge]).norm();
            // An edge of length b lies at distance a/2 from the centre, and vice versa; h = c/2.
            let d = if (len - b).abs() < 1e-9 {
                a / 2.0
            } else {
                b / 2.0
            };
            assert!((t.theta - (d / (c / 2.0)).atan()).abs() < 1e-12);
            assert!((t.limit - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            assert!(t.reachable);
            let landing = &t.destination;
            assert_eq!(landing.face, Some(t.over));
            assert!(!landing.rolled_on);
            // The pivot edge is the landed face's jaw-line edge: same length, its normal points back.
            let g = &land.faces[t.over.0];
            let k = landing.edge.expect("pivot edge along the jaw");
            let glen = (g.polygon[(k + 1) % 4] - g.polygon[k]).norm();
            assert!((glen - len).abs() < 1e-12);
            let pivot = (rf.hull_vertices[t.edge], rf.hull_vertices[(t.edge + 1) % 4]);
            let gk = (g.hull_vertices[k], g.hull_vertices[(k + 1) % 4]);
            assert_eq!(gk, (pivot.1, pivot.0));
        }
    }

    #[test]
    fn tilt_below_theta_stays_and_past_theta_tips() {
        let h = box_hull(1.0, 1.0, 1.0);
        let land = Landscape::new(&h, Point3::new(0.5, 0.5, 0.5), &Tolerances::default());
        let f = FaceId(0);
        let quarter = std::f64::consts::FRAC_PI_4;
        assert_eq!(tilt(&land, f, 0, quarter - 0.01), TiltOutcome::Stays);
        assert_eq!(tilt(&land, f, 0, quarter), TiltOutcome::Tie);
        assert!(matches!(
            tilt(&land, f, 0, quarter + 0.01),
            TiltOutcome::Tips(_)
        ));
    }

    #[test]
    fn unreachable_tip_falls_back() {
        // Obtuse prism (see pose::rolling tests): the short side face is unstable, so from the base
        // the tilt about the edge shared with it would land the part on an unstable face with the
        // centre of mass still on the base side: θ exceeds the limit.
        let p = [
            (0.0, 0.0, 0.0),
            (4.0, 0.0, 0.0),
            (5.0, 0.0, 1.0),
            (0.0, 1.0, 0.0),
            (4.0, 1.0, 0.0),
            (5.0, 1.0, 1.0),
        ]
        .map(|(x, y, z)| Point3::new(x, y, z));
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        let land = Landscape::new(&h, Point3::new(3.0, 0.5, 1.0 / 3.0), &Tolerances::default());
        let base = h.faces.iter().find(|f| f.normal.z < -0.99).unwrap().id;
        let side_n = Vector3::new(1.0, 0.0, -1.0).normalize();
        let tips = tip_edges(&land, base);
        let to_side = tips
            .iter()
            .find(|t| (h.face(t.over).normal - side_n).norm() < 1e-9)
            .unwrap();
        // θ = atan(1 / (1/3)) = atan 3 ≈ 71.6°, limit = 45°.
        assert!((to_side.theta - 3.0f64.atan()).abs() < 1e-12);
        assert!((to_side.limit - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(!to_side.reachable);
        assert_eq!(to_side.destination.face, Some(base));
    }
}
