//! What the device can still do for a part without a plan (issue "plans a real feeder can
//! execute", item 4): the partial plan into the fewest final poses, checked against an exhaustive
//! search for a belief of fewer states; its replay and its probabilities; the most probable single
//! pose; the closed classes.

use std::path::Path;

use sensorless::device::Device;
use sensorless::part::{Part, PartOptions};
use sensorless::plan::initial_probabilities;
use sensorless::plan::{
    plan_or_partial, symmetry_of, Action, BeliefModel, PlanModel, PlanOptions, PlanResult,
    PlanStatus, StateId, StepKind, WithoutPlan,
};
use sensorless::plan::{shortest, Budget, Choice, SearchStatus};
use sensorless::pose::solid_angle_probabilities;

mod common;

/// A shape sorter toy (`datasets/real/pybullet_data`): a plan at a jaw and tilt accuracy of
/// 0.1°, none at the default 0.5°.
fn shape_sorter() -> Part {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/real/pybullet_data");
    Part::load(&dir.join("toys__shape_sorter.obj"), &PartOptions::default()).unwrap()
}

fn bundled(name: &str) -> Part {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled");
    Part::load(&dir.join(format!("{name}.obj")), &PartOptions::default()).unwrap()
}

/// The plan search with the report for a part without a plan, as `plan` and `analyze` run it.
/// The default options on a table without friction, where no push lifts the part
/// ([`sensorless::lift`]): on the default table the initial push lifts the random parts, which
/// leaves no partial plan to check.
fn frictionless_table() -> PlanOptions {
    PlanOptions::default().device(Device::default().table_friction(0.0))
}

fn plan_with_report(part: &Part, options: &PlanOptions) -> PlanResult {
    let land = part.landscape();
    let group = symmetry_of(&land);
    let model = PlanModel::new(&land, &group, options).unwrap();
    plan_or_partial(&model, &group, options, &|| {
        solid_angle_probabilities(&land).ok().map(|p| p.per_face)
    })
}

/// The plan model with "at most k states" as its goal, written here again so that the check
/// does not share the library's.
struct AtMost<'a, 'l, 'h> {
    model: &'a PlanModel<'l, 'h>,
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
        belief.len() <= self.k
    }
}

/// The invariants of every report: the partial plan's replay confirms it, its k lies between
/// its lower bound and the initial states, at least one final pose per closed class holding an
/// initial state, and the final poses' probabilities with the undecided share sum to 1.
fn check_report(w: &WithoutPlan, initial_states: usize) {
    let p = w.partial.as_ref().expect("a partial plan");
    assert!(p.verified, "{:?}", p.first_failure);
    assert!(p.k_lower_bound <= p.k && p.k <= initial_states, "{p:?}");
    assert_eq!(p.fewest, p.k == p.k_lower_bound);
    assert_eq!(p.finals.len(), p.k);
    let classes = w
        .closed_classes
        .iter()
        .filter(|c| c.initial_states > 0)
        .count();
    assert!(classes <= p.k_lower_bound, "{classes} classes, {p:?}");
    let total: f64 = p.finals.iter().map(|f| f.probability.unwrap()).sum();
    assert!(
        (total + p.undecided.unwrap() - 1.0).abs() < 1e-9,
        "{total} + {:?}",
        p.undecided
    );
    assert_eq!(
        p.finals.iter().map(|f| f.initial_states).sum::<usize>(),
        initial_states
    );
    // Most probable first.
    assert!(p
        .finals
        .windows(2)
        .all(|w| w[0].probability >= w[1].probability));
}

#[test]
fn a_part_with_a_plan_only_at_a_fine_accuracy_gets_the_fewest_final_poses_and_a_reason() {
    let part = shape_sorter();
    // An exact enough device orients it.
    let fine = PlanOptions::default().device(Device {
        jaw_accuracy: 0.1f64.to_radians(),
        tilt_accuracy: 0.1f64.to_radians(),
        jaw_friction: 0.0,
        ..Device::default()
    });
    let found = plan_with_report(&part, &fine);
    assert_eq!(found.status, PlanStatus::Found);
    assert!(found.verified);
    assert!(found.without_plan.is_none());
    // At the default 0.5° no plan exists: the reason, and the fewest final poses.
    let options = PlanOptions::default();
    let r = plan_with_report(&part, &options);
    assert_eq!(r.status, PlanStatus::NotOrientable);
    assert!(r.reason.as_deref().is_some_and(|s| !s.is_empty()));
    let w = r.without_plan.as_ref().expect("the report");
    check_report(w, r.initial_states);
    let p = w.partial.as_ref().unwrap();
    assert!(p.k >= 2, "{p:?}");
    assert!(p.fewest, "{p:?}");
    // The most probable single pose is at least as likely as the most probable initial state.
    let m = w.most_probable.as_ref().expect("a most probable pose");
    let land = part.landscape();
    let group = symmetry_of(&land);
    let model = PlanModel::new(&land, &group, &options).unwrap();
    let faces = solid_angle_probabilities(&land).unwrap().per_face;
    let best_start = initial_probabilities(&model, &faces)
        .values()
        .fold(0.0f64, |a, &b| a.max(b));
    assert!(m.final_pose.probability.unwrap() >= best_start - 1e-12);
}

#[test]
fn the_fewest_final_poses_are_confirmed_by_an_exhaustive_search() {
    for (name, part) in [
        ("shape sorter", shape_sorter()),
        ("random_015", bundled("random_015")),
    ] {
        let options = frictionless_table();
        let r = plan_with_report(&part, &options);
        assert_eq!(r.status, PlanStatus::NotOrientable, "{name}");
        let w = r.without_plan.as_ref().unwrap();
        check_report(w, r.initial_states);
        let p = w.partial.as_ref().unwrap();
        assert!(p.fewest, "{name}: {p:?}");
        // No reachable belief has fewer states than k.
        let land = part.landscape();
        let group = symmetry_of(&land);
        let model = PlanModel::new(&land, &group, &options).unwrap();
        let budget = Budget {
            beliefs: 1_000_000,
            time: std::time::Duration::from_secs(600),
            work: u64::MAX,
        };
        let fewer = shortest(
            &AtMost {
                model: &model,
                k: p.k - 1,
            },
            &model.initial_belief(),
            &budget,
        );
        assert_eq!(fewer.status, SearchStatus::Exhausted, "{name}");
        assert_eq!(fewer.smallest.len(), p.k, "{name}");
    }
}

#[test]
fn a_part_the_budget_left_undecided_gets_a_partial_plan_not_claimed_fewest() {
    // On the paper's jaw (zero height): the default jaw's footprint leaves random_019 a dead pair.
    let part = bundled("random_019");
    let flat_jaw =
        PlanOptions::default().device(Device::default().table_friction(0.0).jaw_height(0.0));
    let r = plan_with_report(&part, &flat_jaw);
    assert_eq!(r.status, PlanStatus::BudgetExhausted);
    let w = r.without_plan.as_ref().unwrap();
    check_report(w, r.initial_states);
    let p = w.partial.as_ref().unwrap();
    assert!(p.k >= 2 && !p.fewest, "{p:?}");
}

#[test]
fn a_part_with_a_plan_gets_no_report() {
    let part = bundled("box_1x2x3");
    let r = plan_with_report(&part, &PlanOptions::default());
    assert_eq!(r.status, PlanStatus::Found);
    assert!(r.without_plan.is_none());
}

/// The pair that proves a part not orientable comes with what each kind of action does to it:
/// intervals decided on both, each keeping them apart or leaving one state that is no goal (never
/// a goal: the pair is dead), within the parameter's range; the pair is the one the reason names.
#[test]
fn a_dead_pair_says_what_each_kind_of_action_does_to_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/real");
    for name in [
        "pybullet_data/toys__shape_sorter.obj",
        "trimesh_models/large_block_obb.stl",
        "ravens/kitting__14.obj",
    ] {
        let part = Part::load(&root.join(name), &PartOptions::default()).unwrap();
        let r = plan_with_report(&part, &PlanOptions::default());
        assert_eq!(r.status, PlanStatus::NotOrientable, "{name}");
        let d = r.dead_pair.as_ref().expect("a dead pair");
        let reason = r.reason.as_deref().unwrap();
        for s in &d.states {
            let named = format!("face {} edge {}", s.face.0, s.edge.unwrap());
            assert!(reason.contains(&named), "{name}: {named} not in {reason}");
        }
        let kinds: Vec<StepKind> = d.actions.iter().map(|a| a.kind).collect();
        assert_eq!(kinds, [StepKind::Push, StepKind::Tilt], "{name}");
        for a in &d.actions {
            assert_eq!(a.apart + a.no_goal, a.intervals, "{name}: {a:?}");
            assert!(
                a.decided >= 0.0 && a.decided <= a.range + 1e-9,
                "{name}: {a:?}"
            );
        }
        assert_eq!(d.actions[0].range, std::f64::consts::TAU);
        assert_eq!(d.actions[1].range, Device::default().max_tilt);
    }
}
