//! Shortest sensorless plans (`sensorless::plan`): symmetric solids with hand-derived answers, the
//! paper's hexahedron, and property tests on random convex polyhedra against an exhaustive
//! brute-force search.

use std::f64::consts::{FRAC_PI_4, PI, TAU};
use std::path::Path;

use nalgebra::Point3;
use proptest::prelude::*;
use sensorless::device::Device;
use sensorless::hull::{convex_hull, Polyhedron};
use sensorless::margin::identity_group;
use sensorless::plan::image;
use sensorless::plan::{
    merge_lazily, plan_in, shortest_plan, symmetry_of, verify_plan, Action, BeliefModel,
    DeviceLimits, Goal, PlanModel, PlanOptions, PlanResult, PlanStatus, StateId, StepKind,
};
use sensorless::pose::Landscape;
use sensorless::replay::{Command, Replay};
use sensorless::Tolerances;

fn hull(points: &[Point3<f64>]) -> Polyhedron {
    convex_hull(points, &Tolerances::default()).unwrap()
}

fn plan(points: &[Point3<f64>], com: Point3<f64>, options: &PlanOptions) -> PlanResult {
    let h = hull(points);
    let land = Landscape::new(&h, com, &Tolerances::default());
    shortest_plan(&land, options).unwrap()
}

fn cuboid(a: f64, b: f64, c: f64) -> (Vec<Point3<f64>>, Point3<f64>) {
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    (p, Point3::new(a / 2.0, b / 2.0, c / 2.0))
}

fn prism(n: usize, height: f64) -> (Vec<Point3<f64>>, Point3<f64>) {
    let mut p = Vec::new();
    for k in 0..n {
        let t = TAU * k as f64 / n as f64;
        p.push(Point3::new(t.cos(), t.sin(), 0.0));
        p.push(Point3::new(t.cos(), t.sin(), height));
    }
    (p, Point3::new(0.0, 0.0, height / 2.0))
}

/// The paper's exact device: no accuracy or friction bands, the pivot tilt.
fn exact() -> PlanOptions {
    PlanOptions::default().device(Device::exact())
}

fn assert_close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() < 1e-9, "{what}: {a} vs {b}");
}

#[test]
fn cube_is_oriented_by_its_first_push_up_to_its_24_rotations() {
    // All six faces and all four edges of each are equivalent under the rotation group O:
    // after the first push the pose is known up to symmetry.
    let (p, c) = cuboid(1.0, 1.0, 1.0);
    let r = plan(&p, c, &PlanOptions::default());
    assert_eq!(r.status, PlanStatus::Found);
    assert_eq!(r.goal, Goal::UniqueUpToSymmetry);
    assert_eq!(r.symmetry_order, 24);
    assert_eq!(r.length, Some(1));
    assert_eq!(r.initial_states, 1);
    assert!(r.verified);
}

#[test]
fn square_box_needs_a_tilt_and_a_push() {
    // 1 × 1 × 2 box, rotation group D4 (order 8). Up to symmetry three states after the first
    // push: an end face E (h = 1, edges at d = 1/2, tip angle atan(1/2) = 26.57°, onto a side
    // with its short edge flush: SS), a side with its long edge flush SL (h = 1/2, d = 1/2: tips
    // at 45° onto a side, SL again) and a side with its short edge flush SS (d = 1: tips at
    // atan 2 = 63.43° onto E). No single push (it keeps faces) or tilt (see the thresholds)
    // merges the three. A tilt in (26.57°, 45°) or (45°, 63.43°) gives {SS, SL}; then a push by
    // α ∈ ±(atan(1/2), atan 2) — beyond the short edge's basin half-width atan(1/2), within the
    // long edge's atan 2 — sends SS onto a long edge and keeps SL (so does α ± π/2, which sends
    // both to the equivalent opposite edges): length 3. The tilt's interval
    // (18.43° wide) is the narrowest; the push's is atan 2 − atan(1/2) = 36.87° wide. With the
    // exact device (no accuracy bands; a box's tilts stop at 90° either way).
    let (p, c) = cuboid(1.0, 1.0, 2.0);
    let r = plan(&p, c, &exact());
    assert_eq!(r.status, PlanStatus::Found);
    assert_eq!(r.symmetry_order, 8);
    assert_eq!(r.initial_states, 3);
    assert_eq!(r.length, Some(3));
    let kinds: Vec<StepKind> = r.steps.iter().map(|s| s.action).collect();
    assert_eq!(kinds, vec![StepKind::Push, StepKind::Tilt, StepKind::Push]);
    let (a, b) = (0.5f64.atan(), 2.0f64.atan());
    let tilt = r.steps[1].interval;
    assert!(
        (tilt[0] - a).abs() < 1e-9 && (tilt[1] - FRAC_PI_4).abs() < 1e-9
            || (tilt[0] - FRAC_PI_4).abs() < 1e-9 && (tilt[1] - b).abs() < 1e-9,
        "tilt interval {tilt:?}"
    );
    let push = r.steps[2];
    let folded = push.angle.abs().min(PI - push.angle.abs());
    assert_close(folded, (a + b) / 2.0, "push angle");
    assert_close(
        push.interval[1] - push.interval[0],
        b - a,
        "push interval width",
    );
    assert!(r.verified);
}

#[test]
fn three_sided_box_has_order_four_and_a_verified_plan() {
    // 1 × 2 × 3: rotation group D2 (order 4). Each face's two edge classes (long, short) on three
    // face classes: 6 states. A push keeps the face and the single tilt past every threshold
    // permutes the six classes (each pivot lands as the corresponding edge of the neighbour), and
    // partial tilts keep states of different faces apart, so at least two actions follow the
    // first push.
    let (p, c) = cuboid(1.0, 2.0, 3.0);
    let r = plan(&p, c, &PlanOptions::default());
    assert_eq!(r.symmetry_order, 4);
    assert_eq!(r.goal, Goal::UniqueUpToSymmetry);
    assert_eq!(r.initial_states, 6);
    assert_eq!(r.status, PlanStatus::Found);
    assert!(r.length.unwrap() >= 3);
    assert!(r.verified);
}

#[test]
fn regular_prisms_are_orientable_up_to_their_dihedral_symmetry() {
    for n in [3usize, 5, 6, 8] {
        let (p, c) = prism(n, 1.3);
        let r = plan(&p, c, &PlanOptions::default());
        assert_eq!(r.symmetry_order, 2 * n, "n = {n}");
        assert_eq!(r.goal, Goal::UniqueUpToSymmetry);
        assert_eq!(r.status, PlanStatus::Found, "n = {n}: {:?}", r.reason);
        assert!(r.verified, "n = {n}: {:?}", r.verification);
    }
}

#[test]
fn regular_tetrahedron_has_order_twelve_and_one_state() {
    // The rotation group T (12) is transitive on the 12 (face, edge) pairs.
    let p = [
        (1.0, 1.0, 1.0),
        (1.0, -1.0, -1.0),
        (-1.0, 1.0, -1.0),
        (-1.0, -1.0, 1.0),
    ]
    .map(|(x, y, z)| Point3::new(x, y, z));
    let r = plan(&p, Point3::origin(), &PlanOptions::default());
    assert_eq!(r.symmetry_order, 12);
    assert_eq!(r.initial_states, 1);
    assert_eq!(r.length, Some(1));
    assert!(r.verified);
}

mod common;

fn hexahedron() -> (Vec<Point3<f64>>, Point3<f64>) {
    let [x, y, z] = common::VERTEX_AVERAGE;
    (common::hexahedron_points(), Point3::new(x, y, z))
}

#[test]
fn paper_hexahedron_gets_a_verified_unique_plan() {
    // 22 states after the first push: the exhaustive search needs about 2·10^5 expansions, more
    // than the default budget.
    let (p, c) = hexahedron();
    let options = PlanOptions::default()
        .budget_beliefs(2_000_000)
        .budget_seconds(600.0);
    let r = plan(&p, c, &options);
    assert_eq!(r.stable_faces, 6);
    assert_eq!(r.symmetry_order, 1);
    assert_eq!(r.goal, Goal::Unique);
    assert_eq!(r.status, PlanStatus::Found);
    assert!(r.verified, "{:?}", r.verification);
    // The JSON carries the field names.
    let json = serde_json::to_value(&r).unwrap();
    for key in [
        "status",
        "goal",
        "symmetry_order",
        "steps",
        "final",
        "length",
        "verified",
        "paper_length",
        "reason",
        "beliefs_expanded",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["status"], "found");
    assert_eq!(json["goal"], "unique");
    assert_eq!(json["steps"][0]["action"], "push");
    // Not longer than the paper's strategy, whose Theorem holds with this centre of mass
    // (tests/transfer.rs): the paper's plan is one plan of the same model, so the shortest one
    // can only be shorter.
    let h = hull(&p);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let t = sensorless::analysis::Mechanics::new(&land)
        .unwrap()
        .theorem(&land, &sensorless::device::Device::exact());
    let paper = t.paper_plan.expect("the Theorem gives the paper's plan");
    assert!(t.holds && paper.verified);
    let paper_length = paper.pushes + paper.tilts;
    assert!(
        r.length.unwrap() <= paper_length,
        "{:?} vs the paper's {paper_length}",
        r.length
    );
    // The final face is where every replay ends: a stable face of the part, reached from every
    // one of the 22 initial states and 3600 continuous turns per face.
    let fin = r.final_state.unwrap();
    assert!(land.faces[fin.face.0].stability == sensorless::pose::Stability::Stable);
    let v = r.verification.unwrap();
    assert_eq!((v.failures, v.dense_starts), (0, 6 * 3600));
    // The pair-merging fallback (one belief expanded) against this shortest plan: never cheaper,
    // and its lower bound never above the shortest cost.
    let merged = plan(&p, c, &PlanOptions::default().budget_beliefs(1));
    assert_eq!(merged.status, PlanStatus::Found);
    assert!(merged.cost >= r.cost, "{:?} < {:?}", merged.cost, r.cost);
    assert!(merged.cost_lower_bound <= r.cost);
}

#[test]
fn l_bracket_gets_a_verified_unique_plan() {
    // The bundled L-bracket has no rotational symmetry about its centre of mass (unequal legs):
    // the goal is one pose. The search proves its plan shortest (the brute-force property tests
    // check optimality on small parts), and the plan works on the device it was found for: every
    // one of 2000 executions with its turns and tilts anywhere within ±0.5° and the centre of
    // mass anywhere within its uncertainty ends in the final pose.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/l_bracket.obj");
    let part = sensorless::part::Part::load(&path, &Default::default()).unwrap();
    let land = part.landscape();
    // Its proof needs more than the default work budget: the search here gets as much as 60 s
    // allow.
    let unlimited = PlanOptions {
        budget_work: None,
        ..PlanOptions::default()
    };
    let r = shortest_plan(&land, &unlimited).unwrap();
    assert_eq!(
        (r.status, r.goal, r.symmetry_order),
        (PlanStatus::Found, Goal::Unique, 1)
    );
    assert!(r.verified, "{:?}", r.verification);
    assert!(r.shortest);
    // Fewer steps than the exact model needs cannot be: the robust device only removes actions.
    let exact_r = shortest_plan(
        &land,
        &PlanOptions {
            budget_work: None,
            ..exact()
        },
    )
    .unwrap();
    assert!(
        exact_r.length <= r.length,
        "{:?} vs {:?}",
        exact_r.length,
        r.length
    );
}

#[test]
fn pushes_alone_cannot_change_the_face() {
    // Without tilts a push never changes the resting face, so a part with two or more stable
    // faces that are not related by a symmetry cannot be oriented: the search must exhaust the
    // reachable beliefs and say not_orientable with a reason, not budget_exhausted.
    let (p, c) = hexahedron();
    let r = plan(&p, c, &PlanOptions::default().tilt(false));
    assert_eq!(r.status, PlanStatus::NotOrientable);
    let reason = r.reason.unwrap();
    assert!(
        reason.contains("can never be brought into one state"),
        "{reason}"
    );
}

#[test]
fn a_tiny_budget_falls_back_to_a_verified_pair_merging_plan() {
    // One belief expanded: no shortest plan is proven, but merging the 22 states pair by pair
    // gives a plan, verified by replay, whose cost is no less than its lower bound (compared with
    // the full search's shortest plan in `paper_hexahedron_gets_a_verified_unique_plan`).
    let (p, c) = hexahedron();
    let r = plan(&p, c, &PlanOptions::default().budget_beliefs(1));
    assert_eq!(r.status, PlanStatus::Found);
    assert!(r.verified, "{:?}", r.verification);
    let lower = r.cost_lower_bound.unwrap();
    assert!(
        r.cost.unwrap() >= lower,
        "{:?} below its bound {lower}",
        r.cost
    );
    assert_eq!(r.shortest, r.cost == Some(lower));
    assert!(r.reason.unwrap().contains("pair by pair"));
    // With no way to build the pair bounds (one state transition of work) nothing is found.
    let r = plan(&p, c, &PlanOptions::default().budget_work(1));
    assert_eq!(r.status, PlanStatus::BudgetExhausted);
    assert!(!r.verified);
    assert!(r.steps.is_empty());
    assert!(r.state_transitions <= 1, "{}", r.state_transitions);
}

#[test]
fn dear_tilts_are_still_needed_once() {
    // 1 × 1 × 2 box with tilts at cost 10: a push never changes the face, so one tilt is needed;
    // one tilt and one push suffice (see `square_box_needs_a_tilt_and_a_push`) and no tilt alone
    // does, so the cheapest plan costs 10 + 1.
    let (p, c) = cuboid(1.0, 1.0, 2.0);
    let r = plan(&p, c, &PlanOptions::default().costs(1, 10));
    assert_eq!(r.status, PlanStatus::Found);
    assert_eq!(r.cost, Some(11));
    assert!(r.verified);
}

#[test]
fn invalid_options_are_errors() {
    let (p, c) = cuboid(1.0, 1.0, 1.0);
    let h = hull(&p);
    let land = Landscape::new(&h, c, &Tolerances::default());
    for o in [
        PlanOptions::default().max_tilt(0.0),
        PlanOptions::default().max_tilt(4.0),
        PlanOptions::default().push(false).tilt(false),
        PlanOptions::default().costs(0, 1),
        PlanOptions::default().budget_seconds(-1.0),
    ] {
        assert!(shortest_plan(&land, &o).is_err(), "{o:?}");
    }
}

/// Length of a shortest plan by iterative deepening over **all** action sequences the model
/// offers (no memo, no priority): the number of actions after the initial push, if ≤ `max`.
fn brute_force<M: BeliefModel>(model: &M, initial: &[M::State], max: usize) -> Option<usize> {
    fn dfs<M: BeliefModel>(model: &M, belief: &[M::State], depth: usize) -> bool {
        if model.is_goal(belief) {
            return true;
        }
        if depth == 0 {
            return false;
        }
        let mut choices = Vec::new();
        model.actions(belief, &mut choices);
        choices.iter().any(|c| {
            image(model, &c.action, belief).is_some_and(|next| dfs(model, &next, depth - 1))
        })
    }
    (0..=max).find(|&d| dfs(model, initial, d))
}

/// Random convex polyhedron: `n` points in a box of random proportions, with the vertex
/// average as centre of mass (always inside the hull).
fn random_part(seed: u64, n: usize) -> Option<(Vec<Point3<f64>>, Point3<f64>)> {
    // A small linear congruential generator: reproducible from the seed alone.
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let scale = [1.0 + next(), 1.0 + next(), 1.0 + next()];
    let p: Vec<Point3<f64>> = (0..n)
        .map(|_| Point3::new(scale[0] * next(), scale[1] * next(), scale[2] * next()))
        .collect();
    let h = convex_hull(&p, &Tolerances::default()).ok()?;
    let c = h
        .vertices
        .iter()
        .fold(Point3::origin(), |a, v| a + v.coords)
        / h.vertices.len() as f64;
    Some((p, c))
}

/// A random convex polyhedron (`shape` 0), a regular prism (1) or a box (2), from the seed: parts
/// with few and with many equal critical angles.
fn varied_part(seed: u64, n: usize, shape: usize) -> Option<(Vec<Point3<f64>>, Point3<f64>)> {
    match shape {
        0 => random_part(seed, n),
        1 => Some(prism(3 + n % 6, 0.5 + (seed % 7) as f64 / 4.0)),
        _ => Some(cuboid(
            1.0,
            1.0 + (seed % 3) as f64 / 2.0,
            1.0 + (seed % 5) as f64 / 3.0,
        )),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, max_global_rejects: 8192, ..ProptestConfig::default() })]

    #[test]
    fn every_found_plan_verifies(seed in any::<u64>(), n in 5usize..14) {
        let Some((p, c)) = random_part(seed, n) else { return Ok(()) };
        let h = hull(&p);
        let land = Landscape::new(&h, c, &Tolerances::default());
        let r = shortest_plan(&land, &PlanOptions::default().budget_beliefs(5_000)).unwrap();
        // Every outcome but a plan the search proved shortest says why.
        prop_assert!(r.status == PlanStatus::Found || r.reason.is_some());
        prop_assert!(r.reason.is_some() || r.shortest);
        if r.status == PlanStatus::Found {
            prop_assert!(r.verified, "{:?}", r.verification);
            prop_assert_eq!(r.length, Some(r.steps.len()));
            prop_assert!(r.cost >= r.cost_lower_bound);
        }
        // Squeezes only add actions: never a longer plan, and every plan with them verifies.
        let rs = shortest_plan(&land, &PlanOptions::default().squeeze(true).budget_beliefs(5_000)).unwrap();
        if rs.status == PlanStatus::Found {
            prop_assert!(rs.verified, "{:?}", rs.verification);
            if r.status == PlanStatus::Found && r.shortest && rs.shortest {
                prop_assert!(rs.cost <= r.cost, "{:?} vs {:?}", rs.cost, r.cost);
            }
        }
        prop_assert!(!(r.status == PlanStatus::Found && rs.status == PlanStatus::NotOrientable));
        // The pair-merging fallback (one belief expanded): a verified plan no cheaper than the
        // shortest, with a lower bound no higher than it, or nothing; never "not orientable" for
        // a part that has a plan.
        let m = shortest_plan(&land, &PlanOptions::default().budget_beliefs(1)).unwrap();
        if r.status == PlanStatus::Found && r.shortest {
            prop_assert!(m.status != PlanStatus::NotOrientable);
            prop_assert!(m.cost_lower_bound.unwrap_or(0) <= r.cost.unwrap());
            if m.status == PlanStatus::Found {
                prop_assert!(m.verified, "{:?}", m.verification);
                prop_assert!(m.cost >= r.cost, "merged {:?} below shortest {:?}", m.cost, r.cost);
            }
        }
        // Merging one pair at a time (the fallback without every pair's bound): a plan whose
        // replay verifies, no cheaper than the shortest; a dead pair only where no plan exists.
        let group = symmetry_of(&land);
        let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
        if model.initial_lift().is_some() {
            // The initial push lifts the part: no plan exists, and the merges, which start after
            // the initial push, have nothing to merge.
            prop_assert_eq!(r.status, PlanStatus::NotOrientable);
            prop_assert!(r.initial_lift.is_some());
            return Ok(());
        }
        let lazy = merge_lazily(
            &model,
            &model.initial_belief(),
            1000,
            10_000,
            u64::MAX,
            std::time::Duration::from_secs(10),
        );
        if lazy.dead_pair.is_some() {
            prop_assert!(r.status != PlanStatus::Found, "a dead pair on a part with a plan");
        }
        if let Some(plan) = lazy.plan {
            let actions: Vec<Action> = plan.path.iter().map(|c| c.action).collect();
            let last = model.state(plan.goal[0]);
            let edge = last.edge().expect("a goal state has an edge flush");
            let v = verify_plan(&model, &group, &actions, (last.face, edge), 8);
            prop_assert!(v.ok, "{:?}", v.first_failure);
            if r.status == PlanStatus::Found && r.shortest {
                prop_assert!(plan.cost >= r.cost.unwrap());
            }
        }
    }

    #[test]
    fn a_model_computes_the_images_of_a_belief_as_one_image_at_a_time(
        seed in any::<u64>(),
        n in 5usize..16,
        shape in 0usize..3,
        restricted in any::<bool>(),
        quotient in any::<bool>(),
    ) {
        // The plan model takes a belief's push images by a sweep that keeps the outcomes of the
        // states the rotation has not moved past (`BeliefModel::images`): it must give exactly the
        // images `image` computes, on every belief met — on random parts and on symmetric ones
        // (many equal critical rotations), with or without a device's indexed rotations and the
        // symmetry quotient.
        let Some((p, c)) = varied_part(seed, n, shape) else { return Ok(()) };
        let h = hull(&p);
        let tol = Tolerances::default();
        let land = Landscape::new(&h, c, &tol);
        let group = if quotient {
            symmetry_of(&land)
        } else {
            identity_group(&h)
        };
        let mut options = PlanOptions::default().squeeze(true);
        if restricted {
            options = options.limits(DeviceLimits {
                max_rotation: PI / 3.0,
                rotation_step: Some(PI / 90.0),
                tilt_step: None,
            });
        }
        let model = PlanModel::new(&land, &group, &options).unwrap();
        let mut queue = vec![model.initial_belief()];
        let mut seen = std::collections::HashSet::new();
        let mut checked = 0;
        while let Some(belief) = queue.pop() {
            if checked == 40 || !seen.insert(belief.clone()) {
                continue;
            }
            checked += 1;
            let mut choices = Vec::new();
            model.actions(&belief, &mut choices);
            let mut swept = Vec::new();
            model.images(&belief, &choices, &mut swept);
            prop_assert_eq!(swept.len(), choices.len());
            for (c, img) in choices.iter().zip(&swept) {
                prop_assert_eq!(img, &image(&model, &c.action, &belief), "{:?}", c.action);
                if let Some(next) = img {
                    queue.push(next.clone());
                }
            }
        }
    }

    #[test]
    fn a_models_push_table_gives_the_push_functions_outcome(
        seed in any::<u64>(),
        n in 5usize..16,
        shape in 0usize..3,
    ) {
        // `apply` answers pushes from a table of each state's outcome per interval between its
        // critical rotations; it must equal `step` (then the quotient) for every rotation: at
        // random, just inside and just outside every critical rotation, and at them.
        let Some((p, c)) = varied_part(seed, n, shape) else { return Ok(()) };
        let h = hull(&p);
        let tol = Tolerances::default();
        let land = Landscape::new(&h, c, &tol);
        let group = symmetry_of(&land);
        let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
        let mut rng = seed;
        let mut next = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for s in (0..model.states.len() as u32).map(StateId) {
            let mut choices = Vec::new();
            model.actions(&[s], &mut choices);
            let mut alphas: Vec<f64> = (0..8).map(|_| (2.0 * next() - 1.0) * PI).collect();
            for ch in choices.iter().filter(|ch| matches!(ch.action, Action::Push { .. })) {
                let [lo, hi] = ch.action.interval();
                for x in [lo, hi] {
                    for d in [0.0, 1e-13, 1e-11, 1e-9, 2e-9, 1e-6] {
                        alphas.extend([x - d, x + d]);
                    }
                }
                alphas.push(ch.action.angle());
            }
            for alpha in alphas {
                let alpha = (alpha + PI).rem_euclid(TAU) - PI;
                let push = Action::Push { alpha, interval: [alpha, alpha] };
                let want = model.step(&push, s).map(|t| model.rep[t.0 as usize]);
                prop_assert_eq!(model.apply(&push, s), want, "state {:?} alpha {}", s, alpha);
            }
        }
    }

    #[test]
    fn restricted_devices_command_only_what_they_can(seed in any::<u64>(), n in 5usize..12) {
        // An indexed fence within ±45° and a tilt table in 5° steps: every commanded angle is a
        // multiple of its step within range, strictly inside its reported interval, and the
        // plan verifies. A restriction never shortens a plan.
        let Some((p, c)) = random_part(seed, n) else { return Ok(()) };
        let h = hull(&p);
        let land = Landscape::new(&h, c, &Tolerances::default());
        let device = DeviceLimits {
            max_rotation: PI / 4.0,
            rotation_step: Some(PI / 12.0),
            tilt_step: Some(PI / 36.0),
        };
        let o = PlanOptions::default().squeeze(true).budget_beliefs(5_000);
        let free = shortest_plan(&land, &o).unwrap();
        let r = shortest_plan(&land, &o.limits(device)).unwrap();
        // (Compared below only where both are proven shortest: within a budget the free device's
        // larger search can stop at a pair-merging plan the restricted one beats.)
        if r.status == PlanStatus::Found {
            prop_assert!(r.verified, "{:?}", r.verification);
            for s in &r.steps[1..] {
                let step = match s.action {
                    StepKind::Tilt => PI / 36.0,
                    _ => PI / 12.0,
                };
                let k = s.angle / step;
                prop_assert!((k - k.round()).abs() < 1e-9, "{s:?} is not a multiple of {step}");
                if s.action != StepKind::Tilt {
                    prop_assert!(s.angle.abs() <= PI / 4.0 + 1e-12, "{s:?} beyond ±45°");
                }
                prop_assert!(s.interval[0] < s.angle && s.angle < s.interval[1], "{s:?}");
            }
            if free.status == PlanStatus::Found && free.shortest && r.shortest {
                prop_assert!(free.cost <= r.cost);
            }
        }
    }

    #[test]
    fn search_length_equals_brute_force_on_small_parts(
        seed in any::<u64>(),
        n in 4usize..7,
        squeeze in any::<bool>(),
        exact_device in any::<bool>(),
    ) {
        let Some((p, c)) = random_part(seed, n) else { return Ok(()) };
        let h = hull(&p);
        let tol = Tolerances::default();
        let land = Landscape::new(&h, c, &tol);
        let group = symmetry_of(&land);
        let base = if exact_device { exact() } else { PlanOptions::default() };
        let options = base.squeeze(squeeze);
        let model = PlanModel::new(&land, &group, &options).unwrap();
        let initial = model.initial_belief();
        prop_assume!(initial.len() <= 8);
        let r = plan_in(&model, &group, &options);
        prop_assume!(r.status == PlanStatus::Found);
        let found = r.length.unwrap() - 1;
        prop_assume!(found <= 3);
        // Nothing shorter exists, and the found length is reachable by brute force.
        prop_assert_eq!(brute_force(&model, &initial, found), Some(found));
    }

    #[test]
    fn critical_intervals_cover_every_push_tilt_and_squeeze(seed in any::<u64>(), n in 5usize..10) {
        // Any push or tilt parameter (not a tie) has the effect of one of the model's candidate
        // actions on the initial belief: the discretisation misses no outcome.
        let Some((p, c)) = random_part(seed, n) else { return Ok(()) };
        let h = hull(&p);
        let tol = Tolerances::default();
        let land = Landscape::new(&h, c, &tol);
        let group = symmetry_of(&land);
        let o = PlanOptions::default().squeeze(true);
        let model = PlanModel::new(&land, &group, &o).unwrap();
        let belief = model.initial_belief();
        let mut choices = Vec::new();
        model.actions(&belief, &mut choices);
        let images: Vec<Vec<StateId>> = choices
            .iter()
            .filter_map(|c| image(&model, &c.action, &belief))
            .collect();
        for i in 0..720 {
            let alpha = -PI + TAU * (i as f64 + 0.37) / 720.0;
            let a = Action::Push { alpha, interval: [alpha, alpha] };
            if let Some(img) = image(&model, &a, &belief) {
                prop_assert!(images.contains(&img), "push {alpha}");
            }
            let a = Action::Squeeze { alpha, interval: [alpha, alpha] };
            if let Some(img) = image(&model, &a, &belief) {
                prop_assert!(images.contains(&img), "squeeze {alpha}");
            }
            let theta = o.device.max_tilt * (i as f64 + 0.37) / 720.0;
            let a = Action::Tilt { theta, interval: [theta, theta] };
            if let Some(img) = image(&model, &a, &belief) {
                // Below every breakpoint the belief falls back, each state one release further
                // (only its release yaw widens), which the model does not offer.
                let poses = |b: &[StateId]| {
                    let mut v: Vec<_> =
                        b.iter().map(|&s| (model.state(s).face, model.state(s).edge())).collect();
                    v.sort();
                    v
                };
                let fell_back = poses(&img) == poses(&belief)
                    && img.iter().all(|&s| model.state(s).releases == 1);
                prop_assert!(fell_back || images.contains(&img), "tilt {theta}");
            }
        }
    }
}

/// Plans for a sample of the real meshes of `../shared/datasets/real` (every 8th of MANIFEST.csv),
/// with the median planning time. Ignored by default (slow to load); run with `--ignored`.
#[test]
#[ignore]
fn real_parts_sample_plans_verify_and_are_timed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real");
    let Ok(text) = std::fs::read_to_string(dir.join("MANIFEST.csv")) else {
        eprintln!("skipped: ../shared/datasets/real not found");
        return;
    };
    let options = PlanOptions::default().budget_seconds(2.0);
    let mut times = Vec::new();
    let mut statuses = std::collections::BTreeMap::new();
    for line in text.lines().skip(1).step_by(8) {
        let path = dir.join(line.split(',').next().unwrap());
        let Ok(part) = sensorless::part::Part::load(&path, &Default::default()) else {
            continue;
        };
        let land = part.landscape();
        let t = std::time::Instant::now();
        let Ok(r) = shortest_plan(&land, &options) else {
            continue;
        };
        let dt = t.elapsed().as_secs_f64() * 1e3;
        times.push(dt);
        *statuses.entry(format!("{:?}", r.status)).or_insert(0) += 1;
        println!(
            "{:60} faces {:3} states {:4} order {:2} {:?} len {:?} expanded {:6} {dt:9.2} ms",
            line.split(',').next().unwrap(),
            r.stable_faces,
            r.initial_states,
            r.symmetry_order,
            r.status,
            r.length,
            r.beliefs_expanded
        );
        if r.status == PlanStatus::Found {
            assert!(r.verified, "{}: {:?}", path.display(), r.verification);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{} parts, statuses {statuses:?}, median {:.2} ms, max {:.2} ms",
        times.len(),
        times[times.len() / 2],
        times[times.len() - 1]
    );
}

/// Diameter of `poly` between jaws whose closing direction is `psi`.
fn width(poly: &[nalgebra::Point2<f64>], psi: f64) -> f64 {
    let u = nalgebra::Vector2::new(psi.cos(), psi.sin());
    let (lo, hi) = poly.iter().fold((f64::MAX, f64::MIN), |(lo, hi), v| {
        (lo.min(v.coords.dot(&u)), hi.max(v.coords.dot(&u)))
    });
    hi - lo
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn squeezes_match_a_descent_of_the_diameter(seed in any::<u64>(), n in 5usize..12) {
        // Independent of the squeeze function: from ψ + α, walk down the width d(ψ) in small
        // steps to its local minimum; the model's state after the squeeze must have its jaw
        // there (mod 2π), and its edge (when it has one) must touch the reference jaw, which
        // sits behind the part: both ends at the minimum of v·u(ψ').
        let Some((p, c)) = random_part(seed, n) else { return Ok(()) };
        let h = hull(&p);
        let tol = Tolerances::default();
        let land = Landscape::new(&h, c, &tol);
        let concrete = sensorless::margin::identity_group(&h);
        // The paper's jaw, which touches the resting face alone: the squeeze function is the
        // face's (the jaw's footprint and the gripper's lift are tested in tests/lift.rs).
        let options = PlanOptions::default()
            .squeeze(true)
            .device(Device::default().jaw_height(0.0));
        let model = PlanModel::new(&land, &concrete, &options).unwrap();
        let mut checked = 0;
        for s in model.initial_states() {
            let st = *model.state(s);
            let poly = &land.faces[st.face.0].polygon;
            for i in 0..24 {
                let alpha = -PI + TAU * (i as f64 + 0.41) / 24.0;
                let a = Action::Squeeze { alpha, interval: [alpha, alpha] };
                let Some(next) = model.step(&a, s) else { continue };
                checked += 1;
                // Independent of the squeeze function: the model's end ψ' must be reached from
                // ψ + α by going downhill in the width d(ψ) all the way (sampled finely along
                // the way), and be a local minimum of d. (A walk with finite steps could jump a
                // basin narrower than its step; this check cannot fail that way.)
                let start = st.jaw + alpha;
                let ns = model.state(next);
                let d = |x: f64| width(poly, x);
                // Downhill from the start, the way the width decreases.
                let dir = if d(start + 1e-7) < d(start - 1e-7) { 1.0 } else { -1.0 };
                let end = start + dir * (dir * (ns.jaw - start)).rem_euclid(TAU);
                let samples = 4000;
                for k in 0..samples {
                    let (a, b) = (
                        start + (end - start) * k as f64 / samples as f64,
                        start + (end - start) * (k + 1) as f64 / samples as f64,
                    );
                    prop_assert!(d(b) <= d(a) + 1e-12, "face {} α {alpha}: width rises on the way from {start} to {end}", st.face.0);
                }
                prop_assert!(d(end + 1e-6) >= d(end) - 1e-12 && d(end - 1e-6) >= d(end) - 1e-12, "face {} α {alpha}: {end} is not a local minimum", st.face.0);
                if let Some(e) = ns.edge() {
                    let u = nalgebra::Vector2::new(ns.jaw.cos(), ns.jaw.sin());
                    let min = poly.iter().map(|v| v.coords.dot(&u)).fold(f64::MAX, f64::min);
                    let m = poly.len();
                    for v in [poly[e.0], poly[(e.0 + 1) % m]] {
                        prop_assert!((v.coords.dot(&u) - min).abs() < 1e-9 * h.diagonal.max(1.0), "edge {e} not on the reference jaw");
                    }
                }
            }
        }
        // Ties are measure zero: almost every squeeze was decided and checked.
        prop_assert!(checked * 10 >= model.initial_states().count() * 24 * 9, "{checked}");
    }
}

/// An independent check of `not_orientable`: wherever the paper's Theorem holds and its plan (a
/// sequence of pushes and tilts of this very model) replays to one pose, a plan exists, so the
/// planner must never claim a proof of impossibility there. Over every bundled part whose plans
/// start where the paper's does: from the stable faces only (a planner's tentative face, one a
/// real part may rest on without being stable, is no start of the paper's plan).
#[test]
fn not_orientable_never_contradicts_a_verified_paper_plan() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "obj"))
        .collect();
    paths.sort();
    let (mut proofs, mut theorems) = (0, 0);
    for path in &paths {
        let part = sensorless::part::Part::load(path, &Default::default()).unwrap();
        let land = part.landscape();
        let Ok(mechanics) = sensorless::analysis::Mechanics::new(&land) else {
            continue;
        };
        // One model for both: the paper's exact device.
        let t = mechanics.theorem(&land, &Device::exact());
        let paper_works = t.holds && t.paper_plan.as_ref().is_some_and(|p| p.verified);
        theorems += usize::from(paper_works);
        let r = shortest_plan(&land, &exact().budget_beliefs(2_000)).unwrap();
        if r.status == PlanStatus::NotOrientable && r.tentative_faces == 0 {
            proofs += 1;
            assert!(
                !paper_works,
                "{}: not_orientable ({:?}) although the paper's plan works",
                path.display(),
                r.reason
            );
        }
    }
    assert!(
        proofs >= 5 && theorems >= 5,
        "{proofs} proofs, {theorems} theorems"
    );
}

/// One answer per part and settings: `plan`, `analyze`, `batch` and `sweep` search with the same
/// default budget (a work budget, the same on any machine), so the wedge, whose shortest plan is
/// beyond it, gets the same pair-merging plan from each.
#[test]
fn every_command_searches_with_one_default_budget() {
    use sensorless::analysis::{analyze_with, AnalyzeOptions};
    let plan = PlanOptions::default();
    assert_eq!(AnalyzeOptions::default().plan, plan);
    assert_eq!(
        sensorless::batch::BatchOptions::default().analyze.plan,
        plan
    );
    let sweep = sensorless::sweep::SweepOptions::default().plan;
    assert_eq!(
        (
            sweep.budget_beliefs,
            sweep.budget_seconds,
            sweep.budget_work
        ),
        (plan.budget_beliefs, plan.budget_seconds, plan.budget_work)
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/wedge.obj");
    let part = sensorless::part::Part::load(&path, &Default::default()).unwrap();
    let alone = shortest_plan(&part.landscape(), &plan).unwrap();
    let analysis = analyze_with(&part, &AnalyzeOptions::default());
    let inside = analysis.plan.expect("a plan document");
    let doc = serde_json::to_value(&inside).unwrap();
    assert_eq!(doc["length"].as_u64(), alone.length.map(|l| l as u64));
    assert_eq!(doc["shortest"].as_bool(), Some(alone.shortest));
    let steps: Vec<f64> = alone.steps.iter().map(|s| s.angle).collect();
    let doc_steps: Vec<f64> = doc["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["angle"].as_f64().unwrap())
        .collect();
    assert_eq!(steps, doc_steps);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Issue 16, item 6 (the tie of a Voron z-chain bracket's plan, every replay a tie at one
    /// push): no push of a found plan is commanded on a critical value. Replayed state by state
    /// through the push functions (not the model), every jaw angle a push commands keeps at least
    /// the device's jaw accuracy plus its friction band from every breakpoint of the push function
    /// that decides it (the jaw's footprint's where it reaches beyond the face the state rests
    /// on, the face's otherwise): on the exact device (nothing but the tie tolerance), and on the
    /// default one. Boxes and prisms have many equal critical angles, where ties hide.
    #[test]
    fn no_push_of_a_plan_is_commanded_on_a_critical_value(
        seed in any::<u64>(),
        n in 5usize..12,
        shape in 0usize..3,
        exact in any::<bool>(),
    ) {
        let Some((p, c)) = varied_part(seed, n, shape) else { return Ok(()) };
        let h = hull(&p);
        let land = Landscape::new(&h, c, &Tolerances::default());
        let device = if exact { Device::exact() } else { Device::default() };
        let options = PlanOptions::default().device(device).budget_beliefs(5_000);
        let r = shortest_plan(&land, &options).unwrap();
        if r.status != PlanStatus::Found {
            return Ok(());
        }
        prop_assert!(r.verified, "{:?}", r.verification);
        let keep = device.jaw_accuracy + device.jaw_friction.atan();
        let tie = Tolerances::default().angle;
        let mut replay = Replay::new(&land, &device);
        let mut belief = replay.initial_poses().unwrap();
        for (i, step) in r.steps.iter().enumerate().skip(1) {
            let command = step.command();
            if let Command::Push(alpha) = command {
                for pose in &belief {
                    // The push function that decides the push: the jaw's footprint's where it
                    // reaches beyond the face (`sensorless::lift`), the face's otherwise.
                    let footprint = replay.footprint(pose.face).and_then(|f| f.push.clone());
                    let pf = match footprint {
                        Some(pf) => pf,
                        None => replay.push_function(pose.face).expect("a stable face").clone(),
                    };
                    let jaw = (pose.jaw + alpha).rem_euclid(TAU);
                    for b in &pf.breakpoints {
                        let d = (jaw - b.jaw_angle + PI).rem_euclid(TAU) - PI;
                        prop_assert!(
                            d.abs() > tie && d.abs() >= keep * (1.0 - 1e-9),
                            "step {i} on face {}: jaw {jaw} is {} from the breakpoint at {} \
                             (must keep {keep})",
                            pose.face.0, d.abs(), b.jaw_angle
                        );
                    }
                }
            }
            belief = belief
                .iter()
                .map(|&p| replay.step(p, command))
                .collect::<Result<_, _>>()
                .map_err(|e| TestCaseError::fail(format!("step {i}: {e}")))?;
        }
    }
}

/// The 7/8 cube (a 40-cube without one octant, centred on the origin as trimesh's
/// `7_8ths_cube.stl`), its hull's vertices rounded through float32 rotated coordinates as a
/// float32 file rounds them, and its centre of mass the solid's: symmetric under the three
/// turns about its diagonal. Tilts off the triangular cut face land on a square face with no
/// edge along the jaw, and the three symmetric landings, a few 1e-7 rad apart, are one pose of
/// the real part: they must not leave the quotient's tilts undecided ("ambiguous tips"), and
/// the part has a plan up to symmetry.
#[test]
fn near_duplicate_landings_of_symmetric_tilts_are_one_state() {
    // A rotation that makes the float32 rounding differ between symmetric vertices.
    let turn = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.1);
    let round = |p: Point3<f64>| {
        let q = turn * p;
        Point3::new(q.x as f32 as f64, q.y as f32 as f64, q.z as f32 as f64)
    };
    let points: Vec<Point3<f64>> = [
        (-20.0, -20.0, -20.0),
        (20.0, -20.0, -20.0),
        (-20.0, 20.0, -20.0),
        (-20.0, -20.0, 20.0),
        (20.0, 20.0, -20.0),
        (20.0, -20.0, 20.0),
        (-20.0, 20.0, 20.0),
        (20.0, 20.0, 0.0),
        (20.0, 0.0, 20.0),
        (0.0, 20.0, 20.0),
    ]
    .iter()
    .map(|&(x, y, z)| round(Point3::new(x, y, z)))
    .collect();
    // The solid's centroid: the cube's (0) less the octant's (10, 10, 10) at 1/8 of the volume.
    let c = -10.0 / 7.0;
    let hull = common::convex_part("seven_eighths_cube", &points);
    let part = sensorless::part::Part::from_mesh(
        hull.mesh.clone(),
        &sensorless::part::PartOptions {
            com: Some(turn * Point3::new(c, c, c)),
            ..Default::default()
        },
    )
    .unwrap();
    let land = part.landscape();
    let group = symmetry_of(&land);
    assert_eq!(group.order(), 3);
    let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
    assert_eq!(model.ambiguous_tips, 0);
    let r = shortest_plan(&land, &PlanOptions::default()).unwrap();
    assert_eq!(r.status, PlanStatus::Found, "{:?}", r.reason);
    assert_eq!(r.goal, Goal::UniqueUpToSymmetry);
    assert!(r.verified, "{:?}", r.verification);
}

/// An isosceles triangular prism (the triangle (0, −10), (−10, 10), (10, 10), 20 long), exact and
/// symmetric under the half-turn about its axis of symmetry: its symmetric states' tilts land
/// symmetrically, so the quotient leaves none undecided, and it has a plan up to symmetry at the
/// default device. (Symmetry images of rolled states were once matched within the group's
/// tolerance, a length, read as an angle: this part then had "ambiguous tips" and no plan. The
/// rigid-body simulator runs the plan in 100 of 100 trials with ±0.5° errors.)
#[test]
fn an_exact_symmetric_prism_has_symmetric_tilts_and_a_plan_up_to_symmetry() {
    let mut p = Vec::new();
    for z in [0.0, 20.0] {
        for (x, y) in [(0.0, -10.0), (-10.0, 10.0), (10.0, 10.0)] {
            p.push(Point3::new(x, y, z));
        }
    }
    let part = common::convex_part("wedge_prism", &p);
    let land = part.landscape();
    let group = symmetry_of(&land);
    assert_eq!(group.order(), 2);
    let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
    assert_eq!(model.ambiguous_tips, 0);
    assert_eq!(model.tilt_disagreement, None);
    let r = shortest_plan(&land, &PlanOptions::default()).unwrap();
    assert_eq!(r.status, PlanStatus::Found, "{:?}", r.reason);
    assert_eq!(r.goal, Goal::UniqueUpToSymmetry);
    assert!(r.verified, "{:?}", r.verification);
}
