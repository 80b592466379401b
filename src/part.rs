//! One part taken from a mesh file through the geometric stages every analysis needs:
//! mesh → mass properties → convex hull as drawn (of a dense mesh's thinned points,
//! [`crate::thinning`]) → hull at the part's tolerance → rolling landscape.
//!
//! [`PartOptions`] gathers what a user can choose about a part (units, an overriding centre of mass,
//! numerical and physical tolerances, a memory budget); [`Part::load`] runs the stages and reports the first failure
//! as a [`PartError`] that names the file. Everything downstream (stable poses, push functions,
//! plans) is computed from a [`Part`] and never reads the file again, and from the part **at its
//! physical tolerances**: [`Part::hull`] has the faces that are one face within the part tolerance
//! merged ([`crate::hull::mechanics_hull`]), and [`Part::landscape`] classifies resting faces
//! against the band those tolerances imply ([`crate::pose::StabilityBand::physical`]).

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use thiserror::Error;

use crate::deadline::Deadline;
use crate::hull::{
    bounding_diagonal, convex_hull, mechanics_hull, HullError, MergedFace, Polyhedron,
};
use crate::mass::{mass_properties, MassError, MassProperties};
use crate::mesh::{read_mesh_with, Mesh, MeshError, ReadOptions, UnitsChoice};
use crate::pose::Landscape;
use crate::pose::StabilityBand;
use crate::thinning::{thin, ThinError, Thinning, DENSE_POINTS};
use crate::tolerance::{Length, PartTolerance, PhysicalTolerances, Tolerances};

/// What a user can choose about a part.
#[derive(Debug, Clone)]
pub struct PartOptions {
    /// How units are chosen (`--units`).
    pub units: UnitsChoice,
    /// Centre of mass given by the user (`--com`), in the file's coordinates.
    pub com: Option<Point3<f64>>,
    /// Numerical tolerances.
    pub tolerances: Tolerances,
    /// Physical tolerances (default: 1e-3 of the diagonal each).
    pub physical: PhysicalTolerances,
    /// The memory one part may use, in MiB (`--memory-budget`, default
    /// [`DEFAULT_MEMORY_BUDGET_MIB`]): a mesh of more triangles than it holds at
    /// [`BYTES_PER_TRIANGLE`] is refused as `too_large` before its triangles are allocated.
    pub memory_budget_mib: u64,
}

impl Default for PartOptions {
    fn default() -> Self {
        PartOptions {
            units: UnitsChoice::default(),
            com: None,
            tolerances: Tolerances::default(),
            physical: PhysicalTolerances::default(),
            memory_budget_mib: DEFAULT_MEMORY_BUDGET_MIB,
        }
    }
}

/// A user's choices about a part, each `None` for its default: what the command line's flags and
/// the Python package's keywords both say. [`PartChoices::options`] is the one rule that turns
/// them into [`PartOptions`], so the two front ends cannot disagree on a default or a check.
#[derive(Debug, Clone, Default)]
pub struct PartChoices {
    /// How units are chosen.
    pub units: UnitsChoice,
    /// Centre of mass in the file's coordinates.
    pub com: Option<Point3<f64>>,
    /// [`Tolerances::coplanar_distance`], relative to the diagonal.
    pub coplanar_distance: Option<f64>,
    /// [`Tolerances::coplanar_angle`], in degrees.
    pub coplanar_angle_deg: Option<f64>,
    /// [`Tolerances::marginal`], relative to the diagonal.
    pub marginal: Option<f64>,
    /// The part's geometric tolerance.
    pub part_tolerance: Option<Length>,
    /// The centre-of-mass uncertainty.
    pub com_uncertainty: Option<Length>,
    /// The memory budget, MiB.
    pub memory_budget_mib: Option<u64>,
}

/// A physical length among the [`PartChoices`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthChoice {
    /// [`PartChoices::part_tolerance`].
    PartTolerance,
    /// [`PartChoices::com_uncertainty`].
    ComUncertainty,
}

/// Why [`PartChoices::options`] refused the choices.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChoiceError {
    /// A numerical or physical tolerance out of its range.
    #[error("{0}")]
    Tolerance(String),
    /// An absolute length given for a part whose units are not declared: it would be in unknown
    /// units.
    #[error("an absolute length needs declared units (m, mm, in or auto)")]
    LengthWithoutUnits(LengthChoice),
    /// A memory budget of 0.
    #[error("the memory budget must be at least 1 MiB")]
    NoMemory,
}

impl PartChoices {
    /// The part options these choices ask for, every unset one at its default, validated.
    pub fn options(&self) -> Result<PartOptions, ChoiceError> {
        let mut tolerances = Tolerances::default();
        if let Some(v) = self.coplanar_distance {
            tolerances.coplanar_distance = v;
        }
        if let Some(v) = self.coplanar_angle_deg {
            tolerances.coplanar_angle = v.to_radians();
        }
        if let Some(v) = self.marginal {
            tolerances.marginal = v;
        }
        let mut physical = PhysicalTolerances::default();
        if let Some(l) = self.part_tolerance {
            physical.part = l;
        }
        if let Some(l) = self.com_uncertainty {
            physical.com = l;
        }
        let options = PartOptions {
            units: self.units,
            com: self.com,
            tolerances,
            physical,
            memory_budget_mib: self.memory_budget_mib.unwrap_or(DEFAULT_MEMORY_BUDGET_MIB),
        };
        options.validate()?;
        Ok(options)
    }
}

impl PartOptions {
    /// Checks the options: the tolerances within their ranges, an absolute length only with
    /// declared units, a memory budget of at least 1 MiB. [`Part::load`] checks them too, so
    /// options built by hand are held to the same rule as [`PartChoices::options`]'s.
    pub fn validate(&self) -> Result<(), ChoiceError> {
        self.tolerances.validate().map_err(ChoiceError::Tolerance)?;
        if matches!(self.units, UnitsChoice::AsInFile) {
            for (choice, l) in [
                (LengthChoice::PartTolerance, self.physical.part),
                (LengthChoice::ComUncertainty, self.physical.com),
            ] {
                if matches!(l, Length::Absolute(_)) {
                    return Err(ChoiceError::LengthWithoutUnits(choice));
                }
            }
        }
        self.physical.validate().map_err(ChoiceError::Tolerance)?;
        if self.memory_budget_mib == 0 {
            return Err(ChoiceError::NoMemory);
        }
        Ok(())
    }
}

/// The default memory budget of one part, MiB.
pub const DEFAULT_MEMORY_BUDGET_MIB: u64 = 4096;

/// The peak memory of an analysis per mesh triangle, rounded up from `benches/dense.sh` (a dense
/// mesh is thinned, so the mesh itself and its welding dominate and the peak grows linearly with
/// the triangles; the process's fixed size is small beside it).
pub const BYTES_PER_TRIANGLE: u64 = 300;

impl PartOptions {
    /// The most triangles a mesh may have within the memory budget.
    pub fn max_triangles(&self) -> u64 {
        self.memory_budget_mib.saturating_mul(1 << 20) / BYTES_PER_TRIANGLE
    }
}

/// Why a part could not be analysed. Every variant names the file.
#[derive(Debug, Error)]
pub enum PartError {
    /// The mesh could not be read or is not a valid closed solid.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The mass properties are not defined (zero volume, bad `--com`).
    #[error("{path}: {source}")]
    Mass {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: MassError,
    },
    /// The convex hull could not be built.
    #[error("{path}: {source}")]
    Hull {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: HullError,
    },
    /// The given centre of mass lies outside the part's convex hull: no face can support it.
    #[error("{path}: centre of mass ({x}, {y}, {z}) lies outside the convex hull")]
    ComOutsideHull {
        /// The file.
        path: PathBuf,
        /// x
        x: f64,
        /// y
        y: f64,
        /// z
        z: f64,
    },
    /// The mesh encloses more volume than its convex hull: its shells overlap (two copies of
    /// a body, a body and an insert both closed) or it intersects itself, so the uniform-density
    /// mass properties count some material twice. Fix: union the shells (or remove the copy)
    /// before analysis, or give the centre of mass with `--com` if it is known.
    #[error("{path}: the mesh encloses volume {volume:.6e}, more than its convex hull's {hull_volume:.6e}: its shells overlap or it intersects itself, so its mass properties would count material twice")]
    OverlappingShells {
        /// The file.
        path: PathBuf,
        /// The volume the mesh's triangles enclose (sum over shells).
        volume: f64,
        /// The volume of its convex hull.
        hull_volume: f64,
    },
    /// Invalid tolerances.
    #[error("invalid tolerances: {0}")]
    Tolerances(String),
    /// Invalid part options other than tolerances.
    #[error("invalid part options: {0}")]
    Options(String),
    /// The mesh has more triangles than the part's memory budget holds
    /// ([`PartOptions::memory_budget_mib`]); found before its triangles are allocated. Fix: raise
    /// the budget (`--memory-budget`) or decimate the mesh.
    #[error("{path}: mesh too large for the memory budget: {triangles} triangles (announced or read so far) are more than the {limit} that {budget_mib} MiB per part holds at about {per} bytes per triangle; raise it with --memory-budget or decimate the mesh", per = BYTES_PER_TRIANGLE)]
    OverBudget {
        /// The file.
        path: PathBuf,
        /// Triangles announced in its header, or read when the limit was passed.
        triangles: u64,
        /// The most triangles the budget holds.
        limit: u64,
        /// The budget, MiB.
        budget_mib: u64,
    },
    /// The deadline of [`Part::load_until`] passed at one of its checkpoints (between reading,
    /// mass properties, the rounds of a dense mesh's thinning, the hull and the merged hull).
    #[error("{path}: stopped at its time limit while loading the part")]
    Expired {
        /// The file.
        path: PathBuf,
    },
}

impl PartError {
    /// Stable snake_case name of the error, for JSON documents and batch rows.
    pub fn kind(&self) -> &'static str {
        match self {
            PartError::Mesh(e) => e.kind(),
            PartError::Mass { .. } => "mass",
            PartError::Hull { source, .. } => source.kind(),
            PartError::ComOutsideHull { .. } => "com_outside_hull",
            PartError::OverlappingShells { .. } => "overlapping_shells",
            PartError::Tolerances(_) => "tolerances",
            PartError::Options(_) => "options",
            PartError::OverBudget { .. } => "too_large",
            PartError::Expired { .. } => "timeout",
        }
    }
}

/// A part ready for analysis.
#[derive(Debug, Clone)]
pub struct Part {
    /// The validated mesh.
    pub mesh: Mesh,
    /// Mass properties, with the user's centre of mass if one was given.
    pub mass: MassProperties,
    /// The convex hull at the part's tolerance: the hull as drawn with the faces that are one face
    /// within the part tolerance merged. Every mechanical question is asked of it.
    pub hull: Polyhedron,
    /// The convex hull as drawn (coplanar triangles merged at numerical tolerance); of a dense
    /// mesh, the hull of its thinned points ([`Part::thinning`]).
    pub drawn: Polyhedron,
    /// How the points were thinned before the hull was taken, for a dense mesh
    /// ([`crate::thinning`]; a quarter of the part tolerance).
    pub thinning: Option<Thinning>,
    /// The faces of `hull` made of several faces of `drawn`.
    pub merged: Vec<MergedFace>,
    /// The numerical tolerances everything was computed with.
    pub tolerances: Tolerances,
    /// The physical tolerances, as given.
    pub physical: PhysicalTolerances,
    /// The physical tolerances in the part's units.
    pub tolerance: PartTolerance,
}

impl Part {
    /// Reads `path` and runs mass properties and the hull.
    pub fn load(path: &Path, options: &PartOptions) -> Result<Part, PartError> {
        Part::load_until(path, options, &Deadline::none())
    }

    /// [`Part::load`] that stops with [`PartError::Expired`] at the first checkpoint after
    /// `deadline`: after reading the mesh, after its mass properties, between the rounds of a
    /// dense mesh's thinning, and after each hull.
    pub fn load_until(
        path: &Path,
        options: &PartOptions,
        deadline: &Deadline,
    ) -> Result<Part, PartError> {
        options.validate().map_err(|e| match e {
            ChoiceError::Tolerance(why) => PartError::Tolerances(why),
            e => PartError::Options(e.to_string()),
        })?;
        let read = ReadOptions::default()
            .units(options.units)
            .max_triangles(options.max_triangles());
        let mesh = read_mesh_with(path, &read, &options.tolerances).map_err(|e| match e {
            // The budget's limit, not the reader's own (2³¹ triangles, beyond any budget below
            // 600 GiB), which keeps its message.
            MeshError::TooLarge {
                path,
                triangles,
                limit,
            } if limit == options.max_triangles() => PartError::OverBudget {
                path,
                triangles,
                limit: options.max_triangles(),
                budget_mib: options.memory_budget_mib,
            },
            e => PartError::Mesh(e),
        })?;
        Part::from_mesh_until(mesh, options, deadline)
    }

    /// Runs mass properties and the hull on an already validated mesh.
    pub fn from_mesh(mesh: Mesh, options: &PartOptions) -> Result<Part, PartError> {
        Part::from_mesh_until(mesh, options, &Deadline::none())
    }

    /// [`Part::from_mesh`] with the checkpoints of [`Part::load_until`].
    pub fn from_mesh_until(
        mesh: Mesh,
        options: &PartOptions,
        deadline: &Deadline,
    ) -> Result<Part, PartError> {
        let path = mesh.path.clone();
        // A mesh built in memory (the Python package's arrays) was not counted by a reader.
        let triangles = mesh.triangles.len() as u64;
        if triangles > options.max_triangles() {
            return Err(PartError::OverBudget {
                path,
                triangles,
                limit: options.max_triangles(),
                budget_mib: options.memory_budget_mib,
            });
        }
        let expired = |path: &PathBuf| PartError::Expired { path: path.clone() };
        deadline.check().map_err(|_| expired(&path))?;
        let mut mass =
            mass_properties(&mesh.vertices, &mesh.triangles).map_err(|source| PartError::Mass {
                path: path.clone(),
                source,
            })?;
        if let Some(com) = options.com {
            mass = mass
                .with_center_of_mass(com)
                .map_err(|source| PartError::Mass {
                    path: path.clone(),
                    source,
                })?;
        }
        let hull_error = |source| PartError::Hull {
            path: path.clone(),
            source,
        };
        deadline.check().map_err(|_| expired(&path))?;
        let tolerance = options.physical.resolve(bounding_diagonal(&mesh.vertices));
        let (drawn, thinning) = if mesh.vertices.len() > DENSE_POINTS && tolerance.surface > 0.0 {
            let limit = THINNING_SHARE * tolerance.surface;
            match thin(&mesh.vertices, limit, &options.tolerances, deadline) {
                Ok((drawn, how)) => (drawn, Some(how)),
                Err(ThinError::Hull(e)) => return Err(hull_error(e)),
                Err(ThinError::Expired) => return Err(expired(&path)),
            }
        } else {
            let drawn = convex_hull(&mesh.vertices, &options.tolerances).map_err(hull_error)?;
            (drawn, None)
        };
        // A solid is inside its convex hull, so it cannot enclose more: beyond rounding (the
        // hull's faces are merged at a numerical tolerance) the shells overlap. A thinned hull
        // lies inside the full one by at most its measured distance over its area.
        let thinned = thinning.map_or(0.0, |t| t.distance * drawn_area(&drawn));
        let slack = 1e-6 * drawn.volume + f64::EPSILON * drawn.diagonal.powi(3) + thinned;
        if mass.volume > drawn.volume + slack {
            return Err(PartError::OverlappingShells {
                path,
                volume: mass.volume,
                hull_volume: drawn.volume,
            });
        }
        deadline.check().map_err(|_| expired(&path))?;
        let (hull, merged) = mechanics_hull(&drawn, tolerance.surface).map_err(hull_error)?;
        deadline.check().map_err(|_| expired(&path))?;
        check_com_inside(&hull, &mass.center_of_mass, &options.tolerances, &path)?;
        Ok(Part {
            mesh,
            mass,
            hull,
            drawn,
            thinning,
            merged,
            tolerances: options.tolerances,
            physical: options.physical,
            tolerance,
        })
    }

    /// The band a resting face of this part must clear to be stable at its physical tolerances.
    pub fn stability_band(&self) -> StabilityBand {
        StabilityBand::physical(&self.hull, &self.tolerances, &self.tolerance)
    }

    /// The rolling landscape (table frames of every face, quasi-static rolling) of this part at
    /// its physical tolerances.
    pub fn landscape(&self) -> Landscape<'_> {
        Landscape::at_tolerance(
            &self.hull,
            self.mass.center_of_mass,
            &self.tolerances,
            self.tolerance,
        )
    }
}

/// The share of the part's surface tolerance a dense mesh's points are thinned to
/// ([`crate::thinning`]): the rest is left for merging faces at the tolerance, so the faces of
/// the mechanics hull lie within 1.25 tolerances of the hull of all points.
pub const THINNING_SHARE: f64 = 0.25;

fn drawn_area(hull: &Polyhedron) -> f64 {
    hull.faces.iter().map(|f| f.area).sum()
}

/// The error for a centre of mass `c` not strictly inside `hull`: a centre of mass on the hull
/// surface has zero height on some face.
pub(crate) fn check_com_inside(
    hull: &Polyhedron,
    c: &Point3<f64>,
    tol: &Tolerances,
    path: &Path,
) -> Result<(), PartError> {
    if hull.contains(c, -tol.marginal * hull.diagonal) {
        return Ok(());
    }
    Err(PartError::ComOutsideHull {
        path: path.to_path_buf(),
        x: c.x,
        y: c.y,
        z: c.z,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Units;

    #[test]
    fn no_choices_are_the_default_options() {
        let o = PartChoices::default().options().unwrap();
        let d = PartOptions::default();
        assert_eq!(o.tolerances, d.tolerances);
        assert_eq!(o.physical, d.physical);
        assert_eq!(o.memory_budget_mib, d.memory_budget_mib);
        assert!(matches!(o.units, UnitsChoice::AsInFile) && o.com.is_none());
    }

    #[test]
    fn choices_are_validated_by_one_rule() {
        let angle = PartChoices {
            coplanar_angle_deg: Some(0.5),
            ..Default::default()
        };
        let o = angle.options().unwrap();
        assert!((o.tolerances.coplanar_angle - 0.5f64.to_radians()).abs() < 1e-15);
        // An absolute length needs declared units, whichever length it is.
        for (choices, which) in [
            (
                PartChoices {
                    part_tolerance: Some(Length::Absolute(0.1)),
                    ..Default::default()
                },
                LengthChoice::PartTolerance,
            ),
            (
                PartChoices {
                    com_uncertainty: Some(Length::Absolute(0.1)),
                    ..Default::default()
                },
                LengthChoice::ComUncertainty,
            ),
        ] {
            assert_eq!(
                choices.options().unwrap_err(),
                ChoiceError::LengthWithoutUnits(which)
            );
            let declared = PartChoices {
                units: UnitsChoice::Declared(Units::Mm),
                ..choices
            };
            assert!(declared.options().is_ok());
        }
        let none = PartChoices {
            memory_budget_mib: Some(0),
            ..Default::default()
        };
        assert_eq!(none.options().unwrap_err(), ChoiceError::NoMemory);
        let negative = PartChoices {
            part_tolerance: Some(Length::Relative(-1.0)),
            ..Default::default()
        };
        assert!(matches!(
            negative.options().unwrap_err(),
            ChoiceError::Tolerance(_)
        ));
        // Options built by hand meet the same rule when a part is loaded.
        let by_hand = PartOptions {
            memory_budget_mib: 0,
            ..PartOptions::default()
        };
        assert_eq!(by_hand.validate().unwrap_err(), ChoiceError::NoMemory);
    }
}
