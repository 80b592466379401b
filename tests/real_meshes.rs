//! Every mesh of `../shared/datasets/real` (393 real parts made outside this project, listed in its
//! MANIFEST.csv) goes through loading, the hull, stable poses, both probability estimators and the
//! push and squeeze functions of its stable faces without a panic or an error, and its results obey
//! the invariants that hold for any part: the hull as drawn has a stable face (the minimum of the
//! centre-of-mass height), the part at its tolerance has one or gives every drop to the undecided
//! share (a ball rolls), both hulls hold every vertex (the one at tolerance to within it) and
//! their faces close into a surface, and both pose estimators' probabilities sum to 1. (Plans and margins
//! of the whole library are the batch benchmark's job, `benches/throughput.sh`, not a test's.)
//! No two neighbouring hull faces of these meshes lie in one plane within the merge tolerances, and
//! where Gauss regions degenerate the Gauss-map estimator agrees with a quadrature of the tracer.
//! Skipped, with a notice, where the folder is absent.

use std::path::{Path, PathBuf};

use sensorless::part::{Part, PartOptions};
use sensorless::planar::PoseMechanics;
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::solid_angle_probabilities;
use sensorless::pose::Landscape;
use sensorless::pose::Stability;

mod common;

fn real_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real");
    dir.join("MANIFEST.csv").exists().then_some(dir)
}

fn manifest_paths(dir: &Path) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.csv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| dir.join(l.split(',').next().unwrap()))
        .collect()
}

#[test]
fn every_real_mesh_is_analysed() {
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real not found");
        return;
    };
    let paths = manifest_paths(&dir);
    assert_eq!(paths.len(), 393, "MANIFEST.csv lists 393 meshes");
    let mut failures = Vec::new();
    for p in &paths {
        let part = match Part::load(p, &PartOptions::default()) {
            Ok(part) => part,
            Err(e) => {
                failures.push(format!("{}: {e}", p.display()));
                continue;
            }
        };
        let land = part.landscape();
        // A convex body always has a stable face (the minimum of the centre-of-mass height); at
        // the part tolerance it may have none, then every drop is undecided.
        let drawn = Landscape::new(&part.drawn, part.mass.center_of_mass, &part.tolerances);
        if !drawn.faces.iter().any(|f| f.stability == Stability::Stable) {
            failures.push(format!("{}: no stable face as drawn", p.display()));
        }
        let stable = land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
            .count();
        if stable == 0 {
            match solid_angle_probabilities(&land) {
                Ok(pr) if (pr.undecided - 1.0).abs() <= 1e-9 => {}
                other => failures.push(format!(
                    "{}: no stable face at its tolerance, but not every drop undecided: {other:?}",
                    p.display()
                )),
            }
        }
        for (hull, slack, which) in [
            (&part.drawn, 1e-9 * part.drawn.diagonal, "as drawn"),
            (
                &part.hull,
                part.tolerance.surface + 1e-9 * part.drawn.diagonal,
                "at its tolerance",
            ),
        ] {
            // The hull contains every mesh vertex.
            if !part.mesh.vertices.iter().all(|v| hull.contains(v, slack)) {
                failures.push(format!(
                    "{}: hull {which} misses a mesh vertex",
                    p.display()
                ));
            }
            // The faces close into a surface: every loop edge is its neighbour's loop edge
            // reversed, and V − E + F = 2.
            let mut edges = std::collections::HashMap::new();
            for f in &hull.faces {
                let m = f.vertices.len();
                for k in 0..m {
                    edges.insert((f.vertices[k], f.vertices[(k + 1) % m]), f.neighbours[k]);
                }
            }
            let untwinned = hull
                .faces
                .iter()
                .flat_map(|f| {
                    let m = f.vertices.len();
                    (0..m).map(move |k| (f.id, f.vertices[k], f.vertices[(k + 1) % m]))
                })
                .filter(|&(id, a, b)| edges.get(&(b, a)) != Some(&id))
                .count();
            let euler =
                hull.vertices.len() as i64 - (edges.len() / 2) as i64 + hull.faces.len() as i64;
            if untwinned > 0 || euler != 2 {
                failures.push(format!(
                    "{}: hull {which}: faces do not close ({untwinned} untwinned edges, V − E + F = {euler})",
                    p.display()
                ));
            }
        }
        for f in land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
        {
            if let Err(e) = PoseMechanics::new(f, &part.tolerances) {
                failures.push(format!("{} face {}: {e}", p.display(), f.face.0));
            }
        }
        // Both estimators: probabilities (with the undecided share) sum to 1.
        let sa = solid_angle_probabilities(&land);
        let gm = gauss_map_probabilities(&land);
        for (name, r) in [("solid angle", sa), ("Gauss map", gm)] {
            match r {
                Ok(pr) if (pr.total() - 1.0).abs() <= 1e-9 => {}
                Ok(pr) => failures.push(format!(
                    "{}: {name} probabilities sum to {}",
                    p.display(),
                    pr.total()
                )),
                Err(e) => failures.push(format!("{}: {name}: {e}", p.display())),
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Before neighbouring faces were merged on their own planes, 25 of the meshes (221 pairs) had
/// neighbours that the merge tolerances call one plane: a sliver cutting a fan of coplanar
/// triangles in two (ravens/hanoi__disk2.obj's bottom was three faces), coplanar slivers left as
/// faces of their own, and triangles just past `coplanar_angle` of their face's seed.
#[test]
fn no_two_neighbouring_hull_faces_are_coplanar() {
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real not found");
        return;
    };
    let options = PartOptions::default();
    let mut failures = Vec::new();
    for p in manifest_paths(&dir) {
        let part = match Part::load(&p, &options) {
            Ok(part) => part,
            Err(e) => {
                failures.push(format!("{}: {e}", p.display()));
                continue;
            }
        };
        let pairs = common::coplanar_neighbours(&part.hull, &options.tolerances);
        if let Some(q) = pairs.first() {
            failures.push(format!(
                "{}: {} coplanar neighbour pairs, e.g. faces {} and {} ({:.2e} rad, {:.2e} × diagonal)",
                p.display(),
                pairs.len(),
                q.a.0,
                q.b.0,
                q.angle,
                q.offset
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} meshes:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The exact Gauss-map estimator against an independent quadrature of the tracer (a Fibonacci
/// lattice of down directions, each traced to rest) on the three meshes where they used to differ
/// most: 2.3e-3 (aliengo hip: a vertex inside an edge, whose zero-area region hid the changes of
/// destination beyond it), 1.8e-3 (xarm7 link1: a reflex sliver region) and 6.7e-4 (diff_stand: a
/// region whose exit edges were numbered from the middle of its chain, which moved a basin
/// boundary to the wrong corner). The lattice's error at 2·10⁵ samples is about 1e-4 on these
/// meshes (`examples/gauss_map_check.rs` measures all 393: at most 1.3e-4).
#[test]
fn gauss_map_matches_a_quadrature_of_the_tracer_where_regions_degenerate() {
    use nalgebra::Vector3;
    use sensorless::pose::{Landscape, Rest, Start};
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real not found");
        return;
    };
    let n = 200_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for name in [
        "pybullet_data/aliengo__meshes__hip.obj",
        "robosuite/grippers__meshes__xarm7_gripper__link1.stl",
        "pybullet_data/differential__diff_stand.stl",
    ] {
        let part = Part::load(&dir.join(name), &PartOptions::default()).unwrap();
        // The estimator's property on a hull of planar faces: the mesh as drawn.
        let land = Landscape::new(&part.drawn, part.mass.center_of_mass, &part.tolerances);
        let exact = gauss_map_probabilities(&land).unwrap().per_face;
        let mut sampled = vec![0.0; exact.len()];
        for i in 0..n {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let d = Vector3::new(r * phi.cos(), r * phi.sin(), z);
            if let Rest::Face { face } = land.descend(Start::Direction(d)).rest {
                sampled[face.0] += 1.0 / n as f64;
            }
        }
        for (f, (a, b)) in exact.iter().zip(&sampled).enumerate() {
            assert!(
                (a - b).abs() < 3e-4,
                "{name}: face {f} has {a:.6} by the Gauss map, {b:.6} by quadrature"
            );
        }
    }
}

/// The octagonal pocket's rounded corner is a run of 10° facets about its centre of mass on
/// face 1; the perpendicular from the centre of mass misses facet 7 by 1.3°, inside the friction
/// cone of the default jaw (μ_j = 0.03, 1.7°). Stop 34's plan pushed at 195.0° there, expecting
/// the frictionless turn of 75° to edge 18; in rapier 8 of 20 trials stopped with facet 7 flush.
/// The push is a tie now, and so is every push up to the end of that basin.
#[test]
fn a_push_the_jaw_s_friction_may_stop_on_a_facet_is_undecided() {
    use sensorless::device::Device;
    use sensorless::hull::FaceId;
    use sensorless::pose::EdgeId;
    use sensorless::replay::{Command, Pose, Replay, StepFailure};
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real is absent");
        return;
    };
    let part = Part::load(
        &dir.join("trimesh_models/octagonal_pocket.stl"),
        &PartOptions::default(),
    )
    .unwrap();
    let land = part.landscape();
    let device = Device::default();
    let mut replay = Replay::new(&land, &device);
    let face = FaceId(1);
    let pf = replay.push_function(face).unwrap().clone();
    assert!(
        pf.contested.iter().any(|&(k, _, _)| k == 7),
        "{:?}",
        pf.contested
    );
    let from = Pose {
        face,
        jaw: pf.flush_jaw_angle(15),
        edge: Some(EdgeId(15)),
    };
    let push = Command::Push((-75.011_f64).to_radians());
    assert!(
        matches!(replay.step(from, push), Err(StepFailure::PushTie { .. })),
        "{:?}",
        replay.step(from, push)
    );
    // Without the jaw's friction the push turns the part to edge 18, as the stop-34 model said.
    let exact = Device {
        jaw_friction: 0.0,
        ..device
    };
    let mut frictionless = Replay::new(&land, &exact);
    assert_eq!(
        frictionless.step(from, push).unwrap().edge,
        Some(EdgeId(18))
    );
}

/// Four plans whose margins the Monte Carlo check refuted: at 0.99 × the margin only 54 % (the
/// robotiq 85 adapter plate), 95 % (`1002_tray_bottom`), 95.5 % (`stone`) and 98 %
/// (`octagonal_pocket`) of 200 draws succeeded. Each had a condition the linearisation left out
/// or understated:
/// * the plate's tilt stands it on its narrow end, a stable face whose barrier a centre of mass
///   moved towards one side brings down to the part tolerance: then it is shallow and the plate
///   falls back (the face must stay deeper than shallow, not only stable);
/// * the tray's push turns it over an unstable edge whose perpendicular misses it by 3.6°, twice
///   the jaw's friction angle: a centre of mass moved makes the jaw's friction hold it;
/// * the stone's and the pocket's shallow faces stay shallow only while their pass stays within
///   the tolerance, and the pass is convex in the centre of mass: its tangent promised more.
///
/// Every draw inside the margin now succeeds, and each margin is bound by its condition.
#[test]
fn margins_hold_where_the_monte_carlo_check_refuted_them() {
    use sensorless::margin::{plan_margin, MarginOptions};
    use sensorless::plan::{shortest_plan, PlanOptions, PlanStatus};
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real is absent");
        return;
    };
    for (file, binding) in [
        (
            "robosuite/grippers__meshes__robotiq_85_gripper__robotiq_85_gripper_adapter_plate.obj",
            "stays deeper than shallow",
        ),
        (
            "trimesh_models/1002_tray_bottom.stl",
            "the jaw's friction holds no edge 4",
        ),
        ("pybullet_data/stone.obj", "stays shallow (pass over"),
        (
            "trimesh_models/octagonal_pocket.stl",
            "stays shallow (pass over",
        ),
    ] {
        let part = Part::load(&dir.join(file), &PartOptions::default()).unwrap();
        let land = part.landscape();
        let plan = shortest_plan(&land, &PlanOptions::default()).unwrap();
        assert_eq!(plan.status, PlanStatus::Found, "{file}");
        let m = plan_margin(&land, &plan.steps, &MarginOptions::default().draws(200)).unwrap();
        let mc = m.monte_carlo.clone().expect("a solved margin is checked");
        assert_eq!(mc.inside_success_rate, 1.0, "{file}: {mc:?}, {m:?}");
        let bound = m.margin.binding.clone().unwrap_or_default();
        assert!(bound.contains(binding), "{file}: bound by {bound}");
    }
}

/// The tray bottom's plan (two pushes) failed 5 of 20 simulated trials, its second push ending
/// with the plate not turned at all: parry made the plate's contact with the table from four
/// neighbouring vertices of its 50-vertex face, so it rested on one filleted corner and one deep
/// point, sunk into the table. With the face's corners given to the table (the simulator's face
/// pads) every trial succeeds with errors inside the device's accuracy.
#[test]
fn the_tray_bottom_s_plan_succeeds_in_the_simulator_on_its_whole_face() {
    use sensorless::device::Device;
    use sensorless::hull::FaceId;
    use sensorless::plan::{shortest_plan, symmetry_of, PlanOptions, PlanStatus, Step};
    use sensorless::pose::EdgeId;
    use sensorless::replay::Command;
    use sensorless::simulation::{simulate_plan, ExecuteSettings, PhysicsSettings};
    let Some(dir) = real_dir() else {
        eprintln!("skipped: ../shared/datasets/real is absent");
        return;
    };
    let path = dir.join("trimesh_models/1002_tray_bottom.stl");
    let part = Part::load(&path, &PartOptions::default()).unwrap();
    let land = part.landscape();
    let plan = shortest_plan(&land, &PlanOptions::default()).unwrap();
    assert_eq!(plan.status, PlanStatus::Found);
    assert!(plan.verified);
    let commands: Vec<Command> = plan.steps.iter().map(Step::command).collect();
    let f = plan.final_state.unwrap();
    let claimed = symmetry_of(&land).claimed_poses(&land.faces, plan.goal, f.face, f.edge);
    let goal = |face: FaceId, e: EdgeId| claimed.contains(&(face, e));
    let device = Device::default();
    let sim = simulate_plan(
        &part,
        &land,
        &device,
        &commands,
        &goal,
        &PhysicsSettings::default(),
        &ExecuteSettings::for_device(20, &device),
    )
    .unwrap();
    assert_eq!(sim.success.count, 20, "failures: {:?}", sim.failed_trials);
}
