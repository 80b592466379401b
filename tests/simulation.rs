//! The rigid-body simulator against facts that do not come from the quasi-static model: the
//! symmetry of the cube and the regular tetrahedron (every face equally likely), the known
//! dynamic bias of a 1×2×3 box towards its largest faces, and determinism across thread counts.

mod common;

use std::path::Path;

use sensorless::part::{Part, PartOptions};
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::solid_angle_probabilities;
use sensorless::simulation::{drop_distribution, drop_trials, DropSettings};
use sensorless::simulation::{PhysicsSettings, Settled, SimPart};

fn bundled(name: &str) -> Part {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("datasets/bundled")
        .join(name);
    Part::load(&path, &PartOptions::default()).expect("bundled part loads")
}

fn drops(trials: usize) -> DropSettings {
    DropSettings {
        trials,
        ..Default::default()
    }
}

/// Pearson's χ² statistic of `counts` against equal shares.
fn chi_square_uniform(counts: &[usize]) -> f64 {
    let n: usize = counts.iter().sum();
    let expected = n as f64 / counts.len() as f64;
    counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum()
}

fn counts(part: &Part, trials: usize) -> (Vec<usize>, usize) {
    let sim = SimPart::new(part, part.mass.center_of_mass).unwrap();
    let settled = drop_trials(&sim, &PhysicsSettings::for_drops(), &drops(trials));
    let mut counts = vec![0; part.hull.faces.len()];
    let mut never = 0;
    for s in settled {
        match s {
            Settled::AtRest { face, .. } => counts[face.0] += 1,
            Settled::NeverAtRest { .. } => never += 1,
        }
    }
    (counts, never)
}

#[test]
fn a_cube_and_a_regular_tetrahedron_land_on_every_face_alike() {
    // χ² critical values at p = 0.001: 20.52 for 5 degrees of freedom, 16.27 for 3. The seed is
    // fixed, so the test is deterministic; the bound says the counts are what uniform shares give.
    for (name, faces, critical) in [
        ("cube.obj", 6, 20.52),
        ("regular_tetrahedron.obj", 4, 16.27),
    ] {
        let part = bundled(name);
        assert_eq!(part.hull.faces.len(), faces);
        let (counts, never) = counts(&part, 600);
        assert_eq!(never, 0, "{name}: every drop comes to rest");
        let chi2 = chi_square_uniform(&counts);
        assert!(chi2 < critical, "{name}: counts {counts:?}, χ² {chi2:.2}");
    }
}

#[test]
fn a_1x2x3_box_lands_on_its_largest_faces_more_often_than_their_solid_angle() {
    let part = bundled("box_1x2x3.obj");
    let land = part.landscape();
    let solid = solid_angle_probabilities(&land).unwrap();
    let gauss = gauss_map_probabilities(&land).unwrap();
    let sim = SimPart::new(&part, part.mass.center_of_mass).unwrap();
    let d = drop_distribution(
        &sim,
        &land,
        Some(&solid),
        Some(&gauss),
        &PhysicsSettings::for_drops(),
        &drops(1000),
    )
    .unwrap();
    assert_eq!(d.at_rest, 1000);
    assert_eq!(d.off_model.count, 0, "every rest is on a stable face");
    // The three face pairs by area: 2×3, 1×3, 1×2 (faces of equal area have equal normals' axis).
    let area = |f: usize| part.hull.faces[f].area;
    let mut pairs: Vec<(f64, usize, f64)> = Vec::new();
    for f in &d.faces {
        let a = area(f.face.0);
        match pairs.iter_mut().find(|p| (p.0 - a).abs() < 1e-9 * a) {
            Some(p) => {
                p.1 += f.dynamic.count;
                p.2 += f.solid_angle.unwrap();
            }
            None => pairs.push((a, f.dynamic.count, f.solid_angle.unwrap())),
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    assert_eq!(pairs.len(), 3);
    assert!(
        pairs[0].1 > pairs[1].1 && pairs[1].1 > pairs[2].1,
        "dynamic order follows area: {pairs:?}"
    );
    let (low, _) = sensorless::simulation::wilson(pairs[0].1, d.at_rest);
    assert!(
        low > pairs[0].2,
        "the largest pair's share ({} of {}) is above its solid-angle share {:.3}",
        pairs[0].1,
        d.at_rest,
        pairs[0].2
    );
}

#[test]
fn the_same_seed_gives_the_same_drops_on_one_and_two_threads() {
    let part = bundled("l_bracket.obj");
    let sim = SimPart::new(&part, part.mass.center_of_mass).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| drop_trials(&sim, &PhysicsSettings::for_drops(), &drops(64)))
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_drop_that_has_not_come_to_rest_is_reported_never_assigned() {
    let part = bundled("box_1x2x3.obj");
    let land = part.landscape();
    let sim = SimPart::new(&part, part.mass.center_of_mass).unwrap();
    // A quarter of a second: the box released half a diagonal up is still falling or bouncing.
    let physics = PhysicsSettings {
        max_time: 0.25,
        ..Default::default()
    };
    let d = drop_distribution(&sim, &land, None, None, &physics, &drops(20)).unwrap();
    assert_eq!(d.at_rest, 0);
    assert_eq!(d.never_at_rest.count, 20);
    assert!(d.faces.iter().all(|f| f.dynamic.count == 0));
    assert_eq!(d.total_variation.solid_angle, None);
}

mod plans {
    use super::*;
    use sensorless::device::Device;
    use sensorless::hull::FaceId;
    use sensorless::plan::{shortest_plan, symmetry_of, PlanOptions, Step};
    use sensorless::replay::Command;
    use sensorless::simulation::{simulate_plan, ExecuteSettings, JawSettings, PlanSimulation};

    fn settings(trials: usize, noise_angle: f64) -> ExecuteSettings {
        ExecuteSettings {
            trials,
            seed: 7,
            noise_angle,
            noise_com: 0.0,
            jaw: JawSettings::for_device(&Device::default()),
            drop: DropSettings::default(),
        }
    }

    fn run(part: &Part, commands: &[Command], s: &ExecuteSettings) -> PlanSimulation {
        let anything = |_: FaceId, _: sensorless::pose::EdgeId| true;
        run_to(part, &part.landscape(), commands, &anything, s)
    }

    /// The shortest plan under `options`, asserted verified: its commands and the poses its final
    /// pose stands for (its images under the part's symmetry).
    fn verified_plan(
        land: &sensorless::pose::Landscape,
        options: &PlanOptions,
    ) -> (Vec<Command>, Vec<(FaceId, sensorless::pose::EdgeId)>) {
        let plan = shortest_plan(land, options).unwrap();
        assert!(plan.verified);
        let f = plan.final_state.unwrap();
        let claimed = symmetry_of(land).pose_images(&land.faces, f.face, f.edge);
        (plan.steps.iter().map(Step::command).collect(), claimed)
    }

    /// `commands` simulated on the default device, a trial succeeding where it ends in `goal`.
    fn run_to(
        part: &Part,
        land: &sensorless::pose::Landscape,
        commands: &[Command],
        goal: &(dyn Fn(FaceId, sensorless::pose::EdgeId) -> bool + Sync),
        s: &ExecuteSettings,
    ) -> PlanSimulation {
        let device = Device::default();
        simulate_plan(
            part,
            land,
            &device,
            commands,
            goal,
            &PhysicsSettings::default(),
            s,
        )
        .unwrap()
    }

    #[test]
    fn a_push_on_a_box_aligns_the_edge_mason_s_rule_predicts() {
        // Drops in random orientations meet the jaw at every angle; only those within a few
        // degrees of a breakpoint of the push function (a box's diagonals) may end on the other
        // edge, so nearly every push agrees with the quasi-static prediction.
        let part = bundled("box_1x2x3.obj");
        let sim = run(&part, &[Command::Push(0.0)], &settings(40, 0.0));
        assert_eq!(
            sim.failures,
            vec![],
            "every trial ends with an edge along the jaw"
        );
        assert!(
            sim.diverged_at_step[0] <= 4,
            "{} of 40 pushes end on another edge than Mason's rule says",
            sim.diverged_at_step[0]
        );
    }

    #[test]
    fn a_thin_plate_with_filleted_corners_turns_as_mason_s_rule_predicts() {
        // A 2 × 2 plate 0.015 thick whose corners are quarter circles of radius 0.05 in four
        // segments: its two large faces have 20 vertices. parry makes a polyhedron's contact from
        // the first four vertices of a face, so without the simulator's face pads the plate rests
        // on one corner and the deepest point, and 16 of these 20 trials left Mason's rule at one
        // of their two pushes. A push 20° off an edge is 25° from the breakpoint at the corner.
        let mut points = Vec::new();
        for (c, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .into_iter()
            .enumerate()
        {
            for i in 0..=4 {
                let a = std::f64::consts::FRAC_PI_2 * (c as f64 + i as f64 / 4.0);
                let (x, y) = (sx * 0.95 + 0.05 * a.cos(), sy * 0.95 + 0.05 * a.sin());
                points.push(nalgebra::Point3::new(x, y, 0.0));
                points.push(nalgebra::Point3::new(x, y, 0.015));
            }
        }
        let part = common::convex_part("filleted_plate", &points);
        let commands = [Command::Push(0.0), Command::Push(20f64.to_radians())];
        let sim = run(&part, &commands, &settings(20, 0.0));
        let off: usize = sim.diverged_at_step.iter().sum();
        assert!(
            off <= 2,
            "{off} of 20 trials end a push on another edge than Mason's rule says ({:?})",
            sim.failures
        );
        assert_eq!(
            sim.failures,
            vec![],
            "every trial ends with an edge along the jaw"
        );
    }

    #[test]
    fn a_cube_falls_back_below_its_transitional_angle_and_tips_above_it() {
        // Every transitional angle of a cube is 45°.
        let part = bundled("cube.obj");
        for theta in [40f64, 50.0] {
            let commands = [Command::Push(0.0), Command::Tilt(theta.to_radians())];
            let sim = run(&part, &commands, &settings(24, 0.0));
            assert_eq!(
                sim.diverged_at_step[1], 0,
                "tilt {theta}°: the simulated landing is the predicted one"
            );
        }
    }

    #[test]
    fn the_1x2x3_box_plan_succeeds_in_every_trial_with_errors_inside_the_accuracy() {
        let part = bundled("box_1x2x3.obj");
        let land = part.landscape();
        let device = Device::default();
        let (commands, claimed) = verified_plan(&land, &PlanOptions::default());
        let goal = |face: FaceId, e: sensorless::pose::EdgeId| claimed.contains(&(face, e));
        // The plan keeps every command at least the device's accuracy from every critical value.
        let s = settings(60, device.jaw_accuracy.min(device.tilt_accuracy));
        let sim = run_to(&part, &land, &commands, &goal, &s);
        assert_eq!(sim.success.count, 60, "failures: {:?}", sim.failed_trials);
        let again = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    run_to(&part, &land, &commands, &goal, &settings(8, 0.01)).failed_trials
                })
        };
        assert_eq!(again(1), again(2), "the same seed, 1 and 2 threads");
    }

    /// A jaw far narrower than the box's plan needs ([`sensorless::reach`]: 0.964 diagonals,
    /// across its 20 × 30 face) is reported narrow, and in the simulator the box slides off it,
    /// in the trials whose drift along the jaw passes its end.
    #[test]
    fn a_jaw_the_reach_rule_calls_narrow_lets_the_box_slide_off() {
        use sensorless::reach::plan_jaw_reach;
        use sensorless::replay::Replay;
        use sensorless::simulation::FailureKind;
        let part = bundled("box_1x2x3.obj");
        let land = part.landscape();
        let device = Device::default().jaw_width(0.15);
        let (commands, claimed) = verified_plan(&land, &PlanOptions::default());
        let reach = plan_jaw_reach(&land, &mut Replay::new(&land, &device), &commands, &device)
            .expect("a plan with pushes");
        assert!(reach.narrow, "{reach:?}");
        let goal = |face: FaceId, e: sensorless::pose::EdgeId| claimed.contains(&(face, e));
        let mut s = settings(8, device.jaw_accuracy);
        s.jaw = JawSettings::for_device(&device);
        assert_eq!(s.jaw.width, 0.15);
        let sim = run_to(&part, &land, &commands, &goal, &s);
        let slid = sim
            .failed_trials
            .iter()
            .filter(|t| t.failure == Some(FailureKind::SlidOffJaw))
            .count();
        assert!(slid >= 1, "{:?}", sim.failures);
        // A trial slides off when its centre of mass drifts past the jaw's end: the reported
        // drift is past half the width exactly in those trials.
        for t in &sim.failed_trials {
            let off = t.failure == Some(FailureKind::SlidOffJaw);
            assert_eq!(t.drift > 0.075, off, "{t:?}");
        }
        assert!(sim.drift.max > 0.075, "{:?}", sim.drift);
    }

    /// A part is still before each step, as a device waits for it. The robotiq 85 adapter plate's
    /// plan stands it on a narrow side, its centre of mass 12 times higher than the side's
    /// half-width, where it rocks for seconds after it lands; a push meeting it mid-rock tipped it
    /// over in 11 of 20 trials at 60 % of the side's kick speed. Once still, no push below the
    /// kick speed tips it. The device's default jaw is faster, and the plan says so; a jaw at
    /// 150 % of the kick speed tips it, and the simulation counts those topples against the face
    /// the impact rule flags.
    #[test]
    fn a_slender_stance_pushed_below_its_kick_speed_does_not_tip_once_the_part_is_still() {
        use sensorless::impact::plan_kick;
        use sensorless::replay::Replay;
        use sensorless::simulation::FailureKind;
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(
            "../shared/datasets/real/robosuite/\
             grippers__meshes__robotiq_85_gripper__robotiq_85_gripper_adapter_plate.obj",
        );
        if !path.exists() {
            eprintln!("skipped: ../shared/datasets/real not found");
            return;
        }
        let part = Part::load(&path, &PartOptions::default()).unwrap();
        let land = part.landscape();
        let device = Device::default();
        let (commands, claimed) = verified_plan(&land, &PlanOptions::default());
        let kick = plan_kick(&land, &mut Replay::new(&land, &device), &commands, &device)
            .expect("a plan with pushes");
        assert!(kick.exceeded, "{kick:?}");
        let goal = |face: FaceId, e: sensorless::pose::EdgeId| claimed.contains(&(face, e));
        let pushed_over = |sim: &sensorless::simulation::PlanSimulation| -> Vec<_> {
            sim.failed_trials
                .iter()
                .filter(|t| t.failure == Some(FailureKind::ToppledDuringPush))
                .cloned()
                .collect()
        };
        let mut s = settings(20, device.jaw_accuracy);
        s.jaw.speed = 0.6 * kick.speed;
        let sim = run_to(&part, &land, &commands, &goal, &s);
        let toppled = pushed_over(&sim);
        assert!(toppled.is_empty(), "{toppled:?}");
        assert_eq!(sim.push_topples.trials, 0);
        // Half as fast again as the kick speed, pushes tip the still plate over from the face
        // the impact rule flags, and from no face it calls clear.
        let mut s = settings(10, device.jaw_accuracy);
        s.jaw.speed = 1.5 * kick.speed;
        let sim = run_to(&part, &land, &commands, &goal, &s);
        let toppled = pushed_over(&sim);
        assert!(toppled.len() >= 5, "{:?}", sim.failures);
        assert!(toppled.iter().all(|t| t.toppled_from.is_some()));
        assert_eq!(sim.push_topples.trials, toppled.len());
        assert_eq!(
            sim.push_topples.kick_exceeded,
            toppled.len(),
            "{:?}",
            sim.push_topples
        );
        assert!(sim.push_topples.clear.is_empty());
    }

    #[test]
    fn a_squeeze_on_a_box_turns_it_to_the_orientation_the_diameter_function_predicts() {
        // The squeeze function's breakpoints of the box's faces (1 × 2, 1 × 3, 2 × 3) are their
        // diagonals, 18.4°–33.7° from an edge's normal: a squeeze 45° and −135° from the edge
        // the push left flush is at least 11° from every one of them.
        let part = bundled("box_1x2x3.obj");
        for alpha in [45f64, -135.0] {
            let commands = [Command::Push(0.0), Command::Squeeze(alpha.to_radians())];
            let sim = run(&part, &commands, &settings(20, 0.0));
            assert_eq!(sim.failures, vec![], "squeeze {alpha}°");
            assert_eq!(
                sim.diverged_at_step[1], 0,
                "squeeze {alpha}°: the simulated orientation is the predicted one"
            );
        }
    }

    #[test]
    fn a_squeeze_turns_the_wedge_pressed_on_its_thin_edges_at_any_grip_force() {
        // On its sloped face (36.1 × 25) the wedge meets the table with edges of 33.7° and
        // 56.3°; a squeeze 45° from the edge the push left flush is 10.3° past a diagonal there
        // (5.2° and 6.3° on its other rectangular faces, beyond the jaws' friction and the
        // accuracy), so it turns the part to the nearer minimum of the diameter function. Where
        // the jaws pressed the thin edges, contacts with normals pointing down into the part held
        // it on the table (it turned 2° of 45°), the more often the harder the grip.
        let part = bundled("wedge.obj");
        let land = part.landscape();
        let commands = [Command::Push(0.0), Command::Squeeze(45f64.to_radians())];
        // No pose is the goal, so every trial is listed with its steps.
        let nowhere = |_: FaceId, _: sensorless::pose::EdgeId| false;
        for grip in [20.0, 100.0] {
            let mut s = settings(20, 0.0);
            s.jaw.grip = grip;
            let sim = run_to(&part, &land, &commands, &nowhere, &s);
            let mut on_sloped_face = 0;
            for t in &sim.failed_trials {
                // The initial push never tips the wedge. A squeeze the model leaves undecided
                // (within a band of a breakpoint) may end anywhere, tipped over too: a hard grip
                // on the wedge standing on a triangle, its centre of mass 12.5 high, once did. A
                // decided squeeze that tipped it would disagree below.
                assert_ne!(
                    t.failed_step,
                    Some(0),
                    "grip {grip}, trial {}: {t:?}",
                    t.trial
                );
                // A squeeze that ended in no pose (slid off, never at rest) was undecided too.
                let Some(squeeze) = t.steps.get(1) else {
                    let mut replay = sensorless::replay::Replay::new(&land, &Device::default());
                    assert!(
                        replay.step(t.steps[0].simulated, commands[1]).is_err(),
                        "grip {grip}, trial {}: {t:?}",
                        t.trial
                    );
                    continue;
                };
                // Where the model decides the squeeze (not within a band of a breakpoint), the
                // simulated part ends as it predicts.
                if let Some(p) = squeeze.predicted {
                    assert!(
                        squeeze.agrees,
                        "grip {grip}, trial {}: {squeeze:?}",
                        t.trial
                    );
                    on_sloped_face += usize::from(p.face == FaceId(0));
                }
            }
            assert_eq!(sim.failed_trials.len(), 20);
            assert!(
                on_sloped_face >= 3,
                "grip {grip}: {on_sloped_face} squeezes on face 0"
            );
        }
    }

    #[test]
    fn the_1x2x3_box_plan_with_squeezes_succeeds_in_every_trial_with_errors_inside_the_accuracy() {
        let part = bundled("box_1x2x3.obj");
        let land = part.landscape();
        let device = Device::default();
        let (commands, claimed) = verified_plan(&land, &PlanOptions::default().squeeze(true));
        assert!(
            commands.iter().any(|c| matches!(c, Command::Squeeze(_))),
            "the shortest plan squeezes: {commands:?}"
        );
        let goal = |face: FaceId, e: sensorless::pose::EdgeId| claimed.contains(&(face, e));
        let s = settings(20, device.jaw_accuracy.min(device.tilt_accuracy));
        let sim = run_to(&part, &land, &commands, &goal, &s);
        assert_eq!(sim.success.count, 20, "failures: {:?}", sim.failed_trials);
    }

    #[test]
    fn a_failed_trial_lists_every_step_with_its_first_disagreement_as_its_divergence() {
        // No pose is the goal, so every trial fails and is listed.
        let part = bundled("cube.obj");
        let land = part.landscape();
        let commands = [
            Command::Push(0.0),
            Command::Tilt(50f64.to_radians()),
            Command::Push(0.3),
        ];
        let nowhere = |_: FaceId, _: sensorless::pose::EdgeId| false;
        let sim = run_to(&part, &land, &commands, &nowhere, &settings(6, 0.01));
        assert_eq!(sim.failed_trials.len(), 6);
        for t in &sim.failed_trials {
            // A step that ended without a pose (off the jaw, never at rest) is not listed.
            match t.failed_step {
                None => assert_eq!(t.steps.len(), commands.len(), "trial {}", t.trial),
                Some(i) => assert!(t.steps.len() <= i + 1, "trial {}", t.trial),
            }
            let first = t.steps.iter().position(|s| !s.agrees);
            assert_eq!(first, t.diverged.map(|d| d.step), "trial {}", t.trial);
            for s in t.steps.iter().filter(|s| s.agrees) {
                assert_eq!(s.predicted.map(|p| p.face), Some(s.simulated.face));
            }
        }
    }

    #[test]
    fn a_rolled_landing_agrees_within_the_release_yaw() {
        use sensorless::pose::EdgeId;
        use sensorless::replay::Pose;
        use sensorless::simulation::agrees;
        let device = Device::default();
        let bound = device.release_yaw;
        let rolled = Pose {
            face: FaceId(2),
            jaw: 1.0,
            edge: None,
        };
        let at = |jaw: f64, edge: Option<usize>| Pose {
            face: FaceId(2),
            jaw,
            edge: edge.map(EdgeId),
        };
        // The simulator may call an edge flush within its 10° tolerance: the jaw decides.
        assert!(agrees(&rolled, &at(1.0 + 0.9 * bound, Some(3)), &device));
        assert!(agrees(&rolled, &at(1.0 - 0.9 * bound, None), &device));
        assert!(!agrees(&rolled, &at(1.0 + 1.1 * bound, None), &device));
        assert!(!agrees(
            &rolled,
            &Pose {
                face: FaceId(1),
                ..rolled
            },
            &device
        ));
        // A flush prediction is told by its edge.
        let flush = at(1.0, Some(3));
        assert!(agrees(&flush, &at(1.05, Some(3)), &device));
        assert!(!agrees(&flush, &at(1.0, Some(4)), &device));
        assert!(!agrees(&flush, &at(1.0, None), &device));
    }

    #[test]
    fn the_wedge_plan_holds_where_landings_after_tilts_turn() {
        // The simulated wedge lands turned by 2.0°–2.6° after its tilts. Its plan for exact
        // landings (release yaw 0) pushes 2.6° from a breakpoint after a tilt, and trials leave
        // the model there; the plan for the device's release yaw keeps every push after a tilt
        // 3.5° further from its breakpoints, and no trial leaves the model at such a push.
        let part = bundled("wedge.obj");
        let land = part.landscape();
        let device = Device::default();
        let after_tilts = |yaw: f64| {
            let options = PlanOptions::default().device(device.release_yaw(yaw));
            let plan = shortest_plan(&land, &options).unwrap();
            assert!(plan.verified);
            let commands: Vec<Command> = plan.steps.iter().map(Step::command).collect();
            let f = plan.final_state.unwrap();
            let goal = |face: FaceId, e: sensorless::pose::EdgeId| (face, e) == (f.face, f.edge);
            let sim = run_to(
                &part,
                &land,
                &commands,
                &goal,
                &settings(20, device.jaw_accuracy),
            );
            (1..commands.len())
                .filter(|&i| {
                    matches!(commands[i], Command::Push(_))
                        && matches!(commands[i - 1], Command::Tilt(_))
                })
                .map(|i| sim.diverged_at_step[i])
                .sum::<usize>()
        };
        let exact = after_tilts(0.0);
        assert!(
            exact >= 5,
            "{exact} of 20 trials left the model after a tilt"
        );
        assert_eq!(after_tilts(device.release_yaw), 0);
    }
}
