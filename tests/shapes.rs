//! The bundled shapes against independent computations: mesh validity, divergence-theorem volume
//! and centroid (written here, independently of the closed forms), stable faces from parry's
//! convex hull, rotation groups by brute force over vertex correspondences, and the committed
//! `datasets/` files against a fresh generation.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point3, Vector2, Vector3};
use parry3d_f64::math::Vector;
use robust::{orient3d, Coord3D};
use sensorless::shapes::{self, MassSource, Shape, ShapesError};

fn datasets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets")
}

/// Shapes outside the bundle that reach the other branches of the closed forms (cube-like prism,
/// isosceles wedge, equal-legged L, thick L, heavy-flanged T, two steps, flat and inverted
/// frusta, a pentagonal frustum).
fn variants() -> Vec<Shape> {
    vec![
        shapes::prism(4, 10.0, (2.0f64 * 10.0 * 10.0).sqrt()).unwrap(),
        shapes::prism(5, 12.0, 7.0).unwrap(),
        shapes::box_(10.0, 10.0, 10.0).unwrap(),
        shapes::wedge(20.0, 20.0, 10.0).unwrap(),
        shapes::square_pyramid(10.0, 60.0).unwrap(),
        shapes::square_pyramid(60.0, 3.0).unwrap(),
        shapes::square_frustum(100.0, 80.0, 1.0).unwrap(),
        shapes::square_frustum(15.0, 30.0, 20.0).unwrap(),
        shapes::frustum(5, 20.0, 10.0, 15.0).unwrap(),
        shapes::frustum(6, 20.0, 18.0, 1.0).unwrap(),
        shapes::l_bracket(30.0, 30.0, 6.0, 10.0).unwrap(),
        shapes::l_bracket(20.0, 20.0, 12.0, 10.0).unwrap(),
        shapes::l_bracket(60.0, 10.0, 4.0, 10.0).unwrap(),
        shapes::t_profile(40.0, 20.0, 10.0, 25.0, 10.0).unwrap(),
        shapes::t_profile(60.0, 2.0, 4.0, 40.0, 10.0).unwrap(),
        shapes::stepped_block(2, 10.0, 10.0, 20.0).unwrap(),
        shapes::stepped_block(5, 8.0, 5.0, 20.0).unwrap(),
    ]
}

fn all_shapes() -> Vec<Shape> {
    let mut v = shapes::bundle();
    v.extend(variants());
    v
}

fn is_profile(shape: &Shape) -> bool {
    ["l_bracket", "t_profile", "stepped_block"].contains(&shape.name.as_str())
}

fn diagonal(shape: &Shape) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &shape.vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Volume and centroid by the divergence theorem with the origin as apex, written independently
/// of the library's `computed_mass_properties`.
fn divergence(shape: &Shape) -> (f64, Vector3<f64>) {
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    for t in &shape.triangles {
        let [a, b, c] = t.map(|i| shape.vertices[i as usize].coords);
        let v = a.dot(&b.cross(&c)) / 6.0;
        volume += v;
        first += (a + b + c) / 4.0 * v;
    }
    (volume, first / volume)
}

#[test]
fn bundle_has_the_issue_s_shapes_in_a_fixed_order() {
    let names: Vec<String> = shapes::bundle().into_iter().map(|s| s.name).collect();
    let analytic = [
        "cube",
        "box_1x2x3",
        "box_1x1x2",
        "regular_tetrahedron",
        "triangular_prism",
        "hexagonal_prism",
        "wedge",
        "square_pyramid",
        "square_frustum",
        "l_bracket",
        "t_profile",
        "stepped_block",
    ];
    assert_eq!(names[..analytic.len()], analytic);
    let random: Vec<String> = (0..50).map(|i| format!("random_{i:03}")).collect();
    assert_eq!(names[analytic.len()..], random[..]);
}

#[test]
fn every_mesh_is_closed_edge_manifold_outward_without_duplicate_vertices() {
    for shape in all_shapes() {
        let name = &shape.name;
        let n = shape.vertices.len();
        let diag = diagonal(&shape);
        assert!(
            shape
                .vertices
                .iter()
                .all(|p| p.iter().all(|c| c.is_finite())),
            "{name}"
        );
        for i in 0..n {
            for j in 0..i {
                let d = (shape.vertices[i] - shape.vertices[j]).norm();
                assert!(d > 1e-6 * diag, "{name}: vertices {i} and {j} coincide");
            }
        }
        let mut used = vec![false; n];
        let mut directed = HashMap::new();
        for (k, t) in shape.triangles.iter().enumerate() {
            assert!(
                t.iter().all(|&i| (i as usize) < n),
                "{name}: triangle {k} out of range"
            );
            assert!(
                t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
                "{name}: triangle {k} repeats a vertex"
            );
            let [a, b, c] = t.map(|i| shape.vertices[i as usize]);
            assert!(
                (b - a).cross(&(c - a)).norm() > 1e-9 * diag * diag,
                "{name}: triangle {k} is degenerate"
            );
            for e in 0..3 {
                used[t[e] as usize] = true;
                *directed.entry((t[e], t[(e + 1) % 3])).or_insert(0) += 1;
            }
        }
        assert!(used.iter().all(|&u| u), "{name}: unused vertex");
        for (&(a, b), &count) in &directed {
            assert_eq!(
                count, 1,
                "{name}: directed edge {a}->{b} used {count} times"
            );
            assert_eq!(
                directed.get(&(b, a)),
                Some(&1),
                "{name}: edge {a}->{b} has no opposite"
            );
        }
        // One shell: with consistent orientation, a positive volume then means outward normals.
        let mut component: Vec<usize> = (0..n).collect();
        fn root(c: &mut [usize], mut i: usize) -> usize {
            while c[i] != i {
                c[i] = c[c[i]];
                i = c[i];
            }
            i
        }
        for t in &shape.triangles {
            for e in 0..3 {
                let (a, b) = (
                    root(&mut component, t[e] as usize),
                    root(&mut component, t[(e + 1) % 3] as usize),
                );
                component[a] = b;
            }
        }
        let roots: HashSet<usize> = (0..n).map(|i| root(&mut component, i)).collect();
        assert_eq!(roots.len(), 1, "{name}: several shells");
        assert!(divergence(&shape).0 > 0.0, "{name}: inward");
        // Euler characteristic of a sphere: V - E + F = 2.
        assert_eq!(
            n as i64 - directed.len() as i64 / 2 + shape.triangles.len() as i64,
            2,
            "{name}: not a sphere"
        );
    }
}

/// Exactly (robust `orient3d`) for shapes with exactly representable planes; the regular
/// polygons' irrational coordinates make their side quads non-planar by rounding, so a vertex may
/// be in front of a triangle by at most 1e-12 of the part's size.
#[test]
fn convex_shapes_have_every_vertex_behind_every_triangle() {
    for shape in all_shapes().iter().filter(|s| !is_profile(s)) {
        let diag = diagonal(shape);
        let c = |p: &Point3<f64>| Coord3D {
            x: p.x,
            y: p.y,
            z: p.z,
        };
        for t in &shape.triangles {
            let [a, b, cc] = t.map(|i| &shape.vertices[i as usize]);
            let area2 = (b - a).cross(&(cc - a)).norm();
            for p in &shape.vertices {
                // orient3d > 0: p lies on the side opposite the counter-clockwise normal; it is
                // six times the tetrahedron's volume, so divided by twice the area a distance.
                let behind = orient3d(c(a), c(b), c(cc), c(p)) / area2;
                assert!(
                    behind >= -1e-12 * diag,
                    "{}: not convex ({behind})",
                    shape.name
                );
            }
        }
    }
}

#[test]
fn derived_volume_and_center_of_mass_match_the_divergence_theorem() {
    for shape in all_shapes()
        .iter()
        .filter(|s| s.known.mass_source == MassSource::Derived)
    {
        let (volume, com) = divergence(shape);
        let diag = diagonal(shape);
        let rel = (volume - shape.known.volume).abs() / volume;
        assert!(
            rel < 1e-12,
            "{}: volume {} vs divergence {volume}",
            shape.name,
            shape.known.volume
        );
        let off = (com - Vector3::from(shape.known.center_of_mass)).norm();
        assert!(
            off < 1e-12 * diag,
            "{}: com {:?} vs divergence {com:?}",
            shape.name,
            shape.known.center_of_mass
        );
    }
}

#[test]
fn closed_forms_give_the_hand_computed_numbers() {
    let b = shapes::bundle();
    let get = |n: &str| b.iter().find(|s| s.name == n).unwrap().known.clone();
    assert_eq!(get("cube").volume, 8000.0);
    assert_eq!(get("box_1x2x3").volume, 6000.0);
    assert_eq!(get("box_1x2x3").center_of_mass, [5.0, 10.0, 15.0]);
    // 30³ / (6√2) = 4500 / √2 = 2250√2.
    assert!((get("regular_tetrahedron").volume - 2250.0 * 2f64.sqrt()).abs() < 1e-9);
    // Equilateral triangle of circumradius 15: area 3√3/4 · 15², times 40.
    assert!((get("triangular_prism").volume - 3.0 * 3f64.sqrt() / 4.0 * 225.0 * 40.0).abs() < 1e-9);
    // Regular hexagon of side 15: 6 equilateral triangles, 6·(√3/4)·225, times 20.
    assert!((get("hexagonal_prism").volume - 6.0 * 3f64.sqrt() / 4.0 * 225.0 * 20.0).abs() < 1e-9);
    assert_eq!(get("wedge").volume, 30.0 * 20.0 / 2.0 * 25.0);
    assert_eq!(get("square_pyramid").center_of_mass, [0.0, 0.0, 5.0]);
    // Square frustum 30 → 15 over 20: A1 = 900, A2 = 225, √(A1A2) = 450; V = 20/3·1575 = 10500,
    // zg = 20·(900 + 900 + 675) / (4·1575) = 55/7.
    let f = get("square_frustum");
    assert!((f.volume - 10500.0).abs() < 1e-9);
    assert!((f.center_of_mass[2] - 55.0 / 7.0).abs() < 1e-12);
    // L 40 × 30, 8 thick: rectangles 40×8 (centroid (20, 4)) and 8×22 (centroid (4, 19)):
    // A = 320 + 176 = 496, x = (6400 + 704)/496, z = (1280 + 3344)/496.
    let l = get("l_bracket");
    assert!((l.volume - 496.0 * 20.0).abs() < 1e-9);
    assert!((l.center_of_mass[0] - 7104.0 / 496.0).abs() < 1e-12);
    assert!((l.center_of_mass[2] - 4624.0 / 496.0).abs() < 1e-12);
    // T: flange 40×8 at z 22..30 (centroid 26), stem 10×22 (centroid 11): A = 320 + 220 = 540,
    // z = (320·26 + 220·11)/540 = 10740/540.
    let t = get("t_profile");
    assert!((t.volume - 540.0 * 20.0).abs() < 1e-9);
    assert!((t.center_of_mass[2] - 10740.0 / 540.0).abs() < 1e-12);
    // Three steps 15 × 10: columns 30, 20, 10 high: A = 900, x = (450·7.5 + 300·22.5 + 150·37.5)/900.
    let s = get("stepped_block");
    assert!((s.volume - 900.0 * 30.0).abs() < 1e-9);
    assert!((s.center_of_mass[0] - (3375.0 + 6750.0 + 5625.0) / 900.0).abs() < 1e-12);
    assert!(
        (s.center_of_mass[2] - (450.0 * 15.0 + 300.0 * 10.0 + 150.0 * 5.0) / 900.0).abs() < 1e-12
    );
}

#[test]
fn known_counts_of_the_bundle_are_the_issue_s() {
    let expected = [
        ("cube", Some(6), Some(24)),
        ("box_1x2x3", Some(6), Some(4)),
        ("box_1x1x2", Some(6), Some(8)),
        ("regular_tetrahedron", Some(4), Some(12)),
        ("triangular_prism", Some(5), Some(6)),
        ("hexagonal_prism", Some(8), Some(12)),
        ("square_pyramid", Some(5), Some(4)),
        ("square_frustum", Some(6), Some(4)),
        ("wedge", Some(5), Some(1)),
    ];
    let b = shapes::bundle();
    for (name, stable, order) in expected {
        let s = b.iter().find(|s| s.name == name).unwrap();
        assert_eq!(
            (s.known.stable_faces, s.known.rotation_group_order),
            (stable, order),
            "{name}"
        );
    }
}

fn cross2(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Andrew's monotone chain: the convex hull counter-clockwise, collinear points dropped.
fn hull2(mut points: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    points.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)));
    let chain = |iter: &mut dyn Iterator<Item = &Vector2<f64>>| {
        let mut h: Vec<Vector2<f64>> = Vec::new();
        for &p in iter {
            while h.len() >= 2 && cross2(h[h.len() - 1] - h[h.len() - 2], p - h[h.len() - 2]) <= 0.0
            {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
        h
    };
    let mut lower = chain(&mut points.iter());
    lower.extend(chain(&mut points.iter().rev()));
    lower
}

/// Stable resting faces, brute force: every plane through three vertices with all vertices on
/// one side is a supporting plane of the hull, and a convex polyhedron has one face per outward
/// normal. The centre of mass projects strictly inside a face iff it is strictly inside the 2D
/// hull of the vertices on that plane. O(n⁴), independent of any hull code (parry's quickhull
/// returns a broken hull for the stepped block, whose step corners are collinear on a hull face).
/// `None` when a face is marginal (the centre within 1e-7 of the size from its boundary).
fn stable_faces_from_hull(shape: &Shape, com: Vector3<f64>) -> Option<usize> {
    let diag = diagonal(shape);
    let hv: Vec<Vector3<f64>> = shape.vertices.iter().map(|p| p.coords).collect();
    let mut normals: Vec<Vector3<f64>> = Vec::new();
    for (i, a) in hv.iter().enumerate() {
        for (j, b) in hv.iter().enumerate().skip(i + 1) {
            for c in hv.iter().skip(j + 1) {
                let n = (b - a).cross(&(c - a));
                if n.norm() < 1e-9 * diag * diag {
                    continue;
                }
                let n = n.normalize();
                let side: Vec<f64> = hv.iter().map(|p| (p - a).dot(&n)).collect();
                let n = if side.iter().all(|&d| d <= 1e-9 * diag) {
                    n
                } else if side.iter().all(|&d| d >= -1e-9 * diag) {
                    -n
                } else {
                    continue;
                };
                if !normals.iter().any(|m| (m - n).norm() < 1e-9) {
                    normals.push(n);
                }
            }
        }
    }
    let mut stable = 0;
    for n in normals {
        let offset = hv
            .iter()
            .map(|p| p.dot(&n))
            .fold(f64::NEG_INFINITY, f64::max);
        let u = n
            .cross(&if n.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            })
            .normalize();
        let v = n.cross(&u);
        let on_plane: Vec<Vector2<f64>> = hv
            .iter()
            .filter(|p| (p.dot(&n) - offset).abs() < 1e-9 * diag)
            .map(|p| Vector2::new(p.dot(&u), p.dot(&v)))
            .collect();
        let polygon = hull2(on_plane);
        let g = Vector2::new(com.dot(&u), com.dot(&v));
        let m = polygon.len();
        let min_distance = (0..m)
            .map(|i| {
                let (a, b) = (polygon[i], polygon[(i + 1) % m]);
                cross2(b - a, g - a) / (b - a).norm()
            })
            .fold(f64::INFINITY, f64::min);
        if min_distance.abs() <= 1e-7 * diag {
            return None;
        }
        // The polygon is counter-clockwise in (u, v); inside is to the left of every edge.
        if min_distance > 0.0 {
            stable += 1;
        }
    }
    Some(stable)
}

#[test]
fn derived_stable_face_counts_match_an_independent_hull_analysis() {
    let mut checked = 0;
    for shape in all_shapes() {
        if let Some(known) = shape.known.stable_faces {
            let (_, com) = divergence(&shape);
            assert_eq!(
                stable_faces_from_hull(&shape, com),
                Some(known),
                "{}: {}",
                shape.name,
                shape.known.note
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 12 + variants().len());
}

/// Order of the group of proper rotations about `com` mapping the vertex set onto itself, by
/// trying every image of a reference pair of vertices. For convex shapes the vertex set
/// determines the solid; for the profile extrusions the only vertex-set symmetries are those of
/// the profile, which are those of the solid.
fn rotation_group_order(shape: &Shape, com: Vector3<f64>) -> usize {
    let tol = 1e-9 * diagonal(shape);
    let rel: Vec<Vector3<f64>> = shape.vertices.iter().map(|p| p.coords - com).collect();
    let a = *rel
        .iter()
        .max_by(|p, q| p.norm().total_cmp(&q.norm()))
        .unwrap();
    let b = *rel
        .iter()
        .max_by(|p, q| a.cross(p).norm().total_cmp(&a.cross(q).norm()))
        .unwrap();
    let frame = |a: Vector3<f64>, b: Vector3<f64>| {
        let e1 = a.normalize();
        let e2 = (b - e1 * b.dot(&e1)).normalize();
        Matrix3::from_columns(&[e1, e2, e1.cross(&e2)])
    };
    let from = frame(a, b);
    let mut order = 0;
    for &a2 in &rel {
        for &b2 in &rel {
            if (a2.norm() - a.norm()).abs() > tol
                || (b2.norm() - b.norm()).abs() > tol
                || (a2.dot(&b2) - a.dot(&b)).abs() > tol * a.norm()
            {
                continue;
            }
            let r = frame(a2, b2) * from.transpose();
            if rel
                .iter()
                .all(|p| rel.iter().any(|q| (r * p - q).norm() < tol))
            {
                order += 1;
            }
        }
    }
    order
}

#[test]
fn derived_rotation_group_orders_match_a_brute_force_search() {
    let mut checked = 0;
    for shape in all_shapes() {
        if let Some(known) = shape.known.rotation_group_order {
            let (_, com) = divergence(&shape);
            assert_eq!(rotation_group_order(&shape, com), known, "{}", shape.name);
            checked += 1;
        }
    }
    assert_eq!(checked, 12 + variants().len());
}

#[test]
fn random_polyhedra_are_on_the_grid_and_their_computed_mass_matches_parry() {
    for shape in shapes::bundle()
        .iter()
        .filter(|s| s.name.starts_with("random_"))
    {
        assert_eq!(shape.known.mass_source, MassSource::Computed);
        assert_eq!(
            (shape.known.stable_faces, shape.known.rotation_group_order),
            (None, None)
        );
        for p in &shape.vertices {
            for c in p.iter() {
                let scaled = c * (1u64 << 20) as f64;
                assert_eq!(scaled, scaled.round(), "{}: {c} off the grid", shape.name);
                assert!(c.abs() <= shapes::RANDOM_SIZE);
            }
        }
        let points: Vec<Vector> = shape
            .vertices
            .iter()
            .map(|p| Vector::new(p.x, p.y, p.z))
            .collect();
        let poly = parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&points).expect("hull");
        let mp = parry3d_f64::mass_properties::MassProperties::from_convex_polyhedron(
            1.0,
            poly.points(),
            &poly.to_trimesh().1,
        );
        let diag = diagonal(shape);
        assert!(
            (mp.mass() - shape.known.volume).abs() < 1e-10 * shape.known.volume,
            "{}",
            shape.name
        );
        let c = mp.local_com;
        let off = (Vector3::new(c.x, c.y, c.z) - Vector3::from(shape.known.center_of_mass)).norm();
        assert!(off < 1e-10 * diag, "{}: com off by {off}", shape.name);
    }
}

#[test]
fn random_convex_is_a_function_of_its_seed() {
    let a = shapes::random_convex(7, 20).unwrap();
    assert_eq!(a, shapes::random_convex(7, 20).unwrap());
    assert_ne!(a.vertices, shapes::random_convex(8, 20).unwrap().vertices);
    assert!(a.vertices.len() <= 20 && a.vertices.len() >= 4);
}

#[test]
fn invalid_parameters_are_reported_with_their_value() {
    let cases = [
        (shapes::cube(0.0), "side"),
        (shapes::box_(1.0, f64::NAN, 1.0), "b"),
        (shapes::prism(2, 1.0, 1.0), "n_sides"),
        (shapes::square_frustum(2.0, 2.0, 1.0), "top"),
        (shapes::l_bracket(10.0, 5.0, 5.0, 1.0), "thickness"),
        (shapes::t_profile(10.0, 2.0, 10.0, 5.0, 1.0), "stem_width"),
        (shapes::stepped_block(1, 1.0, 1.0, 1.0), "steps"),
        (shapes::random_convex(0, 3), "n_points"),
    ];
    for (result, expected) in cases {
        match result {
            Err(ShapesError::InvalidParameter { parameter, .. }) => assert_eq!(parameter, expected),
            other => panic!("expected InvalidParameter({expected}), got {other:?}"),
        }
    }
}

#[test]
fn write_bundle_reports_the_path_it_cannot_write() {
    let dir =
        std::env::temp_dir().join(format!("sensorless-shapes-blocked-{}", std::process::id()));
    std::fs::write(&dir, b"a file, not a directory").unwrap();
    let err = shapes::write_bundle(&dir.join("bundled")).unwrap_err();
    std::fs::remove_file(&dir).unwrap();
    match err {
        ShapesError::Io { path, .. } => assert_eq!(path, dir.join("bundled")),
        other => panic!("expected Io, got {other:?}"),
    }
}

fn parse_obj(text: &str) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.map(|s| s.parse().unwrap()).collect();
                v.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let c: Vec<u32> = it.map(|s| s.parse::<u32>().unwrap() - 1).collect();
                f.push([c[0], c[1], c[2]]);
            }
            _ => {}
        }
    }
    (v, f)
}

/// The committed files are exactly what `write_bundle` produces now, and nothing else is there.
/// If the geometry changes on purpose, regenerate with `cargo run --example generate_datasets`.
#[test]
fn committed_bundled_datasets_are_reproduced_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("sensorless-shapes-{}", std::process::id()));
    let written = shapes::write_bundle(&dir).unwrap();
    let committed = datasets().join("bundled");
    let mut names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for (path, name) in written.iter().zip(&names) {
        let fresh = std::fs::read(path).unwrap();
        let old = std::fs::read(committed.join(name))
            .unwrap_or_else(|e| panic!("datasets/bundled/{name}: {e}"));
        assert!(
            fresh == old,
            "datasets/bundled/{name} differs from a fresh generation"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
    let mut present: Vec<String> = std::fs::read_dir(&committed)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    present.sort();
    names.sort();
    assert_eq!(present, names, "extra or missing files in datasets/bundled");
}

#[test]
fn obj_text_reads_back_to_the_same_numbers_and_manifest_matches() {
    let committed = datasets().join("bundled");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(committed.join(shapes::MANIFEST_FILE)).unwrap(),
    )
    .unwrap();
    let entries = manifest["shapes"].as_array().unwrap();
    let bundle = shapes::bundle();
    assert_eq!(entries.len(), bundle.len());
    for (entry, shape) in entries.iter().zip(&bundle) {
        assert_eq!(entry["name"], shape.name.as_str());
        let text =
            std::fs::read_to_string(committed.join(entry["file"].as_str().unwrap())).unwrap();
        assert!(text.starts_with(&format!("# sensorless bundled shape: {}\n", shape.name)));
        let (v, f) = parse_obj(&text);
        assert_eq!(
            (v, f),
            (shape.vertices.clone(), shape.triangles.clone()),
            "{}",
            shape.name
        );
        let volume = entry["known"]["volume"].as_f64().unwrap();
        assert!(
            (volume - shape.known.volume).abs() <= 1e-15 * volume,
            "{}",
            shape.name
        );
        assert_eq!(
            entry["known"]["stable_faces"].as_u64(),
            shape.known.stable_faces.map(|n| n as u64)
        );
    }
}

/// The paper's example part: its vertex average is the centre of gravity the paper's tables use
/// (`../shared/reference/hexahedron.md`).
#[test]
fn paper_hexahedron_has_the_documented_vertex_average() {
    let path = datasets().join("paper/hexahedron.obj");
    let text = std::fs::read_to_string(&path).unwrap();
    let (v, _) = parse_obj(&text);
    assert_eq!(v.len(), 8);
    let avg = v.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / 8.0;
    let expected = Vector3::new(5.395418, 2.286480, 2.004902);
    assert!((avg - expected).norm() < 1e-6, "vertex average {avg:?}");
    let reference =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/hexahedron.obj");
    if let Ok(original) = std::fs::read(reference) {
        assert_eq!(
            text.as_bytes(),
            original,
            "datasets/paper/hexahedron.obj is not a byte copy"
        );
    }
}

/// The crate's own reader accepts every committed file as one closed shell without welding or
/// flipping anything (an independent validator of the same conventions).
#[test]
fn committed_files_pass_the_mesh_reader_unchanged() {
    let tol = sensorless::Tolerances::default();
    for shape in shapes::bundle() {
        let path = datasets()
            .join("bundled")
            .join(format!("{}.obj", shape.name));
        let mesh =
            sensorless::mesh::read_mesh(&path, sensorless::mesh::UnitsChoice::AsInFile, &tol)
                .unwrap_or_else(|e| panic!("{}: {e}", shape.name));
        assert_eq!(mesh.shells, 1, "{}", shape.name);
        assert_eq!(mesh.vertices, shape.vertices, "{}", shape.name);
        assert_eq!(
            mesh.triangles, shape.triangles,
            "{}: {:?}",
            shape.name, mesh.warnings
        );
    }
}

mod properties {
    //! The closed forms over their whole parameter ranges, against the same independent
    //! computations; marginal cases (a tie in the hull analysis) are skipped.

    use super::*;
    use proptest::prelude::*;

    fn check(shape: &Shape) -> Result<(), TestCaseError> {
        let (volume, com) = divergence(shape);
        let diag = diagonal(shape);
        prop_assert!(
            (volume - shape.known.volume).abs() < 1e-11 * volume,
            "{}",
            shape.known.note
        );
        let off = (com - Vector3::from(shape.known.center_of_mass)).norm();
        prop_assert!(off < 1e-11 * diag, "{}", shape.known.note);
        if let (Some(hull), Some(known)) =
            (stable_faces_from_hull(shape, com), shape.known.stable_faces)
        {
            prop_assert_eq!(hull, known, "{}", shape.known.note);
        }
        if let Some(order) = shape.known.rotation_group_order {
            prop_assert_eq!(rotation_group_order(shape, com), order);
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn frusta(n in 3usize..9, rb in 1.0f64..50.0, rt in 1.0f64..50.0, h in 0.5f64..50.0) {
            prop_assume!((rb - rt).abs() > 1e-3);
            check(&shapes::frustum(n, rb, rt, h).unwrap())?;
        }

        #[test]
        fn square_frusta(b in 1.0f64..50.0, t in 1.0f64..50.0, h in 0.5f64..50.0) {
            prop_assume!((b - t).abs() > 1e-3);
            check(&shapes::square_frustum(b, t, h).unwrap())?;
        }

        #[test]
        fn pyramids_wedges_prisms(a in 1.0f64..50.0, b in 1.0f64..50.0, c in 1.0f64..50.0, n in 3usize..10) {
            check(&shapes::square_pyramid(a, b).unwrap())?;
            check(&shapes::wedge(a, b, c).unwrap())?;
            check(&shapes::prism(n, a, b).unwrap())?;
            check(&shapes::box_(a, b, c).unwrap())?;
        }

        #[test]
        fn l_brackets(a in 2.0f64..60.0, b in 2.0f64..60.0, f in 0.05f64..0.95, d in 1.0f64..40.0) {
            check(&shapes::l_bracket(a, b, f * a.min(b), d).unwrap())?;
        }

        #[test]
        fn t_profiles(w in 2.0f64..60.0, fs in 0.05f64..0.95, h in 2.0f64..60.0, ft in 0.05f64..0.95, d in 1.0f64..40.0) {
            check(&shapes::t_profile(w, ft * h, fs * w, h, d).unwrap())?;
        }

        #[test]
        fn stepped_blocks(n in 2usize..8, tr in 1.0f64..30.0, ri in 1.0f64..30.0, d in 1.0f64..40.0) {
            check(&shapes::stepped_block(n, tr, ri, d).unwrap())?;
        }

        #[test]
        fn random_convex_meshes_are_closed_convex_and_carry_their_own_mass(seed in any::<u64>(), n in 4usize..60) {
            let shape = shapes::random_convex(seed, n).unwrap();
            let (volume, com) = divergence(&shape);
            prop_assert!((volume - shape.known.volume).abs() < 1e-11 * volume);
            prop_assert!((com - Vector3::from(shape.known.center_of_mass)).norm() < 1e-11 * diagonal(&shape));
            let mut directed = HashSet::new();
            for t in &shape.triangles {
                for e in 0..3 {
                    prop_assert!(directed.insert((t[e], t[(e + 1) % 3])));
                }
            }
            prop_assert!(directed.iter().all(|&(a, b)| directed.contains(&(b, a))));
            let c = |p: &Point3<f64>| Coord3D { x: p.x, y: p.y, z: p.z };
            for t in &shape.triangles {
                let [a, b, cc] = t.map(|i| &shape.vertices[i as usize]);
                // Grid points in general position: the hull must be exactly convex.
                prop_assert!(shape.vertices.iter().all(|p| orient3d(c(a), c(b), c(cc), c(p)) >= 0.0));
            }
        }
    }
}
