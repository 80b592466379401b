//! The jaw's reach ([`sensorless::reach`]): the width a box's plan needs derived by hand, the
//! verdict and its fragility on either side of it, and a footprint radius that grows with the
//! jaw's height on a prism whose side leans out over the jaw, by hand.

mod common;

use std::path::Path;

use nalgebra::Point3;

use sensorless::analysis::{analyze_with, AnalyzeOptions};
use sensorless::device::Device;
use sensorless::part::{Part, PartOptions};
use sensorless::reach::footprint_radius;

/// The bundled 1 × 2 × 3 box is 10 × 20 × 30 (diagonal 10 √14). Its largest footprint is its
/// 20 × 30 face, whose corners are √(10² + 15²) from the centre of mass's foot, and the initial
/// push meets every face, so its plan needs a jaw 2 √(10² + 15²) / (10 √14) diagonals wide, and
/// within the default tolerances (surface 1e-3 and centre of mass 1e-3 of the diagonal) 4e-3
/// diagonals more.
#[test]
fn the_box_s_plan_needs_a_jaw_across_its_largest_face_and_a_narrower_one_is_reported() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/box_1x2x3.obj");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let diagonal = 10.0 * 14f64.sqrt();
    let needed = 2.0 * 10f64.hypot(15.0) / diagonal;
    let at_tolerance = needed + 4e-3;
    let reach_at = |width: f64| {
        let mut options = AnalyzeOptions::default();
        options.plan.device = Device::default().jaw_width(width);
        options.stability_copies = 0;
        let analysis = analyze_with(&part, &options);
        let reach = analysis
            .plan
            .as_ref()
            .and_then(|p| p.jaw_reach)
            .expect("a found plan has a reach");
        let warned: Vec<String> = analysis
            .warnings
            .iter()
            .filter(|w| w.contains("plan.jaw_reach"))
            .cloned()
            .collect();
        (reach, warned)
    };
    for (width, narrow, fragile) in [
        (0.95 * needed, true, false),
        ((needed + at_tolerance) / 2.0, false, true),
        (1.01 * at_tolerance, false, false),
        (4.0, false, false),
    ] {
        let (r, warned) = reach_at(width);
        assert!((r.needed - needed).abs() < 1e-12, "{r:?}");
        assert!(
            (r.needed_at_tolerance - at_tolerance).abs() < 1e-12,
            "{r:?}"
        );
        assert_eq!(r.width, width);
        assert_eq!((r.narrow, r.fragile), (narrow, fragile), "{width}: {r:?}");
        assert_eq!(r.step, 0, "the initial push meets every face");
        assert_eq!(warned.len(), usize::from(narrow || fragile), "{warned:?}");
    }
}

/// The prism over the trapezoid (0,0), (4,0), (4,1), (−1,1) in (x, z), 3 deep along y: its side
/// through x = 0 leans out by 45° over a jaw on the bottom face. The section's centroid is at
/// x = 47/27 (a 4 × 1 rectangle at x = 2 and a triangle of area ½ at x = −1/3), so the centre of
/// mass's foot is (47/27, 1.5). A jaw of height H touches the bottom's 4 × 3 rectangle widened to
/// x = −H; its corners farthest from the foot are those at x = 4 while H < 4 − 2 · 47/27 and those
/// at x = −H above.
#[test]
fn the_footprint_radius_grows_with_the_jaw_s_height_where_a_side_leans_out() {
    let section = [(0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (-1.0, 1.0)];
    let points: Vec<Point3<f64>> = section
        .iter()
        .flat_map(|&(x, z)| [Point3::new(x, 0.0, z), Point3::new(x, 3.0, z)])
        .collect();
    let part = common::convex_part("overhanging_prism", &points);
    let land = part.landscape();
    let bottom = land
        .faces
        .iter()
        .find(|rf| (rf.normal - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9)
        .expect("the bottom is a resting face")
        .face;
    let cx: f64 = 47.0 / 27.0;
    for h in [0.0, 0.2, 0.5, 0.8] {
        let far = (4.0 - cx).max(cx + h);
        let by_hand = far.hypot(1.5);
        let r = footprint_radius(&land, bottom, h);
        assert!((r - by_hand).abs() < 1e-9, "H = {h}: {r} against {by_hand}");
    }
}
