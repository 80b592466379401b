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
//! The search itself is here; the plans that merge a belief pair by pair are in `merge`, the
//! shortening of a found plan in `shortcut`, and the pair bounds (the search's heuristic and the
//! dead pairs) in `pair_bounds`.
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
/// use sensorless::plan::{shortest, BeliefModel, Budget, Choice, SearchStatus};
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
    let mut frontier = Frontier::new(initial, &bound);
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
    }) = frontier.heap.pop()
    {
        let cost = frontier.nodes[node].cost;
        // Stale entry: a better label was pushed later, or the node is done.
        if frontier.nodes[node].closed
            || cost + frontier.nodes[node].bound != key
            || frontier.nodes[node].bottleneck != bottleneck
        {
            continue;
        }
        frontier.nodes[node].closed = true;
        lower_bound = key;
        if model.is_goal(&frontier.nodes[node].belief) {
            status = SearchStatus::Found;
            goal_node = Some(node);
            break;
        }
        if expanded >= budget.beliefs || start.elapsed() > budget.time {
            status = SearchStatus::BudgetExhausted;
            break;
        }
        choices.clear();
        model.actions(&frontier.nodes[node].belief, &mut choices);
        // An expansion is started only if its whole work fits, so the work limit is exact.
        let cost_of_expansion = (choices.len() * frontier.nodes[node].belief.len()) as u64;
        if work.saturating_add(cost_of_expansion) > budget.work {
            status = SearchStatus::BudgetExhausted;
            break;
        }
        work += cost_of_expansion;
        expanded += 1;
        // One expansion of a large belief can outlast the whole budget: the clock is also looked
        // at while its images are computed.
        let out_of_time = || start.elapsed() > budget.time;
        let Some(images) = undominated(
            model,
            &frontier.nodes[node].belief,
            &mut choices,
            out_of_time,
        ) else {
            status = SearchStatus::BudgetExhausted;
            break;
        };
        for (choice, next) in choices.drain(..).zip(images) {
            let Some(next) = next else {
                continue;
            };
            frontier.relax(
                node,
                cost + u64::from(choice.cost),
                bottleneck.min(choice.width),
                choice,
                next,
                &bound,
            );
        }
    }
    let Frontier {
        nodes, smallest, ..
    } = frontier;
    let reached = nodes.len();
    let (path, goal, total) = path_to(nodes, goal_node);
    SearchOutcome {
        status,
        path,
        cost: total,
        goal,
        expanded,
        work,
        reached,
        smallest,
        lower_bound,
    }
}

/// The search graph of [`shortest_guided`]: every belief reached, its best label, and the queue.
struct Frontier<S, A> {
    index: FastMap<Vec<S>, usize>,
    nodes: Vec<Node<S, A>>,
    heap: BinaryHeap<Entry_>,
    /// The smallest belief reached.
    smallest: Vec<S>,
}

impl<S: Clone + Eq + std::hash::Hash, A> Frontier<S, A> {
    /// The graph of the initial belief alone (queued unless the bound calls it a dead end).
    fn new(initial: Vec<S>, bound: &impl Fn(&[S]) -> Option<u64>) -> Self {
        let mut index = FastMap::default();
        index.insert(initial.clone(), 0);
        let h0 = bound(&initial);
        let mut heap = BinaryHeap::new();
        if h0.is_some() {
            heap.push(Entry_ {
                key: h0.unwrap_or(0),
                bottleneck: f64::INFINITY,
                node: 0,
            });
        }
        Frontier {
            index,
            smallest: initial.clone(),
            nodes: vec![Node {
                belief: initial,
                cost: 0,
                bound: h0.unwrap_or(0),
                bottleneck: f64::INFINITY,
                parent: None,
                closed: false,
            }],
            heap,
        }
    }

    /// Belief `next`, reached from node `from` by `choice` at cost `c` through an interval of
    /// width `w` at its narrowest: a new node, or a better label for an open one, is queued.
    fn relax(
        &mut self,
        from: usize,
        c: u64,
        w: f64,
        choice: Choice<A>,
        next: Vec<S>,
        bound: &impl Fn(&[S]) -> Option<u64>,
    ) {
        let better =
            |n: &Node<S, A>| !n.closed && (c < n.cost || (c == n.cost && w > n.bottleneck));
        let id = match self.index.entry(next) {
            Entry::Occupied(e) => {
                let id = *e.get();
                if !better(&self.nodes[id]) {
                    return;
                }
                id
            }
            Entry::Vacant(e) => {
                let id = self.nodes.len();
                if e.key().len() < self.smallest.len() {
                    self.smallest = e.key().clone();
                }
                let h = bound(e.key());
                self.nodes.push(Node {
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
                    return;
                }
                id
            }
        };
        let n = &mut self.nodes[id];
        n.cost = c;
        n.bottleneck = w;
        n.parent = Some((from, choice));
        self.heap.push(Entry_ {
            key: c + n.bound,
            bottleneck: w,
            node: id,
        });
    }
}

/// The choices from the initial belief to `goal` (none without a goal), the goal belief and its
/// cost.
fn path_to<S: Clone, A>(
    mut nodes: Vec<Node<S, A>>,
    goal: Option<usize>,
) -> (Vec<Choice<A>>, Vec<S>, u64) {
    let Some(g) = goal else {
        return (Vec::new(), Vec::new(), 0);
    };
    let mut path = Vec::new();
    let mut at = g;
    while let Some((p, choice)) = nodes[at].parent.take() {
        path.push(choice);
        at = p;
    }
    path.reverse();
    (path, nodes[g].belief.clone(), nodes[g].cost)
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

mod merge;
mod pair_bounds;
mod shortcut;

pub use merge::{merge_lazily, merge_pairs, merge_partially, LazyMerge, MergeOutcome, MergePlan};
pub use pair_bounds::PairBounds;
pub use shortcut::shortcut;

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
