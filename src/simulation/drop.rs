//! The dynamic resting-pose distribution: the part dropped onto the table in uniformly random
//! orientations, each trial simulated until it rests (issue "physics in the loop", item 2).
//!
//! The quasi-static estimators of [`crate::pose`] (solid angle, Gauss map) assume a part that
//! descends its potential without momentum. A dropped part bounces and rolls on, so its resting
//! distribution differs; this module measures it, matches every rest to the hull face at the part
//! tolerance it lies on, and compares it with both estimators by total variation.
//!
//! **Uncertainty.** Each face's share carries a 95 % Wilson score interval. The total variation
//! between the measured distribution and an estimator includes sampling noise; its floor, the
//! median total variation between the measured distribution and resamples of the same size drawn
//! from it (a parametric bootstrap), says how much of it is noise.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::Serialize;

use super::{PhysicsSettings, Settled, SimPart, SimulationError, Until, World};
use crate::hull::FaceId;
use crate::pose::PoseProbabilities;
use crate::pose::{Landscape, Rest};

/// How parts are dropped. Lengths relative to the part's diagonal, speeds in diagonals per second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DropSettings {
    /// Trials.
    pub trials: usize,
    /// Seed of the random orientations; trial i draws from stream i of it.
    pub seed: u64,
    /// Height of the part's lowest point above the table at release, diagonals.
    pub height: f64,
    /// Initial downward speed, diagonals per second.
    pub speed: f64,
    /// Initial angular speed about a uniformly random axis, rad/s.
    pub spin: f64,
}

/// Trials of `sensorless drop` by default.
pub const DEFAULT_TRIALS: usize = 1000;

impl Default for DropSettings {
    fn default() -> Self {
        DropSettings {
            trials: DEFAULT_TRIALS,
            seed: 1,
            height: 0.5,
            speed: 0.0,
            spin: 0.0,
        }
    }
}

impl DropSettings {
    /// Rejects settings no drop can be made with.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let bad =
            |what: &str, v: f64| SimulationError::Settings(format!("{what} {v} out of range"));
        if self.trials == 0 {
            return Err(SimulationError::Settings("at least one trial".into()));
        }
        if !(self.height.is_finite() && (0.0..=100.0).contains(&self.height)) {
            return Err(bad("drop height (diagonals, 0 to 100)", self.height));
        }
        if !(self.speed.is_finite() && self.speed >= 0.0) {
            return Err(bad("drop speed", self.speed));
        }
        if !(self.spin.is_finite() && self.spin >= 0.0) {
            return Err(bad("drop spin", self.spin));
        }
        Ok(())
    }
}

/// A rotation drawn uniformly from SO(3): a unit quaternion from four standard normals.
pub fn uniform_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    loop {
        let q = Quaternion::new(
            rng.sample::<f64, _>(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        );
        if q.norm() > 1e-9 {
            return UnitQuaternion::from_quaternion(q);
        }
    }
}

/// The random stream of trial `trial` of a run seeded `seed`.
pub(crate) fn trial_rng(seed: u64, trial: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial as u64);
    rng
}

/// One drop: the part released in a random orientation, simulated until it rests.
pub fn drop_once(
    part: &SimPart,
    physics: &PhysicsSettings,
    drop: &DropSettings,
    trial: usize,
) -> Settled {
    let mut rng = trial_rng(drop.seed, trial);
    let rotation = uniform_rotation(&mut rng);
    let axis = uniform_rotation(&mut rng) * Vector3::z();
    let mut world = World::new(part, physics, rotation, drop.height);
    world.set_velocity(-Vector3::z() * drop.speed, axis * drop.spin);
    world.settle(part, physics, Until::Face)
}

/// Every trial of a drop run, in trial order (in parallel; the order and results do not depend on
/// the thread count).
pub fn drop_trials(part: &SimPart, physics: &PhysicsSettings, drop: &DropSettings) -> Vec<Settled> {
    (0..drop.trials)
        .into_par_iter()
        .map(|t| drop_once(part, physics, drop, t))
        .collect()
}

/// A share with its 95 % Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Share {
    /// Count over trials.
    pub count: usize,
    /// count / trials.
    pub share: f64,
    /// Lower end of the 95 % interval.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Share {
    /// `count` successes in `n` trials.
    pub fn new(count: usize, n: usize) -> Share {
        if n == 0 {
            return Share {
                count,
                share: 0.0,
                low: 0.0,
                high: 1.0,
            };
        }
        let (low, high) = wilson(count, n);
        Share {
            count,
            share: count as f64 / n as f64,
            low,
            high,
        }
    }
}

/// The 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    const Z: f64 = 1.959_963_984_540_054;
    let n = n as f64;
    let p = k as f64 / n;
    let z2 = Z * Z;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = Z / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 (k = n) the lower (upper) end is exactly 0 (1); rounding leaves 1e-19.
    let low = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if k as f64 == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (low, high)
}

/// The measured share of one face.
#[derive(Debug, Clone, Serialize)]
pub struct DynamicFace {
    /// Hull face id (at the part tolerance).
    pub face: FaceId,
    /// Trials at rest on it, over the trials that came to rest.
    pub dynamic: Share,
    /// The quasi-static model's verdict on it: a stable resting face.
    pub stable: bool,
    /// The solid-angle estimator's probability (null when it could not be computed).
    pub solid_angle: Option<f64>,
    /// The Gauss-map estimator's probability.
    pub gauss_map: Option<f64>,
}

/// Total variation between the measured distribution and each estimator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TotalVariation {
    /// To the solid-angle estimator (its undecided share counts as a separate outcome).
    pub solid_angle: Option<f64>,
    /// To the Gauss-map estimator.
    pub gauss_map: Option<f64>,
    /// The sampling-noise floor: median total variation between the measured distribution and
    /// resamples of the same size from it.
    pub noise_floor: f64,
}

/// The dynamic resting-pose distribution of a part.
#[derive(Debug, Clone, Serialize)]
pub struct DropDistribution {
    /// The physics the drops ran with.
    pub physics: PhysicsSettings,
    /// How the part was dropped.
    pub drop: DropSettings,
    /// Trials run.
    pub trials: usize,
    /// Trials that came to rest on a face.
    pub at_rest: usize,
    /// Trials still moving (or not flat on a face) at the time limit, over all trials.
    pub never_at_rest: Share,
    /// Median simulated time to rest, seconds (null when none came to rest).
    pub median_rest_time: Option<f64>,
    /// Every face some trial rested on or an estimator gives a positive probability, by face id.
    pub faces: Vec<DynamicFace>,
    /// Share of the rests on faces the quasi-static model does not call stable (marginal,
    /// shallow or unstable at the part tolerance): where dynamics and the model disagree about
    /// which poses exist.
    pub off_model: Share,
    /// Total variation to the quasi-static estimators.
    pub total_variation: TotalVariation,
}

impl DropDistribution {
    /// The measured probability per hull face (over the trials at rest), indexed by face id.
    pub fn per_face(&self, n_faces: usize) -> Vec<f64> {
        let mut p = vec![0.0; n_faces];
        for f in &self.faces {
            p[f.face.0] = f.dynamic.share;
        }
        p
    }
}

/// Drops the part `drop.trials` times and compares the rests with the quasi-static estimators.
pub fn drop_distribution(
    part: &SimPart,
    land: &Landscape,
    solid_angle: Option<&PoseProbabilities>,
    gauss_map: Option<&PoseProbabilities>,
    physics: &PhysicsSettings,
    drop: &DropSettings,
) -> Result<DropDistribution, SimulationError> {
    physics.validate()?;
    drop.validate()?;
    let settled = drop_trials(part, physics, drop);
    let n_faces = land.hull.faces.len();
    let mut counts = vec![0usize; n_faces];
    let mut times = Vec::new();
    for s in &settled {
        if let Settled::AtRest { face, time } = s {
            counts[face.0] += 1;
            times.push(*time);
        }
    }
    let at_rest = times.len();
    times.sort_by(f64::total_cmp);
    let stable: Vec<bool> = land
        .face_rests()
        .iter()
        .map(|r| matches!(r, Rest::Face { .. }))
        .collect();
    let faces: Vec<DynamicFace> = (0..n_faces)
        .filter(|&f| {
            counts[f] > 0
                || solid_angle.is_some_and(|p| p.per_face[f] > 0.0)
                || gauss_map.is_some_and(|p| p.per_face[f] > 0.0)
        })
        .map(|f| DynamicFace {
            face: FaceId(f),
            dynamic: Share::new(counts[f], at_rest),
            stable: stable[f],
            solid_angle: solid_angle.map(|p| p.per_face[f]),
            gauss_map: gauss_map.map(|p| p.per_face[f]),
        })
        .collect();
    let off = (0..n_faces)
        .filter(|&f| !stable[f])
        .map(|f| counts[f])
        .sum();
    let measured: Vec<f64> = counts
        .iter()
        .map(|&c| c as f64 / at_rest.max(1) as f64)
        .collect();
    let tv = |p: &PoseProbabilities| total_variation(&measured, &p.per_face);
    let total_variation = TotalVariation {
        solid_angle: (at_rest > 0).then(|| solid_angle.map(tv)).flatten(),
        gauss_map: (at_rest > 0).then(|| gauss_map.map(tv)).flatten(),
        noise_floor: noise_floor(&measured, at_rest, drop.seed),
    };
    Ok(DropDistribution {
        physics: *physics,
        drop: *drop,
        trials: settled.len(),
        at_rest,
        never_at_rest: Share::new(settled.len() - at_rest, settled.len()),
        median_rest_time: (!times.is_empty()).then(|| times[times.len() / 2]),
        faces,
        off_model: Share::new(off, at_rest),
        total_variation,
    })
}

/// Total variation between two distributions over the same faces; what `q` leaves unassigned
/// (an estimator's undecided share) is one more outcome, which `p` never takes.
pub fn total_variation(p: &[f64], q: &[f64]) -> f64 {
    let unassigned = (1.0 - q.iter().sum::<f64>()).max(0.0);
    0.5 * (p.iter().zip(q).map(|(a, b)| (a - b).abs()).sum::<f64>() + unassigned)
}

/// Resamples of the noise floor's bootstrap.
const NOISE_RESAMPLES: usize = 200;

/// The median total variation between `p` and the empirical distribution of `n` draws from it.
fn noise_floor(p: &[f64], n: usize, seed: u64) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let mut cumulative = Vec::with_capacity(p.len());
    let mut acc = 0.0;
    for &x in p {
        acc += x;
        cumulative.push(acc);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_655f_666c);
    let mut tvs: Vec<f64> = (0..NOISE_RESAMPLES)
        .map(|_| {
            let mut counts = vec![0usize; p.len()];
            for _ in 0..n {
                let u = rng.random::<f64>() * acc;
                let i = cumulative.partition_point(|&c| c <= u).min(p.len() - 1);
                counts[i] += 1;
            }
            let resampled: Vec<f64> = counts.iter().map(|&c| c as f64 / n as f64).collect();
            0.5 * p
                .iter()
                .zip(&resampled)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>()
        })
        .collect();
    tvs.sort_by(f64::total_cmp);
    tvs[tvs.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_textbook_value() {
        // 50 of 100: 0.4038 to 0.5962 (Wilson 1927; e.g. Newcombe 1998, table I).
        let (lo, hi) = wilson(50, 100);
        assert!(
            (lo - 0.4038).abs() < 1e-4 && (hi - 0.5962).abs() < 1e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(0, 10);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.2775).abs() < 1e-4, "{hi}");
    }

    #[test]
    fn total_variation_counts_the_unassigned_share() {
        assert_eq!(total_variation(&[0.5, 0.5], &[0.5, 0.5]), 0.0);
        assert!((total_variation(&[1.0, 0.0], &[0.4, 0.4]) - 0.6).abs() < 1e-12);
    }
}
