//! Poses a simulator or viewer can use (issue 18, item 2): every stable pose's transform puts the
//! part on the table as the table frame says, the plan's final transform puts its edge on the
//! jaw, and `export` round-trips: the written mesh, read back, rests on the table on the chosen
//! face, already in that face's table frame.

use std::path::{Path, PathBuf};

use sensorless::analysis::{analyze, export_pose, Frame, PoseChoice};
use sensorless::hull::FaceId;
use sensorless::part::{Part, PartOptions};
use sensorless::plan::PlanOptions;
use sensorless::pose::{transform_point, Stability, Transform};

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("datasets")
        .join(name)
}

const PARTS: [&str; 5] = [
    "bundled/box_1x2x3.obj",
    "bundled/l_bracket.obj",
    "bundled/wedge.obj",
    "bundled/random_007.obj",
    "paper/hexahedron.obj",
];

fn is_rigid(m: &Transform) {
    let r = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-12);
    assert!(
        (r.determinant() - 1.0).abs() < 1e-12,
        "a rotation, not a reflection"
    );
    assert_eq!(m[3], [0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn a_stable_poses_transform_puts_its_face_on_the_table_below_the_centre_of_mass() {
    for name in PARTS {
        let part = Part::load(&bundled(name), &PartOptions::default()).expect("bundled part");
        let land = part.landscape();
        let eps = 1e-9 * part.hull.diagonal;
        for rf in land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
        {
            let m = rf.table_transform(&land.com);
            is_rigid(&m);
            let c = transform_point(&m, &land.com);
            assert!(
                c.x.abs() < eps && c.y.abs() < eps,
                "{name}: origin below the COM"
            );
            assert!((c.z - rf.com_height).abs() < eps);
            // Every hull vertex on or above the table; the polygon's vertices where it lists them.
            for p in &part.hull.vertices {
                assert!(transform_point(&m, p).z > -eps, "{name} face {}", rf.face.0);
            }
            for (k, &v) in rf.hull_vertices.iter().enumerate() {
                let q = transform_point(&m, &part.hull.vertices[v]);
                assert!(
                    q.z.abs() < 1e-6 * part.hull.diagonal,
                    "{name}: face on z = 0"
                );
                assert!((q.x - rf.polygon[k].x).abs() < eps && (q.y - rf.polygon[k].y).abs() < eps);
            }
            // The jaw frame of each edge: the edge on y = 0 from the origin along +x, the resting
            // face in y ≥ 0 (a part overhanging its face reaches across y = 0 above the table).
            for e in rf.edges() {
                let j = rf.jaw_transform(&land.com, e);
                is_rigid(&j);
                let [va, vb] = rf.edge_vertices(e);
                let a = transform_point(&j, &part.hull.vertices[va]);
                let b = transform_point(&j, &part.hull.vertices[vb]);
                assert!(
                    a.coords.norm() < 1e-6 * part.hull.diagonal,
                    "{name}: origin at vertex k"
                );
                assert!(b.y.abs() < 1e-6 * part.hull.diagonal && b.x > 0.0);
                for &v in &rf.hull_vertices {
                    assert!(
                        transform_point(&j, &part.hull.vertices[v]).y > -1e-6 * part.hull.diagonal
                    );
                }
            }
        }
        // The analysis reports the same transforms.
        let a = analyze(&part);
        for pose in &a.stable_poses {
            assert_eq!(
                pose.transform,
                land.faces[pose.face.0].table_transform(&land.com)
            );
        }
    }
}

/// The exported mesh read back: its face on the table (outward normal −z) is a stable pose
/// with the original face's probability, and its own table frame is the frame it was written
/// in (the identity transform).
#[test]
fn export_round_trips_every_stable_face_and_the_plans_final_pose() {
    let dir = std::env::temp_dir().join(format!("sensorless-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in PARTS {
        let part = Part::load(&bundled(name), &PartOptions::default()).expect("bundled part");
        let original = analyze(&part);
        let stable = original
            .stable_poses
            .iter()
            .filter(|p| !p.marginal && !p.shallow);
        for (i, pose) in stable.enumerate() {
            let ext = ["obj", "off", "ply"][i % 3];
            let out = dir.join(format!(
                "{}-{}.{ext}",
                Path::new(name).file_stem().unwrap().to_string_lossy(),
                pose.face.0
            ));
            let doc = export_pose(
                &part,
                PoseChoice::Face(pose.face),
                &PlanOptions::default(),
                &out,
            )
            .expect("export");
            assert_eq!((doc.frame, doc.edge), (Frame::Table, None));
            let back = Part::load(&out, &PartOptions::default()).expect("exported mesh reads back");
            let resting = analyze(&back);
            let on_table = resting
                .stable_poses
                .iter()
                .find(|p| p.normal[2] < -1.0 + 1e-9)
                .unwrap_or_else(|| {
                    panic!("{name} face {}: no stable face on the table", pose.face.0)
                });
            let d = 1e-6 * part.hull.diagonal;
            for (r, row) in on_table.transform.iter().enumerate() {
                for (c, x) in row.iter().enumerate() {
                    let want = if r == c { 1.0 } else { 0.0 };
                    assert!(
                        (x - want).abs() < d.max(1e-9),
                        "{name}: {:?}",
                        on_table.transform
                    );
                }
            }
            let p = |x: Option<f64>| x.expect("probability");
            assert!(
                (p(on_table.probability.solid_angle) - p(pose.probability.solid_angle)).abs()
                    < 1e-9,
                "{name} face {}",
                pose.face.0
            );
        }
        // The plan's final pose: its edge on the jaw's face y = 0, the part in y ≥ 0.
        let out = dir.join(format!(
            "{}-final.stl",
            Path::new(name).file_stem().unwrap().to_string_lossy()
        ));
        match export_pose(&part, PoseChoice::PlanFinal, &PlanOptions::default(), &out) {
            Ok(doc) => {
                let plan = original.plan.as_ref().expect("a plan");
                let f = plan.result.final_state.expect("a final pose");
                assert_eq!(
                    (doc.face, doc.edge, doc.frame),
                    (f.face, Some(f.edge), Frame::Jaw)
                );
                assert_eq!(doc.transform, f.transform);
                let back = Part::load(&out, &PartOptions::default()).expect("reads back");
                // STL stores f32: the contact holds to f32 rounding.
                let d = 1e-6 * part.hull.diagonal;
                let lowest = back
                    .mesh
                    .vertices
                    .iter()
                    .map(|p| p.z)
                    .fold(f64::INFINITY, f64::min);
                assert!(lowest.abs() < d, "{name}: on the table");
                let nearest = back
                    .mesh
                    .vertices
                    .iter()
                    .filter(|p| p.z.abs() < d)
                    .map(|p| p.y)
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    nearest.abs() < d,
                    "{name}: the resting face against the jaw"
                );
                let on_both = back
                    .mesh
                    .vertices
                    .iter()
                    .filter(|p| p.y.abs() < d && p.z.abs() < d)
                    .count();
                assert!(on_both >= 2, "{name}: an edge on the jaw and the table");
            }
            Err(e) => assert!(
                original
                    .plan
                    .as_ref()
                    .and_then(|p| p.result.final_state)
                    .is_none(),
                "{name}: {e}"
            ),
        }
    }
    // A face that is not a stable pose is refused, and nothing is written.
    let part = Part::load(&bundled(PARTS[0]), &PartOptions::default()).unwrap();
    let out = dir.join("refused.obj");
    let e = export_pose(
        &part,
        PoseChoice::Face(FaceId(999)),
        &PlanOptions::default(),
        &out,
    )
    .unwrap_err();
    assert!(e.contains("not a resting face"), "{e}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
