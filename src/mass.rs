//! Mass properties of a closed triangle mesh of uniform density.
//!
//! Volume, centre of mass and inertia tensor are exact polynomial integrals over the solid, computed
//! by splitting it into signed tetrahedra from a reference point (the divergence theorem; Mirtich,
//! "Fast and accurate computation of polyhedral mass properties", J. Graphics Tools 1(2), 1996, gives
//! the same integrals by projection). The inertia tensor is taken about the centre of mass, for unit
//! density (multiply by the density for physical units); the principal moments and axes are the
//! symmetric eigendecomposition of that tensor (nalgebra's `SymmetricEigen`).
//!
//! A user-given centre of mass (`--com`, parts with inserts or non-uniform density) overrides the
//! computed one: [`MassProperties::with_center_of_mass`] moves the inertia by the parallel-axis
//! theorem so that the tensor stays consistent with the COM it is reported about.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use serde::Serialize;
use thiserror::Error;

/// Volume, centre of mass and inertia of a solid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassProperties {
    /// Enclosed volume (cubic part units).
    pub volume: f64,
    /// Centre of mass in the part frame.
    pub center_of_mass: Point3<f64>,
    /// Whether `center_of_mass` was given by the user rather than computed.
    pub com_overridden: bool,
    /// Inertia tensor about `center_of_mass`, unit density.
    pub inertia: Matrix3<f64>,
    /// Principal moments, ascending.
    pub principal_moments: Vector3<f64>,
    /// Principal axes as columns, matching `principal_moments`.
    pub principal_axes: Matrix3<f64>,
}

/// Why mass properties could not be computed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum MassError {
    /// The mesh encloses no positive volume (open, inverted or degenerate). Validate the mesh first.
    #[error("mesh volume {volume:.6e} is not positive")]
    NonPositiveVolume {
        /// The signed volume found.
        volume: f64,
    },
    /// A user-given centre of mass has a NaN or infinite coordinate.
    #[error("centre of mass ({x}, {y}, {z}) is not finite")]
    NonFiniteCom {
        /// x
        x: f64,
        /// y
        y: f64,
        /// z
        z: f64,
    },
}

/// Computes the mass properties of the closed, outward-oriented mesh `(vertices, triangles)`.
///
/// # Complexity
/// O(t) in the number of triangles.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::mass::mass_properties;
/// // Unit right tetrahedron: volume 1/6, centroid (1/4, 1/4, 1/4).
/// let v = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0), Point3::new(0.0, 0.0, 1.0)];
/// let t = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
/// let m = mass_properties(&v, &t).unwrap();
/// assert!((m.volume - 1.0 / 6.0).abs() < 1e-15);
/// assert!((m.center_of_mass - Point3::new(0.25, 0.25, 0.25)).norm() < 1e-15);
/// ```
pub fn mass_properties(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> Result<MassProperties, MassError> {
    // Integrate about a point near the part so large coordinates do not cancel catastrophically.
    let origin = vertices
        .first()
        .map(|p| p.coords)
        .unwrap_or_else(Vector3::zeros);
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    // Second moments ∫ x_i x_j dV about `origin`.
    let mut second = Matrix3::zeros();
    for t in triangles {
        let a = vertices[t[0] as usize].coords - origin;
        let b = vertices[t[1] as usize].coords - origin;
        let c = vertices[t[2] as usize].coords - origin;
        let v6 = a.dot(&b.cross(&c));
        volume += v6 / 6.0;
        first += (a + b + c) * (v6 / 24.0);
        // ∫ x xᵀ over the tetrahedron (0, a, b, c) = V/20 · (Σ p pᵀ + (Σ p)(Σ p)ᵀ).
        let s = a + b + c;
        second += (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose())
            * (v6 / 120.0);
    }
    // NaN volume (non-finite input) is rejected with the rest.
    if volume.is_nan() || volume <= 0.0 {
        return Err(MassError::NonPositiveVolume { volume });
    }
    let com_local = first / volume;
    // Shift the second moment to the centre of mass, then I = tr(S)·1 − S.
    let s_com = second - com_local * com_local.transpose() * volume;
    let inertia = Matrix3::identity() * s_com.trace() - s_com;
    let (principal_moments, principal_axes) = principal(&inertia);
    Ok(MassProperties {
        volume,
        center_of_mass: Point3::from(com_local + origin),
        com_overridden: false,
        inertia,
        principal_moments,
        principal_axes,
    })
}

impl MassProperties {
    /// The same solid with its centre of mass moved to `com` (a part with inserts): the inertia is
    /// re-expressed about the new point by the parallel-axis theorem.
    pub fn with_center_of_mass(&self, com: Point3<f64>) -> Result<MassProperties, MassError> {
        if !com.coords.iter().all(|c| c.is_finite()) {
            return Err(MassError::NonFiniteCom {
                x: com.x,
                y: com.y,
                z: com.z,
            });
        }
        let d = com - self.center_of_mass;
        let shift = (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * self.volume;
        let inertia = self.inertia + shift;
        let (principal_moments, principal_axes) = principal(&inertia);
        Ok(MassProperties {
            center_of_mass: com,
            com_overridden: true,
            inertia,
            principal_moments,
            principal_axes,
            ..self.clone()
        })
    }
}

fn principal(inertia: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let eig = SymmetricEigen::new(*inertia);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let moments = Vector3::new(
        eig.eigenvalues[idx[0]],
        eig.eigenvalues[idx[1]],
        eig.eigenvalues[idx[2]],
    );
    let axes = Matrix3::from_columns(&[
        eig.eigenvectors.column(idx[0]).into_owned(),
        eig.eigenvectors.column(idx[1]).into_owned(),
        eig.eigenvectors.column(idx[2]).into_owned(),
    ]);
    (moments, axes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box [0,a]×[0,b]×[0,c] as 12 outward triangles.
    fn box_mesh(a: f64, b: f64, c: f64) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let v = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(a, 0.0, 0.0),
            Point3::new(a, b, 0.0),
            Point3::new(0.0, b, 0.0),
            Point3::new(0.0, 0.0, c),
            Point3::new(a, 0.0, c),
            Point3::new(a, b, c),
            Point3::new(0.0, b, c),
        ];
        let quads = [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (v, t)
    }

    #[test]
    fn box_inertia_matches_closed_form() {
        let (a, b, c) = (1.0, 2.0, 3.0);
        let (v, t) = box_mesh(a, b, c);
        let m = mass_properties(&v, &t).unwrap();
        let vol = a * b * c;
        assert!((m.volume - vol).abs() < 1e-12);
        assert!((m.center_of_mass - Point3::new(0.5, 1.0, 1.5)).norm() < 1e-12);
        // I_xx = m (b² + c²)/12 etc.
        let want = [
            vol * (b * b + c * c) / 12.0,
            vol * (a * a + c * c) / 12.0,
            vol * (a * a + b * b) / 12.0,
        ];
        for (i, w) in want.iter().enumerate() {
            assert!((m.inertia[(i, i)] - w).abs() < 1e-12);
            for j in 0..3 {
                if i != j {
                    assert!(m.inertia[(i, j)].abs() < 1e-12);
                }
            }
        }
        let mut sorted = want;
        sorted.sort_by(f64::total_cmp);
        for (i, w) in sorted.iter().enumerate() {
            assert!((m.principal_moments[i] - w).abs() < 1e-12);
        }
    }

    #[test]
    fn translation_does_not_change_inertia_about_com() {
        let (mut v, t) = box_mesh(1.0, 2.0, 3.0);
        let m0 = mass_properties(&v, &t).unwrap();
        for p in &mut v {
            p.coords += Vector3::new(1e4, -3e3, 7e2);
        }
        let m1 = mass_properties(&v, &t).unwrap();
        assert!((m0.inertia - m1.inertia).norm() < 1e-9);
        assert!(
            (m1.center_of_mass.coords - m0.center_of_mass.coords - Vector3::new(1e4, -3e3, 7e2))
                .norm()
                < 1e-9
        );
    }

    #[test]
    fn matches_parry_from_trimesh() {
        let (v, t) = box_mesh(1.5, 0.7, 2.25);
        let m = mass_properties(&v, &t).unwrap();
        let pv: Vec<_> = v
            .iter()
            .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
            .collect();
        let mp = parry3d_f64::mass_properties::MassProperties::from_trimesh(1.0, &pv, &t);
        assert!((1.0 / mp.inv_mass - m.volume).abs() < 1e-9);
        let c = mp.local_com;
        assert!((Vector3::new(c.x, c.y, c.z) - m.center_of_mass.coords).norm() < 1e-9);
        let mut pm = [
            mp.principal_inertia().x,
            mp.principal_inertia().y,
            mp.principal_inertia().z,
        ];
        pm.sort_by(f64::total_cmp);
        for i in 0..3 {
            assert!((pm[i] - m.principal_moments[i]).abs() < 1e-9 * pm[2]);
        }
    }

    #[test]
    fn com_override_uses_parallel_axis() {
        let (v, t) = box_mesh(1.0, 1.0, 1.0);
        let m = mass_properties(&v, &t).unwrap();
        let moved = m.with_center_of_mass(Point3::new(0.5, 0.5, 1.5)).unwrap();
        // About a point 1 above the centroid: I_xx gains V·1².
        assert!((moved.inertia[(0, 0)] - (m.inertia[(0, 0)] + 1.0)).abs() < 1e-12);
        assert!((moved.inertia[(2, 2)] - m.inertia[(2, 2)]).abs() < 1e-12);
        assert!(moved.com_overridden);
        assert!(m
            .with_center_of_mass(Point3::new(f64::NAN, 0.0, 0.0))
            .is_err());
    }

    #[test]
    fn inverted_mesh_is_rejected() {
        let (v, mut t) = box_mesh(1.0, 1.0, 1.0);
        for tri in &mut t {
            tri.swap(1, 2);
        }
        assert!(matches!(
            mass_properties(&v, &t),
            Err(MassError::NonPositiveVolume { .. })
        ));
    }
}
