//! The rotational symmetry group of a part about its centre of mass, up to the part's tolerance.
//!
//! Pushing, squeezing and tipping see only the convex hull and the centre of mass c, so two
//! poses related by a **proper rotation about c that maps the hull onto itself** cannot be told
//! apart by any sensorless plan: every action maps them to poses related by the same rotation.
//! Such a part can be oriented only *up to symmetry* (Goldberg 1993 §5 for polygons; Berretty et
//! al. 2002 for polyhedra), and the planner quotients its states by this group.
//!
//! # Up to the part's tolerance
//! A real part is within its tolerance ε of the mesh ([`crate::tolerance`]), so a rotation is a
//! symmetry when it maps the hull's **surface** onto itself within the tolerance, not vertex onto
//! vertex: a 22-gon and a 24-gon approximation of one circle are one shape. The test is the
//! Hausdorff distance between the hull and its rotated copy, at most τ = 2(ε + ρ): the part is
//! symmetric when some part within its tolerances is, a surface within ε of a symmetric one and a
//! centre of mass within ρ of that one's centre. Two surfaces within ε of one symmetric surface
//! are within 2ε of each other, and a rotation about a centre moved by ρ moves every point by at
//! most 2ρ more. (τ is the numerical [`Tolerances::marginal`] × diagonal for the mesh as drawn.) For convex bodies it is the largest
//! distance of a vertex of either from the other, which is what is measured: a vertex that lands
//! within τ of a hull vertex is within τ at once, and the rest are measured exactly to the solid
//! (the convex hull of the vertices, as triangles: the merged faces' planes are fits within the
//! flatness tolerance, which would overstate the distance by up to that much), over the patch of
//! triangles whose planes the point is outside of, found by a climb on the polar dual.
//!
//! # Algorithm
//! A rotation mapping the hull onto itself maps faces to faces, so it is fixed by where it sends
//! one reference face r and the direction of r's first edge. We take as r the largest face (a
//! large face keeps its shape within a tolerance where small facets do not: an approximate
//! circle's side facets differ, its caps match; among equally large faces, the one whose
//! signature — area, perimeter, distance of its plane from c, each within the tolerance —
//! matches the fewest others), and for every face f with r's signature and every edge j of f we
//! build the
//! rotation taking the frame (normal of r, direction of edge 0) to (normal of f, direction of
//! edge j), and keep it if it passes the surface test. Orientation is preserved by construction
//! (both frames are right-handed), so mirror images are never admitted: they are not rigid
//! motions.
//!
//! Accepted rotations need not be closed under composition when they are only approximate (an
//! icosphere's 60 rotations, found at a tolerance that admits 48 of them, are no group). So the
//! group is built from them: in order of increasing deviation (at a few probe vertices), a
//! rotation joins when the closure of the group so far and it — every product of two elements,
//! until no new one appears — has at most [`MAX_ORDER`] elements that all pass the surface test;
//! otherwise it is left out. A rotation of no finite order up to [`MAX_ORDER`] is left out at
//! once, and after `MAX_REFUSED` (8) refusals in a row the group is complete. The
//! result is closed (every product of two elements is an element within the tolerance, which the
//! tests check), the largest group this greedy choice finds, and never a set that is not a group.
//! A part symmetric about an axis at every angle within the tolerance (a cylinder) gets a finite
//! cyclic or dihedral group of the rotations its faces suggest.
//!
//! Each element maps faces to faces (the face whose normal and plane match the rotated face's
//! within the tolerance, none if no face does) and edges to edges ([`SymmetryGroup::map_edge`]).
//!
//! Complexity: O(F log F) for the signatures plus O(k·m) candidate tests for k candidate faces of
//! m edges, each O(V) vertex look-ups in a hash grid (exact projections, over a patch of the
//! solid's triangles, only for vertices that land away from every vertex), plus O(|G|³) products
//! for the closure, whose rotations are tested only once they are known to close.

use nalgebra::{Matrix3, Point3, Rotation3, Vector2, Vector3};
use serde::Serialize;

use super::Goal;
use crate::hull::{cube_map, FaceId, Polyhedron};
use crate::pose::EdgeId;
use crate::pose::RestingFace;
use crate::tolerance::{PartTolerance, Tolerances};
use crate::FastMap;

/// The largest group order the closure builds (the largest finite rotation groups other than
/// cyclic and dihedral ones, of the icosahedron, have 60 elements).
pub const MAX_ORDER: usize = 120;

/// One proper rotation about the centre of mass mapping the hull onto itself within the
/// group's tolerance.
#[derive(Debug, Clone, Serialize)]
pub struct Symmetry {
    /// The rotation (part frame, about the centre of mass).
    pub rotation: Rotation3<f64>,
    /// `face_map[f]` is the hull face that face f is mapped onto, if one matches.
    pub face_map: Vec<Option<FaceId>>,
    /// The Hausdorff distance between the hull and its rotated copy (0 for the identity).
    pub deviation: f64,
}

/// The rotational symmetry group of a hull about its centre of mass; identity first.
#[derive(Debug, Clone, Serialize)]
pub struct SymmetryGroup {
    /// The group's elements.
    pub elements: Vec<Symmetry>,
    /// The Hausdorff distance τ within which a rotation maps the hull onto itself.
    pub tolerance: f64,
}

impl SymmetryGroup {
    /// Number of elements (1 for an asymmetric part, 24 for a cube).
    pub fn order(&self) -> usize {
        self.elements.len()
    }

    /// The largest deviation of an element: how far from exact the part's symmetry is.
    pub fn deviation(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| e.deviation)
            .fold(0.0, f64::max)
    }

    /// The identity alone: no quotient.
    pub fn identity(hull: &Polyhedron) -> Self {
        SymmetryGroup {
            elements: vec![identity(hull)],
            tolerance: 0.0,
        }
    }

    /// Every image of the pose (`face`, `edge` flush with the jaw) under the group's elements,
    /// the pose itself included (the identity is an element), sorted, each once.
    pub fn pose_images(
        &self,
        faces: &[RestingFace],
        face: FaceId,
        edge: EdgeId,
    ) -> Vec<(FaceId, EdgeId)> {
        let mut out: Vec<(FaceId, EdgeId)> = self
            .elements
            .iter()
            .filter_map(|g| Some((g.face_map[face.0]?, self.map_edge(g, faces, face, edge)?)))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The poses a plan whose goal is `goal` claims when it ends on `face` with `edge` flush:
    /// that pose alone for a unique goal, every image of it under the group otherwise.
    pub fn claimed_poses(
        &self,
        faces: &[RestingFace],
        goal: Goal,
        face: FaceId,
        edge: EdgeId,
    ) -> Vec<(FaceId, EdgeId)> {
        match goal {
            Goal::Unique => vec![(face, edge)],
            Goal::UniqueUpToSymmetry => self.pose_images(faces, face, edge),
        }
    }

    /// The turn about the vertical between the table frame of `face` carried by `g` and the
    /// table frame of its image face: a table-frame direction of polar angle a on `face` is one
    /// of polar angle a + yaw on the image. `faces` is indexed by face id. None when `face` has no
    /// image.
    pub fn yaw(&self, g: &Symmetry, faces: &[RestingFace], face: FaceId) -> Option<f64> {
        let image = g.face_map[face.0]?;
        let x = faces[face.0].rotation.inverse() * Vector3::x();
        let t = faces[image.0].rotation * (g.rotation * x);
        Some(t.y.atan2(t.x))
    }

    /// The edge of face `g.face_map[face]` that edge `edge` of `face` is mapped onto, both in
    /// their table-frame polygons ([`RestingFace`]); `faces` is indexed by face id. The image
    /// edge is the one whose outward normal and distance from the projected centre of mass match
    /// those of the rotated edge within the tolerance (the normal to within the angle the
    /// tolerance turns an edge of this length by); None when no edge does, or the face has no
    /// image.
    pub fn map_edge(
        &self,
        g: &Symmetry,
        faces: &[RestingFace],
        face: FaceId,
        edge: EdgeId,
    ) -> Option<EdgeId> {
        let image = g.face_map[face.0]?;
        let yaw = self.yaw(g, faces, face)?;
        let (rf, rg) = (&faces[face.0], &faces[image.0]);
        let nu = normal_angle(rf, edge) + yaw;
        let len = rf.edge_length(edge);
        let tol_len = self.tolerance.max(1e-12 * len.max(1.0));
        let tol_angle = (2.0 * tol_len / len.max(f64::MIN_POSITIVE)).min(1.0).asin() + 1e-9;
        rg.edges()
            .filter(|&k| {
                (rg.edge_distances[k.0] - rf.edge_distances[edge.0]).abs() <= 2.0 * tol_len
                    && crate::planar::wrap_pi(normal_angle(rg, k) - nu).abs() <= tol_angle
            })
            .min_by(|&a, &b| {
                let da = crate::planar::wrap_pi(normal_angle(rg, a) - nu).abs();
                let db = crate::planar::wrap_pi(normal_angle(rg, b) - nu).abs();
                da.total_cmp(&db)
            })
    }
}

/// Polar angle of edge k's outward normal in its face's table frame.
fn normal_angle(rf: &RestingFace, k: EdgeId) -> f64 {
    let e = rf.edge_direction(k);
    let n = Vector2::new(e.y, -e.x);
    n.y.atan2(n.x)
}

/// The identity rotation, every face onto itself.
fn identity(hull: &Polyhedron) -> Symmetry {
    Symmetry {
        rotation: Rotation3::identity(),
        face_map: (0..hull.faces.len()).map(|f| Some(FaceId(f))).collect(),
        deviation: 0.0,
    }
}

/// The Hausdorff distance τ of the symmetry test for a part at tolerance `part` (module doc):
/// 2(ε + ρ) for surface tolerance ε and centre-of-mass uncertainty ρ.
pub fn symmetry_tolerance(hull: &Polyhedron, tol: &Tolerances, part: &PartTolerance) -> f64 {
    (tol.marginal * hull.diagonal).max(2.0 * part.height())
}

/// The symmetry group of the part in `land` at its tolerance ([`symmetry_tolerance`] of the
/// landscape's physical tolerances).
pub fn symmetry_of(land: &crate::pose::Landscape) -> SymmetryGroup {
    let tau = symmetry_tolerance(land.hull, land.tolerances(), land.part_tolerance());
    symmetry_group(land.hull, &land.com, tau)
}

/// Computes the rotational symmetry group of `hull` about `com` within the Hausdorff distance
/// `tau` (see the module doc; [`symmetry_tolerance`] gives τ for a part).
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::hull::convex_hull;
/// use sensorless::plan::symmetry_group;
/// use sensorless::Tolerances;
/// let mut p = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 2.0] { for z in [0.0, 3.0] { p.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let hull = convex_hull(&p, &tol).unwrap();
/// // A 1 × 2 × 3 box: the identity and the three half-turns about its axes.
/// assert_eq!(symmetry_group(&hull, &Point3::new(0.5, 1.0, 1.5), 1e-6).order(), 4);
/// ```
pub fn symmetry_group(hull: &Polyhedron, com: &Point3<f64>, tau: f64) -> SymmetryGroup {
    let tester = SurfaceTest::new(hull, com, tau);
    let candidates = candidates(hull, com, tau, &tester);
    // Closed group from the accepted rotations, most exact first (module doc).
    let mut group: Vec<Symmetry> = vec![identity(hull)];
    let mut refused = 0;
    for c in candidates {
        if refused >= MAX_REFUSED {
            break;
        }
        if find(&group, &c, &tester).is_some() {
            continue;
        }
        // A rotation of no finite order up to MAX_ORDER generates no finite group.
        if finite_order(&c.rotation, &tester).is_none() {
            continue;
        }
        let Some(deviation) = tester.deviation(&c.rotation) else {
            continue;
        };
        match closure(&group, Symmetry::bare(c.rotation, deviation), &tester) {
            Some(closed) => {
                group = closed;
                refused = 0;
            }
            None => refused += 1,
        }
    }
    let mut elements = group;
    let normals = NormalTree::new(hull);
    for e in elements.iter_mut().skip(1) {
        e.face_map = map_faces(hull, com, &e.rotation, tau, &normals);
    }
    SymmetryGroup {
        elements,
        tolerance: tau,
    }
}

/// Every rotation taking the reference face's frame onto a matching face's frame that passes the
/// surface test at the probe vertices, by increasing deviation there (the whole surface is tested
/// by [`symmetry_group`] for the rotations it keeps).
fn candidates(
    hull: &Polyhedron,
    com: &Point3<f64>,
    tau: f64,
    tester: &SurfaceTest,
) -> Vec<Symmetry> {
    let nf = hull.faces.len();
    let sig: Vec<(f64, f64, f64)> = hull
        .faces
        .iter()
        .map(|f| {
            let m = f.vertices.len();
            let perimeter: f64 = (0..m)
                .map(|k| {
                    (hull.vertices[f.vertices[(k + 1) % m]] - hull.vertices[f.vertices[k]]).norm()
                })
                .sum();
            (f.area, f.offset - f.normal.dot(&com.coords), perimeter)
        })
        .collect();
    let mut by_area: Vec<usize> = (0..nf).collect();
    by_area.sort_by(|&a, &b| sig[a].0.total_cmp(&sig[b].0));
    let matches = |f: usize| -> Vec<usize> {
        let (area, h, perimeter) = sig[f];
        // First-order changes of the area and perimeter when every vertex moves by τ.
        let da = 2.0 * tau * perimeter + 1e-12 * area;
        let lo = by_area.partition_point(|&g| sig[g].0 < area - da);
        by_area[lo..]
            .iter()
            .take_while(|&&g| sig[g].0 <= area + da)
            .copied()
            .filter(|&g| {
                (sig[g].1 - h).abs() <= 2.0 * tau + 1e-12 * h.abs()
                    && (sig[g].2 - perimeter).abs() <= 8.0 * tau + 1e-12 * perimeter
            })
            .collect()
    };
    // The largest face: within a tolerance the big faces keep their shape when small ones do not
    // (an approximate circle's facets differ, its caps match). Among equally large ones, the one
    // with the fewest matches.
    let largest = sig.iter().map(|s| s.0).fold(0.0, f64::max);
    let reference = (0..nf)
        .filter(|&f| sig[f].0 >= largest - 2.0 * tau * sig[f].2 - 1e-12 * largest)
        .min_by(|&a, &b| {
            matches(a)
                .len()
                .cmp(&matches(b).len())
                .then(sig[b].0.total_cmp(&sig[a].0))
                .then(a.cmp(&b))
        })
        .expect("a hull has faces");
    let frame = |f: usize, j: usize| -> Matrix3<f64> {
        let face = &hull.faces[f];
        let m = face.vertices.len();
        let a = hull.vertices[face.vertices[j]];
        let b = hull.vertices[face.vertices[(j + 1) % m]];
        let n = face.normal;
        let e = b - a;
        let e = (e - n * n.dot(&e)).normalize();
        Matrix3::from_columns(&[n, e, n.cross(&e)])
    };
    let fr = frame(reference, 0);
    let mut out: Vec<Symmetry> = Vec::new();
    for f in matches(reference) {
        for j in 0..hull.faces[f].vertices.len() {
            if (f, j) == (reference, 0) {
                continue;
            }
            // Both frames are orthonormal, so their product is a rotation matrix already.
            let rotation = Rotation3::from_matrix_unchecked(frame(f, j) * fr.transpose());
            // The probes only: the whole surface is tested when the rotation is needed.
            if let Some(deviation) = tester.probe(&rotation) {
                if find(&out, &Symmetry::bare(rotation, deviation), tester).is_none() {
                    out.push(Symmetry::bare(rotation, deviation));
                }
            }
        }
    }
    out.sort_by(|a, b| a.deviation.total_cmp(&b.deviation));
    out
}

impl Symmetry {
    fn bare(rotation: Rotation3<f64>, deviation: f64) -> Self {
        Symmetry {
            rotation,
            face_map: Vec::new(),
            deviation,
        }
    }
}

/// Rotations the closure may refuse in a row before the group is taken as complete: on a part
/// symmetric about an axis at every angle within the tolerance (a fine gear, a cylinder) most
/// candidates are rotations by angles that generate no group of at most [`MAX_ORDER`] elements
/// with the ones found, and each refusal costs a closure.
const MAX_REFUSED: usize = 8;

/// The smallest k ≤ [`MAX_ORDER`] with rᵏ the identity (within the tolerance), if any.
fn finite_order(r: &Rotation3<f64>, tester: &SurfaceTest) -> Option<usize> {
    let id = [Symmetry::bare(Rotation3::identity(), 0.0)];
    let mut p = *r;
    for k in 1..=MAX_ORDER {
        if find(&id, &Symmetry::bare(p, 0.0), tester).is_some() {
            return Some(k);
        }
        p = Rotation3::from_matrix_unchecked(p.matrix() * r.matrix());
    }
    None
}

/// The element of `set` equal to `s` (moving every hull vertex by at most the tolerance), if any.
fn find(set: &[Symmetry], s: &Symmetry, tester: &SurfaceTest) -> Option<usize> {
    set.iter().position(|e| {
        (e.rotation.matrix() - s.rotation.matrix()).norm() * tester.reach <= tester.tau.max(1e-12)
    })
}

/// The closure of `group` and `new` under composition, when it stays within [`MAX_ORDER`]
/// elements that all pass the surface test.
///
/// The rotations are closed first and tested after: on a part nearly symmetric about an axis
/// (a torus, a fine gear) most refused candidates generate more than [`MAX_ORDER`] rotations,
/// each of which would pass the test, and that is known without testing any.
fn closure(group: &[Symmetry], new: Symmetry, tester: &SurfaceTest) -> Option<Vec<Symmetry>> {
    let mut all: Vec<Symmetry> = group.to_vec();
    all.push(new);
    let mut fresh = vec![all.len() - 1];
    while let Some(i) = fresh.pop() {
        let n = all.len();
        for j in 0..n {
            for (a, b) in [(i, j), (j, i)] {
                // A product of rotation matrices is one up to rounding (`from_matrix`'s iteration
                // from the identity mangles half-turns).
                let r = Rotation3::from_matrix_unchecked(
                    all[a].rotation.matrix() * all[b].rotation.matrix(),
                );
                let candidate = Symmetry::bare(r, 0.0);
                if find(&all, &candidate, tester).is_some() {
                    continue;
                }
                if all.len() >= MAX_ORDER {
                    return None;
                }
                all.push(candidate);
                fresh.push(all.len() - 1);
            }
        }
    }
    for s in all.iter_mut().skip(group.len() + 1) {
        s.deviation = tester.deviation(&s.rotation)?;
    }
    Some(all)
}

/// The surface test of the module doc for one hull and centre of mass.
struct SurfaceTest<'a> {
    hull: &'a Polyhedron,
    com: Point3<f64>,
    tau: f64,
    grid: VertexGrid<'a>,
    solid: Solid,
    /// The largest distance of a hull vertex from the centre of mass.
    reach: f64,
}

/// Vertices tested first, spread over the index range: a wrong candidate fails one of them.
const SPREAD_PROBES: usize = 8;

impl<'a> SurfaceTest<'a> {
    fn new(hull: &'a Polyhedron, com: &Point3<f64>, tau: f64) -> Self {
        SurfaceTest {
            hull,
            com: *com,
            tau,
            grid: VertexGrid::new(&hull.vertices, tau),
            solid: Solid::new(hull, com),
            reach: hull
                .vertices
                .iter()
                .map(|v| (v - com).norm())
                .fold(0.0, f64::max),
        }
    }

    /// How far `p` lies from the hull, when at most τ: at once when `p` is within τ of a hull
    /// vertex, else measured on the hull's solid ([`Solid::distance`]).
    fn distance(&self, p: &Point3<f64>) -> Option<f64> {
        if let Some(v) = self.grid.find(p, self.tau) {
            return Some((self.hull.vertices[v] - p).norm());
        }
        self.solid.distance(p, self.tau)
    }

    /// The Hausdorff distance between the hull and its image under `r` about the centre of mass,
    /// when at most τ.
    fn deviation(&self, r: &Rotation3<f64>) -> Option<f64> {
        self.probe(r)?;
        self.over(r, 0..self.hull.vertices.len())
    }

    /// The largest distance of the probe vertices (spread over the index range: a wrong candidate
    /// fails one of them) from the hull under `r` and its inverse, when at most τ.
    fn probe(&self, r: &Rotation3<f64>) -> Option<f64> {
        let nv = self.hull.vertices.len();
        let n = SPREAD_PROBES.min(nv);
        self.over(r, (0..n).map(|k| k * nv / n))
    }

    fn over(&self, r: &Rotation3<f64>, vertices: impl Iterator<Item = usize>) -> Option<f64> {
        let map =
            |rot: &Rotation3<f64>, i: usize| self.com + rot * (self.hull.vertices[i] - self.com);
        let inverse = r.inverse();
        let mut worst: f64 = 0.0;
        for i in vertices {
            worst = worst.max(self.distance(&map(r, i))?);
            worst = worst.max(self.distance(&map(&inverse, i))?);
        }
        Some(worst)
    }
}

/// The face map of rotation `r` (module doc): each face onto the face whose normal is nearest the
/// rotated normal, when the normals agree within the angle the tolerance turns the face by and
/// the planes' distances from the centre of mass within 2τ. Faces are visited nearest normal
/// first ([`NormalTree`]), so the first that passes is the answer and the walk ends there or at
/// the angle.
fn map_faces(
    hull: &Polyhedron,
    com: &Point3<f64>,
    r: &Rotation3<f64>,
    tau: f64,
    normals: &NormalTree,
) -> Vec<Option<FaceId>> {
    hull.faces
        .iter()
        .map(|f| {
            let n = r * f.normal;
            let h = f.offset - f.normal.dot(&com.coords);
            let size = f.area.sqrt().max(f64::MIN_POSITIVE);
            let angle = (4.0 * tau / size).min(1.0).asin() + 1e-9;
            // The chord between unit normals `angle` apart, squared.
            let chord2 = 2.0 - 2.0 * angle.cos();
            normals
                .tree
                .nearest_neighbor_iter_with_distance_2([n.x, n.y, n.z])
                .take_while(|(_, d2)| *d2 <= chord2)
                .map(|(g, _)| &hull.faces[g.data])
                .find(|g| {
                    ((g.offset - g.normal.dot(&com.coords)) - h).abs()
                        <= 2.0 * tau + 1e-12 * h.abs()
                })
                .map(|g| g.id)
        })
        .collect()
}

/// The faces' unit normals in an R-tree, for nearest-first walks over the sphere of directions
/// (a small face's normal may turn by up to 90° within the tolerance, so a fixed-radius grid
/// would scan every face for it).
struct NormalTree {
    tree: rstar::RTree<rstar::primitives::GeomWithData<[f64; 3], usize>>,
}

impl NormalTree {
    fn new(hull: &Polyhedron) -> Self {
        let points = hull
            .faces
            .iter()
            .map(|f| {
                rstar::primitives::GeomWithData::new([f.normal.x, f.normal.y, f.normal.z], f.id.0)
            })
            .collect();
        NormalTree {
            tree: rstar::RTree::bulk_load(points),
        }
    }
}

/// The solid of a hull (the convex hull of its vertices) as triangles with their neighbours,
/// for the exact distance of a point near its surface.
///
/// The triangles are parry's hull of the hull's vertices rather than the merged faces, whose
/// planes are fits within the flatness tolerance: the distance is then to the solid itself. A
/// point outside it sees a connected patch of triangles (those whose planes it is outside of),
/// and its nearest point of the solid lies on one of them; so a search finds one such triangle
/// and spreads over the patch. The search climbs `n·(p − c) / (offset − n·c)`, which over the
/// triangles is a linear function on the vertices of the polar dual about the centre of mass c
/// (a convex polytope whose edges join neighbouring triangles), so that every local maximum is
/// the global one: when the climb ends below 1, `p` is inside. With c not strictly inside (no
/// polar dual) every triangle is scanned instead.
struct Solid {
    tris: Vec<[Point3<f64>; 3]>,
    normals: Vec<Vector3<f64>>,
    offsets: Vec<f64>,
    /// `neighbours[t][k]`: the triangle across edge k → k + 1 of triangle t.
    neighbours: Vec<[usize; 3]>,
    com: Point3<f64>,
    /// Whether c lies strictly inside every triangle's plane (the climb is valid).
    climb: bool,
    /// The starting triangle per cell of a cube map of directions from c: the one whose normal
    /// is nearest the cell's centre direction.
    starts: Vec<usize>,
}

impl Solid {
    fn new(hull: &Polyhedron, com: &Point3<f64>) -> Self {
        let tris = solid_triangles(hull);
        let normals: Vec<Vector3<f64>> = tris
            .iter()
            .map(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).normalize())
            .collect();
        let offsets: Vec<f64> = tris
            .iter()
            .zip(&normals)
            .map(|(t, n)| n.dot(&t[0].coords))
            .collect();
        let mut edges: FastMap<([u64; 3], [u64; 3]), usize> = FastMap::default();
        let key = |p: &Point3<f64>| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                edges.insert((key(&t[k]), key(&t[(k + 1) % 3])), i);
            }
        }
        let neighbours: Vec<[usize; 3]> = tris
            .iter()
            .enumerate()
            .map(|(i, t)| {
                std::array::from_fn(|k| {
                    edges
                        .get(&(key(&t[(k + 1) % 3]), key(&t[k])))
                        .copied()
                        .unwrap_or(i)
                })
            })
            .collect();
        let scale = hull.diagonal.max(f64::MIN_POSITIVE);
        let closed = neighbours
            .iter()
            .enumerate()
            .all(|(i, nb)| nb.iter().all(|&j| j != i));
        let climb = closed
            && normals
                .iter()
                .zip(&offsets)
                .all(|(n, o)| o - n.dot(&com.coords) > 1e-9 * scale);
        let mut solid = Solid {
            tris,
            normals,
            offsets,
            neighbours,
            com: *com,
            climb,
            starts: Vec::new(),
        };
        solid.starts = (0..cube_map::CELLS)
            .map(|cell| {
                let d = cube_map::direction(cell);
                (0..solid.tris.len())
                    .max_by(|&a, &b| {
                        solid.normals[a]
                            .dot(&d)
                            .total_cmp(&solid.normals[b].dot(&d))
                    })
                    .unwrap_or(0)
            })
            .collect();
        solid
    }

    /// How far `p` lies outside triangle t's plane (negative inside).
    fn height(&self, t: usize, p: &Point3<f64>) -> f64 {
        self.normals[t].dot(&p.coords) - self.offsets[t]
    }

    /// The climbed function of the type doc; above 1 exactly when `p` is outside t's plane.
    fn ratio(&self, t: usize, p: &Point3<f64>) -> f64 {
        let n = &self.normals[t];
        n.dot(&(p - self.com)) / (self.offsets[t] - n.dot(&self.com.coords))
    }

    /// A triangle whose plane `p` is outside of, if any.
    fn outside_triangle(&self, p: &Point3<f64>) -> Option<usize> {
        if !self.climb {
            return (0..self.tris.len()).find(|&t| self.height(t, p) > 0.0);
        }
        let mut cur = self.starts[cube_map::cell(&(p - self.com))];
        let mut value = self.ratio(cur, p);
        let mut plateau: Vec<usize> = Vec::new();
        let mut seen: FastMap<usize, ()> = FastMap::default();
        loop {
            if value > 1.0 {
                return Some(cur);
            }
            let best = self.neighbours[cur]
                .iter()
                .map(|&t| (self.ratio(t, p), t))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .expect("three neighbours");
            if best.0 > value {
                (value, cur) = best;
                plateau.clear();
                seen.clear();
                continue;
            }
            // A local maximum up to rounding: coplanar triangles share one value, so look over
            // the plateau for a way up before concluding that `p` is inside.
            let flat = 1e-12 * value.abs().max(1.0);
            seen.insert(cur, ());
            for &t in &self.neighbours[cur] {
                if self.ratio(t, p) >= value - flat && seen.insert(t, ()).is_none() {
                    plateau.push(t);
                }
            }
            match plateau.pop() {
                Some(t) => {
                    cur = t;
                    value = value.max(self.ratio(t, p));
                }
                None => return None,
            }
        }
    }

    /// The distance from `p` to the solid when at most `tau`: 0 inside; else the least distance
    /// to the triangles of the patch `p` is outside of, None when one of their planes is more
    /// than `tau` away.
    ///
    /// The patch is searched nearest triangle first, and the search ends at a triangle that
    /// contains the projection of `p` on its plane: the solid lies behind every plane, so no
    /// point of it is nearer than that projection. On a flat face of many triangles this walks
    /// towards the projection instead of over the face.
    fn distance(&self, p: &Point3<f64>, tau: f64) -> Option<f64> {
        let Some(seed) = self.outside_triangle(p) else {
            return Some(0.0);
        };
        let mut queue = std::collections::BinaryHeap::new();
        let mut seen: FastMap<usize, ()> = FastMap::default();
        seen.insert(seed, ());
        queue.push(Nearest(triangle_distance(&self.tris[seed], p), seed));
        let mut nearest = f64::INFINITY;
        while let Some(Nearest(d, t)) = queue.pop() {
            let h = self.height(t, p);
            if h > tau {
                return None;
            }
            nearest = nearest.min(d);
            if d <= h + 1e-12 * d {
                break;
            }
            for &u in &self.neighbours[t] {
                if self.height(u, p) > 0.0 && seen.insert(u, ()).is_none() {
                    queue.push(Nearest(triangle_distance(&self.tris[u], p), u));
                }
            }
        }
        (nearest <= tau).then_some(nearest)
    }
}

/// A triangle and its distance, ordered nearest first in a max-heap.
#[derive(PartialEq)]
struct Nearest(f64, usize);

impl Eq for Nearest {}

impl PartialOrd for Nearest {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Nearest {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// The triangles of the solid of `hull`: parry's convex hull of its vertices, or (should parry
/// fail on points that already form a hull) the fans of its faces.
fn solid_triangles(hull: &Polyhedron) -> Vec<[Point3<f64>; 3]> {
    let input: Vec<parry3d_f64::math::Vector> = hull
        .vertices
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
        .collect();
    let parry = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&input));
    if let Ok(Ok((v, t))) = parry {
        let point = |i: u32| Point3::new(v[i as usize].x, v[i as usize].y, v[i as usize].z);
        if t.len() >= 4 {
            return t
                .iter()
                .map(|t| [point(t[0]), point(t[1]), point(t[2])])
                .collect();
        }
    }
    hull.faces
        .iter()
        .flat_map(|f| {
            let a = hull.vertices[f.vertices[0]];
            f.vertices
                .windows(2)
                .skip(1)
                .map(move |w| [a, hull.vertices[w[0]], hull.vertices[w[1]]])
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Distance from `p` to the triangle `t` (parry's exact projection).
fn triangle_distance(t: &[Point3<f64>; 3], p: &Point3<f64>) -> f64 {
    use parry3d_f64::query::PointQuery;
    let v = |q: &Point3<f64>| parry3d_f64::math::Vector::new(q.x, q.y, q.z);
    parry3d_f64::shape::Triangle::new(v(&t[0]), v(&t[1]), v(&t[2]))
        .distance_to_local_point(v(p), true)
}

/// Hull vertices in a hash grid of cells 2·eps wide, so that every vertex within eps of a point
/// lies in the 2 × 2 × 2 block of cells nearest to it.
struct VertexGrid<'a> {
    points: &'a [Point3<f64>],
    cell: f64,
    cells: FastMap<[i64; 3], Vec<usize>>,
}

impl<'a> VertexGrid<'a> {
    fn new(points: &'a [Point3<f64>], eps: f64) -> Self {
        // A zero tolerance still needs a positive cell; the lookup then demands exact equality.
        let cell = if eps > 0.0 {
            2.0 * eps
        } else {
            f64::MIN_POSITIVE
        };
        let mut cells: FastMap<[i64; 3], Vec<usize>> = FastMap::default();
        for (i, p) in points.iter().enumerate() {
            cells.entry(Self::key(p, cell, 0.0)).or_default().push(i);
        }
        VertexGrid {
            points,
            cell,
            cells,
        }
    }

    fn key(p: &Point3<f64>, cell: f64, shift: f64) -> [i64; 3] {
        let k = |x: f64| (x / cell - shift).floor() as i64;
        [k(p.x), k(p.y), k(p.z)]
    }

    /// The nearest grid vertex within `eps` of `p`.
    fn find(&self, p: &Point3<f64>, eps: f64) -> Option<usize> {
        let base = Self::key(p, self.cell, 0.5);
        let mut best: Option<(f64, usize)> = None;
        for dx in 0..2 {
            for dy in 0..2 {
                for dz in 0..2 {
                    let key = [base[0] + dx, base[1] + dy, base[2] + dz];
                    for &i in self.cells.get(&key).into_iter().flatten() {
                        let d = (self.points[i] - p).norm();
                        if d <= eps && best.is_none_or(|b| d < b.0) {
                            best = Some((d, i));
                        }
                    }
                }
            }
        }
        best.map(|b| b.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull;

    fn group_of(points: &[Point3<f64>], com: Point3<f64>, rel: f64) -> SymmetryGroup {
        let tol = Tolerances::default();
        let hull = convex_hull(points, &tol).unwrap();
        let tau = (tol.marginal * hull.diagonal).max(rel * hull.diagonal);
        symmetry_group(&hull, &com, tau)
    }

    fn order_of(points: &[Point3<f64>], com: Point3<f64>) -> usize {
        group_of(points, com, 0.0).order()
    }

    /// Every product of two elements is an element (moving no vertex by more than τ).
    pub(crate) fn assert_closed(g: &SymmetryGroup, hull: &Polyhedron, com: &Point3<f64>) {
        let reach = hull
            .vertices
            .iter()
            .map(|v| (v - com).norm())
            .fold(0.0, f64::max);
        for a in &g.elements {
            for b in &g.elements {
                let p = a.rotation * b.rotation;
                let found = g.elements.iter().any(|e| {
                    (e.rotation.matrix() - p.matrix()).norm() * reach <= g.tolerance.max(1e-12)
                });
                assert!(found, "the product of two elements is not an element");
            }
        }
    }

    fn cuboid(a: f64, b: f64, c: f64) -> Vec<Point3<f64>> {
        let mut p = Vec::new();
        for x in [0.0, a] {
            for y in [0.0, b] {
                for z in [0.0, c] {
                    p.push(Point3::new(x, y, z));
                }
            }
        }
        p
    }

    fn prism(n: usize, h: f64) -> Vec<Point3<f64>> {
        let mut p = Vec::new();
        for k in 0..n {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            p.push(Point3::new(t.cos(), t.sin(), 0.0));
            p.push(Point3::new(t.cos(), t.sin(), h));
        }
        p
    }

    #[test]
    fn boxes_have_the_orders_of_their_point_groups() {
        // Cube: the rotation group O (24). Square box: D4 (8). Three distinct sides: D2 (4).
        assert_eq!(
            order_of(&cuboid(1.0, 1.0, 1.0), Point3::new(0.5, 0.5, 0.5)),
            24
        );
        assert_eq!(
            order_of(&cuboid(1.0, 1.0, 2.0), Point3::new(0.5, 0.5, 1.0)),
            8
        );
        assert_eq!(
            order_of(&cuboid(1.0, 2.0, 3.0), Point3::new(0.5, 1.0, 1.5)),
            4
        );
    }

    #[test]
    fn an_off_centre_mass_breaks_the_symmetry() {
        // Moving the centre of mass along the cube's z axis leaves the 4 rotations about it.
        assert_eq!(
            order_of(&cuboid(1.0, 1.0, 1.0), Point3::new(0.5, 0.5, 0.4)),
            4
        );
        // Off every axis: nothing but the identity.
        assert_eq!(
            order_of(&cuboid(1.0, 1.0, 1.0), Point3::new(0.45, 0.52, 0.4)),
            1
        );
    }

    #[test]
    fn prisms_and_the_tetrahedron() {
        // Regular n-prism (height ≠ side): the dihedral group D_n of order 2n.
        for n in [3usize, 5, 6, 7, 12] {
            assert_eq!(
                order_of(&prism(n, 0.8), Point3::new(0.0, 0.0, 0.4)),
                2 * n,
                "n = {n}"
            );
        }
        // Regular tetrahedron: the rotation group T (12).
        let t = [
            (1.0, 1.0, 1.0),
            (1.0, -1.0, -1.0),
            (-1.0, 1.0, -1.0),
            (-1.0, -1.0, 1.0),
        ]
        .map(|(x, y, z)| Point3::new(x, y, z));
        assert_eq!(order_of(&t, Point3::origin()), 12);
    }

    #[test]
    fn mirror_images_are_not_rotations() {
        // Right triangle with legs 3 (x) and 1 (z) extruded over y ∈ [0, 1]: its only symmetry
        // is the mirror y ↦ 1 − y. A half-turn would have to swap or negate the unequal legs.
        let p = [
            (0.0, 0.0, 0.0),
            (3.0, 0.0, 0.0),
            (0.0, 0.0, 1.0),
            (0.0, 1.0, 0.0),
            (3.0, 1.0, 0.0),
            (0.0, 1.0, 1.0),
        ]
        .map(|(x, y, z)| Point3::new(x, y, z));
        assert_eq!(order_of(&p, Point3::new(1.0, 0.5, 1.0 / 3.0)), 1);
    }

    #[test]
    fn every_element_maps_faces_to_congruent_faces_and_the_group_is_closed() {
        let tol = Tolerances::default();
        let hull = convex_hull(&cuboid(1.0, 1.0, 2.0), &tol).unwrap();
        let com = Point3::new(0.5, 0.5, 1.0);
        let g = symmetry_group(&hull, &com, 1e-6);
        assert_closed(&g, &hull, &com);
        for s in &g.elements {
            for f in &hull.faces {
                let img = hull.face(s.face_map[f.id.0].expect("a box face has an image"));
                assert!((s.rotation * f.normal - img.normal).norm() < 1e-9);
                assert!((f.area - img.area).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_jittered_box_keeps_its_group_at_the_part_tolerance() {
        // One vertex of the 1 × 2 × 3 box moved by 1e-4 of the diagonal: vertex for vertex it is
        // no longer symmetric, within 2 × 1e-3 of the diagonal it is.
        let mut p = cuboid(1.0, 2.0, 3.0);
        p[5] += Vector3::new(0.3, -0.5, 0.8).normalize() * 1e-4 * 14f64.sqrt();
        let com = Point3::new(0.5, 1.0, 1.5);
        assert_eq!(order_of(&p, com), 1);
        // At the part tolerance the faces split by the moved vertex are one face again.
        let tol = Tolerances::default();
        let drawn = convex_hull(&p, &tol).unwrap();
        let (hull, _) = crate::hull::mechanics_hull(&drawn, 1e-3 * drawn.diagonal).unwrap();
        let g = symmetry_group(&hull, &com, 2e-3 * drawn.diagonal);
        assert_eq!(g.order(), 4);
        assert_closed(&g, &hull, &com);
    }

    #[test]
    fn a_prism_with_a_22_gon_and_a_24_gon_cap_is_symmetric_about_its_axis() {
        // The two caps approximate one circle: each cap's vertices lie within r(1 − cos(π/22))
        // = 0.0102 of the other's polygon. At a tolerance above that, the rotations about the axis
        // by 2π/22 map the hull onto itself; at the mesh's own tolerance only the half-turn about
        // the axis does (both 22 and 24 are even).
        let mut p = Vec::new();
        for (n, z) in [(22usize, 0.0), (24, 1.0)] {
            for k in 0..n {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                p.push(Point3::new(t.cos(), t.sin(), z));
            }
        }
        let com = Point3::new(0.0, 0.0, 0.5);
        let exact = group_of(&p, com, 0.0);
        assert_eq!(exact.order(), 2);
        let tol = Tolerances::default();
        let hull = convex_hull(&p, &tol).unwrap();
        let g = symmetry_group(&hull, &com, 0.012);
        assert!(g.order() >= 22, "order {}", g.order());
        assert_closed(&g, &hull, &com);
        // Every element turns about the axis, or turns it over.
        for e in &g.elements {
            assert!((e.rotation * Vector3::z()).z.abs() > 1.0 - 1e-9);
        }
        assert!(g.deviation() > 0.0 && g.deviation() <= 0.012);
    }

    /// Brute force: 0 inside every triangle's plane, else the least distance to any triangle.
    fn brute_distance(solid: &Solid, p: &Point3<f64>) -> f64 {
        if (0..solid.tris.len()).all(|t| solid.height(t, p) <= 0.0) {
            return 0.0;
        }
        solid
            .tris
            .iter()
            .map(|t| triangle_distance(t, p))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn solid_distances_match_brute_force() {
        use rand::{Rng, SeedableRng};
        // A random round hull, and a box whose faces are fans of many coplanar triangles (the
        // plateaus of the climb).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let round: Vec<Point3<f64>> = (0..200)
            .map(|_| {
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                Point3::from(v.normalize().component_mul(&Vector3::new(2.0, 1.0, 0.7)))
            })
            .collect();
        let mut boxy = cuboid(2.0, 1.0, 3.0);
        for i in 0..=8 {
            for j in 0..=8 {
                let (u, v) = (i as f64 / 8.0, j as f64 / 8.0);
                boxy.push(Point3::new(2.0 * u, v, 0.0));
                boxy.push(Point3::new(2.0 * u, v, 3.0));
                boxy.push(Point3::new(0.0, v, 3.0 * u));
                boxy.push(Point3::new(2.0 * u, 1.0, 3.0 * v));
            }
        }
        let tol = Tolerances::default();
        for (points, com) in [
            (round, Point3::new(0.05, -0.02, 0.01)),
            (boxy, Point3::new(1.0, 0.5, 1.5)),
        ] {
            let hull = convex_hull(&points, &tol).unwrap();
            let solid = Solid::new(&hull, &com);
            assert!(solid.climb);
            let tau = 0.05;
            let (mut inside, mut near, mut far) = (0, 0, 0);
            for _ in 0..3000 {
                // Points near the surface: a hull vertex moved by up to 2τ.
                let v = hull.vertices[rng.random_range(0..hull.vertices.len())];
                let d = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let p = v + d * 2.0 * tau;
                let want = brute_distance(&solid, &p);
                match solid.distance(&p, tau) {
                    Some(got) => {
                        assert!(want <= tau, "{p}: {got} but brute force {want}");
                        assert!((got - want).abs() <= 1e-12, "{p}: {got} vs {want}");
                        if want == 0.0 {
                            inside += 1;
                        } else {
                            near += 1;
                        }
                    }
                    None => {
                        assert!(want > tau, "{p}: refused but brute force {want}");
                        far += 1;
                    }
                }
            }
            assert!(
                inside > 100 && near > 100 && far > 100,
                "{inside} {near} {far}"
            );
        }
    }
}
