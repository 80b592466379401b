//! What a device can still do for a part it cannot orient, and why it cannot do more.
//!
//! When the search proves that no plan brings every pose into one (`not_orientable`), or runs out
//! of budget without one, an engineer still needs to know how close the device gets — to add a
//! reject, a trap or a second device — and what stops it. Three answers, all in the plan model
//! ([`super::model`]) at the device's accuracy:
//!
//! * **The partial plan** ([`PartialPlan`]): a plan that brings every pose into few final poses k,
//!   with each final pose's probability under the drop distribution (the solid-angle estimator,
//!   [`crate::pose::solid_angle`]). It is built by greedy pair merging that leaves dead pairs
//!   alone ([`super::search::merge_partially`], after Eppstein 1990), so k is an upper bound on
//!   the fewest; `k_lower_bound` is the size of a set of initial states no two of which any
//!   action sequence brings into one pose (found greedily among the dead pairs of the pair
//!   bounds), so `fewest` is true when the two meet. The plan is replayed like a found plan
//!   ([`super::verify_plan`]): every start must end in one of the k poses (up to symmetry).
//! * **The most probable single pose** ([`MostProbablePlan`]): a plan that ends as many initial
//!   states, by probability, in one pose — grown greedily from the most probable initial state,
//!   adding a state whenever [`super::search::merge_pairs`] can still merge the set; its
//!   probability counts every initial state whose replay ends there.
//! * **The mechanism** ([`ClosedClass`]): the closed classes of the state graph (every state and
//!   every action of the device), which no action sequence leaves (the bottom strongly connected
//!   components: Tarjan 1972, by petgraph). States of two different classes can never be brought
//!   together, so k is at least the number of classes that hold an initial state; each class's
//!   probability is that of the initial states in it. One class means the obstacle is a dead
//!   pair inside it (named in the result's `reason`), not a trap.
//!
//! Goldberg 1993 (*Orienting polygonal parts without sensors*) calls the final set of a plan its
//! *range*; a partial plan is a plan of smallest range that the greedy finds.

use std::time::{Duration, Instant};

use petgraph::graph::{DiGraph, NodeIndex};
use serde::Serialize;

use super::model::{Action, PlanModel, StateId, StateKind};
use super::search::{
    canonical, merge_pairs, merge_partially, shortest, BeliefModel, Budget, Choice, PairBounds,
    SearchStatus,
};
use super::symmetry::SymmetryGroup;
use super::verify::{verify_plan_to, Verification};
use super::{steps_of, PlanOptions, Step, StepKind, MAX_MERGE_STEPS};
use crate::hull::FaceId;
use crate::pose::EdgeId;
use crate::pose::Transform;
use crate::replay::Pose;
use crate::FastMap;

/// One pose a partial plan may end in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinalPose {
    /// Hull face resting on the table.
    pub face: FaceId,
    /// Edge of its table-frame polygon flush with the jaw (null when the part ends rolled, with
    /// a known turn but no edge along the jaw).
    pub edge: Option<EdgeId>,
    /// Probability of ending here: the drop probability of the initial states that end here
    /// (null when the pose probabilities could not be computed).
    pub probability: Option<f64>,
    /// Initial states (orbit representatives) that end here.
    pub initial_states: usize,
    /// The part's pose: the transform from the part frame to the jaw frame of `edge`
    /// ([`crate::pose`]); null with `edge`.
    pub transform: Option<Transform>,
}

/// A plan into the fewest final poses the greedy finds (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartialPlan {
    /// The plan, initial push first (same conventions as [`super::PlanResult::steps`]).
    pub steps: Vec<Step>,
    /// How it was found.
    pub method: PartialMethod,
    /// Number of final poses.
    pub k: usize,
    /// The final poses, most probable first.
    pub finals: Vec<FinalPose>,
    /// No plan ends in fewer poses: the largest of the size of a set of pairwise dead initial
    /// states, the number of closed classes holding an initial state, and (after an exhaustive
    /// search) the size of the smallest reachable belief.
    pub k_lower_bound: usize,
    /// Whether k meets the lower bound (no plan ends in fewer poses).
    pub fewest: bool,
    /// Drop probability that comes to rest on no stable face (marginal or shallow faces, cycles):
    /// not carried by any final pose.
    pub undecided: Option<f64>,
    /// Whether the replay of every start ([`super::verify_plan`]) ends in one of the final poses.
    pub verified: bool,
    /// The first replay that did not, described.
    pub first_failure: Option<String>,
    /// Plans into fewer poses that were found first but failed their replay, each with why
    /// (the model and the replay disagree on them; the plan above is the next candidate).
    pub rejected: Vec<String>,
}

/// How a partial plan was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PartialMethod {
    /// Greedy pair merging ([`merge_partially`]).
    PairMerging,
    /// A search for a belief of at most `k_lower_bound` states (a shortest plan to the fewest).
    Search,
}

/// The plan model with "at most k states" as its goal (a lone state must be flush, as for a
/// plan): what the search for a partial plan looks for.
struct AtMost<'m, 'l, 'h> {
    model: &'m PlanModel<'l, 'h>,
    k: usize,
}

impl BeliefModel for AtMost<'_, '_, '_> {
    type State = StateId;
    type Action = Action;
    fn actions(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        self.model.actions(belief, out)
    }
    fn apply(&self, action: &Action, s: StateId) -> Option<StateId> {
        self.model.apply(action, s)
    }
    fn is_goal(&self, belief: &[StateId]) -> bool {
        belief.len() <= self.k && (self.k > 1 || self.model.is_goal(belief))
    }
    fn images(
        &self,
        belief: &[StateId],
        choices: &[Choice<Action>],
        out: &mut Vec<Option<Vec<StateId>>>,
    ) {
        self.model.images(belief, choices, out)
    }
}

/// A plan that ends the part in one chosen pose as often as the greedy can (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MostProbablePlan {
    /// The plan, initial push first.
    pub steps: Vec<Step>,
    /// The pose it brings the part into, with the probability that it does.
    #[serde(rename = "final")]
    pub final_pose: FinalPose,
}

/// A closed class of states: no action sequence leaves it (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedClass {
    /// The stable faces of its states, increasing.
    pub faces: Vec<FaceId>,
    /// Its states (orbit representatives).
    pub states: usize,
    /// Initial states in it: a plan leaves at least one final pose per class that holds one.
    pub initial_states: usize,
    /// Whether it is one state for which no action of the device has a determinate effect
    /// (every push and tilt within the device's accuracy of a critical value): a belief holding
    /// it admits no action at all.
    pub no_decided_action: bool,
    /// Drop probability of the initial states in it (null without pose probabilities).
    pub probability: Option<f64>,
}

/// One state of a [`DeadPair`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairState {
    /// The hull face it rests on.
    pub face: FaceId,
    /// The edge flush with the jaw (null: rolled, a known turn but no edge along the jaw).
    pub edge: Option<EdgeId>,
}

/// What the device's actions of one kind do to a [`DeadPair`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairActions {
    /// The kind of action.
    pub kind: StepKind,
    /// Intervals of its parameter with one decided effect on both states.
    pub intervals: usize,
    /// Their total width, radians.
    pub decided: f64,
    /// The range of the parameter, radians: 2π for a push or a squeeze (the jaw's turn), the
    /// device's largest tilt for a tilt. The rest of it is undecided on one of the two states
    /// (within the device's accuracy, the jaw friction's band or the tolerances of one of its
    /// critical values, or a push that lifts the part).
    pub range: f64,
    /// Intervals that leave two states: the pair kept apart.
    pub apart: usize,
    /// Intervals that leave one state which is no goal (rolled, with no edge along the jaw, or
    /// on a face the part only may rest on).
    pub no_goal: usize,
}

/// Two initial states no action sequence brings into one (the proof that no plan exists), and
/// what each kind of action does to them: the actions that fail to separate them (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeadPair {
    /// The two states (orbit representatives).
    pub states: [PairState; 2],
    /// Per kind of action the device has, from the pair itself.
    pub actions: Vec<PairActions>,
}

/// The [`DeadPair`] of initial states `a` and `b` of `model`.
pub fn dead_pair(model: &PlanModel, (a, b): (StateId, StateId)) -> DeadPair {
    let state = |s: StateId| {
        let st = model.state(s);
        PairState {
            face: st.face,
            edge: st.edge(),
        }
    };
    let mut pair = vec![a, b];
    pair.sort_unstable();
    let mut choices = Vec::new();
    model.actions(&pair, &mut choices);
    let mut images = Vec::new();
    model.images(&pair, &choices, &mut images);
    let device = model.device();
    let kinds = [
        (StepKind::Push, model.allowed().push, std::f64::consts::TAU),
        (StepKind::Tilt, model.allowed().tilt, device.max_tilt),
        (
            StepKind::Squeeze,
            model.allowed().squeeze,
            std::f64::consts::TAU,
        ),
    ];
    let actions = kinds
        .into_iter()
        .filter(|&(_, allowed, _)| allowed)
        .map(|(kind, _, range)| {
            let mut out = PairActions {
                kind,
                intervals: 0,
                decided: 0.0,
                range,
                apart: 0,
                no_goal: 0,
            };
            for (c, image) in choices.iter().zip(&images) {
                if StepKind::of(&c.action) != kind {
                    continue;
                }
                // A candidate whose outcome on one of the two is undecided has no image.
                let Some(image) = image else { continue };
                let [lo, hi] = c.action.interval();
                out.intervals += 1;
                out.decided += hi - lo;
                match image.len() {
                    1 => out.no_goal += 1,
                    _ => out.apart += 1,
                }
            }
            out
        })
        .collect();
    DeadPair {
        states: [state(a), state(b)],
        actions,
    }
}

/// Everything [`without_plan`] works out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WithoutPlan {
    /// The partial plan, when the pair bounds were available.
    pub partial: Option<PartialPlan>,
    /// The most probable single pose and its plan, when the pair bounds were available.
    pub most_probable: Option<MostProbablePlan>,
    /// The closed classes of the state graph, most probable first (empty when the graph had
    /// more than [`MAX_GRAPH_STATES`] states and was not built).
    pub closed_classes: Vec<ClosedClass>,
    /// Probability of the initial states in no closed class (the device can move them into
    /// more than one).
    pub transient: Option<f64>,
    /// Why a part of this report is missing, if one is.
    pub note: Option<String>,
}

/// Most states of the state graph built for the closed classes.
pub const MAX_GRAPH_STATES: usize = 20_000;

/// Most initial states tried one by one for the most probable single pose.
const MAX_TRIES: usize = 64;

/// Drop probability of each initial state of `model` (orbit representatives): its face's share
/// `face_probability[face]` (indexed by hull face) split over the stable edges of the push
/// function that decides its pushes ([`FaceModel::deciding_push`](super::model::FaceModel::deciding_push))
/// by the widths of their basins of jaw angles.
pub fn initial_probabilities(model: &PlanModel, face_probability: &[f64]) -> FastMap<StateId, f64> {
    let mut out: FastMap<StateId, f64> = FastMap::default();
    for f in &model.faces {
        let Some(pf) = f.deciding_push() else {
            continue;
        };
        let widths: Vec<f64> = pf.basins.iter().map(|b| b[1] - b[0]).collect();
        let total: f64 = widths.iter().sum();
        let p = face_probability.get(f.face.0).copied().unwrap_or(0.0);
        for stop in f.starts() {
            let Some(k) = pf.stable_edges.iter().position(|&e| e == stop.edge) else {
                continue;
            };
            let share = if total > 0.0 { widths[k] / total } else { 0.0 };
            let rep = model.rep[stop.state.0 as usize];
            *out.entry(rep).or_default() += p * share;
        }
    }
    out
}

/// The report for a part without a plan (module doc). `bounds` are the pair bounds of the
/// initial belief when the search had them; `face_probability` the drop probability per hull
/// face when it could be computed. The partial merge and the growth of the most probable set
/// stop at `options.budget_seconds / 10` each (a safety net: they are polynomial), the latter also
/// at a quarter of the work budget.
pub fn without_plan(
    model: &PlanModel,
    group: &SymmetryGroup,
    bounds: Option<&PairBounds<StateId>>,
    face_probability: Option<&[f64]>,
    options: &PlanOptions,
) -> WithoutPlan {
    let initial = model.initial_belief();
    let probs = face_probability.map(|p| initial_probabilities(model, p));
    let undecided = face_probability.map(|p| {
        // A face whose footprint has no push function has no initial state: undecided too.
        let on_model: f64 = model
            .faces
            .iter()
            .filter(|f| f.deciding_push().is_some())
            .map(|f| p[f.face.0])
            .sum();
        (1.0 - on_model).max(0.0)
    });
    let time = Duration::from_secs_f64(options.budget_seconds / 10.0);
    let (closed_classes, transient) = closed_classes(model, &initial, probs.as_ref());
    let mut notes = Vec::new();
    if closed_classes.is_empty() {
        notes.push(format!(
            "the state graph has more than {MAX_GRAPH_STATES} states: its closed classes were not \
             worked out"
        ));
    }
    let closed_with_initial = closed_classes
        .iter()
        .filter(|c| c.initial_states > 0)
        .count();
    let (partial, most_probable) = match bounds {
        Some(b) => (
            Some(partial_plan(
                model,
                group,
                b,
                &initial,
                probs.as_ref(),
                undecided,
                closed_with_initial,
                options,
                time,
            )),
            most_probable(model, b, &initial, probs.as_ref(), options, time),
        ),
        None => {
            notes.push(
                "the pair bounds were out of the budget's reach (too many states): no partial plan"
                    .into(),
            );
            (None, None)
        }
    };
    WithoutPlan {
        partial,
        most_probable,
        closed_classes,
        transient,
        note: (!notes.is_empty()).then(|| notes.join("; ")),
    }
}

/// Where each initial state (with its probability) ends under `actions`; `None` for a state
/// whose outcome is undecided on the way.
fn ends(
    model: &PlanModel,
    actions: &[Action],
    initial: &[StateId],
) -> Vec<(StateId, Option<StateId>)> {
    initial
        .iter()
        .map(|&s| {
            let end = actions
                .iter()
                .try_fold(s, |state, a| BeliefModel::apply(model, a, state));
            (s, end)
        })
        .collect()
}

/// A final pose's description, the probability of the initial states ending in `state`.
fn final_pose(
    model: &PlanModel,
    state: StateId,
    ends: &[(StateId, Option<StateId>)],
    probs: Option<&FastMap<StateId, f64>>,
) -> FinalPose {
    let arriving: Vec<StateId> = ends
        .iter()
        .filter(|(_, e)| *e == Some(state))
        .map(|(s, _)| *s)
        .collect();
    let st = model.state(state);
    let land = model.landscape();
    FinalPose {
        face: st.face,
        edge: st.edge(),
        transform: st
            .edge()
            .map(|e| land.faces[st.face.0].jaw_transform(&land.com, e)),
        probability: probs.map(|p| {
            arriving
                .iter()
                .map(|s| p.get(s).copied().unwrap_or(0.0))
                .sum()
        }),
        initial_states: arriving.len(),
    }
}

/// The partial plan (module doc).
#[allow(clippy::too_many_arguments)] // one phase's inputs, each used once
fn partial_plan(
    model: &PlanModel,
    group: &SymmetryGroup,
    bounds: &PairBounds<StateId>,
    initial: &[StateId],
    probs: Option<&FastMap<StateId, f64>>,
    undecided: Option<f64>,
    closed_with_initial: usize,
    options: &PlanOptions,
    time: Duration,
) -> PartialPlan {
    let started = Instant::now();
    let (merged, _work) = merge_partially(model, initial, bounds, MAX_MERGE_STEPS, || {
        started.elapsed() > time
    });
    let merged_actions: Vec<Action> = merged.path.iter().map(|c| c.action).collect();
    let merged_goal = merged.goal;
    let mut actions = merged_actions.clone();
    let mut last = merged_goal.clone();
    let mut method = PartialMethod::PairMerging;
    let mut k_lower_bound = pairwise_dead(bounds, initial)
        .max(closed_with_initial)
        .max(1);
    // The greedy may stop short (a merge that leaves no action applicable to the whole belief):
    // a search for a belief of at most k_lower_bound states either meets it (the fewest, and by
    // a shortest plan), or explores every reachable belief and so knows the fewest exactly.
    if last.len() > k_lower_bound.max(2) {
        let budget = Budget {
            beliefs: options.budget_beliefs,
            time,
            work: options.budget_work.unwrap_or(u64::MAX) / 4,
        };
        // A search for one state is the plan search that already failed: two at least.
        let mut target = k_lower_bound.max(2);
        for _ in 0..2 {
            let out = shortest(&AtMost { model, k: target }, initial, &budget);
            match out.status {
                SearchStatus::Found => {
                    actions = out.path.iter().map(|c| c.action).collect();
                    last = out.goal;
                    method = PartialMethod::Search;
                    k_lower_bound = last.len();
                    break;
                }
                SearchStatus::Exhausted => {
                    // No reachable belief has target states or fewer: the smallest one is the
                    // fewest; the same space searched again for it gives a shortest plan there.
                    k_lower_bound = out.smallest.len();
                    if k_lower_bound >= last.len() {
                        break;
                    }
                    target = k_lower_bound;
                }
                SearchStatus::BudgetExhausted => break,
            }
        }
    }
    // The plan as found, then the greedy's, then the initial push alone (which leaves every
    // initial state where it is): the first that its replay confirms.
    let mut candidates = vec![(actions, last, method)];
    if method == PartialMethod::Search && merged_actions != candidates[0].0 {
        candidates.push((merged_actions, merged_goal, PartialMethod::PairMerging));
    }
    candidates.push((Vec::new(), initial.to_vec(), PartialMethod::PairMerging));
    let mut failures = Vec::new();
    let n = candidates.len();
    for (i, (actions, last, method)) in candidates.into_iter().enumerate() {
        let (finals, verification) =
            finals_of(model, group, &actions, &last, initial, probs, options);
        if verification.ok || i + 1 == n {
            return PartialPlan {
                steps: steps_of(&actions),
                method,
                k: finals.len(),
                fewest: finals.len() <= k_lower_bound,
                finals,
                k_lower_bound,
                undecided,
                verified: verification.ok,
                first_failure: verification.first_failure,
                rejected: failures,
            };
        }
        failures.push(format!(
            "a {}-step plan into {} poses failed its replay: {}",
            actions.len() + 1,
            last.len(),
            verification.first_failure.unwrap_or_default()
        ));
    }
    unreachable!("the last candidate is always returned")
}

/// The final poses of `actions` ending in the belief `last`, most probable first, and the replay
/// of every start: it must end in one of them, or an image of one under the symmetry.
fn finals_of(
    model: &PlanModel,
    group: &SymmetryGroup,
    actions: &[Action],
    last: &[StateId],
    initial: &[StateId],
    probs: Option<&FastMap<StateId, f64>>,
    options: &PlanOptions,
) -> (Vec<FinalPose>, Verification) {
    let ends = ends(model, actions, initial);
    let mut finals: Vec<FinalPose> = last
        .iter()
        .map(|&s| final_pose(model, s, &ends, probs))
        .collect();
    finals.sort_by(|a, b| {
        b.probability
            .unwrap_or(0.0)
            .total_cmp(&a.probability.unwrap_or(0.0))
            .then(a.face.cmp(&b.face))
            .then(a.edge.cmp(&b.edge))
    });
    let land = model.landscape();
    let mut accepted: Vec<(FaceId, Option<EdgeId>)> = Vec::new();
    for &s in last {
        let st = model.state(s);
        match st.kind {
            StateKind::Flush { edge } => accepted.extend(
                group
                    .pose_images(&land.faces, st.face, edge)
                    .into_iter()
                    .map(|(f, e)| (f, Some(e))),
            ),
            // A rolled pose is matched by its face: the replay's jaw turn is continuous.
            StateKind::Rolled { .. } => accepted.extend(
                group
                    .pose_images(&land.faces, st.face, EdgeId(0))
                    .into_iter()
                    .map(|(f, _)| (f, None)),
            ),
        }
    }
    // And every state the model counts as one of them (its orbit representative is one): on a
    // face that is round within the symmetry tolerance the edge map need not be an involution,
    // and the quotient is what the plan was found in.
    let last_set: crate::FastSet<StateId> = last.iter().copied().collect();
    for (i, st) in model.states.iter().enumerate() {
        if last_set.contains(&model.rep[i]) {
            accepted.push((st.face, st.edge()));
        }
    }
    let matches = |p: &Pose| {
        accepted
            .iter()
            .any(|&(f, e)| f == p.face && (e.is_none() || e == p.edge))
    };
    let verification = verify_plan_to(model, actions, &matches, options.dense_samples);
    (finals, verification)
}

/// The size of a set of initial states no two of which can be brought into one pose, grown
/// greedily from the states with the most dead partners (a clique of the dead-pair graph; the
/// largest one is NP-hard to find, any one is a lower bound on k).
fn pairwise_dead(bounds: &PairBounds<StateId>, initial: &[StateId]) -> usize {
    let dead = |a: &StateId, b: &StateId| bounds.pair(a, b).is_none();
    let mut order: Vec<(usize, StateId)> = initial
        .iter()
        .map(|a| (initial.iter().filter(|b| *b != a && dead(a, b)).count(), *a))
        .collect();
    order.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut clique: Vec<StateId> = Vec::new();
    for (_, s) in order {
        if clique.iter().all(|c| dead(c, &s)) {
            clique.push(s);
        }
    }
    clique.len()
}

/// The most probable single pose (module doc): the initial states by decreasing probability
/// (without probabilities: in state order), each kept when the set with it can still be merged.
fn most_probable(
    model: &PlanModel,
    bounds: &PairBounds<StateId>,
    initial: &[StateId],
    probs: Option<&FastMap<StateId, f64>>,
    options: &PlanOptions,
    time: Duration,
) -> Option<MostProbablePlan> {
    let p = |s: &StateId| probs.and_then(|p| p.get(s).copied()).unwrap_or(0.0);
    let mut order = initial.to_vec();
    order.sort_by(|a, b| p(b).total_cmp(&p(a)).then(a.cmp(b)));
    let started = Instant::now();
    let out_of_time = || started.elapsed() > time;
    let max_work = options.budget_work.unwrap_or(u64::MAX) / 4;
    let mut work = 0u64;
    let mut set = vec![*order.first()?];
    let mut best: Option<Vec<Action>> = Some(Vec::new());
    for &x in order.iter().skip(1).take(MAX_TRIES) {
        if out_of_time() || work >= max_work {
            break;
        }
        let candidate = canonical(set.iter().copied().chain([x]).collect());
        // A dead pair in the set: no merge to try.
        if bounds.bound(&candidate).is_none() {
            continue;
        }
        let (plan, w) = merge_pairs(model, &candidate, bounds, MAX_MERGE_STEPS, out_of_time);
        work += w;
        if let Some(plan) = plan {
            set = candidate;
            best = Some(plan.path.iter().map(|c| c.action).collect());
        }
    }
    let actions = best?;
    let ends = ends(model, &actions, initial);
    let last = ends
        .iter()
        .find(|(s, _)| *s == set[0])
        .and_then(|(_, e)| *e)?;
    Some(MostProbablePlan {
        steps: steps_of(&actions),
        final_pose: final_pose(model, last, &ends, probs),
    })
}

/// The closed classes of the state graph reachable from `initial` and the probability of the
/// initial states in none (module doc); no classes when the graph exceeds [`MAX_GRAPH_STATES`].
fn closed_classes(
    model: &PlanModel,
    initial: &[StateId],
    probs: Option<&FastMap<StateId, f64>>,
) -> (Vec<ClosedClass>, Option<f64>) {
    let mut graph: DiGraph<StateId, ()> = DiGraph::new();
    let mut node: FastMap<StateId, NodeIndex> = FastMap::default();
    let mut queue: Vec<StateId> = Vec::new();
    for &s in initial {
        node.insert(s, graph.add_node(s));
        queue.push(s);
    }
    let mut choices = Vec::new();
    while let Some(s) = queue.pop() {
        choices.clear();
        model.actions(&[s], &mut choices);
        let from = node[&s];
        let mut targets: Vec<StateId> = choices
            .iter()
            .filter_map(|c| BeliefModel::apply(model, &c.action, s))
            .collect();
        targets.sort_unstable();
        targets.dedup();
        for t in targets {
            let to = match node.get(&t) {
                Some(&n) => n,
                None => {
                    if graph.node_count() >= MAX_GRAPH_STATES {
                        return (Vec::new(), None);
                    }
                    let n = graph.add_node(t);
                    node.insert(t, n);
                    queue.push(t);
                    n
                }
            };
            graph.add_edge(from, to, ());
        }
    }
    let p = |s: &StateId| probs.map(|p| p.get(s).copied().unwrap_or(0.0));
    let is_initial: crate::FastSet<StateId> = initial.iter().copied().collect();
    let mut classes = Vec::new();
    let mut in_class = 0.0;
    for scc in petgraph::algo::tarjan_scc(&graph) {
        let members: crate::FastSet<NodeIndex> = scc.iter().copied().collect();
        let closed = scc
            .iter()
            .all(|&n| graph.neighbors(n).all(|m| members.contains(&m)));
        if !closed {
            continue;
        }
        let mut faces: Vec<FaceId> = scc.iter().map(|&n| model.state(graph[n]).face).collect();
        faces.sort_unstable();
        faces.dedup();
        let starts: Vec<StateId> = scc
            .iter()
            .map(|&n| graph[n])
            .filter(|s| is_initial.contains(s))
            .collect();
        let probability = probs.map(|_| starts.iter().filter_map(p).sum::<f64>());
        in_class += probability.unwrap_or(0.0);
        classes.push(ClosedClass {
            faces,
            states: scc.len(),
            initial_states: starts.len(),
            no_decided_action: scc.len() == 1 && graph.neighbors(scc[0]).next().is_none(),
            probability,
        });
    }
    classes.sort_by(|a, b| {
        b.probability
            .unwrap_or(0.0)
            .total_cmp(&a.probability.unwrap_or(0.0))
            .then(a.faces.cmp(&b.faces))
    });
    let total: Option<f64> = probs.map(|p| initial.iter().filter_map(|s| p.get(s)).sum());
    (classes, total.map(|t| (t - in_class).max(0.0)))
}
