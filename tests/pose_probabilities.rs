//! Pose probabilities: closed forms, an independent quadrature of the sphere, and invariants on
//! random convex polyhedra, run against both exact estimators.

use std::f64::consts::PI;

use nalgebra::{Point3, Rotation3, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use sensorless::hull::{convex_hull, FaceId, Polyhedron, VertexId};
use sensorless::mass::mass_properties;
use sensorless::pose::gauss_map_probabilities;
use sensorless::pose::solid_angle_probabilities;
use sensorless::pose::{perturbed, Estimator};
use sensorless::pose::{Landscape, Rest, Start};
use sensorless::pose::{PoseProbabilities, Stability};
use sensorless::Tolerances;

const ESTIMATORS: [Estimator; 2] = [Estimator::SolidAngle, Estimator::GaussMap];

fn hull_of(points: &[Point3<f64>]) -> Polyhedron {
    convex_hull(points, &Tolerances::default()).unwrap()
}

fn box_points(a: f64, b: f64, c: f64) -> Vec<Point3<f64>> {
    let mut p = Vec::new();
    for x in [-a / 2.0, a / 2.0] {
        for y in [-b / 2.0, b / 2.0] {
            for z in [-c / 2.0, c / 2.0] {
                p.push(Point3::new(x, y, z));
            }
        }
    }
    p
}

fn face_with_normal(h: &Polyhedron, n: Vector3<f64>) -> FaceId {
    let n = n.normalize();
    h.faces
        .iter()
        .max_by(|a, b| a.normal.dot(&n).total_cmp(&b.normal.dot(&n)))
        .unwrap()
        .id
}

/// Centroid of the hull solid, from the mass properties of its fan-triangulated faces.
fn solid_centroid(h: &Polyhedron) -> Point3<f64> {
    let mut tris = Vec::new();
    for f in &h.faces {
        for k in 1..f.vertices.len() - 1 {
            tris.push([
                f.vertices[0].0 as u32,
                f.vertices[k].0 as u32,
                f.vertices[k + 1].0 as u32,
            ]);
        }
    }
    mass_properties(&h.vertices, &tris).unwrap().center_of_mass
}

/// The fraction of a Fibonacci lattice of `n` down directions whose traced descent rests on each
/// face, and the undecided fraction: an independent, deterministic quadrature of the sphere.
fn quadrature(land: &Landscape, n: usize) -> (Vec<f64>, f64) {
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut per_face = vec![0.0; land.hull.faces.len()];
    let mut undecided = 0.0;
    for i in 0..n {
        let z = 1.0 - (2 * i + 1) as f64 / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        let d = Vector3::new(r * phi.cos(), r * phi.sin(), z);
        match land.descend(Start::Direction(d)).rest {
            Rest::Face { face } => per_face[face.0] += 1.0 / n as f64,
            _ => undecided += 1.0 / n as f64,
        }
    }
    (per_face, undecided)
}

fn estimate(land: &Landscape, e: Estimator) -> PoseProbabilities {
    e.evaluate(land).unwrap()
}

/// Rectangle-corner solid angle: the rectangle [0, x] × [0, y] in the plane at distance h, seen
/// from the point above its corner (0, 0): Ω = ∫∫ h / (s² + t² + h²)^{3/2} ds dt. Integrating t
/// first gives h·y / ((s² + h²)·√(s² + y² + h²)), and then s gives arctan(x·y / (h·√(x² + y² + h²))).
/// Odd in x and in y, so rectangles not touching the foot point follow by inclusion–exclusion.
fn corner_solid_angle(x: f64, y: f64, h: f64) -> f64 {
    (x * y / (h * (x * x + y * y + h * h).sqrt())).atan()
}

/// Solid angle of the rectangle [x0, x1] × [y0, y1] at distance h, seen from above the origin.
fn rectangle_solid_angle(x0: f64, x1: f64, y0: f64, y1: f64, h: f64) -> f64 {
    corner_solid_angle(x1, y1, h) - corner_solid_angle(x0, y1, h) - corner_solid_angle(x1, y0, h)
        + corner_solid_angle(x0, y0, h)
}

/// Box with half-sides A, B, C: probability of each of the two faces normal to z, for both
/// estimators.
///
/// Solid angle: the face z = C is four corner rectangles [0, A] × [0, B] at distance C, so
/// Ω_z = 4·arctan(AB / (C·√(A² + B² + C²))). Writing R² = A² + B² + C², sin(arctan t) = t/√(1 + t²)
/// and C²R² + A²B² = (A² + C²)(B² + C²) give Ω_z = 4·arcsin(AB / √((A² + C²)(B² + C²))), and
/// P_z = Ω_z / 4π = arcsin(AB / √((A² + C²)(B² + C²))) / π.
///
/// Gauss map: the octant d > 0 is the region of vertex (A, B, C), and û = (A, B, C)/|·| lies inside
/// it (an equilibrium), so the descent runs along great circles from û to the octant's three
/// quarter-circle edges. On the edge x = 0 (the part on the box edge parallel to x) rolling goes to
/// e_y or e_z depending on the side of the arc's top, (0, B, C)/|·| — the foot of the perpendicular
/// from û; likewise (A, 0, C)/|·| on y = 0. The basin of e_z in the octant is therefore the
/// quadrilateral û, (0, B, C), e_z, (A, 0, C) with right angles at the two feet and at e_z, and at û
/// the angle γ between the planes spanned by {e_x, (0, B, C)} and {e_y, (A, 0, C)}, normals
/// (0, −C, B) and (C, 0, −A): cos γ = −AB / √((A² + C²)(B² + C²)), i.e. γ = π/2 + arcsin(AB / √·).
/// Girard: area = γ + 3π/2 − 2π = arcsin(AB / √((A² + C²)(B² + C²))). Four octants touch each z
/// face: P_z = 4·area / 4π — the same as the solid-angle value. For a box the two estimators agree,
/// because the basin boundaries are the projections of the face edges from the centre.
fn box_face_probability(a: f64, b: f64, c: f64) -> f64 {
    let (a, b, c) = (a / 2.0, b / 2.0, c / 2.0);
    (a * b / ((a * a + c * c) * (b * b + c * c)).sqrt()).asin() / PI
}

#[test]
fn box_matches_the_closed_form_for_both_estimators() {
    let (a, b, c) = (1.0, 2.0, 3.0);
    let h = hull_of(&box_points(a, b, c));
    let land = Landscape::new(&h, Point3::origin(), &Tolerances::default());
    let expected = |f: FaceId| {
        let n = h.face(f).normal;
        if n.z.abs() > 0.5 {
            box_face_probability(a, b, c)
        } else if n.y.abs() > 0.5 {
            box_face_probability(a, c, b)
        } else {
            box_face_probability(b, c, a)
        }
    };
    for e in ESTIMATORS {
        let p = estimate(&land, e);
        for f in &h.faces {
            assert!(
                (p.per_face[f.id.0] - expected(f.id)).abs() < 1e-12,
                "{e:?} face {:?}: {} vs {}",
                f.normal,
                p.per_face[f.id.0],
                expected(f.id)
            );
        }
        assert_eq!(p.undecided, 0.0);
    }
    // The closed forms add up to 1 on their own (the identity Ω_x + Ω_y + Ω_z = 2π).
    let sum = 2.0
        * (box_face_probability(a, b, c)
            + box_face_probability(a, c, b)
            + box_face_probability(b, c, a));
    assert!((sum - 1.0).abs() < 1e-14);
    // An independent check of the Gauss-map derivation: quadrature of the traced descent.
    let (q, und) = quadrature(&land, 200_000);
    assert_eq!(und, 0.0);
    for f in &h.faces {
        assert!((q[f.id.0] - expected(f.id)).abs() < 1e-3);
    }
}

#[test]
fn cube_gives_a_sixth_and_regular_tetrahedron_a_quarter() {
    let cube = hull_of(&box_points(2.0, 2.0, 2.0));
    let land = Landscape::new(&cube, Point3::origin(), &Tolerances::default());
    for e in ESTIMATORS {
        let p = estimate(&land, e);
        assert_eq!(p.per_face.len(), 6);
        assert!(p.per_face.iter().all(|q| (q - 1.0 / 6.0).abs() < 1e-12));
    }
    let tet: Vec<Point3<f64>> = [
        (1.0, 1.0, 1.0),
        (1.0, -1.0, -1.0),
        (-1.0, 1.0, -1.0),
        (-1.0, -1.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Point3::new(x, y, z) + Vector3::new(0.3, -2.0, 5.0))
    .collect();
    let h = hull_of(&tet);
    let land = Landscape::new(&h, Point3::new(0.3, -2.0, 5.0), &Tolerances::default());
    for e in ESTIMATORS {
        let p = estimate(&land, e);
        assert_eq!(p.per_face.len(), 4);
        assert!(
            p.per_face.iter().all(|q| (q - 0.25).abs() < 1e-12),
            "{e:?}: {p:?}"
        );
    }
}

/// A polyhedron given by its vertices and its face loops (counter-clockwise seen from outside),
/// built without the hull's merging: what merging can leave behind within its tolerances (coplanar
/// faces split apart, a face warped a hair past its neighbour) without relying on parry to
/// triangulate a particular way. Normals by Newell's formula; the face plane through the face's
/// highest vertex, as the hull does.
fn polyhedron(vertices: &[(f64, f64, f64)], loops: &[&[usize]]) -> Polyhedron {
    use sensorless::hull::Face;
    let vertices: Vec<Point3<f64>> = vertices
        .iter()
        .map(|&(x, y, z)| Point3::new(x, y, z))
        .collect();
    let mut owner = std::collections::HashMap::new();
    for (f, l) in loops.iter().enumerate() {
        for k in 0..l.len() {
            owner.insert((l[k], l[(k + 1) % l.len()]), f);
        }
    }
    let mut volume = 0.0;
    let faces = loops
        .iter()
        .enumerate()
        .map(|(f, l)| {
            let m = l.len();
            let newell: Vector3<f64> = (0..m)
                .map(|k| {
                    vertices[l[k]]
                        .coords
                        .cross(&vertices[l[(k + 1) % m]].coords)
                })
                .sum();
            volume += (1..m - 1)
                .map(|k| {
                    let (a, b, c) = (vertices[l[0]], vertices[l[k]], vertices[l[k + 1]]);
                    a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
                })
                .sum::<f64>();
            let normal = newell.normalize();
            Face {
                id: FaceId(f),
                normal,
                offset: l
                    .iter()
                    .map(|&v| normal.dot(&vertices[v].coords))
                    .fold(f64::NEG_INFINITY, f64::max),
                neighbours: (0..m)
                    .map(|k| FaceId(owner[&(l[(k + 1) % m], l[k])]))
                    .collect(),
                vertices: l.iter().copied().map(VertexId).collect(),
                area: newell.norm() / 2.0,
            }
        })
        .collect();
    let (mut lo, mut hi) = (vertices[0].coords, vertices[0].coords);
    for v in &vertices {
        lo = lo.inf(&v.coords);
        hi = hi.sup(&v.coords);
    }
    Polyhedron {
        vertices,
        faces,
        diagonal: (hi - lo).norm(),
        n_triangles: loops.iter().map(|l| l.len() - 2).sum(),
        volume,
    }
}

/// Corners of [0, 1]³ numbered by their coordinate bits: vertex i is (i & 1, i >> 1 & 1, i >> 2).
const UNIT_CUBE: [(f64, f64, f64); 8] = [
    (0.0, 0.0, 0.0),
    (1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (1.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
    (1.0, 0.0, 1.0),
    (0.0, 1.0, 1.0),
    (1.0, 1.0, 1.0),
];

#[test]
fn coplanar_neighbour_faces_leave_no_gap_in_the_gauss_map() {
    // The unit cube with its bottom split into two coplanar faces along the segment from corner 0
    // to vertex 8 = (1, 1/2, 0): the triangle 0 8 1 and the quadrilateral 0 2 3 8, both with normal
    // −z (what face merging leaves when slivers keep two parts of one plane apart, as on the real
    // hanoi disk and tray meshes). At corner 0 — an equilibrium, the centre of mass straight above
    // it — two corners of the Gauss region coincide; the arc between them has no great circle and
    // was taken for an entry edge, so the region was not seen as an equilibrium and one of its
    // arcs, running across the ±π cut of the frame, was dropped: 1/24 of the sphere uncovered.
    // Physically this is the cube: 1/6 per side (the quadrilateral holds the foot of the centre
    // of mass; the triangle rolls onto it), for both estimators.
    let mut v = UNIT_CUBE.to_vec();
    v.push((1.0, 0.5, 0.0));
    let h = polyhedron(
        &v,
        &[
            &[0, 8, 1],
            &[0, 2, 3, 8],
            &[4, 5, 7, 6],
            &[0, 1, 5, 4],
            &[2, 6, 7, 3],
            &[0, 4, 6, 2],
            &[1, 8, 3, 7, 5],
        ],
    );
    let land = Landscape::new(&h, Point3::new(0.5, 0.5, 0.5), &Tolerances::default());
    assert_eq!(land.faces[0].stability, Stability::Unstable);
    for e in ESTIMATORS {
        let p = e
            .evaluate(&land)
            .unwrap_or_else(|err| panic!("{e:?}: {err}"));
        assert!((p.total() - 1.0).abs() < 1e-12, "{e:?}: {}", p.total());
        assert_eq!(p.per_face[0], 0.0);
        for f in 1..7 {
            assert!((p.per_face[f] - 1.0 / 6.0).abs() < 1e-12, "{e:?}: {p:?}");
        }
    }
}

#[test]
fn a_vertex_made_reflex_within_tolerance_counts_its_gauss_region_negatively() {
    // The unit cube with its +x side folded inwards along the vertical line y = 2/5 by a = 1e-6
    // (6e-7 of the diagonal, inside the merging tolerance): faces S1 = 1 8 9 5 and S2 = 8 3 7 9
    // meet at a reflex edge 8–9, like a warped merged face next to a small one (the real xarm7
    // link1 mesh). At vertices 8 and 9 the ring of face normals turns clockwise: the Gauss images
    // of the neighbouring corners overlap there, and the region of 8 (9) is that overlap with the
    // opposite orientation. Turned counter-clockwise and counted positively it covered 1 + 1.3e-6
    // of the sphere; counted negatively (the signed regions of any closed face structure add up
    // to 4π) the sum is 1. The solid-angle estimator sees the cube to within a: 1/6 per side (S2
    // holds the foot of the centre of mass; S1 rolls onto it across the fold). The Gauss map must
    // measure the basins of the tracer, checked against a quadrature of it: the tracer pivots on
    // the fold vertices although they lie a inside the cube, so its basins are not the cube's.
    let a = 1e-6;
    let mut v = UNIT_CUBE.to_vec();
    v.extend([(1.0 - a, 0.4, 0.0), (1.0 - a, 0.4, 1.0)]);
    let h = polyhedron(
        &v,
        &[
            &[1, 8, 9, 5],
            &[8, 3, 7, 9],
            &[0, 2, 3, 8, 1],
            &[4, 5, 9, 7, 6],
            &[0, 1, 5, 4],
            &[2, 6, 7, 3],
            &[0, 4, 6, 2],
        ],
    );
    let com = solid_centroid(&h);
    let land = Landscape::new(&h, com, &Tolerances::default());
    let rings = h.vertex_faces();
    let turn = |r: &[FaceId]| {
        let n: Vec<Vector3<f64>> = r.iter().map(|&f| h.face(f).normal).collect();
        n[0].cross(&n[1]).dot(&n[2])
    };
    assert!(turn(&rings[8]) < 0.0 && turn(&rings[9]) < 0.0);
    for e in ESTIMATORS {
        let p = e
            .evaluate(&land)
            .unwrap_or_else(|err| panic!("{e:?}: {err}"));
        assert!((p.total() - 1.0).abs() < 1e-12, "{e:?}: {}", p.total());
        assert_eq!(p.per_face[0], 0.0);
    }
    let s = solid_angle_probabilities(&land).unwrap();
    for f in 1..7 {
        assert!((s.per_face[f] - 1.0 / 6.0).abs() < 1e-5, "{s:?}");
    }
    let g = gauss_map_probabilities(&land).unwrap();
    let (q, und) = quadrature(&land, 200_000);
    assert!((g.undecided - und).abs() < 1e-3);
    for f in 0..7 {
        assert!(
            (g.per_face[f] - q[f]).abs() < 1e-3,
            "face {f}: {g:?} vs {q:?}"
        );
    }
}

/// Down directions on a Fibonacci lattice of `n` points.
fn lattice(n: usize) -> impl Iterator<Item = Vector3<f64>> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |i| {
        let z = 1.0 - (2 * i + 1) as f64 / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

#[test]
fn a_vertex_inside_an_edge_changes_no_outcome() {
    // The unit cube with vertex 8 = (1/2, 0, 0) kept inside its edge from 0 to 1, on the bottom
    // and the front face only (its Gauss region has no area). The centre of mass (0.6, 0.5, 0.5)
    // projects onto that edge's line beyond 8 seen from 0, so descents pivoting on 0 cross into 8
    // and must leave it at once, rolling about (8, 1). They left it half a turn later instead
    // (the leaving time 0 was taken for a full turn), rising to the far side of the sphere. Every
    // direction must rest where it rests on the plain cube, and the Gauss map must not change.
    let mut v = UNIT_CUBE.to_vec();
    v.push((0.5, 0.0, 0.0));
    let split = polyhedron(
        &v,
        &[
            &[0, 2, 3, 1, 8],
            &[4, 5, 7, 6],
            &[0, 8, 1, 5, 4],
            &[2, 6, 7, 3],
            &[0, 4, 6, 2],
            &[1, 3, 7, 5],
        ],
    );
    let plain = hull_of(&UNIT_CUBE.map(|(x, y, z)| Point3::new(x, y, z)));
    let com = Point3::new(0.6, 0.5, 0.5);
    let tol = Tolerances::default();
    let (ls, lp) = (
        Landscape::new(&split, com, &tol),
        Landscape::new(&plain, com, &tol),
    );
    let same_face = |f: FaceId| face_with_normal(&plain, split.face(f).normal);
    for d in lattice(4000) {
        let trace = ls.descend(Start::Direction(d));
        let h: Vec<f64> = trace.waypoints.iter().map(|w| ls.height(&w.down)).collect();
        assert!(
            h.windows(2).all(|w| w[1] <= w[0] + 1e-12),
            "{d:?} rises: {h:?}"
        );
        match (trace.rest, lp.descend(Start::Direction(d)).rest) {
            (Rest::Face { face }, Rest::Face { face: p }) => {
                assert_eq!(same_face(face), p, "{d:?}")
            }
            other => panic!("{d:?}: {other:?}"),
        }
    }
    let (gs, gp) = (
        gauss_map_probabilities(&ls).unwrap(),
        gauss_map_probabilities(&lp).unwrap(),
    );
    for f in &split.faces {
        assert!((gs.per_face[f.id.0] - gp.per_face[same_face(f.id).0]).abs() < 1e-12);
    }
}

#[test]
fn descents_converging_on_a_warped_face_arrive_on_it() {
    // A 96-gon prism (radius 1, height 0.3) whose top polygon is warped by 1e-9 (within the
    // merging tolerance: one face, with the mean normal), centre of mass off the axis by 0.07.
    // Pivoting on top-rim vertices, descents walk along the rim towards the top's normal, ever
    // closer to it; the tracer took the arcs of the rim edges for the planes ⊥ (v − w), which miss
    // that normal by the warp, and near it a leg left the vertex's region unseen and swung a
    // quarter turn away (the centre of mass rising) to balance on a side edge — 44% of the sphere
    // on the real tiago base ring. Arcs through the merged normals meet at the face's normal, and
    // a leg ending within an angle tie of it arrives on the face.
    let n = 96;
    let mut v = Vec::new();
    for k in 0..n {
        let t = std::f64::consts::TAU * k as f64 / n as f64;
        v.push((t.cos(), t.sin(), 0.0));
        v.push((t.cos(), t.sin(), 0.3 + 1e-9 * (3.0 * t).sin()));
    }
    let bottom: Vec<usize> = (0..n).rev().map(|k| 2 * k).collect();
    let top: Vec<usize> = (0..n).map(|k| 2 * k + 1).collect();
    let sides: Vec<[usize; 4]> = (0..n)
        .map(|k| {
            let j = (k + 1) % n;
            [2 * k, 2 * j, 2 * j + 1, 2 * k + 1]
        })
        .collect();
    let mut loops: Vec<&[usize]> = vec![&bottom, &top];
    loops.extend(sides.iter().map(|s| &s[..]));
    let h = polyhedron(&v, &loops);
    let land = Landscape::new(&h, Point3::new(0.07, 0.0, 0.15), &Tolerances::default());
    for d in lattice(20_000) {
        let trace = land.descend(Start::Direction(d));
        let heights: Vec<f64> = trace
            .waypoints
            .iter()
            .map(|w| land.height(&w.down))
            .collect();
        assert!(
            heights.windows(2).all(|w| w[1] <= w[0] + 1e-12),
            "{d:?} rises: {heights:?}"
        );
        assert!(
            matches!(trace.rest, Rest::Face { .. }),
            "{d:?}: {:?}",
            trace.rest
        );
    }
    let g = gauss_map_probabilities(&land).unwrap();
    assert!(g.undecided < 1e-12, "{}", g.undecided);
}

/// The obtuse prism of the rolling tests: cross-section (0,0), (4,0), (5,1) in (x, z), y ∈ [0, 1],
/// centroid (3, 1/2, 1/3).
fn obtuse_prism() -> (Polyhedron, Point3<f64>) {
    let pts: Vec<Point3<f64>> = [
        (0.0, 0.0, 0.0),
        (4.0, 0.0, 0.0),
        (5.0, 0.0, 1.0),
        (0.0, 1.0, 0.0),
        (4.0, 1.0, 0.0),
        (5.0, 1.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Point3::new(x, y, z))
    .collect();
    (hull_of(&pts), Point3::new(3.0, 0.5, 1.0 / 3.0))
}

#[test]
fn unstable_prism_side_hands_its_solid_angle_to_the_base() {
    // By hand: the centroid projects inside the base (x = 3 ∈ (0, 4)), the ends (the triangle
    // centroid) and the long side (foot parameter (15 + 1/3)/26 ∈ (0, 1)), but beyond the short
    // side (4,0)→(5,1): foot parameter ((3 − 4) + 1/3)/2 < 0, nearest to the side's edge on the
    // base, which the part rolls about (rolling.rs's rule). So P(base) = (Ω_base + Ω_short)/4π.
    //
    // Solid angles from the rectangle formula, in each face's own coordinates about the foot:
    // base z = 0: distance 1/3, x ∈ [−3, 1], y ∈ [−1/2, 1/2];
    // short side x − z = 4: distance (4/3)/√2, along (1, 0, 1)/√2 from (4, 0): s_foot = −(2/3)/√2,
    //   so s ∈ [(2/3)/√2, √2 + (2/3)/√2];
    // long side −x + 5z = 0: distance (4/3)/√26, along (5, 0, 1)/√26: s_foot = (46/3)/√26;
    // each end: the rest of the sphere, halved (the centroid is midway in y).
    let (h, com) = obtuse_prism();
    let land = Landscape::new(&h, com, &Tolerances::default());
    let base = face_with_normal(&h, -Vector3::z());
    let short = face_with_normal(&h, Vector3::new(1.0, 0.0, -1.0));
    let long = face_with_normal(&h, Vector3::new(-1.0, 0.0, 5.0));
    let ends = [
        face_with_normal(&h, -Vector3::y()),
        face_with_normal(&h, Vector3::y()),
    ];
    assert_eq!(land.faces[short.0].stability, Stability::Unstable);
    let s2 = 2f64.sqrt();
    let s26 = 26f64.sqrt();
    let o_base = rectangle_solid_angle(-3.0, 1.0, -0.5, 0.5, 1.0 / 3.0);
    let o_short = rectangle_solid_angle(
        (2.0 / 3.0) / s2,
        s2 + (2.0 / 3.0) / s2,
        -0.5,
        0.5,
        (4.0 / 3.0) / s2,
    );
    let o_long = rectangle_solid_angle(
        -(46.0 / 3.0) / s26,
        s26 - (46.0 / 3.0) / s26,
        -0.5,
        0.5,
        (4.0 / 3.0) / s26,
    );
    let o_end = (4.0 * PI - o_base - o_short - o_long) / 2.0;
    let p = solid_angle_probabilities(&land).unwrap();
    let four_pi = 4.0 * PI;
    assert!((p.per_face[base.0] - (o_base + o_short) / four_pi).abs() < 1e-12);
    assert!((p.per_face[long.0] - o_long / four_pi).abs() < 1e-12);
    for e in ends {
        assert!((p.per_face[e.0] - o_end / four_pi).abs() < 1e-12);
    }
    assert_eq!(p.per_face[short.0], 0.0);
    // The Gauss map gives the short side nothing either, and agrees with a quadrature.
    let g = gauss_map_probabilities(&land).unwrap();
    assert_eq!(g.per_face[short.0], 0.0);
    let (q, _) = quadrature(&land, 200_000);
    for f in &h.faces {
        assert!((g.per_face[f.id.0] - q[f.id.0]).abs() < 1e-3);
    }
}

#[test]
fn a_marginal_face_goes_to_undecided_with_its_name() {
    // Cross-section (0,0), (2,0), (3,1) in (x, z), y ∈ [0, 1], with a user centre of mass
    // (1.75, 0.5, 0.25): on the short side (2,0)→(3,1) the foot parameter is
    // ((1.75 − 2) + 0.25)/2 = 0 exactly — the projection lies on its edge with the base: marginal.
    let pts: Vec<Point3<f64>> = [
        (0.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        (3.0, 0.0, 1.0),
        (0.0, 1.0, 0.0),
        (2.0, 1.0, 0.0),
        (3.0, 1.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Point3::new(x, y, z))
    .collect();
    let h = hull_of(&pts);
    let com = Point3::new(1.75, 0.5, 0.25);
    let land = Landscape::new(&h, com, &Tolerances::default());
    let short = face_with_normal(&h, Vector3::new(1.0, 0.0, -1.0));
    assert_eq!(land.faces[short.0].stability, Stability::Marginal);
    let p = solid_angle_probabilities(&land).unwrap();
    let share = sensorless::pose::face_solid_angle(&h, &com, short) / (4.0 * PI);
    assert!(share > 0.01);
    assert!((p.undecided - share).abs() < 1e-15);
    assert_eq!(p.undecided_faces, vec![short]);
    assert_eq!(p.undecided_outcomes.len(), 1);
    assert_eq!(p.per_face[short.0], 0.0);
    assert!((p.total() - 1.0).abs() < 1e-12);
    let g = gauss_map_probabilities(&land).unwrap();
    assert_eq!(g.per_face[short.0], 0.0);
    assert!((g.total() - 1.0).abs() < 1e-12);
}

#[test]
fn com_outside_the_hull_is_an_error() {
    let h = hull_of(&box_points(1.0, 1.0, 1.0));
    let land = Landscape::new(&h, Point3::new(0.7, 0.0, 0.0), &Tolerances::default());
    for e in ESTIMATORS {
        assert!(matches!(
            e.evaluate(&land),
            Err(sensorless::pose::ProbabilityError::ComNotInside { .. })
        ));
    }
}

/// Points drawn uniformly in an ellipsoid with a fixed seed.
fn random_points(seed: u64, n: usize, axes: Vector3<f64>) -> Vec<Point3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::new();
    while pts.len() < n {
        let p = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if p.norm() <= 1.0 {
            pts.push(Point3::from(p.component_mul(&axes)));
        }
    }
    pts
}

#[test]
fn gauss_map_agrees_with_a_fine_quadrature_on_random_polyhedra() {
    let cases = [
        (1, 12, Vector3::new(1.0, 0.8, 0.5)),
        (2, 40, Vector3::new(1.0, 0.5, 0.3)),
        (3, 25, Vector3::new(2.0, 1.0, 1.0)),
    ];
    for (seed, n, axes) in cases {
        let h = hull_of(&random_points(seed, n, axes));
        let land = Landscape::new(&h, solid_centroid(&h), &Tolerances::default());
        let g = gauss_map_probabilities(&land).unwrap();
        assert!((g.total() - 1.0).abs() < 1e-9);
        let (q, und) = quadrature(&land, 200_000);
        assert!((g.undecided - und).abs() < 1e-3);
        for f in &h.faces {
            assert!(
                (g.per_face[f.id.0] - q[f.id.0]).abs() < 1e-3,
                "seed {seed} face {}: exact {} vs quadrature {}",
                f.id.0,
                g.per_face[f.id.0],
                q[f.id.0]
            );
        }
    }
}

#[test]
fn perturbation_is_seeded_and_sigma_zero_is_the_nominal_estimate() {
    let (h, com) = obtuse_prism();
    let tol = Tolerances::default();
    let land = Landscape::new(&h, com, &tol);
    for e in ESTIMATORS {
        let nominal = e.evaluate(&land).unwrap();
        let zero = perturbed(&land, e, 0.0, 3, 1).unwrap();
        for (a, b) in zero.mean.per_face.iter().zip(&nominal.per_face) {
            assert!((a - b).abs() < 1e-15);
        }
        let p1 = perturbed(&land, e, 0.02, 40, 42).unwrap();
        let p2 = perturbed(&land, e, 0.02, 40, 42).unwrap();
        assert_eq!(p1, p2);
        assert_eq!((p1.sigma, p1.samples, p1.seed), (0.02, 40, 42));
        assert!((p1.mean.total() - 1.0).abs() < 1e-9);
        let p3 = perturbed(&land, e, 0.02, 40, 43).unwrap();
        assert_ne!(p1.mean.per_face, p3.mean.per_face);
    }
    assert!(perturbed(&land, Estimator::GaussMap, -1.0, 3, 1).is_err());
    assert!(perturbed(&land, Estimator::GaussMap, 0.1, 0, 1).is_err());
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

fn polyhedron_strategy() -> impl Strategy<Value = Vec<Point3<f64>>> {
    (
        prop::collection::vec((-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), 6..40),
        (0.3..1.0f64, 0.3..1.0f64),
    )
        .prop_map(|(pts, (ay, az))| {
            pts.into_iter()
                .map(|(x, y, z)| Point3::new(x, y * ay, z * az))
                .collect()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn estimators_are_distributions_over_stable_faces_and_rigidly_invariant(
        pts in polyhedron_strategy(),
        axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
        angle in 0.0..6.0f64,
        shift in (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64),
        scale in 0.05..20.0f64,
        vertex_mean in any::<bool>(),
    ) {
        let tol = Tolerances::default();
        let Ok(h) = convex_hull(&pts, &tol) else { return Err(TestCaseError::reject("flat")) };
        let com = if vertex_mean {
            Point3::from(h.vertices.iter().map(|v| v.coords).sum::<Vector3<f64>>() / h.vertices.len() as f64)
        } else {
            solid_centroid(&h)
        };
        let land = Landscape::new(&h, com, &tol);
        prop_assume!(land.hull.faces.iter().all(|f| h.depth_below(f.id, &com) > 1e-3 * h.diagonal));
        let axis = Vector3::new(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 0.1);
        let motion = |p: &Point3<f64>| -> Point3<f64> {
            Point3::from(Rotation3::new(axis.normalize() * angle) * p.coords * scale + Vector3::new(shift.0, shift.1, shift.2))
        };
        let moved_pts: Vec<Point3<f64>> = pts.iter().map(motion).collect();
        let moved = convex_hull(&moved_pts, &tol).unwrap();
        prop_assume!(moved.faces.len() == h.faces.len());
        let moved_land = Landscape::new(&moved, motion(&com), &tol);
        prop_assert!(land.faces.iter().any(|f| f.stability == Stability::Stable));
        for e in ESTIMATORS {
            let p = e.evaluate(&land).unwrap();
            prop_assert!((p.total() - 1.0).abs() < 1e-9, "{:?} total {}", e, p.total());
            for f in &land.faces {
                if f.stability != Stability::Stable {
                    prop_assert_eq!(p.per_face[f.face.0], 0.0);
                }
                prop_assert!(p.per_face[f.face.0] >= 0.0);
            }
            prop_assert!(p.per_face.iter().any(|&q| q > 0.0));
            let q = e.evaluate(&moved_land).unwrap();
            for (a, b) in sorted(&p.per_face).iter().zip(&sorted(&q.per_face)) {
                prop_assert!((a - b).abs() < 1e-9, "{:?}: {} vs {} after motion", e, a, b);
            }
            prop_assert!((p.undecided - q.undecided).abs() < 1e-9);
        }
    }
}

#[test]
fn the_gauss_map_stops_at_a_passed_deadline_and_is_unchanged_without_one() {
    use sensorless::deadline::{Deadline, Expired};
    use sensorless::pose::gauss_map_probabilities_until;
    let h = hull_of(&box_points(1.0, 2.0, 3.0));
    let tol = Tolerances::default();
    let land = Landscape::new(&h, solid_centroid(&h), &tol);
    let passed = Deadline::at(std::time::Instant::now());
    std::thread::sleep(std::time::Duration::from_millis(2));
    assert_eq!(
        gauss_map_probabilities_until(&land, &passed).map(|_| ()),
        Err(Expired)
    );
    let unbounded = gauss_map_probabilities_until(&land, &Deadline::none())
        .expect("no deadline")
        .unwrap();
    assert_eq!(unbounded, gauss_map_probabilities(&land).unwrap());
}
