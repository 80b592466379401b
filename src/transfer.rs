//! The Stable-state Transference Graph G_S(α_T), the paper's Theorem and its localization strategy
//! (§II.B and §III).
//!
//! After the Orientation-fixed Strategy every stable face k has a known edge j_k flush with the jaw
//! (its Orientation-fixed Edge) and the jaw normal is D(α_f). The push P(D(α_f), α_T) then takes each
//! face to edge j_Tk = f_r(j_k, α_T) (Eq. 1, [`crate::planar::relative_transfer`]), and tipping about
//! that edge past its transitional angle lands the part on a stable face l ([`crate::tip`], Eq. 2).
//! The arcs k → l, weighted with θ_k, form G_S(α_T): a **functional graph** (one out-arc per node),
//! stored as a petgraph `DiGraph`. Its cycles are found by an iterative walk (petgraph's
//! `tarjan_scc` recurses and overflows the stack on large graphs), self-loops included.
//!
//! An arc whose tip is impossible (θ at or above the tilt limit, see [`crate::tip::TipEdge`]) is a
//! self-loop that no tilt can leave: it is marked `reachable: false` and its θ does not enter the
//! maxima below.
//!
//! **Exact α_T sweep.** j_Tk only changes where α_T crosses one of face k's push breakpoints
//! shifted by its Orientation-fixed Edge ([`crate::planar::PushFunction::critical_alphas`]). The
//! union of these critical values cuts [0, 2π) into finitely many open intervals on each of which
//! G_S is constant; each interval's graph is the one at its centre, and the interval is α_T's
//! tolerance. Intervals are reported as `[lo, hi]` with `lo ∈ [0, 2π)` and `hi > lo`; the last
//! one wraps past 2π, and their widths add up to exactly 2π. (The paper searched α_T discretely.)
//!
//! **Incremental sweep.** A part with thousands of stable faces has thousands of intervals, and
//! between two neighbouring centres only the faces with a critical value in between (or within
//! their tie tolerance of it) can change their pivot edge. So the sweep keeps every face's arc in
//! plain arrays, evaluates all faces at the first centre and only those faces again at each
//! next one, and keeps the cycles of the functional graph up to date as arcs change (a changed
//! arc breaks the cycle through its face, if any, and closes a new one exactly when the walk
//! from its new target comes back). The Theorem's conditions are checked on these arrays; a
//! petgraph [`TransferGraph`] is built only for the interval [`theorem`] chooses, and for every
//! interval when [`sweep`] is asked for all of them. The arcs are exactly those of a graph built
//! afresh at each centre (the tests compare the two on bundled and random parts).
//!
//! **Theorem.** The part can be driven from any state to one state if (i) the Lemma holds, (ii) for
//! some α_T, G_S(α_T) has exactly one loop G_s, and (iii) the largest θ on G_s is unique. The
//! strategy tilts by max Θ + ε for the first n − 1 tilts (every reachable arc fires, so every state
//! enters G_s) and by max Θ_s − ε for the following m − 1 (every loop arc fires except the largest,
//! so the part walks round the loop and stops at the source of the largest arc); each tilt is
//! preceded by the Orientation-fixed Strategy and P(D(α_f), α_T). The final face is the source of
//! the loop's largest arc.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt::Write as _;

use petgraph::graph::{DiGraph, NodeIndex};
use serde::Serialize;

use crate::device::Device;
use crate::hull::FaceId;
use crate::planar::{relative_transfer, PushFunction, PushOutcome};
use crate::pose::EdgeId;
use crate::pose::{Landscape, Rest};
use crate::replay::{Command, Pose, Replay};
use crate::tip::{transitional, TiltPiece, Tilts};

/// One arc k → l of G_S.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferArc {
    /// Source face k.
    pub from: FaceId,
    /// Destination stable face l.
    pub to: FaceId,
    /// Edge j_Tk of face k flush with the jaw when tipping (the pivot).
    pub pivot_edge: EdgeId,
    /// Transitional angle θ_kl.
    pub theta: f64,
    /// Whether the tip is physically possible (θ below the tilt limit).
    pub reachable: bool,
}

/// G_S(α_T) for one α_T interval.
#[derive(Debug, Clone, Serialize)]
pub struct TransferGraph {
    /// α_T used (the centre of `interval`).
    pub alpha_t: f64,
    /// The interval of α_T on which this graph holds.
    pub interval: [f64; 2],
    /// Arcs, one per stable face, in the order of `faces` given to [`transfer_graph`].
    pub arcs: Vec<TransferArc>,
    /// Cycles (loops) of the graph, each listed from its smallest face id, in arc order.
    pub loops: Vec<Vec<FaceId>>,
    /// Why the graph is not defined on this interval (a push tie or a marginal landing), if so.
    pub undefined: Option<String>,
    #[serde(skip)]
    graph: DiGraph<FaceId, f64>,
    /// Index in `arcs` of the arc leaving each face.
    #[serde(skip)]
    arc_of: HashMap<FaceId, usize>,
}

impl TransferGraph {
    /// The petgraph view: nodes are faces, edge weights θ.
    pub fn graph(&self) -> &DiGraph<FaceId, f64> {
        &self.graph
    }

    /// Arc leaving `face`. O(1).
    pub fn arc_from(&self, face: FaceId) -> Option<&TransferArc> {
        self.arc_of.get(&face).map(|&i| &self.arcs[i])
    }
}

/// One stable face as the transference stage sees it.
#[derive(Debug, Clone, Copy)]
pub struct FaceAfterStrategy<'a> {
    /// The face.
    pub face: FaceId,
    /// Its push function.
    pub push: &'a PushFunction,
    /// Its Orientation-fixed Edge j_k.
    pub fixed_edge: usize,
}

/// Builds G_S(α_T) for the device of `tilts` (the interval is recorded as given).
pub fn transfer_graph(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    alpha_t: f64,
    interval: [f64; 2],
    tilts: &Tilts,
) -> TransferGraph {
    transfer_graph_cached(land, faces, alpha_t, interval, tilts)
}

/// What the push P(D(α_f), α_T) and the tip that follows do with one face.
#[derive(Debug, Clone, PartialEq)]
enum FaceArc {
    /// The arc leaving the face.
    Arc(TransferArc),
    /// The push is a tie between these edges.
    Tie(Vec<usize>),
    /// Tipping over `pivot` does not end at rest on a face.
    Undecided { pivot: EdgeId, rest: Rest },
}

/// The [`FaceArc`] of `f` at `alpha_t`: the push turns the pivot edge to the jaw, and the tilt just
/// past the first breakpoint of its tilt function (the transitional angle, for the pivot model)
/// lands the part. A pivot with no breakpoint below the device's largest tilt is a self-loop no
/// tilt leaves (`reachable: false`, θ its transitional angle).
fn face_arc(land: &Landscape, f: &FaceAfterStrategy, alpha_t: f64, tips: &Tilts) -> FaceArc {
    let pivot = match relative_transfer(f.push, f.fixed_edge, alpha_t) {
        PushOutcome::Edge(e) => EdgeId(e),
        PushOutcome::Tie(c) => return FaceArc::Tie(c),
    };
    let tf = tips.get(f.face, pivot);
    let (to, theta, reachable) = match (tf.first_break(), tf.pieces.get(1)) {
        (Some(b), Some(TiltPiece::Lands { face, .. })) => (*face, b.theta, true),
        (Some(_), _) => {
            return FaceArc::Undecided {
                pivot,
                rest: Rest::Cycle,
            }
        }
        (None, _) => (f.face, transitional(land, f.face, pivot).0, false),
    };
    FaceArc::Arc(TransferArc {
        from: f.face,
        to,
        pivot_edge: pivot,
        theta,
        reachable,
    })
}

/// [`transfer_graph`] with the tips kept across calls (see [`face_arc`]).
fn transfer_graph_cached(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    alpha_t: f64,
    interval: [f64; 2],
    tips: &Tilts,
) -> TransferGraph {
    let arcs: Vec<FaceArc> = faces
        .iter()
        .map(|f| face_arc(land, f, alpha_t, tips))
        .collect();
    assemble(faces, &arcs, alpha_t, interval)
}

/// G_S from the [`FaceArc`] of every face (same order as `faces`).
fn assemble(
    faces: &[FaceAfterStrategy],
    face_arcs: &[FaceArc],
    alpha_t: f64,
    interval: [f64; 2],
) -> TransferGraph {
    let mut arcs = Vec::with_capacity(faces.len());
    let mut undefined = None;
    for (f, fa) in faces.iter().zip(face_arcs) {
        match fa {
            FaceArc::Arc(a) => arcs.push(a.clone()),
            FaceArc::Tie(c) => {
                undefined.get_or_insert_with(|| {
                    format!(
                        "face {}: the push P(D(α_f), {alpha_t:.6}) is a tie between edges {c:?}",
                        f.face.0
                    )
                });
            }
            FaceArc::Undecided { pivot, rest } => {
                undefined.get_or_insert_with(|| {
                    format!("face {}: tipping over edge {pivot} ends {rest:?}", f.face.0)
                });
            }
        }
    }
    let mut graph = DiGraph::with_capacity(faces.len(), arcs.len());
    let nodes: Vec<NodeIndex> = faces.iter().map(|f| graph.add_node(f.face)).collect();
    let node_of = node_of(faces);
    for a in &arcs {
        if let (Some(&i), Some(&j)) = (node_of.get(&a.from), node_of.get(&a.to)) {
            graph.add_edge(nodes[i], nodes[j], a.theta);
        }
    }
    // Arc of each face: the first leaving it, as a linear search would find it.
    let mut arc_of = HashMap::with_capacity(arcs.len());
    for (i, a) in arcs.iter().enumerate() {
        arc_of.entry(a.from).or_insert(i);
    }
    let loops = if undefined.is_none() {
        functional_cycles(&graph)
    } else {
        Vec::new()
    };
    TransferGraph {
        alpha_t,
        interval,
        arcs,
        loops,
        undefined,
        graph,
        arc_of,
    }
}

/// Node of each face: the first in `faces` order, as a linear search would find it.
fn node_of(faces: &[FaceAfterStrategy]) -> HashMap<FaceId, usize> {
    let mut node_of: HashMap<FaceId, usize> = HashMap::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        node_of.entry(f.face).or_insert(i);
    }
    node_of
}

/// Walks a graph in which every node has at most one out-arc (`next`), and hands each cycle to
/// `on_cycle` as its nodes in arc order, from where the walk met it. Iterative, O(V); `mark` and
/// `walk` are scratch buffers kept by callers that walk many graphs.
fn for_each_cycle(
    next: &[Option<usize>],
    mark: &mut Vec<u8>,
    walk: &mut Vec<usize>,
    mut on_cycle: impl FnMut(&[usize]),
) {
    let n = next.len();
    // 0 = unvisited, 1 = on the current walk, 2 = finished.
    mark.clear();
    mark.resize(n, 0);
    for s in 0..n {
        walk.clear();
        let mut cur = Some(s);
        while let Some(c) = cur {
            if mark[c] != 0 {
                if mark[c] == 1 {
                    let pos = walk.iter().position(|&w| w == c).unwrap_or(0);
                    on_cycle(&walk[pos..]);
                }
                break;
            }
            mark[c] = 1;
            walk.push(c);
            cur = next[c];
        }
        for &w in walk.iter() {
            mark[w] = 2;
        }
    }
}

/// A cycle's nodes as face ids, listed from the smallest, following the arcs.
fn cycle_faces(cycle: &[usize], face: impl Fn(usize) -> FaceId) -> Vec<FaceId> {
    let mut cyc: Vec<FaceId> = cycle.iter().map(|&w| face(w)).collect();
    let start = (0..cyc.len()).min_by_key(|&i| cyc[i]).unwrap_or(0);
    cyc.rotate_left(start);
    cyc
}

/// Cycles of a graph in which every node has at most one out-arc, found iteratively in O(V).
/// Each cycle is listed from its smallest node weight, following the arcs.
pub fn functional_cycles(graph: &DiGraph<FaceId, f64>) -> Vec<Vec<FaceId>> {
    let n = graph.node_count();
    let next: Vec<Option<usize>> = (0..n)
        .map(|i| graph.neighbors(NodeIndex::new(i)).next().map(|j| j.index()))
        .collect();
    let mut cycles = Vec::new();
    for_each_cycle(&next, &mut Vec::new(), &mut Vec::new(), |c| {
        cycles.push(cycle_faces(c, |w| graph[NodeIndex::new(w)]));
    });
    cycles.sort();
    cycles
}

/// Critical α_T values in [0, 2π), sorted, merged within `tol`.
pub fn critical_alpha_t(faces: &[FaceAfterStrategy], tol: f64) -> Vec<f64> {
    let mut c: Vec<f64> = faces
        .iter()
        .flat_map(|f| f.push.critical_alphas(f.fixed_edge))
        .map(|a| a.rem_euclid(std::f64::consts::TAU))
        .collect();
    c.sort_by(f64::total_cmp);
    c.dedup_by(|a, b| (*a - *b).abs() <= tol);
    if c.len() > 1 && c[0] + std::f64::consts::TAU - c[c.len() - 1] <= tol {
        c.pop();
    }
    c
}

/// The α_T intervals of the exact sweep, in order: `[c_i, c_{i+1}]`, the last one wrapping past
/// 2π (one interval [0, 2π] without critical values).
fn sweep_intervals(land: &Landscape, faces: &[FaceAfterStrategy]) -> Vec<[f64; 2]> {
    let c = critical_alpha_t(faces, land.tolerances().angle);
    let tau = std::f64::consts::TAU;
    if c.is_empty() {
        return vec![[0.0, tau]];
    }
    (0..c.len())
        .map(|i| {
            let hi = if i + 1 < c.len() {
                c[i + 1]
            } else {
                c[0] + tau
            };
            [c[i], hi]
        })
        .collect()
}

/// The α_T at which the graph of an interval is built: its centre, in [0, 2π).
fn interval_centre(iv: [f64; 2]) -> f64 {
    ((iv[0] + iv[1]) / 2.0).rem_euclid(std::f64::consts::TAU)
}

/// Distance beyond a push function's tie tolerance within which a critical α counts as near an
/// α_T interval: far above the rounding of ψ_j + α (~1e-15 rad), far below any tolerance, so a
/// face whose critical values all lie farther from two interval centres and everything between
/// them certainly has the same outcome at both.
const CHANGE_MARGIN: f64 = 1e-9;

/// The arc of every face at one α_T of the sweep, in plain arrays (no graph), updated face by
/// face as the sweep moves from one interval centre to the next.
struct SweepState<'f, 'a> {
    faces: &'f [FaceAfterStrategy<'a>],
    node_of: HashMap<FaceId, usize>,
    arcs: Vec<FaceArc>,
    /// Node of the arc's destination (None for no arc, or a destination not among `faces`).
    next: Vec<Option<usize>>,
    /// Faces whose arc is a tie or undecided: the graph is undefined while any is.
    undefined: usize,
    /// The verdict of the arcs as they were when it was last asked for, if none changed since.
    verdict: Option<Verdict>,
    /// Whether each node lies on a cycle of `next` (kept up to date once `cycles` is).
    on_cycle: Vec<bool>,
    /// One node of each cycle; None until the first interval's arcs are all set.
    cycles: Option<HashSet<usize>>,
}

impl<'f, 'a> SweepState<'f, 'a> {
    fn new(faces: &'f [FaceAfterStrategy<'a>]) -> Self {
        SweepState {
            faces,
            node_of: node_of(faces),
            arcs: vec![FaceArc::Tie(Vec::new()); faces.len()],
            next: vec![None; faces.len()],
            undefined: faces.len(),
            verdict: None,
            on_cycle: vec![false; faces.len()],
            cycles: None,
        }
    }

    fn set(&mut self, i: usize, arc: FaceArc) {
        if self.arcs[i] == arc {
            return;
        }
        self.verdict = None;
        let was_defined = matches!(self.arcs[i], FaceArc::Arc(_));
        let next = match &arc {
            FaceArc::Arc(a) => self.node_of.get(&a.to).copied(),
            _ => None,
        };
        self.relink(i, next);
        match (was_defined, matches!(arc, FaceArc::Arc(_))) {
            (true, false) => self.undefined += 1,
            (false, true) => self.undefined -= 1,
            _ => {}
        }
        self.arcs[i] = arc;
    }

    /// Finds the cycles of `next` afresh (after the first interval's arcs are set).
    fn find_cycles(&mut self) {
        let mut reps = HashSet::new();
        self.on_cycle.fill(false);
        let on_cycle = &mut self.on_cycle;
        for_each_cycle(&self.next, &mut Vec::new(), &mut Vec::new(), |c| {
            reps.insert(c[0]);
            for &v in c {
                on_cycle[v] = true;
            }
        });
        self.cycles = Some(reps);
    }

    /// Points node `i` at `to`, keeping the cycles up to date: a cycle through `i` is broken, and
    /// the new arc closes one exactly when the walk from `to` comes back to `i`. The walk stops at
    /// the first node of another cycle (or a node without arc), so it costs the length of the
    /// path from `to` into a cycle, not O(n).
    fn relink(&mut self, i: usize, to: Option<usize>) {
        if self.next[i] == to {
            return;
        }
        let Some(reps) = self.cycles.as_mut() else {
            self.next[i] = to;
            return;
        };
        if self.on_cycle[i] {
            let mut v = i;
            loop {
                self.on_cycle[v] = false;
                reps.remove(&v);
                match self.next[v] {
                    Some(w) if w != i => v = w,
                    _ => break,
                }
            }
        }
        self.next[i] = to;
        let mut v = to;
        let mut steps = 0;
        while let Some(u) = v {
            steps += 1;
            if steps > self.next.len() {
                // Only if the marks were wrong: a walk met a cycle none of its nodes knew.
                debug_assert!(false, "unmarked cycle");
                self.find_cycles();
                return;
            }
            if u == i {
                reps.insert(i);
                let mut w = i;
                loop {
                    self.on_cycle[w] = true;
                    match self.next[w] {
                        Some(x) if x != i => w = x,
                        _ => break,
                    }
                }
                break;
            }
            if self.on_cycle[u] {
                break;
            }
            v = self.next[u];
        }
    }

    /// The arc leaving `face`: (from, θ, reachable).
    fn arc_from(&self, face: FaceId) -> Option<(FaceId, f64, bool)> {
        match self.arcs.get(*self.node_of.get(&face)?)? {
            FaceArc::Arc(a) => Some((a.from, a.theta, a.reachable)),
            _ => None,
        }
    }

    /// How this graph fares under conditions (ii) and (iii), without building it: the cycles are
    /// kept up to date as arcs change, so this costs the length of the one loop when there is one.
    fn verdict(&mut self, tol: f64) -> Verdict {
        if let Some(v) = self.verdict {
            return v;
        }
        let v = self.evaluate(tol);
        self.verdict = Some(v);
        v
    }

    fn evaluate(&mut self, tol: f64) -> Verdict {
        if self.undefined > 0 {
            return Verdict::Undefined;
        }
        if self.cycles.is_none() {
            self.find_cycles();
        }
        let reps = self.cycles.as_ref().map_or(0, |r| r.len());
        let Some(&rep) = self
            .cycles
            .as_ref()
            .and_then(|r| r.iter().next())
            .filter(|_| reps == 1)
        else {
            return Verdict::Fails { loops: reps };
        };
        let mut cycle = vec![rep];
        while let Some(v) = self.next[cycle[cycle.len() - 1]].filter(|&v| v != rep) {
            cycle.push(v);
        }
        let faces = self.faces;
        let lp = cycle_faces(&cycle, |w| faces[w].face);
        match loop_verdict(&lp, |f| self.arc_from(f), tol) {
            Ok(_) => Verdict::Holds,
            Err(_) => Verdict::Fails { loops: 1 },
        }
    }

    fn graph(&self, alpha_t: f64, interval: [f64; 2]) -> TransferGraph {
        assemble(self.faces, &self.arcs, alpha_t, interval)
    }
}

/// A graph of the sweep under conditions (ii) and (iii) of the Theorem.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    /// A push tie or a marginal landing.
    Undefined,
    /// Defined, but not one loop with a unique largest θ.
    Fails { loops: usize },
    /// One loop with a unique largest θ (or a face no tilt leaves).
    Holds,
}

/// Runs the exact sweep, handing `visit` the state of each interval in order with its α_T.
///
/// Incremental: G_S(α_T) only changes where a face's pivot edge changes, i.e. near that face's
/// critical α values. All faces are evaluated at the first interval's centre; at each following
/// centre only the faces with a critical value within their tie tolerance (+ [`CHANGE_MARGIN`])
/// of the span from the previous centre are evaluated again, the others keep their arc. That
/// gives exactly the arcs of a graph built afresh at every centre, in O(n + p log p + c log p)
/// evaluations for n faces, p critical values and c intervals, instead of O(n · c).
///
/// Returns false, visiting nothing, when a face id occurs twice in `faces` (a graph whose node
/// has two out-arcs, which only the full construction reproduces).
fn sweep_incremental(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    tips: &Tilts,
    mut visit: impl FnMut(&mut SweepState, f64, [f64; 2]),
) -> bool {
    let mut state = SweepState::new(faces);
    if state.node_of.len() != faces.len() {
        return false;
    }
    let tau = std::f64::consts::TAU;
    let intervals = sweep_intervals(land, faces);
    // Every face's critical values in [0, 2π), sorted, with the margin around each.
    let mut points: Vec<(f64, usize)> = faces
        .iter()
        .enumerate()
        .flat_map(|(i, f)| {
            f.push
                .critical_alphas(f.fixed_edge)
                .into_iter()
                .map(move |a| (a.rem_euclid(tau), i))
        })
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let margin: Vec<f64> = faces
        .iter()
        .map(|f| f.push.tie_tolerance() + CHANGE_MARGIN)
        .collect();
    let widest = margin.iter().copied().fold(0.0, f64::max);
    // Stamp of the last interval a face was evaluated at (dedups a face met twice).
    let mut stamp = vec![usize::MAX; faces.len()];
    let mut prev_centre = 0.0;
    for (k, &iv) in intervals.iter().enumerate() {
        // Unwrapped centre, increasing with k.
        let centre = (iv[0] + iv[1]) / 2.0;
        let alpha_t = interval_centre(iv);
        if k == 0 {
            for (i, f) in faces.iter().enumerate() {
                state.set(i, face_arc(land, f, alpha_t, tips));
            }
        } else {
            let (lo, hi) = (prev_centre - widest, centre + widest);
            // The span [lo, hi] against the critical values and their copies 2π apart.
            for shift in [-tau, 0.0, tau, 2.0 * tau] {
                let from = points.partition_point(|p| p.0 + shift < lo);
                for &(x, i) in points[from..].iter().take_while(|p| p.0 + shift <= hi) {
                    let x = x + shift;
                    let near = x >= prev_centre - margin[i] && x <= centre + margin[i];
                    if near && stamp[i] != k {
                        stamp[i] = k;
                        state.set(i, face_arc(land, &faces[i], alpha_t, tips));
                    }
                }
            }
        }
        prev_centre = centre;
        visit(&mut state, alpha_t, iv);
    }
    true
}

/// The α_T intervals of the exact sweep, with one graph each.
///
/// Complexity: O(n · c) for n faces and c critical values (one graph of n arcs per interval),
/// plus one tip trace per distinct (face, pivot edge). The arcs are updated incrementally from
/// one interval to the next (see the module doc); only assembling each graph costs O(n).
pub fn sweep(land: &Landscape, faces: &[FaceAfterStrategy], tilts: &Tilts) -> Vec<TransferGraph> {
    let mut graphs = Vec::new();
    let tips = tilts;
    let incremental = sweep_incremental(land, faces, tips, |s, alpha_t, iv| {
        graphs.push(s.graph(alpha_t, iv));
    });
    if !incremental {
        graphs = sweep_rebuilding(land, faces, tips);
    }
    graphs
}

/// [`sweep`] building every graph afresh at its interval's centre: O(n) face evaluations per
/// interval. The reference for the incremental sweep, and the construction for `faces` with a
/// repeated face.
fn sweep_rebuilding(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    tips: &Tilts,
) -> Vec<TransferGraph> {
    sweep_intervals(land, faces)
        .into_iter()
        .map(|iv| transfer_graph_cached(land, faces, interval_centre(iv), iv, tips))
        .collect()
}

/// Which condition of the Theorem fails, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "condition", rename_all = "snake_case")]
pub enum TheoremFailure {
    /// Neither condition of the Lemma holds.
    Lemma {
        /// Explanation.
        reason: String,
    },
    /// No α_T interval gives a graph with exactly one loop.
    OneLoop {
        /// Explanation (loop counts seen).
        reason: String,
    },
    /// Every one-loop graph has a tie for the largest θ on its loop.
    UniqueMaximum {
        /// Explanation.
        reason: String,
    },
}

impl TheoremFailure {
    /// The failed condition in words, and the reason.
    pub fn describe(&self) -> (&'static str, &str) {
        match self {
            TheoremFailure::Lemma { reason } => ("the Lemma", reason),
            TheoremFailure::OneLoop { reason } => ("one loop", reason),
            TheoremFailure::UniqueMaximum { reason } => ("a unique largest θ on the loop", reason),
        }
    }
}

/// The paper's localization strategy as a concrete plan.
#[derive(Debug, Clone, Serialize)]
pub struct PaperPlan {
    /// Number of tilts n + m − 2.
    pub tilts: usize,
    /// Number of pushes (each tilt preceded by the Orientation-fixed Strategy and P(D(α_f), α_T)).
    pub pushes: usize,
    /// Tilt of the first n − 1 tilts, max Θ + ε.
    pub theta_first: f64,
    /// Valid interval of ε for `theta_first`.
    pub epsilon_first: [f64; 2],
    /// Tilt of the last m − 1 tilts, max Θ_s − ε (None when m = 1).
    pub theta_loop: Option<f64>,
    /// Valid interval of ε for `theta_loop`.
    pub epsilon_loop: Option<[f64; 2]>,
    /// Simulated from every stable face and every starting edge (and dense continuous turns), the
    /// plan ends on `final_face` every time.
    pub verified: bool,
    /// First failing start, when not verified.
    pub counterexample: Option<String>,
}

/// The Theorem check and, when it holds, the paper's plan.
#[derive(Debug, Clone, Serialize)]
pub struct TheoremReport {
    /// All three conditions hold.
    pub holds: bool,
    /// The first condition that fails.
    pub failed_condition: Option<TheoremFailure>,
    /// Every α_T interval whose graph has one loop with a unique maximum.
    pub alpha_t_intervals: Vec<[f64; 2]>,
    /// Chosen α_T: the centre of the widest satisfying interval.
    pub alpha_t: Option<f64>,
    /// The chosen graph's loop.
    pub r#loop: Option<Vec<FaceId>>,
    /// Θ: θ of every reachable arc of the chosen graph.
    pub theta_all: Vec<f64>,
    /// Θ_s: θ of the loop's reachable arcs.
    pub theta_loop: Vec<f64>,
    /// Where the strategy leaves the part.
    pub final_face: Option<FaceId>,
    /// The paper's plan.
    pub paper_plan: Option<PaperPlan>,
    /// Number of α_T intervals of the sweep.
    pub sweep_intervals: usize,
}

/// Why no interval of α_T gives one loop, in words: `intervals` intervals swept, `loop_counts`
/// the loop counts of those on which G_S(α_T) is defined.
fn one_loop_failure(intervals: usize, loop_counts: &BTreeSet<usize>) -> String {
    let over = if intervals == 1 {
        "on the one interval of α_T".to_string()
    } else {
        format!("on all {intervals} intervals of α_T")
    };
    if loop_counts.is_empty() {
        return format!("G_S(α_T) is undefined {over} (a push tie or a marginal landing)");
    }
    let counts: Vec<String> = loop_counts.iter().map(usize::to_string).collect();
    format!(
        "no interval of α_T gives one loop: {over} G_S(α_T) has {} loops where it is defined",
        counts.join(" or ")
    )
}

/// Largest value, and whether it is unique within `tol`.
fn unique_max(values: &[f64], tol: f64) -> Option<(f64, bool, Option<f64>)> {
    let mut v = values.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    let top = *v.first()?;
    let second = v.get(1).copied();
    Some((top, second.is_none_or(|s| top - s > tol), second))
}

/// Final face and Θ / Θ_s of a one-loop graph with a unique maximum, or why it fails.
fn loop_outcome(g: &TransferGraph, tol: f64) -> Result<(FaceId, Vec<f64>, Vec<f64>), String> {
    if g.undefined.is_some() || g.loops.len() != 1 {
        return Err(format!("{} loops", g.loops.len()));
    }
    let arc_from = |f| g.arc_from(f).map(|a| (a.from, a.theta, a.reachable));
    let (final_face, theta_loop) = loop_verdict(&g.loops[0], arc_from, tol)?;
    let theta_all: Vec<f64> = g
        .arcs
        .iter()
        .filter(|a| a.reachable)
        .map(|a| a.theta)
        .collect();
    Ok((final_face, theta_all, theta_loop))
}

/// Final face and Θ_s of the loop `lp` (faces in arc order), whose arcs are given by `arc_from`
/// as (from, θ, reachable), or why its largest θ is not unique.
fn loop_verdict(
    lp: &[FaceId],
    arc_from: impl Fn(FaceId) -> Option<(FaceId, f64, bool)>,
    tol: f64,
) -> Result<(FaceId, Vec<f64>), String> {
    let loop_arcs: Vec<(FaceId, f64, bool)> = lp.iter().filter_map(|&f| arc_from(f)).collect();
    // An unreachable arc in the loop is a face no tilt leaves: the loop is that single face.
    if let Some(a) = loop_arcs.iter().find(|a| !a.2) {
        return Ok((a.0, Vec::new()));
    }
    let theta_loop: Vec<f64> = loop_arcs.iter().map(|a| a.1).collect();
    match unique_max(&theta_loop, tol) {
        Some((top, true, _)) => {
            let src = loop_arcs
                .iter()
                .find(|a| a.1 == top)
                .map(|a| a.0)
                .ok_or("loop without arcs")?;
            Ok((src, theta_loop))
        }
        Some((top, false, _)) => Err(format!("largest θ {top:.6} on the loop is tied")),
        None => Err("loop without arcs".into()),
    }
}

/// [`Verdict`] of a built graph (as [`SweepState::verdict`] gives it without building one).
fn graph_verdict(g: &TransferGraph, tol: f64) -> Verdict {
    if g.undefined.is_some() {
        Verdict::Undefined
    } else if loop_outcome(g, tol).is_ok() {
        Verdict::Holds
    } else {
        Verdict::Fails {
            loops: g.loops.len(),
        }
    }
}

/// Checks the Theorem over the exact α_T sweep and builds the paper's plan.
///
/// `lemma_holds` / `lemma_reason` come from the Lemma; `ofs_pushes` are the Orientation-fixed
/// Strategy's relative jaw rotations (its first push, P(D(α_0), 0), included as 0).
///
/// Complexity: the sweep's arcs are updated incrementally (only the faces with a critical α_T
/// at an interval's boundary are evaluated again, see the module doc), and conditions (ii) and
/// (iii) are checked on those arrays, with the cycles kept up to date; a [`TransferGraph`] is
/// built only for the chosen interval. O(n + p log p + c log p) face evaluations for n faces, p
/// critical values and c intervals, plus per changed arc the walk from its target into a cycle
/// and per interval the length of its loop, plus one tip trace per distinct (face, pivot edge),
/// plus the plan's verification (O(faces · 3600) first pushes, then per start one lookup per
/// tilt: each (face, edge)'s preamble and landing are computed once).
pub fn theorem(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    lemma_holds: bool,
    lemma_reason: &str,
    ofs_pushes: &[f64],
    tilts: &Tilts,
) -> TheoremReport {
    let tol = land.tolerances().angle;
    let device = tilts.device();
    // Only the intervals that satisfy (ii) and (iii) are kept; the others are counted.
    let mut alpha_t_intervals: Vec<[f64; 2]> = Vec::new();
    let mut best: Option<(f64, [f64; 2])> = None;
    let mut loop_counts = BTreeSet::new();
    let mut tied = 0usize;
    let mut n_graphs = 0usize;
    let mut record = |verdict: Verdict, alpha_t: f64, iv: [f64; 2]| {
        n_graphs += 1;
        match verdict {
            Verdict::Holds => {
                alpha_t_intervals.push(iv);
                // The widest interval; the last of equally wide ones (as `Iterator::max_by`).
                let wider = best.is_none_or(|(_, b): (f64, [f64; 2])| {
                    (iv[1] - iv[0]).total_cmp(&(b[1] - b[0])).is_ge()
                });
                if wider {
                    best = Some((alpha_t, iv));
                }
            }
            Verdict::Fails { loops } => {
                loop_counts.insert(loops);
                if loops == 1 {
                    tied += 1;
                }
            }
            Verdict::Undefined => {}
        }
    };
    let tips = tilts;
    let incremental = sweep_incremental(land, faces, tips, |s, alpha_t, iv| {
        record(s.verdict(tol), alpha_t, iv);
    });
    if !incremental {
        for iv in sweep_intervals(land, faces) {
            let alpha_t = interval_centre(iv);
            let g = transfer_graph_cached(land, faces, alpha_t, iv, tips);
            record(graph_verdict(&g, tol), alpha_t, iv);
        }
    }
    // The chosen interval's graph, built afresh (it equals the sweep's arcs there).
    let best = best.and_then(|(alpha_t, iv)| {
        let g = transfer_graph_cached(land, faces, alpha_t, iv, tips);
        let outcome = loop_outcome(&g, tol);
        debug_assert!(outcome.is_ok(), "the sweep's verdict holds: {outcome:?}");
        outcome.ok().map(|(f, all, lp)| (g, f, all, lp))
    });
    let failed_condition = if !lemma_holds {
        Some(TheoremFailure::Lemma {
            reason: lemma_reason.to_string(),
        })
    } else if best.is_none() {
        if tied > 0 && loop_counts.contains(&1) {
            Some(TheoremFailure::UniqueMaximum {
                reason: format!(
                    "{tied} α_T interval(s) give one loop, but its largest θ is tied in each"
                ),
            })
        } else {
            Some(TheoremFailure::OneLoop {
                reason: one_loop_failure(n_graphs, &loop_counts),
            })
        }
    } else {
        None
    };
    let mut report = TheoremReport {
        holds: failed_condition.is_none(),
        failed_condition,
        alpha_t_intervals,
        alpha_t: None,
        r#loop: None,
        theta_all: Vec::new(),
        theta_loop: Vec::new(),
        final_face: None,
        paper_plan: None,
        sweep_intervals: n_graphs,
    };
    if let Some((g, final_face, all, lp)) = best {
        report.alpha_t = Some(g.alpha_t);
        report.r#loop = Some(g.loops[0].clone());
        report.final_face = Some(final_face);
        if lemma_holds {
            report.paper_plan = Some(paper_plan(
                land, faces, &g, final_face, &all, &lp, ofs_pushes, device,
            ));
        }
        report.theta_all = all;
        report.theta_loop = lp;
    }
    report
}

#[allow(clippy::too_many_arguments)]
fn paper_plan(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    g: &TransferGraph,
    final_face: FaceId,
    theta_all: &[f64],
    theta_loop: &[f64],
    ofs_pushes: &[f64],
    device: &Device,
) -> PaperPlan {
    let max_tilt = device.max_tilt;
    let n = faces.len();
    let m = g.loops[0].len();
    let max_all = theta_all.iter().copied().fold(0.0, f64::max);
    let epsilon_first = [0.0, max_tilt - max_all];
    let theta_first = max_all + (epsilon_first[0] + epsilon_first[1]) / 2.0;
    let (theta_loop_tilt, epsilon_loop) = match unique_max(theta_loop, land.tolerances().angle) {
        Some((top, _, Some(second))) => {
            let iv = [0.0, top - second];
            (Some(top - (iv[0] + iv[1]) / 2.0), Some(iv))
        }
        // A loop of one arc: any tilt below its θ keeps the part; half of it is the centre.
        Some((top, _, None)) => (Some(top / 2.0), Some([0.0, top])),
        None => (None, None),
    };
    let tilts = if theta_loop.is_empty() {
        n.saturating_sub(1)
    } else {
        n + m - 2
    };
    let tilt_angles: Vec<f64> = (0..tilts)
        .map(|k| {
            if k < n.saturating_sub(1) {
                theta_first
            } else {
                theta_loop_tilt.unwrap_or(0.0)
            }
        })
        .collect();
    let pushes = tilts * (ofs_pushes.len() + 1);
    let (verified, counterexample) = verify_paper_plan(
        land,
        faces,
        ofs_pushes,
        g.alpha_t,
        &tilt_angles,
        final_face,
        device,
    );
    PaperPlan {
        tilts,
        pushes,
        theta_first,
        epsilon_first,
        theta_loop: theta_loop_tilt,
        epsilon_loop,
        verified: verified && epsilon_first[1] > 0.0,
        counterexample,
    }
}

/// Replays the paper's plan from every stable face and from 3600 evenly spaced continuous jaw
/// angles per face, through the one replay of the mechanics ([`crate::replay`]) for `device`.
///
/// The model is deterministic once the first push has put an edge flush, so each start angle is
/// mapped through the first push (all 3600 of them, ties reported) and the rest of the plan is
/// replayed once per distinct first edge; where a tilt's preamble of pushes and the tilt take a
/// pose with an edge along the jaw is computed once per (face, edge).
pub fn verify_paper_plan(
    land: &Landscape,
    faces: &[FaceAfterStrategy],
    ofs_pushes: &[f64],
    alpha_t: f64,
    tilts: &[f64],
    final_face: FaceId,
    device: &Device,
) -> (bool, Option<String>) {
    const TURNS: usize = 3600;
    let mut replay = Replay::new(land, device);
    // Per (face, edge flush) and tilt index: the pose after the tilt's preamble and the tilt.
    let mut memo: HashMap<(FaceId, EdgeId, usize), Result<Pose, String>> = HashMap::new();
    for start in faces {
        let mut first_edges = BTreeSet::new();
        for s in 0..TURNS {
            let psi0 = s as f64 * std::f64::consts::TAU / TURNS as f64;
            // A start on a breakpoint is decided by noise in any model; it is not a plan failure.
            if let PushOutcome::Edge(e) = start.push.outcome(psi0) {
                first_edges.insert(e);
            }
        }
        for &e in &first_edges {
            let pose = Pose {
                face: start.face,
                jaw: start.push.flush_jaw_angle(e),
                edge: Some(EdgeId(e)),
            };
            match paper_replay(&mut replay, &mut memo, ofs_pushes, alpha_t, tilts, pose) {
                Ok((end, _)) if end.face == final_face => {}
                Ok((end, path)) => {
                    return (
                        false,
                        Some(format!(
                            "start on face {} with edge {e} flush ends on face {} instead of {}: {path}",
                            start.face.0, end.face.0, final_face.0
                        )),
                    )
                }
                Err(why) => return (false, Some(why)),
            }
        }
    }
    (true, None)
}

/// One run of the paper's plan from `pose` (an edge flush after the first push): before every
/// tilt the Orientation-fixed Strategy (its first push, by 0 from the current jaw, only after the
/// first tilt: the initial push is the first one's) and P(D(α_f), α_T). Returns the final pose and
/// the path taken.
fn paper_replay(
    replay: &mut Replay,
    memo: &mut HashMap<(FaceId, EdgeId, usize), Result<Pose, String>>,
    ofs_pushes: &[f64],
    alpha_t: f64,
    tilts: &[f64],
    mut pose: Pose,
) -> Result<(Pose, String), String> {
    let mut path = format!("face {}", pose.face.0);
    for (k, &theta) in tilts.iter().enumerate() {
        let skip = usize::from(k == 0);
        let commands: Vec<Command> = ofs_pushes
            .iter()
            .skip(skip)
            .chain(std::iter::once(&alpha_t))
            .map(|&a| Command::Push(a))
            .chain(std::iter::once(Command::Tilt(theta)))
            .collect();
        let mut run = |p: Pose| replay.run(p, &commands).map_err(|e| format!("{e}: {path}"));
        let next = match pose.edge {
            // After the first tilt the preamble's first push starts from the jaw, with or without
            // an edge along it; memoised where a flush edge fixes the pose.
            Some(e) => memo
                .entry((pose.face, e, usize::from(k > 0)))
                .or_insert_with(|| run(pose))
                .clone()?,
            None => run(pose)?,
        };
        let _ = write!(
            path,
            " [tilt {:.4}°] → face {}",
            theta.to_degrees(),
            next.face.0
        );
        pose = next;
    }
    Ok((pose, path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functional_cycles_finds_self_loops_and_long_cycles() {
        let mut g = DiGraph::new();
        let n: Vec<_> = (0..6).map(|i| g.add_node(FaceId(i))).collect();
        // 0→1→2→0, 3→3, 4→3, 5→0.
        for (a, b) in [(0, 1), (1, 2), (2, 0), (3, 3), (4, 3), (5, 0)] {
            g.add_edge(n[a], n[b], 0.0);
        }
        let c = functional_cycles(&g);
        assert_eq!(
            c,
            vec![vec![FaceId(0), FaceId(1), FaceId(2)], vec![FaceId(3)]]
        );
    }

    #[test]
    fn functional_cycles_handles_a_long_chain_without_recursion() {
        let mut g = DiGraph::new();
        let n: Vec<_> = (0..200_000).map(|i| g.add_node(FaceId(i))).collect();
        for i in 0..n.len() - 1 {
            g.add_edge(n[i], n[i + 1], 0.0);
        }
        g.add_edge(n[n.len() - 1], n[n.len() - 2], 0.0);
        let c = functional_cycles(&g);
        assert_eq!(c, vec![vec![FaceId(199_998), FaceId(199_999)]]);
    }

    /// The Theorem as it was first written: a full graph per interval, checked with
    /// [`loop_outcome`], the satisfying graphs kept and the widest chosen.
    fn theorem_reference(
        land: &Landscape,
        faces: &[FaceAfterStrategy],
        ofs_pushes: &[f64],
        tilts: &Tilts,
    ) -> TheoremReport {
        let tol = land.tolerances().angle;
        let device = tilts.device();
        let graphs = sweep_rebuilding(land, faces, tilts);
        let mut ok = Vec::new();
        let mut loop_counts = BTreeSet::new();
        let mut tied = 0usize;
        for g in &graphs {
            match loop_outcome(g, tol) {
                Ok((f, all, lp)) => ok.push((g, f, all, lp)),
                Err(_) if g.undefined.is_none() => {
                    loop_counts.insert(g.loops.len());
                    tied += usize::from(g.loops.len() == 1);
                }
                Err(_) => {}
            }
        }
        let best = ok.iter().max_by(|a, b| {
            let wa = a.0.interval[1] - a.0.interval[0];
            let wb = b.0.interval[1] - b.0.interval[0];
            wa.total_cmp(&wb)
        });
        let failed_condition = match best {
            Some(_) => None,
            None if tied > 0 && loop_counts.contains(&1) => Some(TheoremFailure::UniqueMaximum {
                reason: format!(
                    "{tied} α_T interval(s) give one loop, but its largest θ is tied in each"
                ),
            }),
            None => Some(TheoremFailure::OneLoop {
                reason: one_loop_failure(graphs.len(), &loop_counts),
            }),
        };
        TheoremReport {
            holds: failed_condition.is_none(),
            failed_condition,
            alpha_t_intervals: ok.iter().map(|o| o.0.interval).collect(),
            alpha_t: best.map(|b| b.0.alpha_t),
            r#loop: best.map(|b| b.0.loops[0].clone()),
            theta_all: best.map(|b| b.2.clone()).unwrap_or_default(),
            theta_loop: best.map(|b| b.3.clone()).unwrap_or_default(),
            final_face: best.map(|b| b.1),
            paper_plan: best
                .map(|b| paper_plan(land, faces, b.0, b.1, &b.2, &b.3, ofs_pushes, device)),
            sweep_intervals: graphs.len(),
        }
    }

    fn edges(g: &TransferGraph) -> Vec<(usize, usize, f64)> {
        g.graph()
            .raw_edges()
            .iter()
            .map(|e| (e.source().index(), e.target().index(), e.weight))
            .collect()
    }

    /// The incremental sweep and Theorem against the full per-interval construction; returns
    /// how many intervals were compared, and of them undefined and satisfying (ii) and (iii).
    fn assert_sweep_matches_rebuilding(land: &Landscape, name: &str) -> [usize; 3] {
        let Ok(mech) = crate::analysis::Mechanics::new(land) else {
            return [0; 3];
        };
        let faces = mech.faces_after();
        let device = Device::default();
        let tilts = Tilts::new(land, &device);
        let fast = sweep(land, &faces, &tilts);
        let slow = sweep_rebuilding(land, &faces, &tilts);
        assert_eq!(fast.len(), slow.len(), "{name}");
        for (a, b) in fast.iter().zip(&slow) {
            assert_eq!(
                serde_json::to_value(a).unwrap(),
                serde_json::to_value(b).unwrap(),
                "{name}, α_T {}",
                b.alpha_t
            );
            assert_eq!(edges(a), edges(b), "{name}, α_T {}", b.alpha_t);
        }
        let pushes = &mech.lemma.strategy.pushes;
        let want = theorem_reference(land, &faces, pushes, &tilts);
        // The Lemma's verdict only decides the failure named and whether the plan is built.
        let got = theorem(land, &faces, true, "", pushes, &tilts);
        assert_eq!(
            serde_json::to_value(&got).unwrap(),
            serde_json::to_value(&want).unwrap(),
            "{name}"
        );
        let tol = land.tolerances().angle;
        let count = |v: Verdict| slow.iter().filter(|g| graph_verdict(g, tol) == v).count();
        [slow.len(), count(Verdict::Undefined), count(Verdict::Holds)]
    }

    #[test]
    fn incremental_sweep_equals_the_full_construction_on_bundled_parts() {
        use crate::part::{Part, PartOptions};
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets");
        let mut paths: Vec<_> = ["bundled", "paper"]
            .iter()
            .flat_map(|d| std::fs::read_dir(dir.join(d)).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "obj"))
            .collect();
        paths.sort();
        // Two real meshes, when the shared folder is there (see tests/real_meshes.rs): symmetric
        // parts whose pushes tie on some intervals.
        let real = dir.join("../../shared/datasets/real");
        let real: Vec<_> = [
            "trimesh_models/sphere.ply",
            "pybullet_data/differential__diff_side.stl",
        ]
        .iter()
        .map(|p| real.join(p))
        .filter(|p| p.exists())
        .collect();
        let with_real = real.len() == 2;
        paths.extend(real);
        let mut seen = [0; 3];
        for path in &paths {
            let part = Part::load(path, &PartOptions::default()).unwrap();
            let n = assert_sweep_matches_rebuilding(&part.landscape(), &path.display().to_string());
            seen.iter_mut().zip(n).for_each(|(s, n)| *s += n);
        }
        // Non-vacuity: intervals of every kind were compared.
        assert!(
            paths.len() > 10 && seen[0] > 100 && (seen[1] > 0 || !with_real) && seen[2] > 0,
            "{} parts; intervals, undefined, satisfying: {seen:?}",
            paths.len()
        );
    }

    #[test]
    fn incremental_sweep_equals_the_full_construction_on_random_polyhedra() {
        use crate::hull::convex_hull;
        use crate::mass::mass_properties;
        use crate::shapes::random_convex;
        use crate::tolerance::Tolerances;
        let tol = Tolerances::default();
        for (seed, n) in (0..24).map(|s| (100 + s, 8 + 6 * s as usize)) {
            let shape = random_convex(seed, n).unwrap();
            let hull = convex_hull(&shape.vertices, &tol).unwrap();
            let com = mass_properties(&shape.vertices, &shape.triangles)
                .unwrap()
                .center_of_mass;
            let land = Landscape::new(&hull, com, &tol);
            assert_sweep_matches_rebuilding(&land, &format!("random_convex({seed}, {n})"));
        }
    }

    #[test]
    fn unique_max_reports_ties() {
        assert_eq!(
            unique_max(&[0.3, 0.9, 0.5], 1e-7),
            Some((0.9, true, Some(0.5)))
        );
        assert_eq!(unique_max(&[0.9, 0.9], 1e-7).map(|x| x.1), Some(false));
    }
}
