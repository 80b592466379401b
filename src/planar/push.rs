//! The flat-jaw push function of a convex polygon about O (Goldberg 1993 §3; Mason's rule).
//!
//! The **radius function** h(θ) = max_p p·(cos θ, sin θ) is the distance from O to the jaw line
//! when the jaw touches the part with contact normal θ = ψ + π (ψ the jaw angle, see
//! [`crate::planar`]). A normal push rotates the part so that h decreases, until h reaches a
//! local minimum; the push function maps ψ to the edge that ends flush.
//!
//! Geometry used, for edge k from vertex v_k to v_{k+1}, with ν_k its outward normal and β_k the
//! polar angle of v_k about O:
//! * `lead[k]`  = δ⁻_k = ν_k − β_k   = π/2 − φ_c(k) (the paper's φ_c at v_k),
//! * `trail[k]` = δ⁺_k = β_{k+1} − ν_k = π/2 − φ_a(k+1) (φ_a at v_{k+1}),
//!
//! both in (−π/2, π/2). Edge k is a local minimum of h (**stable**: the foot of the perpendicular
//! from O strictly inside the edge) iff δ⁻_k > 0 and δ⁺_k > 0; its edge is **marginal** when the
//! smaller of the two lies within ±`Tolerances::angle` of 0 (the foot on a vertex). Between two
//! consecutive stable edges h has exactly one local maximum — the **breakpoint** — at the
//! direction of the vertex farthest from O among the vertices between them (h(θ) ≤ |v| on the
//! cone of v, with equality at β_v, and every β_v between lies strictly between the two edge
//! normals). Edge normals are never maxima: h' jumps upwards by the edge length at each normal.
//!
//! The basin of stable edge k in jaw angles is the open interval between the breakpoints
//! before and after it; the push function is the step function ψ ↦ stable edge.
//!
//! Complexity: O(n) construction, O(log n) per query.

use nalgebra::Point2;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

use super::error::PlanarError;
use super::{wrap_pi, wrap_tau};
use crate::tolerance::Tolerances;

/// Stability of one edge under a normal push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeKind {
    /// Foot of the perpendicular from O strictly inside, beyond the angle tolerance.
    Stable,
    /// Foot within the angle tolerance of an end vertex: neither decided stable nor unstable.
    Marginal,
    /// The part rotates off this edge.
    Unstable,
}

/// Outcome of one push.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PushOutcome {
    /// This edge ends flush with the jaw.
    Edge(usize),
    /// The jaw angle is within the tolerance of a breakpoint, or in an interval a marginal edge or
    /// an edge the jaw's friction may hold contests (`PushFunction::contested`): any of these
    /// edges may end flush.
    Tie(Vec<usize>),
}

impl PushOutcome {
    /// The decided edge, if any.
    pub fn edge(&self) -> Option<usize> {
        match self {
            PushOutcome::Edge(e) => Some(*e),
            PushOutcome::Tie(_) => None,
        }
    }

    /// Every edge the outcome may be.
    pub fn candidates(&self) -> Vec<usize> {
        match self {
            PushOutcome::Edge(e) => vec![*e],
            PushOutcome::Tie(v) => v.clone(),
        }
    }
}

/// A local maximum of the radius function, where the push switches basin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Breakpoint {
    /// Jaw angle ψ in [0, 2π) at which the push switches basin.
    pub jaw_angle: f64,
    /// Polygon vertex the jaw touches there (the farthest vertex between two stable edges).
    pub vertex: usize,
    /// Stable edge just clockwise of the breakpoint (pushes slightly below `jaw_angle` end on it).
    pub before: usize,
    /// Stable edge just counter-clockwise.
    pub after: usize,
}

/// How the jaw's friction could hold one unstable edge ([`PushFunction::holds`]): the
/// perpendicular from O to the edge's line misses the edge by `miss` beyond its end `vertex`, and
/// a jaw of friction angle φ > `miss` holds the part once the edge is flush.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold {
    /// The edge.
    pub edge: usize,
    /// Its flush jaw angle, in [0, 2π).
    pub flush: f64,
    /// Whether the perpendicular misses the edge's start (lead < 0): the part turns off the edge
    /// towards the edges before it, and a held edge contests the jaw angles from its
    /// [`contest_start`](Hold::contest_start), just below its flush angle, up to its basin's end.
    /// Otherwise it misses the end (trail < 0) and contests those below, mirrored.
    pub toward_start: bool,
    /// The missed end vertex (polygon index).
    pub vertex: usize,
    /// The other edge at that vertex, whose flush angle bounds the vertex's cone.
    pub neighbour: usize,
    /// How far the perpendicular misses, seen from O (−lead or −trail), radians, > 0.
    pub miss: f64,
    /// The width of the missed vertex's cone of jaw angles, radians.
    pub cone: f64,
}

impl Hold {
    /// How far short of the flush angle a jaw of friction angle `friction` may stick on the
    /// missed vertex: the friction less the miss, within the vertex's cone (negative when the
    /// edge is not held).
    pub fn sticks(&self, friction: f64) -> f64 {
        (friction - self.miss).min(self.cone)
    }

    /// Whether a jaw of friction angle `friction` may stick anywhere on the missed vertex's cone:
    /// then the contest reaches the neighbouring edge's flush angle.
    pub fn spans_cone(&self, friction: f64) -> bool {
        self.sticks(friction) >= self.cone
    }

    /// The near end of the jaw angles the edge contests under a jaw of friction angle `friction`,
    /// not wrapped: its flush angle less [`sticks`](Hold::sticks) (plus, when it misses its end).
    /// Below the cone's limit it is the missed vertex's polar angle + π ∓ `friction`. For an edge
    /// the friction does not hold, where a hold would begin.
    pub fn contest_start(&self, friction: f64) -> f64 {
        if self.toward_start {
            self.flush - self.sticks(friction)
        } else {
            self.flush + self.sticks(friction)
        }
    }
}

/// ν: the polar angle in [0, 2π) of the outward normal of edge a → b of a counter-clockwise
/// polygon (the edge turned right). The jaw is flush with the edge at ν + π.
pub fn edge_normal(a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let e = b - a;
    wrap_tau((-e.x).atan2(e.y))
}

/// The push function of a convex polygon about the origin. Build with [`push_function`].
#[derive(Debug, Clone, Serialize)]
pub struct PushFunction {
    /// The polygon, counter-clockwise about O = origin.
    pub polygon: Vec<Point2<f64>>,
    /// ν_k: outward normal angle of edge k, in [0, 2π).
    pub normals: Vec<f64>,
    /// δ⁻_k = wrap(ν_k − β_k) (= π/2 − φ_c at v_k).
    pub lead: Vec<f64>,
    /// δ⁺_k = wrap(β_{k+1} − ν_k) (= π/2 − φ_a at v_{k+1}).
    pub trail: Vec<f64>,
    /// Classification of every edge.
    pub kinds: Vec<EdgeKind>,
    /// Stable edges in counter-clockwise order.
    pub stable_edges: Vec<usize>,
    /// `breakpoints[i]` lies between `stable_edges[i]` and `stable_edges[i + 1]` (cyclically).
    pub breakpoints: Vec<Breakpoint>,
    /// Per stable edge (same order), its basin [lo, hi] of jaw angles, lo in [0, 2π), hi > lo.
    pub basins: Vec<[f64; 2]>,
    /// Jaw-angle intervals [lo, hi] contested by a marginal edge, or by an edge the jaw's friction
    /// may hold ([`PushFunction::with_jaw_friction`]): (edge, lo, hi).
    pub contested: Vec<(usize, f64, f64)>,
    /// Human-readable list of degenerate cases found.
    pub degenerate: Vec<String>,
    /// Breakpoint jaw angles unwrapped increasing from `breakpoints[0]` (internal search array).
    #[serde(skip)]
    cuts: Vec<f64>,
    #[serde(skip)]
    tie: f64,
}

fn polar(p: &Point2<f64>) -> f64 {
    wrap_tau(p.y.atan2(p.x))
}

fn coord(p: &Point2<f64>) -> robust::Coord<f64> {
    robust::Coord { x: p.x, y: p.y }
}

/// Checks that `polygon` is strictly convex, counter-clockwise, finite, and holds the origin
/// strictly inside (robust predicates).
pub(crate) fn validate_polygon(polygon: &[Point2<f64>]) -> Result<(), PlanarError> {
    let n = polygon.len();
    if n < 3 {
        return Err(PlanarError::TooFewVertices { count: n });
    }
    if let Some(v) = polygon
        .iter()
        .position(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(PlanarError::NonFinite { vertex: v });
    }
    let o = Point2::origin();
    for k in 0..n {
        let (a, b, c) = (polygon[(k + n - 1) % n], polygon[k], polygon[(k + 1) % n]);
        let orient = robust::orient2d(coord(&a), coord(&b), coord(&c));
        if orient <= 0.0 {
            return Err(PlanarError::NotConvex { vertex: k, orient });
        }
        if robust::orient2d(coord(&b), coord(&c), coord(&o)) <= 0.0 {
            let e = c - b;
            let distance = (e.x * (o.y - b.y) - e.y * (o.x - b.x)) / e.norm();
            return Err(PlanarError::OriginOutside { edge: k, distance });
        }
    }
    Ok(())
}

/// Builds the push function of a convex polygon about the origin.
///
/// Arguments: `polygon`, strictly convex, counter-clockwise, with the origin (O, the projected
/// centre of mass) strictly inside; `tol`: only `tol.angle` is used.
///
/// Returns: the stable edges, breakpoints, basins, marginal edges and degenerate cases.
///
/// Complexity: O(n).
///
/// # Example
/// ```
/// use nalgebra::Point2;
/// use sensorless::planar::{push_function, PushOutcome};
/// use sensorless::Tolerances;
/// // A 2 × 1 rectangle about its centre: all four edges stable, breakpoints at the corners.
/// let r = [(-1.0, -0.5), (1.0, -0.5), (1.0, 0.5), (-1.0, 0.5)].map(|(x, y)| Point2::new(x, y));
/// let pf = push_function(&r, &Tolerances::default()).unwrap();
/// assert_eq!(pf.stable_edges, vec![0, 1, 2, 3]);
/// // Pushing straight up (ψ = π/2) puts the bottom edge 0 flush with the jaw.
/// assert_eq!(pf.outcome(std::f64::consts::FRAC_PI_2), PushOutcome::Edge(0));
/// ```
pub fn push_function(
    polygon: &[Point2<f64>],
    tol: &Tolerances,
) -> Result<PushFunction, PlanarError> {
    validate_polygon(polygon)?;
    let n = polygon.len();
    let tie = tol.angle;
    let beta: Vec<f64> = polygon.iter().map(polar).collect();
    let normals: Vec<f64> = (0..n)
        .map(|k| edge_normal(&polygon[k], &polygon[(k + 1) % n]))
        .collect();
    let lead: Vec<f64> = (0..n).map(|k| wrap_pi(normals[k] - beta[k])).collect();
    let trail: Vec<f64> = (0..n)
        .map(|k| wrap_pi(beta[(k + 1) % n] - normals[k]))
        .collect();
    let mut degenerate = Vec::new();
    let kinds: Vec<EdgeKind> = (0..n)
        .map(|k| {
            let m = lead[k].min(trail[k]);
            if m > tie {
                EdgeKind::Stable
            } else if m >= -tie {
                EdgeKind::Marginal
            } else {
                EdgeKind::Unstable
            }
        })
        .collect();
    for k in 0..n {
        if kinds[k] == EdgeKind::Marginal {
            let (which, v, d) = if lead[k] <= trail[k] {
                ("start", k, lead[k])
            } else {
                ("end", (k + 1) % n, trail[k])
            };
            degenerate.push(format!(
                "edge {k}: marginal, the perpendicular from O meets its line at its {which} vertex {v} \
                 (angle off {d:.3e} rad ≤ tolerance {tie:.1e}); zero-width basin, outcome near it is a tie"
            ));
        }
    }
    let stable_edges: Vec<usize> = (0..n).filter(|&k| kinds[k] == EdgeKind::Stable).collect();
    if stable_edges.is_empty() {
        return Err(PlanarError::NoStableEdge);
    }
    let m = stable_edges.len();
    let mut breakpoints = Vec::with_capacity(m);
    for i in 0..m {
        let a = stable_edges[i];
        let b = stable_edges[(i + 1) % m];
        // Vertices strictly after edge a up to the start of edge b (cyclic; all of them if m = 1).
        let count = if m == 1 { n } else { (b + n - a) % n };
        let mut best = (a + 1) % n;
        let mut best_r = polygon[best].coords.norm();
        for s in 2..=count {
            let v = (a + s) % n;
            let r = polygon[v].coords.norm();
            if r > best_r {
                best = v;
                best_r = r;
            }
        }
        breakpoints.push(Breakpoint {
            jaw_angle: wrap_tau(beta[best] + PI),
            vertex: best,
            before: a,
            after: b,
        });
    }
    // Unwrapped search array starting at breakpoint 0.
    let mut cuts = Vec::with_capacity(m);
    let base = breakpoints[0].jaw_angle;
    for bp in &breakpoints {
        let mut c = base + wrap_tau(bp.jaw_angle - base);
        if let Some(&last) = cuts.last() {
            if c <= last {
                c += TAU;
            }
        }
        cuts.push(c);
    }
    // Basin of stable edge i: from breakpoint i−1 to breakpoint i.
    let basins: Vec<[f64; 2]> = (0..m)
        .map(|i| {
            let lo = breakpoints[(i + m - 1) % m].jaw_angle;
            let hi_raw = breakpoints[i].jaw_angle;
            let width = if m == 1 { TAU } else { wrap_tau(hi_raw - lo) };
            [lo, lo + width]
        })
        .collect();
    let mut contested = Vec::new();
    for k in 0..n {
        if kinds[k] != EdgeKind::Marginal {
            continue;
        }
        // Conservative: the whole cone between the two end-vertex directions, plus the tolerance.
        let lo = beta[k].min(normals[k]) - tie;
        let hi_len = wrap_tau(beta[(k + 1) % n] - lo).max(wrap_tau(normals[k] - lo)) + tie;
        contested.push((k, wrap_tau(lo + PI), wrap_tau(lo + PI) + hi_len));
    }
    for (i, b) in basins.iter().enumerate() {
        if b[1] - b[0] <= 2.0 * tie {
            degenerate.push(format!(
                "edge {}: basin width {:.3e} rad within tolerance",
                stable_edges[i],
                b[1] - b[0]
            ));
        }
    }
    Ok(PushFunction {
        polygon: polygon.to_vec(),
        normals,
        lead,
        trail,
        kinds,
        stable_edges,
        breakpoints,
        basins,
        contested,
        degenerate,
        cuts,
        tie,
    })
}

impl PushFunction {
    /// The push function under a jaw with friction angle `friction` (atan μ_j, radians): an
    /// unstable edge whose perpendicular from O misses it by less than that angle (seen from O,
    /// its `lead` or `trail` above −`friction`) holds the part once it comes flush, since the
    /// contact force may then lean within the friction cone through O (Mason 1986; Peshkin and
    /// Sanderson 1988). A push that turns the part over that edge on the way to its stable edge may
    /// stop there: every push from the edge's flush angle to the end of its basin on the far side.
    /// So may a push with the jaw on the edge's missed end vertex while the line from that vertex
    /// to O lies within the friction cone: the jaw angles the remaining friction, `friction` less
    /// the miss, reaches short of the flush angle, within that vertex's cone. Those jaw angles are
    /// contested by the edge, as a marginal edge contests its cone: a push there is a tie of the
    /// two edges.
    ///
    /// In the rigid-body simulator an octagonal pocket's rounded corner, 10° facets about the
    /// centre of mass, stops a push on the facet whose perpendicular misses it by 1.3° (μ_j = 0.03,
    /// 1.7°) where the frictionless function turns the part by 75°
    /// (`tests/real_meshes.rs`, `a_push_the_jaw_s_friction_may_stop_on_a_facet_is_undecided`).
    pub fn with_jaw_friction(mut self, friction: f64) -> Self {
        // A friction angle within the tie tolerance (or NaN) holds nothing the tie does not.
        if friction.is_nan() || friction <= self.tie {
            return self;
        }
        let held: Vec<(usize, f64, f64)> = self
            .holds()
            .filter(|h| h.miss < friction)
            .map(|h| {
                let [lo_b, hi_b] = self.basins[self.locate(h.flush).0];
                let start = h.contest_start(friction);
                let (lo, hi) = if h.toward_start {
                    (start, h.flush + wrap_tau(hi_b - h.flush))
                } else {
                    (h.flush - wrap_tau(h.flush - lo_b), start)
                };
                (h.edge, wrap_tau(lo), wrap_tau(lo) + (hi - lo))
            })
            .collect();
        self.contested.extend(held);
        self
    }

    /// How the jaw's friction could hold each unstable edge ([`with_jaw_friction`](Self::with_jaw_friction)):
    /// which end vertex the perpendicular from O misses, by how much, and that vertex's cone. The
    /// one description of the hold, shared by the push function and the robustness margins
    /// (which keep an unheld edge unheld and a push short of a held one).
    pub fn holds(&self) -> impl Iterator<Item = Hold> + '_ {
        let n = self.len();
        (0..n)
            .filter(|&k| self.kinds[k] == EdgeKind::Unstable)
            .map(move |k| {
                let flush = self.flush_jaw_angle(k);
                // The part turns away from the end of the edge the perpendicular misses: towards
                // the edges before k when it misses the start (lead < 0), after k otherwise. The
                // jaw is on that end vertex from the neighbouring edge's flush angle to k's.
                if self.lead[k] < self.trail[k] {
                    Hold {
                        edge: k,
                        flush,
                        toward_start: true,
                        vertex: k,
                        neighbour: (k + n - 1) % n,
                        miss: -self.lead[k],
                        cone: wrap_tau(flush - self.flush_jaw_angle((k + n - 1) % n)),
                    }
                } else {
                    Hold {
                        edge: k,
                        flush,
                        toward_start: false,
                        vertex: (k + 1) % n,
                        neighbour: (k + 1) % n,
                        miss: -self.trail[k],
                        cone: wrap_tau(self.flush_jaw_angle((k + 1) % n) - flush),
                    }
                }
            })
    }

    /// Number of polygon edges.
    pub fn len(&self) -> usize {
        self.polygon.len()
    }

    /// Always false (a polygon has at least three edges).
    pub fn is_empty(&self) -> bool {
        self.polygon.is_empty()
    }

    /// The tie tolerance of [`PushFunction::outcome`] (`Tolerances::angle` when built): within it
    /// of a breakpoint a push is a tie.
    pub fn tie_tolerance(&self) -> f64 {
        self.tie
    }

    /// Jaw angle ψ_k = ν_k + π at which edge k is flush with the jaw, in [0, 2π).
    pub fn flush_jaw_angle(&self, edge: usize) -> f64 {
        wrap_tau(self.normals[edge] + PI)
    }

    /// Index into `stable_edges` of the basin containing jaw angle ψ, with the distance to the
    /// nearer breakpoint (no tie handling).
    #[inline]
    fn locate(&self, jaw_angle: f64) -> (usize, f64) {
        let m = self.cuts.len();
        let last = self.cuts[m - 1];
        // Reduce into [last − 2π, last).
        let x = last - TAU + wrap_tau(jaw_angle - (last - TAU));
        let idx = self.cuts.partition_point(|&c| c <= x);
        let idx = idx.min(m - 1);
        let below = if idx == 0 {
            x - (last - TAU)
        } else {
            x - self.cuts[idx - 1]
        };
        let above = self.cuts[idx] - x;
        (idx, below.min(above))
    }

    /// Distances (below, above) from jaw angle ψ within which [`PushFunction::outcome`] certainly
    /// keeps its value: to the nearer breakpoints less the tie tolerance and `margin`, and to the
    /// nearest end of a contested interval (`contested`) less `margin` (which must cover
    /// the rounding of the angles compared). None when ψ is within that distance of one.
    pub(crate) fn steady_span(&self, jaw_angle: f64, margin: f64) -> Option<(f64, f64)> {
        let (mut below, mut above) = if self.stable_edges.len() == 1 {
            (f64::INFINITY, f64::INFINITY)
        } else {
            let m = self.cuts.len();
            let last = self.cuts[m - 1];
            // As `locate`: ψ reduced into [last − 2π, last), between cuts[idx − 1] and cuts[idx].
            let x = last - TAU + wrap_tau(jaw_angle - (last - TAU));
            let idx = self.cuts.partition_point(|&c| c <= x).min(m - 1);
            let below = if idx == 0 {
                x - (last - TAU)
            } else {
                x - self.cuts[idx - 1]
            };
            let shrink = self.tie + margin;
            (below - shrink, self.cuts[idx] - x - shrink)
        };
        // Membership of a contested interval changes only at its ends (mod 2π).
        let x = wrap_tau(jaw_angle);
        for &(_, lo, hi) in &self.contested {
            let d = angular_distance(x, lo).min(angular_distance(x, hi)) - margin;
            below = below.min(d);
            above = above.min(d);
        }
        (below > 0.0 && above > 0.0).then_some((below, above))
    }

    /// The edge that ends flush after a push at jaw angle ψ (table frame, any real value).
    /// Within `Tolerances::angle` of a breakpoint, or inside a contested interval, the
    /// outcome is a [`PushOutcome::Tie`].
    ///
    /// Complexity: O(log n) (+ O(number of contested intervals)).
    // Inlined: callers ask for millions of outcomes, and the common case is a few comparisons.
    #[inline]
    pub fn outcome(&self, jaw_angle: f64) -> PushOutcome {
        let (idx, dist) = self.locate(jaw_angle);
        let near = dist <= self.tie && self.stable_edges.len() > 1;
        // The common case allocates nothing: the planner calls this for every state of every
        // candidate action.
        if !near && self.contested.is_empty() {
            return PushOutcome::Edge(self.stable_edges[idx]);
        }
        self.outcome_near(jaw_angle, idx, near)
    }

    /// [`outcome`](Self::outcome) where ψ is near a breakpoint or an edge contests some
    /// jaw angles: basin `idx` and whether ψ is within the tie tolerance of one of its ends.
    #[inline(never)]
    fn outcome_near(&self, jaw_angle: f64, idx: usize, near: bool) -> PushOutcome {
        let m = self.stable_edges.len();
        let edge = self.stable_edges[idx];
        let contested = |x: f64| {
            self.contested
                .iter()
                .any(|&(k, lo, hi)| k != edge && wrap_tau(x - lo) <= hi - lo)
        };
        if !near && !contested(wrap_tau(jaw_angle)) {
            return PushOutcome::Edge(edge);
        }
        let mut cands = vec![edge];
        if near {
            // Which side is the other breakpoint? Probe both neighbours of this basin.
            let prev = self.stable_edges[(idx + m - 1) % m];
            let next = self.stable_edges[(idx + 1) % m];
            let x = wrap_tau(jaw_angle);
            let near_lo = angular_distance(x, self.basins[idx][0]) <= self.tie;
            cands.push(if near_lo { prev } else { next });
        }
        let x = wrap_tau(jaw_angle);
        for &(k, lo, hi) in &self.contested {
            if wrap_tau(x - lo) <= hi - lo && !cands.contains(&k) {
                cands.push(k);
            }
        }
        if cands.len() == 1 {
            PushOutcome::Edge(edge)
        } else {
            cands.sort_unstable();
            cands.dedup();
            PushOutcome::Tie(cands)
        }
    }

    /// The basin [lo, hi] (jaw angles) of a stable edge, or `None` for an unstable/marginal one.
    pub fn basin_of(&self, edge: usize) -> Option<[f64; 2]> {
        self.stable_edges
            .iter()
            .position(|&e| e == edge)
            .map(|i| self.basins[i])
    }

    /// Critical relative rotations for a part with `edge` flush: the α in (−π, π] at which
    /// f_r(edge, α) changes value (breakpoints shifted by the flush jaw angle), sorted. Between
    /// two consecutive values the outcome is constant, so these enumerate every distinct action.
    pub fn critical_alphas(&self, edge: usize) -> Vec<f64> {
        let psi = self.flush_jaw_angle(edge);
        let mut v: Vec<f64> = self
            .breakpoints
            .iter()
            .map(|b| wrap_pi(b.jaw_angle - psi))
            .chain(
                self.contested
                    .iter()
                    .flat_map(|&(_, lo, hi)| [wrap_pi(lo - psi), wrap_pi(hi - psi)]),
            )
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    /// Half-widths of the interval of α around 0 that keeps `edge` flush: (−(π/2 − φ_c),
    /// π/2 − φ_a(next)) in the paper's notation, i.e. (−δ⁻, δ⁺) when the edge is stable.
    pub fn stay_interval(&self, edge: usize) -> Option<[f64; 2]> {
        let b = self.basin_of(edge)?;
        let psi = self.flush_jaw_angle(edge);
        let lo = -wrap_tau(psi - b[0]);
        Some([lo, lo + (b[1] - b[0])])
    }
}

fn angular_distance(a: f64, b: f64) -> f64 {
    wrap_pi(a - b).abs()
}

/// The Relative-Orientation Transference Mapping f_r of the paper's Eq. (1): with `edge` flush
/// with the jaw, the jaw turns by `alpha` (counter-clockwise positive seen from above) and
/// pushes; returns the edge that then ends flush.
///
/// Defined for every edge (including unstable ones, as a hypothetical start) and every α,
/// including jumps over several edges, which the paper's five cases only bound.
///
/// Complexity: O(log n). A pure function of its arguments.
pub fn relative_transfer(pf: &PushFunction, edge: usize, alpha: f64) -> PushOutcome {
    pf.outcome(pf.flush_jaw_angle(edge) + alpha)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// A square with one corner cut: the cut (edge 2) ends 1.34° short of the perpendicular from
    /// O, by hand from its ends (1, 0.9) and (0.14, 1); the part turns off it towards the top
    /// edge 3.
    fn cut_square() -> PushFunction {
        let p = [
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 0.9),
            (0.14, 1.0),
            (-1.0, 1.0),
        ]
        .map(|(x, y)| Point2::new(x, y));
        push_function(&p, &Tolerances::default()).unwrap()
    }

    #[test]
    fn a_jaw_with_friction_may_stop_on_an_edge_the_perpendicular_just_misses() {
        let plain = cut_square();
        assert_eq!(plain.kinds[2], EdgeKind::Unstable);
        assert!((plain.trail[2].to_degrees() + 1.337).abs() < 1e-3);
        let flush = plain.flush_jaw_angle(2);
        let basin = plain.basin_of(3).unwrap();
        // Without friction a push flush with the cut turns the part to the top edge.
        assert_eq!(plain.outcome(flush), PushOutcome::Edge(3));
        // μ_j = 0.03 (1.72°): from the basin's start the push may stop on the cut, and so may one
        // up to 1.72° − 1.34° past the cut's flush angle (the jaw on the cut's end vertex, the
        // centre of mass within the friction cone); beyond, and in the other basins, nothing
        // changes.
        let phi = 0.03_f64.atan();
        let sticks = phi + plain.trail[2];
        let held = plain.clone().with_jaw_friction(phi);
        assert_eq!(held.contested.len(), 1);
        let (k, lo, hi) = held.contested[0];
        assert_eq!(k, 2);
        assert!((lo - basin[0]).abs() < 1e-12);
        assert!((hi - (flush + sticks)).abs() < 1e-12);
        for x in [basin[0] + 1e-3, flush, flush + 0.9 * sticks] {
            assert_eq!(held.outcome(x), PushOutcome::Tie(vec![2, 3]), "{x}");
        }
        for x in [flush + 1.1 * sticks, basin[1] - 1e-3] {
            assert_eq!(held.outcome(x), PushOutcome::Edge(3), "{x}");
        }
        // The top edge's own flush push still squares the part on it.
        assert_eq!(held.outcome(plain.flush_jaw_angle(3)), PushOutcome::Edge(3));
        let elsewhere = plain.flush_jaw_angle(0);
        assert_eq!(held.outcome(elsewhere), plain.outcome(elsewhere));
        // The contest's ends are critical values of every relative push.
        let alphas = held.critical_alphas(3);
        assert!(alphas
            .iter()
            .any(|&a| (a - wrap_pi(hi - plain.flush_jaw_angle(3))).abs() < 1e-12));
        // A friction angle short of the miss (μ_j = 0.02, 1.15°) holds nothing.
        let slight = plain.clone().with_jaw_friction(0.02_f64.atan());
        assert!(slight.contested.is_empty());
        // The hold as the margins read it: the cut misses its end vertex 3 by 1.34°, whose cone
        // runs to the top edge's flush angle; the contest's near end is the vertex's direction
        // + π + the friction angle, where a hold at 0.02 would begin too.
        let hold = plain.holds().find(|h| h.edge == 2).unwrap();
        assert!(!hold.toward_start);
        assert_eq!((hold.vertex, hold.neighbour), (3, 3));
        assert!((hold.miss - 1.337_f64.to_radians()).abs() < 1e-5);
        assert!((hold.cone - wrap_tau(plain.flush_jaw_angle(3) - flush)).abs() < 1e-12);
        assert!((hold.contest_start(phi) - hi).abs() < 1e-12);
        let beta = polar(&plain.polygon[3]);
        assert!((wrap_pi(hold.contest_start(phi) - (beta + PI + phi))).abs() < 1e-12);
        assert!(hold.contest_start(0.02_f64.atan()) < flush);
        assert!(!hold.spans_cone(phi) && hold.spans_cone(PI / 2.0));
        // Every unstable edge has its hold, and only those.
        let unstable = (0..plain.len()).filter(|&k| plain.kinds[k] == EdgeKind::Unstable);
        assert!(plain.holds().map(|h| h.edge).eq(unstable));
    }

    fn pts(v: &[(f64, f64)]) -> Vec<Point2<f64>> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    #[test]
    fn rectangle_basins_are_corner_to_corner() {
        // 2a × 2b rectangle about its centre. Edge 0 (bottom) flush at ψ = π/2; its basin is
        // bounded by the corner directions + π: corners (±a, −b) → ψ ∈ (π/2 − atan(a/b),
        // π/2 + atan(a/b)).
        let (a, b) = (2.0, 1.0);
        let r = pts(&[(-a, -b), (a, -b), (a, b), (-a, b)]);
        let pf = push_function(&r, &Tolerances::default()).unwrap();
        assert_eq!(pf.stable_edges, vec![0, 1, 2, 3]);
        let half = (a / b).atan();
        let basin = pf.basin_of(0).unwrap();
        assert!((basin[0] - (FRAC_PI_2 - half)).abs() < 1e-12);
        assert!((basin[1] - (FRAC_PI_2 + half)).abs() < 1e-12);
        let s = pf.stay_interval(1).unwrap();
        // Edge 1 (right side, |x| = a) stays for α ∈ (−atan(b/a), atan(b/a)).
        assert!((s[0] + (b / a).atan()).abs() < 1e-12 && (s[1] - (b / a).atan()).abs() < 1e-12);
        assert_eq!(relative_transfer(&pf, 0, half - 1e-3), PushOutcome::Edge(0));
        assert_eq!(relative_transfer(&pf, 0, half + 1e-3), PushOutcome::Edge(1));
        assert_eq!(
            relative_transfer(&pf, 0, -half - 1e-3),
            PushOutcome::Edge(3)
        );
        assert!(matches!(
            relative_transfer(&pf, 0, half),
            PushOutcome::Tie(ref v) if v == &vec![0, 1]
        ));
    }

    #[test]
    fn marginal_and_unstable_edges_are_classified_by_the_foot_of_the_perpendicular() {
        // Edge 1 runs from a = (5, −1) along d = (0.2, 1). The foot of O on its line is at
        // t = (O − a)·d / |d|² = ((−5)(0.2) + 1)/1.04 = 0: exactly on the start vertex → marginal.
        let q = pts(&[(-1.0, -1.0), (5.0, -1.0), (5.2, 0.0), (-1.0, 1.0)]);
        // With d = (0.4, 1): t = (−2 + 1)/1.16 < 0, the foot lies before the edge → unstable.
        let q2 = pts(&[(-1.0, -1.0), (5.0, -1.0), (5.4, 0.0), (-1.0, 1.0)]);
        let tol = Tolerances::default();
        let pf = push_function(&q, &tol).unwrap();
        assert_eq!(pf.kinds[1], EdgeKind::Marginal);
        assert!(!pf.degenerate.is_empty());
        let pf2 = push_function(&q2, &tol).unwrap();
        // t = ((−5)(0.4) + 1)/1.16 < 0: foot before the start vertex → unstable.
        assert_eq!(pf2.kinds[1], EdgeKind::Unstable);
        assert!(!pf2.stable_edges.contains(&1));
        // Its flush push rolls clockwise (contact normal decreasing) onto edge 0.
        assert_eq!(relative_transfer(&pf2, 1, 0.0), PushOutcome::Edge(0));
    }

    #[test]
    fn rejects_bad_polygons() {
        let tol = Tolerances::default();
        let cw = pts(&[(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)]);
        assert!(matches!(
            push_function(&cw, &tol),
            Err(PlanarError::NotConvex { .. })
        ));
        let off = pts(&[(1.0, -1.0), (3.0, -1.0), (3.0, 1.0), (1.0, 1.0)]);
        assert!(matches!(
            push_function(&off, &tol),
            Err(PlanarError::OriginOutside { edge: 3, .. })
        ));
    }
}
