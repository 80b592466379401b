//! Length against accuracy: the shortest plan of a part at each of a series of device
//! accuracies, so that an engineer sees what a better fence or tilter buys (issue "plans a real
//! feeder can execute", item 3).
//!
//! Every command of a plan keeps at least the device's accuracy from every critical value of
//! every state ([`super::model`]), so a plan found at accuracy a is one at every finer accuracy,
//! and the shortest length can only fall as the accuracy gets finer (up to the budget: a search
//! stopped by its budget proves nothing). Each accuracy is one plan search with the jaw and tilt
//! accuracies both set to it, the other device parameters (friction band, tilt range and model,
//! command limits) as given; where no plan exists the report of [`super::partial`] gives the
//! fewest final poses there.

use serde::Serialize;

use super::{
    shortest_or_partial_plan, FinalState, PlanError, PlanOptions, PlanResult, PlanStatus, Step,
    SymmetryGroup,
};
use crate::tip::Tilts;

/// The accuracies of `plan --pareto`, degrees.
pub const ACCURACIES_DEG: [f64; 6] = [0.1, 0.25, 0.5, 1.0, 2.0, 5.0];

/// The shortest plan at one accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyPoint {
    /// The jaw and tilt accuracy, degrees.
    pub accuracy_deg: f64,
    /// How the search ended at this accuracy.
    pub status: PlanStatus,
    /// Steps, initial push included (None unless found).
    pub length: Option<usize>,
    /// Whether the length is proven shortest.
    pub shortest: bool,
    /// A lower bound on the cost after the initial push (None for `not_orientable`).
    pub cost_lower_bound: Option<u64>,
    /// Whether the replay confirmed the plan.
    pub verified: bool,
    /// The plan (empty unless found).
    pub steps: Vec<Step>,
    /// Where it ends.
    #[serde(rename = "final")]
    pub final_state: Option<FinalState>,
    /// Without a plan: the final poses of the partial plan, and whether they are the fewest.
    pub partial_k: Option<usize>,
    /// Whether `partial_k` is proven the fewest.
    pub partial_fewest: Option<bool>,
}

impl AccuracyPoint {
    fn of(accuracy_deg: f64, r: PlanResult) -> Self {
        let partial = r.without_plan.as_ref().and_then(|w| w.partial.as_ref());
        AccuracyPoint {
            accuracy_deg,
            status: r.status,
            length: r.length,
            shortest: r.shortest,
            cost_lower_bound: r.cost_lower_bound,
            verified: r.verified,
            partial_k: partial.map(|p| p.k),
            partial_fewest: partial.map(|p| p.fewest),
            steps: r.steps,
            final_state: r.final_state,
        }
    }
}

/// The shortest plan of the part of `tilts` at each of `accuracies_deg` (degrees, each within the
/// device's accepted range), with `options` otherwise; `group` is the part's symmetry group and
/// `face_probability` the drop probability per hull face (for the partial plans). The tilt
/// functions must be those of `options.device` ([`Tilts::serves`]); accuracy does not enter
/// them, so every accuracy shares them.
pub fn length_against_accuracy(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    accuracies_deg: &[f64],
    face_probability: &dyn Fn() -> Option<Vec<f64>>,
) -> Result<Vec<AccuracyPoint>, PlanError> {
    debug_assert!(
        tilts.serves(&options.device),
        "tilt functions of another device"
    );
    // The probabilities do not depend on the device: computed once, when first needed.
    let once = std::cell::OnceCell::new();
    let probability = || once.get_or_init(face_probability).clone();
    accuracies_deg
        .iter()
        .map(|&a| {
            let mut o = *options;
            o.device.jaw_accuracy = a.to_radians();
            o.device.tilt_accuracy = a.to_radians();
            shortest_or_partial_plan(tilts, group, &o, &probability)
                .map(|r| AccuracyPoint::of(a, r))
        })
        .collect()
}
