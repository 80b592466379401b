//! Lifting under the jaw ([`sensorless::lift`]): the lift friction derived by hand on a prism
//! whose side leans out over the jaw, none on a box, and the plan's figure consistent with the
//! per-edge ones it reports; the jaw's overhang derived by hand on the same prism and on a
//! prism with a facet rising slowly from the table, and the plans that push such an edge
//! flagged; the gripper's lift on the same prism, by hand; the kick speeds of the jaw's impact
//! on a box, by hand, and over the part's tolerances against shifted centres of mass.

mod common;

use std::path::Path;

use nalgebra::{Point3, Vector2};

use sensorless::analysis::{analyze, analyze_with, Analysis, AnalyzeOptions};
use sensorless::device::Device;
use sensorless::lift::{jaw_overhangs, lift_frictions, FaceSqueeze, Footprint};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::PlanStatus;
use sensorless::planar::push_function;
use sensorless::pose::EdgeId;
use sensorless::replay::{Command, Pose, Replay, StepFailure};

/// A prism of depth 3 (along y) over the trapezoid (0,0), (4,0), (4,1), (−1,1) in (x, z): its
/// side through x = 0 leans out by 45° over a jaw pushing along +x.
fn overhanging_prism() -> Vec<Point3<f64>> {
    prism(&[(0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (-1.0, 1.0)], 3.0)
}

/// The prism over the polygon `section` in (x, z), `depth` deep along y.
fn prism(section: &[(f64, f64)], depth: f64) -> Vec<Point3<f64>> {
    section
        .iter()
        .flat_map(|&(x, z)| [Point3::new(x, 0.0, z), Point3::new(x, depth, z)])
        .collect()
}

#[test]
fn a_side_leaning_out_over_the_jaw_lifts_the_part_above_the_hand_derived_friction() {
    let part = common::convex_part("overhanging_prism", &overhanging_prism());
    let land = part.landscape();
    let bottom = land
        .faces
        .iter()
        .find(|rf| (rf.normal - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9)
        .expect("the bottom is a resting face");
    let lifting = |height: f64| -> Vec<(usize, f64)> {
        lift_frictions(&land, bottom.face, height, 0.0)
            .into_iter()
            .enumerate()
            .filter_map(|(e, m)| m.map(|m| (e, m)))
            .collect()
    };
    // The paper's jaw, of zero height, touches the bottom face alone: it never lifts the part.
    assert!(lifting(0.0).is_empty());
    // The centroid of the trapezoid lies at x = 47/27 (a 4 × 1 rectangle at x = 2 and a
    // triangle of area ½ at x = −1/3). A jaw of height H meets the leaning side at x = −H, so
    // s = 47/27 + H from the centre of mass, X = 4 − 47/27 = 61/27 to the far side, β = 45°:
    // μ* = X sin β / (s cos β + H sin β) = 61 / (47 + 54 H). The far side and the two ends are
    // vertical: a jaw there carries the part from the table and never lifts it.
    for h in [1e-4, 0.1, 0.5] {
        let l = lifting(h);
        assert_eq!(l.len(), 1, "H = {h}: {l:?}");
        let expected = 61.0 / (47.0 + 54.0 * h);
        assert!(
            (l[0].1 - expected).abs() < 1e-9,
            "H = {h}: {l:?} against {expected}"
        );
    }
    // With the centre of mass and the hull uncertain by σ, the least lift friction has X − σ
    // and s + σ: (61/27 − σ) / (47/27 + σ + 2H).
    let uncertain: Vec<f64> = lift_frictions(&land, bottom.face, 0.1, 0.05)
        .into_iter()
        .flatten()
        .collect();
    let expected = (61.0 / 27.0 - 0.05) / (47.0 / 27.0 + 0.05 + 0.2);
    assert_eq!(uncertain.len(), 1);
    assert!((uncertain[0] - expected).abs() < 1e-9, "{uncertain:?}");
    // A jaw above the part's top (height 1) meets its widest line, the top edge of the leaning
    // side at x = −1, with its face: a horizontal push at height 1, μ* = X / 1 = 61/27.
    let l = lifting(2.0);
    assert_eq!(l.len(), 1, "{l:?}");
    assert!((l[0].1 - 61.0 / 27.0).abs() < 1e-9, "{l:?}");
    // Resting on the top, the same side leans inwards (β = 135°): the jaw meets the top's edge on
    // the table, at any height.
    let top = land
        .faces
        .iter()
        .find(|rf| (rf.normal - nalgebra::Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9)
        .expect("the top is a resting face");
    for h in [0.1, 2.0] {
        assert!(lift_frictions(&land, top.face, h, 0.0)
            .iter()
            .all(Option::is_none));
    }
}

/// The resting face of `land` whose outward normal is `n`.
fn face_with_normal(land: &sensorless::pose::Landscape, n: [f64; 3]) -> sensorless::hull::FaceId {
    land.faces
        .iter()
        .find(|rf| (rf.normal - nalgebra::Vector3::from(n)).norm() < 1e-9)
        .expect("a resting face with that normal")
        .face
}

#[test]
fn the_jaw_overhangs_an_edge_by_where_it_first_meets_the_part() {
    // The leaning side of the prism: a jaw of height H < 1 meets it H beyond the bottom's edge
    // at x = 0; above the top (H = 2) it meets the top edge, 1 beyond. The other three sides are
    // vertical: the jaw meets the edge itself. On the top face every side leans inwards.
    let part = common::convex_part("overhanging_prism", &overhanging_prism());
    let land = part.landscape();
    let bottom = face_with_normal(&land, [0.0, 0.0, -1.0]);
    for (h, reach) in [(0.0, 0.0), (0.1, 0.1), (0.5, 0.5), (2.0, 1.0)] {
        let mut o = jaw_overhangs(&land, bottom, h);
        o.sort_by(f64::total_cmp);
        assert_eq!(o.len(), 4);
        assert_eq!(&o[..3], &[0.0; 3], "H = {h}: {o:?}");
        assert!((o[3] - reach).abs() < 1e-9, "H = {h}: {o:?}");
    }
    let top = face_with_normal(&land, [0.0, 0.0, 1.0]);
    assert!(jaw_overhangs(&land, top, 2.0).iter().all(|&o| o == 0.0));
    // A facet rising from the bottom's edge at x = 10 by 0.698 over 20 (2°): a jaw of height
    // H meets it H · 20 / 0.698 beyond that edge (the prism is 10 deep along y).
    let part = common::convex_part(
        "shallow_facet",
        &prism(&[(0.0, 0.0), (10.0, 0.0), (30.0, 0.698), (0.0, 5.0)], 10.0),
    );
    let land = part.landscape();
    let bottom = face_with_normal(&land, [0.0, 0.0, -1.0]);
    for h in [0.1, 0.3, 0.6] {
        let o = jaw_overhangs(&land, bottom, h);
        let most = o.iter().copied().fold(0.0, f64::max);
        let expected = h * 20.0 / 0.698;
        assert!((most - expected).abs() < 1e-9, "H = {h}: {o:?}, {expected}");
        assert_eq!(o.iter().filter(|&&x| x > 0.0).count(), 1, "{o:?}");
    }
}

#[test]
fn a_plan_whose_pushes_end_otherwise_for_the_jaw_is_flagged_and_a_box_s_is_not() {
    let a = bundled("box_1x2x3");
    assert!(a.stable_poses.iter().all(
        |p| p.jaw_overhang.len() == p.polygon.len() && p.jaw_overhang.iter().all(|&o| o == 0.0)
    ));
    let c = a.plan.unwrap().jaw_contact.expect("a found plan");
    assert!(!c.beyond_tolerance && c.overhang == 0.0, "{c:?}");
    assert!(c.pushes > 0 && c.disagree == 0, "{c:?}");
    assert!(!a.warnings.iter().any(|w| w.contains("jaw_contact")));
    // The hexagonal prism's slanted sides reach out beyond its resting faces under a jaw of
    // height H, by H / tan 60°, but evenly: the footprint is a wider rectangle, whose pushes end
    // with the jaw where the face's do.
    let a = bundled("hexagonal_prism");
    let c = a.plan.unwrap().jaw_contact.expect("a found plan");
    let h = Device::default().jaw_height_for(a.hull.diagonal);
    assert!(c.beyond_tolerance, "{c:?}");
    assert!(
        (c.overhang - h / 3f64.sqrt()).abs() < 1e-9 * a.hull.diagonal,
        "{c:?}"
    );
    assert_eq!(c.disagree, 0, "{c:?}");
    assert!(!a.warnings.iter().any(|w| w.contains("plan.jaw_contact")));
}

/// random_003: on face 1 a facet rising a few degrees from the table reaches the jaw's top a fifth
/// of the diagonal beyond edge 2 (0.20285 of the diagonal is what trimesh's hull of the mesh
/// gives, its vertices below H = 0.02 diagonals taken into the face's table frame and measured
/// along the edge's outward normal: a computation outside this crate's slab). Under the paper's
/// jaw (height 0) the part has a plan; the device's jaw pushes its footprint instead, and there
/// that plan fails. Both tables are without friction, so that no push lifts the part: only where
/// the jaw meets it differs.
#[test]
fn a_plan_for_the_paper_s_jaw_fails_where_the_device_s_jaw_meets_the_part_beyond_its_face() {
    let a = bundled("random_003");
    let pose = a.stable_poses.iter().find(|p| p.face.0 == 1).unwrap();
    assert!(
        (pose.jaw_overhang[2] / a.hull.diagonal - 0.20285).abs() < 1e-5,
        "{:?}",
        pose.jaw_overhang
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/random_003.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let flat_jaw = Device::default().jaw_height(0.0).table_friction(0.0);
    let mut options = AnalyzeOptions::default();
    options.plan.device = flat_jaw;
    options.stability_copies = 0;
    let flat = analyze_with(&part, &options);
    let plan = flat.plan.expect("a plan document").result;
    assert_eq!(plan.status, PlanStatus::Found);
    assert_eq!(plan.symmetry_order, 1);
    let land = part.landscape();
    let commands: Vec<Command> = plan.steps.iter().map(|s| s.command()).collect();
    let ends = |device: &Device| -> Vec<Result<Pose, StepFailure>> {
        let mut replay = Replay::new(&land, device);
        let starts = replay.initial_poses().expect("no push lifts the part");
        starts
            .into_iter()
            .map(|p| replay.run(p, &commands[1..]))
            .collect()
    };
    let one_pose = |ends: &[Result<Pose, StepFailure>]| {
        ends.iter().all(|e| match (e, &ends[0]) {
            (Ok(p), Ok(q)) => p.face == q.face && p.edge == q.edge,
            _ => false,
        })
    };
    assert!(one_pose(&ends(&flat_jaw)));
    let device = Device::default().table_friction(0.0);
    assert!(!one_pose(&ends(&device)));
}

/// A prism lying on its bottom, 20 × 10, with a facet rising from the bottom's edge at x = 20 by
/// 0.349 over 10 (2°): a jaw of height H meets it r = H · 10 / 0.349 beyond that edge, so it
/// pushes the bottom widened by r across that edge, a polygon built here by hand. The replay's
/// pushes end as that polygon's push function says, where the bottom's own says otherwise.
#[test]
fn a_push_ends_as_the_jaw_s_footprint_says_where_the_jaw_meets_the_part_beyond_its_face() {
    let part = common::convex_part(
        "shallow_facet",
        &prism(&[(0.0, 0.0), (20.0, 0.0), (30.0, 0.349), (0.0, 5.0)], 10.0),
    );
    let land = part.landscape();
    let bottom = face_with_normal(&land, [0.0, 0.0, -1.0]);
    let rf = &land.faces[bottom.0];
    let device = Device::default().jaw_height(0.01).table_friction(0.0);
    let h = device.jaw_height_for(land.hull.diagonal);
    let r = h * 10.0 / 0.349;
    assert!(r > 1.0, "{r}");
    // The bottom's edge along x = 20, the one the facet rises from, is the one the jaw overhangs.
    let tol = land.tolerances();
    let face = push_function(&rf.polygon, tol).unwrap();
    let overhang = jaw_overhangs(&land, bottom, h);
    let k = (0..rf.len())
        .max_by(|&a, &b| overhang[a].total_cmp(&overhang[b]))
        .unwrap();
    assert!((overhang[k] - r).abs() < 1e-9, "{overhang:?} {r}");
    assert_eq!(overhang.iter().filter(|&&o| o > 0.0).count(), 1);
    let nu = Vector2::new(face.normals[k].cos(), face.normals[k].sin());
    let mut widened = rf.polygon.clone();
    for i in [k, (k + 1) % rf.len()] {
        widened[i] += nu * r;
    }
    let by_hand = push_function(&widened, tol).unwrap();
    let footprint = Footprint::of(&land, bottom, &device).expect("the footprint reaches beyond");
    assert_eq!(footprint.polygon.len(), 4);
    // Every push from the pose with edge k flush: the replay ends where the widened polygon's
    // push function takes the jaw, and some end where the bottom's would not.
    let mut replay = Replay::new(&land, &device);
    let start = Pose {
        face: bottom,
        jaw: face.flush_jaw_angle(k),
        edge: Some(EdgeId(k)),
    };
    let mut otherwise = 0;
    for i in 0..360 {
        let alpha = (i as f64 + 0.5).to_radians() - std::f64::consts::PI;
        let jaw = start.jaw + alpha;
        let Some(e) = by_hand.outcome(jaw).edge() else {
            continue;
        };
        let end = replay
            .step(start, Command::Push(alpha))
            .expect("a decided push");
        assert_eq!(end.edge, Some(EdgeId(e)), "α = {alpha}");
        if face.outcome(jaw).edge() != Some(e) {
            otherwise += 1;
        }
    }
    assert!(otherwise > 0);
}

#[test]
fn a_table_with_more_friction_than_the_initial_push_allows_leaves_no_plan_and_says_why() {
    let part = common::convex_part("overhanging_prism", &overhanging_prism());
    let diagonal = part.landscape().hull.diagonal;
    let analyse = |table_friction: f64| {
        let mut options = AnalyzeOptions::default();
        options.plan.device = Device::default()
            .jaw_height(0.1 / diagonal)
            .table_friction(table_friction);
        options.margin = None;
        options.stability_copies = 0;
        analyze_with(&part, &options)
            .plan
            .expect("a plan document")
            .result
    };
    // The bottom's lift friction under a jaw 0.1 high is 61 / 52.4 ≈ 1.164 (above); the model
    // takes the least over the centre of mass's uncertainty and the surface tolerance (each
    // 1e-3 of the diagonal by default): σ = 2e-3 · √35.
    let sigma = 2e-3 * 35f64.sqrt();
    let banded = (61.0 / 27.0 - sigma) / (47.0 / 27.0 + sigma + 0.2);
    let slides = analyse(1.1);
    assert!(
        !slides.reason.as_deref().unwrap_or("").contains("lifts"),
        "{:?}",
        slides.reason
    );
    let lifts = analyse(1.2);
    assert_eq!(lifts.status, PlanStatus::NotOrientable);
    let reason = lifts.reason.expect("a reason");
    assert!(
        reason.starts_with("the initial push lifts the part")
            && reason.contains(&format!("lift friction is {banded:.3}")),
        "{reason}"
    );
    let note = lifts.without_plan.and_then(|w| w.note).expect("a note");
    assert!(note.contains("initial push lifts"), "{note}");
}

/// The analysis of a bundled part on the default device, with the table's friction given.
fn bundled_on(name: &str, table_friction: f64) -> Analysis {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("datasets/bundled/{name}.obj"));
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let mut options = AnalyzeOptions::default();
    options.plan.device = Device::default().table_friction(table_friction);
    options.stability_copies = 0;
    analyze_with(&part, &options)
}

/// The analysis of a bundled part at the defaults.
fn bundled(name: &str) -> Analysis {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("datasets/bundled/{name}.obj"));
    analyze(&Part::load(&path, &PartOptions::default()).unwrap())
}

#[test]
fn a_box_never_lifts_and_its_plan_reports_no_lift() {
    let a = bundled("box_1x2x3");
    assert!(a
        .stable_poses
        .iter()
        .all(|p| p.lift_friction.len() == p.polygon.len()
            && p.lift_friction.iter().all(Option::is_none)));
    let plan = a.plan.expect("a plan document");
    assert!(plan.result.length.is_some());
    assert_eq!(plan.lift, None);
}

#[test]
fn a_plan_s_lift_is_the_lift_friction_of_the_pose_it_names_and_the_table_it_tolerates() {
    // random_007: a random convex polytope whose faces have neighbours a few degrees above the
    // table. On a table without friction nothing lifts and it has a plan.
    let a = bundled_on("random_007", 0.0);
    let plan = a.plan.as_ref().expect("a plan document");
    let lift = plan.lift.expect("a lifting push");
    let pose = a
        .stable_poses
        .iter()
        .find(|p| p.face == lift.face)
        .expect("the face is a stable pose");
    let edge = lift
        .edge
        .expect("a plan's push leaves an edge of the face flush");
    assert_eq!(pose.lift_friction[edge.0], Some(lift.friction));
    assert!(lift.friction > 0.0 && lift.friction < 0.4, "{lift:?}");
    // The initial push leaves every stable face with every stable edge flush: the plan's figure
    // is at most the lift friction of each of those poses.
    for p in &a.stable_poses {
        for &e in p.push.iter().flat_map(|r| &r.stable_edges) {
            if let Some(m) = p.lift_friction[e] {
                assert!(
                    lift.friction <= m,
                    "face {} edge {e}: {m} < {lift:?}",
                    p.face.0
                );
            }
        }
    }
    // The replay of the plan on a table just below that friction runs; just above, it is
    // rejected by the named push (the initial push, when it is step 0).
    let part = Part::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/random_007.obj"),
        &PartOptions::default(),
    )
    .unwrap();
    let land = part.landscape();
    let commands: Vec<Command> = plan.result.steps.iter().map(|s| s.command()).collect();
    let replay_on = |mu: f64| -> Result<(), StepFailure> {
        let device = Device::default().table_friction(mu);
        let mut replay = Replay::new(&land, &device);
        for start in replay.initial_poses()? {
            replay.run(start, &commands[1..])?;
        }
        Ok(())
    };
    assert_eq!(replay_on(lift.friction * 0.99), Ok(()));
    match replay_on(lift.friction * 1.01) {
        Err(StepFailure::PushLifts { friction, .. }) => {
            assert!((friction - lift.friction).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    // On the default table (friction 0.4) its initial push lifts the part.
    let at_default = bundled("random_007").plan.expect("a plan document").result;
    assert_eq!(at_default.status, PlanStatus::NotOrientable);
}

#[test]
fn plans_on_the_default_table_never_lift_the_part() {
    for name in ["hexagonal_prism", "l_bracket", "wedge", "stepped_block"] {
        let a = bundled(name);
        let plan = a.plan.expect("a plan document");
        assert_eq!(plan.result.status, PlanStatus::Found, "{name}");
        if let Some(lift) = plan.lift {
            assert!(lift.friction > 0.4, "{name}: {lift:?}");
        }
    }
}

#[test]
fn a_gripper_lifts_the_part_where_a_jaw_presses_a_side_leaning_out_unless_its_friction_holds_it() {
    // The prism's bottom is 4 × 3. A gripper 0.05 diagonals high (H part units) touches its
    // footprint, the bottom widened to x = −H under the side leaning out by 45°: a (4 + H) × 3
    // rectangle, whose squeezes end with its sides along x or y on the jaws. Jaws closing along
    // x press the leaning side with their top edge, at 45° above the horizontal, and the far side
    // with their face (0°): the grip lifts the part unless 2 atan(μ_j) ≥ 45°, μ_j ≥ tan 22.5°.
    // Jaws closing along y press the two vertical ends: never.
    let part = common::convex_part("overhanging_prism", &overhanging_prism());
    let land = part.landscape();
    let bottom = face_with_normal(&land, [0.0, 0.0, -1.0]);
    let rf = &land.faces[bottom.0];
    let push = push_function(&rf.polygon, land.tolerances()).unwrap();
    let squeezes = |device: &Device| {
        let footprint = Footprint::of(&land, bottom, device);
        FaceSqueeze::of(&land, bottom, device, &push, footprint.as_ref()).expect("decided")
    };
    let along_x = |sq: &FaceSqueeze| -> Vec<usize> {
        (0..sq.function.stable.len())
            .filter(|&i| sq.function.stable[i].angle.sin().abs() < 1e-9)
            .collect()
    };
    let device = Device::default().jaw_height(0.05);
    let h = device.jaw_height_for(land.hull.diagonal);
    let sq = squeezes(&device);
    assert_eq!(sq.function.stable.len(), 2, "{:?}", sq.function.stable);
    let x = along_x(&sq);
    assert_eq!(x.len(), 1);
    assert!((sq.function.stable[x[0]].width - (4.0 + h)).abs() < 1e-9);
    for (i, ends) in sq.ends.iter().enumerate() {
        if i == x[0] {
            assert_eq!(ends, &[None, None]);
        } else {
            // Each side ends with the face's end edge on the reference jaw.
            for (side, end) in ends.iter().enumerate() {
                let end = end.expect("the vertical ends never lift the part");
                let (jaw, e) = (
                    end.jaw,
                    end.edge.expect("an edge of the face along the jaw"),
                );
                assert!((push.flush_jaw_angle(e.0) - jaw).abs() < 1e-9);
                let expected = sq.function.stable[i].angle + side as f64 * std::f64::consts::PI;
                assert!((jaw - expected).sin().abs() < 1e-9 && (jaw - expected).cos() > 0.0);
            }
        }
    }
    let holding = |mu: f64| {
        let sq = squeezes(&device.jaw_friction(mu));
        sq.ends[along_x(&sq)[0]].iter().all(Option::is_some)
    };
    let bound = (std::f64::consts::PI / 8.0).tan();
    assert!(!holding(bound - 0.01));
    assert!(holding(bound + 0.01));
    // The paper's jaw touches the bottom alone: its squeezes never lift the part.
    let sq = squeezes(&Device::default().jaw_height(0.0));
    assert!(sq.ends.iter().flatten().all(Option::is_some));
    // The replay says so too: from the pose with an end edge flush, a squeeze that closes the
    // jaws along x lifts the part, one along y leaves an end edge on the reference jaw.
    let mut replay = Replay::new(&land, &device);
    let k = (0..rf.len())
        .find(|&k| push.flush_jaw_angle(k).sin() > 0.99)
        .expect("the end at y = 0");
    let start = Pose {
        face: bottom,
        jaw: push.flush_jaw_angle(k),
        edge: Some(EdgeId(k)),
    };
    let turn = -std::f64::consts::FRAC_PI_2 + 0.1;
    assert!(matches!(
        replay.step(start, Command::Squeeze(turn)),
        Err(StepFailure::SqueezeLifts { .. })
    ));
    let end = replay.step(start, Command::Squeeze(0.1)).expect("decided");
    assert_eq!(end.edge, Some(EdgeId(k)));
}

/// The 1 × 2 × 3 box's kick speeds by hand ([`sensorless::impact`]; the bundled box is 10 × 20 ×
/// 30): on its 10 × 20 face the centre of mass is 15 high and 5 from the nearest edge, so the
/// barrier is √(5² + 15²) − 15 and the kick speed √(2 g Δh / D), D = 10 √14; its plan's least
/// kick is that face's, pushed by the initial push, and exceeded exactly by a faster jaw.
#[test]
fn the_kick_speed_of_a_box_is_that_of_its_least_stable_face_and_its_plan_names_it() {
    use sensorless::device::GRAVITY;
    use sensorless::impact::kick_speed;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/box_1x2x3.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let land = part.landscape();
    let diagonal = 10.0 * 14f64.sqrt();
    assert!((land.hull.diagonal - diagonal).abs() < 1e-9);
    let by_hand = |d: f64, h: f64| (2.0 * GRAVITY * (d.hypot(h) - h) / diagonal).sqrt();
    let mut speeds: Vec<f64> = land
        .faces
        .iter()
        .map(|rf| kick_speed(rf, land.hull.diagonal))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    // The three face pairs: on the 10 × 20 face (h 15, d 5), the 10 × 30 (h 10, d 5), the
    // 20 × 30 (h 5, d 10).
    let expected = [by_hand(5.0, 15.0), by_hand(5.0, 10.0), by_hand(10.0, 5.0)];
    assert_eq!(speeds.len(), 3, "{speeds:?}");
    for (got, want) in speeds.iter().zip(expected) {
        assert!(
            (got - want).abs() < 1e-12,
            "{speeds:?} against {expected:?}"
        );
    }
    for (jaw_speed, exceeded) in [(expected[0] * 0.99, false), (expected[0] * 1.01, true)] {
        let mut options = AnalyzeOptions::default();
        options.plan.device = Device::default().jaw_speed(jaw_speed);
        options.stability_copies = 0;
        let plan = analyze_with(&part, &options).plan.expect("a plan document");
        let kick = plan.kick.expect("a found plan has a kick");
        assert!((kick.speed - expected[0]).abs() < 1e-12, "{kick:?}");
        assert_eq!(kick.step, 0, "the initial push meets every stable face");
        assert_eq!(kick.jaw_speed, jaw_speed);
        assert_eq!(kick.exceeded, exceeded);
    }
}

/// The box's kick speed over shifted centres of mass ([`sensorless::impact::kick_speed_within`]):
/// on its 10 × 20 face (centre of mass 15 high, edges 5 and 10 from it), every centre of mass
/// within s of the computed one, sampled over the sphere of radius s where the least lies (the
/// barrier is convex and its gradient does not vanish), has a barrier worked out by hand at least
/// the bound's, and the least sampled is the bound to second order in s. At s = 0 it is the kick
/// speed of every face.
#[test]
fn the_kick_speed_within_a_slack_is_the_least_over_centres_of_mass_shifted_by_it() {
    use sensorless::device::GRAVITY;
    use sensorless::impact::{kick_speed, kick_speed_within};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/box_1x2x3.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let land = part.landscape();
    let diagonal = land.hull.diagonal;
    for rf in &land.faces {
        let (nominal, within) = (
            kick_speed(rf, diagonal),
            kick_speed_within(rf, diagonal, 0.0),
        );
        assert!((nominal - within).abs() < 1e-12, "{nominal} {within}");
    }
    let rf = land
        .faces
        .iter()
        .find(|rf| (rf.com_height - 15.0).abs() < 1e-9)
        .expect("the box stands on its 10 × 20 face");
    let slack = 0.1;
    let barrier = |dx: f64, dy: f64, dz: f64| {
        let h = 15.0 + dz;
        [5.0 - dx, 5.0 + dx, 10.0 - dy, 10.0 + dy]
            .into_iter()
            .map(|d: f64| d.hypot(h) - h)
            .fold(f64::INFINITY, f64::min)
    };
    // A Fibonacci lattice on the sphere of radius `slack`.
    let n = 20_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let least = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let (r, t) = ((1.0 - z * z).sqrt(), golden * i as f64);
            barrier(slack * r * t.cos(), slack * r * t.sin(), slack * z)
        })
        .fold(f64::INFINITY, f64::min);
    let speed = |b: f64| (2.0 * GRAVITY * b / diagonal).sqrt();
    let bound = kick_speed_within(rf, diagonal, slack);
    assert!(speed(least) >= bound - 1e-12, "{} < {bound}", speed(least));
    assert!(
        speed(least) - bound < 1e-3 * bound,
        "{} is not the bound {bound} to second order",
        speed(least)
    );
    assert!(bound < kick_speed(rf, diagonal));
}

/// The box's plan against a jaw just slower than its least kick speed: at the default
/// tolerances (a surface tolerance and a centre-of-mass uncertainty of a thousandth of the
/// diagonal each) the 10 × 20 face's barrier is lower by s √(2 − 2h / r), s their sum, h 15 and
/// r = √(5² + 15²), so a jaw at 99 % of the nominal kick speed is clear of the impact on the box
/// as drawn and not on every box within its tolerances (fragile, with a warning), one at 97 % is
/// clear on both, and one faster than the nominal kick speed exceeds it.
#[test]
fn a_jaw_between_the_kick_speeds_of_the_part_as_drawn_and_within_its_tolerances_is_fragile() {
    use sensorless::device::GRAVITY;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/box_1x2x3.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let diagonal = 10.0 * 14f64.sqrt();
    let slack = 2e-3 * diagonal;
    let r = 250f64.sqrt();
    let nominal = (2.0 * GRAVITY * (r - 15.0) / diagonal).sqrt();
    let barrier = r - 15.0 - slack * (2.0 - 2.0 * 15.0 / r).sqrt();
    let at_tolerance = (2.0 * GRAVITY * barrier / diagonal).sqrt();
    assert!(at_tolerance < 0.99 * nominal && at_tolerance > 0.97 * nominal);
    for (share, exceeded, fragile) in [
        (0.97, false, false),
        (0.99, false, true),
        (1.01, true, false),
    ] {
        let mut options = AnalyzeOptions::default();
        options.plan.device = Device::default().jaw_speed(share * nominal);
        options.stability_copies = 0;
        let analysis = analyze_with(&part, &options);
        let kick = analysis.plan.as_ref().and_then(|p| p.kick).expect("a kick");
        assert!((kick.speed - nominal).abs() < 1e-12, "{kick:?}");
        assert!(
            (kick.speed_at_tolerance - at_tolerance).abs() < 1e-12,
            "{kick:?} against {at_tolerance}"
        );
        assert_eq!(
            (kick.exceeded, kick.fragile),
            (exceeded, fragile),
            "{kick:?}"
        );
        let warned = analysis
            .warnings
            .iter()
            .any(|w| w.contains("plan.kick.fragile"));
        assert_eq!(warned, fragile, "{:?}", analysis.warnings);
    }
}
