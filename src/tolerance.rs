//! Numerical tolerances, in one place.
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

#[cfg(test)]
mod tests {
    use super::*;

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
