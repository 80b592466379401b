//! Integration tests of `sensorless::planar`: closed forms, the paper's §III on its hexahedron,
//! f_r against the paper's five cases, the Lemma against simulation, Goldberg's planners against
//! brute force.

use nalgebra::{Point2, Point3, Vector3};
use proptest::prelude::*;
use sensorless::hull::convex_hull;
use sensorless::planar::*;
use sensorless::pose::{resting_faces, RestingFace, Stability};
use sensorless::Tolerances;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

fn pts(v: &[(f64, f64)]) -> Vec<Point2<f64>> {
    v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
}

fn regular(n: usize, r: f64, phase: f64) -> Vec<Point2<f64>> {
    (0..n)
        .map(|k| {
            let a = phase + TAU * k as f64 / n as f64;
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn close(a: f64, b: f64, eps: f64) -> bool {
    (a - b).abs() <= eps
}

fn ang_close(a: f64, b: f64, eps: f64) -> bool {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d) <= eps
}

// ---------------------------------------------------------------- closed forms

#[test]
fn regular_polygon_push_function_by_hand() {
    // Regular n-gon about its centre: every edge stable, basins of width 2π/n centred on the
    // flush jaw angle, breakpoints at the vertex directions + π; φ_c = φ_a = π/2 − π/n.
    let tol = Tolerances::default();
    for n in 3..=9 {
        let p = regular(n, 1.0, 0.3);
        let pf = push_function(&p, &tol).unwrap();
        assert_eq!(pf.stable_edges, (0..n).collect::<Vec<_>>());
        for k in 0..n {
            let b = pf.basin_of(k).unwrap();
            assert!(close(b[1] - b[0], TAU / n as f64, 1e-12));
            let flush = pf.flush_jaw_angle(k);
            // Edge k's outward normal is the direction of its midpoint: phase + (k + ½)·2π/n.
            assert!(ang_close(
                flush,
                0.3 + TAU * (k as f64 + 0.5) / n as f64 + PI,
                1e-12
            ));
            assert!(ang_close(0.5 * (b[0] + b[1]), flush, 1e-12));
        }
        let phi = phi_angles(&p);
        for j in 0..n {
            assert!(close(phi.phi_c[j], FRAC_PI_2 - PI / n as f64, 1e-12));
            assert!(close(phi.phi_a[j], FRAC_PI_2 - PI / n as f64, 1e-12));
        }
        assert!(!phi.min_phi_c(&tol).unique);
    }
}

#[test]
fn scalene_triangle_at_centroid_by_hand() {
    // Right triangle (0,0), (4,0), (0,3) about its centroid (4/3, 1). Every edge's foot of the
    // perpendicular from the centroid lies inside (acute angles at both ends of each side seen from
    // the centroid), so 3 stable edges; the breakpoints are the vertex directions (+π).
    let c = (4.0 / 3.0, 1.0);
    let p = pts(&[(0.0 - c.0, 0.0 - c.1), (4.0 - c.0, -c.1), (-c.0, 3.0 - c.1)]);
    let tol = Tolerances::default();
    let pf = push_function(&p, &tol).unwrap();
    assert_eq!(pf.stable_edges, vec![0, 1, 2]);
    // The breakpoint between edges 0 (bottom) and 1 (hypotenuse) is vertex 1 = (4, 0).
    let bp = pf.breakpoints.iter().find(|b| b.before == 0).unwrap();
    assert_eq!(bp.vertex, 1);
    assert!(ang_close(
        bp.jaw_angle,
        (-1.0f64).atan2(4.0 - c.0) + PI,
        1e-12
    ));
    // φ_c at vertex 0 (the right angle): angle between (c) and the x axis = atan(1/(4/3)).
    let phi = phi_angles(&p);
    assert!(close(phi.phi_c[0], (1.0f64 / (4.0 / 3.0)).atan(), 1e-12));
    assert!(close(phi.phi_a[0], ((4.0 / 3.0) / 1.0f64).atan(), 1e-12));
    // Edge 0 stays for α ∈ (−(π/2 − φ_c0), π/2 − φ_a1).
    let s = pf.stay_interval(0).unwrap();
    assert!(close(s[0], -(FRAC_PI_2 - phi.phi_c[0]), 1e-12));
    assert!(close(s[1], FRAC_PI_2 - phi.phi_a[1], 1e-12));
}

#[test]
fn isosceles_triangle_with_off_centre_com_has_an_unstable_edge() {
    // Flat isosceles triangle (−5, 0), (5, 0), (0, 1) with O at (3, 0.2): the foot of the
    // perpendicular from O on the left side (0,1)→(−5,0) lies beyond (0, 1): t < 0, unstable.
    // t = (O − a)·d/|d|² with a = (0,1), d = (−5,−1): ((3)(−5) + (−0.8)(−1))/26 < 0. The right
    // side: a = (5,0), d = (−5,1), t = (10 + 0.2)/26 ∈ (0,1), stable; the base: foot x = 3, stable.
    let o = (3.0, 0.2);
    let p = pts(&[(-5.0 - o.0, -o.1), (5.0 - o.0, -o.1), (-o.0, 1.0 - o.1)]);
    let pf = push_function(&p, &Tolerances::default()).unwrap();
    assert_eq!(pf.kinds[2], EdgeKind::Unstable);
    assert_eq!(pf.stable_edges, vec![0, 1]);
    // From the unstable edge the part rolls to the stable edge that O's descent reaches.
    // With the foot before the edge's start vertex the radius function increases through ν_2, so
    // the contact normal descends clockwise: onto edge 1, the clockwise neighbour.
    assert_eq!(relative_transfer(&pf, 2, 0.0), PushOutcome::Edge(1));
}

// ---------------------------------------------------------------- f_r vs the paper's cases

/// The paper's five cases of Eq. (1) for edge j with α: Some(Δ) with the predicted index shift
/// (0, +1, −1), Some(±2) for "|l| > 1" (any farther jump in that sense), None on a boundary.
fn paper_case(phi: &PhiAngles, j: usize, alpha: f64) -> Option<i64> {
    let m = phi.phi_c.len();
    let c = |k: usize| phi.phi_c[k % m];
    let a = |k: usize| phi.phi_a[k % m];
    let up1 = FRAC_PI_2 - a(j + 1);
    let up2 = 1.5 * PI - a(j + 1) - c(j + 1) - a(j + 2);
    let dn1 = -(FRAC_PI_2 - c(j));
    let dn2 = -(1.5 * PI - c(j) - a(j) - c(j + m - 1));
    if dn1 < alpha && alpha < up1 {
        Some(0)
    } else if up1 < alpha && alpha < up2 {
        Some(1)
    } else if dn2 < alpha && alpha < dn1 {
        Some(-1)
    } else if alpha > up2 {
        Some(2)
    } else if alpha < dn2 {
        Some(-2)
    } else {
        None
    }
}

fn random_convex(seed: &[f64], n: usize) -> Vec<Point2<f64>> {
    // Regular-ish: n sorted angles with jitter and radii in [0.6, 1.4], hull taken implicitly by
    // rejecting non-convex results in the caller.
    let mut angles: Vec<f64> = (0..n)
        .map(|k| TAU * (k as f64 + 0.8 * (seed[k] - 0.5)) / n as f64)
        .collect();
    angles.sort_by(f64::total_cmp);
    angles
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            let r = 0.6 + 0.8 * seed[n + k];
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn arb_polygon() -> impl Strategy<Value = Vec<Point2<f64>>> {
    (3usize..9).prop_flat_map(|n| {
        prop::collection::vec(0.0f64..1.0, 2 * n + 2).prop_filter_map("convex", move |s| {
            let mut p = random_convex(&s, n);
            // Shift O off the centre.
            let (dx, dy) = (0.3 * (s[2 * n] - 0.5), 0.3 * (s[2 * n + 1] - 0.5));
            for q in &mut p {
                q.x -= dx;
                q.y -= dy;
            }
            push_function(&p, &Tolerances::default())
                .ok()
                .filter(|pf| pf.kinds.iter().all(|k| *k != EdgeKind::Marginal))
                .map(|_| p)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn f_r_agrees_with_the_papers_five_cases(p in arb_polygon(), t in 0.0f64..1.0) {
        let tol = Tolerances::default();
        let pf = push_function(&p, &tol).unwrap();
        let phi = phi_angles(&p);
        let m = p.len();
        let alpha = -PI + TAU * t;
        for j in 0..m {
            // The paper's cases assume edges j−2..j+2 are stable (the bounds of cases d and e are
            // the breakpoints at v_{j+2} and v_{j−1}, which exist only then).
            let all = [j + 2 * m - 2, j + m - 1, j, j + 1, j + 2].iter().all(|&k| pf.kinds[k % m] == EdgeKind::Stable);
            if !all { continue; }
            let Some(case) = paper_case(&phi, j, alpha) else { continue };
            let PushOutcome::Edge(e) = relative_transfer(&pf, j, alpha) else { continue };
            let shift = ((e + m - j) % m) as i64;
            match case {
                0 => prop_assert_eq!(e, j),
                1 => prop_assert_eq!(e, (j + 1) % m),
                -1 => prop_assert_eq!(e, (j + m - 1) % m),
                // "l+ > 1": two or more edges counter-clockwise, which on a cycle may be any edge
                // but j and j+1 (e.g. l = 3 ≡ −1 on a quadrilateral); "l− < −1" likewise.
                2 => prop_assert!(shift != 0 && shift != 1, "case 2 gave edge {} from {}", e, j),
                _ => prop_assert!(shift != 0 && shift != m as i64 - 1, "case -2 gave edge {} from {}", e, j),
            }
        }
    }

    #[test]
    fn push_outcome_is_a_local_minimum_of_the_radius_function(p in arb_polygon(), t in 0.0f64..1.0) {
        // Independent check: descend the radius function numerically from the contact normal.
        let tol = Tolerances::default();
        let pf = push_function(&p, &tol).unwrap();
        let psi = TAU * t;
        let h = |th: f64| p.iter().map(|q| q.x * th.cos() + q.y * th.sin()).fold(f64::MIN, f64::max);
        let mut th = psi + PI;
        let step = 1e-4;
        let mut guard = 0;
        loop {
            let (l, c, r) = (h(th - step), h(th), h(th + step));
            if l < c && l <= r { th -= step } else if r < c { th += step } else { break }
            guard += 1;
            prop_assert!(guard < 200_000);
        }
        if let PushOutcome::Edge(e) = pf.outcome(psi) {
            // Stop within a step of the flush contact normal of edge e (unless started within a
            // step of a breakpoint, where the discrete descent may go either way).
            let near_bp = pf.breakpoints.iter().any(|b| ang_close(b.jaw_angle, psi, 2.0 * step));
            if !near_bp {
                prop_assert!(ang_close(th, pf.normals[e], 2.0 * step), "edge {} normal {} vs {}", e, pf.normals[e], th);
            }
        }
    }
}

// ---------------------------------------------------------------- the paper's hexahedron

mod common;
use common::{hexahedron_points, FACES, TABLE_II, VERTEX_LABELS as LABELS};

struct Hexa {
    faces: Vec<RestingFace>,
    /// label of hull vertex id
    vlabel: Vec<String>,
    /// S-name of hull face id
    flabel: Vec<String>,
}

fn hexahedron(com: Point3<f64>) -> Hexa {
    let tol = Tolerances::default();
    let p = hexahedron_points();
    assert_eq!(p.len(), 8);
    let hull = convex_hull(&p, &tol).unwrap();
    assert_eq!(hull.faces.len(), 6);
    let vlabel = hull
        .vertices
        .iter()
        .map(|v| {
            let i = p.iter().position(|q| (q - v).norm() < 1e-9).unwrap();
            LABELS[i].to_string()
        })
        .collect();
    let flabel = hull
        .faces
        .iter()
        .map(|f| {
            FACES
                .iter()
                .find(|(_, n)| f.normal.dot(&Vector3::from(*n)) > 0.9999)
                .unwrap()
                .0
                .to_string()
        })
        .collect();
    let faces = resting_faces(
        &hull,
        &com,
        &sensorless::pose::StabilityBand::numerical(&hull, &tol),
    );
    assert!(faces.iter().all(|f| f.stability == Stability::Stable));
    Hexa {
        faces,
        vlabel,
        flabel,
    }
}

fn paper_report(h: &Hexa) -> LemmaReport {
    let tol = Tolerances::default();
    let refs: Vec<&RestingFace> = h.faces.iter().collect();
    let hand: Vec<Handedness> = paper_handedness(&refs, &Vector3::z(), &tol)
        .into_iter()
        .map(|x| x.unwrap())
        .collect();
    for (f, hd) in h.faces.iter().zip(&hand) {
        let want = if h.flabel[f.face.0] == "S1" {
            Handedness::Table
        } else {
            Handedness::Mirrored
        };
        assert_eq!(*hd, want, "{}", h.flabel[f.face.0]);
    }
    lemma_with(&refs, &hand, DEFAULT_SAMPLES, &tol).unwrap()
}

fn edge_label(h: &Hexa, fe: &FixedEdge) -> String {
    let mut v = [
        h.vlabel[fe.vertices[0].0].clone(),
        h.vlabel[fe.vertices[1].0].clone(),
    ];
    v.sort();
    v.concat()
}

fn tables(h: &Hexa, r: &LemmaReport) -> String {
    render_tables(r, &|f| h.flabel[f].clone(), &|v| h.vlabel[v.0].clone())
}

#[test]
fn hexahedron_reproduces_table_ii_and_iii_with_vertex_average_com() {
    let h = hexahedron(Point3::new(5.395418, 2.286480, 2.004902));
    let r = paper_report(&h);
    eprintln!("{}", tables(&h, &r));
    eprintln!("{}", serde_json::to_string(&r.strategy).unwrap());
    // TABLE II: every φ_c within 0.035 of the table, matching vertices by label.
    for (s, order, vals) in TABLE_II {
        let f = r.faces.iter().find(|f| h.flabel[f.face] == s).unwrap();
        for (j, want) in order.iter().zip(vals) {
            let k = f
                .vertices
                .iter()
                .position(|&v| h.vlabel[v.0] == *j)
                .unwrap();
            // The view lists the vertices in TABLE I order (up to rotation).
            let next = f.vertices[(k + 1) % 4];
            let jn = order.iter().position(|x| x == j).unwrap();
            assert_eq!(h.vlabel[next.0], order[(jn + 1) % 4], "{s}: view order");
            assert!(
                close(f.phi_c[k], want, 0.035),
                "{s} {j}: {} vs {want}",
                f.phi_c[k]
            );
        }
        assert!(f.min_phi_c.unique);
    }
    // TABLE III: order, ϕ, m, fixed edges.
    let order: Vec<&str> = r.order.iter().map(|&f| h.flabel[f].as_str()).collect();
    assert_eq!(order, ["S3", "S5", "S1", "S2", "S6", "S4"]);
    let phi_want = [1.36, 1.21, 1.17, 1.14, 1.08, 1.07];
    for (g, want) in phi_want.iter().enumerate() {
        assert!(close(r.phi[g], *want, 0.02), "ϕ_{} = {}", g + 1, r.phi[g]);
    }
    assert!(r.m.iter().all(|&m| m == 4));
    let fixed: Vec<(String, String)> = r
        .orientation_fixed_edges
        .iter()
        .map(|fe| (h.flabel[fe.face].clone(), edge_label(&h, fe)))
        .collect();
    let want = [
        ("S3", "v3v7"),
        ("S5", "v5v8"),
        ("S1", "v1v2"),
        ("S2", "v1v2"),
        ("S6", "v5v6"),
        ("S4", "v4v8"),
    ];
    for ((a, b), (c, d)) in fixed.iter().zip(want) {
        assert_eq!((a.as_str(), b.as_str()), (c, d));
    }
    assert!(r.condition_a, "{:?}", r.failed);
    // Simulation (each group's push turned in the sense of its own face's listing): every face
    // ends on its TABLE III edge, although the proof's ε interval is empty: S1's group (listed
    // counter-clockwise from above, α < 0 in the table) pushes with |α| = ϕ(S1) − ε = 1.149, more
    // than S3's fixed edge tolerates in that sense (π/2 − 0.6453 = 0.925 from the independent
    // φ of v7), so push 9 moves S3 off v3v7 and a later group brings it back.
    assert!(r.strategy.verified && r.strategy.matches_prediction);
    let [lo, hi] = r.strategy.epsilon_interval;
    assert!(lo >= hi);
    let s3 = r.order[0];
    let d = r.strategy.disagreement.as_deref().unwrap();
    assert!(d.contains(&format!("face {s3} (S_b(1)): push 9")), "{d}");
}

#[test]
fn hexahedron_with_uniform_density_centroid() {
    let h = hexahedron(Point3::new(5.202278, 2.174022, 1.617908));
    let r = paper_report(&h);
    eprintln!("{}", tables(&h, &r));
    let order: Vec<&str> = r.order.iter().map(|&f| h.flabel[f].as_str()).collect();
    assert_eq!(order, ["S3", "S2", "S1", "S5", "S6", "S4"]);
    let want = [
        ("S3", "v3v7"),
        ("S2", "v1v2"),
        ("S1", "v1v2"),
        ("S5", "v1v5"),
        ("S6", "v5v6"),
        ("S4", "v3v4"),
    ];
    for (fe, (s, e)) in r.orientation_fixed_edges.iter().zip(want) {
        assert_eq!(h.flabel[fe.face], s);
        assert_eq!(edge_label(&h, fe), e, "{s}");
    }
}

#[test]
fn hexahedron_physical_lemma_uses_one_sense_for_every_face() {
    // Read every face counter-clockwise seen from above (the physical sense). Then φ_c of S2..S6
    // are the paper's reversed-order angles; computed independently (plain Python over the JSON
    // coordinates) the minima are S1 0.4008, S2 0.4952, S3 0.4524, S4 0.5668, S5 0.2649,
    // S6 0.4875, so the order is S5, S1, S3, S6, S2, S4: not the paper's.
    let h = hexahedron(Point3::new(5.395418, 2.286480, 2.004902));
    let refs: Vec<&RestingFace> = h.faces.iter().collect();
    let r = lemma(&refs, &Tolerances::default()).unwrap();
    eprintln!("{}", tables(&h, &r));
    let order: Vec<&str> = r.order.iter().map(|&f| h.flabel[f].as_str()).collect();
    assert_eq!(order, ["S5", "S1", "S3", "S6", "S2", "S4"]);
    let mins = [0.2649, 0.4008, 0.4524, 0.4875, 0.4952, 0.5668];
    for (g, m) in mins.iter().enumerate() {
        assert!(close(FRAC_PI_2 - r.phi[g], *m, 1e-3));
    }
    assert!(r.condition_a);
    // Regression (Lemma vs simulation): read counter-clockwise from above, S2's edge v1→v5 is
    // unstable — φ_a(v5) = 1.5790 > π/2 (the paper's TABLE II shows it as φ_c24 = 1.61 of the
    // reversed order) — so case c of f_r does not apply on S2: its last push α = −ϕ + ε cannot
    // move v5v6 to the unstable v1v5, the part rolls back, and S2 ends on v5v6 instead of the
    // predicted v1v2. The strategy still orients every face: conditions hold, verified, but the
    // Orientation-fixed Edge of S2 is not the Lemma's.
    assert!(r.strategy.verified);
    assert!(!r.strategy.matches_prediction);
    let s2 = r
        .orientation_fixed_edges
        .iter()
        .find(|fe| h.flabel[fe.face] == "S2")
        .unwrap();
    assert_eq!(edge_label(&h, s2), "v1v2");
    assert_eq!(s2.simulated.len(), 1);
    let f2 = h.faces.iter().find(|f| f.face.0 == s2.face).unwrap();
    let e = s2.simulated[0];
    let mut got = [
        h.vlabel[f2.hull_vertices[e].0].clone(),
        h.vlabel[f2.hull_vertices[(e + 1) % 4].0].clone(),
    ];
    got.sort();
    assert_eq!(got.concat(), "v5v6");
    let d = r.strategy.disagreement.as_deref().unwrap();
    assert!(d.contains(&format!("face {} ", s2.face)), "{d}");
}

// ---------------------------------------------------------------- Goldberg's planners

/// Brute-force breadth-first search over action intervals: the states after the first push are
/// the flush jaw angles of the stable edges; an action α is one representative of each interval
/// between consecutive critical rotations (breakpoint − state); the search stops when every state
/// is the same modulo `period`. Returns the number of pushes.
/// Brute-force breadth-first search over the distinct actions of any step function (push or
/// squeeze): states are step values; the actions are the midpoints between the critical relative
/// angles (every step boundary shifted by every state value); the goal is one value modulo the
/// symmetry period. Independent of the s-interval planner.
fn bfs_step_len(f: &StepFunction, max_depth: usize) -> Option<usize> {
    use std::collections::{HashSet, VecDeque};
    let p = f.full_period;
    let canon = |x: f64| ((x.rem_euclid(p)) * 1e6).round() as i64;
    let key = |v: &[f64]| -> Vec<i64> {
        let mut k: Vec<i64> = v.iter().map(|&x| canon(x)).collect();
        k.sort_unstable();
        k.dedup();
        k
    };
    let same_mod = |v: &[f64]| {
        v.iter().all(|&a| {
            let d = (a - v[0]).rem_euclid(f.period);
            d.min(f.period - d) < 1e-6
        })
    };
    let start: Vec<f64> = f.value.iter().map(|v| v.rem_euclid(p)).collect();
    if same_mod(&start) {
        return Some(1);
    }
    let mut seen = HashSet::new();
    seen.insert(key(&start));
    let mut q = VecDeque::from([(start, 1usize)]);
    while let Some((set, d)) = q.pop_front() {
        if d >= max_depth {
            continue;
        }
        let mut crit: Vec<f64> = set
            .iter()
            .flat_map(|&x| f.lo.iter().map(move |&b| (b - x).rem_euclid(p)))
            .collect();
        crit.sort_by(f64::total_cmp);
        crit.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        for i in 0..crit.len() {
            let hi = if i + 1 < crit.len() {
                crit[i + 1]
            } else {
                crit[0] + p
            };
            let a = 0.5 * (crit[i] + hi);
            let next: Vec<f64> = set.iter().flat_map(|&x| f.apply(x + a)).collect();
            let k = key(&next);
            let next: Vec<f64> = k.iter().map(|&c| c as f64 / 1e6).collect();
            if same_mod(&next) {
                return Some(d + 1);
            }
            if seen.insert(k) {
                q.push_back((next, d + 1));
            }
        }
    }
    None
}

fn bfs_push_len(pf: &PushFunction, period: f64, max_depth: usize) -> Option<usize> {
    use std::collections::{BTreeSet, VecDeque};
    let key = |edges: &BTreeSet<usize>| -> Vec<usize> { edges.iter().copied().collect() };
    let same_mod = |edges: &BTreeSet<usize>| {
        let v: Vec<f64> = edges.iter().map(|&e| pf.flush_jaw_angle(e)).collect();
        v.iter().all(|&a| {
            let d = (a - v[0]).rem_euclid(period);
            d.min(period - d) < 1e-6
        })
    };
    let start: BTreeSet<usize> = pf.stable_edges.iter().copied().collect();
    if same_mod(&start) {
        return Some(1);
    }
    let mut crit: Vec<f64> = Vec::new();
    for &s in &pf.stable_edges {
        for b in &pf.breakpoints {
            crit.push((b.jaw_angle - pf.flush_jaw_angle(s)).rem_euclid(TAU));
        }
    }
    crit.sort_by(f64::total_cmp);
    crit.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let actions: Vec<f64> = (0..crit.len())
        .map(|i| {
            let a = crit[i];
            let b = if i + 1 < crit.len() {
                crit[i + 1]
            } else {
                crit[0] + TAU
            };
            0.5 * (a + b)
        })
        .collect();
    let mut seen = std::collections::HashSet::new();
    let mut q = VecDeque::from([(start.clone(), 1usize)]);
    seen.insert(key(&start));
    while let Some((set, d)) = q.pop_front() {
        if d >= max_depth {
            continue;
        }
        for &a in &actions {
            let next: BTreeSet<usize> = set
                .iter()
                .map(|&e| relative_transfer(pf, e, a).edge().expect("midpoint action"))
                .collect();
            if same_mod(&next) {
                return Some(d + 1);
            }
            if seen.insert(key(&next)) {
                q.push_back((next, d + 1));
            }
        }
    }
    None
}

#[test]
fn push_plans_for_closed_form_shapes() {
    let tol = Tolerances::default();
    // Rectangle 2a × 2b, a ≠ b: half-turn symmetry; the long edges' basins are wider than π/2 and
    // the two stable values in a half period are π/2 apart, so two pushes (Goldberg's example).
    let r = pts(&[(-2.0, -1.0), (2.0, -1.0), (2.0, 1.0), (-2.0, 1.0)]);
    let p = plan_push_2d(&r, &tol).unwrap();
    assert_eq!((p.status, p.symmetry, p.len()), (PlanStatus::Found, 2, 2));
    assert!(close(p.period, PI, 1e-12));
    // The final edge is a long one (flush at ψ = π/2 or 3π/2 → π/2 mod π).
    assert!(close(p.final_state, FRAC_PI_2, 1e-9));
    // Square and regular polygons: one push, orientable only up to their n-fold symmetry.
    for n in 3..=8 {
        let p = plan_push_2d(&regular(n, 1.0, 0.2), &tol).unwrap();
        assert_eq!((p.symmetry, p.len()), (n, 1), "n = {n}");
    }
    // Isosceles and scalene triangles: no rotational symmetry; compare with brute force.
    for tri in [
        pts(&[(-2.0, -1.0), (2.0, -1.0), (0.0, 2.0)]),
        pts(&[(-1.2, -1.0), (2.8, -1.0), (-1.2, 2.0)]),
    ] {
        let pf = push_function(&tri, &tol).unwrap();
        let p = plan_push_2d(&tri, &tol).unwrap();
        assert_eq!(p.symmetry, 1);
        assert_eq!(Some(p.len()), bfs_push_len(&pf, TAU, 8));
        let sf = StepFunction::from_push(&pf, &tol);
        assert_eq!(simulate_plan(&sf, &p, 3600).len(), 1);
    }
}

#[test]
fn squeeze_plans_for_closed_form_shapes() {
    let tol = Tolerances::default();
    // Rectangle: squeeze function period π, two stable orientations π/2 apart with different
    // basins (2 atan(b/a) and π − 2 atan(b/a)): no symmetry below π, two squeezes.
    let r = pts(&[(-2.0, -1.0), (2.0, -1.0), (2.0, 1.0), (-2.0, 1.0)]);
    let p = plan_squeeze_2d(&r, &tol).unwrap();
    assert_eq!((p.symmetry, p.len()), (1, 2));
    // It ends with the jaws on the long edges (jaw normal π/2, width 2b).
    assert!(close(p.final_state, FRAC_PI_2, 1e-9));
    // Square: squeeze period π/2 → one squeeze.
    let s = plan_squeeze_2d(&regular(4, 1.0, 0.0), &tol).unwrap();
    assert_eq!((s.symmetry, s.len()), (2, 1));
    // Regular triangle: the diameter function has period π/3.
    let t = plan_squeeze_2d(&regular(3, 1.0, 0.0), &tol).unwrap();
    assert_eq!((t.symmetry, t.len()), (3, 1));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn push_planner_matches_brute_force(p in arb_polygon()) {
        let tol = Tolerances::default();
        let pf = push_function(&p, &tol).unwrap();
        let plan = plan_push_2d(&p, &tol).unwrap();
        prop_assert_eq!(plan.status, PlanStatus::Found);
        let sf = StepFunction::from_push(&pf, &tol);
        prop_assert_eq!(simulate_plan(&sf, &plan, 720).len(), 1);
        let bfs = bfs_push_len(&pf, plan.period, plan.len() + 1);
        prop_assert_eq!(bfs, Some(plan.len()));
        // The generic step-function search used for squeezes agrees on pushes too.
        prop_assert_eq!(bfs_step_len(&sf, plan.len() + 1), Some(plan.len()));
    }

    #[test]
    fn squeeze_planner_matches_brute_force(p in arb_polygon()) {
        let tol = Tolerances::default();
        let sq = squeeze_function(&p, &tol).unwrap();
        let plan = plan_squeeze_2d(&p, &tol).unwrap();
        prop_assert_eq!(plan.status, PlanStatus::Found);
        let sf = StepFunction::from_squeeze(&sq, &tol);
        prop_assert_eq!(simulate_plan(&sf, &plan, 720).len(), 1);
        prop_assert_eq!(bfs_step_len(&sf, plan.len() + 1), Some(plan.len()));
    }

    #[test]
    fn strategy_verification_is_consistent_on_random_prisms(p in arb_polygon()) {
        // A prism over the polygon: both caps share the polygon; the Lemma on the cap faces alone
        // must never claim "verified" when a start ends on two edges.
        let tol = Tolerances::default();
        let pf = push_function(&p, &tol).unwrap();
        let phi = phi_angles(&p);
        let m = phi.min_phi_c(&tol);
        // Single-face Orientation-fixed Strategy by hand: m pushes of −(π/2 − min φ_c) + ε.
        let gap = {
            let mut v = phi.phi_c.clone();
            v.sort_by(f64::total_cmp);
            v[1] - v[0]
        };
        prop_assume!(m.unique && gap > 1e-3);
        let a = -(FRAC_PI_2 - m.value) + 0.5 * gap.min(1e-2);
        let mut finals = std::collections::BTreeSet::new();
        for &e in &pf.stable_edges {
            let mut cur = e;
            for _ in 0..p.len() {
                cur = relative_transfer(&pf, cur, a).edge().unwrap_or(cur);
            }
            finals.insert(cur);
        }
        // When every edge is stable and no skip happens, the paper's argument applies.
        let all_stable = pf.stable_edges.len() == p.len();
        let no_skip = (0..p.len()).all(|j| {
            let mm = p.len();
            m.value > phi.phi_c[j] + phi.phi_a[j] + phi.phi_c[(j + mm - 1) % mm] - PI
        });
        if all_stable && no_skip {
            prop_assert_eq!(finals.into_iter().collect::<Vec<_>>(), vec![m.index]);
        }
    }
}
