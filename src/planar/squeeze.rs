//! The parallel-jaw squeeze function (Goldberg 1993 §3).
//!
//! Two parallel jaws with normal direction θ (table frame, defined modulo π) close on the part.
//! Quasi-statically the part rotates so that the **diameter function** d(θ) = h(θ) + h(θ + π)
//! (the width between the jaws; h the radius function of [`super::push_function`]) decreases, and stops at
//! a local minimum of d: the squeeze function maps θ to that minimum. d has period π and does not
//! depend on O.
//!
//! On each interval between consecutive edge normals (taken modulo π) the two jaw contacts are a
//! fixed pair of vertices (v, w) and d(θ) = (v − w)·(cos θ, sin θ): a single cosine, maximal at the
//! direction of the chord v − w. At each edge normal d′ jumps upwards by the edge length, so the
//! local minima are edge-normal events (an edge flush with a jaw) where d′ changes sign from − to
//! +, and the local maxima (breakpoints) are chord directions strictly inside an interval. A sign
//! within `Tolerances::angle` (angle between the chord and the jaw normal) is degenerate and
//! reported.
//!
//! Complexity: O(n log n) construction (sorting the events), O(log n) per query.

use nalgebra::{Point2, Vector2};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

use super::error::PlanarError;
use super::push::validate_polygon;
use super::{wrap_period, wrap_tau};
use crate::tolerance::Tolerances;

/// A stable squeeze orientation (local minimum of the diameter function).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SqueezeStable {
    /// Jaw normal θ in [0, π).
    pub angle: f64,
    /// Distance between the jaws there.
    pub width: f64,
    /// Edges flush with a jaw (one, or two for parallel edges).
    pub edges: Vec<usize>,
}

/// Outcome of one squeeze.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SqueezeOutcome {
    /// Index into [`SqueezeFunction::stable`].
    Stable(usize),
    /// Within the tolerance of a breakpoint: either neighbour.
    Tie(Vec<usize>),
}

/// The squeeze function of a convex polygon. Build with [`squeeze_function`].
#[derive(Debug, Clone, Serialize)]
pub struct SqueezeFunction {
    /// Stable orientations, increasing in [0, π).
    pub stable: Vec<SqueezeStable>,
    /// `breakpoints[i]` (in [0, π)) lies between `stable[i]` and `stable[i + 1]` (cyclically).
    pub breakpoints: Vec<f64>,
    /// Per stable orientation, its basin [lo, hi] (lo in [0, π), hi > lo).
    pub basins: Vec<[f64; 2]>,
    /// Degenerate cases found.
    pub degenerate: Vec<String>,
    #[serde(skip)]
    cuts: Vec<f64>,
    #[serde(skip)]
    tie: f64,
    /// Half-width of the jaw friction's hold about each breakpoint
    /// ([`SqueezeFunction::with_jaw_friction`]; 0 for frictionless jaws).
    #[serde(skip)]
    hold: f64,
}

fn dir(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

/// Builds the squeeze function (the origin is irrelevant but must lie inside, as for pushes).
///
/// # Example
/// ```
/// use nalgebra::Point2;
/// use sensorless::planar::squeeze_function;
/// use sensorless::Tolerances;
/// // A 2 × 1 rectangle: stable at θ = 0 (width 2) and θ = π/2 (width 1).
/// let r = [(-1.0, -0.5), (1.0, -0.5), (1.0, 0.5), (-1.0, 0.5)].map(|(x, y)| Point2::new(x, y));
/// let sq = squeeze_function(&r, &Tolerances::default()).unwrap();
/// assert_eq!(sq.stable.len(), 2);
/// assert!((sq.stable[1].width - 1.0).abs() < 1e-12);
/// ```
pub fn squeeze_function(
    polygon: &[Point2<f64>],
    tol: &Tolerances,
) -> Result<SqueezeFunction, PlanarError> {
    validate_polygon(polygon)?;
    let n = polygon.len();
    let tie = tol.angle;
    let normals: Vec<f64> = (0..n)
        .map(|k| {
            let e = polygon[(k + 1) % n] - polygon[k];
            wrap_tau((-e.x).atan2(e.y))
        })
        .collect();
    let merged = events(&normals, tie);
    let chords = piece_chords(polygon, &normals, &merged);
    let Extrema {
        minima,
        mut maxima,
        mut degenerate,
    } = extrema(&merged, &chords, tie);
    if minima.is_empty() {
        return Err(PlanarError::NoStableEdge);
    }
    maxima.sort_by(f64::total_cmp);
    let breakpoints = first_maxima_after(&minima, &maxima, &mut degenerate);
    let basins = basins(&breakpoints);
    let cuts = cuts(&breakpoints);
    Ok(SqueezeFunction {
        stable: minima,
        breakpoints,
        basins,
        degenerate,
        cuts,
        tie,
        hold: 0.0,
    })
}

/// The edge normals' directions modulo π, sorted and merged within the tie tolerance (the first
/// and last merged across π): where the pair of supporting vertices changes, with the edges
/// whose normals fall there.
fn events(normals: &[f64], tie: f64) -> Vec<(f64, Vec<usize>)> {
    // Events modulo π, merged within the tolerance.
    let mut events: Vec<(f64, usize)> = normals
        .iter()
        .enumerate()
        .map(|(k, &a)| (wrap_period(a, PI), k))
        .collect();
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, Vec<usize>)> = Vec::new();
    for (a, k) in events {
        match merged.last_mut() {
            Some(last) if a - last.0 <= tie => last.1.push(k),
            _ => merged.push((a, vec![k])),
        }
    }
    if merged.len() > 1 && merged[0].0 + PI - merged[merged.len() - 1].0 <= tie {
        let last = merged.pop().unwrap_or_default();
        merged[0].1.extend(last.1);
    }
    merged
}

/// The chord between the two supporting vertices of the piece after each event.
fn piece_chords(
    polygon: &[Point2<f64>],
    normals: &[f64],
    merged: &[(f64, Vec<usize>)],
) -> Vec<Vector2<f64>> {
    let n = polygon.len();
    // Support vertex in direction θ: vertex k has cone [ν_{k−1}, ν_k]. Unwrap normals from ν_0.
    let base = normals[0];
    let unwrapped: Vec<f64> = normals.iter().map(|&a| base + wrap_tau(a - base)).collect();
    let support = |theta: f64| -> usize {
        let x = base + wrap_tau(theta - base);
        // First k with ν_k ≥ x: vertex k's cone ends at ν_k.
        let k = unwrapped.partition_point(|&a| a < x);
        k % n
    };
    let q = merged.len();
    // Chord of the piece after event i.
    let chord = |i: usize| -> Vector2<f64> {
        let a = merged[i].0;
        let b = if i + 1 < q {
            merged[i + 1].0
        } else {
            merged[0].0 + PI
        };
        let mid = 0.5 * (a + b);
        polygon[support(mid)] - polygon[support(mid + PI)]
    };
    (0..q).map(chord).collect()
}

/// The diameter function's minima (stable squeeze orientations) and maxima, and where it is flat
/// to first order within the tolerance.
struct Extrema {
    minima: Vec<SqueezeStable>,
    maxima: Vec<f64>,
    degenerate: Vec<String>,
}

fn extrema(merged: &[(f64, Vec<usize>)], chords: &[Vector2<f64>], tie: f64) -> Extrema {
    let q = merged.len();
    let mut degenerate = Vec::new();
    let mut minima: Vec<SqueezeStable> = Vec::new();
    let mut maxima: Vec<f64> = Vec::new();
    // Signed angle from the jaw normal θ to the chord, in (−π/2, π/2): d′ has its sign.
    let lean = |c: &Vector2<f64>, theta: f64| -> f64 {
        let u = dir(theta);
        let s = u.x * c.y - u.y * c.x;
        s.atan2(u.dot(c).abs())
    };
    for i in 0..q {
        let theta = merged[i].0;
        // Just below the first event the jaws hold the last piece's pair swapped (θ − π ≡ θ), so
        // its chord changes sign.
        let left = if i == 0 {
            lean(&-chords[q - 1], theta)
        } else {
            lean(&chords[i - 1], theta)
        };
        let right = lean(&chords[i], theta);
        if left < -tie && right > tie {
            let c = chords[i];
            minima.push(SqueezeStable {
                angle: theta,
                width: c.dot(&dir(theta)).abs(),
                edges: merged[i].1.clone(),
            });
        } else if (left.abs() <= tie && right > -tie) || (right.abs() <= tie && left < tie) {
            degenerate.push(format!(
                "squeeze: at θ = {theta:.6} the diameter function is flat to first order within the \
                 tolerance (edges {:?})",
                merged[i].1
            ));
        }
        // A maximum inside the piece after event i: the chord direction (mod π) lies in it.
        let a = theta;
        let b = if i + 1 < q {
            merged[i + 1].0
        } else {
            merged[0].0 + PI
        };
        let c = chords[i];
        let beta = a + wrap_period(c.y.atan2(c.x) - a, PI);
        if beta - a > tie && b - beta > tie {
            maxima.push(wrap_period(beta, PI));
        }
    }
    Extrema {
        minima,
        maxima,
        degenerate,
    }
}

/// Breakpoint i: the first maximum (sorted) after stable orientation i, cyclically.
fn first_maxima_after(
    minima: &[SqueezeStable],
    maxima: &[f64],
    degenerate: &mut Vec<String>,
) -> Vec<f64> {
    // Breakpoint i is the first maximum after stable i.
    let m = minima.len();
    let mut breakpoints = Vec::with_capacity(m);
    for min in minima {
        // First maximum strictly after the minimum, cyclically (maxima are sorted): O(log n).
        let a = min.angle;
        let k = maxima.partition_point(|&x| x <= a);
        let next = maxima
            .get(k)
            .or(maxima.first())
            .copied()
            .unwrap_or(wrap_period(a + FRAC_PI_2, PI));
        breakpoints.push(next);
    }
    if maxima.len() != m {
        degenerate.push(format!(
            "squeeze: {} minima but {} maxima (a flat stretch within the tolerance)",
            m,
            maxima.len()
        ));
    }
    breakpoints
}

/// Basin i: from the breakpoint before stable orientation i to its own, modulo π.
fn basins(breakpoints: &[f64]) -> Vec<[f64; 2]> {
    let m = breakpoints.len();
    (0..m)
        .map(|i| {
            let lo = breakpoints[(i + m - 1) % m];
            let w = if m == 1 {
                PI
            } else {
                wrap_period(breakpoints[i] - lo, PI)
            };
            [lo, lo + w]
        })
        .collect()
}

/// The breakpoints unwrapped into increasing angles from the first.
fn cuts(breakpoints: &[f64]) -> Vec<f64> {
    let mut cuts = Vec::with_capacity(breakpoints.len());
    let b0 = breakpoints[0];
    for &b in breakpoints {
        let mut c = b0 + wrap_period(b - b0, PI);
        if let Some(&last) = cuts.last() {
            if c <= last {
                c += PI;
            }
        }
        cuts.push(c);
    }
    cuts
}

impl SqueezeFunction {
    /// The stable orientation reached by squeezing with jaw normal θ (any real, taken mod π).
    pub fn outcome(&self, theta: f64) -> SqueezeOutcome {
        let m = self.cuts.len();
        let last = self.cuts[m - 1];
        let x = last - PI + wrap_period(theta - (last - PI), PI);
        let idx = self.cuts.partition_point(|&c| c <= x).min(m - 1);
        let below = if idx == 0 {
            x - (last - PI)
        } else {
            x - self.cuts[idx - 1]
        };
        let above = self.cuts[idx] - x;
        // Basin i lies between cuts[i−1] and cuts[i]; stable i+1 follows breakpoint i.
        let stable = idx;
        if m > 1 && below.min(above) <= self.tie.max(self.hold) {
            let other = if below <= above {
                (stable + m - 1) % m
            } else {
                (stable + 1) % m
            };
            let mut v = vec![stable, other];
            v.sort_unstable();
            SqueezeOutcome::Tie(v)
        } else {
            SqueezeOutcome::Stable(stable)
        }
    }
}

impl SqueezeFunction {
    /// The squeeze function for jaws of friction angle `friction` (atan μ_j, radians): a squeeze
    /// within `friction` of a breakpoint is a tie. Near a maximum of the diameter function the
    /// jaws touch the part at the two ends of a chord turned from their normal by the angle to
    /// that maximum; while it is within both contacts' friction cones, two forces along the chord
    /// hold the part, and the gripper closes on it without turning it (a friction grasp). In the
    /// rigid-body simulator a 28 × 29 face squeezed 1° from its diagonal (μ_j = 0.03, 1.7°) stays
    /// where the jaws met it, where the frictionless function turns it by 45°.
    pub fn with_jaw_friction(mut self, friction: f64) -> Self {
        if friction.is_finite() && friction > 0.0 {
            self.hold = friction;
        }
        self
    }

    /// Where a squeeze leaves the part, on the full circle: with the reference jaw ("jaw A", the
    /// one that moves along `jaw`, a table-frame direction as in [`super::push_function`]) closing along
    /// jaw angle ψ, the part turns inside its basin until the diameter function is minimal, so
    /// jaw A ends at ψ' = ψ + δ in the part's frame, δ the signed turn from ψ (mod π) to the
    /// basin's stable orientation (|δ| < π). Returns (index into [`Self::stable`], ψ' in
    /// [0, 2π)), or `None` within the tie tolerance (or the jaws' friction,
    /// [`Self::with_jaw_friction`]) of a breakpoint.
    ///
    /// ψ' ≡ θ* (mod π) for the stable orientation θ*; whether jaw A or the opposite jaw carries
    /// the flush edge depends on which of θ*, θ* + π it is ([`Self::edge_on_jaw`]).
    ///
    /// Complexity: O(log n).
    pub fn settle(&self, jaw: f64) -> Option<(usize, f64)> {
        let SqueezeOutcome::Stable(i) = self.outcome(jaw) else {
            return None;
        };
        let lo = self.basins[i][0];
        let x = lo + wrap_period(jaw - lo, PI);
        let target = lo + wrap_period(self.stable[i].angle - lo, PI);
        Some((i, wrap_tau(jaw + (target - x))))
    }

    /// The edge flush with jaw A when it ends at jaw angle `jaw` (from [`Self::settle`]) in stable
    /// orientation `i`, given the polygon's outward edge normals `normals` (as in
    /// [`super::PushFunction::normals`]): the edge of that orientation whose outward normal points
    /// back at jaw A (ν = ψ' + π), or `None` when only the opposite jaw carries an edge.
    pub fn edge_on_jaw(&self, i: usize, jaw: f64, normals: &[f64]) -> Option<usize> {
        // The orientation's edges have normals ≡ θ* (mod π) up to the merge tolerance, so each
        // points either at jaw A or at the opposite jaw: the sign of a cosine decides.
        self.stable[i]
            .edges
            .iter()
            .copied()
            .find(|&k| (normals[k] - (jaw + PI)).cos() > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The 2a × 2b rectangle about the origin, counter-clockwise from (−a, −b): edges 0 bottom,
    /// 1 right, 2 top, 3 left.
    fn rectangle(a: f64, b: f64) -> Vec<Point2<f64>> {
        [(-a, -b), (a, -b), (a, b), (-a, b)]
            .iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect()
    }

    #[test]
    fn rectangle_squeeze_by_hand() {
        // 2a × 2b, a > b: widths 2a at θ = 0 and 2b at θ = π/2; maxima at the diagonals
        // θ = atan(b/a) and π − atan(b/a) (the diagonal chord).
        let (a, b) = (2.0, 1.0);
        let r = rectangle(a, b);
        let sq = squeeze_function(&r, &Tolerances::default()).unwrap();
        assert_eq!(sq.stable.len(), 2);
        assert!(sq.stable[0].angle.abs() < 1e-12);
        assert!((sq.stable[0].width - 2.0 * a).abs() < 1e-12);
        assert!((sq.stable[1].angle - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(sq.stable[0].edges.len(), 2);
        let d = (b / a).atan();
        let mut bp = sq.breakpoints.clone();
        bp.sort_by(f64::total_cmp);
        assert!((bp[0] - d).abs() < 1e-12 && (bp[1] - (PI - d)).abs() < 1e-12);
        // Squeezing at θ slightly below the diagonal ends at θ = 0; above, at π/2.
        assert_eq!(sq.outcome(d - 1e-3), SqueezeOutcome::Stable(0));
        assert_eq!(sq.outcome(d + 1e-3), SqueezeOutcome::Stable(1));
        assert_eq!(sq.outcome(PI + 0.01), SqueezeOutcome::Stable(0));
    }

    #[test]
    fn the_jaws_friction_holds_a_squeeze_within_its_angle_of_a_diagonal() {
        // A 4 × 2 rectangle's maxima are its diagonals, atan(1/2) from an edge normal. With jaws
        // of friction angle 0.05 rad the chord between the two corners the jaws touch lies in
        // both friction cones up to 0.05 rad from the diagonal: a tie there, decided beyond.
        let r = rectangle(2.0, 1.0);
        let sq = squeeze_function(&r, &Tolerances::default())
            .unwrap()
            .with_jaw_friction(0.05);
        let d = 0.5f64.atan();
        for off in [-0.049, -0.01, 0.01, 0.049] {
            assert!(
                matches!(sq.outcome(d + off), SqueezeOutcome::Tie(_)),
                "{off}"
            );
            assert_eq!(sq.settle(d + off), None);
        }
        assert_eq!(sq.outcome(d - 0.051), SqueezeOutcome::Stable(0));
        assert_eq!(sq.outcome(d + 0.051), SqueezeOutcome::Stable(1));
        // Frictionless jaws (and a friction angle that is no number) hold nothing.
        let free = squeeze_function(&r, &Tolerances::default()).unwrap();
        assert_eq!(free.outcome(d + 0.01), SqueezeOutcome::Stable(1));
        assert_eq!(
            free.with_jaw_friction(f64::NAN).outcome(d + 0.01),
            SqueezeOutcome::Stable(1)
        );
    }

    #[test]
    fn settle_keeps_the_side_of_the_reference_jaw() {
        // A 4 × 2 rectangle: its parallel edges end flush on both jaws. Squeezing at ψ = 0.3 (basin of θ* = 0) turns jaw A back
        // to 0; at ψ = π + 0.3 it turns to π. Edges: 0 bottom (ν = 3π/2), 1 right (ν = 0),
        // 2 top (ν = π/2), 3 left (ν = π).
        let r = rectangle(2.0, 1.0);
        let sq = squeeze_function(&r, &Tolerances::default()).unwrap();
        let normals = [1.5 * PI, 0.0, FRAC_PI_2, PI];
        let (i, psi) = sq.settle(0.3).unwrap();
        assert!(psi.abs() < 1e-12 || (psi - TAU).abs() < 1e-12, "{psi}");
        // Jaw A moving along +x meets the left edge (ν = π) first.
        assert_eq!(sq.edge_on_jaw(i, psi, &normals), Some(3));
        let (j, psi) = sq.settle(PI + 0.3).unwrap();
        assert_eq!(i, j);
        assert!((psi - PI).abs() < 1e-12);
        assert_eq!(sq.edge_on_jaw(j, psi, &normals), Some(1));
        // Just below the diagonal's breakpoint the part turns the other way, to θ* = π/2.
        let d = (0.5f64).atan();
        let (k, psi) = sq.settle(d + 1e-3).unwrap();
        assert!((psi - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(sq.edge_on_jaw(k, psi, &normals), Some(0));
        assert_eq!(sq.settle(d), None, "a breakpoint is a tie");
    }

    #[test]
    fn settle_on_a_triangle_reports_the_far_jaw() {
        // An isosceles triangle squeezed onto its base: the base is flush with one jaw and the
        // apex touches the other, so jaw A carries the base only from one side. (The origin
        // must lie inside, as for pushes.)
        let t: Vec<Point2<f64>> = [(-1.0, -0.2), (1.0, -0.2), (0.0, 0.3)]
            .iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect();
        let sq = squeeze_function(&t, &Tolerances::default()).unwrap();
        let base = sq
            .stable
            .iter()
            .position(|s| s.edges == vec![0])
            .expect("the base is squeeze-stable");
        let normals: Vec<f64> = (0..3)
            .map(|k| {
                let e = t[(k + 1) % 3] - t[k];
                wrap_tau((-e.x).atan2(e.y))
            })
            .collect();
        // Jaw A moving up (+y, ψ = π/2) meets the base (ν = 3π/2).
        let (i, psi) = sq.settle(FRAC_PI_2 + 0.01).unwrap();
        assert_eq!(i, base);
        assert_eq!(sq.edge_on_jaw(i, psi, &normals), Some(0));
        // Moving down it meets the apex: the base is on the other jaw.
        let (i, psi) = sq.settle(1.5 * PI + 0.01).unwrap();
        assert_eq!(i, base);
        assert_eq!(sq.edge_on_jaw(i, psi, &normals), None);
    }
}
