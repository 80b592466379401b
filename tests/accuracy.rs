//! Length against accuracy (`plan --pareto`, issue "plans a real feeder can execute", item 3):
//! the 1 × 2 × 3 box has a plan at 2°, the paper's hexahedron at 0.5°; a plan found at an
//! accuracy survives 2,000 executions with every command's error uniform within it; and a finer
//! device never makes a part lose its plan or its plan longer.

use std::path::Path;

use rand::SeedableRng;
use sensorless::margin::{succeeds, uniform_draw};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{length_against_accuracy, AccuracyPoint, ACCURACIES_DEG};
use sensorless::plan::{symmetry_of, PlanOptions, PlanStatus};
use sensorless::pose::solid_angle_probabilities;
use sensorless::tip::Tilts;

fn load(path: &str) -> Part {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets");
    Part::load(&root.join(path), &PartOptions::default()).unwrap()
}

fn front(part: &Part) -> Vec<AccuracyPoint> {
    let land = part.landscape();
    let group = symmetry_of(&land);
    let probability = || solid_angle_probabilities(&land).ok().map(|p| p.per_face);
    let options = PlanOptions::default();
    length_against_accuracy(
        &Tilts::new(&land, &options.device),
        &group,
        &options,
        &ACCURACIES_DEG,
        &probability,
    )
    .unwrap()
}

fn at(points: &[AccuracyPoint], deg: f64) -> &AccuracyPoint {
    points.iter().find(|p| p.accuracy_deg == deg).unwrap()
}

/// Executions of the plan at `p` whose commands all err uniformly within ±`p.accuracy_deg`, out
/// of 2,000, that do not end in its final pose (up to symmetry).
fn failures_within(part: &Part, p: &AccuracyPoint) -> usize {
    let land = part.landscape();
    let group = symmetry_of(&land);
    let a = p.accuracy_deg.to_radians();
    let mut device = PlanOptions::default().device;
    device.jaw_accuracy = a;
    device.tilt_accuracy = a;
    let f = p.final_state.unwrap();
    let goal = (f.face, land.faces[f.face.0].edge_vertices(f.edge)[0]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    (0..2000)
        .filter(|_| {
            let draw = uniform_draw(&p.steps, a, a, 0.0, &mut rng);
            !succeeds(&land, &p.steps, goal, &group, &draw, &device)
        })
        .count()
}

#[test]
fn the_box_has_a_plan_at_2_degrees_and_the_hexahedron_at_half_a_degree() {
    let box_ = load("bundled/box_1x2x3.obj");
    let points = front(&box_);
    let p = at(&points, 2.0);
    assert_eq!(p.status, PlanStatus::Found, "{p:?}");
    assert!(p.verified);
    assert_eq!(failures_within(&box_, p), 0);
    let hexahedron = load("paper/hexahedron.obj");
    let points = front(&hexahedron);
    let p = at(&points, 0.5);
    assert_eq!(p.status, PlanStatus::Found, "{p:?}");
    assert!(p.verified);
    println!("hexahedron at 0.5°: {} steps", p.length.unwrap());
    assert_eq!(failures_within(&hexahedron, p), 0);
}

/// Over the bundled parts: a part with a shortest plan at some accuracy has one at every finer
/// accuracy, no longer; and every plan found at an accuracy of at least 0.5° survives errors
/// within it.
#[test]
fn a_finer_device_keeps_every_plan_and_no_plan_gets_longer() {
    let names = [
        "box_1x1x2",
        "wedge",
        "l_bracket",
        "t_profile",
        "random_003",
        "random_007",
    ];
    for name in names {
        let part = load(&format!("bundled/{name}.obj"));
        let points = front(&part);
        for w in points.windows(2) {
            let (fine, coarse) = (&w[0], &w[1]);
            if coarse.status == PlanStatus::Found && coarse.shortest {
                assert_eq!(
                    fine.status,
                    PlanStatus::Found,
                    "{name}: {fine:?} vs {coarse:?}"
                );
                if fine.shortest {
                    assert!(
                        fine.length <= coarse.length,
                        "{name}: {fine:?} vs {coarse:?}"
                    );
                }
            }
        }
        for p in points
            .iter()
            .filter(|p| p.status == PlanStatus::Found && p.accuracy_deg >= 0.5)
        {
            assert_eq!(
                failures_within(&part, p),
                0,
                "{name} at {}°",
                p.accuracy_deg
            );
        }
    }
}
