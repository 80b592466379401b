//! The summary of a library: counts, fractions and distributions over the rows of a run.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use super::findings::{
    AccuracyFindings, NearbyFindings, PlanFindings, PushToppleCounts, SimulationFindings,
};
use super::row::{Row, Status};
use crate::output::json_name;
use crate::plan::{Goal, PlanStatus, StepKind};

/// A count and its fraction of a stated denominator (`None` when the denominator is 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Count {
    /// How many.
    pub count: usize,
    /// `count / denominator`.
    pub fraction: Option<f64>,
}

impl Count {
    fn of(count: usize, denominator: usize) -> Count {
        Count {
            count,
            fraction: (denominator > 0).then(|| count as f64 / denominator as f64),
        }
    }
}

/// Rows by status; fractions of all parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatusCounts {
    /// Analysed.
    pub ok: Count,
    /// Rejected.
    pub error: Count,
    /// Over the time limit.
    pub timeout: Count,
    /// Panicked.
    pub panic: Count,
}

/// A yes/no property of analysed parts; fractions of the `ok` parts. `unknown` counts parts whose
/// analysis does not carry the property (yet).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdicts {
    /// The property holds.
    pub holds: Count,
    /// It does not.
    pub fails: Count,
    /// Not in the analysis.
    pub unknown: Count,
}

/// Plan outcomes of analysed parts, from `/plan/status` and `/plan/goal` (the values of the plan
/// module's `PlanStatus` and `Goal`); fractions of the `ok` parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanCounts {
    /// Verified plans of either goal (`orientable` + `up_to_symmetry`): the parts the device
    /// orients, in the sense of the sweep's `fraction_orientable`.
    pub oriented: Count,
    /// Status `found` with goal `unique` (or no goal given) and the plan verified by its replay
    /// (`/plan/verified`): a plan brings every start to one pose.
    pub orientable: Count,
    /// Status `found` with goal `unique_up_to_symmetry`, verified: one pose only up to the
    /// part's rotational symmetry.
    pub up_to_symmetry: Count,
    /// Status `found` whose replay did not confirm the plan: counted as neither of the above.
    pub unverified: Count,
    /// Status `not_orientable`: no plan exists in the model.
    pub not_orientable: Count,
    /// Status `no_stable_pose`: the part has no stable face at its tolerance.
    pub no_stable_pose: Count,
    /// Of the `found` plans (either goal), those proven shortest (`/plan/shortest`); the others
    /// merge pairs of states after the search ran out of budget.
    pub proven_shortest: Count,
    /// Status `budget_exhausted`: the search stopped before deciding.
    pub budget_exhausted: Count,
    /// No plan in the analysis.
    pub unknown: Count,
    /// Of the `oriented` parts, those with a push that the jaw's footprint at the numerical
    /// tolerance ends otherwise than the model, which pushes it reduced at the part tolerance
    /// (`/plan/jaw_contact/disagree` > 0).
    pub jaw_contact: Count,
    /// Every status string seen, with its count (also any not named above).
    pub by_status: BTreeMap<String, usize>,
}

/// Parts with a verified plan at one accuracy (`batch --pareto`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccuracyCount {
    /// Jaw and tilt accuracy, degrees.
    pub accuracy_deg: f64,
    /// Parts with a verified plan at it (either goal); a fraction of the `ok` parts.
    pub parts: Count,
}

/// With `batch --nearby`: the parts without a plan that nearby devices orient (`/nearby`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NearbyCounts {
    /// Parts without a verified plan on which nearby devices were tried (rows with a non-empty
    /// `nearby`).
    pub tried: usize,
    /// Of those, the parts some one change orients (a verified plan).
    pub oriented: Count,
    /// Per setting changed (`accuracy`, `max_tilt`, `squeezes`, `table_friction`, `jaw_height`),
    /// the parts a change of it orients, of those on which it was tried.
    pub by_setting: BTreeMap<String, Count>,
}

/// What a resumed batch kept of the output's earlier rows, and why it dropped the others.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ResumeCounts {
    /// Rows kept (their parts were not analysed again).
    pub kept: usize,
    /// Rows of parts not in this run's input (dropped from the output).
    pub not_in_input: usize,
    /// Second rows of one part (dropped).
    pub duplicates: usize,
    /// Rows whose part file changed since (or that carry no content hash): analysed again.
    pub changed: usize,
    /// Rows computed with other options or another version, analysed again (`--recompute`).
    pub recomputed: usize,
}

/// Partial plans of the parts without a plan (`/plan/without_plan/partial`); fractions of the
/// `ok` parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartialCounts {
    /// Parts with a partial plan that its replay confirmed.
    pub verified: Count,
    /// Of those, the ones whose k is the fewest any plan can reach (`fewest`).
    pub fewest: Count,
    /// k (final poses) → parts, over the verified partial plans.
    pub k: BTreeMap<u64, usize>,
}

/// Verdict stability of analysed parts (`/stability/fragile`); fractions of the `ok` parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityCounts {
    /// Every perturbed copy agrees with the part's verdict.
    pub stable: Count,
    /// Some copy disagrees: the verdict flips inside the tolerances.
    pub fragile: Count,
    /// Not checked (no copies, or no plan verdict).
    pub unchecked: Count,
}

/// Quantiles of a sample (linear interpolation between order statistics, "type 7").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    /// Sample size.
    pub n: usize,
    /// Smallest.
    pub min: f64,
    /// 10 %.
    pub p10: f64,
    /// 25 %.
    pub p25: f64,
    /// 50 %.
    pub median: f64,
    /// 75 %.
    pub p75: f64,
    /// 90 %.
    pub p90: f64,
    /// Largest.
    pub max: f64,
}

impl Quantiles {
    /// The quantiles of `values` (non-finite values are left out); `None` for an empty sample.
    pub fn of(values: &[f64]) -> Option<Quantiles> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = p * (v.len() - 1) as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(v.len() - 1);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        Some(Quantiles {
            n: v.len(),
            min: v[0],
            p10: q(0.10),
            p25: q(0.25),
            median: q(0.5),
            p75: q(0.75),
            p90: q(0.90),
            max: v[v.len() - 1],
        })
    }
}

/// Time spent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Sum of the rows' `seconds` (every row, also those already done).
    pub total_seconds: f64,
    /// Median of the rows' `seconds`.
    pub median_seconds: Option<f64>,
    /// Wall-clock seconds of this run (`None` for a merge).
    pub wall_seconds: Option<f64>,
    /// Parts analysed by this run per wall-clock second; for a merge, parts per second of
    /// summed part time (a one-thread rate).
    pub parts_per_second: Option<f64>,
}

/// The plans of a batch run in the simulator (`batch --simulate N`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationCounts {
    /// Parts whose plan was simulated.
    pub parts: usize,
    /// Quantiles of their success rates.
    pub success: Option<Quantiles>,
    /// Parts whose plan succeeded in at least 99 % of its trials, of those simulated.
    pub at_least_99_percent: Count,
    /// Trials run over all those parts.
    pub trials: usize,
    /// Failed trials by cause (`wrong_face`, `toppled_during_push`, …), over all parts.
    pub failures: BTreeMap<String, usize>,
    /// Trials by the kind of step where the simulation first left the quasi-static prediction
    /// (`initial_push`, `push`, `tilt`), over all parts: which of the model's rules the dynamics
    /// disagree with most.
    pub first_divergence: BTreeMap<String, usize>,
    /// Trials a push toppled, over all parts, and of those the trials whose push began on a face
    /// with a kick speed below the jaw's (the impact the plans' kick warns of).
    pub push_topples: PushToppleCounts,
    /// Quantiles of the parts' largest drift along the jaw (`/simulation/drift/max`), diagonals:
    /// a jaw narrower than twice a part's lets it slide off.
    pub drift: Option<Quantiles>,
}

/// The found plans by their lift friction ([`crate::lift`]; `/plan/lift`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LiftCounts {
    /// Found plans none of whose pushes meets a face leaning out over the jaw (they slide the
    /// part on any table), of the found plans that report it.
    pub never_lifts: Count,
    /// Quantiles of the lift friction of the others: on a table with more friction some push of
    /// the plan lifts the part instead of sliding it.
    pub friction: Option<Quantiles>,
    /// Parts without a plan because the initial push lifts them on the device's table
    /// (`/plan/initial_lift`), of the analysed parts.
    pub initial_push_lifts: Count,
    /// Quantiles of the lift friction of those initial pushes: on a table with less friction the
    /// initial push slides the part.
    pub initial_friction: Option<Quantiles>,
}

/// The verified plans by the jaw's impact ([`crate::impact`]; `/plan/kick`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KickCounts {
    /// Verified plans (either goal) whose least kick speed is below the device's jaw speed, so
    /// that the jaw's impact may tip the part over in a push, of the verified plans that report
    /// it.
    pub exceeded: Count,
    /// Verified plans whose verdict flips inside the part's physical tolerances: the jaw is
    /// slower than the least kick speed of the part as drawn, not of every part within them
    /// (`/plan/kick/fragile`), of the same plans.
    pub fragile: Count,
    /// Quantiles of their least kick speeds, scaled diagonals per second.
    pub speed: Option<Quantiles>,
}

/// The verified plans by the jaw's reach ([`crate::reach`]; `/plan/jaw_reach`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JawReachCounts {
    /// Verified plans (either goal) whose pushes or squeezes need a wider jaw than the device's
    /// to reach every point the model touches, of the verified plans that report it.
    pub narrow: Count,
    /// Verified plans whose jaw reaches across the part as drawn but not across every part
    /// within its physical tolerances (`/plan/jaw_reach/fragile`), of the same plans.
    pub fragile: Count,
    /// Quantiles of the widths their jaws need, part diagonals.
    pub needed: Option<Quantiles>,
}

/// The summary of a batch: every row of the output, also those kept from an earlier run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchSummary {
    /// [`crate::analysis::SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Rows.
    pub parts: usize,
    /// Parts analysed by this run.
    pub ran: usize,
    /// Rows kept from an earlier run (resume).
    pub skipped: usize,
    /// Analysed rows without findings (written by a version before rows carried them): their
    /// verdicts count as unknown.
    pub without_findings: usize,
    /// Rows by status.
    pub status: StatusCounts,
    /// Rejected parts by error kind; fractions of all parts.
    pub rejected: BTreeMap<String, Count>,
    /// The paper's Lemma: condition a) or b) (`/lemma/condition_a`, `/lemma/condition_b`).
    pub lemma: Verdicts,
    /// The paper's Theorem (`/theorem/holds`).
    pub theorem: Verdicts,
    /// Plan outcomes.
    pub plan: PlanCounts,
    /// Verdict stability.
    pub stability: StabilityCounts,
    /// Plan length → parts (`/plan/length`).
    pub plan_length: BTreeMap<u64, usize>,
    /// Partial plans of the parts without a plan.
    pub partial: PartialCounts,
    /// What a resumed run kept of the earlier rows and what it dropped (None when it did not
    /// resume, and for a merge).
    pub resume: Option<ResumeCounts>,
    /// With `--pareto`: per accuracy, increasing, the parts with a verified plan there (either
    /// goal; `/pareto`); empty without.
    pub plan_at_accuracy: Vec<AccuracyCount>,
    /// With `--nearby`: what nearby devices do for the parts without a plan; absent without.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearby: Option<NearbyCounts>,
    /// With `--simulate N`: the simulated success rates of the parts' plans
    /// (`/simulation/success/share`); absent without.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SimulationCounts>,
    /// The found plans by their lift friction (`/plan/lift`).
    pub lift: LiftCounts,
    /// The verified plans by the jaw's impact (`/plan/kick`).
    pub kick: KickCounts,
    /// The verified plans by the jaw's reach (`/plan/jaw_reach`).
    pub jaw_reach: JawReachCounts,
    /// Robustness margin in angle, degrees (`/plan/margin/angle_deg`).
    pub margin_angle_deg: Option<Quantiles>,
    /// Robustness margin in centre-of-mass displacement (`/plan/margin/com`).
    pub margin_com: Option<Quantiles>,
    /// The same over each part's hull diagonal (`/plan/margin/com` / `/hull/diagonal`): one
    /// scale for parts drawn in different units.
    pub margin_com_rel: Option<Quantiles>,
    /// Number of stable poses → parts (`/stable_poses`).
    pub stable_poses: BTreeMap<usize, usize>,
    /// Time.
    pub timing: Timing,
}

impl BatchSummary {
    /// The summary of `rows` not produced by a run (e.g. a merge): no wall time.
    pub fn of_rows<'a>(rows: impl IntoIterator<Item = &'a Row>) -> BatchSummary {
        let mut acc = Accumulator::default();
        for r in rows {
            acc.add(r);
        }
        let n = acc.parts;
        acc.finish(n, None)
    }
}

/// Three-valued tally.
#[derive(Debug, Default)]
struct Tally {
    holds: usize,
    fails: usize,
    unknown: usize,
}

impl Tally {
    fn add(&mut self, v: Option<bool>) {
        match v {
            Some(true) => self.holds += 1,
            Some(false) => self.fails += 1,
            None => self.unknown += 1,
        }
    }
    fn verdicts(&self, of: usize) -> Verdicts {
        Verdicts {
            holds: Count::of(self.holds, of),
            fails: Count::of(self.fails, of),
            unknown: Count::of(self.unknown, of),
        }
    }
}

/// Collects the numbers of a summary row by row, without keeping the analyses.
#[derive(Debug, Default)]
pub(super) struct Accumulator {
    parts: usize,
    by_status: BTreeMap<Status, usize>,
    rejected: BTreeMap<String, usize>,
    lemma: Tally,
    theorem: Tally,
    plan_status: BTreeMap<String, usize>,
    found_unique: usize,
    found_up_to_symmetry: usize,
    found_unverified: usize,
    stability: Tally,
    found_shortest: usize,
    plan_unknown: usize,
    plan_length: BTreeMap<u64, usize>,
    partial_fewest: usize,
    partial_k: BTreeMap<u64, usize>,
    /// (accuracy in degrees, parts with a verified plan there), in order of first appearance.
    plan_at_accuracy: Vec<(f64, usize)>,
    /// Rows with a `nearby` list (even empty), those with a non-empty one, those some change
    /// orients, and per setting (tried, orienting).
    nearby_rows: usize,
    nearby_tried: usize,
    nearby_oriented: usize,
    nearby_by_setting: BTreeMap<String, (usize, usize)>,
    simulated: Vec<f64>,
    simulated_trials: usize,
    simulated_drift: Vec<f64>,
    simulated_failures: BTreeMap<String, usize>,
    first_divergence: BTreeMap<String, usize>,
    push_topples: PushToppleCounts,
    lift_friction: Vec<f64>,
    never_lifts: usize,
    initial_lift_friction: Vec<f64>,
    kick_speed: Vec<f64>,
    kick_exceeded: usize,
    kick_fragile: usize,
    jaw_reach_needed: Vec<f64>,
    jaw_narrow: usize,
    jaw_reach_fragile: usize,
    margin_angle: Vec<f64>,
    margin_com: Vec<f64>,
    margin_com_rel: Vec<f64>,
    stable_poses: BTreeMap<usize, usize>,
    seconds: Vec<f64>,
    without_findings: usize,
    jaw_contact: usize,
}

impl Accumulator {
    /// Counts one row's `nearby` list ([`NearbyCounts`]).
    fn add_nearby(&mut self, devices: &[NearbyFindings]) {
        self.nearby_rows += 1;
        if devices.is_empty() {
            return;
        }
        self.nearby_tried += 1;
        let mut seen: BTreeMap<String, bool> = BTreeMap::new();
        for d in devices {
            *seen.entry(json_name(&d.setting)).or_default() |= d.orients;
        }
        if seen.values().any(|&o| o) {
            self.nearby_oriented += 1;
        }
        for (setting, oriented) in seen {
            let e = self.nearby_by_setting.entry(setting).or_default();
            e.0 += 1;
            e.1 += usize::from(oriented);
        }
    }

    /// The trials, failure causes and first divergences of a row's simulated plan; `steps` are
    /// the plan's step kinds.
    fn add_simulation(&mut self, sim: &SimulationFindings, steps: &[StepKind]) {
        self.simulated.push(sim.success);
        self.simulated_trials += sim.trials;
        for &(kind, n) in &sim.failures {
            *self.simulated_failures.entry(json_name(&kind)).or_default() += n;
        }
        self.push_topples.add(&sim.push_topples);
        self.simulated_drift.extend(sim.drift_max);
        for (i, &n) in sim.diverged_at_step.iter().enumerate() {
            if n == 0 {
                continue;
            }
            let kind = match (i, steps.get(i)) {
                (0, _) => "initial_push".to_string(),
                (_, Some(step)) => json_name(step),
                (_, None) => "unknown".to_string(),
            };
            *self.first_divergence.entry(kind).or_default() += n;
        }
    }

    /// Counts a row's plan ([`PlanCounts`], the lift, the lengths and the partial plans).
    fn add_plan(&mut self, plan: &PlanFindings) {
        *self.plan_status.entry(json_name(&plan.status)).or_default() += 1;
        self.initial_lift_friction
            .extend(plan.initial_lift_friction);
        if plan.status == PlanStatus::Found {
            if !plan.verified {
                self.found_unverified += 1;
            } else if plan.goal == Goal::UniqueUpToSymmetry {
                self.found_up_to_symmetry += 1;
            } else {
                self.found_unique += 1;
            }
            if plan.shortest {
                self.found_shortest += 1;
            }
            if plan.verified && plan.jaw_contact_disagree.is_some_and(|n| n > 0) {
                self.jaw_contact += 1;
            }
            if let Some(speed) = plan.kick_speed.filter(|_| plan.verified) {
                self.kick_speed.push(speed);
                self.kick_exceeded += usize::from(plan.kick_exceeded == Some(true));
                self.kick_fragile += usize::from(plan.kick_fragile == Some(true));
            }
            if let Some(needed) = plan.jaw_reach_needed.filter(|_| plan.verified) {
                self.jaw_reach_needed.push(needed);
                self.jaw_narrow += usize::from(plan.jaw_narrow == Some(true));
                self.jaw_reach_fragile += usize::from(plan.jaw_reach_fragile == Some(true));
            }
            match plan.lift_friction {
                None => self.never_lifts += 1,
                Some(mu) => self.lift_friction.push(mu),
            }
        }
        if let Some(n) = plan.length {
            *self.plan_length.entry(n as u64).or_default() += 1;
        }
        if let Some(p) = plan.partial.filter(|p| p.verified) {
            *self.partial_k.entry(p.k as u64).or_default() += 1;
            if p.fewest {
                self.partial_fewest += 1;
            }
        }
    }

    /// Counts the shortest plan at each accuracy of a row's `pareto`.
    fn add_pareto(&mut self, points: &[AccuracyFindings]) {
        for point in points {
            let a = point.accuracy_deg;
            let k = match self.plan_at_accuracy.iter().position(|e| e.0 == a) {
                Some(k) => k,
                None => {
                    self.plan_at_accuracy.push((a, 0));
                    self.plan_at_accuracy.len() - 1
                }
            };
            self.plan_at_accuracy[k].1 += usize::from(point.oriented());
        }
    }

    pub(super) fn add(&mut self, row: &Row) {
        self.parts += 1;
        *self.by_status.entry(row.status).or_default() += 1;
        self.seconds.push(row.seconds);
        if row.status == Status::Error {
            let kind = row.error.as_ref().map_or("unknown", |e| e.kind.as_str());
            *self.rejected.entry(kind.to_string()).or_default() += 1;
        }
        if row.status != Status::Ok {
            return;
        }
        let Some(f) = &row.findings else {
            // A row of an earlier version: every verdict unknown.
            self.without_findings += 1;
            self.lemma.add(None);
            self.theorem.add(None);
            self.plan_unknown += 1;
            self.stability.add(None);
            return;
        };
        self.lemma.add(f.lemma.map(|l| l.holds()));
        self.theorem.add(f.theorem);
        match &f.plan {
            Some(plan) => self.add_plan(plan),
            None => self.plan_unknown += 1,
        }
        // Tally's `holds` counts the stable verdicts, `fails` the fragile ones.
        self.stability.add(f.stability.map(|s| !s.fragile));
        self.add_pareto(f.pareto.as_deref().unwrap_or_default());
        if let Some(devices) = &f.nearby {
            self.add_nearby(devices);
        }
        if let Some(sim) = &f.simulation {
            let steps = f.plan.as_ref().map_or(&[][..], |p| &p.steps[..]);
            self.add_simulation(sim, steps);
        }
        let plan = f.plan.as_ref();
        if let Some(x) = plan.and_then(|p| p.margin_angle_deg) {
            self.margin_angle.push(x);
        }
        if let Some(x) = plan.and_then(|p| p.margin_com) {
            self.margin_com.push(x);
            if f.diagonal > 0.0 {
                self.margin_com_rel.push(x / f.diagonal);
            }
        }
        *self.stable_poses.entry(f.stable_poses).or_default() += 1;
    }

    /// The summary; `run` is (parts analysed, wall seconds) for a run, `None` for a merge.
    pub(super) fn finish(self, skipped: usize, run: Option<(usize, f64)>) -> BatchSummary {
        let n = self.parts;
        let status = |s| self.by_status.get(&s).copied().unwrap_or(0);
        let ok = status(Status::Ok);
        let plan = |s: &str| Count::of(self.plan_status.get(s).copied().unwrap_or(0), ok);
        let total_seconds: f64 = self.seconds.iter().sum();
        let (ran, wall_seconds, parts_per_second) = match run {
            Some((ran, wall)) => (ran, Some(wall), (wall > 0.0).then(|| ran as f64 / wall)),
            None => (
                0,
                None,
                (total_seconds > 0.0).then(|| n as f64 / total_seconds),
            ),
        };
        BatchSummary {
            schema_version: crate::analysis::SCHEMA_VERSION,
            parts: n,
            ran,
            skipped: if run.is_some() { skipped } else { 0 },
            without_findings: self.without_findings,
            status: StatusCounts {
                ok: Count::of(ok, n),
                error: Count::of(status(Status::Error), n),
                timeout: Count::of(status(Status::Timeout), n),
                panic: Count::of(status(Status::Panic), n),
            },
            rejected: self
                .rejected
                .iter()
                .map(|(k, &c)| (k.clone(), Count::of(c, n)))
                .collect(),
            lemma: self.lemma.verdicts(ok),
            theorem: self.theorem.verdicts(ok),
            plan: PlanCounts {
                oriented: Count::of(self.found_unique + self.found_up_to_symmetry, ok),
                orientable: Count::of(self.found_unique, ok),
                up_to_symmetry: Count::of(self.found_up_to_symmetry, ok),
                unverified: Count::of(self.found_unverified, ok),
                not_orientable: plan("not_orientable"),
                no_stable_pose: plan("no_stable_pose"),
                proven_shortest: Count::of(
                    self.found_shortest,
                    self.found_unique + self.found_up_to_symmetry + self.found_unverified,
                ),
                budget_exhausted: plan("budget_exhausted"),
                unknown: Count::of(self.plan_unknown, ok),
                jaw_contact: Count::of(
                    self.jaw_contact,
                    self.found_unique + self.found_up_to_symmetry,
                ),
                by_status: self.plan_status.clone(),
            },
            stability: StabilityCounts {
                stable: Count::of(self.stability.holds, ok),
                fragile: Count::of(self.stability.fails, ok),
                unchecked: Count::of(self.stability.unknown, ok),
            },
            plan_length: self.plan_length,
            partial: PartialCounts {
                verified: Count::of(self.partial_k.values().sum(), ok),
                fewest: Count::of(self.partial_fewest, self.partial_k.values().sum()),
                k: self.partial_k,
            },
            resume: None,
            plan_at_accuracy: {
                let mut at: Vec<AccuracyCount> = self
                    .plan_at_accuracy
                    .iter()
                    .map(|&(accuracy_deg, n)| AccuracyCount {
                        accuracy_deg,
                        parts: Count::of(n, ok),
                    })
                    .collect();
                at.sort_by(|x, y| x.accuracy_deg.total_cmp(&y.accuracy_deg));
                at
            },
            nearby: (self.nearby_rows > 0).then(|| NearbyCounts {
                tried: self.nearby_tried,
                oriented: Count::of(self.nearby_oriented, self.nearby_tried),
                by_setting: self
                    .nearby_by_setting
                    .iter()
                    .map(|(k, &(tried, oriented))| (k.clone(), Count::of(oriented, tried)))
                    .collect(),
            }),
            simulation: (!self.simulated.is_empty()).then(|| SimulationCounts {
                parts: self.simulated.len(),
                success: Quantiles::of(&self.simulated),
                at_least_99_percent: Count::of(
                    self.simulated.iter().filter(|&&x| x >= 0.99).count(),
                    self.simulated.len(),
                ),
                trials: self.simulated_trials,
                failures: self.simulated_failures,
                first_divergence: self.first_divergence,
                push_topples: self.push_topples,
                drift: Quantiles::of(&self.simulated_drift),
            }),
            lift: LiftCounts {
                never_lifts: Count::of(
                    self.never_lifts,
                    self.never_lifts + self.lift_friction.len(),
                ),
                friction: Quantiles::of(&self.lift_friction),
                initial_push_lifts: Count::of(self.initial_lift_friction.len(), ok),
                initial_friction: Quantiles::of(&self.initial_lift_friction),
            },
            kick: KickCounts {
                exceeded: Count::of(self.kick_exceeded, self.kick_speed.len()),
                fragile: Count::of(self.kick_fragile, self.kick_speed.len()),
                speed: Quantiles::of(&self.kick_speed),
            },
            jaw_reach: JawReachCounts {
                narrow: Count::of(self.jaw_narrow, self.jaw_reach_needed.len()),
                fragile: Count::of(self.jaw_reach_fragile, self.jaw_reach_needed.len()),
                needed: Quantiles::of(&self.jaw_reach_needed),
            },
            margin_angle_deg: Quantiles::of(&self.margin_angle),
            margin_com: Quantiles::of(&self.margin_com),
            margin_com_rel: Quantiles::of(&self.margin_com_rel),
            stable_poses: self.stable_poses,
            timing: Timing {
                total_seconds,
                median_seconds: Quantiles::of(&self.seconds).map(|q| q.median),
                wall_seconds,
                parts_per_second,
            },
        }
    }
}

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.fraction {
            Some(x) => write!(f, "{} ({:.1} %)", self.count, 100.0 * x),
            None => write!(f, "{}", self.count),
        }
    }
}

fn histogram<K: fmt::Display>(h: &BTreeMap<K, usize>) -> String {
    if h.is_empty() {
        return "none".to_string();
    }
    h.iter()
        .map(|(k, c)| format!("{k}: {c}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn quantiles(q: &Option<Quantiles>) -> String {
    match q {
        None => "none".to_string(),
        Some(q) => format!(
            "n {}, min {:.4}, p10 {:.4}, p25 {:.4}, median {:.4}, p75 {:.4}, p90 {:.4}, max {:.4}",
            q.n, q.min, q.p10, q.p25, q.median, q.p75, q.p90, q.max
        ),
    }
}

impl fmt::Display for BatchSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_counts(f)?;
        self.fmt_verdicts(f)?;
        self.fmt_plans(f)?;
        self.fmt_simulation(f)?;
        self.fmt_partials_lifts_margins(f)?;
        self.fmt_poses_and_time(f)?;
        Ok(())
    }
}

/// The sections of the summary's text, in order.
impl BatchSummary {
    /// The parts, their row statuses and the kinds of rejection.
    fn fmt_counts(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parts: {}", self.parts)?;
        if self.timing.wall_seconds.is_some() {
            write!(
                f,
                " ({} analysed now, {} kept from an earlier run)",
                self.ran, self.skipped
            )?;
        }
        writeln!(f)?;
        let s = &self.status;
        writeln!(
            f,
            "  ok {}, error {}, timeout {}, panic {}",
            s.ok, s.error, s.timeout, s.panic
        )?;
        if !self.rejected.is_empty() {
            writeln!(f, "rejected by kind:")?;
            for (kind, c) in &self.rejected {
                writeln!(f, "  {kind}: {c}")?;
            }
        }
        if self.without_findings > 0 {
            writeln!(
                f,
                "{} analysed rows carry no findings (written by an earlier version): their \
                 verdicts count as unknown; analyse them again (batch --resume --recompute)",
                self.without_findings
            )?;
        }
        Ok(())
    }

    /// The Lemma, Theorem, plan and verdict-stability counts.
    fn fmt_verdicts(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "of the analysed parts:")?;
        for (name, v) in [("Lemma", &self.lemma), ("Theorem", &self.theorem)] {
            writeln!(
                f,
                "  {name} holds {}, fails {}, unknown {}",
                v.holds, v.fails, v.unknown
            )?;
        }
        let p = &self.plan;
        writeln!(
            f,
            "  oriented by a verified plan {}: into one pose {}, only up to symmetry {}; found but not verified {}, not orientable {}, no stable pose {}, budget exhausted {}, no plan {}",
            p.oriented,
            p.orientable,
            p.up_to_symmetry,
            p.unverified,
            p.not_orientable,
            p.no_stable_pose,
            p.budget_exhausted,
            p.unknown
        )?;
        let st = &self.stability;
        writeln!(
            f,
            "  verdict on perturbed copies within the tolerances: stable {}, fragile {}, not checked {}",
            st.stable, st.fragile, st.unchecked
        )?;
        writeln!(
            f,
            "  of the found plans, proven shortest {} (the others merge pairs of states)",
            p.proven_shortest
        )?;
        Ok(())
    }

    /// The resume, the plan lengths and the plans beside the shortest (other accuracies, nearby devices).
    fn fmt_plans(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(r) = &self.resume {
            writeln!(
                f,
                "resumed: kept {} rows; dropped {} of parts not in the input and {} duplicates; analysed again {} whose file changed and {} computed with other options",
                r.kept, r.not_in_input, r.duplicates, r.changed, r.recomputed
            )?;
        }
        writeln!(f, "plan length: {}", histogram(&self.plan_length))?;
        writeln!(
            f,
            "verified plans with a push that the jaw's footprint at the numerical tolerance ends \
             otherwise than the model, which pushes it reduced at the part tolerance: {}",
            self.plan.jaw_contact
        )?;
        if !self.plan_at_accuracy.is_empty() {
            let at: Vec<String> = self
                .plan_at_accuracy
                .iter()
                .map(|a| format!("±{}°: {}", a.accuracy_deg, a.parts))
                .collect();
            writeln!(
                f,
                "parts with a verified plan at each accuracy (either goal): {}",
                at.join(", ")
            )?;
        }
        if let Some(n) = &self.nearby {
            let by: Vec<String> = n
                .by_setting
                .iter()
                .map(|(k, c)| format!("{}: {c}", k.replace('_', " ")))
                .collect();
            writeln!(
                f,
                "parts without a plan that a device one setting away orients: {} of the {} tried; \
                 by the setting changed: {}",
                n.oriented.count,
                n.tried,
                if by.is_empty() {
                    "none".to_string()
                } else {
                    by.join(", ")
                }
            )?;
        }
        Ok(())
    }

    /// The simulated plans, when the batch ran them.
    fn fmt_simulation(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(sim) = &self.simulation {
            writeln!(
                f,
                "plans simulated: {} parts; success in at least 99 % of trials: {}; median success {}",
                sim.parts,
                sim.at_least_99_percent,
                sim.success
                    .as_ref()
                    .map_or("-".to_string(), |q| format!("{:.1} %", 100.0 * q.median))
            )?;
            let listed = |m: &BTreeMap<String, usize>| {
                let mut v: Vec<_> = m.iter().collect();
                v.sort_by_key(|&(k, n)| (std::cmp::Reverse(*n), k.clone()));
                let v: Vec<String> = v
                    .iter()
                    .map(|(k, n)| format!("{} {n}", k.replace('_', " ")))
                    .collect();
                if v.is_empty() {
                    "none".to_string()
                } else {
                    v.join(", ")
                }
            };
            writeln!(
                f,
                "  of {} simulated trials: failed by {}; first left the quasi-static prediction at {}",
                sim.trials,
                listed(&sim.failures),
                listed(&sim.first_divergence)
            )?;
            writeln!(
                f,
                "  toppled during a push: {} trials, {} of them from faces whose kick speed is below \
                 the jaw's",
                sim.push_topples.trials, sim.push_topples.kick_exceeded
            )?;
            writeln!(
                f,
                "  largest drift of each part along the jaw (diagonals; a jaw narrower than twice a \
                 part's lets it slide off): {}",
                sim.drift
                    .as_ref()
                    .map_or("-".to_string(), |q| format!(
                        "median {:.3}, max {:.3}",
                        q.median, q.max
                    ))
            )?;
        }
        Ok(())
    }

    /// The partial plans, the lift frictions and the margins.
    fn fmt_partials_lifts_margins(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "partial plans of the parts without a plan: {} (the fewest final poses {}); final poses k: {}",
            self.partial.verified,
            self.partial.fewest,
            histogram(&self.partial.k)
        )?;
        writeln!(
            f,
            "found plans whose pushes slide the part on any table: {}; lift friction of the others \
             (above it a push lifts the part): {}",
            self.lift.never_lifts,
            quantiles(&self.lift.friction)
        )?;
        writeln!(
            f,
            "parts whose initial push lifts them on the device's table (so no plan): {}; their \
             lift friction (below it the initial push slides them): {}",
            self.lift.initial_push_lifts,
            quantiles(&self.lift.initial_friction)
        )?;
        writeln!(
            f,
            "verified plans with a push the jaw's impact may tip over at the device's jaw speed: \
             {}; more whose jaw is clear of the impact on the part as drawn but not on every part \
             within its tolerances (fragile): {}; the least kick speeds of the verified plans \
             (diagonals/s of the part scaled to a 1 m diagonal; a slower jaw is clear of it): {}",
            self.kick.exceeded,
            self.kick.fragile,
            quantiles(&self.kick.speed)
        )?;
        writeln!(
            f,
            "verified plans whose pushes or squeezes need a wider jaw than the device's to reach \
             every point the model touches (the model does not describe them): {}; more whose jaw \
             reaches across the part as drawn but not across every part within its tolerances \
             (fragile): {}; the widths their jaws need (part diagonals): {}",
            self.jaw_reach.narrow,
            self.jaw_reach.fragile,
            quantiles(&self.jaw_reach.needed)
        )?;
        writeln!(
            f,
            "angle margin (deg): {}",
            quantiles(&self.margin_angle_deg)
        )?;
        writeln!(
            f,
            "centre-of-mass margin, over each part's diagonal: {}",
            quantiles(&self.margin_com_rel)
        )?;
        Ok(())
    }

    /// The stable-pose counts and the timing.
    fn fmt_poses_and_time(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "stable poses: {}", histogram(&self.stable_poses))?;
        let t = &self.timing;
        write!(f, "time: {:.3} s in parts", t.total_seconds)?;
        if let Some(m) = t.median_seconds {
            write!(f, ", median {:.4} s per part", m)?;
        }
        if let Some(w) = t.wall_seconds {
            write!(f, ", wall {w:.3} s")?;
        }
        if let Some(r) = t.parts_per_second {
            write!(f, ", {r:.1} parts/s")?;
        }
        writeln!(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::RowError;
    use serde_json::{json, Value};

    /// Merges the fields of `over` into `base`.
    fn merged(mut base: Value, over: Value) -> Value {
        if let (Some(b), Value::Object(o)) = (base.as_object_mut(), over) {
            b.extend(o);
        }
        base
    }

    /// An analysed row with `findings` (in their JSON form); the required fields a test leaves
    /// out take neutral values.
    fn ok(path: &str, findings: Value, seconds: f64) -> Row {
        let mut f = merged(json!({"stable_poses": 1, "diagonal": 1.0}), findings);
        if let Some(plan) = f.get_mut("plan") {
            let neutral = json!({"goal": "unique", "verified": false, "shortest": false,
                                 "stable_faces": 1, "steps": []});
            *plan = merged(neutral, plan.take());
        }
        Row {
            path: path.to_string(),
            status: Status::Ok,
            seconds,
            analysis: Some(json!({})),
            findings: Some(serde_json::from_value(f).expect("findings")),
            error: None,
            content: None,
            options: None,
        }
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        // 1..=5: type-7 p25 = 1 + 0.25·4 = 2, p10 = 1 + 0.1·4 = 1.4.
        let q = Quantiles::of(&[5.0, 1.0, 3.0, 2.0, 4.0]).unwrap();
        assert_eq!(
            (q.min, q.p25, q.median, q.p75, q.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
        assert!((q.p10 - 1.4).abs() < 1e-12);
        assert!((q.p90 - 4.6).abs() < 1e-12);
        assert_eq!(Quantiles::of(&[f64::NAN]), None);
    }

    #[test]
    fn partial_plans_and_plans_at_each_accuracy_are_counted() {
        let rows = [
            ok(
                "a",
                json!({"plan": {"status": "not_orientable", "partial":
                        {"k": 2, "fewest": true, "verified": true}},
                       "pareto": [{"accuracy_deg": 0.1, "status": "found", "verified": true},
                                  {"accuracy_deg": 1.0, "status": "not_orientable", "verified": false}]}),
                1.0,
            ),
            ok(
                "b",
                json!({"plan": {"status": "budget_exhausted", "partial":
                        {"k": 7, "fewest": false, "verified": true}},
                       "pareto": [{"accuracy_deg": 0.1, "status": "found", "verified": false},
                                  {"accuracy_deg": 1.0, "status": "found", "verified": true}]}),
                1.0,
            ),
            // An unverified partial plan is not counted.
            ok(
                "c",
                json!({"plan": {"status": "not_orientable", "partial":
                        {"k": 3, "fewest": true, "verified": false}}}),
                1.0,
            ),
        ];
        let s = BatchSummary::of_rows(&rows);
        assert_eq!(s.partial.verified, Count::of(2, 3));
        assert_eq!(s.partial.fewest, Count::of(1, 2));
        assert_eq!(s.partial.k, BTreeMap::from([(2, 1), (7, 1)]));
        let at: Vec<(f64, Count)> = s
            .plan_at_accuracy
            .iter()
            .map(|a| (a.accuracy_deg, a.parts))
            .collect();
        assert_eq!(at, [(0.1, Count::of(1, 3)), (1.0, Count::of(1, 3))]);
        let text = s.to_string();
        assert!(
            text.contains("±0.1°: 1 (33.3 %), ±1°: 1 (33.3 %)"),
            "{text}"
        );
    }

    #[test]
    fn missing_fields_count_as_unknown_not_false() {
        let rows = [
            ok("a", json!({"stable_poses": 3}), 1.0),
            ok(
                "b",
                json!({"stable_poses": 1, "lemma": {"condition_a": false, "condition_b": true},
                       "theorem": false,
                       "plan": {"status": "found", "goal": "unique_up_to_symmetry", "length": 2,
                                "verified": true, "margin_angle_deg": 4.0, "margin_com": null},
                       "stability": {"fragile": true, "copies": 8}}),
                3.0,
            ),
            // A found plan its replay did not confirm is not orientable.
            ok(
                "d",
                json!({"stable_poses": 3,
                       "plan": {"status": "found", "goal": "unique", "verified": false},
                       "stability": {"fragile": false, "copies": 8}}),
                2.0,
            ),
            Row {
                path: "c".to_string(),
                status: Status::Error,
                seconds: 2.0,
                analysis: None,
                findings: None,
                error: Some(RowError::new("truncated", "c: truncated")),
                content: None,
                options: None,
            },
        ];
        let s = BatchSummary::of_rows(&rows);
        assert_eq!(s.parts, 4);
        assert_eq!(s.status.ok, Count::of(3, 4));
        assert_eq!(s.rejected["truncated"], Count::of(1, 4));
        assert_eq!(s.lemma.holds.count, 1);
        assert_eq!(s.lemma.unknown.count, 2);
        assert_eq!(s.theorem.fails.count, 1);
        assert_eq!(s.theorem.unknown.count, 2);
        assert_eq!(s.plan.up_to_symmetry, Count::of(1, 3));
        assert_eq!(s.plan.orientable, Count::of(0, 3));
        assert_eq!(s.plan.unverified, Count::of(1, 3));
        assert_eq!(s.plan.by_status["found"], 2);
        assert_eq!(s.plan.unknown.count, 1);
        assert_eq!(s.stability.fragile, Count::of(1, 3));
        assert_eq!(s.stability.stable, Count::of(1, 3));
        assert_eq!(s.stability.unchecked, Count::of(1, 3));
        assert_eq!(s.plan_length, BTreeMap::from([(2, 1)]));
        assert_eq!(s.margin_angle_deg.map(|q| q.n), Some(1));
        assert_eq!(s.margin_com, None);
        assert_eq!(s.margin_com_rel, None);
        assert_eq!(s.stable_poses, BTreeMap::from([(1, 1), (3, 2)]));
        assert_eq!(s.timing.total_seconds, 8.0);
        assert_eq!(s.timing.median_seconds, Some(2.0));
        assert_eq!(s.timing.parts_per_second, Some(0.5));
    }

    #[test]
    fn analysed_rows_without_findings_count_as_unknown_and_are_named() {
        let mut legacy = ok("old", json!({}), 1.0);
        legacy.findings = None;
        let rows = [legacy, ok("new", json!({"theorem": true}), 1.0)];
        let s = BatchSummary::of_rows(&rows);
        assert_eq!(s.without_findings, 1);
        assert_eq!(s.theorem.holds.count, 1);
        assert_eq!(s.theorem.unknown.count, 1);
        assert_eq!(s.plan.unknown.count, 2);
        assert!(s.to_string().contains("1 analysed rows carry no findings"));
    }

    #[test]
    fn centre_of_mass_margins_are_also_taken_over_each_parts_diagonal() {
        // A part in millimetres and one in metres: one scale only over their diagonals.
        let part = |com: f64, diagonal: f64| {
            json!({"diagonal": diagonal,
                   "plan": {"status": "found", "goal": "unique", "verified": true,
                            "margin_angle_deg": 1.0, "margin_com": com}})
        };
        let rows = [
            ok("mm", part(5.0, 100.0), 1.0),
            ok("m", part(0.005, 0.1), 1.0),
        ];
        let s = BatchSummary::of_rows(&rows);
        let rel = s.margin_com_rel.expect("two relative margins");
        assert_eq!(rel.n, 2);
        assert!((rel.min - 0.05).abs() < 1e-12 && (rel.max - 0.05).abs() < 1e-12);
        assert_eq!(s.margin_com.map(|q| (q.min, q.max)), Some((0.005, 5.0)));
    }
}
