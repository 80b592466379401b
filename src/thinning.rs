//! Thinning: the points of a dense mesh that carry its convex hull to within a distance.
//!
//! A finely tessellated or scanned part has hundreds of thousands of hull vertices, far below
//! what a real part's surface tolerance can tell apart: a sphere of 650,000 vertices and one of
//! 8,000 are one sphere within 10⁻⁴ of its diagonal. Every later stage (faces merged at the part
//! tolerance, poses, symmetry) works on the hull, and parry's hull itself grows faster than
//! linearly with its vertex count, so a dense part is thinned first: the hull is computed of a
//! subset of the points whose hull every point lies within a distance `limit` of.
//!
//! 1. **A sample**: the point farthest from the bounding box's centre in each cell of a grid of
//!    side √(limit · diagonal) (the chord of a sphere of the part's size whose sagitta is about
//!    `limit`), and the points with the smallest and largest coordinates, so that the bounding
//!    box (and every tolerance relative to its diagonal) is that of all points.
//! 2. **Refinement**, as in quickhull: the hull H of the kept points; for every point outside it,
//!    its distance to H, which is its distance to the nearest face of H it lies above (the nearest
//!    point of a convex polyhedron lies on a face the point sees); for each face of H, the
//!    farthest point nearest it by more than `limit` joins the kept points. After
//!    [`FARTHEST_ROUNDS`] such rounds every point farther than `limit` joins at once, so the next
//!    round is the last.
//!
//! The result is exact in one direction and bounded in the other: the thinned hull lies inside
//! the hull of all points (its vertices are points), and every point lies within the measured
//! [`Thinning::distance`] ≤ `limit` of it. Because distance to a convex set is convex, the
//! largest distance over the points is the Hausdorff distance between the two hulls.
//!
//! Only meshes of more than [`DENSE_POINTS`] vertices are thinned (the parts of
//! `../shared/datasets/real` have at most 14,000), and only at a positive part tolerance
//! ([`crate::part`] uses a quarter of it): a mesh below the threshold gets the hull of all its
//! points, exactly as before.
//!
//! Written here because no hull crate offers a hull within a distance: parry's quickhull is exact
//! and its cost on a dense sphere is quadratic (it zeroes a buffer of one entry per input point for
//! every point it adds).

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use crate::deadline::{Deadline, Expired};
use crate::hull::{convex_hull, HullError, Polyhedron};
use crate::tolerance::Tolerances;
use crate::FastMap;

/// Meshes with more vertices than this are thinned before their hull is taken.
pub const DENSE_POINTS: usize = 20_000;

/// Rounds that add only each face's farthest point before every remaining far point is added.
pub const FARTHEST_ROUNDS: usize = 24;

/// How a dense point set was thinned ([`thin`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Thinning {
    /// Points given (the mesh's welded vertices).
    pub points: usize,
    /// Points kept: the hull is the hull of these.
    pub kept: usize,
    /// The distance every point was to lie within of the thinned hull, in the part's units.
    pub limit: f64,
    /// The largest distance of a point from the thinned hull, measured: the Hausdorff distance
    /// between the thinned hull and the hull of all points (≤ `limit`).
    pub distance: f64,
    /// Hulls computed before every point lay within `limit`.
    pub rounds: usize,
}

/// Why thinning stopped without a hull.
#[derive(Debug, Clone, PartialEq)]
pub enum ThinError {
    /// A hull of the kept points could not be built.
    Hull(HullError),
    /// The deadline passed between two rounds.
    Expired,
}

impl From<Expired> for ThinError {
    fn from(_: Expired) -> Self {
        ThinError::Expired
    }
}

/// The hull of `points` within `limit` (module doc), with how it was thinned.
///
/// # Errors
/// [`ThinError::Hull`] when a hull of the kept points fails (as the hull of all points would for
/// a flat or degenerate set), [`ThinError::Expired`] when `deadline` passes between rounds.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// use sensorless::thinning::thin;
/// use sensorless::{Deadline, Tolerances};
/// // 40,000 points on a unit sphere: thinned to within 0.001.
/// let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
/// let n = 40_000;
/// let points: Vec<Point3<f64>> = (0..n)
///     .map(|i| {
///         let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
///         let r = (1.0 - z * z).sqrt();
///         let a = golden * i as f64;
///         Point3::new(r * a.cos(), r * a.sin(), z)
///     })
///     .collect();
/// let (hull, how) = thin(&points, 1e-3, &Tolerances::default(), &Deadline::none()).unwrap();
/// assert!(how.kept < n / 4 && how.distance <= 1e-3);
/// assert!((hull.volume - 4.0 / 3.0 * std::f64::consts::PI).abs() < 4.0 * std::f64::consts::PI * 1e-3);
/// ```
pub fn thin(
    points: &[Point3<f64>],
    limit: f64,
    tol: &Tolerances,
    deadline: &Deadline,
) -> Result<(Polyhedron, Thinning), ThinError> {
    let cells = Cells::new(points, limit);
    let mut kept = sample(points, &cells);
    let mut rounds = 0;
    loop {
        deadline.check()?;
        let subset: Vec<Point3<f64>> = kept.iter().map(|&i| points[i]).collect();
        let hull = convex_hull(&subset, tol).map_err(ThinError::Hull)?;
        rounds += 1;
        let far = distances(points, &cells, &hull);
        let distance = far.iter().map(|d| d.distance).fold(0.0, f64::max);
        if distance <= limit {
            let how = Thinning {
                points: points.len(),
                kept: kept.len(),
                limit,
                distance,
                rounds,
            };
            return Ok((hull, how));
        }
        let before = kept.len();
        if rounds <= FARTHEST_ROUNDS {
            // The farthest far point of each face (quickhull's choice), so that one bulge adds one
            // point per round rather than all of its points.
            let mut farthest: Vec<Option<(f64, usize)>> = vec![None; hull.faces.len()];
            for (i, d) in far.iter().enumerate().filter(|(_, d)| d.distance > limit) {
                let f = &mut farthest[d.face];
                if f.is_none_or(|(e, _)| d.distance > e) {
                    *f = Some((d.distance, i));
                }
            }
            kept.extend(farthest.iter().flatten().map(|&(_, i)| i));
        } else {
            kept.extend((0..points.len()).filter(|&i| far[i].distance > limit));
        }
        kept.sort_unstable();
        kept.dedup();
        // A far point is outside the kept points' hull, so it was not kept: the set grew.
        debug_assert!(kept.len() > before);
    }
}

/// The grid the points are sorted into for the plane tests: each occupied cell with the tight
/// bounding box of its points, and the cells grouped into blocks with the box of theirs, so that a
/// face's plane is tested against the few cells of the blocks it reaches above. The points are
/// copied in cell order, so that a cell's points are read from one stretch of memory.
struct Cells {
    /// The points' indices, in cell order.
    order: Vec<usize>,
    /// The points, in cell order.
    coords: Vec<Point3<f64>>,
    /// Per occupied cell: its points' bounding box, and its range in `order`.
    cells: Vec<(Box3, std::ops::Range<usize>)>,
    /// Per occupied block of cells: the bounding box of its cells, and its cells.
    blocks: Vec<(Box3, Vec<usize>)>,
    /// The side of the first sample's grid (module doc, step 1).
    sample_side: f64,
    /// A bound on every point's distance from the hull of any superset of the sample: each point
    /// shares a sample cell with a sampled point, so it is at most that cell's diagonal from the
    /// hull, and the nearest point of the hull lies on a face within this distance of it.
    reach: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// An axis-aligned box as its centre and half extent.
#[derive(Debug, Clone, Copy)]
struct Box3 {
    centre: Vector3<f64>,
    half: Vector3<f64>,
}

impl Box3 {
    fn around(lo: Vector3<f64>, hi: Vector3<f64>) -> Self {
        Box3 {
            centre: (lo + hi) / 2.0,
            half: (hi - lo) / 2.0,
        }
    }

    /// Whether the box overlaps `other`.
    fn overlaps(&self, other: &Box3) -> bool {
        ((self.centre - other.centre).abs() - self.half - other.half).max() <= 0.0
    }

    /// Whether some point of the box lies above the plane `n · x = offset`.
    fn reaches_above(&self, n: &Vector3<f64>, offset: f64) -> bool {
        n.dot(&self.centre) + n.abs().dot(&self.half) > offset
    }
}

/// Cells along the bounding box's longest side, for the plane tests.
const TEST_CELLS: f64 = 96.0;

/// Cells along a side of a block.
const BLOCK_CELLS: i64 = 8;

impl Cells {
    fn new(points: &[Point3<f64>], limit: f64) -> Self {
        let (lo, hi) = bounds(points);
        let sample_side = sample_side(limit, (hi - lo).norm());
        let side = (hi - lo).max().max(f64::MIN_POSITIVE) / TEST_CELLS;
        let mut order: Vec<usize> = (0..points.len()).collect();
        let keys: Vec<[i64; 3]> = points.iter().map(|p| key(&p.coords, &lo, side)).collect();
        order.sort_by_key(|&i| (keys[i], i));
        let coords: Vec<Point3<f64>> = order.iter().map(|&i| points[i]).collect();
        let mut cells: Vec<(Box3, std::ops::Range<usize>)> = Vec::new();
        let mut cell_keys: Vec<[i64; 3]> = Vec::new();
        let mut start = 0;
        while start < order.len() {
            let k = keys[order[start]];
            let end = start + order[start..].partition_point(|&i| keys[i] == k);
            let (a, b) = bounds(&coords[start..end]);
            cells.push((Box3::around(a, b), start..end));
            cell_keys.push(k);
            start = end;
        }
        let mut block_index: FastMap<[i64; 3], usize> = FastMap::default();
        let mut block_cells: Vec<Vec<usize>> = Vec::new();
        for (c, k) in cell_keys.iter().enumerate() {
            let b = k.map(|x| x.div_euclid(BLOCK_CELLS));
            let i = *block_index.entry(b).or_insert_with(|| {
                block_cells.push(Vec::new());
                block_cells.len() - 1
            });
            block_cells[i].push(c);
        }
        let blocks = block_cells
            .into_iter()
            .map(|members| {
                let mut a = Vector3::repeat(f64::INFINITY);
                let mut b = Vector3::repeat(f64::NEG_INFINITY);
                for &c in &members {
                    let bx = &cells[c].0;
                    a = a.inf(&(bx.centre - bx.half));
                    b = b.sup(&(bx.centre + bx.half));
                }
                (Box3::around(a, b), members)
            })
            .collect();
        Cells {
            order,
            coords,
            cells,
            blocks,
            sample_side,
            reach: sample_side * 3f64.sqrt() * (1.0 + 1e-9),
            lo,
            hi,
        }
    }
}

fn key(p: &Vector3<f64>, lo: &Vector3<f64>, side: f64) -> [i64; 3] {
    let q = (p - lo) / side;
    [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
}

fn bounds<'a>(points: impl IntoIterator<Item = &'a Point3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (lo, hi)
}

/// The side of the first sample's grid (module doc, step 1).
fn sample_side(limit: f64, diagonal: f64) -> f64 {
    (limit * diagonal).sqrt().max(f64::MIN_POSITIVE)
}

/// The first sample (module doc, step 1), as sorted point indices.
fn sample(points: &[Point3<f64>], cells: &Cells) -> Vec<usize> {
    let side = cells.sample_side;
    let centre = (cells.lo + cells.hi) / 2.0;
    let mut best: FastMap<[i64; 3], (f64, usize)> = FastMap::default();
    for (i, p) in points.iter().enumerate() {
        let r = (p.coords - centre).norm_squared();
        let e = best
            .entry(key(&p.coords, &cells.lo, side))
            .or_insert((r, i));
        if r > e.0 {
            *e = (r, i);
        }
    }
    let mut kept: Vec<usize> = best.values().map(|&(_, i)| i).collect();
    for axis in 0..3 {
        let by = |a: &&Point3<f64>, b: &&Point3<f64>| a[axis].total_cmp(&b[axis]);
        let (lo, _) = points
            .iter()
            .enumerate()
            .min_by(|a, b| by(&a.1, &b.1))
            .unwrap();
        let (hi, _) = points
            .iter()
            .enumerate()
            .max_by(|a, b| by(&a.1, &b.1))
            .unwrap();
        kept.extend([lo, hi]);
    }
    kept.sort_unstable();
    kept.dedup();
    kept
}

/// A point's distance from the hull and the face it is nearest (0 and any face inside it).
#[derive(Debug, Clone, Copy)]
struct Far {
    distance: f64,
    face: usize,
}

/// Every point's distance from `hull` (module doc, step 2): each face is tested against the cells
/// its plane may have points above, and a point above a face's plane is measured to that face.
fn distances(points: &[Point3<f64>], cells: &Cells, hull: &Polyhedron) -> Vec<Far> {
    // Indexed in cell order while measuring, by point at the end.
    let mut far = vec![
        Far {
            distance: f64::INFINITY,
            face: usize::MAX,
        };
        points.len()
    ];
    let mut above = vec![false; points.len()];
    for (fi, face) in hull.faces.iter().enumerate() {
        let n = face.normal;
        // A point's nearest face lies within `reach` of it (see `Cells::reach`).
        let (lo, hi) = bounds(face.vertices.iter().map(|&v| &hull.vertices[v]));
        let near = Box3::around(lo, hi);
        let near = Box3 {
            half: near.half.add_scalar(cells.reach),
            ..near
        };
        let wanted = |b: &Box3| b.overlaps(&near) && b.reaches_above(&n, face.offset);
        let reached = cells
            .blocks
            .iter()
            .filter(|(b, _)| wanted(b))
            .flat_map(|(_, members)| members)
            .map(|&c| &cells.cells[c])
            .filter(|(b, _)| wanted(b));
        for (_, range) in reached {
            for j in range.clone() {
                let p = &cells.coords[j];
                let height = n.dot(&p.coords) - face.offset;
                if height <= 0.0 {
                    continue;
                }
                above[j] = true;
                // The distance to a face is at least the height above its plane: a face that
                // high cannot be nearer than one already measured.
                if height >= far[j].distance {
                    continue;
                }
                let d = polygon_distance(hull, fi, p);
                if d < far[j].distance {
                    far[j] = Far {
                        distance: d,
                        face: fi,
                    };
                }
            }
        }
    }
    let mut by_point = vec![
        Far {
            distance: 0.0,
            face: usize::MAX,
        };
        points.len()
    ];
    for (j, &i) in cells.order.iter().enumerate() {
        if above[j] {
            by_point[i] = far[j];
        }
    }
    by_point
}

/// Distance from `p` to the polygon of face `fi` (convex, its loop counter-clockwise seen from
/// outside): to the plane when `p` projects inside the loop, else to the nearest edge. Written out
/// rather than as parry's triangle projection over the face's fan, which made the 1M-triangle
/// sphere's analysis about 12 % slower.
fn polygon_distance(hull: &Polyhedron, fi: usize, p: &Point3<f64>) -> f64 {
    let face = &hull.faces[fi];
    let n = face.normal;
    let m = face.vertices.len();
    let mut inside = true;
    let mut nearest = f64::INFINITY;
    for k in 0..m {
        let a = hull.vertices[face.vertices[k]];
        let b = hull.vertices[face.vertices[(k + 1) % m]];
        let e = b - a;
        // Outside the edge when p is on the right of a → b seen from outside.
        if e.cross(&(p - a)).dot(&n) < 0.0 {
            inside = false;
        }
        let t = ((p - a).dot(&e) / e.norm_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        nearest = nearest.min((p - (a + e * t)).norm());
    }
    if inside {
        (n.dot(&p.coords) - face.offset).max(0.0)
    } else {
        nearest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(n: usize) -> Vec<Point3<f64>> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let a = golden * i as f64;
                Point3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    }

    /// Distance from `p` to the hull by brute force: the largest plane excess is a lower bound,
    /// and when p is above some face the nearest point lies on one of the faces it is above.
    fn brute(hull: &Polyhedron, p: &Point3<f64>) -> f64 {
        (0..hull.faces.len())
            .filter(|&f| hull.faces[f].normal.dot(&p.coords) > hull.faces[f].offset)
            .map(|f| polygon_distance(hull, f, p))
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))))
            .unwrap_or(0.0)
    }

    #[test]
    fn every_point_is_within_the_measured_distance_of_the_thinned_hull() {
        let points = sphere(30_000);
        let limit = 1e-3;
        let (hull, how) = thin(&points, limit, &Tolerances::default(), &Deadline::none()).unwrap();
        assert!(how.distance <= limit, "{how:?}");
        assert!(how.kept < points.len() / 2, "{how:?}");
        let worst = points.iter().map(|p| brute(&hull, p)).fold(0.0, f64::max);
        assert!((worst - how.distance).abs() <= 1e-12, "{worst} {how:?}");
        // The thinned hull is inside the sphere: its vertices are points of it.
        for v in &hull.vertices {
            assert!((v.coords.norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_bounding_box_is_kept() {
        let mut points = sphere(25_000);
        points.push(Point3::new(0.0, 0.0, 1.5));
        let (hull, _) = thin(&points, 1e-3, &Tolerances::default(), &Deadline::none()).unwrap();
        let (lo, hi) = bounds(&points);
        let (hlo, hi2) = bounds(&hull.vertices);
        assert_eq!((lo, hi), (hlo, hi2));
    }

    #[test]
    fn a_polygon_distance_is_the_plane_inside_and_the_edge_outside() {
        let mut cube = Vec::new();
        for x in [0.0, 1.0] {
            for y in [0.0, 1.0] {
                for z in [0.0, 1.0] {
                    cube.push(Point3::new(x, y, z));
                }
            }
        }
        let hull = convex_hull(&cube, &Tolerances::default()).unwrap();
        let top = (0..6).find(|&f| hull.faces[f].normal.z > 0.5).unwrap();
        assert!((polygon_distance(&hull, top, &Point3::new(0.5, 0.5, 1.25)) - 0.25).abs() < 1e-12);
        let corner = polygon_distance(&hull, top, &Point3::new(2.0, 0.5, 1.0));
        assert!((corner - 1.0).abs() < 1e-12);
        assert!((brute(&hull, &Point3::new(2.0, 2.0, 2.0)) - 3f64.sqrt()).abs() < 1e-12);
    }
}
