//! A part's findings: the verdicts and numbers of its analysis that a batch counts, lists and
//! tabulates (the summary, the CSV, the library report), typed.
//!
//! They are taken from the typed [`Analysis`] by field access when the part is analysed
//! ([`Findings::of`]), so that a renamed or retyped field of the analysis is a compile error
//! here, and carried in the row beside the document (`findings`, `docs/schema.md`), so that rows
//! read back from a file (resume, `merge`, `report`) give the same typed values through the same
//! derive. Nothing in the batch reads the analysis document by name.

use serde::{Deserialize, Serialize};

use crate::analysis::Analysis;
use crate::plan::{Goal, PlanStatus, Setting, StepKind};
use crate::simulation::FailureKind;

/// What a batch reports about one analysed part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Findings {
    /// The number of stable (and marginal) resting faces (`stable_poses`).
    pub stable_poses: usize,
    /// The hull's bounding-box diagonal, part units (`hull.diagonal`).
    pub diagonal: f64,
    /// The paper's Lemma (null when a face's push function failed).
    pub lemma: Option<LemmaFindings>,
    /// Whether the paper's Theorem holds (`theorem.holds`; null without the Theorem).
    pub theorem: Option<bool>,
    /// The shortest plan (null when the planner could not model the part).
    pub plan: Option<PlanFindings>,
    /// The verdict stability (null when not checked).
    pub stability: Option<StabilityFindings>,
    /// The shortest plan at each accuracy (`--pareto`; absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pareto: Option<Vec<AccuracyFindings>>,
    /// What each nearby device does (`--nearby`; absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nearby: Option<Vec<NearbyFindings>>,
    /// The plan executed in the simulator (`--simulate N`; absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SimulationFindings>,
}

/// The Lemma's two conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LemmaFindings {
    /// Condition a): a unique minimum φ_c on every face.
    pub condition_a: bool,
    /// Condition b): a unique minimum φ_a on every face.
    pub condition_b: bool,
}

impl LemmaFindings {
    /// The Lemma holds when either condition does.
    pub fn holds(&self) -> bool {
        self.condition_a || self.condition_b
    }
}

/// The shortest plan (`plan`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFindings {
    /// How the search ended.
    pub status: PlanStatus,
    /// Unique, or unique up to symmetry.
    pub goal: Goal,
    /// Whether the replay confirmed the plan.
    pub verified: bool,
    /// Whether no plan costs less.
    pub shortest: bool,
    /// Steps, initial push included (null unless found).
    pub length: Option<usize>,
    /// Length of the paper's strategy (null where it has none).
    pub paper_length: Option<usize>,
    /// Number of stable faces the planner starts from.
    pub stable_faces: usize,
    /// The kind of each step, initial push first.
    pub steps: Vec<StepKind>,
    /// For a found plan: the smallest lift friction of its pushes (`plan.lift.friction`; null
    /// when no push of the plan can lift the part).
    pub lift_friction: Option<f64>,
    /// When the initial push lifts the part: the least lift friction over the initial states
    /// (`plan.initial_lift.friction`).
    pub initial_lift_friction: Option<f64>,
    /// The joint margin of the jaw angle, degrees (`plan.margin.angle_deg`).
    pub margin_angle_deg: Option<f64>,
    /// The joint centre-of-mass margin, part units (`plan.margin.com`).
    pub margin_com: Option<f64>,
    /// For a part without a plan: its partial plan (`plan.without_plan.partial`).
    pub partial: Option<PartialFindings>,
    /// For a found plan: how many of its pushes (over every start) end otherwise for the
    /// device's jaw than for the model (`plan.jaw_contact.disagree`; null without a found plan,
    /// and in rows written before it existed).
    #[serde(default)]
    pub jaw_contact_disagree: Option<usize>,
    /// For a found plan: the least kick speed of the faces its pushes meet (`plan.kick.speed`;
    /// null without a found plan, and in rows written before it existed).
    #[serde(default)]
    pub kick_speed: Option<f64>,
    /// For a found plan: whether the device's jaw is faster than that (`plan.kick.exceeded`).
    #[serde(default)]
    pub kick_exceeded: Option<bool>,
    /// For a found plan: whether that verdict flips inside the part's physical tolerances
    /// (`plan.kick.fragile`; null in rows written before it existed).
    #[serde(default)]
    pub kick_fragile: Option<bool>,
    /// For a found plan: the jaw width, in part diagonals, its pushes and squeezes need to reach
    /// every point the model touches (`plan.jaw_reach.needed`; null without a found plan, and in
    /// rows written before it existed).
    #[serde(default)]
    pub jaw_reach_needed: Option<f64>,
    /// For a found plan: whether the device's jaw is narrower than that (`plan.jaw_reach.narrow`).
    #[serde(default)]
    pub jaw_narrow: Option<bool>,
    /// For a found plan: whether that verdict flips inside the part's physical tolerances
    /// (`plan.jaw_reach.fragile`).
    #[serde(default)]
    pub jaw_reach_fragile: Option<bool>,
}

/// The partial plan of a part without a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartialFindings {
    /// Number of final poses.
    pub k: usize,
    /// Whether no plan ends in fewer.
    pub fewest: bool,
    /// Whether the replay confirmed it.
    pub verified: bool,
}

/// The verdict stability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StabilityFindings {
    /// Some perturbed copy's verdict disagrees with the part's.
    pub fragile: bool,
    /// Perturbed copies analysed.
    pub copies: usize,
}

/// The shortest plan at one accuracy (`pareto[]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AccuracyFindings {
    /// Jaw and tilt accuracy, degrees.
    pub accuracy_deg: f64,
    /// How the search ended there.
    pub status: PlanStatus,
    /// Whether the replay confirmed the plan.
    pub verified: bool,
}

impl AccuracyFindings {
    /// A verified plan at this accuracy (either goal).
    pub fn oriented(&self) -> bool {
        self.status == PlanStatus::Found && self.verified
    }
}

/// One nearby device (`nearby[]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NearbyFindings {
    /// The setting changed.
    pub setting: Setting,
    /// Whether the change orients the part (a verified plan).
    pub orients: bool,
}

/// The simulated plan (`simulation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationFindings {
    /// Trials run.
    pub trials: usize,
    /// The share of trials ending in the plan's final pose.
    pub success: f64,
    /// Failed trials by cause, most frequent first.
    pub failures: Vec<(FailureKind, usize)>,
    /// Per step: the trials whose first divergence from the quasi-static prediction is there.
    pub diverged_at_step: Vec<usize>,
    /// The trials a push toppled, against the impact rule (`simulation.push_topples`; none in
    /// rows written before it existed).
    #[serde(default)]
    pub push_topples: PushToppleCounts,
    /// The largest drift of the part along the jaw over the trials, diagonals
    /// (`simulation.drift.max`; null in rows written before it existed).
    #[serde(default)]
    pub drift_max: Option<f64>,
}

/// Trials a push toppled in the simulator, against the impact rule ([`crate::impact`]): a row's
/// (`simulation.push_topples` without its faces) and, summed, a batch's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PushToppleCounts {
    /// Trials a push toppled.
    pub trials: usize,
    /// Of those, the trials whose push began on a face whose kick speed is below the jaw's
    /// speed.
    pub kick_exceeded: usize,
}

impl PushToppleCounts {
    /// Adds `other`'s trials to these.
    pub fn add(&mut self, other: &PushToppleCounts) {
        self.trials += other.trials;
        self.kick_exceeded += other.kick_exceeded;
    }
}

impl Findings {
    /// The findings of `analysis`.
    pub fn of(analysis: &Analysis) -> Findings {
        Findings {
            stable_poses: analysis.stable_poses.len(),
            diagonal: analysis.hull.diagonal,
            lemma: analysis.lemma.as_ref().map(|l| LemmaFindings {
                condition_a: l.condition_a,
                condition_b: l.condition_b,
            }),
            theorem: analysis.theorem.as_ref().map(|t| t.holds),
            plan: analysis.plan.as_ref().map(|p| {
                let r = &p.result;
                let margin = p.margin.as_ref().and_then(|m| m.computed());
                let partial = r.without_plan.as_ref().and_then(|w| w.partial.as_ref());
                PlanFindings {
                    status: r.status,
                    goal: r.goal,
                    verified: r.verified,
                    shortest: r.shortest,
                    length: r.length,
                    paper_length: r.paper_length,
                    stable_faces: r.stable_faces,
                    steps: r.steps.iter().map(|s| s.action).collect(),
                    lift_friction: p.lift.map(|l| l.friction),
                    initial_lift_friction: r.initial_lift.map(|l| l.friction),
                    margin_angle_deg: margin.and_then(|m| m.margin.angle_deg),
                    margin_com: margin.and_then(|m| m.margin.com),
                    partial: partial.map(|p| PartialFindings {
                        k: p.k,
                        fewest: p.fewest,
                        verified: p.verified,
                    }),
                    jaw_contact_disagree: p.jaw_contact.map(|c| c.disagree),
                    kick_speed: p.kick.map(|k| k.speed),
                    kick_exceeded: p.kick.map(|k| k.exceeded),
                    kick_fragile: p.kick.map(|k| k.fragile),
                    jaw_reach_needed: p.jaw_reach.map(|r| r.needed),
                    jaw_narrow: p.jaw_reach.map(|r| r.narrow),
                    jaw_reach_fragile: p.jaw_reach.map(|r| r.fragile),
                }
            }),
            stability: analysis.stability.as_ref().map(|s| StabilityFindings {
                fragile: s.fragile,
                copies: s.copies,
            }),
            pareto: analysis.pareto.as_ref().map(|points| {
                points
                    .iter()
                    .map(|a| AccuracyFindings {
                        accuracy_deg: a.accuracy_deg,
                        status: a.status,
                        verified: a.verified,
                    })
                    .collect()
            }),
            nearby: analysis.nearby.as_ref().map(|devices| {
                devices
                    .iter()
                    .map(|d| NearbyFindings {
                        setting: d.change.setting(),
                        orients: d.orients(),
                    })
                    .collect()
            }),
            simulation: analysis.simulation.as_ref().map(|s| SimulationFindings {
                trials: s.trials,
                success: s.success.share,
                failures: s.failures.clone(),
                diverged_at_step: s.diverged_at_step.clone(),
                push_topples: PushToppleCounts {
                    trials: s.push_topples.trials,
                    kick_exceeded: s.push_topples.kick_exceeded,
                },
                drift_max: Some(s.drift.max),
            }),
        }
    }
}
