//! The Gauss-map quasi-static estimator of pose probabilities, computed exactly.
//!
//! Baktash, Sharp, Zhou, Jacobson and Crane, "Putting rigid bodies to rest", ACM Trans. Graphics
//! 44(4) (SIGGRAPH 2025). Let d be the part-frame down direction. Quasi-static rolling is the
//! steepest descent of the centre-of-mass height h(d) = max_v (v − c)·d on the unit sphere
//! ([`super::rolling`]); the sphere is partitioned into the **basins** of the stable faces, and a
//! stable face's probability is the area of its basin over 4π (every initial orientation equally
//! likely). Unlike the solid-angle estimator ([`super::solid_angle`]) this follows the descent from
//! every direction, not only from face normals. The rolling rule is the tracer's,
//! `Landscape::descend`: on an unstable face the part rolls about the edge nearest to the projected
//! centre of mass (or pivots on the nearest vertex when that point is a vertex); pivoting on a
//! vertex it follows the great circle away from that vertex until it meets an edge's arc, where it
//! crosses to the next vertex or rolls about the edge to one of its faces. Rolling that stops at a
//! marginal equilibrium or cycles is reported in [`PoseProbabilities::undecided`], never looped.
//!
//! # Method (no sampling)
//! The sphere is the union of the Gauss regions R_v of the hull vertices v: the convex spherical
//! polygon whose corners are the normals of the faces around v, in the order of
//! [`Polyhedron::vertex_faces`](crate::hull::Polyhedron::vertex_faces). Inside R_v, h(d) = u·d with
//! u = v − c, so every descent path is an arc of a great circle leaving û = u/|u| — in the gnomonic
//! projection about û (which contains R_v, since h > 0 puts R_v in the open hemisphere around û) a
//! straight ray from the origin. Parametrise the rays by their angle θ about û. All points of one
//! ray share its exit point on the boundary of R_v, hence one destination: the destination inside
//! R_v is a function D_v(θ) on the rays, and it can change only
//!
//! * at a corner of R_v (a face normal),
//! * on the arc of an edge (v, w) where rolling about the edge switches side: the top of the arc,
//!   the point of its great circle nearest û (the centre of mass vertically above the edge line),
//! * on an arc the descent crosses into R_w, at the pull-back of a change of D_w: the ray of R_w at
//!   the change meets the shared arc at a point, which lies on one ray of R_v.
//!
//! A crossing from v to w requires |w − c| < |v − c|, so processing vertices by increasing distance
//! from c has every D_w ready when a crossing into R_w needs it. All candidate angles are closed-form
//! great-circle intersections (no bisection); between two consecutive candidates the destination is
//! **decided by the tracer itself** — `descend(Start::Vertex { vertex: v, down: q })` from a point
//! q in the middle of the piece, strictly inside R_v — and equal neighbouring pieces merge. The area of the piece of
//! R_v between rays θ₀ and θ₁ is exact: the sector of the fan from û over the exit sub-arc minus
//! that over the entry sub-arc (empty when û ∈ R_v, a vertex equilibrium whose fan covers the whole
//! region), each a spherical triangle (û, p, q) whose solid angle is Van Oosterom and Strackee's
//! formula ([`triangle_solid_angle`]) — the spherical excess of Girard's theorem.
//!
//! # Merged faces
//! Hull faces are planar only up to the merging tolerances, and the regions inherit that:
//! * two neighbouring faces can share one normal (a plane that slivers kept in two parts): a corner
//!   repeats and the arc between the copies has no length. Whether û lies in R_v is decided by the
//!   winding number of the corners around û, to which such an arc (or one through û) adds nothing
//!   however it rounds;
//! * a warped face can make a vertex reflex by a hair, so that its ring of normals turns clockwise.
//!   The Gauss images of the vertices around it then overlap, and R_v, traversed the other way, is
//!   that overlap: its pieces count **negatively**. Signed, the regions of any closed surface of
//!   faces add up to 4π (for planar faces the signed area of R_v is the angle defect of v, and this
//!   is Descartes' theorem), so the sphere is still covered exactly once;
//! * a vertex on only two faces (inside their common edge, within the collinearity tolerance) has a
//!   region of no area, a lune, which descents cross: it is processed like any other, so that its
//!   changes of destination reach the regions upstream;
//! * the changes of destination of such a **degenerate** region — a lune, a reflex overlap, or one
//!   narrower than the coplanarity angle — cannot be trusted upstream: its arcs nearly coincide, so
//!   which of them is its exit, and where a descent crossing it goes next, is decided by rounding.
//!   On an arc shared with one, the changes are therefore also looked for with the tracer: labels
//!   at 9 probes per piece, and bisection to 1e-10 rad between probes that differ.
//!
//! # Precision and assumptions
//! Basin boundaries are exact up to floating-point rounding (about 1e-15 rad per intersection,
//! growing linearly along a chain of crossings), except those bisected next to a degenerate
//! region (to 1e-10 rad); a piece narrower than the tracer's tie bands (`Tolerances::angle`,
//! `Tolerances::marginal`) takes the label the tracer gives its midpoint. Against a quadrature of
//! the tracer (2·10⁵ lattice directions, `examples/gauss_map_check.rs`) the per-face
//! probabilities of all 393 real meshes agree to 1.4e-4, the quadrature's own error. The signed pieces of all regions tile the sphere, so their areas sum to
//! 4π up to rounding; a larger defect (more than [`Tolerances::coverage`]) is returned as
//! [`ProbabilityError::Uncovered`], never normalised away.
//!
//! # Complexity
//! O(V log V) to order the vertices plus, per region, one trace per piece: O((E + B)·T) in all, with
//! E hull edges, B basin-boundary crossings of region boundaries and T the cost of one trace. A
//! trace starts at the region's vertex (no search for the lowest one) and stops at the first face
//! it reaches, whose final rest is shared by all traces (`Landscape::face_rests`, one first leg per
//! face): T is the length of that first leg times the degree of the vertices it pivots on. An arc
//! next to a degenerate region adds 9 traces per piece and about 35 per change found.

use nalgebra::Vector3;

use super::rolling::{Arrival, Landscape, Rest, Start};
use super::solid_angle::triangle_solid_angle;
use super::{check_covered, com_strictly_inside, PoseProbabilities, ProbabilityError};
use crate::deadline::{Deadline, Expired};
use crate::hull::{FaceId, VertexId};
#[cfg(doc)]
use crate::tolerance::Tolerances;

/// Where one piece of directions goes: the first face normal its descent reaches (if any) and where
/// it finally rests.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Label {
    arrival: Option<FaceId>,
    rest: Rest,
}

impl Label {
    /// The label of a trace from `start`: traced to its first face, whose rest is in `rests`
    /// ([`Landscape::face_rests`]), which is where the whole trace would end.
    fn of(land: &Landscape, start: Start, rests: &[Rest]) -> Self {
        match land.first_arrival(start) {
            Arrival::Face(f) => Label {
                arrival: Some(f),
                rest: rests[f.0],
            },
            Arrival::Stopped(rest) => Label {
                arrival: None,
                rest,
            },
        }
    }
}

/// Tangent frame at û: angles about û are measured from `x` towards `y = û × x`.
struct Frame {
    u: Vector3<f64>,
    x: Vector3<f64>,
    y: Vector3<f64>,
}

impl Frame {
    fn new(u: Vector3<f64>, towards: Vector3<f64>) -> Self {
        let x = (towards - u * u.dot(&towards))
            .try_normalize(0.0)
            .unwrap_or_else(|| any_perpendicular(&u));
        Frame {
            u,
            x,
            y: u.cross(&x),
        }
    }

    fn angle(&self, p: &Vector3<f64>) -> f64 {
        p.dot(&self.y).atan2(p.dot(&self.x))
    }

    /// The point where the ray at angle `theta` (the half great circle leaving û) meets the great
    /// circle with normal `m`.
    fn on_circle(&self, m: &Vector3<f64>, theta: f64) -> Vector3<f64> {
        let ray = self.u.cross(&(self.x * theta.cos() + self.y * theta.sin()));
        let p = m.cross(&ray);
        if p.dot(&self.u) < 0.0 {
            -p.normalize()
        } else {
            p.normalize()
        }
    }
}

fn any_perpendicular(u: &Vector3<f64>) -> Vector3<f64> {
    let a = u.iamin();
    let mut e = Vector3::zeros();
    e[a] = 1.0;
    u.cross(&e).normalize()
}

/// The Gauss region of one hull vertex, oriented counter-clockwise about û.
struct Region {
    frame: Frame,
    /// Face normals at the corners; edge k joins corners k and k + 1 (cyclically).
    corners: Vec<Vector3<f64>>,
    /// The vertex across edge k: the other end of the hull edge whose arc it is (by position in
    /// the ring, not by the pair of faces, which a vertex on two faces has twice).
    across: Vec<Option<usize>>,
    /// Corner angles about û; `angles[m]` closes the loop. Unwrapped (over one turn) when
    /// û ∈ R_v, else in (−π, π) without wrap-around (the region lies within a half-turn about û).
    angles: Vec<f64>,
    /// Edge k is an exit edge (angle increases along it), else an entry edge, or of no angular
    /// extent (radial, or between two faces with the same normal).
    exit: Vec<bool>,
    /// û lies inside the region: the vertex is an equilibrium; the corners wind once around û.
    equilibrium: bool,
    /// +1, or −1 when the ring of face normals turns clockwise (a vertex the merged faces make
    /// reflex, see the module doc): the region's pieces count with this sign.
    sign: f64,
    /// Angles where the final rest changes along the exit chain (filled when processed).
    breaks: Vec<f64>,
    /// Unsigned solid angle of the region.
    area: f64,
}

/// `x` reduced to [−π, π].
fn wrap_pi(x: f64) -> f64 {
    x - std::f64::consts::TAU * (x / std::f64::consts::TAU).round()
}

impl Region {
    /// The region of the vertex at û = `u` with the faces `ring` around it. A ring of two faces (a
    /// vertex inside an edge, a lune of no area) is kept: descents cross it, and the changes of
    /// destination along it are needed upstream.
    fn new(v: usize, u: Vector3<f64>, ring: &[FaceId], land: &Landscape) -> Option<Self> {
        let m = ring.len();
        if m < 2 {
            return None;
        }
        let mut corners: Vec<Vector3<f64>> =
            ring.iter().map(|&f| land.hull.face(f).normal).collect();
        // Between ring faces k and k + 1 lies the edge v → w of face k + 1 (`vertex_faces` walks
        // across each face's incoming edge).
        let mut across: Vec<Option<usize>> = (0..m)
            .map(|k| {
                let (f, g) = (ring[k], ring[(k + 1) % m]);
                land.vertex_edges(VertexId(v))
                    .iter()
                    .find(|&&(_, l, r)| l == g && r == f)
                    .map(|&(w, _, _)| w.0)
            })
            .collect();
        let signed: f64 = (0..m)
            .map(|k| triangle_solid_angle(&u, &corners[k], &corners[(k + 1) % m]))
            .sum();
        let sign = if signed < 0.0 {
            // Edge j of the reversed loop is edge m − 2 − j of the original.
            corners.reverse();
            across.reverse();
            across.rotate_left(1);
            -1.0
        } else {
            1.0
        };
        // û is inside iff the corners wind once around it. An arc of no length (two faces with the
        // same normal) or one through û adds nothing to the winding whatever its rounding, where
        // requiring every arc to be an exit misjudged such a region and dropped an arc.
        let around = Frame::new(u, any_perpendicular(&u));
        let raw: Vec<f64> = corners.iter().map(|c| around.angle(c)).collect();
        let winding: f64 = (0..m).map(|k| wrap_pi(raw[(k + 1) % m] - raw[k])).sum();
        let equilibrium = winding > std::f64::consts::PI;
        let (frame, mut angles) = if equilibrium {
            let mut angles = raw.clone();
            for k in 1..m {
                angles[k] = angles[k - 1] + wrap_pi(raw[k] - raw[k - 1]);
            }
            (around, angles)
        } else {
            let centroid: Vector3<f64> = corners.iter().sum();
            let frame = Frame::new(u, centroid);
            let angles = corners.iter().map(|c| frame.angle(c)).collect();
            (frame, angles)
        };
        let close = angles[0]
            + if equilibrium {
                std::f64::consts::TAU
            } else {
                0.0
            };
        angles.push(close);
        let exit = (0..m).map(|k| angles[k + 1] > angles[k]).collect();
        Some(Region {
            frame,
            corners,
            across,
            angles,
            exit,
            equilibrium,
            sign,
            breaks: Vec::new(),
            area: signed.abs(),
        })
    }

    /// A region whose own changes of destination cannot be trusted by the regions upstream: a
    /// lune (two corners), a reflex overlap (see the module doc) or one narrower than the
    /// coplanarity angle. Their arcs nearly coincide, so which is an exit and where a descent
    /// crossing them goes next is decided by rounding, not by the geometry the cuts assume.
    fn degenerate(&self, coplanar_angle: f64) -> bool {
        self.corners.len() == 2 || self.sign < 0.0 || self.area < coplanar_angle * coplanar_angle
    }

    fn edge_normal(&self, k: usize) -> Vector3<f64> {
        let m = self.corners.len();
        self.corners[k].cross(&self.corners[(k + 1) % m])
    }

    /// Point of edge k on the ray at `theta`; the corners themselves at the edge's end angles.
    fn edge_point(&self, k: usize, theta: f64) -> Vector3<f64> {
        let m = self.corners.len();
        if theta == self.angles[k] {
            self.corners[k]
        } else if theta == self.angles[k + 1] {
            self.corners[(k + 1) % m]
        } else {
            self.frame.on_circle(&self.edge_normal(k), theta)
        }
    }

    /// Angular span (low, high) of edge k.
    fn span(&self, k: usize) -> (f64, f64) {
        let (a, b) = (self.angles[k], self.angles[k + 1]);
        (a.min(b), a.max(b))
    }

    /// `theta` expressed in the same turn as edge k's angles (only matters when unwrapped).
    fn unwrap_near(&self, k: usize, theta: f64) -> f64 {
        if self.equilibrium {
            self.angles[k] + (theta - self.angles[k]).rem_euclid(std::f64::consts::TAU)
        } else {
            theta
        }
    }

    /// Area of the part of the region between the rays `t0 < t1`, both within exit edge k.
    fn sector_area(&self, k: usize, t0: f64, t1: f64) -> f64 {
        let u = &self.frame.u;
        let mut area = triangle_solid_angle(u, &self.edge_point(k, t0), &self.edge_point(k, t1));
        for j in (0..self.corners.len()).filter(|&j| !self.exit[j]) {
            let (lo, hi) = self.span(j);
            let (a, b) = (t0.max(lo), t1.min(hi));
            if a < b {
                area -= triangle_solid_angle(u, &self.edge_point(j, a), &self.edge_point(j, b));
            }
        }
        area
    }

    /// A point strictly inside the region on the ray at `theta` (within exit edge k): midway
    /// between where the ray enters (û itself for an equilibrium) and where it exits.
    fn interior_point(&self, k: usize, theta: f64) -> Vector3<f64> {
        let out = self.edge_point(k, theta);
        let entry = if self.equilibrium {
            Some(self.frame.u)
        } else {
            (0..self.corners.len())
                .filter(|&j| !self.exit[j])
                .find(|&j| {
                    let (lo, hi) = self.span(j);
                    lo <= theta && theta <= hi
                })
                .map(|j| self.edge_point(j, theta))
        };
        // Entry and exit coincide only on a degenerate ray; the exit itself is then the best guess.
        entry.map_or(out, |e| (e + out).normalize())
    }
}

/// Probes per piece, and the width (radians) at which bisection stops, for [`bisect_changes`].
const PROBES: usize = 8;
const BISECTION_WIDTH: f64 = 1e-10;

/// Appends to `out` the angles in (a, b) where `label` changes, located by bisection to within
/// [`BISECTION_WIDTH`] between [`PROBES`] + 1 equally spaced probes (the ends pulled in by a
/// millionth of the width, off the cuts themselves). A change between two probes with the same
/// label (there and back) is missed; the probes make that a matter of pieces narrower than an
/// eighth of one.
fn bisect_changes(a: f64, b: f64, label: &impl Fn(f64) -> Rest, out: &mut Vec<f64>) {
    let inset = (b - a) * 1e-6;
    let probes: Vec<(f64, Rest)> = (0..=PROBES)
        .map(|i| {
            let t = a + inset + (b - a - 2.0 * inset) * i as f64 / PROBES as f64;
            (t, label(t))
        })
        .collect();
    fn split(lo: (f64, Rest), hi: (f64, Rest), label: &impl Fn(f64) -> Rest, out: &mut Vec<f64>) {
        if lo.1 == hi.1 {
            return;
        }
        let mid = 0.5 * (lo.0 + hi.0);
        if hi.0 - lo.0 <= BISECTION_WIDTH {
            out.push(mid);
            return;
        }
        let m = (mid, label(mid));
        split(lo, m, label, out);
        split(m, hi, label, out);
    }
    for pair in probes.windows(2) {
        split(pair[0], pair[1], label, out);
    }
}

/// Gauss-map quasi-static pose probabilities (see the module doc).
///
/// # Arguments
/// * `land` — the hull, centre of mass and rolling tracer.
///
/// # Returns
/// Per-face probabilities (basin area / 4π, zero for non-stable faces) and the undecided share;
/// [`ProbabilityError::ComNotInside`] when the centre of mass is not strictly inside the hull,
/// [`ProbabilityError::Uncovered`] when the pieces fail to tile the sphere.
///
/// # Complexity
/// O(V log V + (E + B)·T), see the module doc.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::{hull::convex_hull, pose::Landscape, Tolerances};
/// use sensorless::pose::gauss_map_probabilities;
/// let mut pts = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { pts.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let cube = convex_hull(&pts, &tol).unwrap();
/// let land = Landscape::new(&cube, Point3::new(0.5, 0.5, 0.5), &tol);
/// let p = gauss_map_probabilities(&land).unwrap();
/// assert!(p.per_face.iter().all(|&q| (q - 1.0 / 6.0).abs() < 1e-12));
/// ```
pub fn gauss_map_probabilities(land: &Landscape) -> Result<PoseProbabilities, ProbabilityError> {
    match gauss_map_probabilities_until(land, &Deadline::none()) {
        Ok(p) => p,
        Err(Expired) => unreachable!("Deadline::none never passes"),
    }
}

/// [`gauss_map_probabilities`] that stops with [`Expired`] at the first vertex region it reaches
/// after `deadline` (one region is microseconds to milliseconds of work), so that an analysis's
/// time limit holds inside this stage too.
pub fn gauss_map_probabilities_until(
    land: &Landscape,
    deadline: &Deadline,
) -> Result<Result<PoseProbabilities, ProbabilityError>, Expired> {
    if let Err(e) = com_strictly_inside(land) {
        return Ok(Err(e));
    }
    let hull = land.hull;
    let rings = hull.vertex_faces();
    let offsets: Vec<Vector3<f64>> = hull.vertices.iter().map(|v| v - land.com).collect();
    let mut regions: Vec<Option<Region>> = rings
        .iter()
        .zip(&offsets)
        .enumerate()
        .map(|(v, (ring, u))| Region::new(v, u.normalize(), ring, land))
        .collect();
    // Crossing from v into w needs |w − c| < |v − c|: nearest vertices first.
    let mut order: Vec<usize> = (0..hull.vertices.len()).collect();
    order.sort_by(|&a, &b| {
        offsets[a]
            .norm_squared()
            .total_cmp(&offsets[b].norm_squared())
            .then(a.cmp(&b))
    });
    let rests = land.face_rests();
    let mut done = vec![false; hull.vertices.len()];
    let mut arrivals = vec![0.0; hull.faces.len()];
    let mut stalled: Vec<(Rest, f64)> = Vec::new();
    let four_pi = 4.0 * std::f64::consts::PI;
    for &v in &order {
        deadline.check()?;
        let Some(region) = regions[v].take() else {
            done[v] = true;
            continue;
        };
        let mut pieces: Vec<(f64, f64, Rest)> = Vec::new();
        let m = region.corners.len();
        for k in (0..m).filter(|&k| region.exit[k]) {
            let (t0, t1) = (region.angles[k], region.angles[k + 1]);
            if t0.partial_cmp(&t1) != Some(std::cmp::Ordering::Less) {
                continue;
            }
            let mut cuts = vec![t0, t1];
            let normal = region.edge_normal(k);
            // Top of the arc: where rolling about the edge changes side.
            let top =
                region.frame.u - normal * (normal.dot(&region.frame.u) / normal.norm_squared());
            if let Some(top) = top.try_normalize(0.0) {
                if top.dot(&region.frame.u) > 0.0 {
                    cuts.push(region.unwrap_near(k, region.frame.angle(&top)));
                }
            }
            // Changes of the destination in the neighbouring region this arc may cross into.
            let w = region.across[k];
            if let Some(other) = w.filter(|&w| done[w]).and_then(|w| regions[w].as_ref()) {
                if !other.equilibrium && !other.breaks.is_empty() {
                    let (a, b) = (
                        other.frame.angle(&region.corners[k]),
                        other.frame.angle(&region.corners[(k + 1) % m]),
                    );
                    let (lo, hi) = (a.min(b), a.max(b));
                    for &beta in other.breaks.iter().filter(|&&b| lo < b && b < hi) {
                        let p = other.frame.on_circle(&normal, beta);
                        cuts.push(region.unwrap_near(k, region.frame.angle(&p)));
                    }
                }
            }
            cuts.retain(|&t| t0 <= t && t <= t1);
            cuts.sort_by(f64::total_cmp);
            cuts.dedup();
            // Across a degenerate region the cuts above may miss changes of destination: the
            // tracer finds them, by bisection between probes.
            let coplanar = land.tolerances().coplanar_angle;
            if w.and_then(|w| regions[w].as_ref())
                .is_some_and(|r| r.degenerate(coplanar))
            {
                let label = |t: f64| {
                    let q = region.interior_point(k, t);
                    Label::of(
                        land,
                        Start::Vertex {
                            vertex: VertexId(v),
                            down: q,
                        },
                        &rests,
                    )
                    .rest
                };
                let mut found = Vec::new();
                for pair in cuts.windows(2) {
                    bisect_changes(pair[0], pair[1], &label, &mut found);
                }
                cuts.extend(found);
                cuts.sort_by(f64::total_cmp);
                cuts.dedup();
            }
            for pair in cuts.windows(2) {
                let (a, b) = (pair[0], pair[1]);
                let q = region.interior_point(k, 0.5 * (a + b));
                let label = Label::of(
                    land,
                    Start::Vertex {
                        vertex: VertexId(v),
                        down: q,
                    },
                    &rests,
                );
                let area = region.sign * region.sector_area(k, a, b) / four_pi;
                match label.arrival {
                    Some(f) => arrivals[f.0] += area,
                    None => match stalled.iter_mut().find(|s| s.0 == label.rest) {
                        Some(s) => s.1 += area,
                        None => stalled.push((label.rest, area)),
                    },
                }
                pieces.push((a, b, label.rest));
            }
        }
        // The exit chain in angle order: the edges are numbered around the ring, which can start
        // anywhere along the chain, so in edge order the change where the numbering wraps would
        // be lost and a false one recorded at its start.
        pieces.sort_by(|x, y| x.0.total_cmp(&y.0));
        // Only a change of the final rest is a basin boundary that upstream regions need; changes
        // of the arrival face alone are not propagated.
        let mut region = region;
        region.breaks = pieces
            .windows(2)
            .filter(|p| p[1].2 != p[0].2)
            .map(|p| p[1].0)
            .collect();
        regions[v] = Some(region);
        done[v] = true;
    }
    let mut p = PoseProbabilities::route(&rests, &arrivals, &stalled);
    if let Err(e) = check_covered(
        &mut p,
        land.tolerances(),
        land.part_tolerance().surface > 0.0,
    ) {
        return Ok(Err(e));
    }
    Ok(Ok(p))
}
