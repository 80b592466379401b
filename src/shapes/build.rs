//! Mesh builders shared by the shape constructors: lofting a polygon into a closed solid, ear
//! clipping its caps, and exact points on the unit circle.
//!
//! Every solid is first built in a local frame `(u, v, w)`: the profile polygon lies in the
//! `(u, v)` plane, counter-clockwise seen from `+w`, and the solid spans `0 ≤ w ≤ length`. An
//! [`Embed`] then places that frame in the part's `(x, y, z)` by a proper rotation plus a
//! translation, so the outward orientation built in the local frame survives.

use nalgebra::Point3;
use robust::{orient2d, Coord};

/// Where the local lofting frame `(u, v, w)` goes in part coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Embed {
    /// `(u, v, w) → (u, v, w)`: the profile is the floor plan, the solid stands along `+z`.
    Upright,
    /// `(u, v, w) → (u, length − w, v)`: the profile is drawn in the `(x, z)` plane (as a part's
    /// side view) and extruded along `y` over `0 ≤ y ≤ length`. The linear part maps
    /// `e_u, e_v, e_w` to `e_x, e_z, −e_y`, whose determinant is +1, so it is a rotation and keeps
    /// the triangles' orientation.
    SideView,
}

impl Embed {
    fn place(self, u: f64, v: f64, w: f64, length: f64) -> Point3<f64> {
        match self {
            Embed::Upright => Point3::new(u, v, w),
            Embed::SideView => Point3::new(u, length - w, v),
        }
    }
}

/// A closed triangle mesh as the constructors return it.
pub(crate) type RawMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

fn coord(p: [f64; 2]) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

/// Triangulates a simple counter-clockwise polygon by ear clipping.
///
/// Returns triangles of polygon indices, each counter-clockwise, or `None` when the polygon is
/// not simple and counter-clockwise (no ear can be found). Complexity O(n³), fine for the
/// handful of vertices of a profile. Sign decisions use the robust `orient2d` predicate, so the
/// result does not depend on rounding; a vertex lying exactly on a candidate ear (common in
/// orthogonal polygons) disqualifies that ear.
pub(crate) fn ear_clip(polygon: &[[f64; 2]]) -> Option<Vec<[u32; 3]>> {
    if polygon.len() < 3 {
        return None;
    }
    let ccw = |a: usize, b: usize, c: usize| {
        orient2d(coord(polygon[a]), coord(polygon[b]), coord(polygon[c]))
    };
    let mut remaining: Vec<usize> = (0..polygon.len()).collect();
    let mut triangles = Vec::with_capacity(polygon.len() - 2);
    while remaining.len() > 3 {
        let m = remaining.len();
        let ear = (0..m).find(|&i| {
            let (a, b, c) = (
                remaining[(i + m - 1) % m],
                remaining[i],
                remaining[(i + 1) % m],
            );
            ccw(a, b, c) > 0.0
                && remaining.iter().all(|&j| {
                    j == a
                        || j == b
                        || j == c
                        || !(ccw(a, b, j) >= 0.0 && ccw(b, c, j) >= 0.0 && ccw(c, a, j) >= 0.0)
                })
        })?;
        let (a, b, c) = (
            remaining[(ear + m - 1) % m],
            remaining[ear],
            remaining[(ear + 1) % m],
        );
        triangles.push([a as u32, b as u32, c as u32]);
        remaining.remove(ear);
    }
    let (a, b, c) = (remaining[0], remaining[1], remaining[2]);
    if ccw(a, b, c) <= 0.0 {
        return None;
    }
    triangles.push([a as u32, b as u32, c as u32]);
    Some(triangles)
}

/// Lofts `bottom` (at `w = 0`) to `top` (at `w = length`) into a closed solid.
///
/// `top` must have as many vertices as `bottom` and be a positive scaling of it (a prism when the
/// scale is 1, a frustum otherwise), so one cap triangulation serves both caps and every side
/// quad is a planar trapezoid. Vertices are `bottom` then `top` in polygon order; caps are ear
/// clipped, side quads split along the diagonal from the bottom vertex of the quad's first edge.
///
/// Returns `None` when the profile is not a simple counter-clockwise polygon.
pub(crate) fn loft(
    bottom: &[[f64; 2]],
    top: &[[f64; 2]],
    length: f64,
    embed: Embed,
) -> Option<RawMesh> {
    debug_assert_eq!(bottom.len(), top.len());
    let n = bottom.len();
    let cap = ear_clip(bottom)?;
    let mut vertices = Vec::with_capacity(2 * n);
    vertices.extend(bottom.iter().map(|p| embed.place(p[0], p[1], 0.0, length)));
    vertices.extend(top.iter().map(|p| embed.place(p[0], p[1], length, length)));
    let n32 = n as u32;
    let mut triangles = Vec::with_capacity(2 * cap.len() + 2 * n);
    // The bottom cap is seen from outside from −w, so its counter-clockwise order is reversed.
    triangles.extend(cap.iter().map(|&[a, b, c]| [c, b, a]));
    triangles.extend(cap.iter().map(|&[a, b, c]| [a + n32, b + n32, c + n32]));
    for i in 0..n32 {
        let j = (i + 1) % n32;
        // Edge i→j runs counter-clockwise, so its outward side is to its right; with +w up,
        // (i, j, j') is counter-clockwise seen from there.
        triangles.push([i, j, j + n32]);
        triangles.push([i, j + n32, i + n32]);
    }
    Some((vertices, triangles))
}

/// A pyramid: the polygon `base` at `w = 0` and a single apex at `(apex_u, apex_v, height)`.
///
/// Returns `None` when the base is not a simple counter-clockwise polygon.
pub(crate) fn pyramid(base: &[[f64; 2]], apex: [f64; 2], height: f64) -> Option<RawMesh> {
    let cap = ear_clip(base)?;
    let n = base.len() as u32;
    let mut vertices: Vec<Point3<f64>> =
        base.iter().map(|p| Point3::new(p[0], p[1], 0.0)).collect();
    vertices.push(Point3::new(apex[0], apex[1], height));
    let mut triangles: Vec<[u32; 3]> = cap.iter().map(|&[a, b, c]| [c, b, a]).collect();
    triangles.extend((0..n).map(|i| [i, (i + 1) % n, n]));
    Some((vertices, triangles))
}

/// `(cos, sin)` of the angle `2π·k/n`.
///
/// Multiples of 30° and 45° use exact values (`0`, `±1`, `±1/2`, and the correctly rounded
/// `√3/2`, `√2/2`), so a hexagon is exactly symmetric (`libm`'s `cos(π/3)` is
/// 0.5000000000000001) and the written coordinates do not depend on the platform's `libm`, which
/// keeps the bundled files bit-for-bit reproducible. Other angles fall back to `sin_cos`.
pub(crate) fn unit_circle(k: usize, n: usize) -> (f64, f64) {
    let half_sqrt3 = 3f64.sqrt() / 2.0;
    let half_sqrt2 = std::f64::consts::FRAC_1_SQRT_2;
    let k = k % n;
    if (12 * k) % n == 0 {
        // The first quadrant in steps of 30°, extended by quarter turns.
        let m = 12 * k / n;
        let (c, s) = match m % 3 {
            0 => (1.0, 0.0),
            1 => (half_sqrt3, 0.5),
            _ => (0.5, half_sqrt3),
        };
        return quarter_turns(c, s, m / 3);
    }
    if (8 * k) % n == 0 {
        // Only odd multiples of 45° reach here (even ones are multiples of 90°, caught above).
        let m = 8 * k / n;
        return quarter_turns(half_sqrt2, half_sqrt2, m / 2);
    }
    let angle = std::f64::consts::TAU * k as f64 / n as f64;
    let (s, c) = angle.sin_cos();
    (c, s)
}

/// Rotates `(c, s)` by `turns` quarter turns (exact: only swaps and sign changes).
fn quarter_turns(c: f64, s: f64, turns: usize) -> (f64, f64) {
    match turns % 4 {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// The regular `n`-gon of circumradius `r` centred at the origin, vertex 0 on `+u`,
/// counter-clockwise.
pub(crate) fn regular_polygon(n: usize, r: f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let (c, s) = unit_circle(k, n);
            [r * c, r * s]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_circle_exact_angles_match_libm_to_an_ulp() {
        for n in [3, 4, 6, 8, 12, 24, 5, 7] {
            for k in 0..n {
                let (c, s) = unit_circle(k, n);
                let angle = std::f64::consts::TAU * k as f64 / n as f64;
                assert!((c - angle.cos()).abs() < 1e-15, "cos 2π·{k}/{n}");
                assert!((s - angle.sin()).abs() < 1e-15, "sin 2π·{k}/{n}");
            }
        }
        assert_eq!(unit_circle(1, 6), (0.5, 3f64.sqrt() / 2.0));
        assert_eq!(unit_circle(3, 6), (-1.0, 0.0));
    }

    #[test]
    fn ear_clip_splits_an_l_into_four_triangles_of_its_area() {
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        let tris = ear_clip(&l).expect("an L is simple");
        assert_eq!(tris.len(), 4);
        let area: f64 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| l[i as usize]);
                ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
            })
            .sum();
        // 4·1 + 1·2 by rectangles.
        assert_eq!(area, 6.0);
    }

    #[test]
    fn ear_clip_rejects_a_clockwise_polygon() {
        assert!(ear_clip(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]).is_none());
    }
}
