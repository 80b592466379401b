//! The error type of [`crate::plan`].
//!
//! Only inputs the planner cannot work with are errors. "No plan exists" and "the budget ran
//! out" are outcomes: [`super::PlanStatus`] values of a [`super::PlanResult`].

use thiserror::Error;

use crate::planar::PlanarError;

/// Why a plan could not be searched for.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// An option is out of its range. Cause: a bad `PlanOptions` value. Fix: see the option's
    /// documented range.
    #[error("invalid plan option {option}: {detail}")]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// No hull face is a stable resting face (every face is unstable or marginal), so the part
    /// has no state to be oriented into. Cause: a centre of mass on the hull boundary, or
    /// tolerances so loose that every face is marginal. Fix: check the centre of mass.
    #[error("the part has no stable resting face")]
    NoStableFace,
    /// The push function of a stable face could not be built.
    #[error("stable face {face}: {source}")]
    Planar {
        /// Hull face id.
        face: usize,
        /// The planar module's error.
        #[source]
        source: PlanarError,
    },
}
