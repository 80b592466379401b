//! The typed errors of mesh input.
//!
//! Every message starts with the file (`path.display()`) and names the defect with the numbers a
//! user needs to find it: a line number or byte offset for parse errors, vertex numbers and a
//! position for topological defects. Vertex numbers are 0-based positions in the file's vertex list
//! (for STL, which has no vertex list, `3 × triangle + corner`); triangle numbers are 0-based
//! positions among the file's triangles after fan triangulation.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// Where in a file a parse error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// 0-based byte offset in a binary file.
    Byte(u64),
    /// 0-based triangle of a mesh built in memory.
    Triangle(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Byte(n) => write!(f, "byte {n}"),
            Location::Triangle(n) => write!(f, "triangle {n}"),
        }
    }
}

/// A position printed with six significant decimals, trailing zeros trimmed (at least two kept),
/// so that both metre and millimetre parts print readably.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position(pub [f64; 3]);

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, c) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            let s = format!("{c:.6}");
            let trimmed = s.trim_end_matches('0');
            // Keep two decimals: "0.10", not "0.1".
            let decimals = trimmed.len() - trimmed.find('.').map_or(trimmed.len(), |p| p + 1);
            let keep = trimmed.len() + 2usize.saturating_sub(decimals);
            f.write_str(&s[..keep.min(s.len())])?;
        }
        Ok(())
    }
}

/// The largest bounding-box diagonal a mesh may have: squared lengths and volumes stay finite.
pub const MAX_DIAGONAL: f64 = 1e100;
/// The smallest: relative tolerances (1e-12 of the diagonal and below) stay normal numbers.
pub const MIN_DIAGONAL: f64 = 1e-100;

/// Why a mesh could not be read or is not a valid closed solid.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The file could not be opened or read (missing, permission denied, …).
    /// Fix: check the path and its permissions.
    #[error("{}: cannot read: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },

    /// The path is a directory. Fix: give a mesh file, or analyse the folder with `batch`.
    #[error(
        "{}: is a directory, not a mesh file (`sensorless batch` analyses every part in a folder)",
        .path.display()
    )]
    NotAFile {
        /// The directory.
        path: PathBuf,
    },

    /// The extension is not one of `.stl`, `.obj`, `.off`, `.ply` (any case).
    /// Fix: convert the mesh, or rename it if the extension is wrong.
    #[error("{}: unknown mesh format {extension:?}: expected .stl, .obj, .off or .ply", .path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Its extension (empty if none).
        extension: String,
    },

    /// The content does not follow the format's grammar (a bad number, a missing keyword, a
    /// polygon with fewer than 3 corners, …). Fix: repair or re-export the file.
    #[error("{}: {at}: {detail}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where the problem is.
        at: Location,
        /// What is wrong.
        detail: String,
    },

    /// A face refers to a vertex that does not exist. Fix: re-export the file.
    #[error("{}: {at}: face index {index} out of range ({vertices} vertices)", .path.display())]
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// Where the face is.
        at: Location,
        /// The index as written in the file (OBJ: 1-based or negative).
        index: i64,
        /// How many vertices there are (OBJ: defined so far, for negative indices).
        vertices: usize,
    },

    /// The file ends before the data its header announces (an interrupted download or copy).
    #[error("{}: truncated {format}: {detail}", .path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Format name, e.g. "binary STL".
        format: &'static str,
        /// Expected versus found, with counts.
        detail: String,
    },

    /// A coordinate is NaN or infinite.
    #[error("{}: coordinate {value} at vertex {vertex}", .path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The offending value.
        value: f64,
        /// Its vertex.
        vertex: usize,
    },

    /// The header announces more triangles than the configured limit
    /// ([`ReadOptions::max_triangles`](super::ReadOptions::max_triangles)); checked before anything
    /// is allocated, so a corrupt header cannot exhaust memory. Fix: raise the limit or decimate.
    #[error("{}: mesh too large: {triangles} triangles exceeds the limit {limit}", .path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Triangles announced (or read so far).
        triangles: u64,
        /// The limit.
        limit: u64,
    },

    /// No triangles at all, or none left after dropping those that welding made degenerate.
    #[error("{}: empty mesh: no triangles{}", .path.display(),
        if *.degenerate > 0 { format!(" ({degenerate} degenerate triangles dropped after welding)") } else { String::new() })]
    Empty {
        /// The file.
        path: PathBuf,
        /// Triangles dropped as degenerate.
        degenerate: usize,
    },

    /// The file has no bytes at all (any format).
    #[error("{}: empty file (0 bytes)", .path.display())]
    EmptyFile {
        /// The file.
        path: PathBuf,
    },

    /// The coordinates span a range this tool cannot compute in: the bounding-box diagonal is
    /// above [`MAX_DIAGONAL`](crate::mesh::MAX_DIAGONAL) (its squares overflow) or below
    /// [`MIN_DIAGONAL`](crate::mesh::MIN_DIAGONAL) (its tolerances underflow). Fix: rescale the
    /// mesh (e.g. export it in other units).
    #[error("{}: coordinates out of range: the bounding-box diagonal is {diagonal:e}, outside [{:e}, {:e}]; rescale the mesh", .path.display(), MIN_DIAGONAL, MAX_DIAGONAL)]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// The bounding-box diagonal of the referenced vertices (may be infinite).
        diagonal: f64,
    },

    /// Fewer than 4 distinct vertices after welding: no solid possible.
    #[error("{}: too few points: {points} distinct vertices after welding, a solid needs at least 4", .path.display())]
    TooFewPoints {
        /// The file.
        path: PathBuf,
        /// Distinct vertices.
        points: usize,
    },

    /// All vertices lie on one plane (within `Tolerances::coplanar_distance` × diagonal): a flat
    /// sheet, not a solid. Fix: export the solid, not one of its faces.
    #[error("{}: all points coplanar (max distance {max_distance} from the best plane, tolerance {tolerance})", .path.display())]
    Coplanar {
        /// The file.
        path: PathBuf,
        /// Largest distance of a vertex from the plane through the three most spread vertices.
        max_distance: f64,
        /// The distance below which this counts as coplanar.
        tolerance: f64,
    },

    /// Some edges belong to only one triangle: the surface has holes.
    /// Fix: close the holes (e.g. "make manifold"/"fill holes" in a mesh editor).
    #[error("{}: open mesh: {count} boundary edges, first between vertices {a} and {b} at ({at}) (counted from {counted_from}, as in the file)", .path.display())]
    OpenMesh {
        /// The file.
        path: PathBuf,
        /// Number of boundary edges.
        count: usize,
        /// First vertex of the first boundary edge (in triangle order).
        a: usize,
        /// Second vertex.
        b: usize,
        /// Midpoint of that edge.
        at: Position,
        /// Where the file's numbering starts: 1 for OBJ (whose face lines count vertices from
        /// 1), 0 for the others (PLY and OFF index from 0; STL's vertices are 3 per facet in
        /// file order).
        counted_from: usize,
    },

    /// An edge is shared by more than two triangles (solids touching along an edge, internal faces,
    /// duplicated triangles). Fix: separate or union the solids.
    #[error("{}: non-manifold edge between vertices {a} and {b} at ({at}): shared by {triangles} triangles ({count} such edges; vertices counted from {counted_from}, as in the file)", .path.display())]
    NonManifold {
        /// The file.
        path: PathBuf,
        /// Number of non-manifold edges.
        count: usize,
        /// First vertex of the first such edge.
        a: usize,
        /// Second vertex.
        b: usize,
        /// Midpoint of that edge.
        at: Position,
        /// Triangles on that edge.
        triangles: usize,
        /// Where the file's numbering starts (see [`MeshError::OpenMesh`]).
        counted_from: usize,
    },

    /// Two triangles traverse their common edge in the same direction: one of them is flipped.
    /// Fix: "unify normals"/"recalculate normals" in a mesh editor.
    #[error("{}: inconsistent orientation: edge between vertices {a} and {b} at ({at}) is used in the same direction by triangles {t1} and {t2} ({count} such edges; vertices and triangles counted from {counted_from}, as in the file)", .path.display())]
    InconsistentOrientation {
        /// The file.
        path: PathBuf,
        /// Number of such edges.
        count: usize,
        /// First vertex of the first such edge.
        a: usize,
        /// Second vertex.
        b: usize,
        /// Midpoint of that edge.
        at: Position,
        /// One triangle.
        t1: usize,
        /// The other.
        t2: usize,
        /// Where the file's numbering starts (see [`MeshError::OpenMesh`]).
        counted_from: usize,
    },

    /// A closed shell encloses (almost) no volume: a flat double-sided sheet.
    #[error("{}: zero volume: shell {shell} ({triangles} triangles) encloses volume {volume}, at most {threshold}", .path.display())]
    ZeroVolume {
        /// The file.
        path: PathBuf,
        /// 0-based shell number (shells numbered by their first triangle).
        shell: usize,
        /// Its triangles.
        triangles: usize,
        /// Its signed volume.
        volume: f64,
        /// `coplanar_distance × d³` with `d` the shell's bounding-box diagonal.
        threshold: f64,
    },
}

impl MeshError {
    /// Stable snake_case name of the error kind, for JSON error documents.
    pub fn kind(&self) -> &'static str {
        match self {
            MeshError::Io { .. } => "io",
            MeshError::UnknownFormat { .. } => "unknown_format",
            MeshError::NotAFile { .. } => "not_a_file",
            MeshError::Parse { .. } => "parse",
            MeshError::IndexOutOfRange { .. } => "index_out_of_range",
            MeshError::Truncated { .. } => "truncated",
            MeshError::NonFinite { .. } => "non_finite",
            MeshError::TooLarge { .. } => "too_large",
            MeshError::Empty { .. } | MeshError::EmptyFile { .. } => "empty",
            MeshError::OutOfRange { .. } => "out_of_range",
            MeshError::TooFewPoints { .. } => "too_few_points",
            MeshError::Coplanar { .. } => "coplanar",
            MeshError::OpenMesh { .. } => "open_mesh",
            MeshError::NonManifold { .. } => "non_manifold",
            MeshError::InconsistentOrientation { .. } => "inconsistent_orientation",
            MeshError::ZeroVolume { .. } => "zero_volume",
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            MeshError::Io { path, .. }
            | MeshError::UnknownFormat { path, .. }
            | MeshError::NotAFile { path }
            | MeshError::Parse { path, .. }
            | MeshError::IndexOutOfRange { path, .. }
            | MeshError::Truncated { path, .. }
            | MeshError::NonFinite { path, .. }
            | MeshError::TooLarge { path, .. }
            | MeshError::Empty { path, .. }
            | MeshError::EmptyFile { path }
            | MeshError::OutOfRange { path, .. }
            | MeshError::TooFewPoints { path, .. }
            | MeshError::Coplanar { path, .. }
            | MeshError::OpenMesh { path, .. }
            | MeshError::NonManifold { path, .. }
            | MeshError::InconsistentOrientation { path, .. }
            | MeshError::ZeroVolume { path, .. } => path,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_keeps_two_decimals_and_trims() {
        assert_eq!(Position([0.1, 0.0, 0.25]).to_string(), "0.10, 0.00, 0.25");
        assert_eq!(
            Position([123.456789, -0.000123, 1.5]).to_string(),
            "123.456789, -0.000123, 1.50"
        );
    }

    #[test]
    fn messages_start_with_the_path() {
        let e = MeshError::OpenMesh {
            path: PathBuf::from("a/b.stl"),
            count: 12,
            a: 17,
            b: 18,
            at: Position([0.1, 0.0, 0.25]),
            counted_from: 0,
        };
        assert_eq!(
            e.to_string(),
            "a/b.stl: open mesh: 12 boundary edges, first between vertices 17 and 18 at (0.10, 0.00, 0.25) (counted from 0, as in the file)"
        );
        assert_eq!(e.kind(), "open_mesh");
    }
}
