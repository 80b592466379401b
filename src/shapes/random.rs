//! Seeded random convex polyhedra: the convex hull of points drawn in an ellipsoid.

use nalgebra::Point3;
use parry3d_f64::math::Vector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{computed_mass_properties, Known, MassSource, Parameters, Shape, ShapesError};

/// Largest semi-axis of the ellipsoid the random points are drawn in (file units, read as mm).
pub const RANDOM_SIZE: f64 = 20.0;

/// Coordinates of random points are multiples of this (2⁻²⁰): at most 25 significant bits for
/// values below 32, so their decimal text is exact (a binary fraction with at most 20 digits after
/// the point), and parsing it back gives the same `f64`.
pub const RANDOM_GRID: f64 = 1.0 / (1u64 << 20) as f64;

/// The convex hull of `n_points` points drawn with `ChaCha8Rng::seed_from_u64(seed)` uniformly in
/// an ellipsoid centred at the origin with semi-axes `RANDOM_SIZE·(1, r_y, r_z)`, `r_y, r_z` drawn
/// uniformly in `[0.4, 1]`, coordinates rounded to [`RANDOM_GRID`].
///
/// The draws use only uniform floats and arithmetic (rejection from the cube, no `libm`), so the
/// points are the same on every platform for a given `rand_chacha`. A point equal to an earlier
/// one after rounding is redrawn. Points strictly inside the hull are dropped, so the shape has
/// at most `n_points` vertices; hull by parry's `try_convex_hull`.
///
/// Known: only volume and centre of mass, **computed** by [`computed_mass_properties`]
/// ([`MassSource::Computed`]); stable faces and symmetry are not claimed.
///
/// # Errors
/// [`ShapesError::InvalidParameter`] for fewer than 4 points; [`ShapesError::Hull`] if parry
/// fails (all points coplanar, which has probability zero here).
pub fn random_convex(seed: u64, n_points: usize) -> Result<Shape, ShapesError> {
    if n_points < 4 {
        return Err(ShapesError::InvalidParameter {
            shape: "random_convex",
            parameter: "n_points",
            value: n_points as f64,
            requirement: "at least 4",
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let semi_axes = [
        RANDOM_SIZE,
        RANDOM_SIZE * rng.random_range(0.4..=1.0),
        RANDOM_SIZE * rng.random_range(0.4..=1.0),
    ];
    let snap = |v: f64| (v / RANDOM_GRID).round() * RANDOM_GRID;
    let mut points: Vec<Vector> = Vec::with_capacity(n_points);
    while points.len() < n_points {
        let u: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        if u.iter().map(|c| c * c).sum::<f64>() > 1.0 {
            continue;
        }
        let p = Vector::new(
            snap(u[0] * semi_axes[0]),
            snap(u[1] * semi_axes[1]),
            snap(u[2] * semi_axes[2]),
        );
        if !points.contains(&p) {
            points.push(p);
        }
    }
    let (hull_points, triangles) =
        parry3d_f64::transformation::try_convex_hull(&points).map_err(|source| {
            ShapesError::Hull {
                seed,
                n_points,
                source,
            }
        })?;
    let vertices: Vec<Point3<f64>> = hull_points
        .iter()
        .map(|p| Point3::new(p.x, p.y, p.z))
        .collect();
    let (volume, center_of_mass) = computed_mass_properties(&vertices, &triangles);
    let known = Known {
        volume,
        center_of_mass,
        mass_source: MassSource::Computed,
        stable_faces: None,
        rotation_group_order: None,
        note: format!(
            "convex hull ({} vertices) of {n_points} points drawn uniformly in the ellipsoid with \
             semi-axes ({}, {}, {}), rounded to multiples of 2^-20; volume and centre of mass \
             COMPUTED by the divergence theorem on this mesh, not derived; no other facts claimed.",
            vertices.len(),
            semi_axes[0],
            semi_axes[1],
            semi_axes[2]
        ),
    };
    Ok(Shape {
        name: format!("random_{seed:03}"),
        parameters: Parameters::default()
            .with_integer("seed", seed)
            .with_integer("n_points", n_points as u64),
        vertices,
        triangles,
        known,
    })
}
