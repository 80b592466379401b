//! The release yaw (`Device::release_yaw`): a part released from a tilt lands turned about the
//! vertical, and the turns of tilts in a row add up until a push squares the part again. Checked
//! against the model's own bookkeeping on a box (derivable by hand), against the replay of every
//! found plan of the bundled parts (every push after n tilts keeps n release yaws more from every
//! breakpoint), and against the verification and the simulator on the wedge, whose plan for
//! exact landings failed half of its simulated trials at step 9.

use std::path::Path;

use sensorless::device::Device;
use sensorless::hull::FaceId;
use sensorless::margin::{identity_group, step_action};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{
    shortest_plan, symmetry_of, verify_plan, Action, BeliefModel, PlanModel, PlanOptions, Step,
    StepKind, MAX_RELEASES,
};
use sensorless::replay::Replay;

mod common;
use common::convex_part;

/// The angle between two directions, in [0, π].
fn circular_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

fn bundled(name: &str) -> Part {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("datasets/bundled")
        .join(name);
    Part::load(&path, &PartOptions::default()).expect("bundled part loads")
}

#[test]
fn every_tilt_adds_a_release_yaw_until_a_push_and_the_model_follows_max_releases() {
    let part = bundled("box_1x2x3.obj");
    let land = part.landscape();
    let device = Device::default();
    let options = PlanOptions::default().device(device);
    // Without the symmetry quotient: tilts of a symmetric part land on orbit representatives.
    let group = identity_group(land.hull);
    let model = PlanModel::new(&land, &group, &options).unwrap();
    // A tilt of 0.1 rad is below every transitional angle of the box (≥ 18.4°): it falls back.
    let tilt = Action::Tilt {
        theta: 0.1,
        interval: [0.05, 0.15],
    };
    let push = Action::Push {
        alpha: 0.0,
        interval: [-0.01, 0.01],
    };
    for s0 in model.initial_states() {
        let base = model.state(s0);
        assert_eq!(base.releases, 0);
        let mut s = s0;
        for n in 1..=MAX_RELEASES {
            s = model.step(&tilt, s).expect("a box falls back, decided");
            let st = model.state(s);
            assert_eq!(
                (st.face, st.edge(), st.releases),
                (base.face, base.edge(), n)
            );
            let grown = model.jaw_uncertainty(s) - model.jaw_uncertainty(s0);
            assert!(
                (grown - f64::from(n) * device.release_yaw).abs() < 1e-12,
                "{n} releases widen the jaw's uncertainty by {grown} rad"
            );
            // A push straight on squares the part again: the state after no tilt.
            assert_eq!(model.step(&push, s), Some(s0));
        }
        assert_eq!(
            model.step(&tilt, s),
            None,
            "a tilt after {MAX_RELEASES} in a row"
        );
    }
    // Without release yaw a tilt that falls back is the identity, as in the paper.
    let exact = PlanOptions::default().device(device.release_yaw(0.0));
    let model = PlanModel::new(&land, &group, &exact).unwrap();
    for s0 in model.initial_states() {
        assert_eq!(model.step(&tilt, s0), Some(s0));
    }
}

#[test]
fn every_push_after_tilts_keeps_their_release_yaws_from_every_breakpoint() {
    let device = Device::default();
    let options = PlanOptions::default().device(device);
    let mut pushes_after_tilts = 0;
    let mut plans = 0;
    let mut names: Vec<String> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with(".obj"))
            .collect();
    names.sort();
    for name in &names {
        let part = bundled(name);
        let land = part.landscape();
        let plan = shortest_plan(&land, &options).unwrap();
        if !plan.verified {
            continue;
        }
        plans += 1;
        let model = PlanModel::new(&land, &symmetry_of(&land), &options).unwrap();
        let mut replay = Replay::new(&land, &device);
        for start in replay.initial_poses().unwrap() {
            let mut pose = start;
            let mut tilts = 0u32;
            for (i, step) in plan.steps.iter().enumerate().skip(1) {
                if step.action == StepKind::Push {
                    let slot = model.slot_of[pose.face.0].unwrap();
                    let pf = model.faces[slot].deciding_push().unwrap();
                    let jaw = pose.jaw + step.angle;
                    let nearest = pf
                        .breakpoints
                        .iter()
                        .map(|b| circular_distance(jaw, b.jaw_angle))
                        .fold(f64::INFINITY, f64::min);
                    let needed = f64::from(tilts) * device.release_yaw
                        + device.jaw_accuracy
                        + device.friction_band();
                    assert!(
                        nearest >= needed - 1e-9,
                        "{name}, step {}: the push after {tilts} tilts is {:.3}° from a \
                         breakpoint of face {}, not the {:.3}° it needs",
                        i + 1,
                        nearest.to_degrees(),
                        pose.face.0,
                        needed.to_degrees()
                    );
                    pushes_after_tilts += usize::from(tilts > 0);
                }
                tilts = match step.action {
                    StepKind::Tilt => tilts + 1,
                    _ => 0,
                };
                pose = replay.step(pose, step.command()).unwrap();
            }
        }
    }
    // Guards that the property is checked on something, not results.
    assert!(plans >= 5, "{plans} bundled plans");
    assert!(
        pushes_after_tilts >= 20,
        "{pushes_after_tilts} pushes after tilts"
    );
}

/// The wedge's plan for exact landings (release yaw 0), the one stop 31's simulation found
/// failing at its push after a tilt, 2.6° from a breakpoint.
fn wedge_plan_for_exact_landings() -> (Part, Vec<Step>, (FaceId, sensorless::pose::EdgeId)) {
    let part = bundled("wedge.obj");
    let land = part.landscape();
    let options = PlanOptions::default().device(Device::default().release_yaw(0.0));
    let plan = shortest_plan(&land, &options).unwrap();
    assert!(plan.verified);
    let f = plan.final_state.unwrap();
    let steps = plan.steps.clone();
    drop(land);
    (part, steps, (f.face, f.edge))
}

#[test]
fn a_plan_for_exact_landings_fails_the_verification_with_the_release_yaw() {
    let (part, steps, goal) = wedge_plan_for_exact_landings();
    let land = part.landscape();
    let group = symmetry_of(&land);
    let actions: Vec<Action> = steps.iter().skip(1).map(step_action).collect();
    let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
    let v = verify_plan(&model, &group, &actions, goal, 64);
    assert!(!v.ok, "{v:?}");
    let why = v.first_failure.unwrap();
    assert!(
        why.contains("every landing after a tilt turned by"),
        "{why}"
    );
    // The same plan on exact landings verifies.
    let exact = PlanOptions::default().device(Device::default().release_yaw(0.0));
    let model = PlanModel::new(&land, &group, &exact).unwrap();
    assert!(verify_plan(&model, &group, &actions, goal, 64).ok);
}

#[test]
fn a_landing_that_may_have_turned_past_half_the_angle_to_the_next_edge_is_no_goal() {
    // A regular 24-gon prism standing on an end: its edges' normals are 15° apart, so after n
    // landings turned by up to 3.5° each the edge along the jaw is known while 3.5° · n < 7.5°:
    // after two tilts, not after three (nor can the device tilt about it then).
    let points: Vec<nalgebra::Point3<f64>> = (0..24)
        .flat_map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 24.0;
            [0.0, 0.5].map(|z| nalgebra::Point3::new(a.cos(), a.sin(), z))
        })
        .collect();
    let part = convex_part("prism", &points);
    let land = part.landscape();
    // A table without friction: no push lifts the prism, so the model has its tilts.
    let device = Device::default().table_friction(0.0);
    let model = PlanModel::new(
        &land,
        &identity_group(land.hull),
        &PlanOptions::default().device(device),
    )
    .unwrap();
    let tilt = Action::Tilt {
        theta: 0.05,
        interval: [0.04, 0.06],
    };
    // An end face: the centre of mass lowest above it.
    let end = model
        .initial_states()
        .min_by(|&a, &b| {
            let h = |s| land.faces[model.state(s).face.0].com_height;
            h(a).total_cmp(&h(b))
        })
        .expect("a start");
    let mut s = end;
    let mut goals = vec![model.is_goal(&[s])];
    for _ in 0..3 {
        s = match model.step(&tilt, s) {
            Some(t) => t,
            None => break,
        };
        goals.push(model.is_goal(&[s]));
    }
    assert_eq!(
        goals,
        vec![true, true, true, false],
        "goal after 0, 1, 2, 3 tilts"
    );
    assert_eq!(
        model.step(&tilt, s),
        None,
        "no tilt about an edge no longer known"
    );
}
