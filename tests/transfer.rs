//! Integration tests of tipping and the transference graph: the paper's TABLE IV, loop and final
//! face on its hexahedron (both centres of mass), symmetric parts for which the Theorem cannot
//! hold, and properties of the exact α_T sweep on random polyhedra.

use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use sensorless::analysis::Mechanics;
use sensorless::device::Device;
use sensorless::hull::{convex_hull, Polyhedron};
use sensorless::mass::mass_properties;
use sensorless::planar::{lemma_with, paper_handedness, Handedness, DEFAULT_SAMPLES};
use sensorless::pose::Landscape;
use sensorless::tip::Tilts;
use sensorless::transfer::{sweep, transfer_graph, FaceAfterStrategy, TheoremFailure};
use sensorless::Tolerances;
use std::f64::consts::TAU;

mod common;
use common::{face_label as label, hexahedron_points, TABLE_IV};

fn hexahedron_hull() -> Polyhedron {
    convex_hull(&hexahedron_points(), &Tolerances::default()).unwrap()
}

struct Setup<'a> {
    land: Landscape<'a>,
    mech: Mechanics,
}

/// The stable faces' push functions and the Lemma, read in the paper's per-face sense or in the
/// physical one.
fn setup(hull: &Polyhedron, com: Point3<f64>, paper_sense: bool) -> Setup<'_> {
    let land = Landscape::new(hull, com, &Tolerances::default());
    let mech = if paper_sense {
        Mechanics::with_lemma(&land, |refs, tol| {
            let hand: Vec<Handedness> = paper_handedness(refs, &Vector3::z(), tol)
                .into_iter()
                .map(|h| h.unwrap())
                .collect();
            lemma_with(refs, &hand, DEFAULT_SAMPLES, tol)
        })
    } else {
        Mechanics::new(&land)
    }
    .unwrap();
    Setup { land, mech }
}

fn faces_after<'a>(s: &'a Setup) -> Vec<FaceAfterStrategy<'a>> {
    s.mech.faces_after()
}

/// (from, to, θ) of TABLE IV as arcs between TABLE I surface names.
fn arcs_at_zero(hull: &Polyhedron, s: &Setup) -> Vec<(&'static str, &'static str, f64)> {
    let faces = faces_after(s);
    let g = transfer_graph(
        &s.land,
        &faces,
        0.0,
        [0.0, 0.0],
        &Tilts::new(&s.land, &Device::exact()),
    );
    assert!(g.undefined.is_none(), "{:?}", g.undefined);
    let mut arcs: Vec<_> = g
        .arcs
        .iter()
        .map(|a| (label(hull, a.from), label(hull, a.to), a.theta))
        .collect();
    arcs.sort_by(|a, b| a.0.cmp(b.0));
    arcs
}

#[test]
fn hexahedron_reproduces_table_iv_loop_and_final_face_with_vertex_average_com() {
    let hull = hexahedron_hull();
    let s = setup(&hull, Point3::new(5.395418, 2.286480, 2.004902), true);
    let arcs = arcs_at_zero(&hull, &s);
    // TABLE IV to within 0.0165 rad (hexahedron.md says 0.016; its own reconstruction value for
    // S5→S6, 0.3164 in hexahedron.json, is 0.0164 from the table's 0.30), and the reconstruction's
    // values (hexahedron.json, reconstruction.vertex_average.tip, 4 decimals) to 1e-3.
    let reconstruction = [0.8509, 0.9567, 0.2461, 0.8864, 0.3164, 0.5818];
    for ((got, want), rec) in arcs.iter().zip(TABLE_IV).zip(reconstruction) {
        assert_eq!((got.0, got.1), (want.0, want.1));
        assert!((got.2 - want.2).abs() <= 0.0165, "{got:?} vs {want:?}");
        assert!(
            (got.2 - rec).abs() <= 1e-3,
            "{got:?} vs reconstruction {rec}"
        );
    }
    // The six transference sequences end in the loop {S1, S2} = {S_b(3), S_b(4)}, and since
    // θ(S1→S2) < θ(S2→S1) the part ends on S2 = S_b(4).
    let faces = faces_after(&s);
    let g = transfer_graph(
        &s.land,
        &faces,
        0.0,
        [0.0, 0.0],
        &Tilts::new(&s.land, &Device::exact()),
    );
    assert_eq!(g.loops.len(), 1);
    let lp: Vec<&str> = g.loops[0].iter().map(|&f| label(&hull, f)).collect();
    let mut sorted = lp.clone();
    sorted.sort();
    assert_eq!(sorted, ["S1", "S2"]);
    let th = |a: &str| arcs.iter().find(|x| x.0 == a).unwrap().2;
    assert!(th("S1") < th("S2"));
}

#[test]
fn hexahedron_theorem_and_paper_plan_with_vertex_average_com() {
    let hull = hexahedron_hull();
    let s = setup(&hull, Point3::new(5.395418, 2.286480, 2.004902), true);
    let t = s.mech.theorem(&s.land, &Device::exact());
    assert!(t.holds, "{:?}", t.failed_condition);
    // α_T = 0 lies in a satisfying interval, as the paper found by its discrete search.
    assert!(t
        .alpha_t_intervals
        .iter()
        .any(|iv| (iv[0] <= 0.0 && 0.0 < iv[1]) || (iv[0] <= TAU && TAU < iv[1])));
    let plan = t.paper_plan.as_ref().unwrap();
    // n + m − 2 = 6 + 2 − 2 tilts.
    assert_eq!(plan.tilts, 6);
    assert!(plan.verified, "{:?}", plan.counterexample);
}

#[test]
fn hexahedron_with_uniform_density_centroid_ends_on_s1_at_alpha_t_zero() {
    let hull = hexahedron_hull();
    let s = setup(&hull, Point3::new(5.202278, 2.174022, 1.617908), true);
    let arcs = arcs_at_zero(&hull, &s);
    // hexahedron.json, reconstruction.solid_uniform_density.tip (4 decimals).
    let want = [
        ("S1", "S2", 0.931),
        ("S2", "S1", 0.8766),
        ("S3", "S4", 0.2397),
        ("S4", "S1", 0.7989),
        ("S5", "S2", 0.7082),
        ("S6", "S2", 0.4664),
    ];
    for (got, w) in arcs.iter().zip(want) {
        assert_eq!((got.0, got.1), (w.0, w.1));
        assert!((got.2 - w.2).abs() <= 1e-3, "{got:?} vs {w:?}");
    }
    // One loop {S1, S2}, θ(S1→S2) > θ(S2→S1): the part stays on S1 = S_b(3).
    let faces = faces_after(&s);
    let g = transfer_graph(
        &s.land,
        &faces,
        0.0,
        [0.0, 0.0],
        &Tilts::new(&s.land, &Device::exact()),
    );
    assert_eq!(g.loops.len(), 1);
    let top = g.loops[0]
        .iter()
        .map(|&f| g.arc_from(f).unwrap())
        .max_by(|a, b| a.theta.total_cmp(&b.theta))
        .unwrap();
    assert_eq!(label(&hull, top.from), "S1");
}

fn box_hull(a: f64, b: f64, c: f64) -> Polyhedron {
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    convex_hull(&p, &Tolerances::default()).unwrap()
}

#[test]
fn symmetric_boxes_fail_the_lemma_and_so_the_theorem() {
    // A rectangle about its centre has two equal minimal φ_c (opposite corners): the minimum is
    // never unique, so condition (a) fails, and likewise (b).
    for (a, b, c) in [(1.0, 1.0, 1.0), (1.0, 2.0, 3.0), (1.0, 1.0, 2.0)] {
        let hull = box_hull(a, b, c);
        let s = setup(&hull, Point3::new(a / 2.0, b / 2.0, c / 2.0), false);
        assert!(!s.mech.lemma.condition_a && !s.mech.lemma.condition_b);
        let t = s.mech.theorem(&s.land, &Device::exact());
        assert!(!t.holds);
        assert!(matches!(
            t.failed_condition,
            Some(TheoremFailure::Lemma { .. })
        ));
    }
}

fn random_hull(seed: &[f64]) -> (Polyhedron, Point3<f64>) {
    let pts: Vec<Point3<f64>> = seed
        .chunks_exact(3)
        .map(|c| Point3::new(2.0 * c[0], 1.3 * c[1], 0.8 * c[2]))
        .collect();
    let hull = convex_hull(&pts, &Tolerances::default()).unwrap();
    let tris: Vec<[u32; 3]> = hull
        .faces
        .iter()
        .flat_map(|f| {
            (1..f.vertices.len() - 1)
                .map(|k| {
                    [
                        f.vertices[0].0 as u32,
                        f.vertices[k].0 as u32,
                        f.vertices[k + 1].0 as u32,
                    ]
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let com = mass_properties(&hull.vertices, &tris)
        .unwrap()
        .center_of_mass;
    (hull, com)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, .. ProptestConfig::default() })]

    /// The sweep's intervals tile [0, 2π) exactly, and whenever the Theorem is reported to hold
    /// the paper's plan verifies in simulation.
    #[test]
    fn sweep_tiles_the_circle_and_theorem_implies_verified_plan(
        seed in prop::collection::vec(-1.0f64..1.0, 24..60)
    ) {
        let (hull, com) = random_hull(&seed);
        let s = setup(&hull, com, false);
        let faces = faces_after(&s);
        let graphs = sweep(&s.land, &faces, &Tilts::new(&s.land, &Device::exact()));
        let total: f64 = graphs.iter().map(|g| g.interval[1] - g.interval[0]).sum();
        prop_assert!((total - TAU).abs() < 1e-9, "widths add to {total}");
        for w in graphs.windows(2) {
            prop_assert!((w[0].interval[1] - w[1].interval[0]).abs() < 1e-12);
        }
        let t = s.mech.theorem(&s.land, &Device::exact());
        if t.holds && s.mech.lemma.strategy.verified {
            let plan = t.paper_plan.unwrap();
            prop_assert!(plan.verified, "{:?}", plan.counterexample);
        }
    }
}
/// Non-vacuity of the property above: on seeded random parts the Theorem does hold for some, and
/// every paper plan built on a verified Orientation-fixed Strategy verifies.
#[test]
fn theorem_holds_on_some_random_parts_and_their_plans_verify() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut holds = 0;
    for _ in 0..12 {
        let seed: Vec<f64> = (0..30).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (hull, com) = random_hull(&seed);
        let s = setup(&hull, com, false);
        let t = s.mech.theorem(&s.land, &Device::exact());
        if t.holds {
            holds += 1;
            let plan = t.paper_plan.as_ref().unwrap();
            if s.mech.lemma.strategy.verified {
                assert!(plan.verified, "{:?}", plan.counterexample);
            }
        }
    }
    assert!(holds > 0, "the Theorem held on none of 12 random parts");
}
