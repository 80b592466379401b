//! Shortening a found plan: each stretch between two positions replaced by a cheaper path the
//! search finds from the earlier belief.

use super::*;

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
