//! Bundled part shapes with known answers, and their generator.
//!
//! A [`Shape`] is a closed triangle mesh of a part together with facts about it that were derived
//! by hand, in closed form, **not** by running the analysis: volume, centre of mass, the number of
//! stable resting faces and the order of the rotation group where they are known ([`Known`]).
//! They are the fixtures against which the analysis is checked.
//!
//! - Convex solids: [`cube`], [`box_`], [`regular_tetrahedron`], [`prism`],
//!   [`wedge`], [`square_pyramid`], [`frustum`], [`square_frustum`].
//! - Non-convex extrusions of orthogonal polygons: [`l_bracket`], [`t_profile`],
//!   [`stepped_block`].
//! - Seeded random convex polyhedra, [`random_convex`]: their volume and centre of mass are
//!   *computed* (divergence theorem, [`computed_mass_properties`]), and [`Known::mass_source`]
//!   says so; nothing else is claimed about them.
//!
//! [`bundle`] is the fixed set shipped in `datasets/bundled/`, and [`write_bundle`] writes it (one
//! OBJ per shape plus `manifest.json`), bit-for-bit reproducibly.
//!
//! Conventions shared by every mesh: triangles counter-clockwise seen from outside, closed,
//! edge-manifold, no duplicate or unused vertices. Sizes are tens of millimetres; the files carry
//! numbers only. A *stable resting face* is a face of the convex hull onto which the centre of
//! mass projects strictly inside (the paper's model of a part resting on a flat plane); the
//! *rotation group* is the group of proper rotations about the centre of mass mapping the solid
//! onto itself.

mod build;
mod profiles;
mod random;
mod solids;
mod write;

use std::fmt;
use std::path::PathBuf;

use nalgebra::Point3;
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

pub use profiles::{l_bracket, stepped_block, t_profile};
pub use random::{random_convex, RANDOM_GRID, RANDOM_SIZE};
pub use solids::{
    box_, cube, frustum, prism, regular_tetrahedron, square_frustum, square_pyramid, wedge,
};
pub use write::{write_bundle, write_shape_obj, MANIFEST_FILE};

/// A bundled part: a closed, outward-oriented triangle mesh and the facts known about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// File stem and display name, e.g. `cube`, `box_1x2x3`, `random_017`.
    pub name: String,
    /// The constructor's arguments, in argument order.
    pub parameters: Parameters,
    /// Vertex positions, each used by some triangle, no two equal.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// The facts known about the shape.
    pub known: Known,
}

impl Shape {
    /// The same shape under another name (the bundle names its members after their role, e.g.
    /// `box_1x2x3`, rather than after their arguments).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }
}

/// Facts about a [`Shape`], with where they come from.
///
/// For the analytic shapes every field is derived by hand in closed form (the formula is in
/// [`Known::note`]); for the random polyhedra `volume` and `center_of_mass` are computed from the
/// mesh and the optional facts are `None`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Known {
    /// Volume of the solid (cubic file units).
    pub volume: f64,
    /// Centre of mass of the solid of uniform density.
    pub center_of_mass: [f64; 3],
    /// Whether `volume` and `center_of_mass` are closed forms or computed from the mesh.
    pub mass_source: MassSource,
    /// Number of faces of the convex hull on which the part rests stably (centre of mass
    /// projecting strictly inside), when derived; `None` when unknown or when the centre of mass
    /// projects exactly onto a face's boundary.
    pub stable_faces: Option<usize>,
    /// Order of the group of proper rotations about the centre of mass that map the solid onto
    /// itself, when derived.
    pub rotation_group_order: Option<usize>,
    /// How the facts were obtained: formulas and the reasoning behind the counts.
    pub note: String,
}

/// Where [`Known::volume`] and [`Known::center_of_mass`] come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MassSource {
    /// A closed form derived by hand from the parameters; independent of the mesh code.
    Derived,
    /// Computed from the mesh by [`computed_mass_properties`]; *not* an independent answer.
    Computed,
}

/// One constructor argument's value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A count or a seed.
    Integer(u64),
    /// A length in file units.
    Length(f64),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Integer(v) => write!(f, "{v}"),
            ParamValue::Length(v) => write!(f, "{v}"),
        }
    }
}

/// A shape's constructor arguments, named, in argument order; serialised as a JSON object in
/// that order (so the manifest reads like the call).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parameters(pub Vec<(&'static str, ParamValue)>);

impl Parameters {
    pub(crate) fn lengths(pairs: &[(&'static str, f64)]) -> Self {
        Parameters(
            pairs
                .iter()
                .map(|&(k, v)| (k, ParamValue::Length(v)))
                .collect(),
        )
    }

    pub(crate) fn with_integer(mut self, name: &'static str, value: u64) -> Self {
        self.0.push((name, ParamValue::Integer(value)));
        self
    }
}

impl fmt::Display for Parameters {
    /// `side = 20, height = 5`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (name, value)) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{name} = {value}")?;
        }
        Ok(())
    }
}

impl Serialize for Parameters {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// Errors of the shape constructors and of [`write_bundle`].
#[derive(Debug, thiserror::Error)]
pub enum ShapesError {
    /// A constructor argument is out of its range. Fix: pass a value meeting `requirement`.
    #[error("{shape}: parameter {parameter} = {value} is invalid: {requirement}")]
    InvalidParameter {
        /// The constructor.
        shape: &'static str,
        /// The argument's name.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// The profile polygon of an extrusion could not be triangulated: it is not simple and
    /// counter-clockwise. Only reachable through inconsistent dimensions that validation missed.
    #[error("{shape}: the profile polygon is not simple and counter-clockwise")]
    Profile {
        /// The constructor.
        shape: &'static str,
    },
    /// parry's convex hull failed on the random points (too few distinct or coplanar points).
    /// Fix: use another seed or more points.
    #[error("random_convex(seed {seed}, {n_points} points): convex hull failed: {source}")]
    Hull {
        /// The seed.
        seed: u64,
        /// The number of points drawn.
        n_points: usize,
        /// parry's error.
        #[source]
        source: parry3d_f64::transformation::ConvexHullError,
    },
    /// Creating a directory or writing a file failed. Fix: check the path and permissions.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The manifest could not be serialised (a non-finite number in a shape's facts).
    #[error("cannot serialise {MANIFEST_FILE}: {0}")]
    Json(#[from] serde_json::Error),
}

/// Checks that a length is finite and strictly positive.
pub(crate) fn positive(
    shape: &'static str,
    parameter: &'static str,
    value: f64,
) -> Result<f64, ShapesError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ShapesError::InvalidParameter {
            shape,
            parameter,
            value,
            requirement: "finite and > 0",
        })
    }
}

/// Volume and centre of mass of a closed, outward-oriented triangle mesh by the divergence
/// theorem: the signed tetrahedra from a reference vertex to each triangle.
///
/// **Computed, not derived**: this is the value the analysis itself would compute, used only to
/// fill [`Known`] for the random polyhedra (marked [`MassSource::Computed`]). The analytic shapes
/// never use it. Taking the first vertex as the apex instead of the origin keeps the terms small
/// for parts far from the origin.
///
/// Returns `(volume, centre of mass)`; a mesh without triangles gives `(0, NaN…)`.
pub fn computed_mass_properties(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> (f64, [f64; 3]) {
    let Some(origin) = vertices.first() else {
        return (0.0, [f64::NAN; 3]);
    };
    let mut six_volume = 0.0;
    let mut moment = nalgebra::Vector3::zeros();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize] - origin);
        let v6 = a.dot(&b.cross(&c));
        six_volume += v6;
        // The tetrahedron (0, a, b, c) has its centroid at (a + b + c) / 4.
        moment += (a + b + c) * v6;
    }
    let com = origin + moment / (4.0 * six_volume);
    (six_volume / 6.0, [com.x, com.y, com.z])
}

/// Number of random convex polyhedra in the bundle.
pub const BUNDLED_RANDOM: u64 = 50;

/// The bundled shapes, with fixed parameters, in a fixed order: the analytic shapes, then
/// `random_000` … `random_049` (seed = the number, `8 + seed mod 33` points, so 8 to 40).
///
/// # Panics
/// Never: the parameters are fixed and valid, which `tests/shapes.rs` pins.
pub fn bundle() -> Vec<Shape> {
    let ok = |r: Result<Shape, ShapesError>| r.expect("bundled parameters are valid");
    let mut shapes = vec![
        ok(cube(20.0)),
        ok(box_(10.0, 20.0, 30.0)).named("box_1x2x3"),
        ok(box_(10.0, 10.0, 20.0)).named("box_1x1x2"),
        ok(regular_tetrahedron(30.0)),
        ok(prism(3, 15.0, 40.0)).named("triangular_prism"),
        ok(prism(6, 15.0, 20.0)).named("hexagonal_prism"),
        ok(wedge(30.0, 20.0, 25.0)),
        ok(square_pyramid(30.0, 20.0)),
        ok(square_frustum(30.0, 15.0, 20.0)),
        ok(l_bracket(40.0, 30.0, 8.0, 20.0)),
        ok(t_profile(40.0, 8.0, 10.0, 30.0, 20.0)),
        ok(stepped_block(3, 15.0, 10.0, 30.0)),
    ];
    shapes
        .extend((0..BUNDLED_RANDOM).map(|seed| ok(random_convex(seed, 8 + (seed % 33) as usize))));
    shapes
}
