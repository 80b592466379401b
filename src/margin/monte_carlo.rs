//! Monte Carlo check of a linearised margin against the real, non-linear mechanics.
//!
//! Each draw perturbs every jaw rotation by e_k, every tilt by η_k, the centre of mass by Δc and,
//! when modelled, every resting-polygon vertex by an in-plane displacement of length f·δ
//! ([`displaced`]), then replays the plan as the planner's own verification
//! ([`crate::plan::verify_plan`]) would on a new [`PlanModel`]: a new [`Landscape`] at the
//! perturbed centre of mass (so new table frames, push functions, transitional angles and tip
//! landings), and every step with its perturbed parameter (a push or squeeze sees α_i + e_i − e_p,
//! p the previous rotation). The replay is lazy ([`succeeds`]): it computes only the tips it
//! meets, with the verification's answer. A draw **succeeds** when every
//! initial state of the perturbed part ends on the plan's final pose (up to the nominal part's
//! symmetry).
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

use super::{identity_group, MarginOptions};
use crate::deadline::{Deadline, Expired};
use crate::hull::FaceId;
use crate::plan::{verify_plan, Action, PlanModel, PlanOptions, Step, StepKind, SymmetryGroup};
use crate::planar::{push_function, squeeze_function, PushFunction, SqueezeFunction};
use crate::pose::rolling::Landscape;
use crate::pose::Stability;
use crate::tip::{land_after_tip, tilt_past, transitional, Landing, TiltOutcome};
use crate::FastMap;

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
    /// each resting polygon moves by f·δ in a uniform in-plane direction ([`displaced`]).
    pub vertex_seed: Option<u64>,
    /// f·δ.
    pub vertex: f64,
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

/// The plan's actions as executed under `draw`: each a degenerate interval, so the replay
/// applies exactly the perturbed parameter.
pub fn perturbed_actions(steps: &[Step], draw: &Draw) -> Vec<Action> {
    let mut last_push = 0;
    let mut out = Vec::with_capacity(steps.len().saturating_sub(1));
    for (i, s) in steps.iter().enumerate() {
        if i == 0 {
            continue;
        }
        out.push(match s.action {
            StepKind::Push => {
                let a = s.angle + draw.jaw[i] - draw.jaw[last_push];
                last_push = i;
                Action::Push {
                    alpha: a,
                    interval: [a, a],
                }
            }
            StepKind::Squeeze => {
                // The part aligns with the actual gripper, as with a push.
                let a = s.angle + draw.jaw[i] - draw.jaw[last_push];
                last_push = i;
                Action::Squeeze {
                    alpha: a,
                    interval: [a, a],
                }
            }
            StepKind::Tilt => {
                let a = s.angle + draw.tilt[i];
                Action::Tilt {
                    theta: a,
                    interval: [a, a],
                }
            }
        });
    }
    out
}

/// Whether the plan still reaches `goal` (face, hull vertex starting the flush edge) under `draw`.
///
/// This is `verify_plan(&PlanModel::new(&perturbed, identity, …)?, group, actions, goal, 1).ok`
/// ([`succeeds_by_verification`]) computed lazily, with the same answer:
/// * the model would fail to build exactly when a stable face's push function fails or no face
///   is stable: then the draw fails;
/// * the verification replays every (stable face, stable edge) start at three points of every
///   step's interval, but the perturbed steps have degenerate intervals, so the three replays are
///   one; its one dense sample per face lands on a stable edge, a start already replayed;
/// * a replay needs only the push functions and the tilts ([`crate::tip::tilt`]) it meets, so
///   tips are computed for the (face, edge, θ) a replay reaches instead of for every edge of
///   every stable face (the model's tip table and rolled states), and the first failing pose
///   decides the draw;
/// * starts that reach the same pose share the rest of their replay (the belief is replayed, not
///   each start).
pub fn succeeds(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, usize),
    group: &SymmetryGroup,
    draw: &Draw,
    max_tilt: f64,
) -> bool {
    // The model's tilt limit only bounds the search's actions; the replay does not use it.
    let _ = max_tilt;
    let perturbed = displaced(land, land.with_com(land.com + draw.com), draw);
    let tol = perturbed.tolerances();
    let mut push: Vec<Option<PushFunction>> = vec![None; perturbed.faces.len()];
    let mut stable = Vec::new();
    for rf in perturbed
        .faces
        .iter()
        .filter(|f| f.stability == Stability::Stable)
    {
        let Ok(pf) = push_function(&rf.polygon, tol) else {
            return false;
        };
        push[rf.face.0] = Some(pf);
        stable.push(rf.face);
    }
    if stable.is_empty() {
        return false;
    }
    let Some(goal_edge) = perturbed.faces[goal.0 .0]
        .hull_vertices
        .iter()
        .position(|&v| v == goal.1)
    else {
        return false;
    };
    // Every fraction of a degenerate interval is its one value (`Action::at_fraction`).
    let actions: Vec<Action> = perturbed_actions(steps, draw)
        .iter()
        .map(|a| a.at_fraction(0.5))
        .collect();
    // The goal's images under the nominal part's symmetry, once: every final pose is looked up
    // among them (a large group made this the replay's largest cost). An element whose image
    // face lost the goal edge's vertex in the perturbed part (a displaced polygon convexified
    // differently) has no image.
    let mut goal_images: Vec<(FaceId, usize)> = group
        .elements
        .iter()
        .filter_map(|g| {
            let edge = group.try_map_edge(g, &perturbed.faces, goal.0, goal_edge)?;
            Some((g.face_map[goal.0 .0], edge))
        })
        .collect();
    goal_images.sort_unstable();
    let matches_goal = |face: FaceId, edge: Option<usize>| {
        edge.is_some_and(|e| goal_images.binary_search(&(face, e)).is_ok())
    };
    // Per (face, edge), flat: the transitional angle and reachability, and the landing, each
    // computed when a replay first needs it. Neither depends on the tilt, so the plan's tilts
    // about one edge share them.
    let first_edge: Vec<usize> = perturbed
        .faces
        .iter()
        .scan(0, |n, f| {
            let at = *n;
            *n += f.len();
            Some(at)
        })
        .collect();
    let n_edges = perturbed.faces.iter().map(|f| f.len()).sum();
    let mut transitions: Vec<Option<(f64, bool)>> = vec![None; n_edges];
    let mut landings: Vec<Option<Landing>> = vec![None; n_edges];
    // Squeeze functions as the planner's model takes them: none for a degenerate one.
    let mut squeezes: FastMap<usize, Option<SqueezeFunction>> = FastMap::default();
    // One replay step as the verification's replayer takes it; None where it fails.
    let mut step = |face: FaceId, jaw: f64, edge: Option<usize>, action: &Action| {
        let pf = push[face.0].as_ref()?;
        match *action {
            Action::Push { alpha, .. } => {
                let e = pf.outcome(jaw + alpha).edge()?;
                Some((face, pf.flush_jaw_angle(e), Some(e)))
            }
            Action::Squeeze { alpha, .. } => {
                let sq = squeezes
                    .entry(face.0)
                    .or_insert_with(|| {
                        squeeze_function(&perturbed.faces[face.0].polygon, tol)
                            .ok()
                            .filter(|sq| sq.degenerate.is_empty())
                    })
                    .as_ref()?;
                let (i, jaw) = sq.settle(jaw + alpha)?;
                let e = sq.edge_on_jaw(i, jaw, &pf.normals);
                Some((face, e.map_or(jaw, |e| pf.flush_jaw_angle(e)), e))
            }
            Action::Tilt { theta, .. } => {
                let edge = edge?;
                let at = first_edge[face.0] + edge;
                let (critical, reachable) = *transitions[at].get_or_insert_with(|| {
                    let (critical, _, reachable) = transitional(&perturbed, face, edge);
                    (critical, reachable)
                });
                let out = tilt_past(critical, reachable, theta, tol.angle, || {
                    landings[at]
                        .get_or_insert_with(|| land_after_tip(&perturbed, face, edge))
                        .clone()
                });
                match out {
                    TiltOutcome::Stays => Some((face, jaw, Some(edge))),
                    TiltOutcome::Tie => None,
                    TiltOutcome::Tips(landing) => {
                        let (to, turn) = (landing.face?, landing.turn?);
                        let jaw = match (landing.edge, push[to.0].as_ref()) {
                            (Some(e), Some(p)) => p.flush_jaw_angle(e),
                            _ => turn + std::f64::consts::PI,
                        };
                        Some((to, jaw, landing.edge))
                    }
                }
            }
        }
    };
    // Equal poses have equal futures (`step` is a function of the pose; its caches only memoise),
    // so the replay carries the set of distinct poses, the belief, instead of every start: a
    // plan collapses it within a few steps, and each later step is replayed once instead of once
    // per start. The answer is the per-start replay's: a start fails iff its pose fails.
    let mut belief: Vec<(FaceId, f64, Option<usize>)> = stable
        .iter()
        .flat_map(|&face| {
            let pf = push[face.0]
                .as_ref()
                .expect("stable faces have push functions");
            pf.stable_edges
                .iter()
                .map(move |&e| (face, pf.flush_jaw_angle(e), Some(e)))
        })
        .collect();
    // A pose with an edge along the jaw is fixed by (face, edge), its jaw angle being that edge's
    // flush angle: those are deduplicated by a stamp per (face, edge), the rare others (a squeeze
    // or landing with no edge along the jaw) by their exact jaw angle.
    let mut stamp = vec![usize::MAX; n_edges];
    for (k, a) in actions.iter().enumerate() {
        let mut next = Vec::with_capacity(belief.len());
        let mut loose = Vec::new();
        for &(f, jaw, edge) in &belief {
            match step(f, jaw, edge, a) {
                Some(pose @ (to, jaw, Some(e))) => {
                    debug_assert_eq!(jaw, push[to.0].as_ref().unwrap().flush_jaw_angle(e));
                    let at = first_edge[to.0] + e;
                    if stamp[at] != k {
                        stamp[at] = k;
                        next.push(pose);
                    }
                }
                Some(pose) => loose.push(pose),
                None => return false,
            }
        }
        loose.sort_unstable_by_key(|&(f, jaw, _)| (f.0, jaw.to_bits()));
        loose.dedup_by_key(|&mut (f, jaw, _)| (f.0, jaw.to_bits()));
        next.append(&mut loose);
        belief = next;
    }
    belief.iter().all(|&(f, _, edge)| matches_goal(f, edge))
}

/// [`succeeds`] the direct way: the perturbed part's whole [`PlanModel`] and the planner's
/// [`verify_plan`]. The reference the lazy replay is tested against.
pub fn succeeds_by_verification(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, usize),
    group: &SymmetryGroup,
    draw: &Draw,
    max_tilt: f64,
) -> bool {
    let perturbed = displaced(land, land.with_com(land.com + draw.com), draw);
    let Ok(model) = PlanModel::new(
        &perturbed,
        &identity_group(land.hull),
        &PlanOptions::default().max_tilt(max_tilt),
    ) else {
        return false;
    };
    let Some(edge) = perturbed.faces[goal.0 .0]
        .hull_vertices
        .iter()
        .position(|&v| v == goal.1)
    else {
        return false;
    };
    // One dense sample: after the first push every dense start is a discrete state, which the
    // verification replays anyway.
    verify_plan(
        &model,
        group,
        &perturbed_actions(steps, draw),
        (goal.0, edge),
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
    let band = land.tolerances().marginal * land.hull.diagonal;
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
        *face = face.with_polygon(polygon, band);
    }
    perturbed
}

/// Runs both checks of the module doc with `options.draws` draws each, or returns [`Expired`]
/// when `deadline` passes first (every draw runs otherwise: the rates are never from fewer).
pub fn check(
    land: &Landscape,
    steps: &[Step],
    goal: (FaceId, usize),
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
                Ok(succeeds(land, steps, goal, group, d, options.max_tilt))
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
