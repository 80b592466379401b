//! First-order (analytic) dependence of the plan's critical quantities on a shift Δc of the centre
//! of mass, in the part frame.
//!
//! With the part resting on face F (table rotation R, [`crate::pose::RestingFace`]), a shift Δc
//! moves the centre of mass by u = R·Δc in the table frame: its projection O moves by (u_x, u_y)
//! and its height by u_z = −n_F·Δc. The table frame's axes depend on n_F only, and the polygon is
//! listed relative to O, so a vertex p (relative to O) moves by −(u_x, u_y). Hence
//!
//! * polar angle of vertex p about O (a push breakpoint is β_v + π): dβ = (x dy − y dx)/r² with
//!   (dx, dy) = −(u_x, u_y), so ∇_u β = (y, −x)/r²;
//! * signed distance of O to edge k, d_k = n_in·(O − a): ∇_u d_k = n_in (unit, in-plane);
//! * height h: ∇_u h = (0, 0, 1);
//! * transitional angle θ = atan(d/h): ∇θ = (h∇d − d∇h)/(d² + h²);
//! * the flush jaw angle of an edge (its outward normal + π) does not depend on O;
//! * the paper's φ_c(j) = π/2 − (ν_j − β_j) and φ_a(j+1) = π/2 − (β_{j+1} − ν_j):
//!   ∇φ_c(j) = ∇β_j, ∇φ_a(j+1) = −∇β_{j+1}.
//!
//! Gradients are returned in the part frame, ∇_c = Rᵀ ∇_u. [`Linear`] is a value with its
//! gradient; `tests` check every gradient against central finite differences of the real
//! functions (rebuilding the resting face with a moved centre of mass).

use nalgebra::{Point2, Vector2, Vector3};

use crate::planar::{wrap_pi, wrap_tau, PushFunction};
use crate::pose::{EdgeId, RestingFace};

/// A quantity with its gradient with respect to the centre of mass (part frame), and its
/// worst-case sensitivity to displacing the face-polygon vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// Value at the nominal centre of mass.
    pub value: f64,
    /// ∂value/∂c, part frame.
    pub grad: Vector3<f64>,
    /// Largest first-order change of the value when every vertex of the resting polygons it
    /// depends on moves in its face plane by at most 1 (length unit), independently: the sum of
    /// the vertices' gradient norms (Akella & Mason's toleranced polygons). Combinations add
    /// their sensitivities (the triangle inequality), so this is an upper bound.
    pub vertex: f64,
}

impl Linear {
    /// A quantity that does not depend on the centre of mass.
    pub fn constant(value: f64) -> Self {
        Linear {
            value,
            grad: Vector3::zeros(),
            vertex: 0.0,
        }
    }

    /// `self − other`.
    pub fn minus(&self, other: &Linear) -> Linear {
        Linear {
            value: self.value - other.value,
            grad: self.grad - other.grad,
            vertex: self.vertex + other.vertex,
        }
    }

    /// `−self`.
    pub fn neg(&self) -> Linear {
        Linear {
            value: -self.value,
            grad: -self.grad,
            vertex: self.vertex,
        }
    }

    /// The linearised value after the shift `dc`.
    pub fn at(&self, dc: &Vector3<f64>) -> f64 {
        self.value + self.grad.dot(dc)
    }
}

/// Table-frame gradient (u) to part-frame gradient (c).
fn to_part(rf: &RestingFace, g_table: Vector3<f64>) -> Vector3<f64> {
    rf.rotation.inverse() * g_table
}

/// Polar angle β ∈ [0, 2π) of polygon vertex `vertex` about O, with its gradient.
pub fn vertex_angle(rf: &RestingFace, vertex: usize) -> Linear {
    point_angle(rf, rf.polygon[vertex])
}

/// Polar angle β ∈ [0, 2π) about O of a point `p` of the part in the table frame of `rf` (a
/// vertex of its polygon, or of the jaw's footprint on it), with its gradient.
pub fn point_angle(rf: &RestingFace, p: Point2<f64>) -> Linear {
    let r2 = p.coords.norm_squared();
    Linear {
        value: wrap_tau(p.y.atan2(p.x)),
        grad: to_part(rf, Vector3::new(p.y / r2, -p.x / r2, 0.0)),
        // Moving the vertex by 1 turns its polar angle by at most 1/|p|.
        vertex: 1.0 / r2.sqrt(),
    }
}

/// Signed distance from O to edge `edge`'s line (positive inside), with its gradient.
pub fn edge_distance(rf: &RestingFace, edge: usize) -> Linear {
    let e = rf.edge_direction(EdgeId(edge));
    let inward = Vector2::new(-e.y, e.x);
    let (a, b) = (rf.polygon[edge], rf.polygon[(edge + 1) % rf.len()]);
    // With O's foot at a + s(b − a), moving a (b) across the line moves the line there by 1 − s
    // (s); along the line they change nothing.
    let s = (Point2::origin() - a).dot(&(b - a)) / (b - a).norm_squared();
    Linear {
        value: rf.edge_distances[edge],
        grad: to_part(rf, Vector3::new(inward.x, inward.y, 0.0)),
        vertex: (1.0 - s).abs() + s.abs(),
    }
}

/// How far the centre of mass rises when the part tips over edge `edge`
/// ([`RestingFace::pass`]: √(r² + h²) − h for O's distance r to the edge segment), with its
/// gradient.
pub fn pass(rf: &RestingFace, edge: usize) -> Linear {
    let p = rf.pass_foot(edge);
    let (r, h) = (p.coords.norm(), rf.com_height);
    let hyp = r.hypot(h);
    // Moving O by δ changes r by −(p − O)/r · δ; the segment's points move by at most a
    // vertex's displacement.
    let dr = if r > 0.0 {
        to_part(rf, Vector3::new(-p.x / r, -p.y / r, 0.0))
    } else {
        Vector3::zeros()
    };
    let h_lin = com_height(rf);
    Linear {
        value: rf.pass(edge),
        grad: dr * (r / hyp) + h_lin.grad * (h / hyp - 1.0),
        vertex: r / hyp,
    }
}

/// Which side of a limit a condition keeps the pass on ([`pass_bounded`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// pass ≤ limit: a shallow face stays shallow.
    AtMost,
    /// pass ≥ limit: a stable face stays deeper than shallow.
    AtLeast,
}

/// Cells of the grid over the split of a shift between in-plane and vertical in
/// [`pass_bounded`], before a ternary search refines the best one.
const PASS_BOUND_CELLS: usize = 32;
/// Ternary-search steps in the best cell: (2/3)^60 of a cell, below rounding.
const PASS_BOUND_REFINE: usize = 60;
/// Relative width to which [`pass_bounded`] bisects its radius (rounding, not a tolerance).
const PASS_BOUND_BISECTION: f64 = 1e-12;

/// [`pass`] for a condition that keeps it on `side` of `limit`: the same value, its gradient's
/// length set so that the linear condition reaches its bound at the centre-of-mass shift ρ*
/// where the real pass first can, not where its tangent does.
///
/// The pass f(r, h) = √(r² + h²) − h rises with O's distance r to the edge segment and falls with
/// the centre of mass's height h. A shift of length ρ moves r by at most its in-plane part and h by
/// its vertical part, so on the ball of radius ρ the pass lies between
/// min over φ of f(max(r − ρ cos φ, 0), h + ρ sin φ) and max over φ of f(r + ρ cos φ, h − ρ sin φ);
/// ρ* is bisected on the bound that faces the limit. The pass is convex in the centre of mass (r
/// is a distance to a convex set, inside a norm that grows with it), so its tangent
/// underestimates it:
/// * `AtMost` (a shallow face stays shallow, pass about r²/2h): the tangent's root lies beyond ρ*,
///   so a bound on the tangent overstates the margin. The worst case is convex in ρ, so the chord
///   to ρ* bounds it at every radius up to ρ*: the row holds wherever the margin puts the
///   centre of mass, whatever other errors share it. A bound that cannot be found (the shift
///   would reach the table) leaves no margin: the value returned sits on the limit.
/// * `AtLeast` (a stable face stays deeper than shallow): the tangent bounds the pass from below
///   everywhere but needlessly (on a cube its root is about 0.6 ρ*). The chord to ρ* is exact at
///   its root only (the worst case is concave below it), so it is the right row only where the
///   centre of mass is the row's only error; the larger of the tangent's root and ρ* is kept.
///
/// A condition that fails at zero error keeps the tangent (its row is violated either way).
pub fn pass_bounded(rf: &RestingFace, edge: usize, limit: f64, side: Side) -> Linear {
    let lin = pass(rf, edge);
    let slack = match side {
        Side::AtMost => limit - lin.value,
        Side::AtLeast => lin.value - limit,
    };
    let (r, h) = (rf.pass_foot(edge).coords.norm(), rf.com_height);
    if slack <= 0.0 {
        return lin;
    }
    // Where no bound is found: no margin for `AtMost` (the value sits on the limit), the
    // tangent, valid everywhere, for `AtLeast`.
    let unbounded = match side {
        Side::AtMost => Linear {
            value: limit,
            ..lin
        },
        Side::AtLeast => lin,
    };
    if h <= 0.0 {
        return unbounded;
    }
    let f = |r: f64, h: f64| r.hypot(h) - h;
    // The bound on the sphere of radius ρ, as a function of the split φ of the shift between
    // in-plane and vertical: the shift moves O away from the edge (towards it) and the centre
    // of mass down (up) for the largest (smallest) pass. Smooth along the quarter circle: a
    // grid, then a ternary search in the best cell.
    let worst = |rho: f64| -> f64 {
        let at = |phi: f64| {
            let (s, c) = f64::sin_cos(phi);
            match side {
                Side::AtMost if h - rho * s <= 0.0 => f64::INFINITY,
                Side::AtMost => f(r + rho * c, h - rho * s),
                Side::AtLeast => -f((r - rho * c).max(0.0), h + rho * s),
            }
        };
        let step = std::f64::consts::FRAC_PI_2 / PASS_BOUND_CELLS as f64;
        let best = (0..=PASS_BOUND_CELLS)
            .max_by(|&a, &b| at(a as f64 * step).total_cmp(&at(b as f64 * step)))
            .expect("the grid has points");
        let (mut lo, mut hi) = (
            (best as f64 - 1.0).max(0.0) * step,
            (best as f64 + 1.0).min(PASS_BOUND_CELLS as f64) * step,
        );
        for _ in 0..PASS_BOUND_REFINE {
            let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if at(a) < at(b) {
                lo = a;
            } else {
                hi = b;
            }
        }
        let w = at(best as f64 * step).max(at(0.5 * (lo + hi)));
        match side {
            Side::AtMost => w,
            Side::AtLeast => -w,
        }
    };
    let within = |rho: f64| match side {
        Side::AtMost => worst(rho) <= limit,
        Side::AtLeast => worst(rho) >= limit,
    };
    let g = lin.grad.norm();
    let tangent_root = if g > 0.0 { slack / g } else { f64::INFINITY };
    // An upper end of the bisection: the tangent's root for `AtMost` (the bound rises at least
    // as fast as the tangent); r, where the bound reaches 0, for `AtLeast`.
    let mut hi = match side {
        Side::AtMost => tangent_root.min(h),
        Side::AtLeast => r,
    };
    let mut lo = 0.0;
    if within(hi) {
        lo = hi;
    } else {
        while hi - lo > PASS_BOUND_BISECTION * hi {
            let mid = 0.5 * (lo + hi);
            if within(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let rho = match side {
        Side::AtMost => lo,
        Side::AtLeast => lo.max(tangent_root),
    };
    if rho.is_nan() || rho <= 0.0 || rho.is_infinite() {
        return unbounded;
    }
    // Only the gradient's length enters the margin; where the pass is flat its direction is
    // the one the pass rises in (the centre of mass lowered, n).
    let dir = if g > 0.0 { lin.grad / g } else { rf.normal };
    Linear {
        grad: dir * (slack / rho),
        ..lin
    }
}

/// Outward normal angle ν_k of edge k, as a function of its vertices: 2/L per unit of vertex
/// displacement (each end moving across the edge turns it by 1/L). Independent of the centre of
/// mass.
pub fn edge_normal(rf: &RestingFace, normal: f64, edge: usize) -> Linear {
    let length = (rf.polygon[(edge + 1) % rf.len()] - rf.polygon[edge]).norm();
    Linear {
        value: normal,
        grad: Vector3::zeros(),
        vertex: 2.0 / length,
    }
}

/// Height of the centre of mass above the table, with its gradient (−n_F).
pub fn com_height(rf: &RestingFace) -> Linear {
    Linear {
        value: rf.com_height,
        grad: -rf.normal,
        // The face's plane does not move with in-plane vertex displacements.
        vertex: 0.0,
    }
}

/// Transitional angle θ = atan(d/h) about edge `edge` ([`crate::tip`]), with its gradient.
pub fn tip_angle(rf: &RestingFace, edge: usize) -> Linear {
    let d = edge_distance(rf, edge);
    let h = com_height(rf);
    let r2 = d.value * d.value + h.value * h.value;
    Linear {
        value: d.value.atan2(h.value),
        grad: (d.grad * h.value - h.grad * d.value) / r2,
        vertex: d.vertex * h.value.abs() / r2,
    }
}

/// Outward normal angle of edge k of `pf`'s polygon (in the table frame of `rf`): 2/L per unit
/// of vertex displacement, as [`edge_normal`].
fn push_normal(pf: &PushFunction, edge: usize) -> Linear {
    let n = pf.polygon.len();
    let length = (pf.polygon[(edge + 1) % n] - pf.polygon[edge]).norm();
    Linear {
        value: pf.normals[edge],
        grad: Vector3::zeros(),
        vertex: 2.0 / length,
    }
}

/// The flush jaw angle ν_k + π of edge k of `pf`'s polygon ([`push_normal`] turned by π).
pub fn push_flush(pf: &PushFunction, edge: usize) -> Linear {
    let nu = push_normal(pf, edge);
    Linear {
        value: pf.flush_jaw_angle(edge),
        ..nu
    }
}

/// δ⁻_k = ν_k − β_k (`PushFunction::lead`, = π/2 − φ_c(k)), with its gradient. `pf` is the push
/// function of a polygon in the table frame of `rf`: its own, or the jaw's footprint on it.
pub fn lead(rf: &RestingFace, pf: &PushFunction, edge: usize) -> Linear {
    let b = point_angle(rf, pf.polygon[edge]);
    let nu = push_normal(pf, edge);
    Linear {
        value: wrap_pi(pf.normals[edge] - b.value),
        grad: -b.grad,
        vertex: nu.vertex + b.vertex,
    }
}

/// δ⁺_k = β_{k+1} − ν_k (`PushFunction::trail`, = π/2 − φ_a(k+1)), with its gradient (`pf` as
/// in [`lead`]).
pub fn trail(rf: &RestingFace, pf: &PushFunction, edge: usize) -> Linear {
    let b = point_angle(rf, pf.polygon[(edge + 1) % pf.polygon.len()]);
    let nu = push_normal(pf, edge);
    Linear {
        value: wrap_pi(b.value - pf.normals[edge]),
        grad: b.grad,
        vertex: nu.vertex + b.vertex,
    }
}

/// The paper's φ_c(j) (angle at v_j between v_j→O and v_j→v_{j+1}), with its gradient.
pub fn phi_c(rf: &RestingFace, pf: &PushFunction, vertex: usize) -> Linear {
    let l = lead(rf, pf, vertex);
    Linear {
        value: std::f64::consts::FRAC_PI_2 - l.value,
        grad: -l.grad,
        vertex: l.vertex,
    }
}

/// The paper's φ_a(j) (angle at v_j between v_j→O and v_j→v_{j−1}), with its gradient.
pub fn phi_a(rf: &RestingFace, pf: &PushFunction, vertex: usize) -> Linear {
    let n = rf.len();
    let t = trail(rf, pf, (vertex + n - 1) % n);
    Linear {
        value: std::f64::consts::FRAC_PI_2 - t.value,
        grad: -t.grad,
        vertex: t.vertex,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::{convex_hull, FaceId, Polyhedron, VertexId};
    use crate::planar::push_function;
    use crate::pose::{resting_face, Stability, StabilityBand};
    use crate::shapes::random_convex;
    use crate::Tolerances;
    use nalgebra::Point3;

    fn hull_of(seed: u64) -> (Polyhedron, Point3<f64>) {
        let s = random_convex(seed, 14).unwrap();
        let tol = Tolerances::default();
        let h = convex_hull(&s.vertices, &tol).unwrap();
        let c = s.known.center_of_mass;
        (h, Point3::new(c[0], c[1], c[2]))
    }

    /// Central difference of `f(resting face at com + s·e_k)` over k; the faces are rebuilt with
    /// `resting_face`, so this checks the analytic gradient against the real geometry.
    fn fd(
        h: &Polyhedron,
        com: &Point3<f64>,
        face: FaceId,
        f: impl Fn(&RestingFace) -> f64,
    ) -> Vector3<f64> {
        let band = StabilityBand::numerical(h, &Tolerances::default());
        let step = 1e-6 * h.diagonal;
        Vector3::from_fn(|k, _| {
            let mut e = Vector3::zeros();
            e[k] = step;
            let p = f(&resting_face(h, &(com + e), face, &band));
            let m = f(&resting_face(h, &(com - e), face, &band));
            wrap_pi(p - m) / (2.0 * step)
        })
    }

    /// Calls `each` with every stable face of the random polyhedra of `seeds` (hull, centre of
    /// mass, the resting face and its push function).
    fn stable_faces(
        seeds: std::ops::Range<u64>,
        mut each: impl FnMut(u64, &Polyhedron, &Point3<f64>, &RestingFace, &PushFunction),
    ) {
        let tol = Tolerances::default();
        for seed in seeds {
            let (h, com) = hull_of(seed);
            for f in &h.faces {
                let rf = resting_face(&h, &com, f.id, &StabilityBand::numerical(&h, &tol));
                if rf.stability == Stability::Stable {
                    each(
                        seed,
                        &h,
                        &com,
                        &rf,
                        &push_function(&rf.polygon, &tol).unwrap(),
                    );
                }
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences_on_random_polyhedra() {
        let mut checked = 0;
        stable_faces(0..6, |seed, h, com, rf, pf| {
            let face = rf.face;
            for k in 0..rf.len() {
                // The polygon's start vertex may change with the COM: address by hull vertex.
                let hv = rf.hull_vertices[k];
                let idx = |r: &RestingFace| r.edge_from(hv).unwrap().0;
                let pairs: [(Linear, Vector3<f64>, &str); 6] = [
                    (
                        vertex_angle(rf, k),
                        fd(h, com, face, |r| vertex_angle(r, idx(r)).value),
                        "β",
                    ),
                    (
                        edge_distance(rf, k),
                        fd(h, com, face, |r| r.edge_distances[idx(r)]),
                        "d",
                    ),
                    (com_height(rf), fd(h, com, face, |r| r.com_height), "h"),
                    (
                        tip_angle(rf, k),
                        fd(h, com, face, |r| r.tip_angle(EdgeId(idx(r)))),
                        "θ",
                    ),
                    (
                        phi_c(rf, pf, k),
                        fd(h, com, face, |r| {
                            crate::planar::phi_angles(&r.polygon).phi_c[idx(r)]
                        }),
                        "φ_c",
                    ),
                    (
                        phi_a(rf, pf, k),
                        fd(h, com, face, |r| {
                            crate::planar::phi_angles(&r.polygon).phi_a[idx(r)]
                        }),
                        "φ_a",
                    ),
                ];
                for (lin, num, what) in pairs {
                    let scale = lin.grad.norm().max(1.0 / h.diagonal);
                    assert!(
                        (lin.grad - num).norm() <= 1e-5 * scale,
                        "seed {seed} face {} vertex {k} {what}: analytic {:?} vs numeric {:?}",
                        face.0,
                        lin.grad,
                        num
                    );
                    checked += 1;
                }
            }
        });
        assert!(checked > 100, "only {checked} gradients checked");
    }

    #[test]
    fn square_corner_angle_gradient_is_hand_derived() {
        // Unit cube resting on its bottom face: a corner at (½, ½) relative to O has β = π/4 and
        // moving O by (1, 0) turns it by −y/r² … i.e. ∂β/∂u_x = y/r² = 1 (r² = ½).
        let (h, bottom) = unit_box();
        let rf = resting_face(
            &h,
            &Point3::new(0.5, 0.5, 0.5),
            bottom,
            &StabilityBand::numerical(&h, &Tolerances::default()),
        );
        for k in 0..4 {
            let b = vertex_angle(&rf, k);
            let g = rf.rotation * b.grad;
            let q = rf.polygon[k];
            assert!((g.x - q.y / 0.5).abs() < 1e-12 && (g.y + q.x / 0.5).abs() < 1e-12);
            assert!(g.z.abs() < 1e-12);
            // θ about any edge: d = h = ½, so |∇θ| = 1/√(d² + h²) = √2.
            assert!((tip_angle(&rf, k).grad.norm() - 2f64.sqrt()).abs() < 1e-12);
        }
    }

    /// The near end of a friction hold's contest (`Hold::contest_start`, the margins' push rows)
    /// moves with the centre of mass as the missed vertex's polar angle does, and not where the
    /// friction spans the vertex's cone: central differences of the push function rebuilt on the
    /// moved resting face.
    #[test]
    fn a_hold_s_contest_start_moves_as_its_linearisation_says() {
        let tol = Tolerances::default();
        let friction = 0.03_f64.atan();
        let mut checked = 0;
        stable_faces(0..40, |seed, h, com, rf, pf| {
            for hold in pf.holds() {
                let hv = rf.hull_vertices[hold.edge];
                let start = |r: &RestingFace| {
                    let q = push_function(&r.polygon, &tol).unwrap();
                    let k = r.edge_from(hv).unwrap().0;
                    let hold = q.holds().find(|x| x.edge == k).unwrap();
                    hold.contest_start(friction)
                };
                let expected = if hold.spans_cone(friction) {
                    push_flush(pf, hold.neighbour)
                } else {
                    point_angle(rf, pf.polygon[hold.vertex])
                };
                let got = fd(h, com, rf.face, start);
                assert!(
                    (got - expected.grad).norm() <= 1e-4 * (1.0 + got.norm()),
                    "seed {seed} face {:?} edge {}: fd {got:?}, linear {:?}",
                    rf.face,
                    hold.edge,
                    expected.grad
                );
                checked += 1;
            }
        });
        assert!(checked > 20, "only {checked} holds");
    }

    /// The pass over every edge of the box `[0,1]³` resting on its bottom with its centre of mass at
    /// `com + u`, for shifts u on the sphere of radius `rho` (a Fibonacci lattice), addressed by the
    /// edge's first hull vertex.
    fn passes_on_sphere(com: Point3<f64>, rho: f64, edge_start: VertexId) -> Vec<f64> {
        let (h, bottom) = unit_box();
        let band = StabilityBand::numerical(&h, &Tolerances::default());
        let n = 4000;
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let a = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let s = (1.0 - z * z).sqrt();
                let u = Vector3::new(s * a.cos(), s * a.sin(), z) * rho;
                let rf = resting_face(&h, &(com + u), bottom, &band);
                rf.pass(rf.edge_from(edge_start).unwrap().0)
            })
            .collect()
    }

    /// The unit cube `[0,1]³` and its bottom face.
    fn unit_box() -> (Polyhedron, FaceId) {
        let cube = crate::shapes::cube(1.0).unwrap();
        let h = convex_hull(&cube.vertices, &Tolerances::default()).unwrap();
        let bottom = h.faces.iter().find(|f| f.normal.z < -0.5).unwrap().id;
        (h, bottom)
    }

    #[test]
    fn bounded_pass_holds_on_the_ball_its_root_claims_and_no_further() {
        let (h, bottom) = unit_box();
        let band = StabilityBand::numerical(&h, &Tolerances::default());
        let limit = 1e-3;
        // A shallow pass: O 0.02 from the edge x = 0, the centre of mass ½ high (pass ≈ r²/2h
        // = 4e-4); the condition keeps it at most the limit.
        let com = Point3::new(0.02, 0.5, 0.5);
        let rf = resting_face(&h, &com, bottom, &band);
        let k = (0..rf.len())
            .min_by(|&a, &b| rf.pass(a).total_cmp(&rf.pass(b)))
            .unwrap();
        let start = rf.hull_vertices[k];
        let bounded = pass_bounded(&rf, k, limit, Side::AtMost);
        let rho = (limit - bounded.value) / bounded.grad.norm();
        let tangent = pass(&rf, k);
        let tangent_rho = (limit - tangent.value) / tangent.grad.norm();
        let inside = passes_on_sphere(com, rho * (1.0 - 1e-9), start);
        let beyond = passes_on_sphere(com, rho * 1.02, start);
        let max = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
        assert!(max(&inside) <= limit + 1e-12, "{} > {limit}", max(&inside));
        assert!(
            max(&beyond) > limit,
            "not tight: {} at 1.02 ρ*",
            max(&beyond)
        );
        // The tangent promised more than the pass allows (the case the bound is for).
        assert!(
            tangent_rho > 1.05 * rho,
            "tangent {tangent_rho}, bound {rho}"
        );
        assert!(max(&passes_on_sphere(com, tangent_rho, start)) > limit);

        // A deep pass (the cube's centre): the condition keeps it at least the limit, and the
        // bound allows more than the tangent (its root is about 0.6 of the bound's).
        let com = Point3::new(0.5, 0.5, 0.5);
        let rf = resting_face(&h, &com, bottom, &band);
        let start = rf.hull_vertices[0];
        let bounded = pass_bounded(&rf, 0, limit, Side::AtLeast);
        let rho = (bounded.value - limit) / bounded.grad.norm();
        let tangent = pass(&rf, 0);
        let tangent_rho = (tangent.value - limit) / tangent.grad.norm();
        let min = |v: &[f64]| v.iter().cloned().fold(f64::MAX, f64::min);
        assert!(min(&passes_on_sphere(com, rho * (1.0 - 1e-9), start)) >= limit);
        assert!(min(&passes_on_sphere(com, rho * 1.02, start)) < limit);
        assert!(
            rho > 1.5 * tangent_rho,
            "bound {rho}, tangent {tangent_rho}"
        );

        // Already past the limit: the tangent, whose condition fails at zero error.
        assert_eq!(pass_bounded(&rf, 0, 1.0, Side::AtLeast), pass(&rf, 0));
        assert_eq!(pass_bounded(&rf, 0, 1e-6, Side::AtMost), pass(&rf, 0));
    }
}
