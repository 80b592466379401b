//! Goldberg's 2D planners (Goldberg 1993, *Orienting polygonal parts without sensors*): the
//! shortest sequence of pushes, or of squezes, that brings a convex polygon from any orientation
//! to one known orientation, up to the symmetry of its transfer function.
//!
//! # Step functions
//! A push (or squeeze) function is a monotone step function f on the circle of jaw angles (period
//! P = 2π, or π for squeezes): step i is the open interval (lo_i, hi_i) mapped to the value
//! v_i ∈ (lo_i, hi_i) (the jaw angle at which the stable edge is flush). After a push the state is
//! one of the v_i; rotating the jaw by α and pushing maps it to f(v + α).
//!
//! # Exact symmetry
//! f(θ + T) = f(θ) + T for T = P/k iff the cyclic sequence of step shapes (v_i − lo_i, hi_i − v_i)
//! repeats with shift m/k. We find the largest such k by comparing the sequences element-wise under
//! `Tolerances::angle` (no sampling); the part can only be oriented modulo that T, and the planner
//! works on the reduced circle of length T.
//!
//! # Planner (s-intervals and s-images)
//! Θ_1 is the widest single step; Θ_{j+1} is the widest union of consecutive steps whose image (the
//! arc from its first to its last value) is shorter than |Θ_j| by more than 2·`angle` (so it fits
//! strictly inside Θ_j after a rotation, centred); the chain ends when Θ_N is the whole reduced
//! circle. The plan pushes once at any angle, then N − 1 times, each rotation centring the current
//! image in the next Θ. Goldberg proves the greedy chain is shortest. With a two-pointer sweep each
//! step costs O(m), so the plan costs O(m · N) ⊆ O(n²) after the O(n) (push) or O(n log n)
//! (squeeze) construction.

use serde::Serialize;
use std::f64::consts::{PI, TAU};

use super::error::PlanarError;
use super::push::{push_function, PushFunction};
use super::squeeze::{squeeze_function, SqueezeFunction};
use super::wrap_period;
use crate::tolerance::Tolerances;
use nalgebra::Point2;

/// A monotone step function on a circle (see the module doc).
#[derive(Debug, Clone, Serialize)]
pub struct StepFunction {
    /// Period of the underlying function (2π for pushes, π for squeezes).
    pub full_period: f64,
    /// Symmetry order k: f(θ + full_period / k) = f(θ) + full_period / k.
    pub symmetry: usize,
    /// Reduced period T = full_period / symmetry.
    pub period: f64,
    /// Step starts (unwrapped, increasing; `lo[i+1] = hi[i]`).
    pub lo: Vec<f64>,
    /// Step ends.
    pub hi: Vec<f64>,
    /// Step values, `lo[i] < value[i] < hi[i]`.
    pub value: Vec<f64>,
    /// Tie tolerance (radians).
    pub tie: f64,
}

impl StepFunction {
    /// Builds from steps given as (lo, hi, value) in circular order covering one period.
    pub fn new(full_period: f64, steps: &[(f64, f64, f64)], tol: &Tolerances) -> Self {
        let m = steps.len();
        let mut lo = Vec::with_capacity(m);
        let mut hi = Vec::with_capacity(m);
        let mut value = Vec::with_capacity(m);
        // Steps are contiguous: each starts where the previous one ends.
        let mut start = steps[0].0;
        for &(a, b, v) in steps {
            let w = if m == 1 {
                full_period
            } else {
                wrap_period(b - a, full_period)
            };
            lo.push(start);
            hi.push(start + w);
            value.push(start + wrap_period(v - start, full_period));
            start += w;
        }
        let shape: Vec<(f64, f64)> = (0..m)
            .map(|i| (value[i] - lo[i], hi[i] - value[i]))
            .collect();
        let mut symmetry = 1;
        for k in (2..=m).rev() {
            if m % k != 0 {
                continue;
            }
            let r = m / k;
            let same = (0..m).all(|i| {
                let (a, b) = (shape[i], shape[(i + r) % m]);
                (a.0 - b.0).abs() <= tol.angle && (a.1 - b.1).abs() <= tol.angle
            });
            if same {
                symmetry = k;
                break;
            }
        }
        StepFunction {
            full_period,
            symmetry,
            period: full_period / symmetry as f64,
            lo,
            hi,
            value,
            tie: tol.angle,
        }
    }

    /// The push function as a step function of the jaw angle.
    pub fn from_push(pf: &PushFunction, tol: &Tolerances) -> Self {
        let steps: Vec<(f64, f64, f64)> = pf
            .stable_edges
            .iter()
            .zip(&pf.basins)
            .map(|(&e, b)| (b[0], b[1], pf.flush_jaw_angle(e)))
            .collect();
        Self::new(TAU, &steps, tol)
    }

    /// The squeeze function as a step function of the jaw normal (period π).
    pub fn from_squeeze(sq: &SqueezeFunction, tol: &Tolerances) -> Self {
        let steps: Vec<(f64, f64, f64)> = sq
            .stable
            .iter()
            .zip(&sq.basins)
            .map(|(s, b)| (b[0], b[1], s.angle))
            .collect();
        Self::new(PI, &steps, tol)
    }

    /// Number of steps in one full period.
    pub fn len(&self) -> usize {
        self.value.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }

    /// The possible values (reduced to [0, full_period)) after one action at θ: one value, or two
    /// within `tie` of a breakpoint.
    pub fn apply(&self, theta: f64) -> Vec<f64> {
        let m = self.len();
        let p = self.full_period;
        let x = self.lo[0] + wrap_period(theta - self.lo[0], p);
        let i = self
            .lo
            .partition_point(|&a| a <= x)
            .saturating_sub(1)
            .min(m - 1);
        let mut out = vec![wrap_period(self.value[i], p)];
        if m > 1 {
            if x - self.lo[i] <= self.tie {
                out.push(wrap_period(self.value[(i + m - 1) % m], p));
            }
            if self.hi[i] - x <= self.tie {
                out.push(wrap_period(self.value[(i + 1) % m], p));
            }
        }
        out
    }
}

/// Outcome status of a planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A plan orients the part up to its symmetry.
    Found,
    /// No chain of s-intervals reaches the whole circle (only with ties at the tolerance).
    NoPlan,
}

/// A shortest push or squeeze plan.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// Status.
    pub status: PlanStatus,
    /// Relative jaw rotation before each action; `alphas[0] = 0` (the first action is at any angle).
    pub alphas: Vec<f64>,
    /// Symmetry order k of the transfer function.
    pub symmetry: usize,
    /// Reduced period T.
    pub period: f64,
    /// Final state (jaw angle at which the final edge is flush, or squeeze orientation), mod T.
    pub final_state: f64,
    /// Step index (into the full step function) of the final state.
    pub final_step: usize,
}

impl Plan {
    /// Number of actions.
    pub fn len(&self) -> usize {
        self.alphas.len()
    }

    /// True when no action is planned.
    pub fn is_empty(&self) -> bool {
        self.alphas.is_empty()
    }
}

/// Runs Goldberg's greedy s-interval planner on a step function.
pub fn plan(f: &StepFunction) -> Plan {
    let r = f.len() / f.symmetry;
    let t = f.period;
    // Lifted arrays over two reduced periods.
    let lift = |a: &Vec<f64>, i: usize| a[i % r] + t * (i / r) as f64;
    // Θ chain: (start step, count, width).
    let mut chain: Vec<(usize, usize, f64)> = Vec::new();
    let best1 = (0..r)
        .map(|i| (i, 1, f.hi[i] - f.lo[i]))
        .max_by(|a, b| a.2.total_cmp(&b.2).then(b.0.cmp(&a.0)))
        .unwrap_or((0, 1, 0.0));
    chain.push(best1);
    let mut status = PlanStatus::Found;
    while chain.last().map(|c| c.1) != Some(r) {
        let bound = chain.last().map(|c| c.2).unwrap_or(0.0) - 2.0 * f.tie;
        let mut best: Option<(usize, usize, f64)> = None;
        let mut e = 0usize;
        for i in 0..r {
            e = e.max(i);
            // Largest e ≤ i + r − 1 with image length < bound.
            while e + 1 < i + r && lift(&f.value, e + 1) - lift(&f.value, i) < bound {
                e += 1;
            }
            if lift(&f.value, e) - lift(&f.value, i) >= bound {
                continue;
            }
            let c = e - i + 1;
            let w = if c == r {
                t
            } else {
                lift(&f.hi, e) - lift(&f.lo, i)
            };
            if best.is_none_or(|b| w > b.2) {
                best = Some((i, c, w));
            }
        }
        match best {
            Some(b) if b.2 > chain.last().map(|c| c.2).unwrap_or(0.0) || b.1 == r => chain.push(b),
            _ => {
                status = PlanStatus::NoPlan;
                break;
            }
        }
    }
    let final_step = chain[0].0;
    let mut alphas = vec![0.0];
    if status == PlanStatus::Found {
        // Forward: the image of Θ_N is the arc of its values; centre it in Θ_{N−1}, and so on.
        for j in (1..chain.len()).rev() {
            let (i, c, _) = chain[j];
            let (a, b) = (lift(&f.value, i), lift(&f.value, i + c - 1));
            let (ti, tc, _) = chain[j - 1];
            let (lo, hi) = (lift(&f.lo, ti), lift(&f.hi, ti + tc - 1));
            alphas.push(0.5 * (lo + hi) - 0.5 * (a + b));
        }
    }
    Plan {
        status,
        alphas,
        symmetry: f.symmetry,
        period: t,
        final_state: wrap_period(f.value[final_step], t),
        final_step,
    }
}

/// Shortest push plan of a convex polygon about O (the origin), up to symmetry.
///
/// # Example
/// ```
/// use nalgebra::Point2;
/// use sensorless::planar::{plan_push_2d, PlanStatus};
/// use sensorless::Tolerances;
/// // A 2 × 1 rectangle: symmetric under a half turn; two pushes orient it.
/// let r = [(-1.0, -0.5), (1.0, -0.5), (1.0, 0.5), (-1.0, 0.5)].map(|(x, y)| Point2::new(x, y));
/// let p = plan_push_2d(&r, &Tolerances::default()).unwrap();
/// assert_eq!((p.status, p.symmetry, p.len()), (PlanStatus::Found, 2, 2));
/// ```
pub fn plan_push_2d(polygon: &[Point2<f64>], tol: &Tolerances) -> Result<Plan, PlanarError> {
    let pf = push_function(polygon, tol)?;
    Ok(plan(&StepFunction::from_push(&pf, tol)))
}

/// Shortest squeeze plan of a convex polygon, up to symmetry (period π).
pub fn plan_squeeze_2d(polygon: &[Point2<f64>], tol: &Tolerances) -> Result<Plan, PlanarError> {
    let sq = squeeze_function(polygon, tol)?;
    Ok(plan(&StepFunction::from_squeeze(&sq, tol)))
}

/// Applies a plan to every step value and `samples` evenly spaced continuous starts; returns the
/// distinct final states modulo the reduced period (one element when the plan works).
pub fn simulate_plan(f: &StepFunction, p: &Plan, samples: usize) -> Vec<f64> {
    let mut finals: Vec<f64> = Vec::new();
    let starts = (0..samples).map(|i| f.full_period * i as f64 / samples.max(1) as f64);
    for x0 in starts {
        let mut cur = vec![x0];
        for &a in &p.alphas {
            let mut next: Vec<f64> = cur.iter().flat_map(|&x| f.apply(x + a)).collect();
            next.sort_by(f64::total_cmp);
            next.dedup();
            cur = next;
        }
        for x in cur {
            let x = wrap_period(x, p.period);
            if !finals.iter().any(|&y| {
                let d = wrap_period(x - y, p.period);
                d.min(p.period - d) <= 4.0 * f.tie
            }) {
                finals.push(x);
            }
        }
    }
    finals
}
