//! Lifting under the jaw ([`sensorless::lift`]): the lift friction derived by hand on a prism
//! whose side leans out over the jaw, none on a box, and the plan's figure consistent with the
//! per-edge ones it reports.

mod common;

use std::path::Path;

use nalgebra::Point3;

use sensorless::analysis::{analyze, Analysis};
use sensorless::lift::lift_friction;
use sensorless::part::{Part, PartOptions};

/// A prism of depth 3 (along y) over the trapezoid (0,0), (4,0), (4,1), (−1,1) in (x, z): its
/// side through x = 0 leans out by 45° over a jaw pushing along +x.
fn overhanging_prism() -> Vec<Point3<f64>> {
    let section = [(0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (-1.0, 1.0)];
    section
        .iter()
        .flat_map(|&(x, z)| [Point3::new(x, 0.0, z), Point3::new(x, 3.0, z)])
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
    let lifts: Vec<(usize, f64)> = (0..bottom.len())
        .filter_map(|e| lift_friction(&land, bottom.face, e).map(|m| (e, m)))
        .collect();
    // The centroid of the trapezoid lies at x = 47/27 (a 4 × 1 rectangle at x = 2 and a
    // triangle of area ½ at x = −1/3): d = 47/27 from the pushed edge, F = 4 − d = 61/27 to the
    // far side, β = 45°, so μ* = (F / d) tan β = 61/47. The far side is vertical and the two
    // ends are vertical: the jaw never lifts the part there.
    assert_eq!(lifts.len(), 1, "{lifts:?}");
    assert!((lifts[0].1 - 61.0 / 47.0).abs() < 1e-9, "{lifts:?}");
    // Resting on the top, the same side leans inwards (β = 135°): no lift.
    let top = land
        .faces
        .iter()
        .find(|rf| (rf.normal - nalgebra::Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9)
        .expect("the top is a resting face");
    assert!((0..top.len()).all(|e| lift_friction(&land, top.face, e).is_none()));
}

/// The analysis of a bundled part.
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
fn a_plan_s_lift_is_the_lift_friction_of_the_pose_it_names() {
    // random_046: a random convex polytope whose faces have neighbours a few degrees above the
    // table (its simulated plan topples in most trials).
    let a = bundled("random_046");
    let lift = a
        .plan
        .as_ref()
        .and_then(|p| p.lift)
        .expect("a lifting push");
    let pose = a
        .stable_poses
        .iter()
        .find(|p| p.face == lift.face)
        .expect("the face is a stable pose");
    assert_eq!(pose.lift_friction[lift.edge], Some(lift.friction));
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
}
