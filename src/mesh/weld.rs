//! Vertex welding: merging vertices closer than a distance, in O(n) expected time.
//!
//! Mesh files repeat a vertex once per triangle (STL always; OBJ/PLY at texture seams), and
//! single-precision exporters can leave the copies a few ulps apart. Welding turns a triangle soup
//! into an indexed mesh whose edges can be matched.
//!
//! Method: a uniform hash grid (Teschner et al., *Optimized Spatial Hashing for Collision Detection
//! of Deformable Objects*, VMV 2003). Cells are [`CELL_FACTOR`] times the weld distance `d`, so a
//! vertex usually only probes its own cell; it probes a neighbour cell only when it lies within `d`
//! of that side. Vertices are taken in file order and each joins the **lowest-numbered**
//! representative within `d` (first occurrence wins), else becomes a representative itself: the
//! result does not depend on hash order. Welding is not transitive: a chain of points each within
//! `d` of the next joins the first representative only while within `d` of it.

use std::collections::hash_map::Entry;
use std::hash::Hasher;

use nalgebra::Point3;

use crate::FastMap;

/// Grid cell edge as a multiple of the weld distance. Larger cells mean fewer neighbour probes
/// (expected probes `(1 + 2/CELL_FACTOR)³ ≈ 1.1`) but more candidates per cell; at the default
/// weld distance (1e-7 × diagonal) a cell is still 6.4e-6 × diagonal, far below any real mesh's
/// vertex spacing.
pub const CELL_FACTOR: f64 = 64.0;

/// Largest cell coordinate used; beyond it (a weld distance that is denormal relative to the
/// part) welding falls back to merging bit-identical coordinates only.
const MAX_CELL: f64 = (1u64 << 52) as f64;

/// The outcome of welding.
pub(crate) struct Welded {
    /// Representative positions, in order of first occurrence.
    pub vertices: Vec<Point3<f64>>,
    /// For each representative, its vertex number in the input.
    pub origin: Vec<u32>,
    /// For each input vertex, its representative (`u32::MAX` for vertices not in `used`).
    pub remap: Vec<u32>,
}

/// A grid cell or coordinate triple, hashed as three words (the derived array hash would go
/// through the byte-slice path, several times slower).
#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 3]);

impl std::hash::Hash for Key {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0[0]);
        state.write_u64(self.0[1]);
        state.write_u64(self.0[2]);
    }
}

/// Welds the vertices marked in `used`.
///
/// Arguments: `points` (finite), `used[i]` whether vertex `i` is referenced, `distance` the weld
/// distance (absolute). Returns representatives and maps. Complexity: O(n) expected.
pub(crate) fn weld(points: &[Point3<f64>], used: &[bool], distance: f64) -> Welded {
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for (p, _) in points.iter().zip(used).filter(|(_, &u)| u) {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    let cell = distance * CELL_FACTOR;
    let extent = (0..3).map(|k| max[k] - min[k]).fold(0.0, f64::max);
    let grid = distance > 0.0 && cell.is_finite() && extent / cell < MAX_CELL;

    let mut out = Welded {
        vertices: Vec::with_capacity(points.len() / 2),
        origin: Vec::with_capacity(points.len() / 2),
        remap: vec![u32::MAX; points.len()],
    };
    if !grid {
        weld_exact(points, used, &mut out);
        return out;
    }

    // Cell -> first representative in it; `next` chains further representatives of the same cell
    // in increasing order.
    let mut heads: FastMap<Key, u32> = FastMap::default();
    heads.reserve(points.len() / 2);
    let mut next: Vec<u32> = Vec::with_capacity(points.len() / 2);
    let d2 = distance * distance;
    let inv = 1.0 / cell;
    for (i, p) in points.iter().enumerate() {
        if !used[i] {
            continue;
        }
        let rel = [
            (p.x - min[0]) * inv,
            (p.y - min[1]) * inv,
            (p.z - min[2]) * inv,
        ];
        let key = [rel[0] as i64, rel[1] as i64, rel[2] as i64];
        let own = Key(key.map(|k| k as u64));
        // Neighbour offsets worth probing per axis: -1 if within `distance` of the low side,
        // +1 if within it of the high side.
        let mut lo = [0i64; 3];
        let mut hi = [0i64; 3];
        for k in 0..3 {
            let frac = (rel[k] - key[k] as f64) * CELL_FACTOR;
            if frac <= 1.0 {
                lo[k] = -1;
            }
            if frac >= CELL_FACTOR - 1.0 {
                hi[k] = 1;
            }
        }
        let first_within = |mut r: u32, below: u32, out: &Welded| {
            // Chains are increasing, so the first hit in a chain is its lowest.
            while r != u32::MAX && r < below {
                if (out.vertices[r as usize] - p).norm_squared() <= d2 {
                    return r;
                }
                r = next[r as usize];
            }
            u32::MAX
        };
        let best = if lo == [0; 3] && hi == [0; 3] {
            // Fast path (all but ~9% of vertices): only the own cell, one hash operation.
            match heads.entry(own) {
                Entry::Occupied(e) => {
                    let head = *e.get();
                    match first_within(head, u32::MAX, &out) {
                        u32::MAX => {
                            let id = push_rep(&mut out, &mut next, p, i);
                            append(&mut next, head, id);
                            id
                        }
                        r => r,
                    }
                }
                Entry::Vacant(e) => *e.insert(push_rep(&mut out, &mut next, p, i)),
            }
        } else {
            let mut best = u32::MAX;
            for dx in lo[0]..=hi[0] {
                for dy in lo[1]..=hi[1] {
                    for dz in lo[2]..=hi[2] {
                        let k = Key([
                            (key[0] + dx) as u64,
                            (key[1] + dy) as u64,
                            (key[2] + dz) as u64,
                        ]);
                        if let Some(&head) = heads.get(&k) {
                            best = best.min(first_within(head, best, &out));
                        }
                    }
                }
            }
            if best == u32::MAX {
                best = push_rep(&mut out, &mut next, p, i);
                match heads.entry(own) {
                    Entry::Vacant(e) => {
                        e.insert(best);
                    }
                    Entry::Occupied(e) => append(&mut next, *e.get(), best),
                }
            }
            best
        };
        out.remap[i] = best;
    }
    out
}

/// Makes `p` (input vertex `i`) a representative; returns its number.
fn push_rep(out: &mut Welded, next: &mut Vec<u32>, p: &Point3<f64>, i: usize) -> u32 {
    let id = out.vertices.len() as u32;
    out.vertices.push(*p);
    out.origin.push(i as u32);
    next.push(u32::MAX);
    id
}

/// Appends `id` at the end of the chain starting at `head`, keeping chains increasing.
fn append(next: &mut [u32], head: u32, id: u32) {
    let mut r = head;
    while next[r as usize] != u32::MAX {
        r = next[r as usize];
    }
    next[r as usize] = id;
}

/// Merges bit-identical coordinates only (weld distance 0, or too small to grid).
fn weld_exact(points: &[Point3<f64>], used: &[bool], out: &mut Welded) {
    // `+ 0.0` turns -0.0 into +0.0 so the two zeros weld.
    let bits = |p: &Point3<f64>| {
        [
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ]
    };
    let mut map: FastMap<[u64; 3], u32> = FastMap::default();
    for (i, p) in points.iter().enumerate() {
        if !used[i] {
            continue;
        }
        let next_id = out.vertices.len() as u32;
        let id = *map.entry(bits(p)).or_insert(next_id);
        if id == next_id {
            out.vertices.push(*p);
            out.origin.push(i as u32);
        }
        out.remap[i] = id;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    #[test]
    fn first_occurrence_wins_and_order_is_kept() {
        let pts = [
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1e-9, 0., 0.),
            p(1., 1e-9, 0.),
            p(5., 5., 5.),
        ];
        let w = weld(&pts, &[true; 5], 1e-8);
        assert_eq!(w.remap, vec![0, 1, 0, 1, 2]);
        assert_eq!(w.origin, vec![0, 1, 4]);
        assert_eq!(w.vertices[0], pts[0]);
    }

    #[test]
    fn welds_across_cell_boundaries() {
        // Two points straddling a grid cell boundary, 0.5·d apart.
        let d = 1e-3;
        let cell = d * CELL_FACTOR;
        let pts = [
            p(0., 0., 0.),
            p(10., 10., 10.),
            p(cell - 0.25 * d, 1., 1.),
            p(cell + 0.25 * d, 1., 1.),
        ];
        let w = weld(&pts, &[true; 4], d);
        assert_eq!(w.remap[3], w.remap[2]);
        assert_eq!(w.vertices.len(), 3);
    }

    #[test]
    fn points_just_beyond_distance_stay_apart() {
        let pts = [p(0., 0., 0.), p(1.5e-3, 0., 0.), p(3., 3., 3.)];
        let w = weld(&pts, &[true; 3], 1e-3);
        assert_eq!(w.vertices.len(), 3);
    }

    #[test]
    fn unused_vertices_are_skipped() {
        let pts = [p(0., 0., 0.), p(9., 9., 9.), p(1., 0., 0.)];
        let w = weld(&pts, &[true, false, true], 1e-9);
        assert_eq!(w.remap, vec![0, u32::MAX, 1]);
        assert_eq!(w.origin, vec![0, 2]);
    }

    #[test]
    fn zero_distance_merges_identical_only() {
        let pts = [p(0., -0.0, 0.), p(0., 0., 0.), p(0., 0., 1e-300)];
        let w = weld(&pts, &[true; 3], 0.0);
        assert_eq!(w.remap, vec![0, 0, 1]);
    }
}
