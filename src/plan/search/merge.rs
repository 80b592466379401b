//! Plans that merge the states of a belief pair by pair (Eppstein 1990): one pair at a time
//! toward a singleton, eagerly, partially (into the fewest final states) or lazily.

use super::*;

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
