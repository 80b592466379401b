//! Robustness margins (`sensorless::margin`): closed-form margins of boxes, solver statuses, the
//! linearised LP against brute force on the non-linear model, and the Monte Carlo check.
//!
//! Expected numbers are derived by hand from the geometry (comments give the derivation).
//! Monte Carlo uses 500 draws per factor here (each draw rebuilds a landscape and a plan model;
//! see the report for timings); the CLI and the benchmark use the default 10 000.

use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorless::device::Device;
use sensorless::hull::{convex_hull, Polyhedron};
use sensorless::lift::Footprint;
use sensorless::margin::{draws, succeeds, succeeds_by_verification, Draw, ErrorSize};
use sensorless::margin::{
    outcome_margin, plan_margin, BallForm, Margin, MarginOptions, MarginStatus,
};
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{
    shortest_plan, symmetry_of, PlanOptions, PlanResult, PlanStatus, Step, StepKind,
};
use sensorless::pose::Landscape;
use sensorless::replay::{Command, Replay};
use sensorless::shapes::random_convex;
use sensorless::Tolerances;

/// The device of these tests: the default on a table without friction, where no push lifts the
/// part ([`sensorless::lift`]), with the paper's jaw of zero height, which pushes the resting
/// face alone: the margins are about the commanded angles and the centre of mass, the random
/// parts' pushes would lift them on the default table, and on most of them the default jaw's
/// footprint leaves no plan. `footprint_margins_hold_under_monte_carlo` checks that jaw's.
fn device() -> Device {
    Device::default().table_friction(0.0).jaw_height(0.0)
}

fn margin_options() -> MarginOptions {
    MarginOptions::default().device(device())
}

fn plan_options() -> PlanOptions {
    PlanOptions::default().device(device())
}

fn cuboid(a: f64, b: f64, c: f64) -> (Polyhedron, Point3<f64>) {
    let mut p = Vec::new();
    for x in [0.0, a] {
        for y in [0.0, b] {
            for z in [0.0, c] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    (
        convex_hull(&p, &Tolerances::default()).unwrap(),
        Point3::new(a / 2.0, b / 2.0, c / 2.0),
    )
}

fn random_part(seed: u64) -> (Polyhedron, Point3<f64>) {
    let s = random_convex(seed, 12).unwrap();
    let c = s.known.center_of_mass;
    (
        convex_hull(&s.vertices, &Tolerances::default()).unwrap(),
        Point3::new(c[0], c[1], c[2]),
    )
}

fn initial() -> Step {
    Step {
        action: StepKind::Push,
        angle: 0.0,
        interval: [-PI, PI],
    }
}

fn step(action: StepKind, angle: f64) -> Step {
    Step {
        action,
        angle,
        interval: [angle, angle],
    }
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs expected {b}");
}

/// Box 1 × 2 × 3: the three face shapes (L, W) with L along the flush edge; each face shape
/// occurs with both of its edges flush.
const DIMS: [f64; 3] = [1.0, 2.0, 3.0];

fn face_shapes() -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for (i, &l) in DIMS.iter().enumerate() {
        for (j, &w) in DIMS.iter().enumerate() {
            if i != j {
                // Resting on the face normal to the third axis, edge of length l flush.
                v.push((l, w));
            }
        }
    }
    v
}

#[test]
fn box_push_margin_follows_from_its_half_angles() {
    // A rectangle L × W about its centre, edge L flush: the breakpoints are the directions of the
    // two corners of that edge, at ±atan(L/W) from the flush jaw angle. A push turned by α stays
    // on the edge while |α + e| < atan(L/W), e the turn's own error (the part aligned with the jaw
    // as it really was): with |e| ≤ ε the margin is ε = atan(L/W) − |α|, the smallest over the
    // states being the short edge of the 1 × 3 face: atan(1/3) − α.
    let (h, c) = cuboid(DIMS[0], DIMS[1], DIMS[2]);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let alpha = 5f64.to_radians();
    let steps = [initial(), step(StepKind::Push, alpha)];
    let m = outcome_margin(&land, &steps, &margin_options().weights(1.0, 0.0, 0.0)).unwrap();
    let half = face_shapes()
        .iter()
        .map(|&(l, w)| (l / w).atan())
        .fold(f64::INFINITY, f64::min);
    close(half, (1.0f64 / 3.0).atan(), 1e-15, "smallest half-angle");
    assert_eq!(m.margin.status, MarginStatus::Solved);
    close(
        m.margin.angle_deg.unwrap(),
        (half - alpha).to_degrees(),
        1e-6,
        "ε_α",
    );
    // Re-centred: α moves to 0 and the margin becomes the smallest half-angle.
    close(
        m.recentred.margin.angle_deg.unwrap(),
        half.to_degrees(),
        1e-6,
        "re-centred ε_α",
    );
    close(m.recentred.steps[1], 0.0, 1e-6, "re-centred α");

    // Centre of mass only: the corner at distance r = √(L² + W²)/2 from O turns by at most ρ/r,
    // so a push state allows ρ = (atan(L/W) − α)·r. The structure allows less only if a face's
    // stability (ρ < smallest half-side) or an edge's push-stability (ρ < atan(L/W)·r) is closer.
    let rho = |(l, w): (f64, f64)| {
        let r = (l * l + w * w).sqrt() / 2.0;
        ((l / w).atan() - alpha) * r
    };
    let structure = face_shapes()
        .iter()
        .map(|&(l, w)| (l.min(w) / 2.0).min((l / w).atan() * (l * l + w * w).sqrt() / 2.0))
        .fold(f64::INFINITY, f64::min);
    let expected = face_shapes().into_iter().map(rho).fold(structure, f64::min);
    let m = outcome_margin(&land, &steps, &margin_options().weights(0.0, 0.0, 0.01)).unwrap();
    close(m.margin.com.unwrap(), expected, 1e-6, "ρ");
    close(
        expected,
        ((1.0f64 / 3.0).atan() - alpha) * 10f64.sqrt() / 2.0,
        1e-12,
        "binding state",
    );
}

#[test]
fn box_squeeze_margin_follows_from_its_diagonals() {
    // A rectangle L × W squeezed with the jaws turned by α from edge L flush: the diameter
    // function's maxima are the diagonal directions, at ±atan(L/W) from the jaw normal, so the
    // squeeze ends in the same orientation while |α + e| < atan(L/W), less the jaws' friction
    // angle, within which a chord near a diagonal holds the part
    // (`SqueezeFunction::with_jaw_friction`): ε = atan(1/3) − α − atan(μ_j). The maxima are chord
    // directions, independent of the
    // centre of mass, so the centre-of-mass margin is the structure's alone (faces stay stable,
    // the end edges push-stable), larger than the push plan's.
    let (h, c) = cuboid(DIMS[0], DIMS[1], DIMS[2]);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let alpha = 5f64.to_radians();
    let steps = [initial(), step(StepKind::Squeeze, alpha)];
    let m = outcome_margin(&land, &steps, &margin_options().weights(1.0, 0.0, 0.0)).unwrap();
    assert_eq!(m.margin.status, MarginStatus::Solved);
    let held = margin_options().device.jaw_friction.atan();
    close(
        m.margin.angle_deg.unwrap(),
        ((1.0f64 / 3.0).atan() - alpha - held).to_degrees(),
        1e-6,
        "ε_α",
    );
    let structure = face_shapes()
        .iter()
        .map(|&(l, w)| (l.min(w) / 2.0).min((l / w).atan() * (l * l + w * w).sqrt() / 2.0))
        .fold(f64::INFINITY, f64::min);
    let com = |steps: &[Step]| {
        outcome_margin(&land, steps, &margin_options().weights(0.0, 0.0, 0.01))
            .unwrap()
            .margin
            .com
            .unwrap()
    };
    close(com(&steps), structure, 1e-6, "ρ of the squeeze");
    assert!(com(&[initial(), step(StepKind::Push, alpha)]) < structure - 1e-3);
}

#[test]
fn squeeze_plans_survive_monte_carlo_inside_their_margin() {
    // Random parts planned with squeezes allowed: every plan that uses one is checked against
    // the non-linearised replay, 0.99 × margin must always succeed.
    let tol = Tolerances::default();
    let mut checked = 0;
    for seed in 0..24 {
        let (h, c) = random_part(seed);
        let land = Landscape::new(&h, c, &tol);
        let options = plan_options().squeeze(true).budget_beliefs(5_000);
        let Ok(plan) = shortest_plan(&land, &options) else {
            continue;
        };
        if plan.status != PlanStatus::Found
            || !plan.steps.iter().any(|s| s.action == StepKind::Squeeze)
        {
            continue;
        }
        assert!(plan.verified, "seed {seed}: {:?}", plan.verification);
        let m = plan_margin(&land, &plan.steps, &margin_options().draws(300)).unwrap();
        let Some(mc) = m.monte_carlo else { continue };
        assert_eq!(mc.inside_success_rate, 1.0, "seed {seed}: {mc:?}");
        checked += 1;
        if checked == 3 {
            break;
        }
    }
    assert!(checked >= 2, "only {checked} squeeze plans checked");
}

#[test]
fn box_vertex_tolerance_follows_from_its_corners() {
    // Toleranced 1 × 2 × 3 box, every resting-polygon vertex moved by up to δ in its face plane,
    // after a push turned by α = 5°. With edge L flush on a face L × W the push stays on the edge
    // while |α| + Δν + Δβ < atan(L/W): the flush edge's normal turns by at most 2δ/L (its two
    // ends moving across it) and the breakpoint corner, at r = √(L² + W²)/2 from O, by δ/r. So
    // δ ≤ (atan(L/W) − α)/(2/L + 2/√(L² + W²)); the faces stay stable while δ < W/2 (O's foot is
    // mid-edge, so an edge's line moves by at most δ). The binding state is the short edge of the
    // 1 × 3 face.
    let (h, c) = cuboid(DIMS[0], DIMS[1], DIMS[2]);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let alpha = 5f64.to_radians();
    let steps = [initial(), step(StepKind::Push, alpha)];
    let m = outcome_margin(
        &land,
        &steps,
        &margin_options().weights(0.0, 0.0, 0.0).vertex_weight(0.01),
    )
    .unwrap();
    let push = face_shapes()
        .iter()
        .map(|&(l, w)| ((l / w).atan() - alpha) / (2.0 / l + 2.0 / (l * l + w * w).sqrt()))
        .fold(f64::INFINITY, f64::min);
    let stable = face_shapes()
        .iter()
        .map(|&(l, w)| l.min(w) / 2.0)
        .fold(f64::INFINITY, f64::min);
    let expected = push.min(stable);
    close(
        expected,
        ((1.0f64 / 3.0).atan() - alpha) / (2.0 + 2.0 / 10f64.sqrt()),
        1e-12,
        "binding state",
    );
    assert_eq!(m.margin.status, MarginStatus::Solved);
    close(m.margin.vertex.unwrap(), expected, 1e-6, "δ");
    // Without the toleranced model the field is absent.
    let plain = outcome_margin(&land, &steps, &margin_options()).unwrap();
    assert_eq!(plain.margin.vertex, None);
}

#[test]
fn vertex_tolerances_survive_monte_carlo_inside_their_margin() {
    // Random parts' shortest plans with vertex displacements alone, then with every error kind:
    // 0.99 × the margin must always succeed in the non-linearised replay (displaced polygons,
    // new push functions and tip angles).
    let mut checked = 0;
    for (seed, h, c, plan) in found_plans(0..5) {
        let land = Landscape::new(&h, c, &Tolerances::default());
        for o in [
            margin_options().weights(0.0, 0.0, 0.0).vertex_weight(0.01),
            margin_options().vertex_weight(0.01),
        ] {
            let m = plan_margin(&land, &plan.steps, &o.draws(200)).unwrap();
            let Some(mc) = m.monte_carlo else { continue };
            assert!(m.margin.vertex.is_some_and(|v| v > 0.0), "seed {seed}");
            assert_eq!(mc.inside_success_rate, 1.0, "seed {seed}: {mc:?}");
            checked += 1;
        }
        if checked >= 6 {
            break;
        }
    }
    assert!(checked >= 4, "only {checked} checks");
}

#[test]
fn box_tilt_margin_follows_from_its_transitional_angles() {
    // Resting on the face normal to axis i (h = D_i/2) with an edge at distance d = D_j/2 from O,
    // θ = atan(d/h); a 10° tilt stays below every θ (the smallest is atan(0.5/1.5) = atan(1/3)),
    // so ε_θ = atan(1/3) − 10°. For the centre of mass: ∇d and ∇h are orthonormal, so
    // |∇θ| = 1/√(d² + h²) and a state allows ρ = (θ − 10°)·√(d² + h²).
    let (h, c) = cuboid(DIMS[0], DIMS[1], DIMS[2]);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let tilt = 10f64.to_radians();
    let steps = [initial(), step(StepKind::Tilt, tilt)];
    let m = outcome_margin(&land, &steps, &margin_options().weights(0.0, 1.0, 0.0)).unwrap();
    close(
        m.margin.tilt_deg.unwrap(),
        ((1.0f64 / 3.0).atan() - tilt).to_degrees(),
        1e-6,
        "ε_θ",
    );
    // Re-centred: halfway between 0 (the executed tilt stays positive) and the smallest θ.
    close(
        m.recentred.steps[1],
        (1.0f64 / 3.0).atan() / 2.0,
        1e-6,
        "re-centred tilt",
    );

    let mut expected = f64::INFINITY;
    for (i, &vertical) in DIMS.iter().enumerate() {
        for (_, &across) in DIMS.iter().enumerate().filter(|&(j, _)| j != i) {
            let (d, hh) = (across / 2.0, vertical / 2.0);
            expected = expected.min(((d / hh).atan() - tilt) * (d * d + hh * hh).sqrt());
        }
    }
    for (l, w) in face_shapes() {
        expected = expected
            .min(l.min(w) / 2.0)
            .min((l / w).atan() * (l * l + w * w).sqrt() / 2.0);
    }
    let m = outcome_margin(&land, &steps, &margin_options().weights(0.0, 0.0, 0.01)).unwrap();
    close(m.margin.com.unwrap(), expected, 1e-6, "ρ");
}

#[test]
fn cube_initial_push_has_half_a_side_and_monte_carlo_agrees() {
    // Every cube pose is the same up to its rotations: the initial push orients it. The plan
    // works while every face stays stable (the projected centre of mass inside every face):
    // ρ = ½ exactly (edge distances are linear in the centre of mass).
    let (h, c) = cuboid(1.0, 1.0, 1.0);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let m = plan_margin(
        &land,
        &[initial()],
        &margin_options().weights(0.0, 0.0, 1.0).draws(500),
    )
    .unwrap();
    assert!(m.orients);
    close(m.margin.com.unwrap(), 0.5, 1e-6, "ρ");
    let mc = m.monte_carlo.expect("a margin is checked");
    assert_eq!(mc.inside_success_rate, 1.0);
    // Outside, nothing fails: the goal is a pose *up to the cube's rotations*, so a face that
    // stops being stable only removes initial states, and every shift leaves one pose up to
    // symmetry. The conditions are sufficient, not necessary: the margin is the distance to
    // the first change of any state's outcome, here a face's stability.
    assert_eq!(mc.outside_failure_rate, 0.0, "{mc:?}");
}

#[test]
fn infeasible_plans_have_no_margin() {
    let (h, c) = cuboid(DIMS[0], DIMS[1], DIMS[2]);
    let land = Landscape::new(&h, c, &Tolerances::default());
    // An 80° tilt on a device limited to 60°: the commanded tilt already breaks a condition, and
    // re-centring cannot help because tipping every state needs more than atan(3) = 71.6°.
    let steps = [initial(), step(StepKind::Tilt, 80f64.to_radians())];
    let dir = std::env::temp_dir().join(format!("sensorless-margin-it-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o = margin_options().max_tilt(60f64.to_radians()).dump_dir(&dir);
    let m = outcome_margin(&land, &steps, &o).unwrap();
    assert_eq!(m.margin.status, MarginStatus::NoMargin);
    assert_eq!(m.recentred.margin.status, MarginStatus::NoMargin);
    assert!(m.margin.scale.is_none() && m.margin.angle_deg.is_none());
    let dumps = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(dumps, 2, "both failing problems are written");
    std::fs::remove_dir_all(&dir).unwrap();
    // A plan that does not orient the box (a lone push leaves six faces): no margin, with why.
    let m = plan_margin(
        &land,
        &[initial(), step(StepKind::Push, 0.1)],
        &margin_options(),
    )
    .unwrap();
    assert!(!m.orients);
    assert_eq!(m.margin.status, MarginStatus::NoMargin);
    assert!(m.reason.unwrap().contains("poses"));
    let json = serde_json::to_value(&m.margin).unwrap();
    assert_eq!(json["status"], "no_margin");
}

fn found_plans(seeds: std::ops::Range<u64>) -> Vec<(u64, Polyhedron, Point3<f64>, PlanResult)> {
    let tol = Tolerances::default();
    seeds
        .filter_map(|seed| {
            let (h, c) = random_part(seed);
            let land = Landscape::new(&h, c, &tol);
            let plan = shortest_plan(&land, &plan_options()).ok()?;
            (plan.status == PlanStatus::Found && plan.steps.len() > 1).then_some((
                seed,
                h.clone(),
                c,
                plan,
            ))
        })
        .collect()
}

#[test]
fn cone_and_linear_ball_forms_agree() {
    for (seed, h, c, plan) in found_plans(0..6) {
        let land = Landscape::new(&h, c, &Tolerances::default());
        let o = margin_options().draws(0);
        let a = plan_margin(&land, &plan.steps, &o).unwrap();
        let b = plan_margin(&land, &plan.steps, &o.clone().ball(BallForm::Linear)).unwrap();
        for (x, y) in [
            (&a.margin, &b.margin),
            (&a.recentred.margin, &b.recentred.margin),
        ] {
            assert_eq!(x.status, y.status, "seed {seed}");
            if let (Some(p), Some(q)) = (x.scale, y.scale) {
                close(p, q, 1e-6 * p.max(1.0), &format!("seed {seed} scale"));
            }
        }
        // Re-centring never loses margin.
        if let (Some(f), Some(r)) = (a.margin.scale, a.recentred.margin.scale) {
            assert!(r >= f - 1e-7, "seed {seed}: re-centred {r} < fixed {f}");
        }
    }
}

/// Largest r ≤ `hi` such that the plan succeeds with the draw `make(r)`, by a scan then bisection.
fn failure_radius(ok: impl Fn(f64) -> bool, hi: f64) -> f64 {
    let n = 12;
    let mut good = 0.0;
    for k in 1..=n {
        let r = hi * k as f64 / n as f64;
        if !ok(r) {
            let mut bad = r;
            for _ in 0..24 {
                let mid = 0.5 * (good + bad);
                if ok(mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            return good;
        }
        good = r;
    }
    hi
}

fn goal(
    land: &Landscape,
    plan: &PlanResult,
) -> (sensorless::hull::FaceId, sensorless::hull::VertexId) {
    let f = plan.final_state.unwrap();
    (f.face, land.faces[f.face.0].edge_vertices(f.edge)[0])
}

#[test]
fn lp_matches_brute_force_on_random_polyhedra() {
    let tol = Tolerances::default();
    let mut compared = 0;
    let (mut tight, mut com_compared) = (0, 0);
    for (seed, h, c, plan) in found_plans(0..10) {
        let land = Landscape::new(&h, c, &tol);
        let group = symmetry_of(&land);
        let g = goal(&land, &plan);
        let steps = &plan.steps;
        let n = steps.len();
        let pushes: Vec<usize> = (0..n)
            .filter(|&i| steps[i].action == StepKind::Push)
            .collect();
        let tilts: Vec<usize> = (0..n)
            .filter(|&i| steps[i].action == StepKind::Tilt)
            .collect();
        // Jaw and tilt errors enter the mechanics linearly (breakpoints and transitional angles
        // do not depend on them), but for the jaw a landing released on a vertex leaves, which
        // turns with the tilt: the LP is exact to first order, and the brute force is the worst
        // over every sign pattern of ±ε per step.
        let m = plan_margin(
            &land,
            steps,
            &margin_options().weights(1.0, 1.0, 0.0).draws(0),
        )
        .unwrap();
        let Some(t) = m
            .margin
            .scale
            .filter(|_| m.margin.status == MarginStatus::Solved)
        else {
            continue;
        };
        // Each condition involves one push's error and at most one tilt's (the tilt that left
        // the jaw it pushes from): the four patterns "push signs alternating (two phases) × tilt
        // signs all + / all −" and twelve seeded random ones realise the worst cases. The brute force is the smallest failure radius over them.
        let k = pushes.len() + tilts.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut patterns: Vec<Vec<f64>> = Vec::new();
        for phase in [0, 1] {
            for tilt_sign in [1.0, -1.0] {
                patterns.push(
                    (0..k)
                        .map(|b| {
                            if b < pushes.len() {
                                if (b + phase) % 2 == 0 {
                                    1.0
                                } else {
                                    -1.0
                                }
                            } else {
                                tilt_sign
                            }
                        })
                        .collect(),
                );
            }
        }
        for _ in 0..12 {
            patterns.push(
                (0..k)
                    .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
                    .collect(),
            );
        }
        if t > 0.0 {
            let mut worst = f64::INFINITY;
            for signs in &patterns {
                let ok = |r: f64| {
                    let mut d = Draw {
                        jaw: vec![0.0; n],
                        tilt: vec![0.0; n],
                        com: Vector3::zeros(),
                        vertex_seed: None,
                        vertex: 0.0,
                    };
                    for (b, &i) in pushes.iter().chain(&tilts).enumerate() {
                        if steps[i].action == StepKind::Push {
                            d.jaw[i] = signs[b] * r;
                        } else {
                            d.tilt[i] = signs[b] * r;
                        }
                    }
                    succeeds(&land, steps, g, &group, &d, &device())
                };
                worst = worst.min(failure_radius(ok, 2.0 * t));
            }
            println!(
                "seed {seed}: LP angle margin {t:.7} rad, brute force over {} sign patterns {worst:.7}",
                patterns.len()
            );
            // Exact up to the tie band (Tolerances::angle = 1e-7 rad) and the bisection, but for a
            // landing released on a vertex, whose jaw turns with the tilt non-linearly (the LP
            // takes its first-order term): 0.1 % there.
            close(
                t,
                worst,
                1e-6 + 1e-3 * t,
                &format!("seed {seed}: angle-error margin"),
            );
            compared += 1;
        }
        // Centre of mass only: the brute force bisects the failure radius along 120 directions
        // (a Fibonacci sphere; spacing ≈ 0.32 rad, so it over-estimates by ≲ 1 − cos 0.16 ≈ 1.3%).
        let m = plan_margin(
            &land,
            steps,
            &margin_options().weights(0.0, 0.0, 0.01).draws(0),
        )
        .unwrap();
        let Some(rho) = m
            .margin
            .com
            .filter(|_| m.margin.status == MarginStatus::Solved)
        else {
            continue;
        };
        let dirs = 120;
        let golden = PI * (3.0 - 5f64.sqrt());
        let mut brute = f64::INFINITY;
        for i in 0..dirs {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / dirs as f64;
            let s = (1.0 - z * z).sqrt();
            let u = Vector3::new(
                s * (golden * i as f64).cos(),
                s * (golden * i as f64).sin(),
                z,
            );
            let ok = |r: f64| {
                let d = Draw {
                    jaw: vec![0.0; n],
                    tilt: vec![0.0; n],
                    com: u * r,
                    vertex_seed: None,
                    vertex: 0.0,
                };
                succeeds(&land, steps, g, &group, &d, &device())
            };
            brute = brute.min(failure_radius(ok, 3.0 * rho.max(1e-3 * h.diagonal)));
        }
        // Within linearisation error: the angles are atan-curves of the shift, accurate to O(ρ²).
        let rel = (rho - brute).abs() / brute;
        println!(
            "seed {seed}: LP ρ = {rho:.5}, brute force {brute:.5} (rel {rel:.3}), diagonal {:.1}",
            h.diagonal
        );
        // Safety: the linearised margin never promises more than the real model gives (up to the
        // O(ρ²) linearisation error). Tightness: the LP's conditions are sufficient, not
        // necessary (e.g. "every unstable face stays unstable"), so on some parts it is
        // conservative; it must be tight on most of them.
        assert!(
            rho <= brute * 1.15,
            "seed {seed}: LP ρ {rho} exceeds brute force {brute}"
        );
        if rel < 0.15 {
            tight += 1;
        }
        com_compared += 1;
        compared += 1;
    }
    assert!(compared >= 4, "only {compared} comparisons");
    assert!(
        2 * tight >= com_compared,
        "LP within 15 % of brute force on only {tight} of {com_compared} parts"
    );
}

#[test]
fn monte_carlo_inside_succeeds_and_outside_fails() {
    let tol = Tolerances::default();
    let mut outside_failing = 0;
    let mut checked = 0;
    for (seed, h, c, plan) in found_plans(0..5) {
        let land = Landscape::new(&h, c, &tol);
        let m: Margin = plan_margin(&land, &plan.steps, &margin_options().draws(500)).unwrap();
        let Some(mc) = m.monte_carlo.clone() else {
            continue;
        };
        println!(
            "seed {seed}: {} steps, ε_α {:.3}°, ε_θ {:.3}°, ρ {:.4}, re-centred scale {:?}: inside {:.3}, outside {:.3}",
            plan.steps.len(),
            m.margin.angle_deg.unwrap(),
            m.margin.tilt_deg.unwrap(),
            m.margin.com.unwrap(),
            m.recentred.margin.scale,
            mc.inside_success_rate,
            mc.outside_failure_rate
        );
        assert_eq!(
            mc.inside_success_rate, 1.0,
            "seed {seed}: {mc:?} binding {:?}",
            m.margin.binding
        );
        checked += 1;
        if mc.outside_failure_rate > 0.0 {
            outside_failing += 1;
        }
        // Deterministic: the same seed gives the same rates.
        let again = plan_margin(&land, &plan.steps, &margin_options().draws(500)).unwrap();
        assert_eq!(again.monte_carlo, m.monte_carlo);
    }
    assert!(checked >= 3, "only {checked} plans checked");
    assert!(
        2 * outside_failing > checked,
        "{outside_failing} of {checked} fail at 1.2×"
    );
}

#[test]
fn serialised_margin_has_the_documented_fields() {
    let (h, c) = cuboid(1.0, 1.0, 1.0);
    let land = Landscape::new(&h, c, &Tolerances::default());
    let m = plan_margin(&land, &[initial()], &margin_options().units("mm").draws(10)).unwrap();
    let v = serde_json::to_value(&m).unwrap();
    for k in [
        "angle_deg",
        "tilt_deg",
        "com",
        "com_units",
        "scale",
        "status",
        "recentred",
        "monte_carlo",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["com_units"], "mm");
    for k in ["angle_deg", "tilt_deg", "com", "scale", "status", "steps"] {
        assert!(v["recentred"].get(k).is_some(), "recentred misses {k}");
    }
    for k in ["inside_success_rate", "outside_failure_rate", "draws"] {
        assert!(v["monte_carlo"].get(k).is_some(), "monte_carlo misses {k}");
    }
    let _ = TAU;
}

/// Under the default jaw (0.02 diagonals high), where its footprint reaches beyond a face the
/// footprint's breakpoints bound the pushes: the margin's push conditions are theirs, so every
/// push of an execution inside the margin ends as the nominal one does. random_007 has a plan
/// there on a table without friction, with pushes on faces whose footprint reaches beyond them
/// (random_002 had one too until the jaw's friction held some of its facets, stop 35: within the
/// search budget it has none now). (Tilts are not asserted here: on random_007 a centre of mass within the margin
/// changes a rolling tilt's route, which the linearisation does not see: the module's stated
/// limitation, which the Monte Carlo rate reports.)
#[test]
fn footprint_margins_hold_for_every_push_inside_them() {
    let device = Device::default().table_friction(0.0);
    let mut pushes = 0;
    for name in ["random_007"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("datasets/bundled/{name}.obj"));
        let part = Part::load(&path, &PartOptions::default()).unwrap();
        let land = part.landscape();
        let footprints = land
            .faces
            .iter()
            .filter(|f| Footprint::of(&land, f.face, &device).is_some())
            .count();
        assert!(footprints > 0, "{name}");
        let plan = shortest_plan(&land, &PlanOptions::default().device(device)).unwrap();
        assert_eq!(plan.status, PlanStatus::Found, "{name}");
        let m: Margin =
            plan_margin(&land, &plan.steps, &MarginOptions::default().device(device)).unwrap();
        let eps = ErrorSize {
            alpha: m.margin.angle_deg.unwrap().to_radians(),
            theta: m.margin.tilt_deg.unwrap().to_radians(),
            com: m.margin.com.unwrap(),
            vertex: 0.0,
        };
        let command = |i: usize, error: f64| {
            let s = &plan.steps[i];
            match s.action {
                StepKind::Push => Command::Push(s.angle + error),
                StepKind::Tilt => Command::Tilt(s.angle + error),
                StepKind::Squeeze => Command::Squeeze(s.angle + error),
            }
        };
        let mut nominal = Replay::new(&land, &device);
        let starts = nominal.initial_poses().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for d in draws(&plan.steps, &eps, 0.99, 200, &mut rng) {
            let executed = land.with_com(land.com + d.com).as_executed();
            let mut replay = Replay::new(&executed, &device);
            for &start in &starts {
                let (mut p, mut q) = (start, start);
                for i in 1..plan.steps.len() {
                    let error = d.jaw[i] + d.tilt[i];
                    let (ra, rb) = (
                        nominal.step(p, command(i, 0.0)),
                        replay.step(q, command(i, error)),
                    );
                    let (Ok(a), Ok(b)) = (&ra, &rb) else {
                        assert!(
                            plan.steps[i].action != StepKind::Push,
                            "{name}: step {i} from {q:?}: {ra:?} {rb:?}"
                        );
                        break;
                    };
                    let (a, b) = (*a, *b);
                    if plan.steps[i].action == StepKind::Push {
                        assert_eq!(
                            (a.face, a.edge),
                            (b.face, b.edge),
                            "{name}: step {i} of {d:?}"
                        );
                        pushes += 1;
                    } else if (a.face, a.edge) != (b.face, b.edge) {
                        break;
                    }
                    (p, q) = (a, b);
                }
            }
        }
    }
    assert!(pushes > 1000, "{pushes}");
}

#[test]
fn full_monte_carlo_on_one_plan() {
    // The CLI's default: 10 000 draws per factor (timed in the report; a few seconds).
    let (seed, h, c, plan) = found_plans(7..8).pop().expect("seed 7 has a plan");
    let land = Landscape::new(&h, c, &Tolerances::default());
    let start = std::time::Instant::now();
    let m = plan_margin(&land, &plan.steps, &margin_options()).unwrap();
    let mc = m.monte_carlo.expect("checked");
    println!(
        "seed {seed}: 2 × {} draws in {:?}: {mc:?}",
        mc.draws,
        start.elapsed()
    );
    assert_eq!(mc.draws, 10_000);
    assert_eq!(mc.inside_success_rate, 1.0);
    assert!(mc.outside_failure_rate > 0.0);
}

#[test]
fn lazy_monte_carlo_replay_equals_the_planner_verification() {
    // The lazy replay of a draw must give the answer of building the perturbed part's whole plan
    // model and running the planner's verification, on draws inside and well outside the margin
    // (so that both answers occur).
    let tol = Tolerances::default();
    let (mut agree, mut failing) = (0, 0);
    // Plans with squeezes too, and draws with vertex displacements: both paths must handle them.
    let squeeze_plans = (0..12u64).filter_map(|seed| {
        let (h, c) = random_part(seed);
        let land = Landscape::new(&h, c, &tol);
        let o = plan_options().squeeze(true).budget_beliefs(5_000);
        let plan = shortest_plan(&land, &o).ok()?;
        (plan.status == PlanStatus::Found
            && plan.steps.iter().any(|s| s.action == StepKind::Squeeze))
        .then_some((seed, h.clone(), c, plan))
    });
    for (seed, h, c, plan) in found_plans(0..8).into_iter().chain(squeeze_plans.take(3)) {
        let land = Landscape::new(&h, c, &tol);
        let group = symmetry_of(&land);
        let g = goal(&land, &plan);
        let eps = ErrorSize {
            alpha: 2f64.to_radians(),
            theta: 2f64.to_radians(),
            com: 0.02 * h.diagonal,
            vertex: 0.005 * h.diagonal,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for factor in [0.25, 1.0, 4.0] {
            for d in draws(&plan.steps, &eps, factor, 40, &mut rng) {
                let lazy = succeeds(&land, &plan.steps, g, &group, &d, &device());
                let full = succeeds_by_verification(&land, &plan.steps, g, &group, &d, &device());
                assert_eq!(lazy, full, "seed {seed} factor {factor}: {d:?}");
                agree += 1;
                failing += usize::from(!full);
            }
        }
    }
    assert!(
        agree >= 300 && failing > 0,
        "{agree} draws, {failing} failing"
    );
}

/// Each error kind's margin alone bounds the joint one from above, and a plan survives errors of
/// one kind alone drawn on the boundary of 0.9 × that kind's own margin (the linearised
/// conditions are first order, so a margin far above the joint one is checked well inside).
#[test]
fn separate_margins_bound_the_joint_one_and_hold_alone() {
    let mut checked = 0;
    for (seed, h, c, plan) in found_plans(0..5) {
        let land = Landscape::new(&h, c, &Tolerances::default());
        let group = symmetry_of(&land);
        let m = plan_margin(&land, &plan.steps, &margin_options().draws(0)).unwrap();
        let Some(sep) = m.separate else { continue };
        let joint = &m.margin;
        for (alone, together, what) in [
            (sep.jaw_deg, joint.angle_deg, "jaw"),
            (sep.tilt_deg, joint.tilt_deg, "tilt"),
            (sep.com, joint.com, "com"),
        ] {
            if let (Some(a), Some(j)) = (alone, together) {
                assert!(a >= j - 1e-9, "seed {seed}: {what} alone {a} < joint {j}");
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = goal(&land, &plan);
        for (eps, what) in [
            (
                ErrorSize {
                    alpha: 0.9 * sep.jaw_deg.unwrap_or(0.0).min(20.0).to_radians(),
                    theta: 0.0,
                    com: 0.0,
                    vertex: 0.0,
                },
                "jaw",
            ),
            (
                ErrorSize {
                    alpha: 0.0,
                    theta: 0.9 * sep.tilt_deg.unwrap_or(0.0).min(20.0).to_radians(),
                    com: 0.0,
                    vertex: 0.0,
                },
                "tilt",
            ),
        ] {
            let fails = draws(&plan.steps, &eps, 1.0, 50, &mut rng)
                .iter()
                .filter(|d| !succeeds(&land, &plan.steps, g, &group, d, &device()))
                .count();
            // First order: a few draws may fail where the conditions curve; most must hold.
            assert!(
                fails <= 5,
                "seed {seed}: {fails} of 50 draws fail within 0.9 × the {what} margin alone"
            );
            checked += 1;
        }
    }
    assert!(checked >= 2);
}

/// `margin` (the document of `sensorless margin` and of the Python `margin`) gives the margins
/// `plan` gives for the same plan, whether it plans itself or is handed the plan's steps, and a
/// plan that does not orient the part has no margin and says why.
#[test]
fn the_margin_document_equals_the_plans_margin() {
    use sensorless::analysis::{margin_report, plan_report, PlanMargin, PlanReportOptions};
    use sensorless::part::{Part, PartOptions};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/bundled/box_1x2x3.obj");
    let part = Part::load(&path, &PartOptions::default()).expect("bundled part");
    let options = PlanOptions::default();
    let report = PlanReportOptions {
        margin: Some(MarginOptions::default()),
        ..Default::default()
    };
    let planned = plan_report(&part, &options, &report).expect("plan");
    let Some(PlanMargin::Computed(want)) = &planned.doc.margin else {
        panic!("the box's plan has margins")
    };
    let shortest = margin_report(&part, &options, None, &MarginOptions::default()).expect("margin");
    assert_eq!(shortest.plan_source, "shortest");
    assert_eq!(shortest.steps, planned.doc.result.steps);
    assert_eq!(&shortest.margin, want.as_ref());
    let steps = planned.doc.result.steps.clone();
    let given = margin_report(
        &part,
        &options,
        Some((steps.clone(), "mine".into())),
        &MarginOptions::default(),
    )
    .expect("margin");
    assert_eq!(given.plan_source, "mine");
    assert_eq!(&given.margin, want.as_ref());
    // The initial push alone leaves the box on any of its faces: no margin, and the reason.
    let alone = margin_report(
        &part,
        &options,
        Some((steps[..1].to_vec(), "push".into())),
        &MarginOptions::default(),
    )
    .expect("margin");
    assert!(!alone.margin.orients);
    assert!(alone.margin.reason.is_some());
    assert_eq!(alone.margin.margin.angle_deg, None);
}

/// Every margin the analysis reports for a part of the bundled library (`datasets/`) holds under
/// its own Monte Carlo check: every draw of errors at 0.99 × the margin, on its boundary, ends in
/// the plan's pose. (The linearisation is first order; where it left a condition out, as a stable
/// landing face turning shallow or the pass's tangent understating a shallow face's, this
/// fails: it did for `stone`, 95.5 % of its draws, before its shallow face's pass was bounded.)
#[test]
fn every_bundled_margin_holds_under_its_monte_carlo_check() {
    use sensorless::analysis::{analyze_with, AnalyzeOptions, PlanMargin};
    use sensorless::batch::discover;
    use sensorless::part::{Part, PartOptions};
    let parts =
        discover(&[std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets")]).unwrap();
    let options = AnalyzeOptions {
        stability_copies: 0,
        ..AnalyzeOptions::default()
    };
    let (mut checked, mut failed) = (0, Vec::new());
    for path in &parts {
        let Ok(part) = Part::load(path, &PartOptions::default()) else {
            continue;
        };
        let analysis = analyze_with(&part, &options);
        let Some(PlanMargin::Computed(m)) = analysis.plan.and_then(|p| p.margin) else {
            continue;
        };
        let Some(mc) = &m.monte_carlo else { continue };
        checked += 1;
        if mc.inside_success_rate < 1.0 {
            failed.push(format!(
                "{}: {:.3} bound by {:?}",
                path.display(),
                mc.inside_success_rate,
                m.margin.binding
            ));
        }
    }
    assert!(checked >= 20, "only {checked} margins checked");
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn the_binding_constraint_names_its_step_as_the_plan_lists_it_from_1() {
    // The human plan numbers its steps from 1 (the initial push is step 1): the label of the
    // binding row names a step of the kind it says, in that numbering.
    for name in ["box_1x2x3", "triangular_prism", "l_bracket"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("datasets/bundled/{name}.obj"));
        let part = Part::load(&path, &PartOptions::default()).unwrap();
        let land = part.landscape();
        let plan = shortest_plan(&land, &PlanOptions::default()).unwrap();
        assert_eq!(plan.status, PlanStatus::Found, "{name}");
        let m = plan_margin(&land, &plan.steps, &MarginOptions::default().draws(100)).unwrap();
        let binding = m
            .margin
            .binding
            .clone()
            .expect("a solved margin names its binding row");
        let rest = binding.strip_prefix("step ").expect(&binding);
        let (n, rest) = rest.split_once(' ').unwrap();
        let n: usize = n.parse().unwrap();
        let kind = match rest.split(')').next().unwrap() {
            "(push" => StepKind::Push,
            "(tilt" => StepKind::Tilt,
            "(squeeze" => StepKind::Squeeze,
            other => panic!("{name}: {other}"),
        };
        assert!(n >= 1, "{name}: {binding}");
        assert_eq!(plan.steps[n - 1].action, kind, "{name}: {binding}");
    }
}
