//! Fixtures shared by the integration tests: the paper's hexahedron
//! (`datasets/paper/hexahedron.obj`, a byte copy of `../shared/reference/hexahedron.obj`; see
//! `../shared/reference/hexahedron.md`).
//!
//! Each test binary compiles this module on its own and uses part of it.
#![allow(dead_code)]

use nalgebra::{Point3, Vector3};
use sensorless::hull::{FaceId, Polyhedron};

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
