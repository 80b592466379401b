//! Mesh input: reading part meshes, welding vertices, validating closed solids.
//!
//! Supported formats, chosen by file extension and checked against the content: STL (binary and
//! ASCII), Wavefront OBJ, OFF, PLY (ASCII, binary little and big endian). Polygons are fan-triangulated.
//!
//! After reading, vertices closer than [`Tolerances::weld`](crate::tolerance::Tolerances) × the
//! bounding-box diagonal are welded, and the mesh is validated as a closed solid: finite
//! coordinates, at least 4 non-coplanar points, every edge shared by exactly two triangles
//! (closed and edge-manifold), consistently oriented triangles (a globally inverted mesh is flipped
//! and a warning says so), positive volume. A mesh of several closed shells is accepted; their
//! volumes add and [`Mesh::shells`] says how many there are.
//!
//! Every failure is a [`MeshError`] naming the file and the defect with numbers.

use std::path::PathBuf;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Length unit of a part's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
    /// Inches.
    In,
    /// Whatever the file uses; mesh formats do not record it.
    AsInFile,
}

/// How the user asked for units to be chosen (`--units m|mm|in|auto`, default: as in the file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UnitsChoice {
    /// Keep the file's numbers, report units as "as in file".
    #[default]
    AsInFile,
    /// Declare the file's numbers to be in this unit (no scaling).
    Declared(Units),
    /// Guess from the part's size (see [`guess_units`]).
    Auto,
}

/// A validated, welded, closed triangle mesh.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// File the mesh was read from (empty for meshes built in memory).
    pub path: PathBuf,
    /// Welded vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside (outward normals).
    pub triangles: Vec<[u32; 3]>,
    /// Units of the coordinates.
    pub units: Units,
    /// Number of closed shells (connected components).
    pub shells: usize,
    /// Non-fatal findings (mesh flipped, vertices welded, units guessed, …).
    pub warnings: Vec<String>,
}
