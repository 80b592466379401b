//! Pose probabilities averaged over an uncertain centre of mass.
//!
//! A real part's centre of mass is known only approximately (density variations, inserts, a
//! tessellated model). Following the robustness experiments of Goldberg et al. 1999 ("Part pose
//! statistics: estimators and experiments") the centre of mass is drawn from an isotropic Gaussian
//! about the nominal one, with standard deviation σ × the hull diagonal; each draw is evaluated with
//! one of the exact estimators ([`super::solid_angle`], [`super::gauss_map`]) on the **same hull**
//! (only the centre of mass moves, so face ids are shared) and the per-face probabilities are
//! averaged. Draws that fall outside the hull (or within the marginal band of a face plane) are
//! physically impossible and are redrawn; their count is reported.
//!
//! Determinism: the draws come from `ChaCha8Rng::seed_from_u64(seed)` in a fixed order, before any
//! evaluation; evaluations run in parallel (rayon) but are summed in draw order, so the result is
//! bit-identical for any thread count.
//!
//! # Complexity
//! `samples` evaluations of the chosen estimator.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use super::gauss_map::gauss_map_probabilities;
use super::rolling::Landscape;
use super::solid_angle::solid_angle_probabilities;
use super::{com_strictly_inside, PoseProbabilities, ProbabilityError};

/// Draws allowed per requested sample before giving up with
/// [`ProbabilityError::PerturbationOutside`]: a budget, not a tolerance — at this rate σ is far too
/// large for the part.
pub const MAX_DRAWS_PER_SAMPLE: usize = 20;

/// Which exact estimator to evaluate per draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// [`solid_angle_probabilities`].
    SolidAngle,
    /// [`gauss_map_probabilities`].
    GaussMap,
}

impl Estimator {
    /// Evaluates this estimator on `land`.
    pub fn evaluate(self, land: &Landscape) -> Result<PoseProbabilities, ProbabilityError> {
        match self {
            Estimator::SolidAngle => solid_angle_probabilities(land),
            Estimator::GaussMap => gauss_map_probabilities(land),
        }
    }
}

/// Mean pose probabilities over perturbed centres of mass, with the settings that produced them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerturbedProbabilities {
    /// The average over the samples (`undecided_faces` is the union over samples).
    pub mean: PoseProbabilities,
    /// The estimator evaluated per sample.
    pub estimator: Estimator,
    /// Standard deviation of each centre-of-mass coordinate, relative to the hull diagonal.
    pub sigma: f64,
    /// Number of samples averaged.
    pub samples: usize,
    /// Seed of the `ChaCha8Rng` the draws came from.
    pub seed: u64,
    /// Draws rejected for falling outside the hull.
    pub rejected: usize,
}

/// Checks the settings of [`perturbed`]: σ finite and ≥ 0, at least one sample. Front ends call it
/// to refuse bad settings before any part is read.
pub fn check_perturbation(sigma: f64, samples: usize) -> Result<(), ProbabilityError> {
    if !(sigma.is_finite() && sigma >= 0.0) || samples == 0 {
        return Err(ProbabilityError::InvalidPerturbation { sigma, samples });
    }
    Ok(())
}

/// Averages `estimator` over `samples` centres of mass drawn from N(com, (σ·diagonal)² I).
///
/// # Arguments
/// * `land` — the part and its nominal centre of mass (each draw is `land.with_com`, so faces are
///   classified against the same band).
/// * `estimator` — which exact estimator to evaluate per draw.
/// * `sigma` — standard deviation relative to `hull.diagonal` (0 evaluates the nominal COM).
/// * `samples` — number of accepted draws, ≥ 1.
/// * `seed` — seed of the `ChaCha8Rng`.
///
/// # Returns
/// The mean probabilities and the settings, or an error: invalid settings, a nominal centre of mass
/// not strictly inside the hull, more than `MAX_DRAWS_PER_SAMPLE × samples` draws needed, or an
/// estimator error on some draw.
///
/// # Complexity
/// `samples` estimator evaluations (parallel), O(samples · F) to average.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::{hull::convex_hull, Tolerances};
/// use sensorless::pose::{perturbed, Estimator};
/// use sensorless::pose::Landscape;
/// let mut pts = Vec::new();
/// for x in [0.0, 1.0] { for y in [0.0, 1.0] { for z in [0.0, 1.0] { pts.push(Point3::new(x, y, z)); } } }
/// let tol = Tolerances::default();
/// let cube = convex_hull(&pts, &tol).unwrap();
/// let land = Landscape::new(&cube, Point3::new(0.5, 0.5, 0.5), &tol);
/// let p = perturbed(&land, Estimator::GaussMap, 0.01, 16, 7).unwrap();
/// assert!((p.mean.total() - 1.0).abs() < 1e-9);
/// assert_eq!((p.samples, p.seed), (16, 7));
/// ```
pub fn perturbed(
    land: &Landscape,
    estimator: Estimator,
    sigma: f64,
    samples: usize,
    seed: u64,
) -> Result<PerturbedProbabilities, ProbabilityError> {
    let (hull, com, tol) = (land.hull, land.com, land.tolerances());
    check_perturbation(sigma, samples)?;
    com_strictly_inside(land)?;
    let band = tol.marginal * hull.diagonal;
    let strictly_inside =
        |p: &Point3<f64>| hull.faces.iter().all(|f| hull.depth_below(f.id, p) > band);
    let scale = sigma * hull.diagonal;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut coms = Vec::with_capacity(samples);
    let mut draws = 0;
    while coms.len() < samples {
        if draws >= MAX_DRAWS_PER_SAMPLE * samples {
            return Err(ProbabilityError::PerturbationOutside {
                accepted: coms.len(),
                draws,
            });
        }
        draws += 1;
        let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
        let p: Point3<f64> = com + z * scale;
        if strictly_inside(&p) {
            coms.push(p);
        }
    }
    let results: Vec<PoseProbabilities> = coms
        .par_iter()
        .map(|&c| estimator.evaluate(&land.with_com(c)))
        .collect::<Result<_, _>>()?;
    let n = samples as f64;
    let mut mean = PoseProbabilities {
        per_face: vec![0.0; hull.faces.len()],
        undecided: 0.0,
        undecided_faces: Vec::new(),
        undecided_outcomes: Vec::new(),
        uncovered: 0.0,
    };
    for r in &results {
        mean.uncovered += r.uncovered / n;
        for (m, p) in mean.per_face.iter_mut().zip(&r.per_face) {
            *m += p / n;
        }
        for u in &r.undecided_outcomes {
            mean.add_undecided(u.rest, u.probability / n);
        }
        mean.undecided_faces.extend_from_slice(&r.undecided_faces);
    }
    mean.undecided_faces.sort();
    mean.undecided_faces.dedup();
    Ok(PerturbedProbabilities {
        mean,
        estimator,
        sigma,
        samples,
        seed,
        rejected: draws - samples,
    })
}
