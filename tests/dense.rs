//! Dense meshes (issue 20, bounded resources): a mesh of more vertices than
//! `thinning::DENSE_POINTS` is thinned before its hull is taken, and the analysis of the thinned
//! part is the analysis of the same shape drawn coarsely.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use sensorless::analysis::{analyze, Analysis};
use sensorless::mesh::{mesh_from_triangles, Units};
use sensorless::part::{Part, PartOptions, THINNING_SHARE};
use sensorless::shapes::box_;
use sensorless::thinning::DENSE_POINTS;
use sensorless::Tolerances;

/// The box `[0,a]×[0,b]×[0,c]` with every face drawn as a grid of squares of side about `h`.
fn gridded_box(a: f64, b: f64, c: f64, h: f64) -> Part {
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // Each face as an origin and two edges whose cross product points out of the box.
    let x = Vector3::x() * a;
    let y = Vector3::y() * b;
    let z = Vector3::z() * c;
    let o = Point3::origin();
    let faces = [
        (o, y, x),
        (o + z, x, y),
        (o, x, z),
        (o + y, z, x),
        (o, z, y),
        (o + x, y, z),
    ];
    for (origin, u, v) in faces {
        let nu = (u.norm() / h).ceil() as usize;
        let nv = (v.norm() / h).ceil() as usize;
        let base = vertices.len() as u32;
        for i in 0..=nu {
            for j in 0..=nv {
                vertices.push(origin + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64));
            }
        }
        let at = |i: usize, j: usize| base + (i * (nv + 1) + j) as u32;
        for i in 0..nu {
            for j in 0..nv {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }
    let mesh = mesh_from_triangles(
        PathBuf::from("gridded_box"),
        vertices,
        triangles,
        Units::AsInFile,
        &Tolerances::default(),
    )
    .expect("a closed box");
    Part::from_mesh(mesh, &PartOptions::default()).expect("a part")
}

fn shape_part(shape: sensorless::shapes::Shape) -> Part {
    let mesh = mesh_from_triangles(
        PathBuf::from(shape.name),
        shape.vertices,
        shape.triangles,
        Units::AsInFile,
        &Tolerances::default(),
    )
    .expect("a closed shape");
    Part::from_mesh(mesh, &PartOptions::default()).expect("a part")
}

/// Stable faces as (outward normal, solid-angle and Gauss-map probabilities), sorted by normal.
fn poses(a: &Analysis) -> Vec<([f64; 3], f64, f64)> {
    let mut p: Vec<([f64; 3], f64, f64)> = a
        .stable_poses
        .iter()
        .map(|p| {
            (
                p.normal.map(|c| (c * 1e6).round() / 1e6),
                p.probability.solid_angle.unwrap(),
                p.probability.gauss_map.unwrap(),
            )
        })
        .collect();
    p.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    p
}

#[test]
fn a_finely_gridded_box_is_thinned_and_analysed_as_the_box() {
    let dense = gridded_box(10.0, 20.0, 30.0, 0.3);
    assert!(dense.mesh.vertices.len() > DENSE_POINTS);
    let how = dense.thinning.expect("a dense mesh is thinned");
    assert_eq!(how.points, dense.mesh.vertices.len());
    assert!(how.kept < how.points / 2, "{how:?}");
    assert!(how.distance <= how.limit);
    assert!((how.limit - THINNING_SHARE * dense.tolerance.surface).abs() < 1e-15);
    // The points all lie on the box's faces, so the thinned hull is the box itself.
    assert!(how.distance < 1e-9, "{how:?}");
    assert_eq!(dense.hull.faces.len(), 6);
    assert!((dense.hull.volume - 6000.0).abs() < 1e-6);

    let coarse = shape_part(box_(10.0, 20.0, 30.0).unwrap());
    assert!(coarse.thinning.is_none());
    let (d, c) = (analyze(&dense), analyze(&coarse));
    let (pd, pc) = (poses(&d), poses(&c));
    assert_eq!(pd.len(), 6);
    assert_eq!(pd.len(), pc.len());
    for (x, y) in pd.iter().zip(&pc) {
        assert_eq!(x.0, y.0);
        assert!(
            (x.1 - y.1).abs() < 1e-9 && (x.2 - y.2).abs() < 1e-9,
            "{x:?} {y:?}"
        );
    }
    let (plan_d, plan_c) = (d.plan.unwrap().result, c.plan.unwrap().result);
    assert_eq!(plan_d.status, plan_c.status);
    assert_eq!(plan_d.length, plan_c.length);
    assert_eq!(plan_d.symmetry_order, plan_c.symmetry_order);
    assert!(d.hull.thinned.is_some() && c.hull.thinned.is_none());
    assert!(d.warnings.iter().any(|w| w.starts_with("dense mesh:")));
}

#[test]
fn a_coarse_mesh_is_not_thinned_and_no_part_tolerance_means_no_thinning() {
    let coarse = shape_part(box_(1.0, 2.0, 3.0).unwrap());
    assert!(coarse.thinning.is_none());
    // A dense mesh at a zero part tolerance keeps every point: nothing may be approximated.
    let dense = gridded_box(10.0, 20.0, 30.0, 0.3);
    let mut options = PartOptions::default();
    options.physical.part = sensorless::tolerance::Length::Relative(0.0);
    let exact = Part::from_mesh(dense.mesh.clone(), &options).expect("a part");
    assert!(exact.thinning.is_none());
    assert_eq!(exact.hull.faces.len(), 6);
}

#[test]
fn a_mesh_over_the_memory_budget_is_refused_as_too_large_before_it_is_read() {
    let dense = gridded_box(10.0, 20.0, 30.0, 0.3);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("grid.stl");
    sensorless::mesh::write_mesh_file(&file, &dense.mesh.vertices, &dense.mesh.triangles, "grid")
        .unwrap();
    let options = PartOptions {
        memory_budget_mib: 1,
        ..PartOptions::default()
    };
    // 1 MiB holds 3,495 triangles at 300 bytes each; the grid has far more.
    assert_eq!(options.max_triangles(), (1 << 20) / 300);
    assert!(dense.mesh.triangles.len() as u64 > options.max_triangles());
    let e = Part::load(&file, &options).unwrap_err();
    assert_eq!(e.kind(), "too_large");
    let message = e.to_string();
    assert!(
        message.contains("grid.stl") && message.contains("--memory-budget"),
        "{message}"
    );
    // The binary STL's header announces the count, so it is refused with the exact number.
    assert!(
        message.contains(&format!("{} triangles", dense.mesh.triangles.len())),
        "{message}"
    );
    // A mesh built in memory is held to the same budget.
    let e = Part::from_mesh(dense.mesh.clone(), &options).unwrap_err();
    assert_eq!(e.kind(), "too_large");
    // Within the default budget the file loads.
    assert!(Part::load(&file, &PartOptions::default()).is_ok());
}
