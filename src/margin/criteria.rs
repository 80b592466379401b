//! Centre-of-mass margins of the paper's criteria, from the gradients of [`super::linearise`].
//!
//! * **Lemma.** Per stable face, the Orientation-fixed Strategy needs a unique minimum of
//!   φ_c over the face's vertices (condition (a); φ_a for (b)). φ_c(j) depends on O through the
//!   polar angle of v_j, so the minimum at vertex i changes when some φ_c(j) − φ_c(i) reaches 0:
//!   in the linearisation after a shift of (φ_c(j) − φ_c(i)) / ‖∇(φ_c(j) − φ_c(i))‖. The margin is
//!   the smallest such shift over j (the runner-up in value is not always the first to cross).
//! * **Theorem.** G_S(α_T) keeps its loop while α_T stays inside every face's basin (relative to
//!   its Orientation-fixed Edge; the breakpoints move with O) and every arc keeps its
//!   reachability (θ against the tilt limit); the loop's maximum stays unique while the largest θ
//!   stays above every other θ of the loop. Each gives a shift gap / ‖∇gap‖; the margin is the
//!   smallest.
//!
//! These are first-order distances: exact for the edge distances (linear in O), accurate to
//! O(ρ²) for the angles.

use serde::Serialize;

use super::linearise::{self, Linear};
use super::MarginError;
use crate::device::{Device, TiltModel};
use crate::hull::{FaceId, VertexId};
use crate::plan::PlanError;
use crate::planar::{push_function, wrap_tau};
use crate::pose::Landscape;
use crate::pose::Stability;
use crate::tip::transitional;
use crate::transfer::{FaceAfterStrategy, TransferGraph};

/// The angle of a Lemma condition: φ_c for (a), φ_a for (b).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LemmaAngle {
    /// φ_c, condition (a).
    #[serde(rename = "phi_c")]
    PhiC,
    /// φ_a, condition (b).
    #[serde(rename = "phi_a")]
    PhiA,
}

/// Margin of one face's unique minimum of φ_c (or φ_a).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceLemmaMargin {
    /// The face.
    pub face: FaceId,
    /// φ_c (condition (a)) or φ_a (condition (b)).
    pub angle: LemmaAngle,
    /// Hull vertex of the minimum.
    pub minimum_vertex: VertexId,
    /// Runner-up value minus the minimum (radians).
    pub gap: f64,
    /// Smallest centre-of-mass shift that makes another vertex's angle equal the minimum.
    pub com: f64,
    /// Hull vertex that catches up first.
    pub first_rival: Option<VertexId>,
}

/// Smallest shift closing `gap_j = values[j] − values[min]` over j ≠ min.
fn closing(values: &[Linear]) -> (usize, f64, f64, Option<usize>) {
    let imin = (0..values.len())
        .min_by(|&a, &b| values[a].value.total_cmp(&values[b].value))
        .expect("a face has vertices");
    let mut gap = f64::INFINITY;
    let mut best = (f64::INFINITY, None);
    for (j, v) in values.iter().enumerate().filter(|&(j, _)| j != imin) {
        let d = v.minus(&values[imin]);
        gap = gap.min(d.value);
        let n = d.grad.norm();
        let rho = if n > 0.0 { d.value / n } else { f64::INFINITY };
        if rho < best.0 {
            best = (rho, Some(j));
        }
    }
    (imin, gap, best.0, best.1)
}

/// Lemma margins of every stable face of `land`, φ_c then φ_a per face.
///
/// Errors: a stable face whose polygon the push function rejects.
pub fn lemma_margins(land: &Landscape) -> Result<Vec<FaceLemmaMargin>, MarginError> {
    let tol = land.tolerances();
    let mut out = Vec::new();
    for rf in land
        .faces
        .iter()
        .filter(|f| f.stability == Stability::Stable)
    {
        let pf = push_function(&rf.polygon, tol).map_err(|source| {
            MarginError::Model(PlanError::Planar {
                face: rf.face.0,
                source,
            })
        })?;
        for (angle, values) in [
            (
                LemmaAngle::PhiC,
                (0..rf.len())
                    .map(|j| linearise::phi_c(rf, &pf, j))
                    .collect::<Vec<_>>(),
            ),
            (
                LemmaAngle::PhiA,
                (0..rf.len())
                    .map(|j| linearise::phi_a(rf, &pf, j))
                    .collect(),
            ),
        ] {
            let (imin, gap, com, rival) = closing(&values);
            out.push(FaceLemmaMargin {
                face: rf.face,
                angle,
                minimum_vertex: rf.hull_vertices[imin],
                gap,
                com,
                first_rival: rival.map(|j| rf.hull_vertices[j]),
            });
        }
    }
    Ok(out)
}

/// Centre-of-mass margins of the Theorem's conditions for one graph G_S(α_T).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TheoremMargin {
    /// Largest θ on the loop minus the second largest (radians; ∞ for a one-arc loop).
    pub unique_max_gap: f64,
    /// Shift that makes another loop θ equal the largest.
    pub unique_max_com: f64,
    /// Shift that moves a basin boundary onto α_T (an arc changes its pivot edge).
    pub alpha_t_com: f64,
    /// Shift that changes an arc's reachability (θ reaches its tilt limit).
    pub reachability_com: f64,
    /// The smallest of the three.
    pub com: f64,
}

/// Margins of the Theorem's conditions (module doc) for `graph`, built from `faces` (the faces
/// after the Orientation-fixed Strategy). None when the graph does not have exactly one loop.
pub fn theorem_margin(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    graph: &TransferGraph,
    device: &Device,
) -> Option<TheoremMargin> {
    if graph.loops.len() != 1 || graph.undefined.is_some() {
        return None;
    }
    let ratio = |l: &Linear| {
        let n = l.grad.norm();
        if n > 0.0 {
            l.value / n
        } else {
            f64::INFINITY
        }
    };
    // Unique maximum on the loop.
    let loop_thetas: Vec<Linear> = graph.loops[0]
        .iter()
        .filter_map(|f| graph.arc_from(*f))
        .filter(|a| a.reachable)
        .map(|a| linearise::tip_angle(&land.faces[a.from.0], a.pivot_edge.0))
        .collect();
    let (unique_max_gap, unique_max_com) = if loop_thetas.len() < 2 {
        (f64::INFINITY, f64::INFINITY)
    } else {
        let neg: Vec<Linear> = loop_thetas.iter().map(Linear::neg).collect();
        let (_, gap, com, _) = closing(&neg);
        (gap, com)
    };
    // α_T inside every face's basin.
    let mut alpha_t_com = f64::INFINITY;
    for f in faces {
        let Some(arc) = graph.arc_from(f.face) else {
            continue;
        };
        let pf = f.push;
        let rf = &land.faces[f.face.0];
        let Some(idx) = pf.stable_edges.iter().position(|&e| e == arc.pivot_edge.0) else {
            continue;
        };
        let m = pf.stable_edges.len();
        let basin = pf.basins[idx];
        let x = pf.flush_jaw_angle(f.fixed_edge) + graph.alpha_t;
        let s_lo = wrap_tau(x - basin[0]);
        let lo = linearise::vertex_angle(rf, pf.breakpoints[(idx + m - 1) % m].vertex);
        let hi = linearise::vertex_angle(rf, pf.breakpoints[idx].vertex);
        let lo_gap = Linear {
            value: s_lo,
            grad: -lo.grad,
            vertex: lo.vertex,
        };
        let hi_gap = Linear {
            value: basin[1] - basin[0] - s_lo,
            grad: hi.grad,
            vertex: hi.vertex,
        };
        alpha_t_com = alpha_t_com.min(ratio(&lo_gap)).min(ratio(&hi_gap));
    }
    // Reachability of every arc: its transitional angle stays on its side of the limit (with
    // the rolling tilt, only for arcs that tip within the limit; the others' first breakpoints
    // lie beyond it and do not depend on this limit).
    let mut reachability_com = f64::INFINITY;
    for a in &graph.arcs {
        let (_, limit, reachable) = transitional(land, a.from, a.pivot_edge);
        if device.tilt_model == TiltModel::Rolling && !(a.reachable && reachable) {
            continue;
        }
        let th = linearise::tip_angle(&land.faces[a.from.0], a.pivot_edge.0);
        let lim = Linear::constant(limit);
        let gap = if a.reachable {
            lim.minus(&th)
        } else {
            th.minus(&lim)
        };
        reachability_com = reachability_com.min(ratio(&gap));
    }
    Some(TheoremMargin {
        unique_max_gap,
        unique_max_com,
        alpha_t_com,
        reachability_com,
        com: unique_max_com.min(alpha_t_com).min(reachability_com),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull;
    use crate::Tolerances;
    use nalgebra::Point3;

    #[test]
    fn rectangle_face_has_tied_minima_and_zero_margin() {
        // Every corner of a rectangle about its centre has the same φ_c: the minimum is tied
        // (gap 0), so its margin is 0.
        let mut p = Vec::new();
        for x in [0.0, 1.0] {
            for y in [0.0, 2.0] {
                for z in [0.0, 3.0] {
                    p.push(Point3::new(x, y, z));
                }
            }
        }
        let tol = Tolerances::default();
        let h = convex_hull(&p, &tol).unwrap();
        let land = Landscape::new(&h, Point3::new(0.5, 1.0, 1.5), &tol);
        let m = lemma_margins(&land).unwrap();
        assert_eq!(m.len(), 12);
        // φ_c alternates between atan(W/L) and atan(L/W) round a rectangle: the minimum is shared
        // by two opposite corners, so the gap is 0 and so is the margin.
        for f in &m {
            assert!(f.gap.abs() < 1e-12, "{f:?}");
            assert!(f.com.abs() < 1e-9, "{f:?}");
        }
    }

    #[test]
    fn kite_margin_is_gap_over_gradient_norm() {
        // A prism over a quadrilateral with distinct φ_c: check the reported margin against the
        // definition with gradients from central differences of the real φ_c.
        let base = [(0.0, 0.0), (4.0, 0.0), (5.0, 3.0), (1.0, 2.5)];
        let mut p = Vec::new();
        for (x, y) in base {
            p.push(Point3::new(x, y, 0.0));
            p.push(Point3::new(x, y, 1.0));
        }
        let tol = Tolerances::default();
        let h = convex_hull(&p, &tol).unwrap();
        let com = Point3::new(2.4, 1.3, 0.5);
        let land = Landscape::new(&h, com, &tol);
        let bottom = h.faces.iter().find(|f| f.normal.z < -0.5).unwrap().id;
        let m = lemma_margins(&land).unwrap();
        let f = m
            .iter()
            .find(|f| f.face == bottom && f.angle == LemmaAngle::PhiC)
            .unwrap();
        let rival = f.first_rival.unwrap();
        let phi = |c: Point3<f64>, hv: VertexId| {
            let rf = crate::pose::resting_face(&h, &c, bottom, land.band());
            let j = rf.edge_from(hv).unwrap();
            crate::planar::phi_angles(&rf.polygon).phi_c[j.0]
        };
        let step = 1e-6;
        let g = nalgebra::Vector3::from_fn(|k, _| {
            let mut e = nalgebra::Vector3::zeros();
            e[k] = step;
            let d = |c: Point3<f64>| phi(c, rival) - phi(c, f.minimum_vertex);
            (d(com + e) - d(com - e)) / (2.0 * step)
        });
        let gap = phi(com, rival) - phi(com, f.minimum_vertex);
        assert!(gap > 0.0);
        assert!(
            (f.com - gap / g.norm()).abs() < 1e-6 * f.com.max(1.0),
            "{} vs {}",
            f.com,
            gap / g.norm()
        );
    }

    #[test]
    fn theorem_unique_max_margin_matches_finite_differences() {
        // On random polyhedra, find graphs G_S(α_T) with one loop of ≥ 2 reachable arcs (fixed
        // edge: each face's first stable edge) and compare the unique-maximum margin with
        // min_j (θ_top − θ_j) / ‖∇(θ_top − θ_j)‖, gradients by central differences of the real
        // transitional angles on rebuilt landscapes.
        use crate::transfer::transfer_graph;
        let tol = Tolerances::default();
        let mut checked = 0;
        for seed in 0..30u64 {
            let s = crate::shapes::random_convex(seed, 12).unwrap();
            let h = convex_hull(&s.vertices, &tol).unwrap();
            let c = s.known.center_of_mass;
            let com = Point3::new(c[0], c[1], c[2]);
            let land = Landscape::new(&h, com, &tol);
            let pushes: Vec<(FaceId, crate::planar::PushFunction)> = land
                .faces
                .iter()
                .filter(|f| f.stability == Stability::Stable)
                .map(|f| (f.face, push_function(&f.polygon, &tol).unwrap()))
                .collect();
            let faces: Vec<FaceAfterStrategy> = pushes
                .iter()
                .map(|(f, pf)| FaceAfterStrategy {
                    face: *f,
                    push: pf,
                    fixed_edge: pf.stable_edges[0],
                })
                .collect();
            let device = Device::default().tilt_model(TiltModel::Pivot);
            let g = transfer_graph(
                &land,
                &faces,
                0.3,
                [0.3, 0.3],
                &crate::tip::Tilts::new(&land, &device),
            );
            let Some(tm) = theorem_margin(&land, &faces, &g, &device) else {
                continue;
            };
            let arcs: Vec<_> = g.loops[0]
                .iter()
                .filter_map(|f| g.arc_from(*f))
                .filter(|a| a.reachable)
                .collect();
            if arcs.len() < 2 {
                continue;
            }
            let theta = |c: Point3<f64>, a: &crate::transfer::TransferArc| {
                let rf = crate::pose::resting_face(&h, &c, a.from, land.band());
                let hv = land.faces[a.from.0].edge_vertices(a.pivot_edge)[0];
                rf.tip_angle(rf.edge_from(hv).unwrap())
            };
            let top = arcs
                .iter()
                .max_by(|a, b| a.theta.total_cmp(&b.theta))
                .unwrap();
            let step = 1e-6 * h.diagonal;
            let mut expected = f64::INFINITY;
            for a in arcs.iter().filter(|a| a.from != top.from) {
                let gap = |c: Point3<f64>| theta(c, top) - theta(c, a);
                let grad = nalgebra::Vector3::from_fn(|k, _| {
                    let mut e = nalgebra::Vector3::zeros();
                    e[k] = step;
                    (gap(com + e) - gap(com - e)) / (2.0 * step)
                });
                expected = expected.min(gap(com) / grad.norm());
            }
            assert!(
                (tm.unique_max_com - expected).abs() <= 1e-5 * expected.max(1.0),
                "seed {seed}: {} vs {expected}",
                tm.unique_max_com
            );
            assert!(tm.com <= tm.unique_max_com && tm.com <= tm.alpha_t_com);
            checked += 1;
        }
        assert!(
            checked >= 2,
            "only {checked} graphs with a loop of two arcs"
        );
    }
}
