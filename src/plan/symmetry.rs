//! The rotational symmetry group of a part about its centre of mass.
//!
//! Pushing, squeezing and tipping see only the convex hull and the centre of mass c, so two
//! poses related by a **proper rotation about c that maps the hull onto itself** cannot be told
//! apart by any sensorless plan: every action maps them to poses related by the same rotation.
//! Such a part can be oriented only *up to symmetry* (Goldberg 1993 §5 for polygons; Berretty et
//! al. 2002 for polyhedra), and the planner quotients its states by this group.
//!
//! # Algorithm
//! A rotation mapping the hull onto itself maps faces to faces, so it is fixed by where it sends
//! one reference face r and the first edge of r. We take as r a face whose signature
//! (number of vertices, area, distance of its plane from c) matches the fewest other faces, and
//! for every face f with r's signature and every edge j of f of the same length as r's edge 0 we
//! build the rotation taking the frame (normal of r, direction of edge 0) to (normal of f,
//! direction of edge j). The candidate is kept if it maps **every hull vertex onto a hull vertex
//! within [`Tolerances::marginal`] × diagonal** (looked up in a hash grid); the identity (r onto
//! itself, edge 0 onto edge 0) is kept without the check. Orientation is
//! preserved by construction (both frames are right-handed), so mirror images are never
//! admitted: they are not rigid motions.
//!
//! Complexity: O(F log F) for the signatures plus O(k·m·V) for k candidate faces of m edges on a
//! hull of V vertices; an asymmetric part typically has k = 1, takes the identity without a
//! lookup, and rejects each wrong candidate at its first vertex.

use nalgebra::{Matrix3, Point3, Rotation3};
use serde::Serialize;

use crate::hull::{FaceId, Polyhedron};
use crate::pose::RestingFace;
use crate::tolerance::Tolerances;
use crate::FastMap;

/// One proper rotation about the centre of mass mapping the hull onto itself.
#[derive(Debug, Clone, Serialize)]
pub struct Symmetry {
    /// The rotation (part frame, about the centre of mass).
    pub rotation: Rotation3<f64>,
    /// `vertex_map[v]` is the hull vertex that vertex v is mapped onto.
    pub vertex_map: Vec<usize>,
    /// `face_map[f]` is the hull face that face f is mapped onto.
    pub face_map: Vec<FaceId>,
}

/// The rotational symmetry group of a hull about its centre of mass; identity first.
#[derive(Debug, Clone, Serialize)]
pub struct SymmetryGroup {
    /// The group's elements.
    pub elements: Vec<Symmetry>,
}

impl SymmetryGroup {
    /// Number of elements (1 for an asymmetric part, 24 for a cube).
    pub fn order(&self) -> usize {
        self.elements.len()
    }

    /// The edge of face `g.face_map[face]` that edge `edge` of `face` is mapped onto, both in
    /// their table-frame polygons ([`RestingFace`]); `faces` is indexed by face id.
    pub fn map_edge(
        &self,
        g: &Symmetry,
        faces: &[RestingFace],
        face: FaceId,
        edge: usize,
    ) -> usize {
        self.try_map_edge(g, faces, face, edge)
            .expect("a verified symmetry maps a face's vertices onto its image face's vertices")
    }

    /// [`map_edge`](Self::map_edge) where `faces` need not be the faces the group was verified
    /// on (a perturbed part's, whose polygons may have lost a vertex): `None` when the image face
    /// has no vertex the edge's first vertex maps onto.
    pub fn try_map_edge(
        &self,
        g: &Symmetry,
        faces: &[RestingFace],
        face: FaceId,
        edge: usize,
    ) -> Option<usize> {
        let v = g.vertex_map[faces[face.0].hull_vertices[edge]];
        faces[g.face_map[face.0].0]
            .hull_vertices
            .iter()
            .position(|&w| w == v)
    }
}

/// The identity rotation, every vertex and face onto itself.
fn identity(hull: &Polyhedron) -> Symmetry {
    Symmetry {
        rotation: Rotation3::identity(),
        vertex_map: (0..hull.vertices.len()).collect(),
        face_map: (0..hull.faces.len()).map(FaceId).collect(),
    }
}

/// Vertices tested before a candidate symmetry's full vertex map.
const SPREAD_PROBES: usize = 8;

/// Computes the rotational symmetry group of `hull` about `com` (see the module doc).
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
/// assert_eq!(symmetry_group(&hull, &Point3::new(0.5, 1.0, 1.5), &tol).order(), 4);
/// ```
pub fn symmetry_group(hull: &Polyhedron, com: &Point3<f64>, tol: &Tolerances) -> SymmetryGroup {
    let eps = tol.marginal * hull.diagonal;
    let nf = hull.faces.len();
    let sig: Vec<(usize, f64, f64, f64)> = hull
        .faces
        .iter()
        .map(|f| {
            let m = f.vertices.len();
            let perimeter: f64 = (0..m)
                .map(|k| {
                    (hull.vertices[f.vertices[(k + 1) % m]] - hull.vertices[f.vertices[k]]).norm()
                })
                .sum();
            (m, f.area, f.offset - f.normal.dot(&com.coords), perimeter)
        })
        .collect();
    // Signature matches, found through the faces sorted by area.
    let mut by_area: Vec<usize> = (0..nf).collect();
    by_area.sort_by(|&a, &b| sig[a].1.total_cmp(&sig[b].1));
    let matches = |f: usize| -> Vec<usize> {
        let (m, area, h, perimeter) = sig[f];
        // First-order change of the area when every vertex moves by eps.
        let da = 4.0 * eps * perimeter;
        let lo = by_area.partition_point(|&g| sig[g].1 < area - da);
        by_area[lo..]
            .iter()
            .take_while(|&&g| sig[g].1 <= area + da)
            .copied()
            .filter(|&g| sig[g].0 == m && (sig[g].2 - h).abs() <= 4.0 * eps)
            .collect()
    };
    let counts: Vec<usize> = (0..nf).map(|f| matches(f).len()).collect();
    let reference = (0..nf)
        .min_by(|&a, &b| {
            counts[a]
                .cmp(&counts[b])
                .then(sig[b].1.total_cmp(&sig[a].1))
                .then(a.cmp(&b))
        })
        .expect("a hull has faces");
    let grid = VertexGrid::new(&hull.vertices, eps);
    let mut directed: FastMap<(usize, usize), usize> = FastMap::default();
    for f in &hull.faces {
        let m = f.vertices.len();
        for k in 0..m {
            directed.insert((f.vertices[k], f.vertices[(k + 1) % m]), f.id.0);
        }
    }
    let frame = |f: usize, j: usize| -> (Matrix3<f64>, Point3<f64>, f64) {
        let face = &hull.faces[f];
        let m = face.vertices.len();
        let a = hull.vertices[face.vertices[j]];
        let b = hull.vertices[face.vertices[(j + 1) % m]];
        let n = face.normal;
        let e = b - a;
        let len = e.norm();
        let e = (e - n * n.dot(&e)).normalize();
        (Matrix3::from_columns(&[n, e, n.cross(&e)]), a, len)
    };
    let (fr, ra, rlen) = frame(reference, 0);
    let mut elements: Vec<Symmetry> = Vec::new();
    for f in matches(reference) {
        for j in 0..hull.faces[f].vertices.len() {
            if (f, j) == (reference, 0) {
                // The identity needs no check: on an asymmetric part (the common case) checking
                // it against every vertex was most of this function's work.
                elements.push(identity(hull));
                continue;
            }
            let (ff, fa, flen) = frame(f, j);
            if (flen - rlen).abs() > 2.0 * eps {
                continue;
            }
            let m = ff * fr.transpose();
            let map = |p: &Point3<f64>| com + m * (p - com);
            if (map(&ra) - fa).norm() > eps {
                continue;
            }
            // A wrong candidate still maps the reference face and its surroundings onto hull
            // vertices; vertices spread over the index range reject it before the full map.
            let nv = hull.vertices.len();
            if (0..SPREAD_PROBES)
                .map(|k| k * nv / SPREAD_PROBES)
                .any(|i| grid.find(&map(&hull.vertices[i]), eps).is_none())
            {
                continue;
            }
            let Some(vertex_map) = hull
                .vertices
                .iter()
                .map(|p| grid.find(&map(p), eps))
                .collect::<Option<Vec<usize>>>()
            else {
                continue;
            };
            let Some(face_map) = map_faces(hull, &vertex_map, &directed) else {
                continue;
            };
            elements.push(Symmetry {
                // Both frames are orthonormal, so their product is a rotation matrix already.
                rotation: Rotation3::from_matrix_unchecked(m),
                vertex_map,
                face_map,
            });
        }
    }
    elements.dedup_by(|a, b| a.vertex_map == b.vertex_map);
    // Identity first (always there: the reference face onto itself, edge 0 onto edge 0).
    let i = elements
        .iter()
        .position(|s| s.vertex_map.iter().enumerate().all(|(v, &w)| v == w))
        .expect("the reference face is among its own matches");
    elements.swap(0, i);
    SymmetryGroup { elements }
}

/// The face permutation induced by a vertex permutation, if it is one (a proper rotation maps
/// each directed boundary edge onto a directed boundary edge of the image face).
fn map_faces(
    hull: &Polyhedron,
    vertex_map: &[usize],
    directed: &FastMap<(usize, usize), usize>,
) -> Option<Vec<FaceId>> {
    let mut seen = vec![false; hull.faces.len()];
    let mut out = Vec::with_capacity(hull.faces.len());
    for f in &hull.faces {
        let m = f.vertices.len();
        let mut image = None;
        for k in 0..m {
            let e = (
                vertex_map[f.vertices[k]],
                vertex_map[f.vertices[(k + 1) % m]],
            );
            let g = *directed.get(&e)?;
            if image.is_some_and(|i| i != g) {
                return None;
            }
            image = Some(g);
        }
        let g = image?;
        if std::mem::replace(&mut seen[g], true) || hull.faces[g].vertices.len() != m {
            return None;
        }
        out.push(FaceId(g));
    }
    Some(out)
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

    fn order_of(points: &[Point3<f64>], com: Point3<f64>) -> usize {
        let tol = Tolerances::default();
        let hull = convex_hull(points, &tol).unwrap();
        symmetry_group(&hull, &com, &tol).order()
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
        for n in [3usize, 5, 6, 7] {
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
    fn every_element_maps_faces_to_congruent_faces() {
        let tol = Tolerances::default();
        let hull = convex_hull(&cuboid(1.0, 1.0, 2.0), &tol).unwrap();
        let com = Point3::new(0.5, 0.5, 1.0);
        let g = symmetry_group(&hull, &com, &tol);
        for s in &g.elements {
            for f in &hull.faces {
                let img = hull.face(s.face_map[f.id.0]);
                assert!((s.rotation * f.normal - img.normal).norm() < 1e-9);
                assert!((f.area - img.area).abs() < 1e-9);
            }
        }
    }
}
