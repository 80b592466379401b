//! Fixtures shared by the integration tests: the paper's hexahedron
//! (`datasets/paper/hexahedron.obj`, a byte copy of `../shared/reference/hexahedron.obj`; see
//! `../shared/reference/hexahedron.md`), and parts made of the convex hull of given points.
//!
//! Each test binary compiles this module on its own and uses part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use sensorless::hull::{FaceId, Polyhedron};
use sensorless::mesh::{mesh_from_triangles, Units};
use sensorless::part::{Part, PartOptions};
use sensorless::Tolerances;

/// A part made of the convex hull of `points` (parry's), at the default physical tolerances.
pub fn convex_part(name: &str, points: &[Point3<f64>]) -> Part {
    let input: Vec<parry3d_f64::math::Vector> = points
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
        .collect();
    let (v, t) = parry3d_f64::transformation::try_convex_hull(&input).expect("a hull");
    let vertices = v.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect();
    let triangles = t.iter().map(|t| [t[0], t[1], t[2]]).collect();
    let mesh = mesh_from_triangles(
        PathBuf::from(name),
        vertices,
        triangles,
        Units::AsInFile,
        &Tolerances::default(),
    )
    .expect("a closed mesh");
    Part::from_mesh(mesh, &PartOptions::default()).expect("a part")
}

/// The paper's "centre of gravity": the vertex average (hexahedron.md).
pub const VERTEX_AVERAGE: [f64; 3] = [5.395418, 2.286480, 2.004902];

/// The uniform-density centroid of the reconstruction (hexahedron.json).
pub const UNIFORM_CENTROID: [f64; 3] = [5.202278, 2.174022, 1.617908];

/// The paper's vertex names, in the file's order.
pub const VERTEX_LABELS: [&str; 8] = ["v1", "v2", "v3", "v4", "v5", "v6", "v7", "v8"];

/// The reconstruction's face normals (hexahedron.json), to name hull faces S1…S6.
pub const FACES: [(&str, [f64; 3]); 6] = [
    ("S1", [0.0, 0.0, -1.0]),
    ("S2", [0.0, -0.972088, 0.234618]),
    ("S3", [0.884302, 0.224939, 0.409161]),
    ("S4", [0.139874, 0.971088, 0.19345]),
    ("S5", [-0.803988, 0.319302, 0.501646]),
    ("S6", [0.020658, 0.001435, 0.999786]),
];

/// The paper's TABLE II (φ_c), listed per face in TABLE I vertex order.
pub const TABLE_II: [(&str, [&str; 4], [f64; 4]); 6] = [
    ("S1", ["v1", "v2", "v3", "v4"], [0.40, 0.86, 0.59, 1.29]),
    ("S2", ["v1", "v2", "v6", "v5"], [0.43, 0.62, 0.57, 1.61]),
    ("S3", ["v2", "v3", "v7", "v6"], [0.79, 0.21, 0.96, 1.41]),
    ("S4", ["v3", "v4", "v8", "v7"], [0.63, 0.50, 0.84, 1.16]),
    ("S5", ["v4", "v1", "v5", "v8"], [1.26, 0.41, 0.36, 0.95]),
    ("S6", ["v5", "v6", "v7", "v8"], [0.49, 0.86, 0.68, 1.06]),
];

/// The paper's TABLE IV at α_T = 0: arcs S_k → S_l with their transitional angle θ (rad).
pub const TABLE_IV: [(&str, &str, f64); 6] = [
    ("S1", "S2", 0.86),
    ("S2", "S1", 0.96),
    ("S3", "S4", 0.25),
    ("S4", "S5", 0.88),
    ("S5", "S6", 0.30),
    ("S6", "S2", 0.58),
];

/// The eight vertices, v1…v8.
pub fn hexahedron_points() -> Vec<Point3<f64>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/datasets/paper/hexahedron.obj");
    let text = std::fs::read_to_string(path).expect("datasets/paper/hexahedron.obj");
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Point3::new(c[0], c[1], c[2])
        })
        .collect()
}

/// The paper's name (S1…S6) of a hull face of the hexahedron.
pub fn face_label(hull: &Polyhedron, f: FaceId) -> &'static str {
    let n = hull.face(f).normal;
    FACES
        .iter()
        .find(|(_, m)| n.dot(&Vector3::from(*m)) > 0.9999)
        .map(|x| x.0)
        .expect("a face of the hexahedron")
}

/// A pair of adjacent hull faces that lie in one plane within the merge tolerances.
#[derive(Debug, Clone, Copy)]
pub struct CoplanarPair {
    /// The two faces, `a < b`.
    pub a: FaceId,
    /// See `a`.
    pub b: FaceId,
    /// Angle between their outward normals, radians.
    pub angle: f64,
    /// Largest distance of a vertex of either face from the other face's plane, relative to the
    /// hull's diagonal.
    pub offset: f64,
}

/// Pairs of faces sharing an edge whose normals are within `tol.coplanar_angle` of each other
/// and whose vertices all lie within `tol.coplanar_distance × diagonal` of the other face's plane:
/// faces the merge tolerances call one face. Computed from the output faces alone (normals,
/// offsets, loops), independently of how the hull merged them.
pub fn coplanar_neighbours(hull: &Polyhedron, tol: &sensorless::Tolerances) -> Vec<CoplanarPair> {
    let off = |f: &sensorless::hull::Face, g: &sensorless::hull::Face| {
        g.vertices
            .iter()
            .map(|&v| (f.normal.dot(&hull.vertices[v].coords) - f.offset).abs())
            .fold(0.0, f64::max)
    };
    let mut pairs = Vec::new();
    for f in &hull.faces {
        for &g in &f.neighbours {
            if g <= f.id {
                continue;
            }
            let g = hull.face(g);
            // atan2 of |n×m| and n·m is accurate for tiny angles, unlike acos.
            let angle = f
                .normal
                .cross(&g.normal)
                .norm()
                .atan2(f.normal.dot(&g.normal));
            let offset = off(f, g).max(off(g, f)) / hull.diagonal;
            if angle <= tol.coplanar_angle
                && offset <= tol.coplanar_distance
                && !pairs
                    .iter()
                    .any(|p: &CoplanarPair| p.a == f.id && p.b == g.id)
            {
                pairs.push(CoplanarPair {
                    a: f.id,
                    b: g.id,
                    angle,
                    offset,
                });
            }
        }
    }
    pairs
}
