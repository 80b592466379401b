//! Monte Carlo check of a linearised margin against the real, non-linear mechanics.
//!
//! Each draw perturbs every jaw rotation by e_k, every tilt by η_k, the centre of mass by Δc and,
//! when modelled, every resting-polygon vertex by an in-plane displacement of length f·δ
//! (`displaced`), then replays the plan as the planner's own verification
//! ([`crate::plan::verify_plan`]) would, through the one replay of the mechanics
//! ([`crate::replay`]): a new [`Landscape`] at the perturbed centre of mass (so new table frames,
//! push functions, transitional angles and tilt outcomes), and every step with its perturbed
//! parameter (each command within its own error: a push or squeeze sees α_i + e_i, a tilt
//! θ_i + η_i, as the device's accuracy is defined, [`crate::device`]). The replay computes only
//! what it meets. A draw **succeeds** when every initial state of the perturbed part ends on the
//! plan's final pose (up to the nominal part's symmetry).
//!
//! **Sampling on the boundary.** The draws lie on the boundary of the scaled error set: every
//! e_k = ±f·ε_α and η_k = ±f·ε_θ with independent fair signs, and Δc uniform on the sphere of
//! radius f·ρ. A linear condition's worst case is attained there, so interior draws would test
//! the linearisation less (and almost never fail at 1.2 ×).
//!
//! Draws come from one `ChaCha8Rng` seeded with `MarginOptions::seed`, generated serially, and are
//! evaluated in parallel with rayon with results kept in draw order: the rates are identical for
//! any thread count. A [`Deadline`] is looked at before every draw; once it has passed the
//! remaining draws are skipped and the check returns [`Expired`] instead of rates from fewer
//! draws.

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::Serialize;

use super::MarginOptions;
use crate::deadline::{Deadline, Expired};
use crate::device::Device;
use crate::hull::{FaceId, VertexId};
use crate::plan::{verify_plan_to, Action, PlanModel, PlanOptions, Step, StepKind, SymmetryGroup};
use crate::pose::Landscape;
use crate::replay::{Command, LandingTurn, Pose, Replay};

/// The margin being checked, per error kind (radians, radians, part units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorSize {
    /// ε_α.
    pub alpha: f64,
    /// ε_θ.
    pub theta: f64,
    /// ρ.
    pub com: f64,
    /// δ (0: vertices exact).
    pub vertex: f64,
}

/// Result of the check (the `monte_carlo` object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Share of draws at `inside_factor` × the margin that succeed (should be 1).
    pub inside_success_rate: f64,
    /// Share of draws at `outside_factor` × the margin that fail (should be > 0).
    pub outside_failure_rate: f64,
    /// Draws per factor.
    pub draws: usize,
    /// The inside factor (0.99 by default).
    pub inside_factor: f64,
    /// The outside factor (1.2 by default).
    pub outside_factor: f64,
}

/// One set of errors.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// e_k per step (0 for tilts), the initial push's included.
    pub jaw: Vec<f64>,
    /// η_k per step (0 for pushes).
    pub tilt: Vec<f64>,
    /// Δc, part frame.
    pub com: Vector3<f64>,
    /// Seed of this draw's vertex displacements (None when vertices are exact): each vertex of
    /// each resting polygon moves by f·δ in a uniform in-plane direction (`displaced`).
    pub vertex_seed: Option<u64>,
    /// f·δ.
    pub vertex: f64,
}

/// One draw of an execution by a device of accuracy `jaw` and `tilt` (radians) on a part whose
/// centre of mass is known to within `com` (part units): every jaw turn's and tilt's error
/// uniform within ±its accuracy, the centre of mass uniform in the ball of radius `com`, vertices
/// exact. What "a plan at accuracy a survives every execution" draws from (unlike [`draws`],
/// which draws on the boundary of an error set).
pub fn uniform_draw(steps: &[Step], jaw: f64, tilt: f64, com: f64, rng: &mut impl Rng) -> Draw {
    let n = steps.len();
    let (mut jaw_errors, mut tilt_errors) = (vec![0.0; n], vec![0.0; n]);
    for (i, s) in steps.iter().enumerate().skip(1) {
        match s.action {
            StepKind::Tilt => tilt_errors[i] = rng.random_range(-tilt..=tilt),
            StepKind::Push | StepKind::Squeeze => jaw_errors[i] = rng.random_range(-jaw..=jaw),
        }
    }
    // Uniform in the unit ball by rejection from its cube.
    let unit = loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0));
        if v.norm() <= 1.0 {
            break v;
        }
    };
    Draw {
        jaw: jaw_errors,
        tilt: tilt_errors,
        com: unit * com,
        vertex_seed: None,
        vertex: 0.0,
    }
}

/// `n` boundary draws of the error set `factor × eps` (see the module doc).
pub fn draws(
    steps: &[Step],
    eps: &ErrorSize,
    factor: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Draw> {
    let sign = |rng: &mut ChaCha8Rng| if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    (0..n)
        .map(|_| {
            let mut jaw = vec![0.0; steps.len()];
            let mut tilt = vec![0.0; steps.len()];
            for (i, s) in steps.iter().enumerate() {
                match s.action {
                    StepKind::Push | StepKind::Squeeze => jaw[i] = sign(rng) * factor * eps.alpha,
                    StepKind::Tilt => tilt[i] = sign(rng) * factor * eps.theta,
                }
            }
            let dir = loop {
                let v = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
                // A zero vector has probability zero; redraw rather than divide by it.
                if let Some(u) = v.try_normalize(0.0) {
                    break u;
                }
            };
            // Drawn only when modelled, so the other errors' draws do not change with it.
            let vertex_seed = (eps.vertex > 0.0).then(|| rng.random::<u64>());
            Draw {
                jaw,
                tilt,
                com: dir * factor * eps.com,
                vertex_seed,
                vertex: factor * eps.vertex,
            }
        })
        .collect()
}

/// The plan's commands as executed under `draw` (each step's parameter plus its own error; a
/// tilt kept within (0, `max_tilt`], the device's range), the initial push left out.
pub fn perturbed_commands(steps: &[Step], draw: &Draw, max_tilt: f64) -> Vec<Command> {
    steps
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, s)| match s.action {
            StepKind::Push => Command::Push(s.angle + draw.jaw[i]),
            StepKind::Squeeze => Command::Squeeze(s.angle + draw.jaw[i]),
            StepKind::Tilt => {
                Command::Tilt((s.angle + draw.tilt[i]).clamp(f64::MIN_POSITIVE, max_tilt))
            }
        })
        .collect()
}

/// The plan's actions as executed under `draw`: each a degenerate interval, so a replay applies
/// exactly the perturbed parameter ([`perturbed_commands`] as planner actions).
pub fn perturbed_actions(steps: &[Step], draw: &Draw, max_tilt: f64) -> Vec<Action> {
    perturbed_commands(steps, draw, max_tilt)
        .into_iter()
        .map(|c| match c {
            Command::Push(a) => Action::Push {
                alpha: a,
                interval: [a, a],
            },
            Command::Squeeze(a) => Action::Squeeze {
                alpha: a,
                interval: [a, a],
            },
            Command::Tilt(t) => Action::Tilt {
                theta: t,
                interval: [t, t],
            },
        })
        .collect()
}

/// Whether the plan still reaches `goal` (face, hull vertex starting the flush edge) under `draw`.
///
/// This is `verify_plan(&PlanModel::nominal(&perturbed, identity, …)?, group, actions, goal,
/// 1).ok` ([`succeeds_by_verification`]) computed with the replay alone, with the same answer:
/// * the model would fail to build exactly when a stable face's push function fails or no face
///   is stable: then the draw fails;
/// * the verification replays every (stable face, stable edge) start at three points of every
///   step's interval, but the perturbed steps have degenerate intervals, so the three replays are
///   one; its one dense sample per face lands on a stable edge, a start already replayed; with
///   a release yaw it replays them again with every landing turned by it one way and the other,
///   and so does this;
/// * starts that reach the same pose share the rest of their replay (the belief is replayed, not
///   each start), and the first failing pose decides the draw.
///
/// The goal's images are those of the nominal part's symmetry, found on the nominal faces and
/// looked up in the perturbed part by hull vertex (a perturbed part is not symmetric).
pub fn succeeds(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, VertexId),
    group: &SymmetryGroup,
    draw: &Draw,
    device: &Device,
) -> bool {
    let perturbed = displaced(land, land.with_com(land.com + draw.com).as_executed(), draw);
    let mut replay = Replay::new(&perturbed, device);
    let Ok(starts) = replay.initial_poses() else {
        return false;
    };
    if starts.is_empty() {
        return false;
    }
    let goals = goal_images(land, goal, group);
    let matches_goal = |p: &Pose| {
        p.edge.is_some_and(|e| {
            let v = perturbed.faces[p.face.0].edge_vertices(e)[0];
            goals.binary_search(&(p.face, v)).is_ok()
        })
    };
    let commands = perturbed_commands(steps, draw, device.max_tilt);
    // The landings after tilts as the model puts them, then turned by the whole release yaw one
    // way and the other, as the verification replays them.
    let turns = std::iter::once(0.0).chain(LandingTurn::extremes(device.release_yaw));
    turns.into_iter().all(|per_landing| {
        let mut belief = starts.clone();
        let mut turn = LandingTurn::new(per_landing);
        for &c in &commands {
            let mut next = Vec::with_capacity(belief.len());
            for &p in &belief {
                match replay.step_turned(p, c, turn) {
                    Ok(q) => next.push(q),
                    Err(_) => return false,
                }
            }
            turn = turn.after(c);
            // Equal poses have equal futures: replay each once.
            next.sort_unstable_by_key(|p| (p.face.0, p.edge, p.jaw.to_bits()));
            next.dedup_by_key(|p| (p.face.0, p.edge, p.jaw.to_bits()));
            belief = next;
        }
        belief.iter().all(matches_goal)
    })
}

/// (face, hull vertex starting the edge) of every image of `goal` (face, hull vertex) under the
/// nominal part's `group`, sorted.
fn goal_images(
    land: &Landscape,
    goal: (FaceId, VertexId),
    group: &SymmetryGroup,
) -> Vec<(FaceId, VertexId)> {
    let Some(edge) = land.faces[goal.0 .0].edge_from(goal.1) else {
        return Vec::new();
    };
    let mut out: Vec<(FaceId, VertexId)> = group
        .pose_images(&land.faces, goal.0, edge)
        .into_iter()
        .map(|(face, e)| (face, land.faces[face.0].edge_vertices(e)[0]))
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// [`succeeds`] the direct way: the perturbed part's whole [`PlanModel`] and the planner's
/// [`crate::plan::verify_plan`]. The reference the belief replay is tested against.
pub fn succeeds_by_verification(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, VertexId),
    group: &SymmetryGroup,
    draw: &Draw,
    device: &Device,
) -> bool {
    let perturbed = displaced(land, land.with_com(land.com + draw.com).as_executed(), draw);
    let Ok(model) = PlanModel::nominal(
        &perturbed,
        &SymmetryGroup::identity(land.hull),
        &PlanOptions::default()
            .device(*device)
            .squeeze(super::squeezes(steps)),
    ) else {
        return false;
    };
    if perturbed.faces[goal.0 .0].edge_from(goal.1).is_none() {
        return false;
    }
    // The goal as the nominal group sees it, in the perturbed part's faces.
    let goals = goal_images(land, goal, group);
    let matches_goal = |p: &Pose| {
        p.edge.is_some_and(|e| {
            let v = perturbed.faces[p.face.0].edge_vertices(e)[0];
            goals.binary_search(&(p.face, v)).is_ok()
        })
    };
    // One dense sample: after the first push every dense start is a discrete state, which the
    // verification replays anyway.
    verify_plan_to(
        &model,
        &perturbed_actions(steps, draw, device.max_tilt),
        &matches_goal,
        1,
    )
    .ok
}

/// `perturbed` with every resting polygon's vertices moved as `draw` says (unchanged without
/// vertex displacements). A displacement belongs to a (face, hull vertex) pair, so it is the
/// same whatever vertex a polygon starts with.
pub fn displaced<'h>(
    land: &Landscape<'h>,
    mut perturbed: Landscape<'h>,
    draw: &Draw,
) -> Landscape<'h> {
    let Some(seed) = draw.vertex_seed else {
        return perturbed;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let band = *land.band();
    for (nominal, face) in land.faces.iter().zip(perturbed.faces.iter_mut()) {
        let moves: Vec<Vector2<f64>> = nominal
            .hull_vertices
            .iter()
            .map(|_| {
                let a = rng.random::<f64>() * std::f64::consts::TAU;
                Vector2::new(a.cos(), a.sin()) * draw.vertex
            })
            .collect();
        let polygon = face
            .polygon
            .iter()
            .zip(&face.hull_vertices)
            .map(|(p, v)| {
                let k = nominal.hull_vertices.iter().position(|w| w == v);
                p + k.map_or(Vector2::zeros(), |k| moves[k])
            })
            .collect();
        *face = face.with_polygon(polygon, &band);
    }
    perturbed
}

/// Runs both checks of the module doc with `options.draws` draws each, or returns [`Expired`]
/// when `deadline` passes first (every draw runs otherwise: the rates are never from fewer).
pub fn check(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, VertexId),
    group: &SymmetryGroup,
    eps: &ErrorSize,
    options: &MarginOptions,
    deadline: &Deadline,
) -> Result<MonteCarlo, Expired> {
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let inside = draws(steps, eps, options.inside, options.draws, &mut rng);
    let outside = draws(steps, eps, options.outside, options.draws, &mut rng);
    let rate = |ds: &[Draw]| -> Result<f64, Expired> {
        let ok: Vec<bool> = ds
            .par_iter()
            .map(|d| {
                deadline.check()?;
                Ok(succeeds(land, steps, goal, group, d, &options.device))
            })
            .collect::<Result<_, Expired>>()?;
        Ok(ok.iter().filter(|&&b| b).count() as f64 / ds.len().max(1) as f64)
    };
    Ok(MonteCarlo {
        inside_success_rate: rate(&inside)?,
        outside_failure_rate: 1.0 - rate(&outside)?,
        draws: options.draws,
        inside_factor: options.inside,
        outside_factor: options.outside,
    })
}
