//! Replaying a plan to check it, instead of trusting the search.
//!
//! The replay does not use the model's state table, its precomputed tip data or its symmetry
//! quotient: it carries a concrete pose (face, jaw angle, edge along the jaw if any) and applies
//! each step through the primitives — the face's push function ([`crate::planar`]) for a push,
//! [`crate::tip::tilt`] (the paper's Eq. 2) for a tilt, and the face's squeeze function
//! ([`crate::planar::SqueezeFunction::settle`]) for a squeeze. A plan is **verified** when
//! * from every state the initial push can leave (every stable face with every stable edge of its
//!   push function flush), and
//! * from dense continuous initial poses — `samples` evenly spaced jaw angles per stable face,
//!   offset by half a spacing, taken *before* the first push,
//!
//! every replay ends with an edge flush on a pose equal to the reported final state, or mapped
//! onto it by a symmetry of the part. Each replay is run with every step's parameter at the
//! centre of its interval and again at its quarter and three-quarter points, so the reported
//! intervals are checked too. A replay that meets an undecided outcome (a tie) fails.
//!
//! After the first push a dense pose *is* one of the discrete states (the push leaves a stable
//! edge flush, nothing else is remembered), so the replay from it is memoised by that state:
//! the result is exactly that of replaying every sample in full.

use std::f64::consts::TAU;

use serde::Serialize;

use super::model::{Action, PlanModel};
use super::symmetry::SymmetryGroup;
use crate::hull::FaceId;
use crate::tip::{tilt, TiltOutcome};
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

/// A concrete pose of the replay.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    face: FaceId,
    jaw: f64,
    edge: Option<usize>,
}

struct Replayer<'m, 'l, 'h> {
    model: &'m PlanModel<'l, 'h>,
    tilts: FastMap<(usize, usize, u64), TiltOutcome>,
}

impl Replayer<'_, '_, '_> {
    fn step(&mut self, pose: Pose, action: &Action) -> Result<Pose, String> {
        let slot = self.model.slot_of[pose.face.0]
            .ok_or_else(|| format!("face {} is not a stable face", pose.face.0))?;
        let push = &self.model.faces[slot].push;
        match *action {
            Action::Push { alpha, .. } => match push.outcome(pose.jaw + alpha).edge() {
                Some(e) => Ok(Pose {
                    face: pose.face,
                    jaw: push.flush_jaw_angle(e),
                    edge: Some(e),
                }),
                None => Err(format!(
                    "push {alpha:.6} from face {} jaw {:.6} is a tie",
                    pose.face.0, pose.jaw
                )),
            },
            Action::Tilt { theta, .. } => {
                let edge = pose.edge.ok_or_else(|| {
                    format!("tilt on face {} with no edge along the jaw", pose.face.0)
                })?;
                let land = self.model.landscape();
                let out = self
                    .tilts
                    .entry((pose.face.0, edge, theta.to_bits()))
                    .or_insert_with(|| tilt(land, pose.face, edge, theta));
                match out {
                    TiltOutcome::Stays => Ok(pose),
                    TiltOutcome::Tie => Err(format!(
                        "tilt {theta:.6} about edge {edge} of face {} is a tie",
                        pose.face.0
                    )),
                    TiltOutcome::Tips(landing) => {
                        let (Some(face), Some(turn)) = (landing.face, landing.turn) else {
                            return Err(format!(
                                "tilt {theta:.6} about edge {edge} of face {} ends undecided",
                                pose.face.0
                            ));
                        };
                        // With an edge along the jaw the pose is that edge's flush pose.
                        let jaw = match (landing.edge, self.model.slot_of[face.0]) {
                            (Some(e), Some(s)) => self.model.faces[s].push.flush_jaw_angle(e),
                            _ => turn + std::f64::consts::PI,
                        };
                        Ok(Pose {
                            face,
                            jaw,
                            edge: landing.edge,
                        })
                    }
                }
            }
            Action::Squeeze { alpha, .. } => {
                let sq = self.model.faces[slot].squeeze.as_ref().ok_or_else(|| {
                    format!("face {} has a degenerate squeeze function", pose.face.0)
                })?;
                let (i, jaw) = sq.settle(pose.jaw + alpha).ok_or_else(|| {
                    format!(
                        "squeeze {alpha:.6} from face {} jaw {:.6} is a tie",
                        pose.face.0, pose.jaw
                    )
                })?;
                let edge = sq.edge_on_jaw(i, jaw, &push.normals);
                Ok(Pose {
                    face: pose.face,
                    jaw: edge.map_or(jaw, |e| push.flush_jaw_angle(e)),
                    edge,
                })
            }
        }
    }

    fn replay(&mut self, start: Pose, steps: &[Action], fraction: f64) -> Result<Pose, String> {
        let mut pose = start;
        for a in steps {
            pose = self.step(pose, &a.at_fraction(fraction))?;
        }
        Ok(pose)
    }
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
    goal: (FaceId, usize),
    samples: usize,
) -> Verification {
    let mut r = Replayer {
        model,
        tilts: FastMap::default(),
    };
    let land = model.landscape();
    let matches_goal = |p: &Pose| {
        p.edge.is_some_and(|e| {
            group.elements.iter().any(|g| {
                g.face_map[goal.0 .0] == p.face
                    && group.map_edge(g, &land.faces, goal.0, goal.1) == e
            })
        })
    };
    let mut failures = 0;
    let mut first_failure = None;
    // The message is built only for the first failure: a wrong plan fails millions of samples.
    let mut fail = |why: &dyn Fn() -> String, first: &mut Option<String>| {
        failures += 1;
        if first.is_none() {
            *first = Some(why());
        }
    };
    // Memo: (face, edge after the first push) → whether its replays all reach the goal.
    let mut memo: FastMap<(usize, usize), bool> = FastMap::default();
    let mut discrete = 0;
    let check = |r: &mut Replayer, face: FaceId, e: usize, first: &mut Option<String>| -> bool {
        let slot = model.slot_of[face.0].expect("a start is on a stable face");
        let start = Pose {
            face,
            jaw: model.faces[slot].push.flush_jaw_angle(e),
            edge: Some(e),
        };
        let mut ok = true;
        for fraction in [0.5, 0.25, 0.75] {
            match r.replay(start, steps, fraction) {
                Ok(end) if matches_goal(&end) => {}
                Ok(end) => {
                    ok = false;
                    first.get_or_insert(format!(
                        "from face {} edge {e} (steps at {fraction} of their intervals): ends on face {} edge {:?}, not the final state",
                        face.0, end.face.0, end.edge
                    ));
                }
                Err(why) => {
                    ok = false;
                    first.get_or_insert(format!("from face {} edge {e}: {why}", face.0));
                }
            }
        }
        ok
    };
    for f in &model.faces {
        for &e in &f.push.stable_edges {
            discrete += 1;
            let ok = check(&mut r, f.face, e, &mut first_failure);
            memo.insert((f.face.0, e), ok);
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
            let Some(e) = f.push.outcome(psi).edge() else {
                ties += 1;
                continue;
            };
            let ok = match memo.get(&(f.face.0, e)) {
                Some(&ok) => ok,
                None => {
                    let ok = check(&mut r, f.face, e, &mut first_failure);
                    memo.insert((f.face.0, e), ok);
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
