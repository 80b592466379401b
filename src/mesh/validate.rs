//! Validation of a welded triangle mesh as a closed, consistently oriented solid.
//!
//! Checks, in this order (the first failing one is reported):
//! 1. at least one triangle, indices in range, finite coordinates;
//! 2. welding ([`super::weld`]); triangles that welding made degenerate (a repeated vertex) are
//!    dropped with a warning — if that opens the mesh, step 5 reports the hole;
//! 3. at least 4 distinct vertices, not all within `Tolerances::coplanar_distance` × diagonal of
//!    one plane;
//! 4. edge manifoldness: no edge shared by more than two triangles;
//! 5. closedness: no edge used by only one triangle;
//! 6. consistent orientation: the two triangles on an edge traverse it in opposite directions
//!    (Möbius' edge rule for orientable surfaces);
//! 7. per shell (edge-connected component), the signed volume by the divergence theorem,
//!    `V = Σ a·(b×c)/6` (e.g. Zhang & Chen, *Efficient feature extraction for 2D/3D objects in
//!    mesh representation*, ICIP 2001): a negative shell is inside out and is flipped with a
//!    warning; a shell with `|V| ≤ coplanar_distance × d³` (`d` its own bounding-box diagonal) is
//!    flat and rejected.
//!
//! Edges are matched in O(n) by bucketing them on their lower vertex (a counting sort), so the
//! result and the "first" defect reported (the one on the earliest triangle) are deterministic.
//!
//! Zero-area triangles with three distinct but collinear vertices are kept: they are part of a
//! closed surface's topology (T-junction fillers) and contribute no volume.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};

use super::error::{Location, MeshError, Position};
use super::weld::weld;
use super::{Mesh, Units};
use crate::tolerance::Tolerances;

/// Welds and validates `triangles` over `vertices`; `warnings` are the reader's, carried over.
pub(crate) fn build(
    path: PathBuf,
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
    units: Units,
    tol: &Tolerances,
    mut warnings: Vec<String>,
) -> Result<Mesh, MeshError> {
    if triangles.is_empty() {
        return Err(MeshError::Empty {
            path,
            degenerate: 0,
        });
    }
    // Triangle numbers are packed into 31 bits during edge matching.
    if triangles.len() >= 1 << 31 {
        return Err(MeshError::TooLarge {
            path,
            triangles: triangles.len() as u64,
            limit: (1 << 31) - 1,
        });
    }
    let n = vertices.len();
    let mut used = vec![false; n];
    for (t, tri) in triangles.iter().enumerate() {
        for &i in tri {
            if i as usize >= n {
                return Err(MeshError::IndexOutOfRange {
                    path,
                    at: Location::Triangle(t),
                    index: i64::from(i),
                    vertices: n,
                });
            }
            used[i as usize] = true;
        }
    }
    if let Some((i, p)) = vertices
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        let value = p
            .iter()
            .copied()
            .find(|c| !c.is_finite())
            .unwrap_or(f64::NAN);
        return Err(MeshError::NonFinite {
            path,
            value,
            vertex: i,
        });
    }

    let diagonal = bbox_diagonal(
        vertices
            .iter()
            .zip(&used)
            .filter(|(_, &u)| u)
            .map(|(p, _)| p),
    );
    if !(super::error::MIN_DIAGONAL..=super::error::MAX_DIAGONAL).contains(&diagonal) {
        return Err(MeshError::OutOfRange { path, diagonal });
    }
    let welded = weld(&vertices, &used, tol.weld * diagonal);
    let n_used = used.iter().filter(|&&u| u).count();
    if n_used < n {
        warnings.push(format!("{} unreferenced vertices ignored", n - n_used));
    }
    if welded.vertices.len() < n_used {
        warnings.push(format!(
            "welded {} vertices into {} (distance {:e})",
            n_used,
            welded.vertices.len(),
            tol.weld * diagonal
        ));
    }

    // Remap and drop degenerate triangles; `source[t]` is the input triangle of kept triangle t.
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
    let mut source: Vec<u32> = Vec::with_capacity(triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        let r = tri.map(|i| welded.remap[i as usize]);
        if r[0] != r[1] && r[1] != r[2] && r[0] != r[2] {
            tris.push(r);
            source.push(t as u32);
        }
    }
    let degenerate = triangles.len() - tris.len();
    drop(triangles);
    if degenerate > 0 {
        warnings.push(format!(
            "{degenerate} degenerate triangles dropped after welding"
        ));
    }
    if tris.is_empty() {
        return Err(MeshError::Empty { path, degenerate });
    }
    let (verts, origin) = compact(welded.vertices, welded.origin, &mut tris);

    if verts.len() < 4 {
        return Err(MeshError::TooFewPoints {
            path,
            points: verts.len(),
        });
    }
    let (max_distance, tolerance) = flatness(&verts, tol.coplanar_distance * diagonal);
    if max_distance <= tolerance {
        return Err(MeshError::Coplanar {
            path,
            max_distance,
            tolerance,
        });
    }

    let topo = match edges(&tris, verts.len()) {
        Ok(t) => t,
        Err(defect) => return Err(defect.into_error(path, &verts, &origin, &source)),
    };
    let shells = orient_shells(&path, &verts, &mut tris, &topo, tol, &mut warnings)?;

    Ok(Mesh {
        path,
        vertices: verts,
        triangles: tris,
        units,
        shells,
        warnings,
    })
}

/// Length of the diagonal of the points' axis-aligned bounding box (0 for no points).
pub(crate) fn bbox_diagonal<'a>(points: impl Iterator<Item = &'a Point3<f64>>) -> f64 {
    let mut min = Vector3::repeat(f64::INFINITY);
    let mut max = Vector3::repeat(f64::NEG_INFINITY);
    let mut any = false;
    for p in points {
        min = min.inf(&p.coords);
        max = max.sup(&p.coords);
        any = true;
    }
    if any {
        (max - min).norm()
    } else {
        0.0
    }
}

/// Drops vertices no kept triangle uses (those only in degenerate triangles), renumbering.
fn compact(
    verts: Vec<Point3<f64>>,
    origin: Vec<u32>,
    tris: &mut [[u32; 3]],
) -> (Vec<Point3<f64>>, Vec<u32>) {
    let mut new_id = vec![u32::MAX; verts.len()];
    for t in tris.iter() {
        for &i in t {
            new_id[i as usize] = 0;
        }
    }
    if new_id.iter().all(|&x| x == 0) {
        return (verts, origin);
    }
    let mut v2 = Vec::with_capacity(verts.len());
    let mut o2 = Vec::with_capacity(verts.len());
    for (i, id) in new_id.iter_mut().enumerate() {
        if *id == 0 {
            *id = v2.len() as u32;
            v2.push(verts[i]);
            o2.push(origin[i]);
        }
    }
    for t in tris.iter_mut() {
        *t = t.map(|i| new_id[i as usize]);
    }
    (v2, o2)
}

/// Largest distance of a point from the plane through three spread points (a, the farthest point
/// b from a, the point c farthest from line ab), and the tolerance it is compared with.
fn flatness(verts: &[Point3<f64>], tolerance: f64) -> (f64, f64) {
    let a = verts[0];
    let b = *verts
        .iter()
        .max_by(|p, q| (*p - a).norm_squared().total_cmp(&(*q - a).norm_squared()))
        .expect("non-empty");
    let ab = b - a;
    let c = *verts
        .iter()
        .max_by(|p, q| {
            ab.cross(&(*p - a))
                .norm_squared()
                .total_cmp(&ab.cross(&(*q - a)).norm_squared())
        })
        .expect("non-empty");
    let normal = ab.cross(&(c - a));
    let len = normal.norm();
    if len == 0.0 {
        // All points on one line (or one point): any plane through it fits exactly.
        return (0.0, tolerance);
    }
    let normal = normal / len;
    let max = verts
        .iter()
        .map(|p| normal.dot(&(p - a)).abs())
        .fold(0.0, f64::max);
    (max, tolerance)
}

/// Edge-connectivity of a manifold, closed, consistently oriented mesh: for each triangle, the
/// triangles across its edges are in the same shell (union-find parents).
struct Topology {
    parent: Vec<u32>,
}

/// A topological defect: kind, count, and the earliest offending edge `(a, b)` in traversal
/// order, with the triangle(s) on it.
struct Defect {
    kind: DefectKind,
    count: usize,
    a: u32,
    b: u32,
    tri: u32,
    other: u32,
    uses: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum DefectKind {
    NonManifold,
    Open,
    Orientation,
}

impl Defect {
    fn into_error(
        self,
        path: PathBuf,
        verts: &[Point3<f64>],
        origin: &[u32],
        source: &[u32],
    ) -> MeshError {
        let mid = nalgebra::center(&verts[self.a as usize], &verts[self.b as usize]);
        let at = Position([mid.x, mid.y, mid.z]);
        // OBJ face lines count vertices from 1, and OBJ users count faces so too; PLY and OFF
        // index from 0.
        let counted_from = usize::from(
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("obj")),
        );
        let a = origin[self.a as usize] as usize + counted_from;
        let b = origin[self.b as usize] as usize + counted_from;
        match self.kind {
            DefectKind::NonManifold => MeshError::NonManifold {
                path,
                count: self.count,
                a,
                b,
                at,
                triangles: self.uses,
                counted_from,
            },
            DefectKind::Open => MeshError::OpenMesh {
                path,
                count: self.count,
                a,
                b,
                at,
                counted_from,
            },
            DefectKind::Orientation => MeshError::InconsistentOrientation {
                path,
                count: self.count,
                a,
                b,
                at,
                t1: source[self.tri as usize] as usize + counted_from,
                t2: source[self.other as usize] as usize + counted_from,
                counted_from,
            },
        }
    }
}

/// Matches edges; returns shells' union-find or the highest-priority defect
/// (non-manifold, then open, then orientation).
fn edges(tris: &[[u32; 3]], nv: usize) -> Result<Topology, Defect> {
    // Counting sort of the 3·n edge uses by their lower vertex.
    let mut start = vec![0u32; nv + 1];
    for t in tris {
        for k in 0..3 {
            let lo = t[k].min(t[(k + 1) % 3]);
            start[lo as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut cursor = start.clone();
    // Entry: higher vertex in the top 32 bits, then triangle << 1 | (traversed lo → hi).
    let mut entries = vec![0u64; 3 * tris.len()];
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (lo, hi, fwd) = if a < b { (a, b, 1) } else { (b, a, 0) };
            let slot = &mut cursor[lo as usize];
            entries[*slot as usize] = (u64::from(hi) << 32) | ((ti as u64) << 1) | fwd;
            *slot += 1;
        }
    }

    let mut parent: Vec<u32> = (0..tris.len() as u32).collect();
    let mut worst: [Option<Defect>; 3] = [None, None, None];
    let mut record = |kind: DefectKind, lo: u32, hi: u32, group: &[u64]| {
        let tri = (group[0] as u32) >> 1;
        let fwd = group[0] & 1 == 1;
        let (a, b) = if fwd { (lo, hi) } else { (hi, lo) };
        let slot = &mut worst[kind as usize];
        match slot {
            Some(d) => {
                d.count += 1;
                if tri < d.tri {
                    *d = Defect {
                        count: d.count,
                        ..defect(kind, a, b, group)
                    };
                }
            }
            None => *slot = Some(defect(kind, a, b, group)),
        }
    };
    for lo in 0..nv {
        let bucket = &mut entries[start[lo] as usize..start[lo + 1] as usize];
        bucket.sort_unstable();
        let mut i = 0;
        while i < bucket.len() {
            let hi = (bucket[i] >> 32) as u32;
            let mut j = i + 1;
            while j < bucket.len() && (bucket[j] >> 32) as u32 == hi {
                j += 1;
            }
            let group = &bucket[i..j];
            match group.len() {
                1 => record(DefectKind::Open, lo as u32, hi, group),
                2 => {
                    if group[0] & 1 == group[1] & 1 {
                        record(DefectKind::Orientation, lo as u32, hi, group);
                    } else {
                        union(&mut parent, (group[0] as u32) >> 1, (group[1] as u32) >> 1);
                    }
                }
                _ => record(DefectKind::NonManifold, lo as u32, hi, group),
            }
            i = j;
        }
    }
    match worst {
        [Some(d), _, _] | [None, Some(d), _] | [None, None, Some(d)] => Err(d),
        [None, None, None] => Ok(Topology { parent }),
    }
}

fn defect(kind: DefectKind, a: u32, b: u32, group: &[u64]) -> Defect {
    // Groups are sorted, so the triangles in a group are increasing.
    Defect {
        kind,
        count: 1,
        a,
        b,
        tri: (group[0] as u32) >> 1,
        other: group.get(1).map_or(u32::MAX, |&e| (e as u32) >> 1),
        uses: group.len(),
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        // Path halving.
        let gp = parent[parent[x as usize] as usize];
        parent[x as usize] = gp;
        x = gp;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    // The lower root wins, so roots are each shell's first triangle.
    if ra < rb {
        parent[rb as usize] = ra;
    } else if rb < ra {
        parent[ra as usize] = rb;
    }
}

/// Labels shells, checks their volume, flips inside-out ones. Returns the number of shells.
fn orient_shells(
    path: &std::path::Path,
    verts: &[Point3<f64>],
    tris: &mut [[u32; 3]],
    topo: &Topology,
    tol: &Tolerances,
    warnings: &mut Vec<String>,
) -> Result<usize, MeshError> {
    let mut parent = topo.parent.clone();
    let mut label = vec![u32::MAX; tris.len()];
    let mut shell_of = vec![0u32; tris.len()];
    let mut count = 0u32;
    for (t, shell) in shell_of.iter_mut().enumerate() {
        let r = find(&mut parent, t as u32) as usize;
        if label[r] == u32::MAX {
            label[r] = count;
            count += 1;
        }
        *shell = label[r];
    }
    let shells = count as usize;

    // Volumes relative to the bounding-box centre, to limit cancellation far from the origin.
    let centre = {
        let mut min = Vector3::repeat(f64::INFINITY);
        let mut max = Vector3::repeat(f64::NEG_INFINITY);
        for p in verts {
            min = min.inf(&p.coords);
            max = max.sup(&p.coords);
        }
        (min + max) / 2.0
    };
    let mut volume = vec![0.0f64; shells];
    let mut size = vec![0usize; shells];
    let mut lo = vec![Vector3::repeat(f64::INFINITY); shells];
    let mut hi = vec![Vector3::repeat(f64::NEG_INFINITY); shells];
    for (t, tri) in tris.iter().enumerate() {
        let s = shell_of[t] as usize;
        let [a, b, c] = tri.map(|i| verts[i as usize].coords - centre);
        volume[s] += a.dot(&b.cross(&c));
        size[s] += 1;
        for p in [a, b, c] {
            lo[s] = lo[s].inf(&p);
            hi[s] = hi[s].sup(&p);
        }
    }
    for s in 0..shells {
        volume[s] /= 6.0;
        let d = (hi[s] - lo[s]).norm();
        let threshold = tol.coplanar_distance * d * d * d;
        if volume[s].abs() <= threshold {
            return Err(MeshError::ZeroVolume {
                path: path.to_path_buf(),
                shell: s,
                triangles: size[s],
                volume: volume[s],
                threshold,
            });
        }
    }
    let inverted: Vec<usize> = (0..shells).filter(|&s| volume[s] < 0.0).collect();
    if !inverted.is_empty() {
        for (t, tri) in tris.iter_mut().enumerate() {
            if volume[shell_of[t] as usize] < 0.0 {
                tri.swap(1, 2);
            }
        }
        if shells == 1 {
            warnings.push(format!(
                "mesh was inside out (signed volume {:e}): all triangles flipped",
                volume[0]
            ));
        } else {
            let list: Vec<String> = inverted
                .iter()
                .map(|&s| format!("{s} ({:e})", volume[s]))
                .collect();
            warnings.push(format!(
                "{} of {shells} shells were inside out and were flipped: shell (signed volume) {}",
                inverted.len(),
                list.join(", ")
            ));
        }
    }
    Ok(shells)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let v = (0..8)
            .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Outward, counter-clockwise.
        let t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = 0
            [4, 5, 6],
            [5, 7, 6], // z = 1
            [0, 1, 4],
            [1, 5, 4], // y = 0
            [2, 6, 3],
            [3, 6, 7], // y = 1
            [0, 4, 2],
            [2, 4, 6], // x = 0
            [1, 3, 5],
            [3, 7, 5], // x = 1
        ];
        (v, t)
    }

    fn run(v: Vec<Point3<f64>>, t: Vec<[u32; 3]>) -> Result<Mesh, MeshError> {
        build(
            PathBuf::from("t"),
            v,
            t,
            Units::AsInFile,
            &Tolerances::default(),
            vec![],
        )
    }

    fn volume(m: &Mesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn cube_is_valid() {
        let (v, t) = cube();
        let m = run(v, t).unwrap();
        assert_eq!(m.shells, 1);
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
        assert!((volume(&m) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn soup_is_welded() {
        let (v, t) = cube();
        let soup: Vec<Point3<f64>> = t
            .iter()
            .flat_map(|tri| tri.map(|i| v[i as usize]))
            .collect();
        let idx: Vec<[u32; 3]> = (0..12).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let m = run(soup, idx).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert!(m
            .warnings
            .iter()
            .any(|w| w.contains("welded 36 vertices into 8")));
    }

    #[test]
    fn missing_triangle_is_open() {
        let (v, mut t) = cube();
        t.pop();
        let e = run(v, t).unwrap_err();
        assert_eq!(e.kind(), "open_mesh");
        assert!(e.to_string().contains("open mesh: 3 boundary edges"), "{e}");
    }

    #[test]
    fn flipped_face_is_inconsistent() {
        let (v, mut t) = cube();
        t[3].swap(1, 2);
        let e = run(v, t).unwrap_err();
        assert_eq!(e.kind(), "inconsistent_orientation");
        assert!(e.to_string().contains("3 such edges"), "{e}");
    }

    #[test]
    fn inverted_cube_is_flipped() {
        let (v, mut t) = cube();
        for tri in &mut t {
            tri.swap(0, 1);
        }
        let m = run(v, t).unwrap();
        assert!((volume(&m) - 1.0).abs() < 1e-12);
        assert!(m.warnings[0].contains("inside out"));
    }

    #[test]
    fn duplicated_triangle_is_non_manifold() {
        let (v, mut t) = cube();
        t.push(t[0]);
        t.push([t[0][0], t[0][2], t[0][1]]);
        let e = run(v, t).unwrap_err();
        assert_eq!(e.kind(), "non_manifold");
        assert!(e.to_string().contains("shared by 4 triangles"), "{e}");
    }

    #[test]
    fn two_cubes_are_two_shells() {
        let (mut v, mut t) = cube();
        let (v2, t2) = cube();
        v.extend(v2.iter().map(|p| p + Vector3::new(3.0, 0.0, 0.0)));
        t.extend(t2.iter().map(|tri| tri.map(|i| i + 8)));
        let m = run(v, t).unwrap();
        assert_eq!(m.shells, 2);
        assert!((volume(&m) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn flat_double_sheet_is_coplanar() {
        let v = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]];
        let e = run(v, t).unwrap_err();
        assert_eq!(e.kind(), "coplanar");
        assert!(e.to_string().contains("max distance 0 "), "{e}");
    }

    #[test]
    fn collapsed_edge_triangles_are_dropped() {
        // A cube whose vertex 7 has a twin 1e-12 away used by two extra degenerate triangles.
        let (mut v, mut t) = cube();
        v.push(v[7] + Vector3::new(1e-12, 0.0, 0.0));
        t.push([7, 8, 6]);
        t.push([8, 7, 6]);
        let m = run(v, t).unwrap();
        assert_eq!(m.triangles.len(), 12);
        assert!(m.warnings.iter().any(|w| w.starts_with("2 degenerate")));
    }

    #[test]
    fn out_of_range_and_nan() {
        let (v, mut t) = cube();
        t[5] = [0, 1, 8];
        let e = run(v.clone(), t).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t: triangle 5: face index 8 out of range (8 vertices)"
        );
        let (mut v, t) = cube();
        v[5].y = f64::NAN;
        assert_eq!(
            run(v, t).unwrap_err().to_string(),
            "t: coordinate NaN at vertex 5"
        );
    }
}
