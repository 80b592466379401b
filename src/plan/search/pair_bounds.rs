//! The pair bounds of the search: the cheapest cost of taking each two-state belief to a goal,
//! a consistent lower bound for every belief containing the pair, and the dead pairs that prove
//! a part not orientable.

use super::*;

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
