//! Shortest action sequences in the space of beliefs (sets of states), generic over a small
//! [`BeliefModel`] trait so that the same search serves the part model of [`super::model`] and the
//! brute-force checks of the tests.
//!
//! A **belief** is the set of states the part may be in; an action maps every state of the belief
//! deterministically, so it maps beliefs to beliefs (Goldberg 1993 §4, Berretty et al. 2002:
//! sensorless planning is a search in the power set of the states). Beliefs are kept canonical
//! (sorted, deduplicated state vectors) and memoised in a `HashMap`, so each is expanded once.
//!
//! The search is **uniform-cost** (Dijkstra) on labels `(cost, bottleneck)`, ordered by cost
//! ascending and, at equal cost, by the *bottleneck* — the narrowest parameter interval along the
//! path — descending. The order is isotone (extending two paths by the same action keeps their
//! order), so the first goal belief popped is a cheapest plan and, among the cheapest, one whose
//! smallest interval is widest. With unit costs (the default) the queue pops beliefs in
//! breadth-first layers, so this *is* the breadth-first search of the issue, with the interval
//! preference as the order inside a layer. Costs are integers so that "equally short" is exact.
//!
//! Complexity: O(E log V) queue operations for V beliefs reached and E candidate actions
//! generated; every generated action costs one [`BeliefModel::apply`] per state of the belief.

use std::cmp::Ordering;
use std::collections::hash_map::Entry;
use std::collections::BinaryHeap;
use std::fmt::Debug;
use std::hash::Hash;
use std::time::{Duration, Instant};

use crate::{FastMap, FastSet};

/// A deterministic sensorless model: states, the distinct actions applicable to a belief, their
/// effect on one state, and the goal test.
pub trait BeliefModel {
    /// One state of the part (small, copyable, totally ordered for canonical beliefs).
    type State: Copy + Ord + Hash + Debug;
    /// One action with its parameter.
    type Action: Clone + Debug;

    /// Appends to `out` every distinct action applicable to `belief` (a canonical state vector),
    /// with its cost and the width of the parameter interval that has the same effect.
    fn actions(&self, belief: &[Self::State], out: &mut Vec<Choice<Self::Action>>);

    /// The state `state` is in after `action`, or `None` when the outcome is undecided (a tie)
    /// or the action does not apply to this state; such an action is then not applicable to any
    /// belief containing the state.
    fn apply(&self, action: &Self::Action, state: Self::State) -> Option<Self::State>;

    /// Whether `belief` (canonical, non-empty) is a goal.
    fn is_goal(&self, belief: &[Self::State]) -> bool;

    /// Appends to `out` the [`image`] of `belief` under each of `choices`, in order. A model may
    /// compute them together faster (the images of one belief under neighbouring actions share
    /// most of their outcomes); the result must be the same.
    fn images(
        &self,
        belief: &[Self::State],
        choices: &[Choice<Self::Action>],
        out: &mut Vec<Option<Vec<Self::State>>>,
    ) where
        Self: Sized,
    {
        out.extend(choices.iter().map(|c| image(self, &c.action, belief)));
    }
}

/// One candidate action for a belief.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice<A> {
    /// The action, its parameter at the centre of its interval.
    pub action: A,
    /// Cost of performing it (positive).
    pub cost: u32,
    /// Width of the interval of parameters with the same effect on the belief (robustness).
    pub width: f64,
}

/// Limits on one search. A search that hits a limit reports
/// [`SearchStatus::BudgetExhausted`], never "impossible".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Largest number of beliefs expanded.
    pub beliefs: usize,
    /// Wall-clock limit.
    pub time: Duration,
    /// Largest number of state transitions ([`BeliefModel::apply`] calls) computed: the search's
    /// unit of work, a limit that does not depend on the machine or its load (`u64::MAX`: none).
    pub work: u64,
}

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchStatus {
    /// A goal belief was reached; the path is a cheapest one.
    Found,
    /// Every reachable belief was expanded and none is a goal.
    Exhausted,
    /// A limit of the [`Budget`] was hit first.
    BudgetExhausted,
}

/// The result of [`shortest`].
#[derive(Debug, Clone)]
pub struct SearchOutcome<S, A> {
    /// How the search ended.
    pub status: SearchStatus,
    /// The actions from the initial belief to the goal (empty unless found, or when the initial
    /// belief is already a goal).
    pub path: Vec<Choice<A>>,
    /// Total cost of `path`.
    pub cost: u64,
    /// The goal belief reached (empty unless found).
    pub goal: Vec<S>,
    /// Number of beliefs expanded (actions generated for them).
    pub expanded: usize,
    /// State transitions computed (the unit of [`Budget::work`]).
    pub work: u64,
    /// Number of distinct beliefs reached.
    pub reached: usize,
    /// A smallest belief reached (the first found of the smallest size).
    pub smallest: Vec<S>,
    /// A lower bound on the cost of every plan: the cost found, or for a search stopped by its
    /// budget the cost plus bound of the last belief taken from the queue (beliefs leave the
    /// queue in nondecreasing order of it, and a goal's is its cost).
    pub lower_bound: u64,
}

struct Node<S, A> {
    belief: Vec<S>,
    cost: u64,
    bound: u64,
    bottleneck: f64,
    parent: Option<(usize, Choice<A>)>,
    closed: bool,
}

/// Queue entry: smaller cost + bound first, then wider bottleneck, then earlier node
/// (determinism).
struct Entry_ {
    key: u64,
    bottleneck: f64,
    node: usize,
}

impl PartialEq for Entry_ {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry_ {}
impl PartialOrd for Entry_ {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry_ {
    // BinaryHeap is a max-heap: the "greatest" entry is the one to pop first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .cmp(&self.key)
            .then(self.bottleneck.total_cmp(&other.bottleneck))
            .then(other.node.cmp(&self.node))
    }
}

/// Canonical form of a belief: sorted, without duplicates.
pub fn canonical<S: Ord>(mut belief: Vec<S>) -> Vec<S> {
    belief.sort_unstable();
    belief.dedup();
    belief
}

/// Applies `action` to every state of `belief`; `None` if it is undecided for any state.
pub fn image<M: BeliefModel>(
    model: &M,
    action: &M::Action,
    belief: &[M::State],
) -> Option<Vec<M::State>> {
    let mut out = Vec::with_capacity(belief.len());
    for &s in belief {
        out.push(model.apply(action, s)?);
    }
    Some(canonical(out))
}

/// Cheapest action sequence from `initial` to a goal belief, preferring at equal cost the widest
/// smallest interval (see the module doc).
///
/// Arguments: the model, the initial belief (any order, duplicates allowed), the budget.
///
/// Returns: the status, the path and search statistics. A goal initial belief gives an empty path.
///
/// Complexity: see the module doc.
///
/// # Example
/// ```
/// use sensorless::plan::search::{shortest, BeliefModel, Budget, Choice, SearchStatus};
/// // States 0..8 on a line; action "left" moves every state one step towards 0 (0 stays).
/// struct Line;
/// impl BeliefModel for Line {
///     type State = u8;
///     type Action = ();
///     fn actions(&self, _: &[u8], out: &mut Vec<Choice<()>>) {
///         out.push(Choice { action: (), cost: 1, width: 1.0 });
///     }
///     fn apply(&self, _: &(), s: u8) -> Option<u8> { Some(s.saturating_sub(1)) }
///     fn is_goal(&self, b: &[u8]) -> bool { b.len() == 1 }
/// }
/// let budget = Budget { beliefs: 100, time: std::time::Duration::from_secs(1), work: u64::MAX };
/// let out = shortest(&Line, &[0, 3, 7], &budget);
/// assert_eq!(out.status, SearchStatus::Found);
/// assert_eq!(out.path.len(), 7);
/// ```
pub fn shortest<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    budget: &Budget,
) -> SearchOutcome<M::State, M::Action> {
    shortest_guided(model, initial, budget, |_| Some(0))
}

/// [`shortest`] guided by a **consistent lower bound** `bound(belief)` on the cost still needed
/// (A*; `None` declares the belief a dead end, which is pruned). With a consistent bound the
/// result is the same as [`shortest`]'s: a cheapest plan, widest smallest interval among those.
/// [`PairBounds`] provides one for any model.
pub fn shortest_guided<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    budget: &Budget,
    bound: impl Fn(&[M::State]) -> Option<u64>,
) -> SearchOutcome<M::State, M::Action> {
    let start = Instant::now();
    let initial = canonical(initial.to_vec());
    let mut index: FastMap<Vec<M::State>, usize> = FastMap::default();
    let mut nodes: Vec<Node<M::State, M::Action>> = Vec::new();
    let mut heap = BinaryHeap::new();
    index.insert(initial.clone(), 0);
    let mut smallest = initial.clone();
    let h0 = bound(&initial);
    nodes.push(Node {
        belief: initial,
        cost: 0,
        bound: h0.unwrap_or(0),
        bottleneck: f64::INFINITY,
        parent: None,
        closed: false,
    });
    if h0.is_some() {
        heap.push(Entry_ {
            key: h0.unwrap_or(0),
            bottleneck: f64::INFINITY,
            node: 0,
        });
    }
    let mut expanded = 0usize;
    let mut work = 0u64;
    let mut choices = Vec::new();
    let mut status = SearchStatus::Exhausted;
    let mut goal_node = None;
    let mut lower_bound = 0;
    while let Some(Entry_ {
        key,
        bottleneck,
        node,
    }) = heap.pop()
    {
        let cost = nodes[node].cost;
        // Stale entry: a better label was pushed later, or the node is done.
        if nodes[node].closed
            || cost + nodes[node].bound != key
            || nodes[node].bottleneck != bottleneck
        {
            continue;
        }
        nodes[node].closed = true;
        lower_bound = key;
        if model.is_goal(&nodes[node].belief) {
            status = SearchStatus::Found;
            goal_node = Some(node);
            break;
        }
        if expanded >= budget.beliefs || start.elapsed() > budget.time {
            status = SearchStatus::BudgetExhausted;
            break;
        }
        choices.clear();
        model.actions(&nodes[node].belief, &mut choices);
        // An expansion is started only if its whole work fits, so the work limit is exact.
        let cost_of_expansion = (choices.len() * nodes[node].belief.len()) as u64;
        if work.saturating_add(cost_of_expansion) > budget.work {
            status = SearchStatus::BudgetExhausted;
            break;
        }
        work += cost_of_expansion;
        expanded += 1;
        // One expansion of a large belief can outlast the whole budget: the clock is also looked
        // at while its images are computed.
        let out_of_time = || start.elapsed() > budget.time;
        let Some(images) = undominated(model, &nodes[node].belief, &mut choices, out_of_time)
        else {
            status = SearchStatus::BudgetExhausted;
            break;
        };
        for (choice, next) in choices.drain(..).zip(images) {
            let Some(next) = next else {
                continue;
            };
            let c = cost + u64::from(choice.cost);
            let w = bottleneck.min(choice.width);
            let better = |n: &Node<M::State, M::Action>| {
                !n.closed && (c < n.cost || (c == n.cost && w > n.bottleneck))
            };
            let id = match index.entry(next) {
                Entry::Occupied(e) => {
                    let id = *e.get();
                    if !better(&nodes[id]) {
                        continue;
                    }
                    id
                }
                Entry::Vacant(e) => {
                    let id = nodes.len();
                    if e.key().len() < smallest.len() {
                        smallest = e.key().clone();
                    }
                    let h = bound(e.key());
                    nodes.push(Node {
                        belief: e.key().clone(),
                        cost: u64::MAX,
                        bound: h.unwrap_or(0),
                        bottleneck: f64::NEG_INFINITY,
                        parent: None,
                        // A dead end is reached but never expanded.
                        closed: h.is_none(),
                    });
                    e.insert(id);
                    if h.is_none() {
                        continue;
                    }
                    id
                }
            };
            nodes[id].cost = c;
            nodes[id].bottleneck = w;
            nodes[id].parent = Some((node, choice));
            heap.push(Entry_ {
                key: c + nodes[id].bound,
                bottleneck: w,
                node: id,
            });
        }
    }
    let mut path = Vec::new();
    let (mut goal, mut total) = (Vec::new(), 0);
    if let Some(g) = goal_node {
        goal = nodes[g].belief.clone();
        total = nodes[g].cost;
        let mut at = g;
        while let Some((p, choice)) = nodes[at].parent.take() {
            path.push(choice);
            at = p;
        }
        path.reverse();
    }
    SearchOutcome {
        status,
        path,
        cost: total,
        goal,
        expanded,
        work,
        reached: nodes.len(),
        smallest,
        lower_bound,
    }
}

/// The images of `belief` under `choices` (`None` overall once `out_of_time` says so), with
/// `None` for undecided ones and for **dominated**
/// ones: an image that has another image as a proper subset, reached at no more cost and through
/// no narrower interval. Every plan from the larger belief also works from the smaller one (its
/// critical values are a subset, so each interval of the larger lies inside one of the smaller),
/// at no more cost and no narrower interval, so dropping it loses no better plan.
fn undominated<M: BeliefModel>(
    model: &M,
    belief: &[M::State],
    choices: &mut [Choice<M::Action>],
    out_of_time: impl Fn() -> bool,
) -> Option<Vec<Option<Vec<M::State>>>> {
    let mut images: Vec<Option<Vec<M::State>>> = Vec::with_capacity(choices.len());
    // The clock is looked at every 64 candidates: cheap next to the images, fine-grained enough
    // for any budget.
    for (k, chunk) in choices.chunks(64).enumerate() {
        if k > 0 && out_of_time() {
            return None;
        }
        let from = images.len();
        model.images(belief, chunk, &mut images);
        for img in &mut images[from..] {
            if img.as_deref() == Some(belief) {
                *img = None;
            }
        }
    }
    // The pairwise test is quadratic in the number of candidates: beyond this, keep them all.
    const MAX_DOMINANCE_CANDIDATES: usize = 512;
    if images.len() > MAX_DOMINANCE_CANDIDATES {
        return Some(images);
    }
    let mut order: Vec<usize> = (0..images.len()).filter(|&i| images[i].is_some()).collect();
    order.sort_by_key(|&i| images[i].as_ref().map_or(0, Vec::len));
    // A 64-bit summary of each image's states: a subset's summary has no bit its superset lacks,
    // which rules out most pairs before the element-wise test (the test dominated the search).
    let summary: Vec<u64> = images
        .iter()
        .map(|img| img.as_deref().map_or(0, state_bits))
        .collect();
    for (a, &j) in order.iter().enumerate() {
        let Some(big) = images[j].as_ref() else {
            continue;
        };
        let dominated = order[..a].iter().any(|&i| {
            images[i].as_ref().is_some_and(|small| {
                small.len() < big.len()
                    && summary[i] & !summary[j] == 0
                    && choices[i].cost <= choices[j].cost
                    && choices[i].width >= choices[j].width
                    && is_subset(small, big)
            })
        });
        if dominated {
            images[j] = None;
        }
    }
    Some(images)
}

/// One bit per state (by its hash), or-ed: `state_bits(a) & !state_bits(b) == 0` whenever a ⊆ b.
fn state_bits<S: Hash>(belief: &[S]) -> u64 {
    use std::hash::BuildHasher;
    let hasher = foldhash::fast::FixedState::default();
    belief
        .iter()
        .fold(0, |bits, s| bits | 1 << (hasher.hash_one(s) % 64))
}

/// Whether sorted `a` is a subset of sorted `b`.
fn is_subset<S: Ord>(a: &[S], b: &[S]) -> bool {
    let mut it = b.iter();
    a.iter().all(|x| it.by_ref().any(|y| y == x))
}

/// A plan, not necessarily a cheapest one, built by **merging pairs**: the classical argument
/// that a deterministic automaton is synchronising iff every pair of its states can be merged
/// (Černý 1964; Eppstein 1990, *Reset sequences for monotonic automata*, greedy algorithm),
/// carried to beliefs with the cheapest pair plans of `bounds`.
///
/// At each step the pair of the belief with the smallest finite bound d is chosen (the single
/// state when one is left and it is not yet a goal) and an action of the *belief* is applied that
/// takes that pair strictly closer to a goal; among those, the one with the smallest image, then
/// the closest pair, then the smallest bound of the image, then the widest interval. Because the
/// belief's critical values refine the pair's, such an action exists unless the pair's next
/// action is not applicable to another state of the belief (a tilt with a rolled state on board,
/// a tie of another state); then the next pair by d is tried. With the smallest pair always
/// chosen, (belief size, smallest d) decreases strictly at every step, so the walk ends; when a
/// fallback pair is used a revisited belief ends it instead.
///
/// Returns the actions with their cost and the goal belief, or `None` when no pair of a belief
/// can make progress, a pair is dead (`bounds` says why), `max_steps` is reached or
/// `out_of_time` says so; with the state transitions computed either way.
///
/// Complexity: per step one image of the belief per candidate action (like one expansion of
/// [`shortest_guided`]) plus O(|B|²) bound look-ups; the number of steps is at most the sum of
/// the pair bounds met, O(N · max d) for N states.
pub fn merge_pairs<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    bounds: &PairBounds<M::State>,
    max_steps: usize,
    out_of_time: impl Fn() -> bool,
) -> MergeOutcome<M::State, M::Action> {
    let mut walk = Walk::new(initial);
    let mut work = 0u64;
    let mut seen: FastSet<Vec<M::State>> = FastSet::default();
    let mut choices = Vec::new();
    while !model.is_goal(&walk.belief) {
        if walk.path.len() >= max_steps || out_of_time() || !seen.insert(walk.belief.clone()) {
            return (None, work);
        }
        let belief = &walk.belief;
        // The pairs still to merge, closest to a goal first (a lone non-goal state as its own
        // pair). A pair without a bound is dead or outside the closure: no plan from here.
        let mut pairs: Vec<(u64, M::State, M::State)> = Vec::new();
        let bound = |a: &M::State, b: &M::State| bounds.pair(a, b);
        if belief.len() == 1 {
            let Some(d) = bound(&belief[0], &belief[0]) else {
                return (None, work);
            };
            pairs.push((d, belief[0], belief[0]));
        }
        for (i, a) in belief.iter().enumerate() {
            for b in &belief[i + 1..] {
                let Some(d) = bound(a, b) else {
                    return (None, work);
                };
                pairs.push((d, *a, *b));
            }
        }
        pairs.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        choices.clear();
        model.actions(belief, &mut choices);
        let mut images: Vec<Option<Option<Vec<M::State>>>> = vec![None; choices.len()];
        let taken = pairs.iter().find_map(|&(d, a, b)| {
            step_toward(
                model,
                belief,
                &choices,
                &mut images,
                (d, a, b),
                bound,
                |img| bounds.bound(img),
                usize::MAX,
                &mut work,
            )
        });
        let Some(step) = taken else {
            return (None, work);
        };
        walk.take(&mut choices, &mut images, step.choice);
    }
    (Some(walk.finish()), work)
}

/// A **partial** plan by the same greedy pair merging as [`merge_pairs`], for a belief that
/// cannot be brought into one state: dead pairs are left alone instead of ending the walk, and
/// every other pair is merged while an action of the whole belief takes it closer, so the walk
/// ends in a belief of k states, every pair of which is dead or cannot be moved closer by any
/// action applicable to the belief (or in a goal, when one is reachable this way).
///
/// Each pair chosen (smallest finite bound first) is followed until its two states coincide (or
/// a lone non-goal state becomes a goal); a pair that stops half-way leaves the belief changed
/// and the choice starts again. A belief met twice at a choice ends the walk (the greedy may
/// otherwise cycle between two half-way pairs), as do `max_steps` and `out_of_time`.
///
/// Returns the plan to the final belief (its `goal` field holds the k states) and the state
/// transitions computed. k is an upper bound on the fewest final states of any plan, not a
/// proof of it: the caller compares it with a set of pairwise dead states.
///
/// Complexity: as [`merge_pairs`].
pub fn merge_partially<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    bounds: &PairBounds<M::State>,
    max_steps: usize,
    out_of_time: impl Fn() -> bool,
) -> (MergePlan<M::State, M::Action>, u64) {
    let mut walk = Walk::new(initial);
    let mut work = 0u64;
    let mut seen: FastSet<Vec<M::State>> = FastSet::default();
    let mut choices = Vec::new();
    let bound = |a: &M::State, b: &M::State| bounds.pair(a, b);
    'choice: while !model.is_goal(&walk.belief) && seen.insert(walk.belief.clone()) {
        let belief = &walk.belief;
        let mut pairs: Vec<(u64, M::State, M::State)> = Vec::new();
        if belief.len() == 1 {
            pairs.extend(bound(&belief[0], &belief[0]).map(|d| (d, belief[0], belief[0])));
        }
        for (i, a) in belief.iter().enumerate() {
            for b in &belief[i + 1..] {
                pairs.extend(bound(a, b).map(|d| (d, *a, *b)));
            }
        }
        pairs.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        for &(d, a, b) in &pairs {
            let mut pair = (d, a, b);
            let mut moved = false;
            loop {
                if walk.path.len() >= max_steps || out_of_time() {
                    break 'choice;
                }
                choices.clear();
                model.actions(&walk.belief, &mut choices);
                let mut images: Vec<Option<Option<Vec<M::State>>>> = vec![None; choices.len()];
                let Some(step) = step_toward(
                    model,
                    &walk.belief,
                    &choices,
                    &mut images,
                    pair,
                    bound,
                    // Dead pairs of the image are expected: only its size matters.
                    |_| Some(0),
                    usize::MAX,
                    &mut work,
                ) else {
                    break;
                };
                walk.take(&mut choices, &mut images, step.choice);
                moved = true;
                let (x, y) = step.pair;
                let merged = x == y && (a != b || step.bound == 0);
                if merged || model.is_goal(&walk.belief) {
                    break;
                }
                pair = (step.bound, x, y);
            }
            if moved {
                continue 'choice;
            }
        }
        break;
    }
    (walk.finish(), work)
}

/// The belief a merge walks, with the actions taken so far and their cost.
struct Walk<S, A> {
    belief: Vec<S>,
    path: Vec<Choice<A>>,
    cost: u64,
}

impl<S: Ord + Clone, A> Walk<S, A> {
    fn new(initial: &[S]) -> Self {
        Walk {
            belief: canonical(initial.to_vec()),
            path: Vec::new(),
            cost: 0,
        }
    }

    /// Takes candidate `k` of `choices`, whose image of the belief is `images[k]`.
    fn take(
        &mut self,
        choices: &mut Vec<Choice<A>>,
        images: &mut [Option<Option<Vec<S>>>],
        k: usize,
    ) {
        self.cost += u64::from(choices[k].cost);
        self.belief = images[k]
            .take()
            .flatten()
            .expect("a taken action has an image");
        self.path.push(choices.swap_remove(k));
    }

    fn finish(self) -> MergePlan<S, A> {
        MergePlan {
            path: self.path,
            cost: self.cost,
            goal: self.belief,
        }
    }
}

/// What [`merge_pairs`] returns: its plan, if it built one, and the state transitions it
/// computed.
pub type MergeOutcome<S, A> = (Option<MergePlan<S, A>>, u64);

/// A plan built by merging pairs ([`merge_pairs`], [`merge_lazily`], [`shortcut`]).
#[derive(Debug, Clone)]
pub struct MergePlan<S, A> {
    /// The actions from the initial belief to the goal.
    pub path: Vec<Choice<A>>,
    /// Total cost of `path`.
    pub cost: u64,
    /// The goal belief reached.
    pub goal: Vec<S>,
}

/// The belief action (an index into `choices`) that takes the pair (a, b) at bound d strictly
/// closer to a goal by `pair_bound`, with the pair it takes (a, b) to and that pair's bound;
/// `None` when no applicable action does. Among those: the smallest image of the belief, then
/// the closest pair, then the smallest `image_bound`, then the widest interval, then the first.
///
/// `images` caches the belief's image per choice (filled only for the choices that move the
/// pair closer, at most `max_images` of them: the first ones in `choices`' order); `work` counts
/// the state transitions computed.
#[allow(clippy::too_many_arguments)] // one decision's inputs; a struct would only rename them
fn step_toward<M: BeliefModel>(
    model: &M,
    belief: &[M::State],
    choices: &[Choice<M::Action>],
    images: &mut [Option<Option<Vec<M::State>>>],
    (d, a, b): (u64, M::State, M::State),
    pair_bound: impl Fn(&M::State, &M::State) -> Option<u64>,
    image_bound: impl Fn(&[M::State]) -> Option<u64>,
    max_images: usize,
    work: &mut u64,
) -> Option<PairStep<M::State>> {
    let mut evaluated = 0;
    // (image size, the pair's new bound, the image's bound, −width, index): smallest.
    let mut best: Option<(usize, u64, u64, f64, usize)> = None;
    let mut to = None;
    for (k, c) in choices.iter().enumerate() {
        // The pair first: a belief's candidates far outnumber those that move one pair closer,
        // and the belief's image is computed only for the latter.
        *work += 2;
        let (Some(x), Some(y)) = (model.apply(&c.action, a), model.apply(&c.action, b)) else {
            continue;
        };
        let Some(dn) = pair_bound(&x, &y) else {
            continue;
        };
        if dn >= d {
            continue;
        }
        if images[k].is_none() {
            if evaluated == max_images {
                break;
            }
            evaluated += 1;
            *work += belief.len() as u64;
            images[k] = Some(image(model, &c.action, belief));
        }
        let img = images[k].as_ref().expect("just filled");
        let Some(img) = img else { continue };
        let Some(h) = image_bound(img) else { continue };
        let key = (img.len(), dn, h, -c.width, k);
        let better = best.is_none_or(|b| {
            (key.0, key.1, key.2)
                .cmp(&(b.0, b.1, b.2))
                .then(key.3.total_cmp(&b.3))
                .then(key.4.cmp(&b.4))
                .is_lt()
        });
        if better {
            best = Some(key);
            to = Some((x, y));
        }
    }
    Some(PairStep {
        choice: best?.4,
        pair: to?,
        bound: best?.1,
    })
}

/// One step of a pair toward a goal ([`step_toward`]).
struct PairStep<S> {
    /// Index of the belief action taken.
    choice: usize,
    /// The pair it takes the pair to.
    pair: (S, S),
    /// That pair's bound.
    bound: u64,
}

/// The result of [`merge_lazily`].
#[derive(Debug, Clone)]
pub struct LazyMerge<S, A> {
    /// The plan, when one was built.
    pub plan: Option<MergePlan<S, A>>,
    /// A pair of the *initial* belief (or one state twice) whose complete closure holds no goal:
    /// a proof that no plan exists.
    pub dead_pair: Option<(S, S)>,
    /// State transitions computed (the unit of [`Budget::work`]).
    pub work: u64,
}

/// Pairs tried per belief by [`merge_lazily`] before it gives up.
const LAZY_PAIR_TRIES: usize = 16;

/// Images of the belief [`merge_lazily`] compares per step: a large belief has thousands of
/// candidates that move one pair closer, and each image costs a transition per state.
const LAZY_IMAGES_PER_STEP: usize = 16;

/// A plan built by merging pairs **without the bounds of every pair** (Eppstein's greedy
/// algorithm as he states it): take a pair of the belief, explore the pairs reachable from it
/// alone until a goal singleton is among them ([`PairBounds::explore`]), then walk the belief
/// along that pair's plan — at each step a belief action that takes the pair strictly closer
/// within the explored pairs, at most 16 of the belief's images compared per step — until the
/// pair sits on the goal; repeat. Each completed walk removes at least one state from the belief.
///
/// This is for parts whose states are too many for [`PairBounds::new`] (its closure is quadratic
/// in the states; one pair's closure stops at its first goal). The plans are longer than
/// [`merge_pairs`]' (no global choice of the closest pair). A walk may stall where no belief
/// action refines the pair's next action (a tilt with a rolled state on board); the next pair is
/// then tried, up to 16 per belief, and a revisited belief ends the attempt.
///
/// When a pair tried for the initial belief has a complete closure without a goal, the result
/// carries it as `dead_pair`: no plan exists. Gives up (no plan, no proof) after
/// `max_steps` steps, when `out_of_time` says so or when `max_work` state transitions are spent.
pub fn merge_lazily<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    max_states: usize,
    max_steps: usize,
    max_work: u64,
    time: Duration,
) -> LazyMerge<M::State, M::Action> {
    let start = Instant::now();
    let out_of_time = || start.elapsed() > time;
    let mut walk = Walk::new(initial);
    let mut out = LazyMerge {
        plan: None,
        dead_pair: None,
        work: 0,
    };
    let mut seen: FastSet<Vec<M::State>> = FastSet::default();
    let mut choices = Vec::new();
    let initial_belief = walk.belief.clone();
    'beliefs: while !model.is_goal(&walk.belief) {
        if walk.path.len() >= max_steps || out_of_time() || !seen.insert(walk.belief.clone()) {
            return out;
        }
        let belief = &walk.belief;
        let pairs: Vec<(M::State, M::State)> = if belief.len() == 1 {
            vec![(belief[0], belief[0])]
        } else {
            belief
                .iter()
                .enumerate()
                .flat_map(|(i, &a)| belief[i + 1..].iter().map(move |&b| (a, b)))
                .take(LAZY_PAIR_TRIES)
                .collect()
        };
        for (a, b) in pairs {
            let local = match PairBounds::explore(
                model,
                &[(a, b)],
                max_states,
                time.saturating_sub(start.elapsed()),
                max_work - out.work,
                true,
            ) {
                Ok(local) => local,
                Err(w) => {
                    out.work += w;
                    return out;
                }
            };
            out.work += local.work();
            let Some(mut d) = local.pair(&a, &b) else {
                if local.complete() && walk.belief == initial_belief {
                    out.dead_pair = Some((a, b));
                    return out;
                }
                continue;
            };
            let (mut x, mut y) = (a, b);
            let mut moved = false;
            while d > 0 {
                if walk.path.len() >= max_steps || out_of_time() {
                    return out;
                }
                choices.clear();
                model.actions(&walk.belief, &mut choices);
                let mut images: Vec<Option<Option<Vec<M::State>>>> = vec![None; choices.len()];
                let mut step_work = 0;
                let taken = step_toward(
                    model,
                    &walk.belief,
                    &choices,
                    &mut images,
                    (d, x, y),
                    |p, q| local.pair(p, q),
                    |_| Some(0),
                    LAZY_IMAGES_PER_STEP,
                    &mut step_work,
                );
                // Counted in full, and over the limit only after the fact: one step's work is
                // bounded by the belief's candidates, and the limit is a budget, not a wall.
                out.work += step_work;
                if out.work > max_work {
                    return out;
                }
                let Some(PairStep {
                    choice: k,
                    pair,
                    bound,
                }) = taken
                else {
                    break;
                };
                ((x, y), d) = (pair, bound);
                walk.take(&mut choices, &mut images, k);
                moved = true;
            }
            if moved {
                continue 'beliefs;
            }
        }
        return out;
    }
    out.plan = Some(walk.finish());
    out
}

/// `plan` (from `initial`) with shortcuts: wherever one action takes the belief before step i
/// into a subset of the belief after a later step j > i + 1, at a lower cost than steps i..=j,
/// that action replaces them, the largest such j first.
///
/// Exact because actions act on each state alone: a subset of a belief stays a subset of its
/// images under the rest of the plan (each decided on the larger belief, so on the subset too),
/// and a non-empty subset of a goal singleton is that goal. Meant for the plans of
/// [`merge_pairs`] and [`merge_lazily`], which merge one pair at a time and so take detours a
/// belief-wide choice avoids.
///
/// Each position costs one expansion of its belief (every candidate action's image), as in the
/// search; `max_work` state transitions bound the whole (positions past it keep their steps).
/// Returns the plan and the work spent.
pub fn shortcut<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    plan: MergePlan<M::State, M::Action>,
    max_work: u64,
) -> (MergePlan<M::State, M::Action>, u64) {
    let mut path = plan.path;
    // beliefs[k]: the belief after the first k steps; sums[k]: the cost of those steps. Both
    // change only where a shortcut is taken.
    let (mut beliefs, mut work) = beliefs_along(model, initial, &path);
    let mut sums = cost_sums(&path);
    let mut choices = Vec::new();
    let mut i = 0;
    while i + 1 < path.len() {
        let from = &beliefs[i];
        choices.clear();
        model.actions(from, &mut choices);
        let expansion = (choices.len() * from.len()) as u64;
        if work.saturating_add(expansion) > max_work {
            break;
        }
        work += expansion;
        let mut best: Option<(usize, usize)> = None; // (j, choice)
        for (k, c) in choices.iter().enumerate() {
            let Some(img) = image(model, &c.action, from) else {
                continue;
            };
            // Step j (0-based) ends in beliefs[j + 1]; a shortcut replaces at least two steps,
            // steps i..=j costing sums[j + 1] − sums[i].
            let far = (i + 1..path.len())
                .rev()
                .take_while(|&j| best.is_none_or(|(b, _)| j > b))
                .find(|&j| {
                    u64::from(c.cost) < sums[j + 1] - sums[i]
                        && img.len() <= beliefs[j + 1].len()
                        && is_subset(&img, &beliefs[j + 1])
                });
            if let Some(j) = far {
                best = Some((j, k));
            }
        }
        if let Some((j, k)) = best {
            path.splice(i..=j, std::iter::once(choices.swap_remove(k)));
            let replayed;
            (beliefs, replayed) = beliefs_along(model, initial, &path);
            work += replayed;
            sums = cost_sums(&path);
        }
        i += 1;
    }
    let goal = beliefs.pop().expect("the initial belief at least");
    let cost = *sums.last().expect("0 at least");
    (MergePlan { path, cost, goal }, work)
}

/// The beliefs along `path` from `initial` (the initial one first), and the state transitions
/// that took.
fn beliefs_along<M: BeliefModel>(
    model: &M,
    initial: &[M::State],
    path: &[Choice<M::Action>],
) -> (Vec<Vec<M::State>>, u64) {
    let mut beliefs = vec![canonical(initial.to_vec())];
    let mut work = 0u64;
    for c in path {
        let last = beliefs.last().expect("not empty");
        work += last.len() as u64;
        let next =
            image(model, &c.action, last).expect("the plan's steps are decided on its beliefs");
        beliefs.push(next);
    }
    (beliefs, work)
}

/// Prefix sums of the steps' costs: element k is the cost of the first k steps.
fn cost_sums<A>(path: &[Choice<A>]) -> Vec<u64> {
    std::iter::once(0)
        .chain(path.iter().scan(0u64, |acc, c| {
            *acc += u64::from(c.cost);
            Some(*acc)
        }))
        .collect()
}

/// Lower bounds on the cost of merging two states, for [`shortest_guided`].
///
/// Any plan that brings a belief to one goal state brings every pair of its states to it, and an
/// action applicable to a belief acts on each of its pairs as one of the pair's own candidate
/// actions (the belief's critical values include the pair's). So the cheapest cost d(p) of taking
/// the two-state belief p to a goal is a lower bound for every belief containing p, and
/// h(B) = max over pairs p ⊆ B of d(p) is a **consistent** bound. A pair with no way to a goal
/// proves every belief containing it a dead end — the usual certificate of `not_orientable`.
///
/// d is computed once: the beliefs of at most two states reachable from the pairs of the initial
/// belief are closed under the model's actions, then a reverse Dijkstra runs from the goal
/// singletons.
///
/// Complexity: O(P · A) applications for P reachable pairs and A candidate actions per pair, plus
/// O(P log P); with N states P ≤ N(N + 1)/2.
#[derive(Debug, Clone)]
pub struct PairBounds<S> {
    index: FastMap<S, usize>,
    /// d of the reached pairs.
    table: PairTable,
    /// The largest d of a reached pair, and whether some reached pair is dead: with no dead pair,
    /// a belief's bound is found as soon as one of its pairs has the largest d.
    largest: u64,
    any_dead: bool,
    work: u64,
    complete: bool,
}

/// d per reached pair (i, j), i ≤ j (i == j: a single state), by state index: [`UNREACHED`],
/// [`DEAD`] (reached, no way to a goal) or the cost.
///
/// A dense n × n matrix where that is small, else a map of the reached pairs only: a closure of
/// n = 3000 states would otherwise ask for 9·10⁶ entries, most of them never reached, and zeroing
/// them took longer than exploring the closure.
#[derive(Debug, Clone)]
enum PairTable {
    Dense { n: usize, d: Vec<u64> },
    Sparse(FastMap<(u32, u32), u64>),
}

const UNREACHED: u64 = u64::MAX;
const DEAD: u64 = u64::MAX - 1;
/// The largest n with a dense table (2 MiB).
const MAX_DENSE_STATES: usize = 512;

impl PairTable {
    #[inline]
    fn get(&self, i: usize, j: usize) -> u64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        match self {
            PairTable::Dense { n, d } => d[i * n + j],
            PairTable::Sparse(m) => m.get(&(i as u32, j as u32)).copied().unwrap_or(UNREACHED),
        }
    }
}

impl<S: Copy + Ord + Hash + Debug> PairBounds<S> {
    /// Builds the bounds for beliefs reachable from `initial`, or gives up (`Err` with the state
    /// transitions computed until then) when the reachable pairs exceed `max_states` distinct
    /// states or the closure is not done within `time` and `max_work` state transitions (the
    /// caller then searches unguided).
    pub fn new<M: BeliefModel<State = S>>(
        model: &M,
        initial: &[S],
        max_states: usize,
        time: Duration,
        max_work: u64,
    ) -> Result<Self, u64> {
        let initial = canonical(initial.to_vec());
        // Checked before the initial pairs are listed: they alone are quadratic.
        if initial.len() > max_states {
            return Err(0);
        }
        let starts: Vec<(S, S)> = initial
            .iter()
            .enumerate()
            .flat_map(|(i, &a)| initial[i..].iter().map(move |&b| (a, b)))
            .collect();
        Self::explore(model, &starts, max_states, time, max_work, false)
    }

    /// The bounds of the pairs reachable from `starts` (each a pair of states, or one state twice),
    /// as [`new`](Self::new) computes them; with `stop_at_goal` the closure stops growing as soon
    /// as it holds a goal singleton, and is then **partial**: its d is the cost of a real plan
    /// within the pairs explored (an upper bound on the cheapest), and a pair without one is not
    /// known to be dead ([`complete`](Self::complete) says which).
    pub fn explore<M: BeliefModel<State = S>>(
        model: &M,
        starts: &[(S, S)],
        max_states: usize,
        time: Duration,
        max_work: u64,
        stop_at_goal: bool,
    ) -> Result<Self, u64> {
        let start = Instant::now();
        let mut index: FastMap<S, usize> = FastMap::default();
        let mut states: Vec<S> = Vec::new();
        let mut id = |s: S, states: &mut Vec<S>| -> usize {
            *index.entry(s).or_insert_with(|| {
                states.push(s);
                states.len() - 1
            })
        };
        // Pairs and edges are kept in 32 bits: a closure has up to millions of them, and their
        // memory (grown by doubling) was a good part of its time.
        let key = |a: usize, b: usize| {
            let (a, b) = (a as u32, b as u32);
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        };
        let mut nodes: FastMap<(u32, u32), u32> = FastMap::default();
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut goal_found = false;
        for &(a, b) in starts {
            let p = key(id(a, &mut states), id(b, &mut states));
            nodes.entry(p).or_insert_with(|| {
                pairs.push(p);
                (pairs.len() - 1) as u32
            });
            goal_found |= a == b && model.is_goal(&[a]);
        }
        // Edges (successor, predecessor, cost), turned into reverse adjacency lists below.
        let mut edges: Vec<(u32, u32, u32)> = Vec::new();
        let mut choices = Vec::new();
        let mut work = 0u64;
        let mut at = 0;
        while at < pairs.len() && !(stop_at_goal && goal_found) {
            if states.len() > max_states || start.elapsed() > time {
                return Err(work);
            }
            let (a, b) = (pairs[at].0 as usize, pairs[at].1 as usize);
            // A stack array: this runs for every pair of the closure.
            let both = [states[a].min(states[b]), states[a].max(states[b])];
            let belief: &[S] = if a == b { &both[..1] } else { &both };
            choices.clear();
            model.actions(belief, &mut choices);
            // Like the search, a pair is expanded only if its whole work fits.
            let cost = (choices.len() * belief.len()) as u64;
            if work.saturating_add(cost) > max_work {
                return Err(work);
            }
            work += cost;
            for c in &choices {
                // The image of the pair, as `image` gives it, without a vector per action.
                let Some(first) = model.apply(&c.action, belief[0]) else {
                    continue;
                };
                let second = match belief.get(1) {
                    Some(&s) => match model.apply(&c.action, s) {
                        Some(t) => t,
                        None => continue,
                    },
                    None => first,
                };
                // The smaller state first, as in a canonical image (ids follow first sight).
                let x = id(first.min(second), &mut states);
                let y = id(first.max(second), &mut states);
                let p = key(x, y);
                let to = *nodes.entry(p).or_insert_with(|| {
                    pairs.push(p);
                    (pairs.len() - 1) as u32
                });
                goal_found |= x == y && model.is_goal(&[states[x]]);
                edges.push((to, at as u32, c.cost));
            }
            at += 1;
        }
        // Reverse adjacency (predecessor, cost) per node, in one array ordered by successor
        // (a counting sort: the order within a node does not matter to the distances).
        let mut first_edge = vec![0usize; pairs.len() + 1];
        for e in &edges {
            first_edge[e.0 as usize + 1] += 1;
        }
        for i in 0..pairs.len() {
            first_edge[i + 1] += first_edge[i];
        }
        let mut reverse_edges = vec![(0u32, 0u32); edges.len()];
        let mut fill = first_edge.clone();
        for &(to, from, w) in &edges {
            reverse_edges[fill[to as usize]] = (from, w);
            fill[to as usize] += 1;
        }
        drop(edges);
        let reverse = |i: usize| &reverse_edges[first_edge[i]..first_edge[i + 1]];
        let mut d: Vec<Option<u64>> = vec![None; pairs.len()];
        let mut heap = BinaryHeap::new();
        for (i, &(a, b)) in pairs.iter().enumerate() {
            if a == b && model.is_goal(&[states[a as usize]]) {
                d[i] = Some(0);
                heap.push(std::cmp::Reverse((0u64, i)));
            }
        }
        while let Some(std::cmp::Reverse((c, i))) = heap.pop() {
            if d[i] != Some(c) {
                continue;
            }
            for &(p, w) in reverse(i) {
                let p = p as usize;
                let nc = c + u64::from(w);
                if d[p].is_none_or(|x| nc < x) {
                    d[p] = Some(nc);
                    heap.push(std::cmp::Reverse((nc, p)));
                }
            }
        }
        let n = states.len();
        let code = |d: Option<u64>| d.map_or(DEAD, |c| c.min(DEAD - 1));
        let table = if n <= MAX_DENSE_STATES {
            let mut table = vec![UNREACHED; n * n];
            for (i, &(a, b)) in pairs.iter().enumerate() {
                table[a as usize * n + b as usize] = code(d[i]);
            }
            PairTable::Dense { n, d: table }
        } else {
            PairTable::Sparse(pairs.iter().zip(&d).map(|(&p, &d)| (p, code(d))).collect())
        };
        Ok(PairBounds {
            index,
            table,
            largest: d.iter().flatten().copied().max().unwrap_or(0),
            any_dead: d.iter().any(Option::is_none),
            work,
            complete: at == pairs.len(),
        })
    }

    /// Whether the closure is complete (always, unless built by [`explore`](Self::explore) with
    /// `stop_at_goal`): then a reached pair without a bound can never reach a goal.
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// State transitions computed to build the bounds (the unit of [`Budget::work`]).
    pub fn work(&self) -> u64 {
        self.work
    }

    fn lookup(&self, a: &S, b: &S) -> Option<(bool, Option<u64>)> {
        let (i, j) = (*self.index.get(a)?, *self.index.get(b)?);
        Some(match self.table.get(i, j) {
            UNREACHED => (false, None),
            DEAD => (true, None),
            d => (true, Some(d)),
        })
    }

    /// The bound h(B) (see the type doc); `None` when some pair of `belief` can never be merged.
    ///
    /// Only a complete closure gives lower bounds; a partial one has none to give.
    pub fn bound(&self, belief: &[S]) -> Option<u64> {
        debug_assert!(self.complete, "a partial closure gives no lower bounds");
        // A state outside the closure cannot occur in a reachable belief; ignoring it is safe.
        let idx: Vec<usize> = belief
            .iter()
            .filter_map(|s| self.index.get(s).copied())
            .collect();
        let mut h = 0;
        for (k, &i) in idx.iter().enumerate() {
            for &j in &idx[k..] {
                match self.table.get(i, j) {
                    UNREACHED => {}
                    DEAD => return None,
                    d => {
                        h = h.max(d);
                        if h >= self.largest && !self.any_dead {
                            return Some(h);
                        }
                    }
                }
            }
        }
        Some(h)
    }

    /// A pair of `belief` (or a single state, twice) that can never be brought to a goal.
    pub fn dead_pair(&self, belief: &[S]) -> Option<(S, S)> {
        if !self.complete {
            return None;
        }
        for (i, a) in belief.iter().enumerate() {
            for b in &belief[i..] {
                if let Some((true, None)) = self.lookup(a, b) {
                    return Some((*a, *b));
                }
            }
        }
        None
    }

    /// The bound of the two-state belief {a, b} (a single state when equal), if reachable.
    pub fn pair(&self, a: &S, b: &S) -> Option<u64> {
        self.lookup(a, b)
            .and_then(|(r, d)| if r { d } else { None })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// States 0..n on a cycle; "rotate by k" for k in 1..n, plus "collapse" which maps the two
    /// states {0, 1} to 0 and fixes the others. Shortest plan from everything: collapse and
    /// rotate alternately, n − 1 collapses and n − 2 rotations in between.
    struct Cycle {
        n: u8,
        rotate_cost: u32,
    }

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Act {
        Rotate(u8),
        Collapse,
    }

    impl BeliefModel for Cycle {
        type State = u8;
        type Action = Act;
        fn actions(&self, _: &[u8], out: &mut Vec<Choice<Act>>) {
            for k in 1..self.n {
                out.push(Choice {
                    action: Act::Rotate(k),
                    cost: self.rotate_cost,
                    width: f64::from(k),
                });
            }
            out.push(Choice {
                action: Act::Collapse,
                cost: 1,
                width: 10.0,
            });
        }
        fn apply(&self, a: &Act, s: u8) -> Option<u8> {
            Some(match a {
                Act::Rotate(k) => (s + k) % self.n,
                Act::Collapse => {
                    if s == 1 {
                        0
                    } else {
                        s
                    }
                }
            })
        }
        fn is_goal(&self, b: &[u8]) -> bool {
            b.len() == 1
        }
    }

    /// States 0..5 on a cycle with one action, "rotate by one": no pair ever merges.
    struct RotOnly;

    impl BeliefModel for RotOnly {
        type State = u8;
        type Action = u8;
        fn actions(&self, _: &[u8], out: &mut Vec<Choice<u8>>) {
            out.push(Choice {
                action: 1,
                cost: 1,
                width: 1.0,
            });
        }
        fn apply(&self, a: &u8, s: u8) -> Option<u8> {
            Some((s + a) % 5)
        }
        fn is_goal(&self, b: &[u8]) -> bool {
            b.len() == 1
        }
    }

    fn budget() -> Budget {
        Budget {
            beliefs: 100_000,
            time: Duration::from_secs(10),
            work: u64::MAX,
        }
    }

    #[test]
    fn cycle_collapse_needs_2n_minus_3_actions() {
        // From the full cycle each collapse removes exactly one state, and two collapses in a row
        // do nothing new, so n − 1 collapses separated by n − 2 rotations: 2n − 3 actions.
        for n in 2..7u8 {
            let m = Cycle { n, rotate_cost: 1 };
            let all: Vec<u8> = (0..n).collect();
            let out = shortest(&m, &all, &budget());
            assert_eq!(out.status, SearchStatus::Found);
            assert_eq!(out.path.len(), 2 * usize::from(n) - 3, "n = {n}");
            assert_eq!(out.cost, 2 * u64::from(n) - 3);
        }
    }

    #[test]
    fn the_only_shortest_plan_of_a_three_cycle() {
        let m = Cycle {
            n: 3,
            rotate_cost: 1,
        };
        let out = shortest(&m, &[0, 1, 2], &budget());
        // Plans of length 3: C, R(k), C. After C: {0, 2}. R(1): {1, 0} → C → {0}. R(2): {2, 1}
        // → C → {2, 0} (not a goal). So R(1) is forced: bottleneck 1.
        let ks: Vec<Act> = out.path.iter().map(|c| c.action).collect();
        assert_eq!(ks, vec![Act::Collapse, Act::Rotate(1), Act::Collapse]);
    }

    #[test]
    fn costs_change_the_plan_and_budget_is_a_status() {
        let m = Cycle {
            n: 4,
            rotate_cost: 5,
        };
        let out = shortest(&m, &[0, 1, 2, 3], &budget());
        assert_eq!(out.status, SearchStatus::Found);
        // 3 collapses + 2 rotations, each at cost 5.
        assert_eq!(out.cost, 3 + 2 * 5);
        let tight = Budget {
            beliefs: 1,
            time: Duration::from_secs(10),
            work: u64::MAX,
        };
        let out = shortest(&m, &[0, 1, 2, 3], &tight);
        assert_eq!(out.status, SearchStatus::BudgetExhausted);
        assert!(out.path.is_empty());
    }

    /// `plan`, replayed from `initial`, ends in its goal belief, which is a goal; its cost is its
    /// steps' and no less than a shortest plan's.
    fn check_merged(m: &Cycle, initial: &[u8], plan: &MergePlan<u8, Act>) {
        let mut belief = initial.to_vec();
        for c in &plan.path {
            belief = image(m, &c.action, &belief).expect("decided");
        }
        assert_eq!(belief, plan.goal);
        assert!(m.is_goal(&belief));
        let cost: u64 = plan.path.iter().map(|c| u64::from(c.cost)).sum();
        assert_eq!(cost, plan.cost);
        let best = shortest(m, initial, &budget());
        assert!(
            plan.cost >= best.cost,
            "n {}: {} < {}",
            m.n,
            plan.cost,
            best.cost
        );
    }

    #[test]
    fn merging_pairs_reaches_a_goal_at_no_less_than_the_shortest_cost() {
        for n in 2..8u8 {
            for rotate_cost in [1, 3] {
                let m = Cycle { n, rotate_cost };
                let all: Vec<u8> = (0..n).collect();
                let bounds = PairBounds::new(&m, &all, 100, Duration::from_secs(10), u64::MAX)
                    .expect("small closure");
                let (plan, work) = merge_pairs(&m, &all, &bounds, 1000, || false);
                let plan = plan.expect("synchronising");
                assert!(work > 0);
                check_merged(&m, &all, &plan);
                // Each merge of the cycle needs the pair brought to {0, 1} first, so the greedy
                // plan cannot beat n − 1 collapses.
                assert!(plan.path.len() >= usize::from(n) - 1);
            }
        }
    }

    #[test]
    fn merging_pairs_gives_up_on_a_dead_pair() {
        // Rotations only: no pair ever merges, so the pair bounds hold no finite value.
        let bounds =
            PairBounds::new(&RotOnly, &[0, 2], 100, Duration::from_secs(10), u64::MAX).unwrap();
        assert_eq!(bounds.dead_pair(&[0, 2]), Some((0, 2)));
        assert!(merge_pairs(&RotOnly, &[0, 2], &bounds, 1000, || false)
            .0
            .is_none());
        // A work limit below the closure's size gives up and says how much it computed: the
        // closure starts with {0} (1 action × 1 state), and {0, 2} (1 × 2) would pass 2.
        assert_eq!(
            PairBounds::new(&RotOnly, &[0, 2], 100, Duration::from_secs(10), 2).err(),
            Some(1)
        );
    }

    #[test]
    fn merging_lazily_reaches_a_goal_at_no_less_than_the_shortest_cost() {
        for n in 2..8u8 {
            for rotate_cost in [1, 3] {
                let m = Cycle { n, rotate_cost };
                let all: Vec<u8> = (0..n).collect();
                let out = merge_lazily(&m, &all, 100, 1000, u64::MAX, Duration::from_secs(10));
                assert!(out.dead_pair.is_none());
                check_merged(&m, &all, out.plan.as_ref().expect("synchronising"));
                assert!(out.work > 0);
            }
        }
    }

    #[test]
    fn merging_lazily_proves_a_dead_initial_pair_and_keeps_to_its_work_limit() {
        // Rotations only: the closure of {0, 2} is the five rotations of it, none a singleton.
        let out = merge_lazily(
            &RotOnly,
            &[0, 2],
            100,
            1000,
            u64::MAX,
            Duration::from_secs(10),
        );
        assert_eq!(out.dead_pair, Some((0, 2)));
        assert!(out.plan.is_none());
        // Five pairs of two states, one action each.
        assert_eq!(out.work, 10);
        // Too little work for the closure: neither a plan nor a proof.
        let out = merge_lazily(&RotOnly, &[0, 2], 100, 1000, 9, Duration::from_secs(10));
        assert_eq!((out.plan.is_none(), out.dead_pair), (true, None));
        assert!(out.work <= 9);
    }

    #[test]
    fn shortcuts_remove_a_detour_and_keep_the_goal() {
        for n in 3..7u8 {
            let m = Cycle { n, rotate_cost: 1 };
            let all: Vec<u8> = (0..n).collect();
            let best = shortest(&m, &all, &budget());
            // A full turn first (n rotations by 1): the belief comes back to where it was.
            let turn = Choice {
                action: Act::Rotate(1),
                cost: 1,
                width: 1.0,
            };
            let mut path: Vec<Choice<Act>> = vec![turn.clone(); usize::from(n)];
            path.extend(best.path.iter().cloned());
            let cost = path.iter().map(|c| u64::from(c.cost)).sum();
            let detour = MergePlan {
                path,
                cost,
                goal: best.goal.clone(),
            };
            let (short, work) = shortcut(&m, &all, detour, u64::MAX);
            assert!(work > 0);
            check_merged(&m, &all, &short);
            assert!(short.cost < cost, "n {n}: {} not below {cost}", short.cost);
            // No work allowed: the plan is returned as it was.
            let detour = MergePlan {
                path: vec![turn; 2],
                cost: 2,
                goal: vec![],
            };
            assert_eq!(shortcut(&m, &[0], detour, 0).0.path.len(), 2);
        }
    }

    #[test]
    fn a_work_budget_stops_before_an_expansion_that_does_not_fit() {
        let m = Cycle {
            n: 5,
            rotate_cost: 1,
        };
        let all: Vec<u8> = (0..5).collect();
        // The first expansion costs 5 candidate actions × 5 states = 25 transitions.
        let tight = Budget {
            work: 24,
            ..budget()
        };
        let out = shortest(&m, &all, &tight);
        assert_eq!(
            (out.status, out.expanded, out.work),
            (SearchStatus::BudgetExhausted, 0, 0)
        );
        let enough = Budget {
            work: 25,
            ..budget()
        };
        let out = shortest(&m, &all, &enough);
        assert!(out.expanded >= 1);
        assert!(out.work >= 25);
    }

    #[test]
    fn unreachable_goal_is_exhausted() {
        // Only rotations: the belief size never shrinks.
        let out = shortest(&RotOnly, &[0, 2], &budget());
        assert_eq!(out.status, SearchStatus::Exhausted);
        assert_eq!(out.reached, 5);
        assert_eq!(out.smallest.len(), 2);
    }
}
