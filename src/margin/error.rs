//! The error type of [`crate::margin`].
//!
//! Only inputs the margin computation cannot work with are errors. A plan without margin, a
//! solver that stops early or reports infeasibility are outcomes: [`super::MarginStatus`] values.

use std::path::PathBuf;

use thiserror::Error;

use crate::plan::PlanError;

/// Why robustness margins could not be computed.
#[derive(Debug, Error)]
pub enum MarginError {
    /// An option is out of its documented range. Fix: see [`super::MarginOptions`].
    #[error("invalid margin option {option}: {detail}")]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// The plan's steps are malformed: empty, or not opening with the initial push.
    #[error("invalid plan: {detail}")]
    InvalidPlan {
        /// What is wrong.
        detail: String,
    },
    /// The part cannot be modelled by the planner (no stable face, a face polygon rejected).
    #[error("cannot model the part: {0}")]
    Model(#[from] PlanError),
    /// The solver rejected the problem data before solving (dimension mismatch, bad settings):
    /// a defect of this module, reported with the solver's message.
    #[error("the conic solver rejected the problem: {detail}")]
    Solver {
        /// Clarabel's message.
        detail: String,
    },
    /// The deadline given to [`super::plan_margin_until`] passed before the Monte Carlo check
    /// ended (the check stops at the first draw that finds it passed). Not a defect: the caller
    /// asked for a bounded computation.
    #[error("the deadline passed during the Monte Carlo check")]
    DeadlinePassed,
    /// A failing problem could not be written to `dump_dir`. Fix: check the directory.
    #[error("cannot write the problem dump {path}: {source}")]
    Dump {
        /// The file that could not be written.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}
