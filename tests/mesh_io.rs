//! Mesh input end to end: the broken-file corpus in `tests/data/` (written by
//! `tests/data/make_corpus.py`; each file's expected numbers are derived in the comments there and
//! below), writer/reader round trips, and every real mesh of `../shared/datasets/real`.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use sensorless::mesh::{
    mesh_from_triangles, read_mesh, read_mesh_with, write_obj, write_off, write_ply,
    write_stl_ascii, write_stl_binary, Mesh, MeshError, PlyEncoding, ReadOptions, Units,
    UnitsChoice,
};
use sensorless::Tolerances;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read(name: &str) -> Result<Mesh, MeshError> {
    read_mesh(&data(name), UnitsChoice::AsInFile, &Tolerances::default())
}

/// Reads a corpus file that must fail; checks the kind and that the message starts with the path.
fn fails(name: &str, kind: &str) -> String {
    let e = read(name).expect_err(name);
    assert_eq!(e.kind(), kind, "{e}");
    let msg = e.to_string();
    let prefix = format!("{}: ", data(name).display());
    assert!(msg.starts_with(&prefix), "{msg}");
    msg[prefix.len()..].to_string()
}

/// Enclosed volume by the divergence theorem, Σ a·(b×c)/6, written here independently of the
/// library.
fn volume(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].coords);
            a.dot(&b.cross(&c))
        })
        .sum::<f64>()
        / 6.0
}

// ---- broken-file corpus --------------------------------------------------------------------

#[test]
fn open_mesh_names_count_and_first_edge() {
    // The cube lacks triangle (3, 7, 5): its edges 5-7, 3-7, 3-5 are each left with one triangle.
    // The earliest triangle on one of them is triangle 3 = (5, 7, 6), traversing 5 → 7, whose
    // midpoint is ((1,0,1) + (1,1,1)) / 2. Counted from 0 here; the OBJ file counts from 1, as
    // the message does: vertices 6 and 8.
    assert_eq!(
        fails("open_mesh.obj", "open_mesh"),
        "open mesh: 3 boundary edges, first between vertices 6 and 8 at (1.00, 0.50, 1.00) (counted from 1, as in the file)"
    );
}

#[test]
fn non_manifold_names_the_edge_and_its_triangles() {
    // Two tetrahedra share the edge (0,0,0)-(1,0,0): 2 + 2 triangles on it.
    let msg = fails("non_manifold.obj", "non_manifold");
    assert!(
        msg.contains(
            "at (0.50, 0.00, 0.00): shared by 4 triangles (1 such edges; vertices counted from 1"
        ),
        "{msg}"
    );
}

#[test]
fn flipped_face_is_inconsistent_orientation() {
    // Triangle 3 flipped to (5, 6, 7): each of its 3 edges is now traversed in the same direction
    // by its neighbour; the earliest neighbour is triangle 2 = (4, 5, 6) on edge 5 → 6 (from 0;
    // the OBJ file and the message count from 1).
    let msg = fails("flipped_face.obj", "inconsistent_orientation");
    assert!(msg.contains("edge between vertices 6 and 7"), "{msg}");
    assert!(
        msg.contains("triangles 3 and 4 (3 such edges; vertices and triangles counted from 1"),
        "{msg}"
    );
}

#[test]
fn inverted_mesh_is_flipped_with_a_warning() {
    let m = read("inverted.off").unwrap();
    assert!((volume(&m.vertices, &m.triangles) - 1.0).abs() < 1e-12);
    assert!(
        m.warnings.iter().any(|w| w.contains("inside out")),
        "{:?}",
        m.warnings
    );
    assert_eq!(m.shells, 1);
}

#[test]
fn nan_coordinate_names_the_vertex() {
    assert_eq!(fails("nan.obj", "non_finite"), "coordinate NaN at vertex 5");
}

#[test]
fn empty_file() {
    // Every format gives one answer for a file of 0 bytes.
    assert_eq!(fails("empty.obj", "empty"), "empty file (0 bytes)");
}

#[test]
fn truncated_binary_stl_gives_sizes() {
    // 1200 triangles need 84 + 50 × 1200 = 60084 bytes; the file was cut at 4000.
    assert_eq!(
        fails("truncated.stl", "truncated"),
        "truncated binary STL: header says 1200 triangles (60084 bytes), file has 4000 bytes"
    );
}

#[test]
fn truncated_ascii_ply_gives_counts_and_line() {
    // 10 header lines, 8 vertex lines, 5 face lines: data stops at line 23, before face 5.
    assert_eq!(
        fails("truncated_ascii.ply", "truncated"),
        "truncated ASCII PLY: header says 8 vertices and 12 faces, data ends at line 23 inside face 5 (vertex_indices)"
    );
}

#[test]
fn binary_ply_both_endians() {
    // Cubes scaled by 2 and 3: volumes 8 and 27.
    for (name, side) in [
        ("cube_big_endian.ply", 2.0),
        ("cube_little_endian.ply", 3.0),
    ] {
        let m = read(name).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12), "{name}");
        assert!(
            (volume(&m.vertices, &m.triangles) - side * side * side).abs() < 1e-12,
            "{name}"
        );
        assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
    }
}

#[test]
fn flat_square_is_coplanar() {
    let msg = fails("flat.obj", "coplanar");
    assert!(
        msg.starts_with("all points coplanar (max distance 0 from the best plane"),
        "{msg}"
    );
}

#[test]
fn single_triangle_has_too_few_points() {
    let msg = fails("too_few_points.obj", "too_few_points");
    assert!(msg.contains("3 distinct vertices"), "{msg}");
}

#[test]
fn out_of_range_index_names_line() {
    assert_eq!(
        fails("bad_index.obj", "index_out_of_range"),
        "line 17: face index 12 out of range (9 vertices)"
    );
}

#[test]
fn two_shells_add_volumes() {
    let m = read("two_shells.obj").unwrap();
    assert_eq!(m.shells, 2);
    // Unit cube plus a cube of side 2.
    assert!((volume(&m.vertices, &m.triangles) - 9.0).abs() < 1e-12);
}

#[test]
fn unknown_extension_and_missing_file() {
    assert!(fails("cube.xyz", "unknown_format").contains("\"xyz\""));
    let e = read("no_such_file.obj").unwrap_err();
    assert_eq!(e.kind(), "io");
}

#[test]
fn stl_detected_by_content() {
    let m = read("ascii.stl").unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (4, 4));
    assert!((volume(&m.vertices, &m.triangles) - 1.0 / 6.0).abs() < 1e-15);
    let m = read("solid_header.stl").unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12));
    assert!((volume(&m.vertices, &m.triangles) - 1.0).abs() < 1e-12);
}

#[test]
fn triangle_limit_is_checked_before_reading() {
    let tol = Tolerances::default();
    let opts = ReadOptions::default().max_triangles(11);
    let e = read_mesh_with(&data("solid_header.stl"), &opts, &tol).unwrap_err();
    assert_eq!(e.kind(), "too_large");
    assert!(
        e.to_string()
            .ends_with("mesh too large: 12 triangles exceeds the limit 11"),
        "{e}"
    );
    // A header count beyond the file's size is a truncation (the bytes are already read, so the
    // size is the fact), reported before anything is allocated for the count.
    let opts = ReadOptions::default().max_triangles(1000);
    let e = read_mesh_with(&data("truncated.stl"), &opts, &tol).unwrap_err();
    assert_eq!(e.kind(), "truncated", "{e}");
    assert!(
        e.to_string()
            .ends_with("header says 1200 triangles (60084 bytes), file has 4000 bytes"),
        "{e}"
    );
}

#[test]
fn units_choices_never_rescale() {
    let tol = Tolerances::default();
    let cube = data("solid_header.stl");
    let plain = read_mesh(&cube, UnitsChoice::AsInFile, &tol).unwrap();
    assert_eq!(plain.units, Units::AsInFile);
    let mm = read_mesh(&cube, UnitsChoice::Declared(Units::Mm), &tol).unwrap();
    assert_eq!(mm.units, Units::Mm);
    assert_eq!(mm.vertices, plain.vertices);
    // Diagonal √3 < 2: metres, with a warning that it is a guess.
    let auto = read_mesh(&cube, UnitsChoice::Auto, &tol).unwrap();
    assert_eq!(auto.units, Units::M);
    assert_eq!(auto.vertices, plain.vertices);
    assert!(auto.warnings.iter().any(|w| w.contains("guessed")));
    // Side 3: diagonal 3√3 ≈ 5.2, ambiguous.
    let auto = read_mesh(&data("cube_little_endian.ply"), UnitsChoice::Auto, &tol).unwrap();
    assert_eq!(auto.units, Units::AsInFile);
    assert!(auto
        .warnings
        .iter()
        .any(|w| w.contains("could not be guessed")));
}

// ---- round trips ---------------------------------------------------------------------------

/// An octahedron with irrational, unround coordinates (so that printing must be exact), and a
/// second one whose coordinates are f32-exact (for STL).
fn octahedron(f32_exact: bool) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (a, b, c) = if f32_exact {
        (0.75, 1.5, 2.25)
    } else {
        (2f64.sqrt(), 1.0 / 3.0, std::f64::consts::PI)
    };
    let o = if f32_exact {
        [0.5, -0.25, 8.0]
    } else {
        [0.1, 0.2, 0.3]
    };
    let v = vec![
        Point3::new(o[0] + a, o[1], o[2]),
        Point3::new(o[0] - a, o[1], o[2]),
        Point3::new(o[0], o[1] + b, o[2]),
        Point3::new(o[0], o[1] - b, o[2]),
        Point3::new(o[0], o[1], o[2] + c),
        Point3::new(o[0], o[1], o[2] - c),
    ];
    // Outward: for each octant (sx, sy, sz), the triangle (x, y, z) is counter-clockwise seen
    // from outside when sx·sy·sz > 0, else reversed.
    let mut t = Vec::new();
    for (x, sx) in [(0, 1), (1, -1)] {
        for (y, sy) in [(2, 1), (3, -1)] {
            for (z, sz) in [(4, 1), (5, -1)] {
                t.push(if sx * sy * sz > 0 {
                    [x, y, z]
                } else {
                    [x, z, y]
                });
            }
        }
    }
    (v, t)
}

fn round_trip(name: &str, bytes: &[u8]) -> Mesh {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, bytes).unwrap();
    read_mesh(&path, UnitsChoice::AsInFile, &Tolerances::default()).unwrap()
}

#[test]
fn writers_round_trip_through_readers() {
    let (v, t) = octahedron(false);
    // Volume of an octahedron with half-axes a, b, c: 4abc/3.
    let expected = 4.0 * 2f64.sqrt() / 3.0 * std::f64::consts::PI / 3.0;
    assert!(
        (volume(&v, &t) - expected).abs() < 1e-12,
        "fixture is outward"
    );
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    let mut b = Vec::new();
    write_obj(&v, &t, "octahedron\nsecond line", &mut b).unwrap();
    cases.push(("rt.obj", b));
    let mut b = Vec::new();
    write_off(&v, &t, "octahedron", &mut b).unwrap();
    cases.push(("rt.off", b));
    for (name, enc) in [
        ("rt_ascii.ply", PlyEncoding::Ascii),
        ("rt_le.ply", PlyEncoding::BinaryLittleEndian),
        ("rt_be.ply", PlyEncoding::BinaryBigEndian),
    ] {
        let mut b = Vec::new();
        write_ply(&v, &t, "octahedron", enc, &mut b).unwrap();
        cases.push((name, b));
    }
    for (name, bytes) in &cases {
        let m = round_trip(name, bytes);
        assert_eq!(m.vertices, v, "{name}");
        assert_eq!(m.triangles, t, "{name}");
    }

    // STL has no vertex list: welding numbers vertices by first use, so compare triangle corners.
    let corners = |v: &[Point3<f64>], t: &[[u32; 3]]| -> Vec<[Point3<f64>; 3]> {
        t.iter().map(|tri| tri.map(|i| v[i as usize])).collect()
    };
    let mut ascii_stl = Vec::new();
    write_stl_ascii(&v, &t, "octahedron", &mut ascii_stl).unwrap();
    let m = round_trip("rt_ascii.stl", &ascii_stl);
    assert_eq!(corners(&m.vertices, &m.triangles), corners(&v, &t));

    // Binary STL stores f32: exact for f32-representable coordinates.
    let (v, t) = octahedron(true);
    let mut b = Vec::new();
    write_stl_binary(&v, &t, "solid-looking header", &mut b).unwrap();
    assert_eq!(b.len(), 84 + 50 * t.len());
    let m = round_trip("rt_bin.stl", &b);
    assert_eq!(corners(&m.vertices, &m.triangles), corners(&v, &t));

    // Deterministic bytes.
    let mut again = Vec::new();
    write_stl_binary(&v, &t, "solid-looking header", &mut again).unwrap();
    assert_eq!(again, b);
}

// ---- real meshes ---------------------------------------------------------------------------

/// Splits one CSV line (RFC 4180 quoting, no embedded newlines).
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match ch {
            '"' if quoted && chars.peek() == Some(&'"') => {
                fields.last_mut().unwrap().push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            c => fields.last_mut().unwrap().push(c),
        }
    }
    fields
}

#[test]
fn every_real_mesh_reads_with_manifest_volume() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/real");
    let Ok(manifest) = std::fs::read_to_string(root.join("MANIFEST.csv")) else {
        println!("skipped: {} not found", root.display());
        return;
    };
    let mut lines = manifest.lines();
    let header = csv_fields(lines.next().unwrap());
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (c_path, c_faces, c_volume, c_bodies) =
        (col("path"), col("n_faces"), col("volume"), col("n_bodies"));
    let tol = Tolerances::default();
    let mut failures = Vec::new();
    let mut times = Vec::new();
    let mut per_10k = Vec::new();
    let mut count = 0;
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f = csv_fields(line);
        let path = root.join(&f[c_path]);
        let faces: usize = f[c_faces].parse().unwrap();
        let expected: f64 = f[c_volume].parse().unwrap();
        let bodies: usize = f[c_bodies].parse().unwrap();
        count += 1;
        let start = std::time::Instant::now();
        let result = read_mesh(&path, UnitsChoice::AsInFile, &tol);
        times.push(start.elapsed().as_secs_f64());
        let m = match result {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{e}"));
                continue;
            }
        };
        // MANIFEST counts the file's faces; triangles that welding collapses are dropped (and
        // said so), so the counts must agree up to exactly the reported number.
        let dropped = faces.saturating_sub(m.triangles.len());
        let reported = format!("{dropped} degenerate triangles dropped");
        if m.triangles.len() > faces
            || (dropped > 0 && !m.warnings.iter().any(|w| w.starts_with(&reported)))
        {
            failures.push(format!(
                "{}: {} triangles, MANIFEST says {faces}; warnings {:?}",
                f[c_path],
                m.triangles.len(),
                m.warnings
            ));
        }
        // Shells are edge-connected components; MANIFEST's bodies may join shells that touch
        // at a vertex, never split one.
        if m.shells < bodies {
            failures.push(format!(
                "{}: {} shells, MANIFEST says {bodies} bodies",
                f[c_path], m.shells
            ));
        }
        per_10k.push(times.last().unwrap() * 1e4 / faces as f64);
        let v = volume(&m.vertices, &m.triangles);
        if ((v - expected) / expected).abs() > 1e-6 {
            failures.push(format!(
                "{}: volume {v}, MANIFEST says {expected}",
                f[c_path]
            ));
        }
    }
    times.sort_by(f64::total_cmp);
    per_10k.sort_by(f64::total_cmp);
    println!(
        "{count} real meshes; read+weld+validate median {:.3} ms, max {:.3} ms; \
         median {:.3} ms per 10k triangles",
        1e3 * times[times.len() / 2],
        1e3 * times[times.len() - 1],
        1e3 * per_10k[per_10k.len() / 2]
    );
    assert_eq!(count, 393, "MANIFEST rows");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Two overlapping closed copies of a 20-unit cube (the second moved by 0.1 along every axis)
/// enclose 16 000 against a hull of about 8 120: rejected as overlapping shells, by name; one
/// copy alone is a part.
#[test]
fn overlapping_shells_are_rejected_by_name() {
    use sensorless::part::{Part, PartError, PartOptions};
    let cube = |o: f64| -> Vec<Point3<f64>> {
        let mut p = Vec::new();
        for x in [0.0, 20.0] {
            for y in [0.0, 20.0] {
                for z in [0.0, 20.0] {
                    p.push(Point3::new(x + o, y + o, z + o));
                }
            }
        }
        p
    };
    // Outward triangles of the cube with vertex index x·4 + y·2 + z.
    let faces: [[u32; 3]; 12] = [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ];
    let one = |shells: usize| {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for k in 0..shells {
            let base = vertices.len() as u32;
            vertices.extend(cube(0.1 * k as f64));
            triangles.extend(
                faces
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        }
        let mesh = mesh_from_triangles(
            PathBuf::from("cubes.obj"),
            vertices,
            triangles,
            Units::AsInFile,
            &Tolerances::default(),
        )
        .expect("closed shells");
        Part::from_mesh(mesh, &PartOptions::default())
    };
    assert!(one(1).is_ok());
    let err = one(2).unwrap_err();
    assert!(matches!(err, PartError::OverlappingShells { .. }), "{err}");
    assert_eq!(err.kind(), "overlapping_shells");
    let PartError::OverlappingShells {
        volume,
        hull_volume,
        ..
    } = err
    else {
        unreachable!()
    };
    assert!((volume - 16_000.0).abs() < 1e-6, "{volume}");
    // The hull is the cube swept along d = (0.1, 0.1, 0.1): 8 000 plus |d| times the area of
    // the cube's shadow across d, 400·√3 (three faces at cos 1/√3 each): 8 000 + 0.1·√3·400·√3.
    assert!((hull_volume - 8_120.0).abs() < 1e-6, "{hull_volume}");
}

/// Coordinates scaled by 1e300 (the diagonal overflows) or 1e-300 (the tolerances underflow)
/// are out of range, by name, not "coplanar" or "empty".
#[test]
fn coordinates_out_of_range_are_named() {
    let tet = |s: f64| {
        let v = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(s, 0.0, 0.0),
            Point3::new(0.0, s, 0.0),
            Point3::new(0.0, 0.0, s),
        ];
        let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        mesh_from_triangles(
            PathBuf::from("tet.obj"),
            v,
            t,
            Units::AsInFile,
            &Tolerances::default(),
        )
    };
    assert!(tet(10.0).is_ok());
    for s in [1e300, 1e-300] {
        let e = tet(s).unwrap_err();
        assert_eq!(e.kind(), "out_of_range", "{s}: {e}");
        assert!(e.to_string().contains("rescale the mesh"), "{e}");
    }
}
