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
//!
//! Files: `error.rs` (the [`MeshError`] enum), one reader per format (`stl.rs`, `obj.rs`, `off.rs`,
//! `ply.rs`), `weld.rs` (hash-grid welding), `validate.rs` (the closed-solid checks), `write.rs`
//! (writers for every format, used to round-trip the readers in tests). Submodules are private; the
//! API below is flat.
//!
//! ```
//! use sensorless::mesh::{mesh_from_triangles, write_obj, Units};
//! use sensorless::Tolerances;
//! use nalgebra::Point3;
//!
//! // A unit right tetrahedron, outward counter-clockwise triangles.
//! let v = vec![
//!     Point3::new(0.0, 0.0, 0.0),
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(0.0, 1.0, 0.0),
//!     Point3::new(0.0, 0.0, 1.0),
//! ];
//! let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
//! let mesh = mesh_from_triangles("tet".into(), v, t, Units::Mm, &Tolerances::default()).unwrap();
//! assert_eq!(mesh.shells, 1);
//! let mut obj = Vec::new();
//! write_obj(&mesh.vertices, &mesh.triangles, "tetrahedron", &mut obj).unwrap();
//! assert!(String::from_utf8(obj).unwrap().starts_with("# tetrahedron\nv 0 0 0\n"));
//! ```

mod error;
mod obj;
mod off;
mod ply;
mod stl;
mod validate;
mod weld;
mod write;

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

pub use error::{Location, MeshError, Position, MAX_DIAGONAL, MIN_DIAGONAL};
pub use weld::CELL_FACTOR;
pub use write::{
    write_mesh_file, write_obj, write_off, write_ply, write_stl_ascii, write_stl_binary,
    PlyEncoding,
};

use crate::tolerance::Tolerances;

/// Length unit of a part's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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

impl Units {
    /// The name used in JSON and reports: `m`, `mm`, `in`, `as_in_file`.
    pub fn name(self) -> &'static str {
        match self {
            Units::M => "m",
            Units::Mm => "mm",
            Units::In => "in",
            Units::AsInFile => "as_in_file",
        }
    }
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

/// Default limit on the number of triangles a file may announce or contain (50 million, about
/// 2.5 GB of binary STL); see [`ReadOptions::max_triangles`].
pub const DEFAULT_MAX_TRIANGLES: u64 = 50_000_000;

/// Bounding-box diagonal below which [`UnitsChoice::Auto`] guesses metres: parts handled by a
/// parts feeder are smaller than 2 m, and a part of diagonal < 2 in millimetres or inches would be
/// smaller than 2 mm / 5 cm.
pub const AUTO_METRES_BELOW: f64 = 2.0;

/// Bounding-box diagonal above which [`UnitsChoice::Auto`] guesses millimetres: a part of
/// diagonal > 20 in metres or inches would be larger than 20 m / 0.5 m.
pub const AUTO_MILLIMETRES_ABOVE: f64 = 20.0;

/// Guesses the unit of a part from its bounding-box diagonal (in file units).
///
/// Returns `Some(Units::M)` below [`AUTO_METRES_BELOW`], `Some(Units::Mm)` above
/// [`AUTO_MILLIMETRES_ABOVE`], and `None` in between (2 to 20 could be inches, centimetres or a
/// small part in millimetres).
///
/// ```
/// use sensorless::mesh::{guess_units, Units};
/// assert_eq!(guess_units(0.1), Some(Units::M));
/// assert_eq!(guess_units(150.0), Some(Units::Mm));
/// assert_eq!(guess_units(8.0), None);
/// ```
pub fn guess_units(diagonal: f64) -> Option<Units> {
    if diagonal < AUTO_METRES_BELOW {
        Some(Units::M)
    } else if diagonal > AUTO_MILLIMETRES_ABOVE {
        Some(Units::Mm)
    } else {
        None
    }
}

/// Options for [`read_mesh_with`]; build with [`ReadOptions::default`] and the setters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// How to choose units (default: [`UnitsChoice::AsInFile`]).
    pub units: UnitsChoice,
    /// Largest number of triangles accepted (default [`DEFAULT_MAX_TRIANGLES`]). Counts read from
    /// a header (binary STL, OFF, PLY) are checked against it before anything is allocated.
    pub max_triangles: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            units: UnitsChoice::AsInFile,
            max_triangles: DEFAULT_MAX_TRIANGLES,
        }
    }
}

impl ReadOptions {
    /// Sets the units choice.
    pub fn units(mut self, units: UnitsChoice) -> Self {
        self.units = units;
        self
    }
    /// Sets the triangle limit.
    pub fn max_triangles(mut self, max_triangles: u64) -> Self {
        self.max_triangles = max_triangles;
        self
    }
}

/// Mesh file formats, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.stl`, binary or ASCII (decided by content).
    Stl,
    /// `.obj`, Wavefront OBJ.
    Obj,
    /// `.off`, Object File Format.
    Off,
    /// `.ply`, Stanford polygon format (ASCII or binary, from its header).
    Ply,
}

impl Format {
    /// The format of a path's extension (case-insensitive), if known.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "stl" => Some(Format::Stl),
            "obj" => Some(Format::Obj),
            "off" => Some(Format::Off),
            "ply" => Some(Format::Ply),
            _ => None,
        }
    }
}

/// Reads, welds and validates a mesh file with default options and the given units choice.
///
/// See [`read_mesh_with`].
pub fn read_mesh(path: &Path, units: UnitsChoice, tol: &Tolerances) -> Result<Mesh, MeshError> {
    read_mesh_with(path, &ReadOptions::default().units(units), tol)
}

/// Reads, welds and validates a mesh file.
///
/// Arguments: the file (format from its extension, checked against the content), options, and
/// tolerances (`weld` for welding, `coplanar_distance` for flatness; must pass
/// [`Tolerances::validate`]). Returns the closed, outward-oriented mesh with its warnings, or the
/// first defect found. Coordinates are never rescaled: units only label them.
///
/// Complexity: O(file size) expected.
pub fn read_mesh_with(
    path: &Path,
    opts: &ReadOptions,
    tol: &Tolerances,
) -> Result<Mesh, MeshError> {
    if path.is_dir() {
        return Err(MeshError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    let format = Format::from_path(path).ok_or_else(|| MeshError::UnknownFormat {
        path: path.to_path_buf(),
        extension: path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default(),
    })?;
    let data = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // One answer for an empty file whatever its extension (each reader would say it its way).
    if data.is_empty() {
        return Err(MeshError::EmptyFile {
            path: path.to_path_buf(),
        });
    }
    let ctx = Ctx {
        path,
        max_triangles: opts.max_triangles,
    };
    let raw = match format {
        Format::Stl => stl::read(&ctx, &data)?,
        Format::Obj => obj::read(&ctx, &data)?,
        Format::Off => off::read(&ctx, &data)?,
        Format::Ply => ply::read(&ctx, &data)?,
    };
    drop(data);
    let units = match opts.units {
        UnitsChoice::AsInFile | UnitsChoice::Auto => Units::AsInFile,
        UnitsChoice::Declared(u) => u,
    };
    let mut mesh = validate::build(
        path.to_path_buf(),
        raw.vertices,
        raw.triangles,
        units,
        tol,
        raw.warnings,
    )?;
    if opts.units == UnitsChoice::Auto {
        let diagonal = validate::bbox_diagonal(mesh.vertices.iter());
        match guess_units(diagonal) {
            Some(u) => {
                mesh.units = u;
                mesh.warnings.push(format!(
                    "units guessed as {} from the bounding-box diagonal {diagonal} (< {AUTO_METRES_BELOW} ⇒ m, > {AUTO_MILLIMETRES_ABOVE} ⇒ mm); pass --units to be sure",
                    if u == Units::M { "m" } else { "mm" }
                ));
            }
            None => mesh.warnings.push(format!(
                "units could not be guessed from the bounding-box diagonal {diagonal} (between {AUTO_METRES_BELOW} and {AUTO_MILLIMETRES_ABOVE}: inches? centimetres?); kept as in file, pass --units"
            )),
        }
    }
    Ok(mesh)
}

/// Welds and validates triangles built in memory (used by the shape generator and tests).
///
/// Same checks as [`read_mesh_with`]; errors name `path` (which may be a descriptive name) and
/// locate out-of-range indices by triangle number.
pub fn mesh_from_triangles(
    path: PathBuf,
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
    units: Units,
    tol: &Tolerances,
) -> Result<Mesh, MeshError> {
    validate::build(path, vertices, triangles, units, tol, Vec::new())
}

/// What a reader hands to validation: a possibly unwelded triangle list over file vertices.
#[derive(Debug)]
pub(crate) struct Raw {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    pub warnings: Vec<String>,
}

/// The file being read, for error messages and limits.
pub(crate) struct Ctx<'a> {
    pub path: &'a Path,
    pub max_triangles: u64,
}

impl Ctx<'_> {
    pub fn parse(&self, at: Location, detail: impl Into<String>) -> MeshError {
        MeshError::Parse {
            path: self.path.to_path_buf(),
            at,
            detail: detail.into(),
        }
    }
    pub fn truncated(&self, format: &'static str, detail: String) -> MeshError {
        MeshError::Truncated {
            path: self.path.to_path_buf(),
            format,
            detail,
        }
    }
    pub fn out_of_range(&self, at: Location, index: i64, vertices: usize) -> MeshError {
        MeshError::IndexOutOfRange {
            path: self.path.to_path_buf(),
            at,
            index,
            vertices,
        }
    }
    /// Fails if `triangles` exceeds the limit.
    pub fn check_size(&self, triangles: u64) -> Result<(), MeshError> {
        if triangles > self.max_triangles {
            Err(MeshError::TooLarge {
                path: self.path.to_path_buf(),
                triangles,
                limit: self.max_triangles,
            })
        } else {
            Ok(())
        }
    }
}

/// Lines of a text file with 1-based numbers, without `\r\n`/`\n` and a leading UTF-8 BOM.
/// The file is checked as UTF-8 once, up front (a non-UTF-8 file yields one error item, naming
/// the line); lines are borrowed, with no allocation or validation per line.
pub(crate) fn lines<'a>(
    ctx: &'a Ctx<'a>,
    data: &'a [u8],
) -> impl Iterator<Item = (usize, Result<&'a str, MeshError>)> + 'a {
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    let (text, bad) = match std::str::from_utf8(data) {
        Ok(t) => (t, None),
        Err(e) => {
            let good = &data[..e.valid_up_to()];
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            let column = good.len() - good.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            let err = ctx.parse(
                Location::Line(line),
                format!("not UTF-8 text (byte {} of the line)", column + 1),
            );
            // Lines before the bad one are still read, so that earlier errors come first.
            let t = std::str::from_utf8(&good[..good.len() - column]).expect("valid prefix");
            (t, Some((line, err)))
        }
    };
    let text = text.strip_suffix('\n').unwrap_or(text);
    let good = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, Ok(l.strip_suffix('\r').unwrap_or(l))));
    good.chain(bad.map(|(line, err)| (line, Err(err))))
}

/// Appends the fan triangulation `(p0, p_i, p_i+1)` of a convex polygon.
pub(crate) fn fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[i], polygon[i + 1]]);
    }
}
