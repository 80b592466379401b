//! Verdict stability: whether a part's plan verdict holds for every part within its physical
//! tolerances, or flips inside them (issue "verdicts that hold for the physical part").
//!
//! A verdict (orientable, not orientable, no stable pose, …) computed on the mesh as drawn is a
//! fact about the physical part only if parts that differ from the mesh by less than its
//! tolerances get the same one. So the verdict is re-derived, with the same device and search
//! budget, on a few seeded **perturbed copies**: every hull vertex moved by a random offset of
//! length at most ε/2 (ε the part's surface tolerance, [`crate::tolerance`]; half of it, so that a
//! face flat on the mesh is still one face at the tolerance on the copy, whose merging
//! ([`crate::hull::mechanics_hull`]) allows a flatness of ε), and the centre of mass moved by a
//! random offset of length at most ρ (its uncertainty), both uniform in a ball. The copy is taken
//! through the same stages as the part (hull as drawn, hull at tolerance, landscape, symmetry
//! group, plan search), so nothing about it is assumed.
//!
//! Two verdicts agree when their plan statuses agree and, for found plans, their goals (unique,
//! or unique up to symmetry). A verdict some copy disagrees with is **fragile**, reported with
//! the perturbation that flipped it; it is never a fact about the part. Agreement of a few copies
//! is evidence, not proof: a copy is one sample of the parts within the tolerances.
//!
//! Copies are seeded 1, 2, … so a run is reproducible, and independent of the batch's order and
//! threads.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::deadline::{Deadline, Interrupted, Stage};
use crate::device::Device;
use crate::hull::{convex_hull, mechanics_hull, FaceId};
use crate::part::{check_com_inside, Part};
use crate::plan::PlanModel;
use crate::plan::{
    clock_may_have_stopped, shortest_plan_with, symmetry_of, Action, Goal, PlanOptions, PlanResult,
    PlanStatus, SymmetryGroup, REPLAY_FRACTIONS,
};
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::replay::{Command, LandingTurn, Replay};
use crate::tip::Tilts;

/// Perturbed copies per part by default. Each costs about one more hull, landscape, symmetry
/// group and plan search; two keep the real-mesh batch within its time budget, and one
/// disagreement is enough to call a verdict fragile.
pub const DEFAULT_COPIES: usize = 2;

/// A plan verdict: what the search concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Verdict {
    /// The plan status.
    pub status: PlanStatus,
    /// The goal (unique, or up to symmetry).
    pub goal: Goal,
    /// The order of the symmetry group the goal refers to.
    pub symmetry_order: usize,
}

impl Verdict {
    /// The verdict of a plan search.
    pub fn of(r: &PlanResult) -> Verdict {
        Verdict {
            status: r.status,
            goal: r.goal,
            symmetry_order: r.symmetry_order,
        }
    }

    /// Same status, and for found plans the same goal.
    pub fn agrees(&self, other: &Verdict) -> bool {
        self.status == other.status && (self.status != PlanStatus::Found || self.goal == other.goal)
    }
}

/// How one copy differs from the part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Perturbation {
    /// The copy's seed.
    pub seed: u64,
    /// The largest distance a hull vertex moved (part units; at most `vertex_radius`).
    pub largest_vertex_shift: f64,
    /// The centre of mass's displacement (part frame, part units).
    pub com_shift: [f64; 3],
}

/// The verdict of one perturbed copy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CopyVerdict {
    /// The perturbation.
    pub perturbation: Perturbation,
    /// The copy's verdict (null when the copy could not be analysed; `error` says why).
    pub verdict: Option<Verdict>,
    /// How the verdict was derived.
    pub derived: Derivation,
    /// The copy's plan search's reason, when it gives one (why no plan exists, what stopped it).
    pub reason: Option<String>,
    /// Why the copy could not be analysed (its hull, or its centre of mass outside the hull).
    pub error: Option<String>,
}

/// How a copy's verdict was derived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Derivation {
    /// The part's own plan, replayed on the copy at the centre and quarter points of its
    /// intervals, orients it: `found`.
    Witness,
    /// The copy's own plan search.
    Search,
    /// Not derived: the copy could not be analysed.
    None,
}

/// The verdict stability of one part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerdictStability {
    /// The nominal verdict.
    pub nominal: Verdict,
    /// Perturbed copies analysed.
    pub copies: usize,
    /// Copies whose verdict agrees with the nominal one.
    pub agree: usize,
    /// Copies whose verdict the part's own plan witnessed (no search; [`Derivation::Witness`]).
    pub witnessed: usize,
    /// Copies of a part whose initial push lifts it on the device's table whose initial push
    /// lifts them too: not orientable, as the part, without a symmetry group or a search (they
    /// agree, and are counted in `agree`).
    pub lifted: usize,
    /// `agree / copies`.
    pub share: f64,
    /// Some copy disagrees (or could not be analysed): the verdict flips inside the tolerances.
    pub fragile: bool,
    /// The radius of the vertex offsets (part units; half the part's surface tolerance).
    pub vertex_radius: f64,
    /// The radius of the centre-of-mass offsets (part units; its uncertainty).
    pub com_radius: f64,
    /// The copies that disagree, with their perturbations.
    pub flips: Vec<CopyVerdict>,
}

/// Re-derives the verdict `nominal` of `part` (found with `options`) on `copies` perturbed copies
/// (module doc). Each copy's search gets the time left before `deadline` at most; a copy whose
/// search was cut short by the deadline interrupts the whole stage.
pub fn verdict_stability(
    part: &Part,
    nominal: &PlanResult,
    options: &PlanOptions,
    copies: usize,
    deadline: &Deadline,
) -> Result<VerdictStability, Interrupted> {
    let stop = Interrupted {
        stage: Stage::Stability,
    };
    let plan = nominal;
    let nominal = Verdict::of(plan);
    let vertex_radius = 0.5 * part.tolerance.surface;
    let com_radius = part.tolerance.com;
    let mut flips = Vec::new();
    let mut agree = 0;
    let mut witnessed = 0;
    let mut lifted = 0;
    for seed in 1..=copies as u64 {
        deadline.check().map_err(|_| stop)?;
        let Some(copy) = copy_verdict(
            part,
            plan,
            options,
            seed,
            vertex_radius,
            com_radius,
            deadline,
        )?
        else {
            lifted += 1;
            agree += 1;
            continue;
        };
        if copy.derived == Derivation::Witness {
            witnessed += 1;
        }
        if copy.verdict.is_some_and(|v| v.agrees(&nominal)) {
            agree += 1;
        } else {
            flips.push(copy);
        }
    }
    Ok(VerdictStability {
        nominal,
        copies,
        agree,
        witnessed,
        lifted,
        share: if copies > 0 {
            agree as f64 / copies as f64
        } else {
            1.0
        },
        fragile: agree < copies,
        vertex_radius,
        com_radius,
        flips,
    })
}

/// A point uniform in the ball of radius `r` about the origin.
fn in_ball(rng: &mut ChaCha8Rng, r: f64) -> Vector3<f64> {
    let d = Vector3::new(
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
    );
    let n = d.norm();
    if n == 0.0 || r == 0.0 {
        return Vector3::zeros();
    }
    d * (r * rng.random::<f64>().cbrt() / n)
}

/// The copy of seed `seed` and its verdict; None when the part's initial push lifts it (its
/// verdict `not_orientable`, [`PlanResult::initial_lift`]) and the copy's lifts it too, so that
/// the copy agrees whatever its symmetry group (which is then not worked out).
fn copy_verdict(
    part: &Part,
    nominal: &PlanResult,
    options: &PlanOptions,
    seed: u64,
    vertex_radius: f64,
    com_radius: f64,
    deadline: &Deadline,
) -> Result<Option<CopyVerdict>, Interrupted> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut largest: f64 = 0.0;
    let points: Vec<Point3<f64>> = part
        .drawn
        .vertices
        .iter()
        .map(|v| {
            let d = in_ball(&mut rng, vertex_radius);
            largest = largest.max(d.norm());
            v + d
        })
        .collect();
    let shift = in_ball(&mut rng, com_radius);
    let com = part.mass.center_of_mass + shift;
    let perturbation = Perturbation {
        seed,
        largest_vertex_shift: largest,
        com_shift: shift.into(),
    };
    let failed = |e: String| CopyVerdict {
        perturbation,
        verdict: None,
        derived: Derivation::None,
        reason: None,
        error: Some(e),
    };
    // The copy keeps the part's tolerances as lengths: it is the same part, within them.
    let hull = convex_hull(&points, &part.tolerances)
        .and_then(|drawn| mechanics_hull(&drawn, part.tolerance.surface));
    let hull = match hull {
        Ok((hull, _)) => hull,
        Err(e) => return Ok(Some(failed(e.to_string()))),
    };
    if let Err(e) = check_com_inside(&hull, &com, &part.tolerances, &part.mesh.path) {
        return Ok(Some(failed(e.to_string())));
    }
    let land = Landscape::at_tolerance(&hull, com, &part.tolerances, part.tolerance);
    // One set of tilt functions for the copy's lift check and its search.
    let tilts = Tilts::new(&land, &options.device);
    if nominal.initial_lift.is_some() {
        // Whether the initial push lifts the part does not depend on the symmetry group (which
        // only picks the states' representatives); with it lifting, the model leaves its tilt
        // tables unbuilt, so this costs the push functions and lift frictions alone.
        let identity = SymmetryGroup::identity(land.hull);
        if PlanModel::with_tilts(&tilts, &identity, options)
            .is_ok_and(|m| m.initial_lift().is_some())
        {
            return Ok(None);
        }
    }
    let group = symmetry_of(&land);
    if let Some(verdict) = witnessed(&land, &group, nominal, &options.device) {
        return Ok(Some(CopyVerdict {
            perturbation,
            verdict: Some(verdict),
            derived: Derivation::Witness,
            reason: None,
            error: None,
        }));
    }
    let capped = deadline.cap_seconds(options.budget_seconds);
    if capped <= 0.0 {
        return Err(Interrupted {
            stage: Stage::Stability,
        });
    }
    let searched = PlanOptions {
        budget_seconds: capped,
        ..*options
    };
    let started = std::time::Instant::now();
    let result = match shortest_plan_with(&tilts, &group, &searched) {
        Ok(r) => r,
        Err(e) => return Ok(Some(failed(e.to_string()))),
    };
    // As for the part's own search: what a budget shortened by the deadline decides depends on
    // the machine's speed, so it is no verdict.
    if capped < options.budget_seconds && clock_may_have_stopped(&result, capped, started.elapsed())
    {
        return Err(Interrupted {
            stage: Stage::Stability,
        });
    }
    Ok(Some(CopyVerdict {
        perturbation,
        verdict: Some(Verdict::of(&result)),
        derived: Derivation::Search,
        reason: result.reason,
        error: None,
    }))
}

/// The copy's verdict when the part's own plan is a witness on it: replayed on the copy with
/// every command at the centre and at the quarter points of its interval, and at the centres
/// with every landing after a tilt turned by the device's release yaw either way (as
/// [`crate::plan::verify_plan`] replays a plan), it drives every initial pose of the copy to one
/// pose up to the copy's symmetry group. The copy then has a plan, so its verdict is `found`,
/// with the goal its own group gives, whatever a search would find shortest. None when the part
/// has no plan or the plan is no witness (the copy is then searched).
fn witnessed(
    land: &Landscape,
    group: &SymmetryGroup,
    nominal: &PlanResult,
    device: &Device,
) -> Option<Verdict> {
    if nominal.status != PlanStatus::Found || nominal.steps.is_empty() {
        return None;
    }
    let mut replay = Replay::new(land, device);
    let starts = replay.initial_poses().ok()?;
    let runs: Vec<Vec<Command>> = REPLAY_FRACTIONS
        .into_iter()
        .map(|f| {
            nominal
                .steps
                .iter()
                .map(|s| Command::from(&Action::from(s).at_fraction(f)))
                .collect()
        })
        .collect();
    let turns = LandingTurn::extremes(device.release_yaw);
    let centre = &runs[0];
    let mut goal: Option<Vec<(FaceId, EdgeId)>> = None;
    for start in starts {
        let mut ends: Vec<_> = runs.iter().map(|run| replay.run(start, run)).collect();
        ends.extend(turns.iter().map(|&t| replay.run_released(start, centre, t)));
        for end in ends {
            let end = end.ok()?;
            let edge = end.edge?;
            match &goal {
                None => {
                    // The first end and its images: every other end must be one of them.
                    goal = Some(group.pose_images(&land.faces, end.face, edge));
                }
                Some(images) if images.contains(&(end.face, edge)) => {}
                Some(_) => return None,
            }
        }
    }
    Some(Verdict {
        status: PlanStatus::Found,
        goal: Goal::of(group),
        symmetry_order: group.order(),
    })
}
