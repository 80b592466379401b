//! Replaying a plan to check it, instead of trusting the search.
//!
//! The replay does not use the model's state table, its precomputed tilt functions or its
//! symmetry quotient: it carries a concrete pose ([`crate::replay::Pose`]: face, jaw angle, edge
//! along the jaw if any) and applies each step through the primitives ([`crate::replay`]) — the
//! face's push function for a push, the tilt rule of [`crate::tip::tilt`] for a tilt, the face's
//! squeeze function for a squeeze. A plan is **verified** when
//! * from every state the initial push can leave (every stable face with every stable edge of its
//!   push function flush, and the starts of the jaw's footprint the face lacks,
//!   [`crate::replay::Replay::starts_on`]), and
//! * from dense continuous initial poses — `samples` evenly spaced jaw angles per stable face,
//!   offset by half a spacing, taken *before* the first push,
//!
//! every replay ends with an edge flush on a pose equal to the reported final state, or mapped
//! onto it by a symmetry of the part. Each replay is run with every step's parameter at the
//! centre of its interval and again at its quarter and three-quarter points, so the reported
//! intervals are checked too; on a device whose landings after a tilt may turn
//! ([`crate::device::Device::release_yaw`]), twice more at the centres, with every landing
//! turned by the whole release yaw one way and then the other
//! ([`crate::replay::Replay::run_released`]: the turns of tilts in a row add up, so these are the
//! extremes). A replay that meets an undecided outcome (a tie) fails.
//!
//! After the first push a dense pose *is* one of the discrete states (the push leaves a stable
//! edge, or a footprint's, flush, nothing else is remembered), so the replay from it is memoised by that state:
//! the result is exactly that of replaying every sample in full.

use std::f64::consts::TAU;

use serde::Serialize;

use super::model::{Action, PlanModel};
use super::symmetry::SymmetryGroup;
use crate::hull::FaceId;
use crate::pose::EdgeId;
use crate::replay::{Command, LandingTurn, Pose, Replay};
use crate::FastMap;

/// What a verification found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Whether every replay ended on the final state (up to symmetry).
    pub ok: bool,
    /// Discrete initial states replayed (each at three parameter positions).
    pub discrete_starts: usize,
    /// Dense continuous initial poses replayed.
    pub dense_starts: usize,
    /// Dense samples whose first push was itself a tie (measure zero; skipped, not failures).
    pub dense_ties: usize,
    /// Replays that failed.
    pub failures: usize,
    /// The first failure, described.
    pub first_failure: Option<String>,
}

/// Replays `steps` (the plan after its initial push) as described in the module doc.
///
/// Arguments: the model the plan was found in, the part's symmetry group, the steps, the final
/// state (hull face, flush edge) the plan claims, and the number of dense samples per face.
///
/// Complexity: O((discrete states · 3 + faces) · steps) primitive applications plus
/// O(faces · samples · log n) first pushes.
pub fn verify_plan(
    model: &PlanModel,
    group: &SymmetryGroup,
    steps: &[Action],
    goal: (FaceId, EdgeId),
    samples: usize,
) -> Verification {
    let land = model.landscape();
    let images = group.pose_images(&land.faces, goal.0, goal.1);
    let matches_goal = |p: &Pose| p.edge.is_some_and(|e| images.contains(&(p.face, e)));
    verify_plan_to(model, steps, &matches_goal, samples)
}

/// A pose after the initial push, as a key: its face, and its edge along the jaw or (a footprint
/// edge no edge of the face lies along) its jaw angle's bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct StartKey(usize, Option<usize>, u64);

impl StartKey {
    fn of(p: &Pose) -> Self {
        match p.edge {
            Some(e) => StartKey(p.face.0, Some(e.0), 0),
            None => StartKey(p.face.0, None, p.jaw.to_bits()),
        }
    }
}

/// Where in each step's interval a replay puts the command: its centre, then its quarter points.
pub const REPLAY_FRACTIONS: [f64; 3] = [0.5, 0.25, 0.75];

/// [`verify_plan`] with the goal given as a predicate on the final pose.
pub fn verify_plan_to(
    model: &PlanModel,
    steps: &[Action],
    matches_goal: &dyn Fn(&Pose) -> bool,
    samples: usize,
) -> Verification {
    let mut r = Replay::new(model.landscape(), model.device());
    let mut failures = 0;
    let mut first_failure = None;
    // The message is built only for the first failure: a wrong plan fails millions of samples.
    let mut fail = |why: &dyn Fn() -> String, first: &mut Option<String>| {
        failures += 1;
        if first.is_none() {
            *first = Some(why());
        }
    };
    // Memo: the pose after the first push → whether its replays all reach the goal.
    let mut memo: FastMap<StartKey, bool> = FastMap::default();
    let mut discrete = 0;
    let commands = |fraction: f64| -> Vec<Command> {
        steps
            .iter()
            .map(|a| Command::from(&a.at_fraction(fraction)))
            .collect()
    };
    let runs: Vec<(f64, Vec<Command>)> = REPLAY_FRACTIONS
        .into_iter()
        .map(|f| (f, commands(f)))
        .collect();
    let turns = LandingTurn::extremes(model.device().release_yaw);
    let centre = commands(0.5);
    let check = |r: &mut Replay, start: Pose, first: &mut Option<String>| -> bool {
        let from = match start.edge {
            Some(e) => format!("from face {} edge {e}", start.face.0),
            None => format!(
                "from face {} with the jaw at {:.4}° (a footprint edge)",
                start.face.0,
                start.jaw.to_degrees()
            ),
        };
        // The initial push that left this pose must have slid the part there.
        if let Err(why) = r.slid_to(&start) {
            first.get_or_insert(format!("{from}: {why}"));
            return false;
        }
        let mut ok = true;
        for (fraction, run) in &runs {
            match r.run(start, run) {
                Ok(end) if matches_goal(&end) => {}
                Ok(end) => {
                    ok = false;
                    first.get_or_insert(format!(
                        "{from} (steps at {fraction} of their intervals): ends on face {} {}, not the final state",
                        end.face.0,
                        end.edge.map_or("with no edge along the jaw".to_string(), |k| format!("edge {k}"))
                    ));
                }
                Err(why) => {
                    ok = false;
                    first.get_or_insert(format!("{from}: {why}"));
                }
            }
        }
        for &turn in &turns {
            let why = match r.run_released(start, &centre, turn) {
                Ok(end) if matches_goal(&end) => continue,
                Ok(end) => format!(
                    "ends on face {} {}, not the final state",
                    end.face.0,
                    end.edge
                        .map_or("with no edge along the jaw".to_string(), |k| format!(
                            "edge {k}"
                        ))
                ),
                Err(why) => why.to_string(),
            };
            ok = false;
            first.get_or_insert(format!(
                "{from} (every landing after a tilt turned by {:.3}°): {why}",
                turn.to_degrees()
            ));
        }
        ok
    };
    for f in &model.faces {
        let Some(starts) = r.starts_on(f.face) else {
            fail(
                &|| format!("face {} has no push function", f.face.0),
                &mut first_failure,
            );
            continue;
        };
        for start in starts {
            discrete += 1;
            let ok = check(&mut r, start, &mut first_failure);
            memo.insert(StartKey::of(&start), ok);
            if !ok {
                fail(&String::new, &mut first_failure);
            }
        }
    }
    let (mut dense, mut ties) = (0, 0);
    for f in &model.faces {
        for i in 0..samples {
            let psi = TAU * (i as f64 + 0.5) / samples as f64;
            dense += 1;
            let Some(start) = r.initial_push(f.face, psi) else {
                ties += 1;
                continue;
            };
            let ok = match memo.get(&StartKey::of(&start)) {
                Some(&ok) => ok,
                None => {
                    let ok = check(&mut r, start, &mut first_failure);
                    memo.insert(StartKey::of(&start), ok);
                    ok
                }
            };
            if !ok {
                fail(
                    &|| format!("dense start on face {} at jaw angle {psi:.6}", f.face.0),
                    &mut first_failure,
                );
            }
        }
    }
    Verification {
        ok: failures == 0,
        discrete_starts: discrete,
        dense_starts: dense,
        dense_ties: ties,
        failures,
        first_failure,
    }
}
