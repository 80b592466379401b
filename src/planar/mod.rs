//! Planar mechanics of one resting face: push and squeeze functions, the paper's φ angles, its
//! Relative-Orientation Transference Mapping f_r (Eq. 1), its Lemma and Orientation-fixed
//! Strategy (§II.A), and Goldberg's 2D planners (Goldberg 1993, *Orienting polygonal parts
//! without sensors*, Algorithmica 10(3)).
//!
//! Everything here works on a convex polygon given in a face's **table frame**
//! ([`crate::pose::RestingFace`]): seen from above, counter-clockwise, with the projected centre of
//! mass O at the origin. The core functions take `&[Point2<f64>]`, so they serve any convex
//! polygon as well (Goldberg's 2D planner).
//!
//! # Angle conventions (radians, counter-clockwise positive seen from above)
//! * The **jaw angle** ψ is the direction in which the flat jaw *moves* (pushes), measured in the
//!   table frame of the part, i.e. relative to the part. The jaw is the line orthogonal to
//!   (cos ψ, sin ψ) and touches the part at its extreme point in direction −(cos ψ, sin ψ).
//! * Edge k (`polygon[k] → polygon[k+1]`) has outward normal angle ν_k. It **ends flush** with a
//!   jaw pushing at ψ iff its outward normal is −(cos ψ, sin ψ), that is ψ = ν_k + π; we call
//!   ψ_k = ν_k + π the *flush jaw angle* of edge k.
//! * A **relative rotation** α (the paper's P(D(α₀), α)) turns the jaw by α counter-clockwise
//!   about the vertical, relative to its current normal, before the next push. With edge j flush,
//!   the next push happens at jaw angle ψ_j + α: this is f_r (Eq. 1), [`relative_transfer`].
//! * Squeezes are described by the jaw normal θ modulo π ([`squeeze_function`]).
//!
//! # Model assumptions
//! * Quasi-static: inertia is negligible; the part moves only while the jaw pushes it.
//! * The jaw pushes far enough for an edge to end flush with it (the paper's definition of P).
//! * The part stays on its face: pushing never tips it (tipping belongs to `tip`).
//! * Mason's rule: under a normal push by a straight fence the part rotates in the sense that
//!   decreases the distance from O to the jaw, whatever the friction coefficients; it stops at a
//!   local minimum of the radius (support) function. So the outcome is purely geometric.
//!
//! # Ties are data
//! Decisions against [`crate::Tolerances::angle`]: a jaw angle within it of a breakpoint, an edge
//! whose perpendicular foot from O lies within it of a vertex (a *marginal* edge: zero-width
//! basin, the basin boundary on the edge normal), two φ minima within it of each other — are all
//! reported as ties or in `degenerate`, never decided by rounding.
//!
//! Entry points, one private submodule each: [`push_function`] (radius function, push function,
//! f_r), [`squeeze_function`] (diameter function, squeeze function), [`phi_angles`] (φ_cij, φ_aij,
//! face views), [`lemma_with`] (Lemma, Orientation-fixed Strategy, simulation, tables),
//! [`plan_push_2d`] (step functions, symmetry, shortest plans).

mod error;
mod goldberg;
mod lemma;
mod phi;
mod push;
mod squeeze;

pub use error::PlanarError;
pub use goldberg::{
    plan, plan_push_2d, plan_squeeze_2d, simulate_plan, Plan, PlanStatus, StepFunction,
};
pub use lemma::{
    lemma, lemma_with, paper_handedness, render_tables, Condition, FaceAnalysis, FailedCondition,
    FailureKind, FixedEdge, LemmaReport, PoseMechanics, PushReport, SqueezeReport, StrategyReport,
    DEFAULT_SAMPLES,
};
pub use phi::{phi_angles, FaceView, Handedness, MinPhi, PhiAngles};
pub use push::{
    edge_normal, push_function, relative_transfer, Breakpoint, EdgeKind, Hold, PushFunction,
    PushOutcome,
};
pub use squeeze::{squeeze_function, SqueezeFunction, SqueezeOutcome, SqueezeStable};

use std::f64::consts::{PI, TAU};

/// `x` reduced to [0, 2π).
pub(crate) fn wrap_tau(x: f64) -> f64 {
    // The values a push step meets (an angle in [0, 2π) plus one in (−2π, 2π)) are wrapped
    // without `fmod`, to the same bits: rem_euclid returns x itself on [0, 2π), x − 2π (exact
    // there, Sterbenz) on [2π, 4π), and fmod(x) + 2π = x + 2π on (−2π, 0).
    if (0.0..TAU).contains(&x) {
        return x;
    }
    if (TAU..2.0 * TAU).contains(&x) {
        return x - TAU;
    }
    if x > -TAU && x < 0.0 {
        let r = x + TAU;
        return if r >= TAU { 0.0 } else { r };
    }
    let r = x.rem_euclid(TAU);
    // rem_euclid can return TAU itself for tiny negative inputs.
    if r >= TAU {
        0.0
    } else {
        r
    }
}

/// `x` reduced to (−π, π].
pub(crate) fn wrap_pi(x: f64) -> f64 {
    let r = wrap_tau(x);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// `x` reduced to [0, period).
pub(crate) fn wrap_period(x: f64, period: f64) -> f64 {
    let r = x.rem_euclid(period);
    if r >= period {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The definition [`wrap_tau`]'s shortcuts stand for.
    fn wrap_tau_by_fmod(x: f64) -> f64 {
        let r = x.rem_euclid(TAU);
        if r >= TAU {
            0.0
        } else {
            r
        }
    }

    #[test]
    fn wrap_tau_shortcuts_give_the_bits_of_rem_euclid() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let edges = [
            0.0,
            -0.0,
            TAU,
            -TAU,
            2.0 * TAU,
            -2.0 * TAU,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            -1e-300,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        // Each value and its neighbours two ulps either side (in the bits, so across zero too).
        let near = edges.iter().flat_map(|&e: &f64| {
            (-2i64..=2).map(move |d| f64::from_bits(e.to_bits().wrapping_add_signed(d)))
        });
        let random = (0..200_000).map(|_| rng.random_range(-15.0..15.0));
        for x in near.chain(random) {
            let (a, b) = (wrap_tau(x), wrap_tau_by_fmod(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "x = {x:e}: {a:e} vs {b:e}"
            );
        }
    }
}
