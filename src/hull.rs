//! The convex hull of a part as a polyhedron of **merged planar polygon faces**.
//!
//! A part resting on a table touches it with its convex hull, so every mechanical question in this
//! crate (stable faces, push functions, tipping) is asked of the hull. The triangles come from
//! parry3d-f64's `try_convex_hull` (the f64 build: the f32 build merges facets whose normals differ by
//! up to ~1.5°, which collapses a 256-segment cylinder into four faces). Coplanar hull triangles are
//! then merged into polygon faces under explicit tolerances
//! ([`Tolerances::coplanar_distance`], [`Tolerances::coplanar_angle`]):
//!
//! 1. triangles are taken as seeds in decreasing order of area;
//! 2. a seed grows over neighbouring triangles whose vertices all lie within
//!    `coplanar_distance × diagonal` of the **seed's** plane and whose normal is within
//!    `coplanar_angle` of the seed's normal (measuring against the seed, not the growing average,
//!    keeps a finely tessellated curved surface from chaining into one face);
//! 3. slivers (area below `coplanar_distance × diagonal²`, whose normals are noise) are not grown
//!    over; each joins the face across its longest edge when it lies in that face's plane, or
//!    becomes a face of its own;
//! 4. neighbouring faces whose normals are within `coplanar_angle` and whose vertices all lie
//!    within `coplanar_distance × diagonal` of each other's plane (the planes of step 5) are merged
//!    until no two neighbours are: the seed-relative growth stops at a
//!    sliver that cuts a fan of coplanar triangles in two, at a coplanar sliver left on its own,
//!    and at a triangle just beyond `coplanar_angle` of the seed, each of which would otherwise
//!    leave one plane as several faces and one resting pose as several;
//! 5. the face normal is the area-weighted mean of its triangles' normals; its plane is the hull's
//!    supporting plane with that normal (through the face's highest vertex), which is where the
//!    table is when the part rests on the face;
//! 6. the boundary loop is walked counter-clockwise seen from outside, and boundary vertices that are
//!    collinear with their neighbours (within [`Tolerances::collinear_distance`]) and border the same
//!    neighbouring face on both sides are dropped — from both faces at once, and never from a
//!    triangle, so neighbouring loops keep sharing every edge.
//!
//! Each [`Face`] knows the face across each of its edges, so the polyhedron is a complete
//! face-adjacency structure. A flat or degenerate point set is a [`HullError`], never a silent
//! zero-volume hull.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::tolerance::Tolerances;
use crate::{FastMap, FastSet};

/// Index of a face of a [`Polyhedron`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FaceId(pub usize);

/// Index of a vertex of a [`Polyhedron`] (into [`Polyhedron::vertices`]); the JSON documents
/// write it as the bare number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct VertexId(pub usize);

/// The hull's points indexed by vertex id.
impl std::ops::Index<VertexId> for [Point3<f64>] {
    type Output = Point3<f64>;
    fn index(&self, v: VertexId) -> &Point3<f64> {
        &self[v.0]
    }
}

/// [`Polyhedron::vertices`] indexed by vertex id. Needed beside the slice's: indexing a `Vec`
/// picks `Vec`'s own generic `Index` and does not fall back to the slice.
impl std::ops::Index<VertexId> for Vec<Point3<f64>> {
    type Output = Point3<f64>;
    fn index(&self, v: VertexId) -> &Point3<f64> {
        &self[v.0]
    }
}

impl std::fmt::Display for VertexId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// One planar face of the hull.
#[derive(Debug, Clone)]
pub struct Face {
    /// This face's index in [`Polyhedron::faces`].
    pub id: FaceId,
    /// Outward unit normal.
    pub normal: Vector3<f64>,
    /// Plane offset: the face lies in `normal · p = offset`.
    pub offset: f64,
    /// Vertex loop, counter-clockwise seen from outside.
    pub vertices: Vec<VertexId>,
    /// `neighbours[k]` is the face across the edge `vertices[k] → vertices[k + 1]`.
    pub neighbours: Vec<FaceId>,
    /// Area of the face polygon.
    pub area: f64,
}

/// A convex polyhedron with merged planar faces.
#[derive(Debug, Clone)]
pub struct Polyhedron {
    /// Hull vertices (only those used by some face).
    pub vertices: Vec<Point3<f64>>,
    /// Faces, ordered by decreasing area of their seed triangle.
    pub faces: Vec<Face>,
    /// Diagonal of the input points' bounding box: the length scale of the tolerances.
    pub diagonal: f64,
    /// Number of triangles parry returned before merging.
    pub n_triangles: usize,
    /// Volume enclosed by the hull.
    pub volume: f64,
}

/// Why a hull could not be built.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum HullError {
    /// Fewer than 4 input points, or some coordinate is NaN or infinite. Check the mesh.
    #[error("convex hull needs at least 4 finite points, got {points} ({non_finite} non-finite)")]
    TooFewPoints {
        /// Number of points given.
        points: usize,
        /// How many of them had a NaN or infinite coordinate.
        non_finite: usize,
    },
    /// The points are (nearly) coplanar: the hull has no volume to rest on.
    #[error(
        "flat hull: thickness {thickness:.3e} is below {limit:.3e} (coplanar_distance × diagonal {diagonal:.3e})"
    )]
    Flat {
        /// Estimated thickness 2·volume/area of the hull.
        thickness: f64,
        /// Threshold it was compared with.
        limit: f64,
        /// Bounding-box diagonal of the points.
        diagonal: f64,
    },
    /// parry's hull algorithm failed on this input (degenerate or numerically hard point set).
    #[error("convex hull failed: {0}")]
    Parry(String),
    /// The merged faces do not form a closed polyhedron: the merging tolerances are too loose for
    /// this part (a face grew into a non-disc region).
    #[error("face merging produced an invalid face around hull vertex {vertex}: {detail}; tighten coplanar tolerances")]
    BadMerge {
        /// A hull vertex where the problem shows.
        vertex: usize,
        /// What went wrong.
        detail: String,
    },
    /// The hull returned by parry is not convex (a face has a neighbour above its plane). This is a
    /// numerical failure of the hull algorithm on this point set, not a property of the part.
    #[error("convex hull is not convex: hull vertex {vertex} lies {above:.3e} above face {face}")]
    NotConvex {
        /// The face.
        face: usize,
        /// The offending vertex.
        vertex: usize,
        /// Its height above the face plane.
        above: f64,
    },
}

impl HullError {
    /// Stable snake_case name of the error, for JSON documents.
    pub fn kind(&self) -> &'static str {
        match self {
            HullError::TooFewPoints { .. } => "too_few_points",
            HullError::Flat { .. } => "flat_hull",
            HullError::Parry(_) => "hull_failed",
            HullError::BadMerge { .. } => "hull_merge",
            HullError::NotConvex { .. } => "hull_not_convex",
        }
    }
}

impl Polyhedron {
    /// The face with this id.
    pub fn face(&self, id: FaceId) -> &Face {
        &self.faces[id.0]
    }

    /// Height of `point` above the plane of `face` measured inward (positive inside the hull).
    pub fn depth_below(&self, face: FaceId, point: &Point3<f64>) -> f64 {
        let f = self.face(face);
        f.offset - f.normal.dot(&point.coords)
    }

    /// Support value of the hull in direction `d` about `origin`: `max_v (v − origin)·d`.
    pub fn support(&self, origin: &Point3<f64>, d: &Vector3<f64>) -> f64 {
        self.vertices
            .iter()
            .map(|v| (v - origin).dot(d))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether `point` lies inside the hull or within `slack` of it.
    pub fn contains(&self, point: &Point3<f64>, slack: f64) -> bool {
        self.faces
            .iter()
            .all(|f| f.normal.dot(&point.coords) <= f.offset + slack)
    }

    /// For each hull vertex, the faces that contain it, in counter-clockwise order seen from
    /// outside the vertex (the order of the vertex's region on the Gauss sphere).
    pub fn vertex_faces(&self) -> Vec<Vec<FaceId>> {
        // Around vertex v, face f contains the edge (prev → v) and (v → next); the face across
        // (v → next) is the next face clockwise... walking "across the incoming edge" instead gives
        // the counter-clockwise order seen from outside.
        let mut incoming: FastMap<(usize, usize), FaceId> = FastMap::default();
        for f in &self.faces {
            let m = f.vertices.len();
            for k in 0..m {
                incoming.insert((f.vertices[k].0, f.id.0), f.neighbours[(k + m - 1) % m]);
            }
        }
        let mut first: Vec<Option<FaceId>> = vec![None; self.vertices.len()];
        for f in &self.faces {
            for &v in &f.vertices {
                first[v.0].get_or_insert(f.id);
            }
        }
        first
            .iter()
            .enumerate()
            .map(|(v, start)| {
                let Some(start) = *start else {
                    return Vec::new();
                };
                let mut ring = vec![start];
                let mut cur = start;
                while let Some(&next) = incoming.get(&(v, cur.0)) {
                    if next == start || ring.len() > self.faces.len() {
                        break;
                    }
                    ring.push(next);
                    cur = next;
                }
                ring
            })
            .collect()
    }
}

/// Computes the convex hull of `points` and merges coplanar triangles into polygon faces.
///
/// # Arguments
/// * `points` — any point cloud (typically a mesh's vertices); duplicates are harmless.
/// * `tol` — merging tolerances, relative to the points' bounding-box diagonal.
///
/// # Returns
/// The polyhedron, or a [`HullError`] for fewer than four finite points, a flat point set, or a
/// failure inside parry.
///
/// # Complexity
/// O(n log n) for the hull (parry) plus O(t log t) for merging its t triangles.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::{hull::convex_hull, Tolerances};
/// let mut pts = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { pts.push(Point3::new(x, y, z)); } } }
/// let cube = convex_hull(&pts, &Tolerances::default()).unwrap();
/// assert_eq!(cube.faces.len(), 6);
/// assert!(cube.faces.iter().all(|f| f.vertices.len() == 4));
/// ```
pub fn convex_hull(points: &[Point3<f64>], tol: &Tolerances) -> Result<Polyhedron, HullError> {
    let non_finite = points
        .iter()
        .filter(|p| !p.coords.iter().all(|c| c.is_finite()))
        .count();
    if points.len() < 4 || non_finite > 0 {
        return Err(HullError::TooFewPoints {
            points: points.len(),
            non_finite,
        });
    }
    let diagonal = bounding_diagonal(points);
    let input: Vec<parry3d_f64::math::Vector> = points
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
        .collect();
    // parry can panic deep inside on pathological input; a panic here must become an error.
    let hull = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&input))
        .map_err(|_| HullError::Parry("panic inside parry's convex hull".into()))?
        .map_err(|e| HullError::Parry(e.to_string()))?;
    let (hv, ht) = hull;
    let verts: Vec<Point3<f64>> = hv.iter().map(|v| Point3::new(v.x, v.y, v.z)).collect();
    let tris: Vec<[usize; 3]> = ht
        .iter()
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    if tris.len() < 4 {
        return Err(HullError::Flat {
            thickness: 0.0,
            limit: tol.coplanar_distance * diagonal,
            diagonal,
        });
    }
    let (volume, area) = volume_and_area(&verts, &tris);
    let thickness = 2.0 * volume / area.max(f64::MIN_POSITIVE);
    let limit = tol.coplanar_distance * diagonal;
    // NaN (a degenerate hull) counts as flat too.
    if thickness.is_nan() || thickness <= limit {
        return Err(HullError::Flat {
            thickness,
            limit,
            diagonal,
        });
    }
    merge_faces(&verts, &tris, diagonal, volume, tol)
}

/// The diagonal of the bounding box of `points` (0 for none): the length relative tolerances
/// scale with.
pub fn bounding_diagonal(points: &[Point3<f64>]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let mut lo = points[0].coords;
    let mut hi = points[0].coords;
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (hi - lo).norm()
}

fn volume_and_area(verts: &[Point3<f64>], tris: &[[usize; 3]]) -> (f64, f64) {
    let o = verts[0];
    let mut vol = 0.0;
    let mut area = 0.0;
    for t in tris {
        let (a, b, c) = (verts[t[0]] - o, verts[t[1]] - o, verts[t[2]] - o);
        vol += a.dot(&b.cross(&c)) / 6.0;
        area += (b - a).cross(&(c - a)).norm() / 2.0;
    }
    (vol, area)
}

/// Region-grows coplanar triangles into faces and walks each face's boundary.
fn merge_faces(
    verts: &[Point3<f64>],
    tris: &[[usize; 3]],
    diagonal: f64,
    volume: f64,
    tol: &Tolerances,
) -> Result<Polyhedron, HullError> {
    let adjacent = adjacency(tris)?;
    let cross: Vec<Vector3<f64>> = tris
        .iter()
        .map(|t| (verts[t[1]] - verts[t[0]]).cross(&(verts[t[2]] - verts[t[0]])))
        .collect();
    let areas: Vec<f64> = cross.iter().map(|c| c.norm() / 2.0).collect();
    let tri = Triangles {
        verts,
        tris,
        cross: &cross,
        areas: &areas,
        adjacent: &adjacent,
    };
    let dist_tol = tol.coplanar_distance * diagonal;
    let (mut region, mut regions) = grow_regions(&tri, diagonal, dist_tol, tol.coplanar_angle);
    // Pass 3: neighbouring faces that the tolerances call one plane become one face. Passes 1–2
    // leave such pairs where growth from a seed stopped: at a sliver that cuts a face's fan in
    // two, at a sliver that fits no face across its longest edge (and stays a face of its own),
    // or at a triangle a little beyond `coplanar_angle` of the seed whose face's mean normal is
    // within it of the seed's face.
    merge_coplanar_regions(
        &mut region,
        &mut regions,
        &tri,
        dist_tol,
        tol.coplanar_angle,
    );

    let mut faces = regions
        .iter()
        .enumerate()
        .map(|(r, members)| region_face(&tri, &region, r, members))
        .collect::<Result<Vec<_>, _>>()?;
    {
        let mut loops: Vec<(&mut Vec<usize>, &mut Vec<usize>)> = faces
            .iter_mut()
            .map(|f| (&mut f.vertices, &mut f.neighbours))
            .collect();
        drop_collinear(&mut loops, verts, tol.collinear_distance * diagonal);
    }
    let (kept, faces) = renumber(verts, faces);
    check_locally_convex(&kept, &faces, dist_tol)?;
    Ok(Polyhedron {
        vertices: kept,
        faces,
        diagonal,
        n_triangles: tris.len(),
        volume,
    })
}

/// `adjacent[t][k]`: the triangle across edge k → k + 1 of triangle t; an error when the
/// triangles are not a closed manifold (an edge used twice in one direction, or never in the
/// other).
fn adjacency(tris: &[[usize; 3]]) -> Result<Vec<[usize; 3]>, HullError> {
    // Directed edge → triangle that owns it.
    let mut owner: FastMap<(usize, usize), usize> =
        FastMap::with_capacity_and_hasher(3 * tris.len(), Default::default());
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            if owner.insert((t[k], t[(k + 1) % 3]), i).is_some() {
                return Err(HullError::Parry(format!(
                    "hull triangles are not a manifold: edge ({}, {}) used twice",
                    t[k],
                    t[(k + 1) % 3]
                )));
            }
        }
    }
    let twin = |a: usize, b: usize| -> Result<usize, HullError> {
        owner
            .get(&(b, a))
            .copied()
            .ok_or_else(|| HullError::Parry(format!("hull is not closed at edge ({a}, {b})")))
    };
    tris.iter()
        .map(|t| Ok([twin(t[0], t[1])?, twin(t[1], t[2])?, twin(t[2], t[0])?]))
        .collect()
}

/// Passes 1–2 of the face merge: `region[t]` is triangle t's region and `regions[r]` the
/// members of region r, in the order the regions were seeded (largest seed triangle first).
fn grow_regions(
    tri: &Triangles,
    diagonal: f64,
    dist_tol: f64,
    angle_tol: f64,
) -> (Vec<usize>, Vec<Vec<usize>>) {
    let (verts, tris, cross, areas, adjacent) =
        (tri.verts, tri.tris, tri.cross, tri.areas, tri.adjacent);
    let n = tris.len();
    // A sliver's normal is noise; it joins a face on the distance test alone.
    let sliver = |i: usize| areas[i] <= (dist_tol * diagonal).max(f64::MIN_POSITIVE);
    let cos_tol = angle_tol.cos();

    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| areas[b].total_cmp(&areas[a]).then(a.cmp(&b)));
    let mut region = vec![usize::MAX; n];
    let mut regions: Vec<Vec<usize>> = Vec::new();
    let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
    let near_plane = |t: usize, (n0, d0): (Vector3<f64>, f64)| {
        tris[t]
            .iter()
            .all(|&v| (n0.dot(&verts[v].coords) - d0).abs() <= dist_tol)
    };
    // Pass 1: grow faces over well-shaped triangles only.
    for &seed in order.iter().filter(|&&t| !sliver(t)) {
        if region[seed] != usize::MAX {
            continue;
        }
        let r = regions.len();
        let n0 = cross[seed] / cross[seed].norm();
        let plane = (n0, n0.dot(&verts[tris[seed][0]].coords));
        let mut members = vec![seed];
        region[seed] = r;
        let mut stack = vec![seed];
        while let Some(t) = stack.pop() {
            for u in adjacent[t] {
                if region[u] != usize::MAX || sliver(u) {
                    continue;
                }
                if near_plane(u, plane) && cross[u].dot(&n0) >= cos_tol * 2.0 * areas[u] {
                    region[u] = r;
                    members.push(u);
                    stack.push(u);
                }
            }
        }
        regions.push(members);
        planes.push(plane);
    }
    // Pass 2: a sliver's normal is noise, so it joins the face across its longest edge when it lies
    // in that face's plane (repeated, for slivers next to slivers); a sliver that fits no face
    // becomes a face of its own, which is never a resting face.
    let longest_twin = |t: usize| -> usize {
        let k = (0..3)
            .max_by(|&a, &b| {
                let la = (verts[tris[t][(a + 1) % 3]] - verts[tris[t][a]]).norm_squared();
                let lb = (verts[tris[t][(b + 1) % 3]] - verts[tris[t][b]]).norm_squared();
                la.total_cmp(&lb)
            })
            .unwrap_or(0);
        adjacent[t][k]
    };
    let mut changed = true;
    while changed {
        changed = false;
        for t in (0..n).filter(|&t| sliver(t)) {
            if region[t] != usize::MAX {
                continue;
            }
            let u = longest_twin(t);
            if region[u] != usize::MAX && near_plane(t, planes[region[u]]) {
                region[t] = region[u];
                regions[region[u]].push(t);
                changed = true;
            }
        }
    }
    for (t, r) in region.iter_mut().enumerate() {
        if *r == usize::MAX {
            *r = regions.len();
            regions.push(vec![t]);
        }
    }
    (region, regions)
}

/// A merged face before its vertices are renumbered: indices into the hull's triangle vertices.
struct RegionFace {
    normal: Vector3<f64>,
    offset: f64,
    /// Boundary loop, counter-clockwise seen from outside.
    vertices: Vec<usize>,
    /// `neighbours[k]`: the region across boundary edge k → k + 1.
    neighbours: Vec<usize>,
    area: f64,
}

/// Region `r`'s plane and boundary loop.
fn region_face(
    tri: &Triangles,
    region: &[usize],
    r: usize,
    members: &[usize],
) -> Result<RegionFace, HullError> {
    let (verts, tris) = (tri.verts, tri.tris);
    let mut nsum = Vector3::zeros();
    let mut csum = Vector3::zeros();
    let mut asum = 0.0;
    for &t in members {
        let area = tri.areas[t];
        nsum += tri.cross[t];
        let c =
            (verts[tris[t][0]].coords + verts[tris[t][1]].coords + verts[tris[t][2]].coords) / 3.0;
        csum += c * area;
        asum += area;
    }
    let normal = nsum.normalize();
    let centroid = csum / asum.max(f64::MIN_POSITIVE);
    // Boundary: directed edges whose twin lies in another region.
    let mut next: FastMap<usize, (usize, usize)> = FastMap::default();
    for &t in members {
        for k in 0..3 {
            let (a, b) = (tris[t][k], tris[t][(k + 1) % 3]);
            let u = tri.adjacent[t][k];
            if region[u] != r && next.insert(a, (b, region[u])).is_some() {
                return Err(HullError::BadMerge {
                    vertex: a,
                    detail: "face boundary passes twice through this vertex".into(),
                });
            }
        }
    }
    let Some(&start) = next.keys().min() else {
        return Err(HullError::BadMerge {
            vertex: tris[members[0]][0],
            detail: "face has no boundary".into(),
        });
    };
    let (vertices, neighbours) = boundary_loop(&next, start, "face")?;
    // The table is the hull's supporting plane in direction −normal: offset by the highest
    // vertex of the face, so that no hull vertex lies above any face plane.
    let offset = members
        .iter()
        .flat_map(|&t| tris[t])
        .map(|v| normal.dot(&verts[v].coords))
        .fold(normal.dot(&centroid), f64::max);
    Ok(RegionFace {
        normal,
        offset,
        vertices,
        neighbours,
        area: asum,
    })
}

/// Keeps only vertices that some face uses, renumbered in first-use order, and gives the faces
/// their ids.
fn renumber(verts: &[Point3<f64>], faces: Vec<RegionFace>) -> (Vec<Point3<f64>>, Vec<Face>) {
    let mut remap = vec![usize::MAX; verts.len()];
    let mut kept = Vec::new();
    for f in &faces {
        for &v in &f.vertices {
            if remap[v] == usize::MAX {
                remap[v] = kept.len();
                kept.push(verts[v]);
            }
        }
    }
    let faces = faces
        .into_iter()
        .enumerate()
        .map(|(i, f)| Face {
            id: FaceId(i),
            normal: f.normal,
            offset: f.offset,
            vertices: f.vertices.iter().map(|&v| VertexId(remap[v])).collect(),
            neighbours: f.neighbours.into_iter().map(FaceId).collect(),
            area: f.area,
        })
        .collect();
    (kept, faces)
}

/// The hull's triangles with what [`merge_coplanar_regions`] needs of them.
struct Triangles<'a> {
    verts: &'a [Point3<f64>],
    tris: &'a [[usize; 3]],
    /// Cross product of each triangle's edges: twice its area along its outward normal.
    cross: &'a [Vector3<f64>],
    /// Each triangle's area.
    areas: &'a [f64],
    /// `adjacent[t][k]` is the triangle across edge k → k + 1 of triangle t.
    adjacent: &'a [[usize; 3]],
}

/// A region's plane as the face built from it will have it.
struct RegionPlane {
    /// Outward unit normal: the area-weighted mean of the members' normals.
    normal: Vector3<f64>,
    /// Support offset: the largest `normal · v` over the region's vertices.
    offset: f64,
    /// The region's vertices, sorted, without repeats.
    vertices: Vec<usize>,
}

impl RegionPlane {
    fn new(normal: Vector3<f64>, mut vertices: Vec<usize>, verts: &[Point3<f64>]) -> Self {
        vertices.sort_unstable();
        vertices.dedup();
        let offset = vertices
            .iter()
            .map(|&v| normal.dot(&verts[v].coords))
            .fold(f64::NEG_INFINITY, f64::max);
        RegionPlane {
            normal,
            offset,
            vertices,
        }
    }

    /// Largest distance of one of `other`'s vertices from this plane.
    fn distance_of(&self, other: &RegionPlane, verts: &[Point3<f64>]) -> f64 {
        other
            .vertices
            .iter()
            .map(|&v| (self.normal.dot(&verts[v].coords) - self.offset).abs())
            .fold(0.0, f64::max)
    }
}

/// Angle between two unit vectors; atan2(|a × b|, a · b) keeps its accuracy for tiny angles, where
/// acos(a · b) does not.
fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Merges neighbouring regions whose planes coincide within the tolerances (normals within
/// `angle_tol`, every vertex of each within `dist_tol` of the other's plane) until no two
/// neighbours do; the merged region keeps the lower index (the larger seed) and the surviving
/// regions keep their order.
///
/// Each test is against the **merged** planes (area-weighted mean normal, support offset), which
/// are the planes the faces will have, so no two neighbouring output faces pass it. It does not
/// chain along a finely tessellated curved surface: a region absorbs a neighbour only when all of
/// its own vertices lie within `dist_tol` of the neighbour's plane, and as a merged face grows
/// along a curved surface its far vertices leave that band and the merging stops.
///
/// Complexity: O(t) per sweep over the t triangles' edges (one normal comparison each), one sweep
/// more than there are sweeps with a merge; the vertex tests run only for neighbours whose
/// normals agree, and a region's vertex set is built only then.
fn merge_coplanar_regions(
    region: &mut [usize],
    regions: &mut Vec<Vec<usize>>,
    tri: &Triangles,
    dist_tol: f64,
    angle_tol: f64,
) {
    let mut nsum: Vec<Vector3<f64>> = regions
        .iter()
        .map(|m| m.iter().map(|&t| tri.cross[t]).sum())
        .collect();
    let mut normal: Vec<Vector3<f64>> = nsum.iter().map(|s| s.normalize()).collect();
    let mut planes: Vec<Option<RegionPlane>> = (0..regions.len()).map(|_| None).collect();
    let plane_of = |members: &[usize], normal: Vector3<f64>| {
        let vertices = members.iter().flat_map(|&t| tri.tris[t]).collect();
        RegionPlane::new(normal, vertices, tri.verts)
    };
    let mut merged_any = false;
    loop {
        let mut merged = false;
        // Pairs whose vertex test failed in this sweep; a pair that changes afterwards is tested
        // again in the next sweep, which runs because something merged.
        let mut apart: Vec<(usize, usize)> = Vec::new();
        for t in 0..tri.tris.len() {
            for u in tri.adjacent[t] {
                let (r, s) = (region[t], region[u]);
                // Each shared edge is seen from both sides; test it from the lower region.
                if r >= s || angle_between(&normal[r], &normal[s]) > angle_tol {
                    continue;
                }
                if apart.contains(&(r, s)) {
                    continue;
                }
                for q in [r, s] {
                    if planes[q].is_none() {
                        planes[q] = Some(plane_of(&regions[q], normal[q]));
                    }
                }
                let (Some(a), Some(b)) = (&planes[r], &planes[s]) else {
                    unreachable!("both planes were just built");
                };
                if a.distance_of(b, tri.verts) > dist_tol || b.distance_of(a, tri.verts) > dist_tol
                {
                    apart.push((r, s));
                    continue;
                }
                let moved = std::mem::take(&mut regions[s]);
                for &m in &moved {
                    region[m] = r;
                }
                regions[r].extend(moved);
                let absorbed = nsum[s];
                nsum[r] += absorbed;
                normal[r] = nsum[r].normalize();
                let vertices = a.vertices.iter().chain(&b.vertices).copied().collect();
                planes[r] = Some(RegionPlane::new(normal[r], vertices, tri.verts));
                planes[s] = None;
                merged = true;
                merged_any = true;
            }
        }
        if !merged {
            break;
        }
    }
    if !merged_any {
        return;
    }
    // Renumber the surviving regions in order.
    let mut renumber = vec![usize::MAX; regions.len()];
    let mut kept = 0;
    for (r, members) in regions.iter().enumerate() {
        if !members.is_empty() {
            renumber[r] = kept;
            kept += 1;
        }
    }
    regions.retain(|m| !m.is_empty());
    for r in region.iter_mut() {
        *r = renumber[*r];
    }
}

/// Every face's neighbours lie below its plane. A closed surface that is convex across every edge
/// is convex, so this O(edges) check catches a non-convex hull (parry's quickhull can return one
/// without an error on inputs with collinear corner points) before anything rests on it.
fn check_locally_convex(
    verts: &[Point3<f64>],
    faces: &[Face],
    dist_tol: f64,
) -> Result<(), HullError> {
    for f in faces {
        for g in &f.neighbours {
            for &v in &faces[g.0].vertices {
                let above = f.normal.dot(&verts[v].coords) - f.offset;
                if above > dist_tol {
                    return Err(HullError::NotConvex {
                        face: f.id.0,
                        vertex: v.0,
                        above,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Drops boundary vertices lying on the segment between their neighbours when both incident
/// boundary edges border the same face G (a vertex where three faces meet is a real corner and
/// stays).
///
/// Such a vertex lies on exactly two faces, F and G, and is dropped from **both loops at once**, so
/// the faces keep sharing their boundary edge for edge: deciding per face would let F and G drop
/// different vertices of a slightly curved chain (each test runs against the loop's current
/// neighbours), or let F drop a vertex that G, a triangle, must keep, and the loops would no longer
/// close into a surface (untwinned edges, Euler characteristic ≠ 2, face solid angles that miss a
/// sliver of the sphere). A vertex is kept when either face is a triangle.
///
/// `loops[f]` is face f's (vertex loop, neighbour-region loop); loop entry k borders the region
/// across edge k → k + 1.
fn drop_collinear(
    loops: &mut [(&mut Vec<usize>, &mut Vec<usize>)],
    verts: &[Point3<f64>],
    limit: f64,
) {
    for f in 0..loops.len() {
        let mut changed = true;
        while changed && loops[f].0.len() > 3 {
            changed = false;
            let m = loops[f].0.len();
            for k in 0..m {
                let prev = (k + m - 1) % m;
                let g = loops[f].1[k];
                if loops[f].1[prev] != g || g == f || loops[g].0.len() <= 3 {
                    continue;
                }
                let (lv, _) = &loops[f];
                let (a, b, c) = (verts[lv[prev]], verts[lv[k]], verts[lv[(k + 1) % m]]);
                let ac = c - a;
                let len = ac.norm();
                if len == 0.0 || (b - a).cross(&ac).norm() / len > limit {
                    continue;
                }
                let Some(j) = loops[g].0.iter().position(|&v| v == lv[k]) else {
                    continue;
                };
                let mg = loops[g].0.len();
                if loops[g].1[j] != f || loops[g].1[(j + mg - 1) % mg] != f {
                    continue;
                }
                // Edge prev→k and k→k+1 merge into prev→k+1, bordering the same face; in G the
                // twin edges (k+1→k, k→prev) merge the same way.
                loops[f].0.remove(k);
                loops[f].1.remove(k);
                loops[g].0.remove(j);
                loops[g].1.remove(j);
                changed = true;
                break;
            }
        }
    }
}

/// A face of the part at its tolerance that is several faces of the hull as drawn
/// ([`mechanics_hull`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MergedFace {
    /// The face of the mechanics polyhedron.
    pub face: FaceId,
    /// The faces of the hull as drawn it is made of (the first is the seed, the largest).
    pub hull_faces: Vec<FaceId>,
    /// How far it is from planar: the largest depth of one of its vertices below its plane.
    pub flatness: f64,
}

/// The hull of the part at its geometric tolerance: faces of `hull` that are **one face within
/// `tolerance`** (a length in the part's units) are merged into one face for resting, pushing and
/// tipping, and the merged faces are listed.
///
/// A real part's surface may lie anywhere within the tolerance of the mesh, so hull faces whose
/// vertices all lie within it of one plane cannot be told apart from one face: a chamfer or
/// fillet facet narrower than the tolerance, a face split by a vertex moved by less than it, the
/// ripple of a scan. Faces are taken as seeds in decreasing order of area; a seed grows over
/// neighbouring faces all of whose vertices lie within `tolerance` below the **seed's** plane
/// (its supporting plane; measuring against the seed, as the triangle merging of
/// [`convex_hull`] does, keeps a curved surface from chaining into one face: a merged face spans
/// at most the part of a curved surface whose sagitta is the tolerance) and that keep it a
/// topological disc (the neighbour shares one run of edges with it and touches it nowhere else).
/// The merged face's normal is the area-weighted mean of its members', its plane the supporting
/// plane with that normal, and its **flatness** the largest depth of its vertices below that
/// plane. Vertices inside a merged face are no longer vertices of the polyhedron.
///
/// With `tolerance` ≤ 0 the polyhedron is `hull` itself and nothing is merged.
///
/// # Errors
/// [`HullError::BadMerge`] when the merged faces do not close into a polyhedron (cannot happen
/// for merges that keep every face a disc, but is checked), [`HullError::NotConvex`] when a merged
/// face has a neighbour above its plane by more than the tolerance.
///
/// # Complexity
/// O(Σ over merged faces of (members · their vertices)) for the growth, O(edges) for the loops.
pub fn mechanics_hull(
    hull: &Polyhedron,
    tolerance: f64,
) -> Result<(Polyhedron, Vec<MergedFace>), HullError> {
    if tolerance.is_nan() || tolerance <= 0.0 {
        return Ok((hull.clone(), Vec::new()));
    }
    let n = hull.faces.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        hull.faces[b]
            .area
            .total_cmp(&hull.faces[a].area)
            .then(a.cmp(&b))
    });
    let mut region = vec![usize::MAX; n];
    let mut regions: Vec<Vec<usize>> = Vec::new();
    for &seed in &order {
        if region[seed] != usize::MAX {
            continue;
        }
        let r = regions.len();
        let sf = &hull.faces[seed];
        let depth_ok = |g: usize| {
            let f = &hull.faces[g];
            f.normal.dot(&sf.normal) > 0.0
                && f.vertices
                    .iter()
                    .all(|&v| sf.offset - sf.normal.dot(&hull.vertices[v].coords) <= tolerance)
        };
        region[seed] = r;
        let mut members = vec![seed];
        let mut in_region: FastSet<VertexId> = sf.vertices.iter().copied().collect();
        // Grow until no neighbour can join: a neighbour refused because it would pinch the
        // region may fit once the faces around it have joined.
        loop {
            let mut candidates: Vec<usize> = members
                .iter()
                .flat_map(|&m| hull.faces[m].neighbours.iter().map(|g| g.0))
                .filter(|&g| region[g] == usize::MAX)
                .collect();
            candidates.sort_by(|&a, &b| {
                hull.faces[b]
                    .area
                    .total_cmp(&hull.faces[a].area)
                    .then(a.cmp(&b))
            });
            candidates.dedup();
            let mut grew = false;
            for g in candidates {
                if region[g] != usize::MAX || !depth_ok(g) {
                    continue;
                }
                if !joins_as_disc(&hull.faces[g], |f| region[f.0] == r, &in_region) {
                    continue;
                }
                region[g] = r;
                members.push(g);
                in_region.extend(hull.faces[g].vertices.iter().copied());
                grew = true;
            }
            if !grew {
                break;
            }
        }
        regions.push(members);
    }
    if regions.len() == n {
        return Ok((hull.clone(), Vec::new()));
    }
    build_merged(hull, &region, &regions, tolerance)
}

/// Whether face `g`, added to a region (`inside` tells its faces, `vertices` holds its vertices),
/// keeps it a disc: the edges of `g` bordering the region form one run, and no other vertex of `g`
/// is a vertex of the region.
fn joins_as_disc(g: &Face, inside: impl Fn(FaceId) -> bool, vertices: &FastSet<VertexId>) -> bool {
    let m = g.vertices.len();
    let borders: Vec<bool> = g.neighbours.iter().map(|&f| inside(f)).collect();
    let runs = (0..m)
        .filter(|&k| borders[k] && !borders[(k + m - 1) % m])
        .count();
    if runs != 1 {
        return false;
    }
    // Vertex k is on the run when an edge at it (k−1 → k or k → k+1) borders the region.
    (0..m).all(|k| borders[k] || borders[(k + m - 1) % m] || !vertices.contains(&g.vertices[k]))
}

/// The polyhedron of the merged regions of [`mechanics_hull`] (`region[f]` is face f's region,
/// `regions[r]` its members, seed first).
fn build_merged(
    hull: &Polyhedron,
    region: &[usize],
    regions: &[Vec<usize>],
    tolerance: f64,
) -> Result<(Polyhedron, Vec<MergedFace>), HullError> {
    let mut faces = Vec::with_capacity(regions.len());
    let mut merged = Vec::new();
    for (r, members) in regions.iter().enumerate() {
        let mut nsum = Vector3::zeros();
        for &f in members {
            nsum += hull.faces[f].normal * hull.faces[f].area;
        }
        let normal = nsum.normalize();
        // Boundary: edges of members whose face across lies in another region.
        let mut next: FastMap<usize, (usize, usize)> = FastMap::default();
        for &f in members {
            let face = &hull.faces[f];
            let m = face.vertices.len();
            for k in 0..m {
                let other = region[face.neighbours[k].0];
                if other == r {
                    continue;
                }
                let (a, b) = (face.vertices[k].0, face.vertices[(k + 1) % m].0);
                if next.insert(a, (b, other)).is_some() {
                    return Err(HullError::BadMerge {
                        vertex: a,
                        detail: "merged face boundary passes twice through this vertex".into(),
                    });
                }
            }
        }
        let Some(&start) = next.keys().min() else {
            return Err(HullError::BadMerge {
                vertex: hull.faces[members[0]].vertices[0].0,
                detail: "merged face has no boundary".into(),
            });
        };
        let (loop_v, loop_r) = boundary_loop(&next, start, "merged face")?;
        let mut all: Vec<VertexId> = members
            .iter()
            .flat_map(|&f| hull.faces[f].vertices.iter().copied())
            .collect();
        all.sort_unstable();
        all.dedup();
        let heights: Vec<f64> = all
            .iter()
            .map(|&v| normal.dot(&hull.vertices[v].coords))
            .collect();
        let offset = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let flatness = heights.iter().map(|h| offset - h).fold(0.0, f64::max);
        // The face polygon's area, projected onto the face's plane.
        let mut s = Vector3::zeros();
        for k in 0..loop_v.len() {
            let p = hull.vertices[loop_v[k]].coords;
            let q = hull.vertices[loop_v[(k + 1) % loop_v.len()]].coords;
            s += p.cross(&q);
        }
        let area = s.dot(&normal).abs() / 2.0;
        if members.len() > 1 {
            merged.push(MergedFace {
                face: FaceId(r),
                hull_faces: members.iter().map(|&f| FaceId(f)).collect(),
                flatness,
            });
        }
        faces.push((normal, offset, loop_v, loop_r, area));
    }
    let mut remap = vec![usize::MAX; hull.vertices.len()];
    let mut kept = Vec::new();
    for f in &faces {
        for &v in &f.2 {
            if remap[v] == usize::MAX {
                remap[v] = kept.len();
                kept.push(hull.vertices[v]);
            }
        }
    }
    let faces: Vec<Face> = faces
        .into_iter()
        .enumerate()
        .map(|(i, (normal, offset, lv, lr, area))| Face {
            id: FaceId(i),
            normal,
            offset,
            vertices: lv.iter().map(|&v| VertexId(remap[v])).collect(),
            neighbours: lr.into_iter().map(FaceId).collect(),
            area,
        })
        .collect();
    check_locally_convex(&kept, &faces, tolerance + hull.diagonal * 1e-9)?;
    Ok((
        Polyhedron {
            vertices: kept,
            faces,
            diagonal: hull.diagonal,
            n_triangles: hull.n_triangles,
            volume: hull.volume,
        },
        merged,
    ))
}

/// The hull of the box [0, a] × [0, b] × [0, c], for tests across the crate.
#[cfg(test)]
pub(crate) fn box_hull(a: f64, b: f64, c: f64) -> Polyhedron {
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    convex_hull(&p, &Tolerances::default()).expect("a box has a hull")
}

/// The hull of the box [0, a] × [0, b] × [0, c] with every edge chamfered by `w` (each corner cut
/// back by `w` along the three edges meeting there: 6 faces, 12 chamfers, 8 corner triangles), for
/// tests across the crate.
#[cfg(test)]
pub(crate) fn chamfered_box_hull(a: f64, b: f64, c: f64, w: f64) -> Polyhedron {
    convex_hull(&chamfered_box_points(a, b, c, w), &Tolerances::default())
        .expect("a chamfered box has a hull")
}

/// The 24 vertices of [`chamfered_box_hull`]: at each corner, one point inset by `w` along two of
/// the three axes for each face meeting there.
#[cfg(test)]
pub(crate) fn chamfered_box_points(a: f64, b: f64, c: f64, w: f64) -> Vec<Point3<f64>> {
    let inset = |v: f64, hi: f64| if v == 0.0 { w } else { hi - w };
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                let (xi, yi, zi) = (inset(x, a), inset(y, b), inset(z, c));
                p.push(Point3::new(xi, yi, z));
                p.push(Point3::new(x, yi, zi));
                p.push(Point3::new(xi, y, zi));
            }
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_points(a: f64, b: f64, c: f64) -> Vec<Point3<f64>> {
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

    fn check_topology(h: &Polyhedron) {
        // Every directed edge has its reverse in the neighbour face, pointing back.
        let mut edges = std::collections::HashMap::new();
        for f in &h.faces {
            let m = f.vertices.len();
            for k in 0..m {
                edges.insert(
                    (f.vertices[k], f.vertices[(k + 1) % m]),
                    (f.id, f.neighbours[k]),
                );
            }
        }
        for (&(a, b), &(fid, nb)) in &edges {
            let &(back, nb2) = edges.get(&(b, a)).expect("twin edge");
            assert_eq!(back, nb);
            assert_eq!(nb2, fid);
        }
        // Euler: V − E + F = 2.
        assert_eq!(
            h.vertices.len() as i64 - (edges.len() / 2) as i64 + h.faces.len() as i64,
            2
        );
    }

    #[test]
    fn box_has_six_rectangles() {
        let h = convex_hull(&box_points(1.0, 2.0, 3.0), &Tolerances::default()).unwrap();
        assert_eq!(h.faces.len(), 6);
        check_topology(&h);
        let mut areas: Vec<f64> = h.faces.iter().map(|f| f.area).collect();
        areas.sort_by(f64::total_cmp);
        for (got, want) in areas.iter().zip([2.0, 2.0, 3.0, 3.0, 6.0, 6.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((h.volume - 6.0).abs() < 1e-12);
        for f in &h.faces {
            // Counter-clockwise seen from outside: the loop's area vector points along the normal.
            let mut s = Vector3::zeros();
            for k in 0..f.vertices.len() {
                let p = h.vertices[f.vertices[k]].coords;
                let q = h.vertices[f.vertices[(k + 1) % f.vertices.len()]].coords;
                s += p.cross(&q);
            }
            assert!(s.dot(&f.normal) > 0.0);
            assert!((s.norm() / 2.0 - f.area).abs() < 1e-12);
        }
    }

    #[test]
    fn subdivided_cube_face_points_are_merged_and_collinear_points_dropped() {
        let mut p = box_points(2.0, 2.0, 2.0);
        // Points in the middle of faces and edges.
        p.push(Point3::new(1.0, 1.0, 0.0));
        p.push(Point3::new(1.0, 0.0, 0.0));
        p.push(Point3::new(2.0, 1.0, 2.0));
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        assert_eq!(h.faces.len(), 6);
        assert!(h.faces.iter().all(|f| f.vertices.len() == 4));
        check_topology(&h);
    }

    #[test]
    fn staircase_with_a_collinear_step_corner_has_seven_faces() {
        // Profile (0,0) (45,0) (45,10) (30,10) (30,20) (15,20) (15,30) (0,30) in (x, z), extruded
        // over y ∈ [0, 20]. Its hull in (x, z) is (0,0) (45,0) (45,10) (15,30) (0,30), with the
        // corner (30,20) exactly on the slanted edge: 5 profile faces + 2 ends.
        let prof = [
            (0.0, 0.0),
            (45.0, 0.0),
            (45.0, 10.0),
            (30.0, 10.0),
            (30.0, 20.0),
            (15.0, 20.0),
            (15.0, 30.0),
            (0.0, 30.0),
        ];
        let p: Vec<_> = prof
            .iter()
            .flat_map(|&(x, z)| [Point3::new(x, 0.0, z), Point3::new(x, 20.0, z)])
            .collect();
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        assert_eq!(h.faces.len(), 7);
        check_topology(&h);
        let slant = h
            .faces
            .iter()
            .find(|f| (f.normal - Vector3::new(2.0, 0.0, 3.0).normalize()).norm() < 1e-12)
            .expect("slanted face with normal ∝ (2, 0, 3)");
        // (30, ·, 20) lies on the slanted edge between the ends: collinear, dropped.
        assert_eq!(slant.vertices.len(), 4);
    }

    #[test]
    fn faces_sharing_a_slightly_curved_chain_keep_sharing_its_edges() {
        // A unit cube whose bottom front edge (y = z = 0) bulges outwards along the parabola
        // s(x) = κ·x(1 − x) in the direction (0, −1, −1)/√2, sampled at x = k/5. Each chain vertex
        // lies κ/25 ≈ 0.5 × collinear_distance × diagonal off the chord of its two neighbours, but
        // 2κ/25 off the chord once a neighbour is gone: dropping greedily per face from opposite
        // ends (the bottom and the front face walk the chain in opposite directions) kept x = 2/5,
        // 4/5 in one face and x = 1/5, 3/5 in the other, so the loops stopped sharing edges.
        let tol = Tolerances::default();
        let diagonal = 3f64.sqrt();
        let kappa = 25.0 * 0.5 * tol.collinear_distance * diagonal;
        let mut p = box_points(1.0, 1.0, 1.0);
        for k in 1..5 {
            let x = k as f64 / 5.0;
            let s = kappa * x * (1.0 - x) / 2f64.sqrt();
            p.push(Point3::new(x, -s, -s));
        }
        let h = convex_hull(&p, &tol).unwrap();
        check_topology(&h);
    }

    #[test]
    fn a_vertex_a_triangle_needs_is_kept_by_its_neighbour_too() {
        // Face 0 is the square 0 1 2 3 with vertex 4 on its edge 3 → 0, both halves bordering
        // face 1, the degenerate triangle 0 4 3 (a sliver that stayed a face of its own). The
        // triangle cannot lose vertex 4, so the square must keep it as well.
        let verts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.5, 0.0),
        ];
        let (mut sq_v, mut sq_r) = (vec![0, 1, 2, 3, 4], vec![2, 2, 2, 1, 1]);
        let (mut tri_v, mut tri_r) = (vec![0, 4, 3], vec![0, 0, 2]);
        let (mut other_v, mut other_r) = (vec![1, 0, 3, 2], vec![0, 1, 0, 1]);
        let mut loops = vec![
            (&mut sq_v, &mut sq_r),
            (&mut tri_v, &mut tri_r),
            (&mut other_v, &mut other_r),
        ];
        drop_collinear(&mut loops, &verts, 1e-9);
        assert_eq!(sq_v, vec![0, 1, 2, 3, 4]);
        assert_eq!(tri_v, vec![0, 4, 3]);
    }

    #[test]
    fn a_sliver_across_a_fan_does_not_split_its_face() {
        // A square pyramid (apex above the centre) whose base is triangulated as a fan from
        // (0, 0, 0) over B C E D, with E 1e-6 from C on the edge C D: the middle triangle A C E has
        // area 5e-7, below the sliver area coplanar_distance × diagonal² = 3e-6, and it separates
        // the fan's other two triangles. Growing faces over well-shaped triangles only left the
        // base as two faces with the same plane (the sliver joining one of them); the fan of
        // trimesh's octagonal_pocket.stl top face in parry's hull is split this way.
        let verts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(1.0 - 1e-6, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.5, 0.5, 1.0),
        ];
        let (a, b, c, e, d, apex) = (0, 1, 2, 3, 4, 5);
        let tris = [
            [a, c, b],
            [a, e, c],
            [a, d, e],
            [a, b, apex],
            [b, c, apex],
            [c, e, apex],
            [e, d, apex],
            [d, a, apex],
        ];
        let (volume, _) = volume_and_area(&verts, &tris);
        let h = merge_faces(&verts, &tris, 3f64.sqrt(), volume, &Tolerances::default()).unwrap();
        check_topology(&h);
        // Base and four sides. (The side sliver C E apex lies within coplanar_distance of the side
        // through B and C and joins it, so E stays a corner of the base.)
        assert_eq!(h.faces.len(), 5);
        let base: Vec<&Face> = h.faces.iter().filter(|f| f.normal.z < -0.5).collect();
        assert_eq!(base.len(), 1);
        assert!((base[0].area - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_sliver_at_a_sharp_corner_joins_the_face_it_is_coplanar_with() {
        // A prism over the triangle B (0, 0), D (1, −0.2), C (1, 0.2), z ∈ [0, 1], whose top is
        // triangulated with the small triangle B A1 C1 at the sharp corner B (A1 = 1e-3·D on edge
        // B D, C1 = 1e-3·C on edge B C; area 2e-7, below the sliver area coplanar_distance ×
        // diagonal² ≈ 2.2e-6). Its longest edges are the top's boundary edges, across which lie
        // the vertical sides, so it fit no face there and stayed a face of its own beside the rest
        // of the top (like the small coplanar sliver faces of tiago's torso_lift_dual_arm.obj).
        let t = 1e-3;
        let verts = [
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(t, -0.2 * t, 1.0),
            Point3::new(1.0, -0.2, 1.0),
            Point3::new(1.0, 0.2, 1.0),
            Point3::new(t, 0.2 * t, 1.0),
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, -0.2, 0.0),
            Point3::new(1.0, 0.2, 0.0),
        ];
        let (b, a1, d, c, c1, b0, d0, c0) = (0, 1, 2, 3, 4, 5, 6, 7);
        let tris = [
            // Top, counter-clockwise seen from +z.
            [b, a1, c1],
            [a1, d, c],
            [a1, c, c1],
            // Bottom.
            [b0, c0, d0],
            // Side B D (y < 0), with A1 on its top edge.
            [b0, a1, b],
            [b0, d, a1],
            [b0, d0, d],
            // Side D C.
            [d0, c, d],
            [d0, c0, c],
            // Side C B, with C1 on its top edge.
            [c0, c1, c],
            [c0, b, c1],
            [c0, b0, b],
        ];
        let (volume, _) = volume_and_area(&verts, &tris);
        assert!(
            (volume - 0.2).abs() < 1e-12,
            "outward triangles: volume {volume}"
        );
        let diagonal = (1.0f64 + 0.16 + 1.0).sqrt();
        let h = merge_faces(&verts, &tris, diagonal, volume, &Tolerances::default()).unwrap();
        check_topology(&h);
        // A triangular prism: top, bottom, three sides; A1 and C1 lie on top edges and go.
        assert_eq!(h.faces.len(), 5);
        let top: Vec<&Face> = h.faces.iter().filter(|f| f.normal.z > 0.5).collect();
        assert_eq!(top.len(), 1);
        assert_eq!(top[0].vertices.len(), 3);
        assert!((top[0].area - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_triangle_just_past_the_seed_angle_joins_a_face_whose_plane_it_is_in() {
        // A column 3 high over the pentagon p0 (−0.005, 0), q0 (0.01, 0), r0 (0.02, 0),
        // q1 (0.01, 0.01), p1 (0, 0.01). Its top is three triangles: T1 = p0 q0 p1 flat at z = 3
        // (the largest, the seed), T2 = q0 q1 p1 with q1 lowered by 6e-7 (8.5e-5 rad from T1: it
        // joins), T3 = q0 r0 q1 with r0 lowered by 1e-6 as well (1.17e-4 rad from T1, past
        // coplanar_angle = 1e-4, but 8.4e-5 rad from the mean normal of T1 and T2, and every
        // vertex of each part within 1.5e-6 of the other's plane, below coplanar_distance ×
        // diagonal = 3e-6). Growth against the seed left T3 a face of its own beside the top (as
        // in laikago's lower_leg_3.stl).
        let (l, w, h) = (0.01, 0.01, 3.0);
        let verts = [
            Point3::new(-0.5 * l, 0.0, h),
            Point3::new(l, 0.0, h),
            Point3::new(2.0 * l, 0.0, h - 1e-6),
            Point3::new(l, w, h - 6e-7),
            Point3::new(0.0, w, h),
            Point3::new(-0.5 * l, 0.0, 0.0),
            Point3::new(2.0 * l, 0.0, 0.0),
            Point3::new(l, w, 0.0),
            Point3::new(0.0, w, 0.0),
        ];
        let (p0, q0, r0, q1, p1, p0b, r0b, q1b, p1b) = (0, 1, 2, 3, 4, 5, 6, 7, 8);
        let mut tris = vec![
            // Top: T1, T2, T3.
            [p0, q0, p1],
            [q0, q1, p1],
            [q0, r0, q1],
            // Bottom.
            [p0b, r0b, q1b],
            [p0b, q1b, p1b],
            // Side y = 0, with q0 on its top edge.
            [p0b, r0b, r0],
            [p0b, r0, q0],
            [p0b, q0, p0],
            // Side r0 q1.
            [r0b, q1b, q1],
            [r0b, q1, r0],
            // Side y = w.
            [q1b, p1b, p1],
            [q1b, p1, q1],
            // Side p1 p0.
            [p1b, p0b, p0],
            [p1b, p0, p1],
        ];
        // Outward orientation, from the vertex mean (inside a convex body).
        let mean = verts.iter().map(|v| v.coords).sum::<Vector3<f64>>() / verts.len() as f64;
        for t in &mut tris {
            let (a, b, c) = (verts[t[0]].coords, verts[t[1]].coords, verts[t[2]].coords);
            if (b - a).cross(&(c - a)).dot(&((a + b + c) / 3.0 - mean)) < 0.0 {
                t.swap(1, 2);
            }
        }
        let (volume, _) = volume_and_area(&verts, &tris);
        let diagonal = (0.025f64.powi(2) + w * w + h * h).sqrt();
        let h = merge_faces(&verts, &tris, diagonal, volume, &Tolerances::default()).unwrap();
        check_topology(&h);
        // Top, bottom and four sides.
        assert_eq!(h.faces.len(), 6);
        let top: Vec<&Face> = h.faces.iter().filter(|f| f.normal.z > 0.5).collect();
        assert_eq!(top.len(), 1);
        assert!((top[0].area - 1.75 * l * w).abs() < 1e-12);
    }

    #[test]
    fn cylinder_keeps_its_256_sides() {
        let mut p = Vec::new();
        for k in 0..256 {
            let t = k as f64 * std::f64::consts::TAU / 256.0;
            p.push(Point3::new(t.cos(), t.sin(), 0.0));
            p.push(Point3::new(t.cos(), t.sin(), 0.5));
        }
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        assert_eq!(h.faces.len(), 258);
        check_topology(&h);
        let caps = h.faces.iter().filter(|f| f.vertices.len() == 256).count();
        assert_eq!(caps, 2);
    }

    #[test]
    fn flat_points_are_an_error() {
        let p: Vec<_> = (0..10)
            .map(|i| Point3::new(i as f64, (i * i) as f64 % 7.0, 0.0))
            .collect();
        let e = convex_hull(&p, &Tolerances::default()).unwrap_err();
        assert!(
            matches!(e, HullError::Flat { .. } | HullError::Parry(_)),
            "{e}"
        );
    }

    #[test]
    fn nan_and_too_few_points_are_errors() {
        let e = convex_hull(&[Point3::origin(); 3], &Tolerances::default()).unwrap_err();
        assert_eq!(e.kind(), "too_few_points");
        let mut p = box_points(1.0, 1.0, 1.0);
        p[3].x = f64::NAN;
        let e = convex_hull(&p, &Tolerances::default()).unwrap_err();
        assert!(matches!(e, HullError::TooFewPoints { non_finite: 1, .. }));
    }

    #[test]
    fn vertex_rings_have_three_faces_on_a_box() {
        let h = convex_hull(&box_points(1.0, 2.0, 3.0), &Tolerances::default()).unwrap();
        let rings = h.vertex_faces();
        assert!(rings.iter().all(|r| r.len() == 3));
        // Counter-clockwise seen from outside: (n0 × n1) · n2 > 0 for consecutive normals.
        for r in rings {
            let (a, b, c) = (
                h.face(r[0]).normal,
                h.face(r[1]).normal,
                h.face(r[2]).normal,
            );
            assert!(a.cross(&b).dot(&c) > 0.0);
        }
    }

    #[test]
    fn warped_face_splits_under_strict_tolerance_and_merges_under_loose() {
        // The lattice hexahedron of ../shared/reference/hexahedron.md: face S4 is warped by 0.055.
        let p = [
            (0.0, 0.0, 0.0),
            (10.0, 0.0, 0.0),
            (9.0, 4.0, 0.0),
            (2.0, 5.0, 0.0),
            (3.0, 1.0, 4.0),
            (8.0, 1.0, 4.0),
            (7.375, 3.5, 4.0),
            (4.161, 3.9025, 4.0),
        ]
        .map(|(x, y, z)| Point3::new(x, y, z));
        let strict = convex_hull(&p, &Tolerances::default()).unwrap();
        assert_eq!(strict.faces.len(), 7);
        let loose = Tolerances {
            coplanar_distance: 0.01,
            coplanar_angle: 0.03,
            ..Tolerances::default()
        };
        let merged = convex_hull(&p, &loose).unwrap();
        assert_eq!(merged.faces.len(), 6);
        check_topology(&merged);
    }

    #[test]
    fn a_box_with_a_moved_vertex_is_six_faces_at_the_part_tolerance() {
        // One corner of a 1 × 2 × 3 box moved by 1e-4, 5e-4 and 9e-4 of the diagonal in an oblique
        // direction: the hull as drawn splits the three faces at that corner into triangles; at a
        // part tolerance of 1e-3 of the diagonal they are one face each again.
        let diagonal = 14f64.sqrt();
        for rel in [1e-4, 5e-4, 9e-4] {
            let mut p = box_points(1.0, 2.0, 3.0);
            let dir = Vector3::new(1.0, 2.0, 3.0).normalize();
            p[7] += dir * rel * diagonal;
            let drawn = convex_hull(&p, &Tolerances::default()).unwrap();
            assert!(
                drawn.faces.len() > 6,
                "{rel}: {} faces as drawn",
                drawn.faces.len()
            );
            let (mech, merged) = mechanics_hull(&drawn, 1e-3 * diagonal).unwrap();
            assert_eq!(mech.faces.len(), 6, "{rel}");
            check_topology(&mech);
            assert_eq!(
                merged.iter().map(|m| m.hull_faces.len()).sum::<usize>() - merged.len(),
                drawn.faces.len() - 6
            );
            for m in &merged {
                assert!(m.flatness <= 1e-3 * diagonal && m.flatness > 0.0, "{m:?}");
            }
            // The area of a merged face is its polygon's: within the displacement of the box's.
            let mut areas: Vec<f64> = mech.faces.iter().map(|f| f.area).collect();
            areas.sort_by(f64::total_cmp);
            for (got, want) in areas.iter().zip([2.0, 2.0, 3.0, 3.0, 6.0, 6.0]) {
                assert!(
                    (got - want).abs() < 10.0 * rel * diagonal,
                    "{got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn a_chamfer_wider_than_the_tolerance_stays_a_face_and_nothing_merges_at_zero() {
        let hull = chamfered_box_hull(1.0, 2.0, 3.0, 0.1);
        assert_eq!(hull.faces.len(), 26);
        let (mech, merged) = mechanics_hull(&hull, 1e-3 * hull.diagonal).unwrap();
        assert_eq!(mech.faces.len(), 26);
        assert!(merged.is_empty());
        let (same, none) = mechanics_hull(&hull, 0.0).unwrap();
        assert_eq!(same.faces.len(), 26);
        assert!(none.is_empty());
        // A chamfer narrower than the tolerance merges (into the larger of its two faces).
        let thin = chamfered_box_hull(1.0, 2.0, 3.0, 1e-3);
        let (mech, merged) = mechanics_hull(&thin, 1e-3 * thin.diagonal).unwrap();
        assert_eq!(mech.faces.len(), 6);
        check_topology(&mech);
        assert!(!merged.is_empty());
    }

    #[test]
    fn a_fine_cylinder_merges_into_faces_flat_within_the_tolerance() {
        let mut p = Vec::new();
        for k in 0..256 {
            let t = k as f64 * std::f64::consts::TAU / 256.0;
            p.push(Point3::new(t.cos(), t.sin(), 0.0));
            p.push(Point3::new(t.cos(), t.sin(), 0.5));
        }
        let h = convex_hull(&p, &Tolerances::default()).unwrap();
        let tol = 2e-3 * h.diagonal;
        let (mech, merged) = mechanics_hull(&h, tol).unwrap();
        check_topology(&mech);
        assert!(
            mech.faces.len() < 100 && mech.faces.len() > 10,
            "{}",
            mech.faces.len()
        );
        for m in &merged {
            assert!(m.flatness <= tol, "{m:?}");
        }
        // A merged side face spans at most the arc whose sagitta is twice the tolerance (the
        // seed's plane touches the circle in the middle).
        let widest = (1.0 - 2.0 * tol).acos() * 2.0 * 2.0;
        for f in mech.faces.iter().filter(|f| f.normal.z.abs() < 0.5) {
            let m = f.vertices.len() / 2;
            assert!((m as f64 - 1.0) * std::f64::consts::TAU / 256.0 <= widest + 1e-9);
        }
    }
}

/// The boundary loop of a face from its boundary edges `next` (vertex → (next vertex, what lies
/// across the edge)), walked from `start`: the vertices and what lies across each edge, in
/// order. An error names `what` the face is when the edges do not close into one loop.
fn boundary_loop(
    next: &FastMap<usize, (usize, usize)>,
    start: usize,
    what: &str,
) -> Result<(Vec<usize>, Vec<usize>), HullError> {
    let mut loop_v = Vec::with_capacity(next.len());
    let mut loop_r = Vec::with_capacity(next.len());
    let mut cur = start;
    loop {
        let (b, other) = next[&cur];
        loop_v.push(cur);
        loop_r.push(other);
        cur = b;
        if cur == start {
            break;
        }
        if loop_v.len() > next.len() {
            return Err(HullError::BadMerge {
                vertex: cur,
                detail: format!("{what} boundary does not close"),
            });
        }
    }
    if loop_v.len() != next.len() {
        return Err(HullError::BadMerge {
            vertex: start,
            detail: format!(
                "{what} boundary has {} edges in more than one loop",
                next.len()
            ),
        });
    }
    Ok((loop_v, loop_r))
}

/// A cube map of directions: each face of the cube [−1, 1]³ cut into [`cube_map::SIDE`]² cells,
/// a direction in the cell its ray crosses. Walks over a convex polyhedron towards a direction
/// (the support vertex here, the nearest triangle in the symmetry test) start from the best
/// element for the cell's centre direction, a few steps from the answer.
pub(crate) mod cube_map {
    use nalgebra::Vector3;

    /// Cells per side of each cube face.
    pub const SIDE: usize = 4;
    /// Cells in all.
    pub const CELLS: usize = 6 * SIDE * SIDE;

    /// The cell of direction `d` (cell 0 for a zero or non-finite one).
    pub fn cell(d: &Vector3<f64>) -> usize {
        let a = d.abs();
        let (axis, u, v, m) = if a.x >= a.y && a.x >= a.z {
            (if d.x > 0.0 { 0 } else { 1 }, d.y, d.z, a.x)
        } else if a.y >= a.z {
            (if d.y > 0.0 { 2 } else { 3 }, d.x, d.z, a.y)
        } else {
            (if d.z > 0.0 { 4 } else { 5 }, d.x, d.y, a.z)
        };
        if m <= 0.0 || !m.is_finite() {
            return 0;
        }
        let n = SIDE as f64;
        let idx = |x: f64| (((x / m + 1.0) * 0.5 * n).floor() as usize).min(SIDE - 1);
        (axis * SIDE + idx(u)) * SIDE + idx(v)
    }

    /// The centre direction of `cell` (not unit).
    pub fn direction(cell: usize) -> Vector3<f64> {
        let n = SIDE as f64;
        let (axis, rest) = (cell / (SIDE * SIDE), cell % (SIDE * SIDE));
        let u = ((rest / SIDE) as f64 + 0.5) / n * 2.0 - 1.0;
        let v = ((rest % SIDE) as f64 + 0.5) / n * 2.0 - 1.0;
        let sign = if axis % 2 == 0 { 1.0 } else { -1.0 };
        match axis / 2 {
            0 => Vector3::new(sign, u, v),
            1 => Vector3::new(u, sign, v),
            _ => Vector3::new(u, v, sign),
        }
    }
}

/// The hull vertex of largest support in a direction, found by a climb from a cube-map
/// start instead of a scan of every vertex: on a convex polyhedron the support function has no
/// local maximum on the edge graph but the global one, and the releases of a tilt function, one
/// per sampled tilt, each need one.
#[derive(Debug, Clone)]
pub struct SupportWalk {
    /// The other vertices of the faces around each vertex.
    neighbours: Vec<Vec<usize>>,
    /// The support vertex of each cube-map cell's centre direction.
    starts: Vec<usize>,
}

impl SupportWalk {
    /// Prepares the walk over `hull`'s edges.
    pub fn new(hull: &Polyhedron) -> Self {
        // Every vertex of every face around it, not just the two along the edges: a face merged
        // within the part tolerance is not planar, and its edges alone have local maxima of the
        // support (a vertex inside the loop's span standing higher than both loop neighbours).
        let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); hull.vertices.len()];
        for f in &hull.faces {
            for &v in &f.vertices {
                neighbours[v.0].extend(f.vertices.iter().copied().filter(|&w| w != v).map(|w| w.0));
            }
        }
        for n in &mut neighbours {
            n.sort_unstable();
            n.dedup();
        }
        let starts = (0..cube_map::CELLS)
            .map(|cell| scan_support(hull, &Point3::origin(), &cube_map::direction(cell)).0)
            .collect();
        SupportWalk { neighbours, starts }
    }

    /// The vertex of largest `(v − origin) · d`, the lowest index among exact ties of one
    /// plateau (as [`scan_support`], which a degenerate hull with a tie across separate plateaus
    /// would need instead).
    pub fn vertex(&self, hull: &Polyhedron, origin: &Point3<f64>, d: &Vector3<f64>) -> VertexId {
        let height = |i: usize| (hull.vertices[i] - origin).dot(d);
        let mut cur = self.starts[cube_map::cell(d)];
        let mut h = height(cur);
        loop {
            let mut moved = false;
            for &w in &self.neighbours[cur] {
                let hw = height(w);
                // Each move raises (height, −index), so the climb ends.
                if hw > h || (hw == h && w < cur) {
                    cur = w;
                    h = hw;
                    moved = true;
                }
            }
            if !moved {
                return VertexId(cur);
            }
        }
    }
}

/// The vertex of largest `(v − origin) · d` by a scan of all, the lowest index among exact ties.
pub fn scan_support(hull: &Polyhedron, origin: &Point3<f64>, d: &Vector3<f64>) -> VertexId {
    let mut best = 0;
    let mut best_h = f64::NEG_INFINITY;
    for (i, v) in hull.vertices.iter().enumerate() {
        let h = (v - origin).dot(d);
        if h > best_h {
            best_h = h;
            best = i;
        }
    }
    VertexId(best)
}
