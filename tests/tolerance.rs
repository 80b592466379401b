//! Verdicts at the part's physical tolerance (issue "verdicts that hold for the physical part"):
//! a box whose mesh is off by a little, or chamfered, gets the ideal box's verdict; symmetry
//! groups of the classic solids at the default tolerance are their rotation groups and closed;
//! a rolling tilt carries a chamfered box over its chamfer; every plan's replay uses one jaw for
//! the whole belief; verdict stability on perturbed copies.

use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use sensorless::analysis::{analyze_with, AnalyzeOptions};
use sensorless::device::{Device, JawAfterTilt};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{shortest_plan, symmetry_of, Goal, PlanOptions, PlanResult, PlanStatus};
use sensorless::replay::{Command, Pose, Replay};
use sensorless::tip::{tilt, TiltOutcome};

mod common;
use common::convex_part;

fn box_points(a: f64, b: f64, c: f64) -> Vec<Point3<f64>> {
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    p
}

/// The box [0, a] × [0, b] × [0, c] with every edge chamfered by `k` (a 45° cut `k` wide on each
/// face): 24 vertices, 26 faces.
fn chamfered_box(a: f64, b: f64, c: f64, k: f64) -> Vec<Point3<f64>> {
    let mut p = Vec::new();
    for sx in [0.0, 1.0] {
        for sy in [0.0, 1.0] {
            for sz in [0.0, 1.0] {
                // Each corner becomes three points, each on one of the corner's faces.
                let inset = |s: f64, len: f64| if s == 0.0 { k } else { len - k };
                let at = |s: f64, len: f64| s * len;
                p.push(Point3::new(at(sx, a), inset(sy, b), inset(sz, c)));
                p.push(Point3::new(inset(sx, a), at(sy, b), inset(sz, c)));
                p.push(Point3::new(inset(sx, a), inset(sy, b), at(sz, c)));
            }
        }
    }
    p
}

fn verdict(part: &Part) -> (PlanStatus, Goal, usize) {
    let land = part.landscape();
    let r = shortest_plan(&land, &PlanOptions::default()).unwrap();
    (r.status, r.goal, r.symmetry_order)
}

#[test]
fn a_box_moved_by_a_little_or_chamfered_keeps_the_ideal_verdict() {
    let (a, b, c) = (10.0, 20.0, 30.0);
    let ideal = convex_part("box", &box_points(a, b, c));
    let expected = verdict(&ideal);
    assert_eq!(
        expected.2, 4,
        "the 1 × 2 × 3 box's rotation group has order 4"
    );
    assert_eq!(expected.1, Goal::UniqueUpToSymmetry);
    assert_eq!(expected.0, PlanStatus::Found);
    let diagonal = (a * a + b * b + c * c).sqrt();
    for rel in [1e-6, 1e-4, 1e-3] {
        let mut p = box_points(a, b, c);
        // One corner moved along a direction that is none of the box's axes.
        p[7] += Vector3::new(1.0, 2.0, 3.0).normalize() * rel * diagonal;
        let moved = convex_part("moved box", &p);
        assert_eq!(
            verdict(&moved),
            expected,
            "one vertex moved by {rel} of the diagonal"
        );
    }
    let chamfered = convex_part("chamfered box", &chamfered_box(a, b, c, 0.1));
    // The chamfers (0.07 deep at the corners of each edge, above the part tolerance of 0.037)
    // stay faces of the hull; the rolling tilt carries the part over them.
    assert_eq!(chamfered.hull.faces.len(), 26);
    assert_eq!(verdict(&chamfered), expected, "0.1 chamfers on every edge");
}

#[test]
fn symmetry_orders_of_the_classic_solids_at_the_default_tolerance() {
    let sh = sensorless::shapes::cube(10.0).unwrap();
    let cube = convex_part("cube", &sh.vertices);
    let tetra = convex_part(
        "tetrahedron",
        &sensorless::shapes::regular_tetrahedron(10.0)
            .unwrap()
            .vertices,
    );
    let order = |p: &Part| symmetry_of(&p.landscape()).order();
    assert_eq!(order(&cube), 24);
    assert_eq!(order(&tetra), 12);
    for n in [3usize, 5, 6, 8] {
        let prism = sensorless::shapes::prism(n, 10.0, 7.0).unwrap();
        assert_eq!(
            order(&convex_part("prism", &prism.vertices)),
            2 * n,
            "{n}-prism"
        );
    }
    // The icosphere: the 12 vertices of an icosahedron, each face split in four and projected
    // on the sphere (the faces are not all congruent, the group is still the icosahedron's).
    let ico = icosphere(1);
    assert_eq!(order(&convex_part("icosphere", &ico)), 60);
}

/// The vertices of an icosphere of `levels` subdivisions, radius 10.
fn icosphere(levels: usize) -> Vec<Point3<f64>> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3<f64>> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
    .collect();
    let edge = (v[0] - v[1]).norm();
    for _ in 0..levels {
        let n = v.len();
        let mut mids = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                // Neighbours on the current sphere are the closest pairs.
                if (v[i] - v[j]).norm() < edge * 1.01 {
                    mids.push(((v[i] + v[j]) / 2.0).normalize());
                }
            }
        }
        v.extend(mids);
    }
    v.iter().map(|p| Point3::from(p * 10.0)).collect()
}

#[test]
fn a_chamfered_box_tilted_by_80_degrees_lands_beyond_the_chamfer() {
    // Chamfers wider than the part tolerance: each is a face of the hull across the jaw edge.
    let part = convex_part("chamfered box", &chamfered_box(10.0, 20.0, 30.0, 1.0));
    let land = part.landscape();
    let rolling = Device::default();
    // The largest face (20 × 30 less the chamfers) resting on the table.
    let base = land
        .faces
        .iter()
        .filter(|f| f.stability == sensorless::pose::Stability::Stable)
        .max_by(|a, b| {
            land.hull
                .face(a.face)
                .area
                .total_cmp(&land.hull.face(b.face).area)
        })
        .unwrap();
    let mut landed_beyond = 0;
    for k in base.edges() {
        let over = base.across(k);
        let (critical, limit, _) = sensorless::tip::transitional(&land, base.face, k);
        if land.hull.face(over).area > 0.2 * land.hull.face(base.face).area {
            continue; // no chamfer across this edge
        }
        assert!(
            limit < 80f64.to_radians(),
            "the chamfer meets the table first"
        );
        let angle = 80f64.to_radians();
        let TiltOutcome::Tips(l) = tilt(&land, base.face, k, angle, &rolling) else {
            if critical > angle {
                continue; // not tipped by 80° about this edge
            }
            panic!("edge {k}: a tilt past the transitional angle tips");
        };
        let to = l.face.expect("a stable landing");
        assert_ne!(to, over, "edge {k}: the part rolls over the chamfer");
        assert!(
            land.hull.face(to).area > 0.2 * land.hull.face(base.face).area,
            "edge {k}: it lands on a side face, not a chamfer"
        );
        landed_beyond += 1;
    }
    assert!(landed_beyond > 0, "some edge tips over its chamfer by 80°");
}

#[test]
fn verdict_stability_is_reported_and_holds_for_a_plain_box() {
    let part = convex_part("box", &box_points(10.0, 20.0, 30.0));
    let analysis = analyze_with(&part, &AnalyzeOptions::default());
    let st = analysis.stability.expect("a verdict stability");
    assert_eq!(st.copies, sensorless::stability::DEFAULT_COPIES);
    assert!(!st.fragile, "{:?}", st.flips);
    assert_eq!(st.agree, st.copies);
    assert!(st.vertex_radius > 0.0 && st.com_radius > 0.0);
    let t = &analysis.tolerances;
    assert!(
        t.part.surface > 0.0 && t.part.com > 0.0,
        "the physical tolerances are reported"
    );
    assert!(t.device.jaw_accuracy > 0.0);
}

/// A part whose initial push lifts it on the default table (`random_046`, lift friction about
/// 0.07 against the table's 0.4) is not orientable, and so are its copies, whose initial push
/// lifts them too: they agree without a search (`lifted`). A box's copies never lift.
#[test]
fn copies_of_a_part_the_initial_push_lifts_agree_without_a_search() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/random_046.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let analysis = analyze_with(&part, &AnalyzeOptions::default());
    let plan = analysis.plan.expect("a plan document").result;
    assert_eq!(plan.status, PlanStatus::NotOrientable);
    let lift = plan.initial_lift.expect("the initial push lifts the part");
    assert!(lift.friction < 0.2, "{lift:?}");
    let st = analysis.stability.expect("a verdict stability");
    assert_eq!(
        (st.lifted, st.agree, st.fragile),
        (st.copies, st.copies, false)
    );
    let boxed = analyze_with(
        &convex_part("box", &box_points(10.0, 20.0, 30.0)),
        &AnalyzeOptions::default(),
    );
    assert_eq!(boxed.stability.expect("a verdict stability").lifted, 0);
}

/// `x` wrapped into (−π, π].
fn wrap_pi(x: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = x.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

/// Every step of `plan` replayed from every initial state with the one replay: each state's jaw
/// after a tilt is what the device did (the same world direction for every state), never turned
/// by π on its own: the landing's jaw is the world push direction in the landing face's frame.
fn replays_with_one_jaw(part: &Part, plan: &PlanResult, device: &Device) {
    let land = part.landscape();
    let mut replay = Replay::new(&land, device);
    let starts = replay.initial_poses().expect("a modelled part");
    // The steps after the initial push, which left the starts (a start against the jaw's
    // footprint with no edge of the face along it is left by no later push).
    let commands: Vec<Command> = plan
        .steps
        .iter()
        .skip(1)
        .map(|s| Command::from(&sensorless::plan::Action::from(s).at_fraction(0.5)))
        .collect();
    let goal = plan.final_state.expect("a found plan ends somewhere");
    for start in starts {
        let mut pose: Pose = start;
        for &c in &commands {
            let next = replay.step(pose, c).expect("a verified plan replays");
            if let Command::Tilt(theta) = c {
                // The tilt rule gives each state's landing jaw; the replay must use it as is.
                let out = tilt(&land, pose.face, pose.edge.unwrap(), theta, device);
                let l = out.landing().expect("decided");
                assert_eq!(l.face, Some(next.face));
                if l.edge.is_none() {
                    let d = wrap_pi(l.jaw.unwrap() - next.jaw);
                    assert!(d.abs() < 1e-9, "the replay turned a state's jaw by {d}");
                }
            }
            pose = next;
        }
        if plan.goal == Goal::Unique {
            assert_eq!((pose.face, pose.edge), (goal.face, Some(goal.edge)));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn every_plan_replays_with_one_jaw_for_the_whole_belief(
        seed in any::<u64>(),
        far_side in any::<bool>(),
    ) {
        let shape = sensorless::shapes::random_convex(seed, 12).unwrap();
        let part = convex_part("random", &shape.vertices);
        let device = Device {
            jaw_after_tilt: if far_side { JawAfterTilt::FarSide } else { JawAfterTilt::Stays },
            ..Device::default()
        };
        let land = part.landscape();
        let plan = shortest_plan(&land, &PlanOptions::default().device(device)).unwrap();
        if plan.status == PlanStatus::Found && plan.verified {
            replays_with_one_jaw(&part, &plan, &device);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Every reported group is closed under composition: the product of any two elements is an
    /// element within the group's tolerance (its rotations move no hull point by more than τ
    /// apart), on prisms and boxes jittered within the part tolerance.
    #[test]
    fn every_reported_symmetry_group_is_closed(
        seed in any::<u64>(),
        n in 3usize..9,
        jitter in 0.0f64..2e-3,
        boxy in any::<bool>(),
    ) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut points = if boxy {
            box_points(10.0, 20.0, 30.0)
        } else {
            sensorless::shapes::prism(n, 10.0, 7.0).unwrap().vertices
        };
        let scale = jitter * 30.0;
        for p in &mut points {
            *p += Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * scale;
        }
        let part = convex_part("jittered", &points);
        let group = symmetry_of(&part.landscape());
        let rotations: Vec<_> = group.elements.iter().map(|e| e.rotation).collect();
        let land = part.landscape();
        let reach = land.hull.vertices.iter().map(|v| (v - land.com).norm()).fold(0.0, f64::max);
        for a in &rotations {
            for b in &rotations {
                let ab = a * b;
                let found = rotations
                    .iter()
                    .any(|c| (c.matrix() - ab.matrix()).norm() * reach <= group.tolerance);
                prop_assert!(found, "order {}: a product of two elements is no element", group.order());
            }
        }
    }
}

/// 2,000 executions of `name`'s plan for `device`, every jaw turn's and tilt's error drawn
/// uniformly within the device's accuracy (±0.5°) and, when `with_com`, the centre of mass
/// uniformly in its uncertainty ball: how many do not end in the plan's final pose (up to
/// symmetry). None when the part has no plan.
fn failures_within_the_accuracy(name: &str, with_com: bool, device: Device) -> Option<usize> {
    use rand::SeedableRng;
    use sensorless::margin::{succeeds, uniform_draw};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled");
    let part = Part::load(&dir.join(format!("{name}.obj")), &PartOptions::default()).unwrap();
    let land = part.landscape();
    let group = symmetry_of(&land);
    let plan = shortest_plan(&land, &PlanOptions::default().device(device)).unwrap();
    if plan.status != PlanStatus::Found {
        return None;
    }
    let f = plan.final_state.unwrap();
    let goal = (f.face, land.faces[f.face.0].edge_vertices(f.edge)[0]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (a_jaw, a_tilt) = (device.jaw_accuracy, device.tilt_accuracy);
    let rho = if with_com { part.tolerance.com } else { 0.0 };
    let mut failed = 0;
    for _ in 0..2000 {
        let draw = uniform_draw(&plan.steps, a_jaw, a_tilt, rho, &mut rng);
        if !succeeds(&land, &plan.steps, goal, &group, &draw, &device) {
            failed += 1;
        }
    }
    Some(failed)
}

/// Every plan found for the default device works on it: 2,000 executions with every command's
/// error drawn uniformly within ±0.5° all end in the final pose, on the bundled boxes, wedge,
/// L-bracket, prism and the random parts among the first ten with a plan; on a table without
/// friction (where no push lifts the part) too, and there with the paper's jaw as well (zero
/// height), on all ten random parts.
#[test]
fn plans_at_the_device_accuracy_survive_uniform_errors_within_it() {
    let names = [
        "box_1x1x2",
        "box_1x2x3",
        "cube",
        "wedge",
        "l_bracket",
        "hexagonal_prism",
    ]
    .map(String::from)
    .into_iter()
    .chain((0..10).map(|i| format!("random_{i:03}")));
    let frictionless = Device::default().table_friction(0.0);
    // The paper's jaw (zero height) as well: the default jaw's footprint leaves most random parts
    // without a plan.
    let flat_jaw = frictionless.jaw_height(0.0);
    let mut checked = [0, 0, 0];
    for name in names {
        for (i, device) in [Device::default(), frictionless, flat_jaw]
            .into_iter()
            .enumerate()
        {
            if let Some(failed) = failures_within_the_accuracy(&name, false, device) {
                assert_eq!(
                    failed, 0,
                    "{name}: {failed} of 2000 executions within ±0.5° fail ({device:?})"
                );
                checked[i] += 1;
            }
        }
    }
    assert!(checked[0] >= 5, "{checked:?} bundled parts checked");
    assert!(checked[1] >= 6, "{checked:?} bundled parts checked");
    assert!(checked[2] >= 10, "{checked:?} bundled parts checked");
}

/// The same with the centre of mass anywhere in its uncertainty ball as well, on parts whose
/// plans used to fail so (a shift within ρ made a marginal or shallow face stable, or an unstable
/// face marginal, and a tilt stopped there or a drop rested there): the landscape's hysteresis
/// leaves such landings undecided and makes such faces starts of the plan. On a table without
/// friction, with the paper's jaw: on the default table the initial push lifts most of these
/// parts, and the default jaw's footprint leaves most of them without a plan.
#[test]
fn plans_survive_the_centre_of_mass_uncertainty_too() {
    let frictionless = Device::default().table_friction(0.0).jaw_height(0.0);
    let mut checked = 0;
    for name in [
        "random_000",
        "random_010",
        "random_031",
        "random_045",
        "box_1x2x3",
        "wedge",
    ] {
        if let Some(failed) = failures_within_the_accuracy(name, true, frictionless) {
            assert_eq!(
                failed, 0,
                "{name}: {failed} of 2000 executions with the centre of mass within ρ fail"
            );
            checked += 1;
        }
    }
    assert!(checked >= 5, "{checked} bundled parts checked");
}

/// A known failure (issue 16): on random_022 a centre of mass within ρ changes the *route* of a
/// rolling tilt (which edge or vertex the part rolls about on an unstable face) without changing
/// any face's class, and the tilt ends undecided (43 of 2,000). Run with `--ignored`.
#[test]
#[ignore = "known failure, issue 16: rolling routes are not yet checked against the centre-of-mass uncertainty"]
fn plans_survive_route_changes_within_the_centre_of_mass_uncertainty() {
    assert_eq!(
        failures_within_the_accuracy("random_022", true, Device::default().table_friction(0.0)),
        Some(0)
    );
}

/// A regular `n`-gon prism of circumradius `r` and length `len` along z: a tessellated cylinder.
fn cylinder_points(n: usize, r: f64, len: f64) -> Vec<Point3<f64>> {
    (0..n)
        .flat_map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [0.0, len].map(|z| Point3::new(r * a.cos(), r * a.sin(), z))
        })
        .collect()
}

#[test]
fn a_cylinder_on_its_side_is_a_start_of_every_plan() {
    // A 64-gon prism of radius 1 and length 8: each side facet rises R(1 − cos(π/64)) ≈ 1.2e-3
    // to its neighbours, below the part tolerance (1e-3 of the 8.2 diagonal): the real part is
    // round there, and rests on its side anywhere. The drops that land on the side are left
    // undecided by the probabilities, and a plan must start from there too; a push on the side
    // rolls the part (it lifts over its far edge), so no plan exists.
    let part = convex_part("cylinder", &cylinder_points(64, 1.0, 8.0));
    let land = part.landscape();
    let probabilities = sensorless::pose::solid_angle_probabilities(&land).unwrap();
    assert!(
        probabilities.undecided > 0.5,
        "the side takes most drops: {}",
        probabilities.undecided
    );
    let side = probabilities.undecided_faces.clone();
    assert!(side.iter().any(|&f| land.may_rest_on(f)));
    let r = shortest_plan(&land, &PlanOptions::default()).unwrap();
    assert!(r.tentative_faces >= 1, "{r:?}");
    assert_eq!(r.status, PlanStatus::NotOrientable);
    let lift = r
        .initial_lift
        .expect("the initial push rolls it from its side");
    assert!(side.contains(&lift.face), "lifted on face {}", lift.face.0);
    // Its ends alone would be oriented by the initial push (up to the prism's symmetry): the
    // plan the model found before it started from the side.
    let ends = land
        .faces
        .iter()
        .filter(|f| f.stability == sensorless::pose::Stability::Stable)
        .count();
    assert_eq!(ends, 2);
}
