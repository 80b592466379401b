//! Robustness margins: linearised conditions + the two Clarabel solves per plan (fixed and
//! re-centred angles), on a box and seeded random convex polyhedra with their shortest plans.
//! The Monte Carlo check is timed separately (100 draws per factor; the CLI default is 10 000).
//!
//! Run with `cargo bench -p sensorless-benches --bench margin`; criterion prints the median of
//! each part.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Point3;
use sensorless::hull::{convex_hull, Polyhedron};
use sensorless::margin::{
    conditions, plan_margin, solve, trace, AngleMode, BallForm, MarginOptions, Weights,
};
use sensorless::plan::{shortest_plan, PlanOptions, PlanStatus, Step};
use sensorless::pose::Landscape;
use sensorless::shapes::random_convex;
use sensorless::Tolerances;

fn parts() -> Vec<(String, Polyhedron, Point3<f64>)> {
    let tol = Tolerances::default();
    let mut out = Vec::new();
    let mut p = Vec::new();
    for x in [0.0, 1.0] {
        for y in [0.0, 2.0] {
            for z in [0.0, 3.0] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    out.push((
        "box_1x2x3".to_string(),
        convex_hull(&p, &tol).unwrap(),
        Point3::new(0.5, 1.0, 1.5),
    ));
    for seed in [1u64, 4, 7] {
        let s = random_convex(seed, 12).unwrap();
        let c = s.known.center_of_mass;
        out.push((
            format!("random_{seed}"),
            convex_hull(&s.vertices, &tol).unwrap(),
            Point3::new(c[0], c[1], c[2]),
        ));
    }
    out
}

fn plan_of(land: &Landscape) -> Option<Vec<Step>> {
    let plan = shortest_plan(land, &PlanOptions::default()).ok()?;
    (plan.status == PlanStatus::Found && plan.steps.len() > 1).then_some(plan.steps)
}

fn bench(c: &mut Criterion) {
    let tol = Tolerances::default();
    let options = MarginOptions::default().draws(0);
    let mut g = c.benchmark_group("margin");
    for (name, hull, com) in parts() {
        let land = Landscape::new(&hull, com, &tol);
        let Some(steps) = plan_of(&land) else {
            continue;
        };
        let w = Weights {
            alpha: options.weight_alpha,
            theta: options.weight_theta,
            com: options.weight_com * hull.diagonal,
            vertex: options.weight_vertex * hull.diagonal,
        };
        // Conditions from the replay, then both conic solves: the cost of the margin itself.
        let tr = trace(&land, &steps, &options.device).unwrap();
        g.bench_with_input(
            BenchmarkId::new("lp_build_and_solve", &name),
            &steps,
            |b, steps| {
                b.iter(|| {
                    let rows = conditions(&land, &tr, steps, &options);
                    for mode in [AngleMode::Fixed, AngleMode::Free] {
                        black_box(
                            solve(
                                steps.len() - 1,
                                &rows,
                                &w,
                                mode,
                                options.ball,
                                &options.solver,
                                None,
                            )
                            .unwrap(),
                        );
                    }
                })
            },
        );
        // The two parts separately: linearisation, and Clarabel alone.
        let rows = conditions(&land, &tr, &steps, &options);
        g.bench_with_input(BenchmarkId::new("conditions", &name), &steps, |b, steps| {
            b.iter(|| black_box(conditions(&land, &tr, steps, &options)))
        });
        // The ball as one second-order cone per row (the cross-check form), and as its linear
        // bound (the default: a pure LP, the same answer).
        for (label, form) in [
            ("solve_both_cone_ball", BallForm::SecondOrderCone),
            ("solve_both_linear_ball", BallForm::Linear),
        ] {
            g.bench_with_input(BenchmarkId::new(label, &name), &rows, |b, rows| {
                b.iter(|| {
                    for mode in [AngleMode::Fixed, AngleMode::Free] {
                        let n = steps.len() - 1;
                        let s = solve(n, rows, &w, mode, form, &options.solver, None);
                        black_box(s.unwrap());
                    }
                })
            });
        }
        // Everything plan_margin does without Monte Carlo (replay through the planner's model
        // included).
        g.bench_with_input(
            BenchmarkId::new("plan_margin", &name),
            &steps,
            |b, steps| b.iter(|| black_box(plan_margin(&land, steps, &options).unwrap())),
        );
    }
    g.finish();
    let mut mc = c.benchmark_group("margin_monte_carlo_100");
    mc.sample_size(10);
    for (name, hull, com) in parts().into_iter().take(2) {
        let land = Landscape::new(&hull, com, &tol);
        let Some(steps) = plan_of(&land) else {
            continue;
        };
        let o = MarginOptions::default().draws(100);
        mc.bench_with_input(
            BenchmarkId::new("plan_margin", &name),
            &steps,
            |b, steps| b.iter(|| black_box(plan_margin(&land, steps, &o).unwrap())),
        );
    }
    mc.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
