//! Cooperative deadlines: a point in time after which a long computation stops at its next
//! checkpoint instead of running to its end.
//!
//! A [`Deadline`] is passed by reference into the stages that can take long ([`crate::analysis`]
//! checks it between stages, gives the plan search at most the time that is left, and the Monte
//! Carlo check of [`crate::margin`] looks at it before every draw). A stage that finds it passed
//! returns [`Expired`], and the analysis reports the [`Stage`] it was in. Loading a part
//! ([`crate::part::Part::load_until`]) checks it after reading the mesh, after the mass
//! properties, between the rounds of a dense mesh's thinning and after each hull; the Gauss-map
//! probabilities ([`crate::pose::gauss_map_probabilities_until`]) check it before each vertex's
//! region. Nothing is checked inside a step that has no checkpoint (parsing one file, one hull,
//! the solid-angle probabilities, one vertex region), so a computation may overrun its deadline by
//! the length of one such step.
//!
//! [`Deadline::none`] never passes and costs one branch per check: the ordinary entry points use
//! it, so their results are those of an unbounded run.

use std::fmt;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A wall-clock limit, or none. Copy it freely: it is an instant, not a timer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Deadline {
    at: Option<Instant>,
}

/// The deadline had passed at a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("the deadline passed")]
pub struct Expired;

impl Deadline {
    /// No limit: never passes.
    pub fn none() -> Self {
        Deadline { at: None }
    }

    /// `limit` from now.
    pub fn after(limit: Duration) -> Self {
        Deadline {
            at: Instant::now().checked_add(limit),
        }
    }

    /// At `instant`.
    pub fn at(instant: Instant) -> Self {
        Deadline { at: Some(instant) }
    }

    /// Whether there is a limit at all.
    pub fn is_bounded(&self) -> bool {
        self.at.is_some()
    }

    /// Whether the deadline has passed.
    pub fn passed(&self) -> bool {
        self.at.is_some_and(|t| Instant::now() >= t)
    }

    /// A checkpoint: `Err(Expired)` once the deadline has passed.
    pub fn check(&self) -> Result<(), Expired> {
        if self.passed() {
            Err(Expired)
        } else {
            Ok(())
        }
    }

    /// Time left (None without a limit; zero once passed).
    pub fn remaining(&self) -> Option<Duration> {
        self.at.map(|t| t.saturating_duration_since(Instant::now()))
    }

    /// `seconds` capped at the time left, for a stage with its own time budget.
    pub fn cap_seconds(&self, seconds: f64) -> f64 {
        match self.remaining() {
            Some(r) => seconds.min(r.as_secs_f64()),
            None => seconds,
        }
    }
}

/// The stages of one part's analysis ([`crate::analysis::analyze_until`]), in the order they run;
/// the stage a deadline stopped is reported in a batch row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Reading the mesh, mass properties, the hull.
    Load,
    /// Stable poses and both probability estimators.
    Poses,
    /// Push and squeeze functions of the stable faces.
    Mechanics,
    /// The paper's Lemma and its verification by simulation.
    Lemma,
    /// The Theorem over the α_T sweep and the paper's plan.
    Theorem,
    /// The shortest-plan search and its verification.
    Plan,
    /// The robustness margins (conic programs).
    Margin,
    /// The Monte Carlo check of the margins.
    MonteCarlo,
    /// Tipping data of every stable face.
    Tipping,
    /// The verdict re-derived on perturbed copies ([`crate::stability`]).
    Stability,
}

impl Stage {
    /// The snake_case name (as in JSON).
    pub fn name(&self) -> &'static str {
        match self {
            Stage::Load => "load",
            Stage::Poses => "poses",
            Stage::Mechanics => "mechanics",
            Stage::Lemma => "lemma",
            Stage::Theorem => "theorem",
            Stage::Plan => "plan",
            Stage::Stability => "stability",
            Stage::Margin => "margin",
            Stage::MonteCarlo => "monte_carlo",
            Stage::Tipping => "tipping",
        }
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An analysis stopped by its deadline, with the stage it was in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("the deadline passed during stage {stage}")]
pub struct Interrupted {
    /// The stage that was running (or about to start) when the deadline was found passed.
    pub stage: Stage,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_never_passes_and_a_past_instant_has() {
        assert!(Deadline::none().check().is_ok());
        assert_eq!(Deadline::none().cap_seconds(10.0), 10.0);
        let past = Deadline::at(Instant::now());
        assert_eq!(past.check(), Err(Expired));
        assert_eq!(past.remaining(), Some(Duration::ZERO));
        assert_eq!(past.cap_seconds(10.0), 0.0);
        let later = Deadline::after(Duration::from_secs(3600));
        assert!(later.check().is_ok() && later.cap_seconds(10.0) == 10.0);
    }
}
