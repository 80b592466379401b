//! Tolerances, in one place, of two kinds that are never confused.
//!
//! **Numerical tolerances** ([`Tolerances`]) decide floating-point ties: are two points the same,
//! two angles equal, two triangles of the hull as drawn coplanar. They are far below anything a
//! real part or device can tell apart.
//!
//! **Physical tolerances** ([`PhysicalTolerances`]) say what a real part may differ from its mesh
//! by: its surface may lie anywhere within [`PhysicalTolerances::part`] of the mesh's, its centre
//! of mass anywhere within [`PhysicalTolerances::com`] of the computed one. The mechanics are
//! taken at these tolerances ([`crate::hull::mechanics_hull`] merges faces that are one face
//! within them, [`crate::pose`] calls a pose stable only when it survives them), and every
//! document says which were used. The device's own accuracy is a property of the device
//! ([`crate::device::Device`]).
//!
//! # Numerical tolerances
//!
//! Every geometric decision that could be swung by floating-point noise (are two points the same,
//! are two hull triangles coplanar, does the centre of mass project onto an edge, are two angles
//! equal) is taken against a field of [`Tolerances`]. Lengths are **relative to the part's size**
//! (the diagonal of its axis-aligned bounding box), so a part in millimetres and the same part in
//! metres give the same answers; angles are absolute, in radians; `coverage` is a probability (a
//! share of the sphere of orientations).
//!
//! A value that falls inside a tolerance band is never silently rounded to one side: callers report
//! it as a tie or as *marginal* (see [`crate::pose`], [`crate::planar`]).

use serde::{Deserialize, Serialize};

/// Tolerances used throughout the analysis. Build with [`Tolerances::default`] and adjust fields.
///
/// | field | default | meaning |
/// |---|---|---|
/// | `weld` | 1e-7 | vertices closer than `weld × diagonal` are one vertex (f32 STL seams) |
/// | `coplanar_distance` | 1e-6 | a hull triangle joins a face when its vertices lie within this × diagonal of the face plane |
/// | `coplanar_angle` | 1e-4 rad (0.0057°) | …and its normal is within this angle of the face normal |
/// | `collinear_distance` | 1e-7 | a polygon vertex closer than this × diagonal to the line of its neighbours is dropped |
/// | `marginal` | 1e-6 | the projected centre of mass closer than this × diagonal to an edge is *marginal* |
/// | `angle` | 1e-7 rad | two angles closer than this are a tie |
/// | `coverage` | 1e-9 | the pose estimators' shares may miss (or cover twice) this share of the sphere of orientations before it is an error |
///
/// `coverage` bounds rounding, not physics: the shares of [`crate::pose`]'s estimators tile the
/// sphere of down directions exactly, and their sum is off by at most 2.4e-14 on all 393 real
/// meshes of the test set; a probability of 1e-9 is far below anything a drop experiment can
/// resolve (hundreds of drops resolve about 1e-2) and far above that rounding, so a larger defect is
/// a broken tiling, reported as [`crate::pose::ProbabilityError::Uncovered`] rather than
/// normalised away.
///
/// The coplanarity defaults are strict on purpose: a 256-segment cylinder (facets 1.4° apart) keeps
/// all its side faces, and the reconstructed lattice hexahedron (one face warped by 0.99°) shows its
/// warped face as two faces unless the user loosens `coplanar_*`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Vertex welding distance, relative to the bounding-box diagonal.
    pub weld: f64,
    /// Plane distance for merging hull triangles into one face, relative to the diagonal.
    pub coplanar_distance: f64,
    /// Normal deviation for merging hull triangles into one face, radians.
    pub coplanar_angle: f64,
    /// Distance below which a face-boundary vertex counts as collinear, relative to the diagonal.
    pub collinear_distance: f64,
    /// Band around a face edge in which the projected centre of mass is marginal, relative to the diagonal.
    pub marginal: f64,
    /// Angles closer than this (radians) are reported as ties.
    pub angle: f64,
    /// Share of the sphere of orientations by which the pose estimators' shares may fail to add up
    /// to 1 (rounding) before they are reported as uncovered; a probability.
    pub coverage: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            weld: 1e-7,
            coplanar_distance: 1e-6,
            coplanar_angle: 1e-4,
            collinear_distance: 1e-7,
            marginal: 1e-6,
            angle: 1e-7,
            coverage: 1e-9,
        }
    }
}

impl Tolerances {
    /// Checks that every field is finite and non-negative.
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("weld", self.weld),
            ("coplanar_distance", self.coplanar_distance),
            ("coplanar_angle", self.coplanar_angle),
            ("collinear_distance", self.collinear_distance),
            ("marginal", self.marginal),
            ("angle", self.angle),
            ("coverage", self.coverage),
        ];
        for (name, v) in fields {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("tolerance {name} must be finite and >= 0, got {v}"));
            }
        }
        Ok(())
    }
}

/// A length given relative to the part's size (the diagonal of its bounding box) or in the part's
/// own units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "value", rename_all = "snake_case")]
pub enum Length {
    /// This multiple of the part's bounding-box diagonal.
    Relative(f64),
    /// This length in the part's units.
    Absolute(f64),
}

impl Length {
    /// The length in the part's units, for a part of bounding-box diagonal `diagonal`.
    pub fn resolve(&self, diagonal: f64) -> f64 {
        match *self {
            Length::Relative(r) => r * diagonal,
            Length::Absolute(a) => a,
        }
    }

    fn value(&self) -> f64 {
        match *self {
            Length::Relative(v) | Length::Absolute(v) => v,
        }
    }
}

/// What a real part may differ from its mesh by (module doc). Defaults: both 1e-3 of the part's
/// diagonal.
///
/// | field | default | meaning |
/// |---|---|---|
/// | `part` | 1e-3 × diagonal | the real surface lies within this distance of the mesh's (a manufacturing or scanning tolerance); faces that are one face within it are one face, and a pose that a surface within it could lose is not stable |
/// | `com` | 1e-3 × diagonal | the real centre of mass lies within this distance of the computed one (density variation; a surface moved by the part tolerance moves a uniform part's centre of mass by about as much) |
///
/// Zero for both is the mesh as drawn, at numerical tolerance only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicalTolerances {
    /// Geometric tolerance of the part's surface.
    pub part: Length,
    /// Uncertainty of the centre of mass (radius of the ball it lies in).
    pub com: Length,
}

/// The default part tolerance, relative to the diagonal.
pub const DEFAULT_PART_TOLERANCE: f64 = 1e-3;
/// The default centre-of-mass uncertainty, relative to the diagonal.
pub const DEFAULT_COM_UNCERTAINTY: f64 = 1e-3;

impl Default for PhysicalTolerances {
    fn default() -> Self {
        PhysicalTolerances {
            part: Length::Relative(DEFAULT_PART_TOLERANCE),
            com: Length::Relative(DEFAULT_COM_UNCERTAINTY),
        }
    }
}

impl PhysicalTolerances {
    /// The mesh as drawn: no physical tolerance.
    pub fn exact() -> Self {
        PhysicalTolerances {
            part: Length::Relative(0.0),
            com: Length::Relative(0.0),
        }
    }

    /// Checks that both lengths are finite and non-negative, and relative ones below 0.1 (a
    /// tenth of the part's size is no longer a tolerance).
    pub fn validate(&self) -> Result<(), String> {
        for (name, l) in [("part tolerance", self.part), ("com uncertainty", self.com)] {
            let v = l.value();
            if !v.is_finite() || v < 0.0 {
                return Err(format!("{name} must be finite and >= 0, got {v}"));
            }
            if matches!(l, Length::Relative(_)) && v > 0.1 {
                return Err(format!(
                    "{name} {v} of the diagonal is above 0.1: that is not a tolerance"
                ));
            }
        }
        Ok(())
    }

    /// Both tolerances in the part's units, for a part of bounding-box diagonal `diagonal`.
    pub fn resolve(&self, diagonal: f64) -> PartTolerance {
        PartTolerance {
            surface: self.part.resolve(diagonal),
            com: self.com.resolve(diagonal),
        }
    }
}

/// [`PhysicalTolerances`] of one part, in its units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PartTolerance {
    /// The surface may lie this far from the mesh's.
    pub surface: f64,
    /// The centre of mass may lie this far from the computed one.
    pub com: f64,
}

impl PartTolerance {
    /// The mesh as drawn.
    pub fn exact() -> Self {
        PartTolerance::default()
    }

    /// How far the part's support function (the height of its centre of mass over the table, for
    /// any down direction) may be from the mesh's: a surface within `surface` of the mesh has a
    /// support function within `surface` of it, and a centre of mass moved by `com` changes it
    /// by at most `com`.
    pub fn height(&self) -> f64 {
        self.surface + self.com
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn physical_tolerances_resolve_and_validate() {
        let t = PhysicalTolerances::default().resolve(10.0);
        assert!((t.surface - 1e-2).abs() < 1e-15 && (t.com - 1e-2).abs() < 1e-15);
        let abs = PhysicalTolerances {
            part: Length::Absolute(0.05),
            ..PhysicalTolerances::default()
        };
        assert_eq!(abs.resolve(1000.0).surface, 0.05);
        assert!(PhysicalTolerances {
            part: Length::Relative(0.5),
            ..PhysicalTolerances::default()
        }
        .validate()
        .is_err());
        assert!(PhysicalTolerances {
            com: Length::Absolute(f64::NAN),
            ..PhysicalTolerances::default()
        }
        .validate()
        .is_err());
    }

    #[test]
    fn every_field_is_validated() {
        assert!(Tolerances::default().validate().is_ok());
        let bad = Tolerances {
            coverage: -1e-9,
            ..Tolerances::default()
        };
        assert!(bad.validate().unwrap_err().contains("coverage"));
        let bad = Tolerances {
            coverage: f64::NAN,
            ..Tolerances::default()
        };
        assert!(bad.validate().is_err());
    }
}
