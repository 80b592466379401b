//! The finite state model of a part under pushes, tilts and squeezes, as a [`BeliefModel`].
//!
//! # States
//! A [`State`] is the part resting on a **stable face** F with, relative to the jaw, either
//! * an edge k of F **flush with the jaw** ([`StateKind::Flush`]) — what a push leaves, and what a
//!   tip leaves when the pivot edge ends up along the jaw line; or
//! * a known **continuous turn** ([`StateKind::Rolled`]) — what a tip leaves when the part rolled
//!   on after landing ([`crate::tip::Landing`] with `edge == None`), and what a squeeze leaves when
//!   the edge it aligns lies on the far jaw. A push or squeeze may follow such a state, not a tilt
//!   (no edge lies along the jaw).
//!
//! Every state stores its **jaw angle** ψ in F's table frame, in the convention of
//! [`crate::planar`]: the direction the flat jaw moves when it pushes, ψ = ν_k + π for edge k
//! flush (ν_k its outward normal), ψ = jaw for a rolled state (the push direction carried into
//! the landing face's frame, [`crate::tip::Landing::jaw`]).
//!
//! The state set is built once and closed under every action: all (stable face, edge) pairs, plus
//! the rolled states that tips from them produce. Transitions:
//! * **push P(α)**: the jaw turns by α (counter-clockwise seen from above, relative to its current
//!   normal) and pushes: the part ends with edge `push(F).outcome(ψ + α)` flush (Goldberg 1993;
//!   the paper's f_r, Eq. 1). It changes only where ψ + α crosses a breakpoint of F's push
//!   function (or the end of an interval a marginal edge, or an edge the jaw's friction may hold,
//!   contests: [`crate::planar::PushFunction::with_jaw_friction`]). Where the device's jaw reaches
//!   beyond F ([`crate::lift`], "The footprint in the model") the jaw's footprint takes F's place:
//!   its push function's breakpoints bound the pushes, and a push ends in the state of the
//!   footprint's stable edge ([`JawStop`]): F's edge along it flush. Where no edge of F lies
//!   along it the initial push leaves a rolled state at its direction, and a later push is
//!   undecided, as it is where symmetric faces' footprints stop the jaw differently;
//! * **tilt T(θ)**: the part is tilted by θ about the jaw-aligned ground edge k, lifting F, and
//!   released: below k's transitional angle it falls back (same state), above it tips and lands
//!   where [`crate::tip::tip_edge`] says (the paper's f, Eq. 2). It changes only at the θ of the
//!   belief's edges, and is not defined for rolled states;
//! * **squeeze S(α)**: a parallel-jaw gripper turned by α (same convention as a push) closes on
//!   the part; its **reference jaw** is the one on the side the flat jaw was on, moving along ψ + α.
//!   The part turns to the nearest minimum of F's diameter function in the direction of descent
//!   (Goldberg 1993 §3; [`crate::planar::SqueezeFunction::settle`]), which leaves an edge flush
//!   with the reference jaw (a flush state) or with the opposite jaw (a rolled state whose turn is
//!   that edge's normal): the gripper is a rigid body, so every state of a belief sees the same
//!   reference jaw and the next rotation α stays well defined. The outcome changes only where
//!   ψ + α crosses a maximum of the diameter function (period π), and it does not depend on the
//!   centre of mass. A face whose diameter function is flat to first order somewhere
//!   ([`crate::planar::SqueezeFunction::degenerate`]) has undecided squeezes. Where the jaw's
//!   footprint reaches beyond F, the gripper's jaws touch it instead ([`crate::lift`],
//!   "Squeezes"): its diameter function decides, a squeeze that aligns a footprint edge no edge of
//!   F lies along leaves a rolled state, and one whose jaws lift the part is undecided
//!   ([`FaceSqueeze`]).
//!
//! # Actions of a belief
//! The critical parameters of a belief are the union of its states' critical values; between two
//! consecutive ones every state's outcome is constant, so the finitely many open intervals are all
//! the distinct actions. Each is taken at its **centre**, and an interval not wider than
//! 2 × [`Tolerances::angle`](crate::Tolerances) is dropped, so no parameter is ever within the
//! angle tolerance of a critical value (a tie). The interval's width is kept as the action's
//! robustness.
//!
//! The search asks for millions of these outcomes, so the model computes what it can once: each
//! state's critical rotations (`RelativeCuts`), its push outcome per interval between them
//! (`PushTable`, answering [`BeliefModel::apply`] for pushes clear of every critical value), and a
//! belief's push images one after another (`PushSweep`, [`BeliefModel::images`]), recomputing only
//! the outcomes of the states whose interval a rotation has left. Each gives exactly what
//! [`PlanModel::step`] gives (tests/plan.rs checks both).
//!
//! A restricted device ([`crate::device::DeviceLimits`]) only narrows the parameters: an interval is first cut to
//! the rotations the device can make (|α| ≤ `max_rotation`), and with a step size the parameter is
//! the commandable multiple nearest the centre of what is left, more than the angle tolerance from
//! both ends; the robustness is then twice its distance to the nearer end. The reported interval
//! is always the commandable part of the interval of equal effect.
//!
//! # Symmetry
//! With a non-trivial [`SymmetryGroup`], every state is replaced by the smallest-id state of its
//! orbit. Actions commute with symmetries (the mechanics sees only the hull and the centre of
//! mass), so beliefs of orbit representatives evolve exactly like the beliefs they stand for, and a
//! one-element belief is a pose unique up to symmetry.
//!
//! "Exactly" holds up to the symmetry's own tolerance: the group is found with vertices matched
//! within a length tolerance, so on a real mesh the critical values of a state and of its image
//! under a symmetry differ slightly (1e-7 … 1e-5 rad), more than the angle tolerance. An action
//! chosen between two critical values of the representatives could then fall on the other side of
//! a symmetric state's value. So the model measures this **symmetry slack** — the largest
//! difference between a state's critical values (push and squeeze breakpoints, transitional
//! angle) and those of its images — and keeps every parameter more than angle tolerance + slack
//! from the critical values (intervals narrower than twice that are dropped), which makes the
//! quotient exact for every action it offers. A tip's landing is found by rolling over the hull,
//! which can depend on detail below the symmetry tolerance (a finely faceted sphere, facets
//! across symmetric edges at different angles): every state's tilts take the consensus of its
//! orbit's, undecided (as a marginal landing is) wherever two of them land in different orbits.
//! [`PlanModel::ambiguous_tips`] counts the states for which that happens on tilts a device can
//! command with both landings decided, and [`PlanModel::tilt_disagreement`] keeps the first; a
//! breakpoint that only one of them has within its band is no such disagreement.
//!
//! # Rolled states
//! A tilt or squeeze that leaves no edge along the jaw ends in a rolled state: the face and the
//! jaw's turn in its table frame, with the spread of turns the piece's tilts give. Two of them on
//! one face whose turns and spreads both differ by less than the turn the part tolerance gives
//! the face's outline ([`crate::pose::RestingFace::frame_turn`]; the numerical angle tolerance
//! in the nominal model) are one pose of the real part, one state whose spread covers both:
//! otherwise the rounding of a float32 file makes symmetric landings distinct states that a plan
//! must tell apart. The symmetry image of a rolled state is the nearest rolled state within the
//! turn the group's tolerance (a length) gives the image face's outline; that is wider than the
//! merging resolution, and the symmetry slack measures what the difference costs.
//!
//! # Release yaw
//! A part released from a tilt lands turned about the vertical by up to the device's release
//! yaw δ ([`crate::device::Device::release_yaw`]), whether it tipped or fell back, and nothing
//! squares it until the next push or squeeze. So a flush state also counts the tilts since then
//! ([`State::releases`], n): its jaw angle is uncertain by n·δ more, which widens the bands the
//! next push or squeeze keeps clear of, and a tilt from it leads to states of n + 1 (a tilt
//! below every breakpoint is no longer the identity). Every state of a belief has seen the same
//! commands, so they share n. The tilt turns the part about its own edge along the jaw, so its
//! breakpoints do not move; it is undecided where n·δ reaches half the angle between that edge
//! and the face's next (the device may then tilt about that one) and after
//! [`MAX_RELEASES`] tilts in a row. For the same reason such a state is no goal: the plan
//! could not say which edge ends along the jaw. A rolled landing's spread takes the (n + 1)·δ
//! instead. With δ = 0 (the paper's device, and the nominal model the margins linearise, which
//! take the yaw as a condition of their own) no state counts releases.

use std::f64::consts::{PI, TAU};

use serde::Serialize;

use super::error::PlanError;
use super::search::{image, BeliefModel, Choice};
use super::symmetry::SymmetryGroup;
use super::{ActionSet, Costs, PlanOptions};
use crate::device::Device;
use crate::hull::FaceId;
use crate::lift::{lift_frictions, FaceSqueeze, Footprint, PlanLift};
use crate::planar::{push_function, wrap_pi, wrap_tau, PushFunction};
use crate::pose::EdgeId;
use crate::pose::Landscape;
use crate::pose::{RestingFace, Stability};
use crate::tip::{fell_back, BreakKind, Landing, TiltPiece, Tilts};
use crate::tolerance::PartTolerance;
use crate::FastMap;

/// Index of a state in [`PlanModel::states`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(transparent)]
pub struct StateId(pub u32);

/// What is along the jaw in a state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StateKind {
    /// Edge `edge` of the face's table-frame polygon is flush with the jaw.
    Flush {
        /// Edge index in the face's table-frame polygon.
        edge: EdgeId,
    },
    /// The jaw-side direction has polar angle `turn` in the face's table frame, no edge along it;
    /// where a tilt's landing depends on the tilt continuously, the jaw direction is only known
    /// to lie within `spread` of it.
    Rolled {
        /// Polar angle in [0, 2π).
        turn: f64,
        /// Half-width of the jaw directions the state stands for, radians (0: exactly known).
        spread: f64,
    },
}

/// One state of the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct State {
    /// The stable face the part rests on.
    pub face: FaceId,
    /// What is along the jaw.
    pub kind: StateKind,
    /// Jaw angle ψ (push direction) in the face's table frame, in [0, 2π).
    pub jaw: f64,
    /// Tilts since the last push or squeeze, for a flush state (module doc, "Release yaw"): the
    /// part may have landed turned by up to this many times the device's release yaw. Always 0
    /// for a rolled state, whose spread covers it.
    pub releases: u8,
    #[serde(skip)]
    slot: usize,
}

impl State {
    /// The flush edge, if any.
    pub fn edge(&self) -> Option<EdgeId> {
        match self.kind {
            StateKind::Flush { edge } => Some(edge),
            StateKind::Rolled { .. } => None,
        }
    }
}

/// One action with its parameter (radians) and the interval of parameters with the same effect.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// Turn the jaw by `alpha` (counter-clockwise seen from above) and push.
    Push {
        /// Relative jaw rotation, in (−π, π].
        alpha: f64,
        /// The interval [lo, hi] around `alpha` (unwrapped: it may extend past ±π).
        interval: [f64; 2],
    },
    /// Tilt by `theta` about the jaw-aligned ground edge, lifting the resting face, and release.
    Tilt {
        /// Tilt angle, in (0, max_tilt].
        theta: f64,
        /// The interval [lo, hi] around `theta`.
        interval: [f64; 2],
    },
    /// Turn the gripper by `alpha` (counter-clockwise seen from above) and squeeze.
    Squeeze {
        /// Relative rotation of the gripper's reference jaw, in (−π, π].
        alpha: f64,
        /// The interval [lo, hi] around `alpha` (unwrapped: it may extend past ±π).
        interval: [f64; 2],
    },
}

impl From<&Action> for crate::replay::Command {
    fn from(a: &Action) -> Self {
        use crate::replay::Command;
        match *a {
            Action::Push { alpha, .. } => Command::Push(alpha),
            Action::Tilt { theta, .. } => Command::Tilt(theta),
            Action::Squeeze { alpha, .. } => Command::Squeeze(alpha),
        }
    }
}

impl Action {
    /// The parameter.
    pub fn angle(&self) -> f64 {
        match *self {
            Action::Push { alpha, .. } | Action::Squeeze { alpha, .. } => alpha,
            Action::Tilt { theta, .. } => theta,
        }
    }

    /// The interval of parameters with the same effect.
    pub fn interval(&self) -> [f64; 2] {
        match *self {
            Action::Push { interval, .. }
            | Action::Tilt { interval, .. }
            | Action::Squeeze { interval, .. } => interval,
        }
    }

    /// The same action with its parameter moved to fraction `t` ∈ (0, 1) of its interval.
    pub fn at_fraction(&self, t: f64) -> Action {
        match *self {
            Action::Push { interval, .. } => Action::Push {
                alpha: wrap_pi(interval[0] + t * (interval[1] - interval[0])),
                interval,
            },
            Action::Tilt { interval, .. } => Action::Tilt {
                theta: interval[0] + t * (interval[1] - interval[0]),
                interval,
            },
            Action::Squeeze { interval, .. } => Action::Squeeze {
                alpha: wrap_pi(interval[0] + t * (interval[1] - interval[0])),
                interval,
            },
        }
    }
}

/// The tilt function of a flush state ([`crate::tip::tilt_function`]) on the model's states.
#[derive(Debug, Clone, PartialEq)]
struct TiltTable {
    /// Breakpoints in (0, max_tilt), increasing.
    breaks: Vec<f64>,
    /// Half-width of the band around each breakpoint that no tilt may enter: the device's tilt
    /// accuracy and how far the part's tolerances may move the breakpoint.
    bands: Vec<f64>,
    /// Where each breakpoint comes from.
    kinds: Vec<BreakKind>,
    /// `targets[i]` between breakpoints i − 1 and i (0 from 0: the state the part falls back
    /// to); `None` where the outcome is undecided.
    targets: Vec<Option<StateId>>,
}

/// Where two of the tables [`TiltTable::consensus`] joins land in different orbits.
struct PieceDisagreement {
    /// The two tables, as indices into the joined ones.
    members: [usize; 2],
    /// The tilts of the piece clear of its bands, radians.
    range: [f64; 2],
    /// Where each of the two lands there.
    landings: [Option<StateId>; 2],
}

impl TiltTable {
    /// The table of the tilts that have one effect on every part whose table is in `tables`
    /// (symmetric states, compared through `rep`): all their breakpoints (a breakpoint of several
    /// at once, to 1e-12 rad, once with the widest band), and on each piece between two of them
    /// the target they all land in, undecided where two of them differ or one is undecided.
    ///
    /// Also the first piece a device can command (wider than the bands of its two breakpoints,
    /// starting clear of its band below `max_tilt`) on which two of them land in different
    /// orbits, both decided: their landings are not symmetric.
    /// A piece that one of them leaves undecided (its own breakpoint's band, a marginal landing)
    /// is no such disagreement: the real part may be either, and the consensus says so.
    fn consensus(
        tables: &[&TiltTable],
        rep: impl Fn(Option<StateId>) -> Option<StateId>,
        max_tilt: f64,
    ) -> (Self, Option<PieceDisagreement>) {
        let mut all: Vec<(f64, f64, BreakKind)> = tables
            .iter()
            .flat_map(|t| {
                t.breaks
                    .iter()
                    .zip(&t.bands)
                    .zip(&t.kinds)
                    .map(|((&b, &w), &k)| (b, w, k))
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64, BreakKind)> = Vec::with_capacity(all.len());
        for b in all {
            match merged.last_mut() {
                Some(last) if b.0 - last.0 <= 1e-12 => last.1 = last.1.max(b.1),
                _ => merged.push(b),
            }
        }
        let breaks: Vec<f64> = merged.iter().map(|b| b.0).collect();
        let mut disagree = None;
        let targets = (0..=breaks.len())
            .map(|i| {
                let lo = if i == 0 { 0.0 } else { breaks[i - 1] };
                let hi = breaks.get(i).copied().unwrap_or(lo + 1.0);
                let mid = 0.5 * (lo + hi);
                let landings: Vec<Option<StateId>> =
                    tables.iter().map(|t| rep(t.target_at(mid))).collect();
                let band_lo = if i == 0 { 0.0 } else { merged[i - 1].1 };
                let band_hi = merged.get(i).map_or(0.0, |b| b.1);
                let commandable = hi - lo > band_lo + band_hi && lo + band_lo < max_tilt;
                let decided = || landings.iter().enumerate().filter(|x| x.1.is_some());
                if let (true, None, Some((a, &ra))) = (commandable, &disagree, decided().next()) {
                    if let Some((b, _)) = decided().find(|x| *x.1 != ra) {
                        disagree = Some(PieceDisagreement {
                            members: [a, b],
                            // The last piece runs to the device's largest tilt.
                            range: [
                                lo + band_lo,
                                if i == breaks.len() {
                                    max_tilt
                                } else {
                                    (hi - band_hi).min(max_tilt)
                                },
                            ],
                            landings: [tables[a].target_at(mid), tables[b].target_at(mid)],
                        });
                    }
                }
                let first = landings[0]?;
                landings.iter().all(|&x| x == Some(first)).then_some(first)
            })
            .collect();
        let table = TiltTable {
            breaks,
            bands: merged.iter().map(|b| b.1).collect(),
            kinds: merged.iter().map(|b| b.2).collect(),
            targets,
        };
        (table, disagree)
    }

    /// The target of the piece `theta` lies in (bands not considered).
    fn target_at(&self, theta: f64) -> Option<StateId> {
        self.targets[self.breaks.partition_point(|&b| b < theta)]
    }

    /// The target at `theta`, or None within a band (plus the tie tolerance `tie`) of a
    /// breakpoint or where undecided.
    fn at(&self, theta: f64, tie: f64) -> Option<StateId> {
        let i = self.breaks.partition_point(|&b| b < theta);
        let near = |j: usize| {
            self.breaks
                .get(j)
                .is_some_and(|&b| (b - theta).abs() <= tie + self.bands[j])
        };
        if near(i) || (i > 0 && near(i - 1)) {
            return None;
        }
        self.targets[i]
    }
}

/// One stable face of the model.
#[derive(Debug, Clone)]
pub struct FaceModel {
    /// The hull face.
    pub face: FaceId,
    /// Its push function.
    pub push: PushFunction,
    /// Jaw angles in [0, 2π) at which the push outcome changes, sorted.
    pub critical: Vec<f64>,
    /// Half-width of the band around each of `critical` that no push may enter: the device's
    /// jaw accuracy, its friction band and how far the part's tolerances may move the value.
    pub critical_band: Vec<f64>,
    /// `flush[k]` is the state with edge k flush.
    pub flush: Vec<StateId>,
    /// Its squeezes, on the jaw's footprint where it reaches beyond the face
    /// ([`FaceSqueeze::of`]); `None` when the squeeze function is degenerate (squeezes on this
    /// face are undecided).
    pub squeeze: Option<FaceSqueeze>,
    /// Jaw angles in [0, 2π) at which the squeeze outcome changes (each maximum of the diameter
    /// function and its antipode), sorted.
    pub squeeze_critical: Vec<f64>,
    /// Half-width of the band around each of `squeeze_critical` (as `critical_band`).
    pub squeeze_band: Vec<f64>,
    /// `squeezed[i][side]`: the state a squeeze into stable orientation i leaves, with the
    /// reference jaw at θ*ᵢ (side 0) or θ*ᵢ + π (side 1); None where the gripper lifts the part
    /// (`crate::lift`, "Squeezes").
    pub squeezed: Vec<[Option<StateId>; 2]>,
    /// Not stable at the nominal centre of mass, but a face a real part may rest on
    /// ([`Landscape::may_rest_on`]: within the centre of mass's uncertainty, or marginal): a
    /// start, never a goal (the part may drain away from it).
    pub tentative: bool,
    /// `lift[k]`: the lift friction of a push that leaves edge k flush, for the device's jaw
    /// height, the least over the part's centre-of-mass and surface tolerances ([`crate::lift`];
    /// None: it never lifts the part).
    pub lift: Vec<Option<f64>>,
    /// `lifts[k]`: a push that leaves edge k flush lifts the part on the device's table
    /// ([`crate::lift::lifts`]), so it has no outcome.
    pub lifts: Vec<bool>,
    /// The jaw's footprint where it reaches beyond the face ([`Footprint::of`]): its push
    /// function, not the face's, then decides where a push ends.
    pub footprint: Option<Footprint>,
    /// Where pushes stop against each stable edge of the footprint's push function.
    pub footprint_stops: Vec<JawStop>,
}

/// A state the initial push may leave ([`FaceModel::starts`]): a stable edge of the face's
/// footprint as the model has it ([`Footprint::start_at`]), or of the face's push function.
#[derive(Debug, Clone, Copy)]
pub struct JawStop {
    /// The stable edge of the footprint's push function (of the face's, without a footprint).
    pub edge: usize,
    /// The state it leaves: the flush state of the face's edge along it, or a rolled state at
    /// its direction.
    pub state: StateId,
    /// The lift friction of a push that stops there (None: it never lifts the part).
    pub lift: Option<f64>,
    /// Whether that push lifts the part on the device's table.
    pub lifts: bool,
    /// Whether an edge of the face lies along it (the state is flush, not rolled).
    pub flush: bool,
    /// Whether the state's image under a symmetry of the part is no such stop of the image face
    /// (the footprints of symmetric faces differ below the symmetry's tolerance): pushes that
    /// stop here are undecided then, as tilts landing in different orbits are.
    pub ambiguous: bool,
}

impl FaceModel {
    /// The states the initial push may leave on this face, each with the lift friction of that
    /// push and whether it lifts the part: where the footprint stops the jaw
    /// ([`footprint_stops`](Self::footprint_stops)) when the jaw's footprint reaches beyond the
    /// face, its stable edges flush otherwise (as
    /// [`Replay::starts_on`](crate::replay::Replay::starts_on)).
    pub fn starts(&self) -> Vec<JawStop> {
        match &self.footprint {
            Some(_) => self.footprint_stops.clone(),
            None => self
                .push
                .stable_edges
                .iter()
                .map(|&e| JawStop {
                    edge: e,
                    state: self.flush[e],
                    lift: self.lift[e],
                    lifts: self.lifts[e],
                    flush: true,
                    ambiguous: false,
                })
                .collect(),
        }
    }

    /// The push function that decides where pushes on this face end: the footprint's where the
    /// jaw's footprint reaches beyond the face, the face's otherwise (None: the footprint has
    /// none, and pushes there are undecided). The stops' `edge`s are its stable edges.
    pub fn deciding_push(&self) -> Option<&PushFunction> {
        match &self.footprint {
            Some(fp) => fp.push.as_ref(),
            None => Some(&self.push),
        }
    }

    /// Where a push with the jaw moving along `jaw` ends, by the footprint's push function where
    /// the jaw's footprint reaches beyond the face and by the face's otherwise: None when it is
    /// undecided or lifts the part. (Bands are the caller's.)
    fn push_outcome(&self, jaw: f64) -> Option<StateId> {
        match &self.footprint {
            None => {
                let e = self.push.outcome(jaw).edge().filter(|&e| !self.lifts[e])?;
                Some(self.flush[e])
            }
            Some(fp) => {
                let k = fp.push.as_ref()?.outcome(jaw).edge()?;
                let stop = self.footprint_stops.iter().find(|x| x.edge == k)?;
                // Only the initial push may stop against a footprint edge no edge of the face lies
                // along (`crate::lift`, "The footprint in the model").
                (!stop.lifts && stop.flush && !stop.ambiguous).then_some(stop.state)
            }
        }
    }
}

/// The part model: stable faces, states, transitions, and the symmetry quotient.
#[derive(Debug, Clone)]
pub struct PlanModel<'l, 'h> {
    land: &'l Landscape<'h>,
    /// The stable faces.
    pub faces: Vec<FaceModel>,
    /// `slot_of[f]` is the index in `faces` of hull face f, if it is stable.
    pub slot_of: Vec<Option<usize>>,
    /// All states.
    pub states: Vec<State>,
    /// The flush state of each (flush state after no tilt, tilts since), where a tilt made it
    /// (module doc, "Release yaw").
    released: FastMap<(StateId, u8), StateId>,
    /// Per state, how uncertain its jaw angle is beyond the face's critical bands (the spread of
    /// a rolled state, the turn the part tolerance may give a flush edge), radians.
    jaw_uncertainty: Vec<f64>,
    tilts: Vec<Option<TiltTable>>,
    /// `rep[s]` is the representative of s's symmetry orbit (s itself without symmetry).
    pub rep: Vec<StateId>,
    /// The rolled states of each face slot: symmetry images look a turn up among these only.
    rolled: Vec<Vec<StateId>>,
    /// Each state's critical rotations of pushes and of squeezes (its face's critical jaw angles
    /// less its own jaw angle), computed once: every expansion of a belief needs them.
    push_cuts: RelativeCuts,
    squeeze_cuts: RelativeCuts,
    /// Each state's push outcome per interval of its critical rotations ([`PushTable`]).
    push_table: PushTable,
    actions: ActionSet,
    costs: Costs,
    device: Device,
    angle_tol: f64,
    /// How far a parameter stays from every critical value, per action kind: the angle tolerance
    /// plus the symmetry slack (module doc).
    margin: Margins,
    /// States whose tilts land, on some tilts a device can command, in another orbit than a
    /// symmetric state's; those tilts are undecided (module doc, "Symmetry").
    pub ambiguous_tips: usize,
    /// The first of those disagreements, for the reasons to name.
    pub tilt_disagreement: Option<TiltDisagreement>,
}

/// Two symmetric states whose tilts land in different orbits (module doc, "Symmetry"), on the
/// first such range of tilts a device can command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TiltDisagreement {
    /// The two states, images of each other under the symmetry group.
    pub states: [StateId; 2],
    /// The tilts, radians, on which they disagree.
    pub range: [f64; 2],
    /// Where each of them lands there.
    pub landings: [StateId; 2],
}

/// A distance in radians per action kind.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Margins {
    /// Jaw rotations of pushes.
    pub push: f64,
    /// Tilts.
    pub tilt: f64,
    /// Gripper rotations of squeezes.
    pub squeeze: f64,
}

impl<'l, 'h> PlanModel<'l, 'h> {
    /// Builds the model of the part in `land`.
    ///
    /// Arguments: the landscape (at the part's physical tolerances, which widen the bands around
    /// critical values), the symmetry group of its hull about the centre of mass (the identity
    /// alone disables the quotient), and the planner options (enabled actions, costs, the device;
    /// budgets are not used here).
    ///
    /// Errors: [`PlanError::NoStableFace`], [`PlanError::Planar`] when a stable face's polygon is
    /// rejected by [`push_function`].
    ///
    /// Complexity: one [`crate::tip::tilt_function`] per (stable face, edge), one squeeze function
    /// per stable face, and O(|G| · states) for the quotient. Squeeze functions are always built
    /// (they cost O(n log n) per face), but the states squeezes end in only when the options allow
    /// squeezes: without them [`Self::step`] leaves a squeeze undecided.
    pub fn new(
        land: &'l Landscape<'h>,
        symmetry: &SymmetryGroup,
        options: &PlanOptions,
    ) -> Result<Self, PlanError> {
        PlanModel::build(&Tilts::new(land, &options.device), symmetry, options, true)
    }

    /// [`PlanModel::new`] with the tilt functions taken from `tilts` (which must serve the
    /// options' device, [`Tilts::serves`]; otherwise they are computed afresh).
    pub fn with_tilts(
        tilts: &Tilts<'l, 'h>,
        symmetry: &SymmetryGroup,
        options: &PlanOptions,
    ) -> Result<Self, PlanError> {
        if tilts.serves(&options.device) {
            PlanModel::build(tilts, symmetry, options, true)
        } else {
            PlanModel::new(tilts.landscape(), symmetry, options)
        }
    }

    /// The model of [`PlanModel::new`] without bands: the nominal mechanics of the mesh and
    /// device as given, every outcome decided up to the numerical tie tolerance. What the margins
    /// linearise and replay ([`crate::margin`]), which measure how large the errors may be.
    pub fn nominal(
        land: &'l Landscape<'h>,
        symmetry: &SymmetryGroup,
        options: &PlanOptions,
    ) -> Result<Self, PlanError> {
        PlanModel::build(&Tilts::new(land, &options.device), symmetry, options, false)
    }

    /// [`PlanModel::nominal`] with the tilt functions taken from `tilts` (as
    /// [`PlanModel::with_tilts`]).
    pub fn nominal_with_tilts(
        tilts: &Tilts<'l, 'h>,
        symmetry: &SymmetryGroup,
        options: &PlanOptions,
    ) -> Result<Self, PlanError> {
        if tilts.serves(&options.device) {
            PlanModel::build(tilts, symmetry, options, false)
        } else {
            PlanModel::nominal(tilts.landscape(), symmetry, options)
        }
    }

    fn build(
        tilts: &Tilts<'l, 'h>,
        symmetry: &SymmetryGroup,
        options: &PlanOptions,
        bands: bool,
    ) -> Result<Self, PlanError> {
        let land = tilts.landscape();
        let tol = land.tolerances();
        let device = options.device;
        let (part, banded) = if bands {
            (*land.part_tolerance(), device)
        } else {
            (
                PartTolerance::exact(),
                Device {
                    jaw_accuracy: 0.0,
                    tilt_accuracy: 0.0,
                    jaw_friction: 0.0,
                    release_yaw: 0.0,
                    ..device
                },
            )
        };
        let mut faces = Vec::new();
        let mut slot_of = vec![None; land.faces.len()];
        let mut states = Vec::new();
        let mut jaw_uncertainty = Vec::new();
        // Faces a real part may rest on but for its nominal centre of mass and surface (within
        // their uncertainty, or marginal: `Landscape::may_rest_on`) are states too (tentative:
        // never a goal), so that a plan brings the part from there as well.
        for rf in land.faces.iter().filter(|f| land.may_rest_on(f.face)) {
            slot_of[rf.face.0] = Some(faces.len());
            let f = face_model(
                land,
                rf,
                &device,
                (&part, &banded),
                faces.len(),
                &mut states,
                &mut jaw_uncertainty,
            )?;
            faces.push(f);
        }
        if faces.iter().all(|f| f.tentative) {
            return Err(PlanError::NoStableFace);
        }
        let n_flush = states.len();
        // The rolled states of each face slot, in creation order.
        let mut rolled = vec![Vec::new(); faces.len()];
        // Two landings on one face whose turns differ by less than the part tolerance turns the
        // face's outline are one pose of the real part (module doc, "Rolled states").
        let resolution: Vec<f64> = faces
            .iter()
            .map(|f| tol.angle.max(land.faces[f.face.0].frame_turn(part.surface)))
            .collect();
        let mut released = FastMap::default();
        let mut build = StateBuilder {
            states: &mut states,
            jaw_uncertainty: &mut jaw_uncertainty,
            rolled: &mut rolled,
            resolution: &resolution,
            released: &mut released,
            release_yaw: banded.release_yaw,
        };
        footprint_stops(
            land,
            &mut faces,
            part.com + part.surface,
            &device,
            &mut build,
        );
        // Only for a device that squeezes: a squeeze's rolled state within the resolution of
        // another (a start, a landing) merges with it and widens its spread, so the states of a
        // device without a gripper must not depend on where squeezes would end.
        if options.actions.squeeze {
            squeezed_states(&mut faces, &mut build);
        }
        // When the initial push lifts the part from some pose, no plan exists and the search
        // stops before any action (`search_plan`, [`PlanModel::initial_lift`]): the tilt tables,
        // most of the model's cost, are left unbuilt. A tilt of such a model is undecided, never
        // wrong.
        let initial_lifts = faces.iter().any(|f| f.starts().iter().any(|x| x.lifts));
        // Every flush state gets its table, the released ones the tables make too (module doc,
        // "Release yaw"): they are appended while the tables are built.
        let mut tables = Vec::with_capacity(build.states.len());
        let mut s = 0;
        while s < build.states.len() {
            let flush = s < n_flush || build.states[s].releases > 0;
            tables.push(
                (flush && !initial_lifts)
                    .then(|| tilt_table(tilts, &faces, &slot_of, (&part, &banded), &mut build, s)),
            );
            s += 1;
        }
        let rep = (0..states.len() as u32).map(StateId).collect();
        let push_cuts = RelativeCuts::new(&states, &faces, &jaw_uncertainty, push_critical);
        let squeeze_cuts = RelativeCuts::new(&states, &faces, &jaw_uncertainty, squeeze_critical);
        let mut model = PlanModel {
            land,
            faces,
            slot_of,
            states,
            released,
            jaw_uncertainty,
            tilts: tables,
            rep,
            rolled,
            push_cuts,
            squeeze_cuts,
            push_table: PushTable::default(),
            actions: options.actions,
            costs: options.costs,
            device,
            angle_tol: tol.angle,
            margin: Margins {
                push: tol.angle,
                tilt: tol.angle,
                squeeze: tol.angle,
            },
            ambiguous_tips: 0,
            tilt_disagreement: None,
        };
        if symmetry.order() > 1 {
            model.set_representatives(symmetry);
        }
        // After the representatives: they mark the footprint stops symmetry leaves ambiguous.
        model.push_table = PushTable::new(&model);
        Ok(model)
    }

    /// The device the model was built for.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The actions a plan may use after its initial push.
    pub fn allowed(&self) -> ActionSet {
        self.actions
    }

    /// The landscape the model was built from.
    pub fn landscape(&self) -> &'l Landscape<'h> {
        self.land
    }

    /// The belief after the initial push from an unknown pose: every (stable face, stable edge of
    /// its push function), as orbit representatives, canonical.
    pub fn initial_belief(&self) -> Vec<StateId> {
        let mut b: Vec<StateId> = self
            .initial_states()
            .map(|s| self.rep[s.0 as usize])
            .collect();
        b.sort_unstable();
        b.dedup();
        b
    }

    /// Every concrete state the initial push can leave (no symmetry quotient), face by face
    /// ([`FaceModel::starts`]).
    pub fn initial_states(&self) -> impl Iterator<Item = StateId> + '_ {
        self.faces
            .iter()
            .flat_map(|f| f.starts().into_iter().map(|x| x.state))
    }

    /// The initial state whose push lifts the part most easily (the least lift friction), if the
    /// initial push lifts it from any (its `step` is 0). The initial push then has
    /// no decided outcome and no plan exists on this device.
    pub fn initial_lift(&self) -> Option<PlanLift> {
        self.faces
            .iter()
            .flat_map(|f| {
                f.starts().into_iter().filter(|x| x.lifts).filter_map(|x| {
                    x.lift.map(|friction| PlanLift {
                        friction,
                        step: 0,
                        face: f.face,
                        edge: self.states[x.state.0 as usize].edge(),
                    })
                })
            })
            .min_by(|a, b| a.friction.total_cmp(&b.friction))
    }

    /// The state with id `s`.
    pub fn state(&self, s: StateId) -> &State {
        &self.states[s.0 as usize]
    }

    /// The concrete effect of `action` on state `s` (no symmetry quotient); `None` when undecided
    /// or not applicable (a tilt of a rolled state). An action whose parameter lies within the
    /// band of one of the state's critical values (the device's accuracy, the jaw's friction, what
    /// the part's tolerances and the state's own uncertainty may move) is undecided too: the
    /// model only offers effects that any execution within the device's accuracy has.
    pub fn step(&self, action: &Action, s: StateId) -> Option<StateId> {
        let st = &self.states[s.0 as usize];
        let extra = self.jaw_uncertainty[s.0 as usize];
        match *action {
            Action::Push { alpha, .. } => {
                let f = &self.faces[st.slot];
                let jaw = st.jaw + alpha;
                if within_band(&f.critical, &f.critical_band, extra, jaw) {
                    return None;
                }
                f.push_outcome(jaw)
            }
            Action::Tilt { theta, .. } => {
                let table = self.tilts[s.0 as usize].as_ref()?;
                table.at(theta, self.angle_tol)
            }
            Action::Squeeze { alpha, .. } => {
                let f = &self.faces[st.slot];
                let sq = f.squeeze.as_ref()?;
                let jaw = st.jaw + alpha;
                if within_band(&f.squeeze_critical, &f.squeeze_band, extra, jaw) {
                    return None;
                }
                let (i, jaw) = sq.function.settle(jaw)?;
                // No squeezed states without squeezes in the action set: undecided.
                f.squeezed.get(i)?[sq.side(i, jaw)]
            }
        }
    }

    /// The first tilt at which a flush state stops falling back, if below the device's largest
    /// tilt.
    pub fn tip_angle(&self, s: StateId) -> Option<f64> {
        self.tilts[s.0 as usize]
            .as_ref()
            .and_then(|t| t.breaks.first().copied())
    }

    /// The tilt breakpoints of a flush state with their bands and kinds (empty for a rolled
    /// state), increasing.
    pub fn tilt_breaks(&self, s: StateId) -> Vec<(f64, f64, BreakKind)> {
        self.tilts[s.0 as usize]
            .as_ref()
            .map(|t| {
                t.breaks
                    .iter()
                    .zip(&t.bands)
                    .zip(&t.kinds)
                    .map(|((&b, &w), &k)| (b, w, k))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// How uncertain state `s`'s jaw angle is beyond its face's bands, radians: a rolled state's
    /// spread, or the turn the part tolerance may give a flush edge.
    pub fn jaw_uncertainty(&self, s: StateId) -> f64 {
        self.jaw_uncertainty[s.0 as usize]
    }

    /// The distinct rotations α for `belief`, given each state's critical jaw angles.
    fn rotation_choices(
        &self,
        belief: &[StateId],
        critical: &RelativeCuts,
        make: fn(f64, [f64; 2]) -> Action,
        cost: u32,
        margin: f64,
        out: &mut Vec<Choice<Action>>,
    ) {
        let mut cuts: Vec<f64> =
            Vec::with_capacity(belief.iter().map(|&s| critical.of(s).len()).sum());
        if let [a, b] = *belief {
            // A pair (the pair closures ask for millions): one merge of its two sorted runs.
            merge_sorted(critical.of(a), critical.of(b), &mut cuts);
        } else {
            for &s in belief {
                cuts.extend_from_slice(critical.of(s));
            }
            sort_angles(&mut cuts);
        }
        let n = cuts.len();
        if n == 0 {
            // No critical angle: every rotation has the same effect (a face without squeeze
            // maxima cannot occur, but a full circle would be one action).
            self.rotation_interval(-PI, PI, make, cost, margin, out);
        }
        for i in 0..n {
            let lo = cuts[i];
            let hi = if i + 1 < n {
                cuts[i + 1]
            } else {
                cuts[0] + TAU
            };
            self.rotation_interval(lo, hi, make, cost, margin, out);
        }
    }

    /// The commandable action of the interval (lo, hi) of equal effect (lo in (−π, π], hi − lo
    /// ≤ 2π), if any (module doc: restricted devices).
    fn rotation_interval(
        &self,
        lo: f64,
        hi: f64,
        make: fn(f64, [f64; 2]) -> Action,
        cost: u32,
        margin: f64,
        out: &mut Vec<Choice<Action>>,
    ) {
        let m = self.device.limits.max_rotation;
        if m >= PI && self.device.limits.rotation_step.is_none() {
            // Every rotation is commandable: the centre, as `parameter` takes it (the common
            // case, here without its generality: this runs for every interval of every belief).
            if hi - lo > 2.0 * margin {
                let x = 0.5 * (lo + hi);
                let alpha = wrap_pi(x);
                let shift = alpha - x;
                out.push(Choice {
                    action: make(alpha, [lo + shift, hi + shift]),
                    cost,
                    width: hi - lo,
                });
            }
            return;
        }
        // The commandable rotations are [−m, m] + 2πj; (lo, hi) can only meet j = 0 and j = 1.
        // (An array, not a Vec: this runs for every interval of every expanded belief.)
        let pieces: [Option<(f64, f64)>; 2] = if m >= PI {
            [Some((lo, hi)), None]
        } else {
            [0.0, TAU].map(|j| Some((lo.max(j - m), hi.min(j + m))).filter(|(a, b)| b > a))
        };
        let best = pieces
            .into_iter()
            .flatten()
            .filter_map(|(a, b)| {
                self.parameter(a, b, self.device.limits.rotation_step, m, true, margin)
            })
            .max_by(|x, y| x.2.total_cmp(&y.2));
        if let Some((x, [a, b], width)) = best {
            let alpha = wrap_pi(x);
            let shift = alpha - x;
            out.push(Choice {
                action: make(alpha, [a + shift, b + shift]),
                cost,
                width,
            });
        }
    }

    /// The parameter of the commandable interval (a, b): its centre, or with a step size the
    /// multiple of the step nearest the centre (for rotations, taken modulo 2π and within
    /// `limit`), more than `tol` (the kind's margin, module doc) from both ends. Returns (parameter, [a, b],
    /// robustness width), or `None` when no parameter qualifies.
    fn parameter(
        &self,
        a: f64,
        b: f64,
        step: Option<f64>,
        limit: f64,
        periodic: bool,
        tol: f64,
    ) -> Option<(f64, [f64; 2], f64)> {
        if b - a <= 2.0 * tol {
            return None;
        }
        let Some(step) = step else {
            return Some((0.5 * (a + b), [a, b], b - a));
        };
        let centre = 0.5 * (a + b);
        let windows: &[f64] = if periodic { &[0.0, TAU] } else { &[0.0] };
        let mut best: Option<f64> = None;
        for &j in windows {
            let k = ((centre - j) / step).round();
            for kk in [k - 1.0, k, k + 1.0] {
                let v = kk * step;
                let x = v + j;
                let inside = x > a + tol && x < b - tol;
                let commandable = if periodic {
                    v.abs() <= limit + 1e-12
                } else {
                    v > 0.0 && v <= limit + 1e-12
                };
                if inside
                    && commandable
                    && best.is_none_or(|y| (x - centre).abs() < (y - centre).abs())
                {
                    best = Some(x);
                }
            }
        }
        best.map(|x| (x, [a, b], 2.0 * (x - a).min(b - x)))
    }

    fn tilt_choices(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        let max_tilt = self.device.max_tilt;
        let mut cuts: Vec<f64> = Vec::with_capacity(2 * belief.len() + 1);
        for &s in belief {
            // A rolled state has no edge along the jaw to tilt about.
            let Some(table) = self.tilts[s.0 as usize].as_ref() else {
                return;
            };
            for (&b, &w) in table.breaks.iter().zip(&table.bands) {
                if w > 0.0 {
                    cuts.extend([b - w, b + w]);
                } else {
                    cuts.push(b);
                }
            }
        }
        cuts.retain(|&c| c < max_tilt);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts.push(max_tilt);
        // Below the smallest breakpoint every state falls back: the identity but for the
        // release yaw (module doc, "Release yaw"), which only widens the bands of the same
        // states: no plan wants it, and the interval is not offered.
        for w in cuts.windows(2) {
            if let Some((theta, interval, width)) = self.parameter(
                w[0].max(0.0),
                w[1],
                self.device.limits.tilt_step,
                max_tilt,
                false,
                self.margin.tilt,
            ) {
                out.push(Choice {
                    action: Action::Tilt { theta, interval },
                    cost: self.costs.tilt,
                    width,
                });
            }
        }
    }
}

/// Whether `x` lies within the band of one of `critical` (angles in [0, 2π), sorted; `band[i]`
/// the half-width around `critical[i]`) widened by `extra`.
fn within_band(critical: &[f64], band: &[f64], extra: f64, x: f64) -> bool {
    if critical.is_empty() || (extra == 0.0 && band.iter().all(|&b| b == 0.0)) {
        return false;
    }
    let widest = band.iter().copied().fold(0.0, f64::max) + extra;
    let x = wrap_tau(x);
    let k = critical.partition_point(|&c| c < x);
    let n = critical.len();
    // Outwards from x's position, while the values can still be within the widest band.
    for dir in [1isize, -1] {
        for step in 0..n {
            let i = (k as isize + dir * step as isize - usize::from(dir < 0) as isize)
                .rem_euclid(n as isize) as usize;
            let d = wrap_pi(critical[i] - x).abs();
            if d > widest {
                break;
            }
            if d <= band[i] + extra {
                return true;
            }
        }
    }
    false
}

/// One resting face's model for [`PlanModel::build`], its flush states added to `states` (with
/// their jaw uncertainties): the push function and its critical angles widened by the bands, the
/// squeeze function, and the lift frictions of every push. `banded` is `device` with the
/// accuracies the bands use (zero for the nominal model); lifting, and the edges the jaw's
/// friction may hold, are the real device's in both (the replay the margins' Monte Carlo check
/// runs has them too).
fn face_model(
    land: &Landscape,
    rf: &RestingFace,
    device: &Device,
    (part, banded): (&PartTolerance, &Device),
    slot: usize,
    states: &mut Vec<State>,
    jaw_uncertainty: &mut Vec<f64>,
) -> Result<FaceModel, PlanError> {
    let tol = land.tolerances();
    let delta = part.height();
    let push = push_function(&rf.polygon, tol)
        .map_err(|source| PlanError::Planar {
            face: rf.face.0,
            source,
        })?
        .with_jaw_friction(device.friction_band());
    let device_band = banded.jaw_accuracy + banded.friction_band();
    // Where the jaw's footprint reaches beyond the face, its push function's breakpoints bound
    // the pushes instead of the face's.
    let footprint = Footprint::of(land, rf.face, device);
    let deciding = footprint
        .as_ref()
        .and_then(|f| f.push.as_ref())
        .unwrap_or(&push);
    let mut critical = banded_breakpoints(deciding, device_band, delta);
    critical.sort_by(|a, b| a.0.total_cmp(&b.0));
    let flush = (0..rf.len())
        .map(|k| {
            states.push(State {
                face: rf.face,
                kind: StateKind::Flush { edge: EdgeId(k) },
                jaw: push.flush_jaw_angle(k),
                releases: 0,
                slot,
            });
            // Each end of the edge may move by the part tolerance; where the footprint stops the
            // jaw instead, it is as far off as the footprint's nearest edge.
            let off = footprint
                .as_ref()
                .map_or(0.0, |fp| footprint_offset(fp, push.flush_jaw_angle(k)));
            jaw_uncertainty.push(rf.edge_turn(EdgeId(k), part.surface) + off);
            StateId((states.len() - 1) as u32)
        })
        .collect();
    let squeeze = FaceSqueeze::of(land, rf.face, device, &push, footprint.as_ref());
    // A maximum of the diameter function is the direction of a chord at least the
    // smallest width long, turned by at most 2ε over its length.
    let squeeze_turn = squeeze.as_ref().map_or(0.0, |sq| {
        let w = sq
            .function
            .stable
            .iter()
            .map(|x| x.width)
            .fold(f64::INFINITY, f64::min);
        2.0 * part.surface / w
    });
    let mut squeeze_critical: Vec<(f64, f64)> = squeeze
        .iter()
        .flat_map(|sq| sq.function.breakpoints.iter().flat_map(|&b| [b, b + PI]))
        .map(|c| {
            (
                wrap_tau(c),
                banded.jaw_accuracy + banded.friction_band() + squeeze_turn,
            )
        })
        .collect();
    squeeze_critical.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Lifting is decided over the centre of mass's uncertainty and the part's surface
    // tolerance, as every other outcome of the banded model is.
    let lift = lift_frictions(
        land,
        rf.face,
        device.jaw_height_for(land.hull.diagonal),
        part.com + part.surface,
    );
    let lifts = lift
        .iter()
        .map(|&m| crate::lift::lifts(m, device))
        .collect();
    Ok(FaceModel {
        face: rf.face,
        push,
        critical: critical.iter().map(|c| c.0).collect(),
        critical_band: critical.iter().map(|c| c.1).collect(),
        flush,
        squeeze,
        squeeze_critical: squeeze_critical.iter().map(|c| c.0).collect(),
        squeeze_band: squeeze_critical.iter().map(|c| c.1).collect(),
        squeezed: Vec::new(),
        tentative: rf.stability != Stability::Stable,
        lift,
        lifts,
        footprint,
        footprint_stops: Vec::new(),
    })
}

/// The jaw angles at which the outcome of `push` changes, each with the half-width of its band:
/// `device_band` (the device's accuracy and friction band) and how far the part's tolerance
/// `delta` may move it. A breakpoint is the direction of a vertex about the projected centre of
/// mass: the part tolerance moves the vertex, the centre of mass moves O.
fn banded_breakpoints(push: &PushFunction, device_band: f64, delta: f64) -> Vec<(f64, f64)> {
    let r_min = push
        .polygon
        .iter()
        .map(|p| p.coords.norm())
        .fold(f64::INFINITY, f64::min);
    push.breakpoints
        .iter()
        .map(|b| {
            let r = push.polygon[b.vertex].coords.norm();
            (wrap_tau(b.jaw_angle), device_band + delta / r)
        })
        .chain(
            push.contested
                .iter()
                .flat_map(|&(_, lo, hi)| [lo, hi])
                .map(|c| (wrap_tau(c), device_band + delta / r_min)),
        )
        .collect()
}

/// How far the jaw at `jaw` is from the footprint's nearest flush direction, when that is
/// within the footprint's agreement (0 otherwise: no push ends there then).
fn footprint_offset(fp: &Footprint, jaw: f64) -> f64 {
    let Some(pf) = &fp.push else { return 0.0 };
    let nearest = (0..pf.normals.len())
        .map(|k| wrap_pi(pf.flush_jaw_angle(k) - jaw).abs())
        .fold(f64::INFINITY, f64::min);
    if nearest <= fp.agree {
        nearest
    } else {
        0.0
    }
}

/// Where pushes stop against each face's footprint ([`JawStop`], [`Footprint::start_at`]):
/// the flush state of the face's edge along a stable footprint edge, or a rolled state at its
/// direction; with the lift friction of that push (over `slack`, as the faces' own) on `device`.
fn footprint_stops(
    land: &Landscape,
    faces: &mut [FaceModel],
    slack: f64,
    device: &Device,
    build: &mut StateBuilder,
) {
    for (slot, f) in faces.iter_mut().enumerate() {
        let Some(fp) = &f.footprint else { continue };
        let Some(pf) = &fp.push else { continue };
        let rf = &land.faces[f.face.0];
        f.footprint_stops = pf
            .stable_edges
            .iter()
            .map(|&k| {
                let (jaw, edge) = fp.start_at(&f.push, pf.flush_jaw_angle(k));
                let (state, lift) = match edge {
                    Some(e) => (f.flush[e.0], f.lift[e.0]),
                    None => (
                        build.rolled(slot, f.face, jaw - PI, 0.0),
                        fp.lift_at(rf, jaw, slack),
                    ),
                };
                JawStop {
                    edge: k,
                    state,
                    lift,
                    lifts: crate::lift::lifts(lift, device),
                    flush: edge.is_some(),
                    ambiguous: false,
                }
            })
            .collect();
    }
}

/// The states each squeeze of each face's stable orientations ends in, on either side of the
/// jaws: flush when an edge lies on the jaw, rolled otherwise.
fn squeezed_states(faces: &mut [FaceModel], build: &mut StateBuilder) {
    for (slot, f) in faces.iter_mut().enumerate() {
        let Some(sq) = &f.squeeze else { continue };
        f.squeezed = sq
            .ends
            .iter()
            .map(|sides| {
                sides.map(|end| {
                    end.map(|end| match end.edge {
                        Some(k) => f.flush[k.0],
                        None => build.rolled(slot, f.face, end.jaw - PI, 0.0),
                    })
                })
            })
            .collect();
    }
}

/// The most tilts the model follows without a push or squeeze in between (module doc, "Release
/// yaw"): a tilt after as many is undecided. It bounds the number of states, at most this many
/// copies of each flush state; found plans have had no more than four tilts in a row.
pub const MAX_RELEASES: u8 = 4;

/// The tilt table of flush state `s`: the tilt function's breakpoints with their bands and the
/// state each piece leads to.
fn tilt_table(
    tilts: &Tilts,
    faces: &[FaceModel],
    slot_of: &[Option<usize>],
    (part, banded): (&PartTolerance, &Device),
    build: &mut StateBuilder,
    s: usize,
) -> TiltTable {
    let land = tilts.landscape();
    let (face, edge) = states_face_edge(build.states, s);
    let tf = tilts.get(face, edge);
    let rf = &land.faces[face.0];
    // Every release, tipped or fallen back, may turn the part by the release yaw; the turns add
    // up until a push or squeeze squares it again. The device tilts about the edge nearest to
    // the jaw: while the turn so far stays below half the angle to the face's next edge, that is
    // this state's edge.
    let yaw = build.release_yaw;
    let before = build.states[s].releases;
    let after = if yaw > 0.0 { before + 1 } else { 0 };
    let slot = slot_of[face.0].expect("states rest on stable faces");
    let decided = after <= MAX_RELEASES && along_jaw(&faces[slot].push, edge, before, yaw);
    let landing_state = |l: &Landing, build: &mut StateBuilder| -> Option<StateId> {
        let g = slot_of[l.face?.0]?;
        match l.edge {
            Some(e) => Some(build.released(faces[g].flush[e.0], after)),
            None => Some(build.rolled(g, faces[g].face, l.jaw? - PI, f64::from(after) * yaw)),
        }
    };
    let back = if decided {
        landing_state(&fell_back(land, face, edge, banded.jaw_after_tilt), build)
    } else {
        None
    };
    let targets = tf
        .pieces
        .iter()
        .map(|p| match *p {
            _ if !decided => None,
            TiltPiece::Stays => back,
            TiltPiece::Undecided => None,
            TiltPiece::Lands {
                face: g,
                jaw,
                spread,
                edge: e,
            } => {
                let g_slot = slot_of[g.0]?;
                match e {
                    Some(e) => Some(build.released(faces[g_slot].flush[e.0], after)),
                    None => {
                        Some(build.rolled(g_slot, g, jaw - PI, spread + f64::from(after) * yaw))
                    }
                }
            }
        })
        .collect();
    let bands = tf
        .breakpoints
        .iter()
        .map(|b| banded.tilt_accuracy + break_turn(land, rf, edge, b.kind, part))
        .collect();
    TiltTable {
        breaks: tf.breakpoints.iter().map(|b| b.theta).collect(),
        bands,
        kinds: tf.breakpoints.iter().map(|b| b.kind).collect(),
        targets,
    }
}

/// Whether edge `edge` of the face whose push function is `push` is still the edge nearest to
/// the jaw after `releases` landings turned by up to `yaw` each (module doc, "Release yaw"):
/// the turn stays below half the smallest angle between its outward normal and another edge's.
/// What a tilt pivots on, and what a plan may claim is along the jaw at its end.
fn along_jaw(push: &PushFunction, edge: EdgeId, releases: u8, yaw: f64) -> bool {
    // Without a landing since the last push: the flush edge itself, on the goal test's hot path.
    if releases == 0 || yaw == 0.0 {
        return true;
    }
    let nu = push.normals[edge.0];
    let gap = push
        .normals
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != edge.0)
        .map(|(_, &n)| wrap_pi(n - nu).abs())
        .fold(PI, f64::min);
    f64::from(releases) * yaw < 0.5 * gap
}

/// How far the part's tolerances may move a tilt breakpoint of `kind` about `edge` of `rf`
/// (first order): the transitional angle atan(d / h) moves by at most δ(d + h)/(d² + h²) when d
/// and h move by δ = ε + ρ; the limit (a dihedral angle) by the turn of the two faces' normals;
/// a breakpoint beyond it, where the centre of mass passes over a support vertex at distance r,
/// by √2·δ/r.
fn break_turn(
    land: &Landscape,
    rf: &RestingFace,
    edge: EdgeId,
    kind: BreakKind,
    part: &crate::tolerance::PartTolerance,
) -> f64 {
    let delta = part.height();
    if delta == 0.0 {
        return 0.0;
    }
    match kind {
        BreakKind::Transitional => {
            let (d, h) = (rf.edge_distances[edge.0], rf.com_height);
            delta * (d.abs() + h) / (d * d + h * h)
        }
        BreakKind::Limit => {
            let g = land.hull.face(rf.across(edge));
            let f = land.hull.face(rf.face);
            2.0 * part.surface * (1.0 / f.area.sqrt() + 1.0 / g.area.sqrt())
        }
        BreakKind::Released { reach, .. } => std::f64::consts::SQRT_2 * delta / reach,
    }
}

/// The (face, edge) of flush state `s`.
fn states_face_edge(states: &[State], s: usize) -> (FaceId, EdgeId) {
    let st = states[s];
    let StateKind::Flush { edge } = st.kind else {
        unreachable!("only flush states have tilt functions")
    };
    (st.face, edge)
}

/// A rolled state near a turn and spread ([`nearest_rolled`]).
struct Near {
    s: StateId,
    /// Its distance in turn.
    d: f64,
    /// Its spread.
    spread: f64,
}

/// The rolled state among `candidates` nearest in turn to `turn` whose turn and spread both lie
/// within `tol` of `turn` and `spread`: the one rule by which building the model merges landings
/// and the symmetry finds a rolled state's image.
fn nearest_rolled(
    states: &[State],
    candidates: &[StateId],
    turn: f64,
    spread: f64,
    tol: f64,
) -> Option<Near> {
    candidates
        .iter()
        .filter_map(|&s| match states[s.0 as usize].kind {
            StateKind::Rolled { turn: t, spread: w } => {
                let d = wrap_pi(t - turn).abs();
                (d <= tol && (w - spread).abs() <= tol).then_some(Near { s, d, spread: w })
            }
            StateKind::Flush { .. } => None,
        })
        .min_by(|a, b| a.d.total_cmp(&b.d))
}

/// What building the model's states needs to make a rolled state.
struct StateBuilder<'b> {
    states: &'b mut Vec<State>,
    jaw_uncertainty: &'b mut Vec<f64>,
    rolled: &'b mut [Vec<StateId>],
    /// Per face slot, how close two rolled states' turns and spreads are for them to be one
    /// state: the numerical angle tolerance, or the turn the part tolerance gives the face's
    /// outline where the model is banded.
    resolution: &'b [f64],
    /// The flush state of each (flush state after no tilt, releases) made so far.
    released: &'b mut FastMap<(StateId, u8), StateId>,
    /// The device's release yaw, radians (0 in the nominal model: no released states).
    release_yaw: f64,
}

impl StateBuilder<'_> {
    /// The flush state `base` (after no tilt) after `releases` tilts: `base` itself for none, else
    /// a state of the same face and edge whose jaw is uncertain by `releases` times the release
    /// yaw more, made when first asked for.
    fn released(&mut self, base: StateId, releases: u8) -> StateId {
        if releases == 0 {
            return base;
        }
        if let Some(&s) = self.released.get(&(base, releases)) {
            return s;
        }
        let st = State {
            releases,
            ..self.states[base.0 as usize]
        };
        let extra = f64::from(releases) * self.release_yaw;
        let unc = self.jaw_uncertainty[base.0 as usize] + extra;
        self.states.push(st);
        self.jaw_uncertainty.push(unc);
        let id = StateId((self.states.len() - 1) as u32);
        self.released.insert((base, releases), id);
        id
    }

    /// The rolled state on face slot `slot` with this turn and spread: the nearest made within
    /// the slot's resolution of both, its spread widened to cover this one, or else a new state
    /// listed in `rolled[slot]`. Only that slot's rolled states are looked at: a scan of every
    /// state made building the model quadratic in its states.
    fn rolled(&mut self, slot: usize, face: FaceId, turn: f64, spread: f64) -> StateId {
        let (states, m) = (&*self.states, self.resolution[slot]);
        if let Some(Near { s, d, spread: w }) =
            nearest_rolled(states, &self.rolled[slot], turn, spread, m)
        {
            // The kept state stands for both: its jaw lies within its spread of its turn, and so
            // must this one's.
            let widened = w.max(spread + d);
            if widened > w {
                let st = &mut self.states[s.0 as usize];
                if let StateKind::Rolled { spread, .. } = &mut st.kind {
                    *spread = widened;
                }
                self.jaw_uncertainty[s.0 as usize] = widened;
            }
            return s;
        }
        let turn = wrap_tau(turn);
        self.states.push(State {
            face,
            kind: StateKind::Rolled { turn, spread },
            jaw: wrap_tau(turn + PI),
            releases: 0,
            slot,
        });
        self.jaw_uncertainty.push(spread);
        let id = StateId((self.states.len() - 1) as u32);
        self.rolled[slot].push(id);
        id
    }
}

impl BeliefModel for PlanModel<'_, '_> {
    type State = StateId;
    type Action = Action;

    fn actions(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        if self.actions.push {
            let make = |alpha, interval| Action::Push { alpha, interval };
            self.rotation_choices(
                belief,
                &self.push_cuts,
                make,
                self.costs.push,
                self.margin.push,
                out,
            );
        }
        if self.actions.tilt {
            self.tilt_choices(belief, out);
        }
        if self.actions.squeeze {
            // A face without a squeeze function makes every squeeze of the belief undecided.
            if belief
                .iter()
                .all(|&s| self.faces[self.states[s.0 as usize].slot].squeeze.is_some())
            {
                let make = |alpha, interval| Action::Squeeze { alpha, interval };
                self.rotation_choices(
                    belief,
                    &self.squeeze_cuts,
                    make,
                    self.costs.squeeze,
                    self.margin.squeeze,
                    out,
                );
            }
        }
    }

    #[inline]
    fn apply(&self, action: &Action, s: StateId) -> Option<StateId> {
        let t = match *action {
            Action::Push { alpha, .. } => match self.push_table.get(self, s, alpha) {
                Some(t) => t,
                None => self.step(action, s),
            },
            _ => self.step(action, s),
        };
        t.map(|t| self.rep[t.0 as usize])
    }

    fn is_goal(&self, belief: &[StateId]) -> bool {
        belief.len() == 1 && {
            let st = &self.states[belief[0].0 as usize];
            let f = &self.faces[st.slot];
            // After tilts, only an edge that stays the one nearest to the jaw for every landing
            // turn is what the plan may claim.
            st.edge()
                .is_some_and(|k| along_jaw(&f.push, k, st.releases, self.device.release_yaw))
                && !f.tentative
        }
    }

    /// The images of pushes by a sweep (module doc: `PushSweep`); other actions one by one.
    fn images(
        &self,
        belief: &[StateId],
        choices: &[Choice<Action>],
        out: &mut Vec<Option<Vec<StateId>>>,
    ) {
        let mut sweep = PushSweep::new(belief.len());
        for c in choices {
            out.push(match c.action {
                Action::Push { alpha, .. } => sweep.image(self, belief, &c.action, alpha),
                _ => image(self, &c.action, belief),
            });
        }
    }
}

/// The images of one belief under its pushes, taken one after another.
///
/// A push's outcome for a state changes only where the rotation crosses one of that state's own
/// critical rotations ([`RelativeCuts`]), and stays constant in between (module doc, "Actions of a
/// belief"). So the sweep keeps each state's outcome and the belief's image as a multiset, and
/// asks [`PlanModel::apply`] again only for the states whose interval the rotation has left: the
/// images of neighbouring pushes differ by one state's outcome, and most of a belief's outcomes
/// are not recomputed for every push.
///
/// A kept outcome is reused only where the rotation lies clearly inside the state's interval
/// (more than the angle tolerance, by which a push outcome near a breakpoint is a tie, plus
/// [`SWEEP_GUARD`] for the rounding of the two ways of measuring that distance), and was taken
/// there; elsewhere the outcome is asked for afresh. Every image is thus the one
/// [`image`](super::search::image) computes.
struct PushSweep {
    /// Per state of the belief: the position of the last rotation among its critical rotations,
    /// and its outcome there with the interval it holds for (`None`: not to be reused).
    states: Vec<(usize, Option<usize>, Option<StateId>)>,
    /// The image as a multiset: outcome → count, sorted by outcome.
    counts: Vec<(StateId, u32)>,
    /// How many states' outcomes are undecided.
    undecided: usize,
    /// The previous rotation (`None` before the first push).
    last: Option<f64>,
}

/// Far above the rounding of the angles compared (a few ulps of 2π), far below any tolerance.
const SWEEP_GUARD: f64 = 1e-12;

impl PushSweep {
    fn new(n: usize) -> Self {
        PushSweep {
            states: Vec::with_capacity(n),
            counts: Vec::with_capacity(n),
            undecided: 0,
            last: None,
        }
    }

    fn add(&mut self, o: Option<StateId>) {
        let Some(t) = o else {
            self.undecided += 1;
            return;
        };
        match self.counts.binary_search_by_key(&t, |e| e.0) {
            Ok(i) => self.counts[i].1 += 1,
            Err(i) => self.counts.insert(i, (t, 1)),
        }
    }

    fn remove(&mut self, o: Option<StateId>) {
        let Some(t) = o else {
            self.undecided -= 1;
            return;
        };
        let i = self
            .counts
            .binary_search_by_key(&t, |e| e.0)
            .expect("a kept outcome is counted");
        self.counts[i].1 -= 1;
        if self.counts[i].1 == 0 {
            self.counts.remove(i);
        }
    }

    /// The image of `belief` under `action`, a push by `alpha`.
    fn image(
        &mut self,
        model: &PlanModel,
        belief: &[StateId],
        action: &Action,
        alpha: f64,
    ) -> Option<Vec<StateId>> {
        let first = self.last.is_none();
        let forward = self.last.is_some_and(|last| alpha >= last);
        self.last = Some(alpha);
        for (j, &s) in belief.iter().enumerate() {
            let cuts = model.push_cuts.of(s);
            let k = cuts.len();
            let mut at = if first { 0 } else { self.states[j].0 };
            if forward {
                while at < k && cuts[at] < alpha {
                    at += 1;
                }
            } else {
                at = cuts.partition_point(|&c| c < alpha);
            }
            let interval = clear_interval(cuts, at, alpha, model.angle_tol + SWEEP_GUARD);
            if !first {
                let (_, kept, outcome) = self.states[j];
                if interval.is_some() && kept == interval {
                    self.states[j].0 = at;
                    continue;
                }
                self.remove(outcome);
            }
            let outcome = model.apply(action, s);
            self.add(outcome);
            if first {
                self.states.push((at, interval, outcome));
            } else {
                self.states[j] = (at, interval, outcome);
            }
        }
        (self.undecided == 0).then(|| self.counts.iter().map(|e| e.0).collect())
    }
}

/// The larger of `floor` and the Hausdorff distance between two sets of angles on the circle
/// (sorted, both within one turn: [0, 2π) or (−π, π]), π when exactly one is empty.
///
/// With a floor, a point stops being measured as soon as one of its candidates is within the
/// running maximum (it cannot raise it): the symmetry slack takes the largest distance over
/// hundreds of thousands of pairs of states on a part with a large group, most of them far below
/// the largest. The value is the same as `floor.max(distance)`.
fn circular_hausdorff_above(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let one_way = |a: &[f64], b: &[f64], mut high: f64| -> f64 {
        for &x in a {
            let k = b.partition_point(|&y| y < x);
            // The nearest value is next to x's position, or across the wrap-around.
            let mut nearest = f64::INFINITY;
            for j in [
                k.checked_sub(1),
                Some(k % b.len()),
                Some(b.len() - 1),
                Some(0),
            ]
            .into_iter()
            .flatten()
            {
                nearest = nearest.min(wrap_pi(b[j] - x).abs());
                if nearest <= high {
                    break;
                }
            }
            high = high.max(nearest);
        }
        high
    };
    match (a.is_empty(), b.is_empty()) {
        (true, true) => floor,
        (true, false) | (false, true) => floor.max(PI),
        _ => one_way(b, a, one_way(a, b, floor)),
    }
}

/// What the symmetry slack's triangle bound leaves for the rounding of the distances it adds
/// (each within a few ulps of π, 1e-15 rad): a pair is skipped only when its bound is below the
/// running maximum by more than this.
const SLACK_GUARD: f64 = 1e-12;

/// Below this many values [`sort_angles`] sorts by comparison.
const BUCKET_SORT_MIN: usize = 256;

/// Sorts `values` by `f64::total_cmp`, with the same result (values equal under `total_cmp` are
/// the same bits).
///
/// A large belief's rotations are the cuts of hundreds of states: tens of thousands of angles,
/// one sorted run per state, sorted again for every step of a walk (a fifth of the time on such
/// parts went to the comparison sort). Above [`BUCKET_SORT_MIN`] finite values they are
/// distributed by value into about one bucket per four values, in order (the bucket index is a
/// non-decreasing function of the value), and each bucket is sorted on its own.
fn sort_angles(values: &mut Vec<f64>) {
    let n = values.len();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    if n < BUCKET_SORT_MIN || !(lo.is_finite() && hi.is_finite()) || lo == hi {
        values.sort_by(f64::total_cmp);
        return;
    }
    let buckets = n / 4;
    let scale = buckets as f64 / (hi - lo);
    let bucket = |x: f64| (((x - lo) * scale) as usize).min(buckets - 1);
    let mut start = vec![0usize; buckets + 1];
    for &x in values.iter() {
        start[bucket(x) + 1] += 1;
    }
    for i in 0..buckets {
        start[i + 1] += start[i];
    }
    let mut sorted = vec![0.0; n];
    let mut fill = start.clone();
    for &x in values.iter() {
        let b = bucket(x);
        sorted[fill[b]] = x;
        fill[b] += 1;
    }
    for w in start.windows(2) {
        sorted[w[0]..w[1]].sort_unstable_by(f64::total_cmp);
    }
    *values = sorted;
}

/// Appends the merge of `a` and `b`, each sorted by `f64::total_cmp`, to `out`: what sorting their
/// concatenation gives (values equal under `total_cmp` are the same bits).
fn merge_sorted(a: &[f64], b: &[f64], out: &mut Vec<f64>) {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if b[j].total_cmp(&a[i]).is_lt() {
            out.push(b[j]);
            j += 1;
        } else {
            out.push(a[i]);
            i += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// Per state, the outcome of a push ([`PlanModel::step`], before the symmetry quotient) in each
/// interval between its consecutive critical rotations ([`RelativeCuts`]), computed once at the
/// interval's middle.
///
/// The outcome is constant on an interval away from its ends (module doc, "Actions of a belief"),
/// so a push whose rotation lies more than the angle tolerance (within which an outcome near a
/// breakpoint is a tie) plus [`SWEEP_GUARD`] inside its interval has the tabled outcome; the
/// search asks for millions of them, and the table answers with one binary search instead of the
/// push function's. A rotation nearer an end, or an interval too narrow to have such a middle, is
/// left to `step`.
#[derive(Debug, Clone, Default)]
struct PushTable {
    /// State s's outcomes are `entries[at[s]..at[s + 1]]`: entry i for the interval ending at its
    /// cut i (entry 0 wraps around from the last cut), or one entry for a state without cuts.
    entries: Vec<u32>,
    at: Vec<usize>,
}

/// [`PushTable`] entries that are not a state: an undecided outcome, and "ask `step`".
const PUSH_UNDECIDED: u32 = u32::MAX;
const PUSH_ASK: u32 = u32::MAX - 1;

impl PushTable {
    fn new(model: &PlanModel) -> Self {
        let clear = model.angle_tol + SWEEP_GUARD;
        let mut entries = Vec::new();
        let mut at = Vec::with_capacity(model.states.len() + 1);
        at.push(0);
        for s in (0..model.states.len() as u32).map(StateId) {
            let cuts = model.push_cuts.of(s);
            let k = cuts.len();
            for i in 0..k.max(1) {
                let (lo, hi) = match k {
                    0 => (-PI, PI),
                    _ if i == 0 => (cuts[k - 1] - TAU, cuts[0]),
                    _ => (cuts[i - 1], cuts[i]),
                };
                let entry = if hi - lo > 2.0 * clear + 4.0 * SWEEP_GUARD {
                    let alpha = wrap_pi(0.5 * (lo + hi));
                    let push = Action::Push {
                        alpha,
                        interval: [alpha, alpha],
                    };
                    model.step(&push, s).map_or(PUSH_UNDECIDED, |t| t.0)
                } else {
                    PUSH_ASK
                };
                entries.push(entry);
            }
            at.push(entries.len());
        }
        PushTable { entries, at }
    }

    /// The outcome of state s pushed by `alpha` (in (−π, π]) from the table: `Some(None)` when
    /// undecided, `None` when it is left to `step`.
    fn get(&self, model: &PlanModel, s: StateId, alpha: f64) -> Option<Option<StateId>> {
        // The search's rotations are wrapped so; any other is left to `step`.
        if !(alpha > -PI && alpha <= PI) {
            return None;
        }
        let cuts = model.push_cuts.of(s);
        let at = cuts.partition_point(|&c| c < alpha);
        let interval = clear_interval(cuts, at, alpha, model.angle_tol + SWEEP_GUARD)?;
        let entry = self.entries[self.at[s.0 as usize] + interval];
        match entry {
            PUSH_ASK => None,
            PUSH_UNDECIDED => Some(None),
            t => Some(Some(StateId(t))),
        }
    }
}

/// The interval between consecutive `cuts` (sorted, in (−π, π], wrapping around: interval 0 runs
/// from the last cut to the first) that holds `alpha`, given `at`, the number of cuts below it;
/// `None` when `alpha` lies within `clear` of an end. Without cuts, the whole circle is interval 0.
fn clear_interval(cuts: &[f64], at: usize, alpha: f64, clear: f64) -> Option<usize> {
    let k = cuts.len();
    if k == 0 {
        return Some(0);
    }
    let below = if at > 0 {
        cuts[at - 1]
    } else {
        cuts[k - 1] - TAU
    };
    let above = if at < k { cuts[at] } else { cuts[0] + TAU };
    ((alpha - below).min(above - alpha) > clear).then_some(at % k)
}

/// Per state, the critical jaw angles of its face relative to its jaw angle, wrapped to
/// (−π, π] and sorted, stored flat. A critical value with a band (the device's accuracy, the
/// part's tolerances, the state's own uncertainty) is stored as the band's two ends: between them
/// the state's outcome is undecided ([`PlanModel::step`]), so every interval between consecutive
/// values has one outcome or none.
#[derive(Debug, Clone)]
struct RelativeCuts {
    values: Vec<f64>,
    /// State s's cuts are `values[at[s]..at[s + 1]]`.
    at: Vec<usize>,
}

impl RelativeCuts {
    fn new(
        states: &[State],
        faces: &[FaceModel],
        uncertainty: &[f64],
        critical: fn(&FaceModel) -> (&[f64], &[f64]),
    ) -> Self {
        let mut values = Vec::new();
        let mut at = Vec::with_capacity(states.len() + 1);
        at.push(0);
        for (st, &extra) in states.iter().zip(uncertainty) {
            let first = values.len();
            let (cuts, bands) = critical(&faces[st.slot]);
            for (&c, &b) in cuts.iter().zip(bands) {
                let x = c - st.jaw;
                let w = b + extra;
                if w > 0.0 {
                    values.extend([wrap_pi(x - w), wrap_pi(x + w)]);
                } else {
                    values.push(wrap_pi(x));
                }
            }
            values[first..].sort_by(f64::total_cmp);
            at.push(values.len());
        }
        RelativeCuts { values, at }
    }

    fn of(&self, s: StateId) -> &[f64] {
        let s = s.0 as usize;
        &self.values[self.at[s]..self.at[s + 1]]
    }
}

fn push_critical(f: &FaceModel) -> (&[f64], &[f64]) {
    (&f.critical, &f.critical_band)
}

fn squeeze_critical(f: &FaceModel) -> (&[f64], &[f64]) {
    (&f.squeeze_critical, &f.squeeze_band)
}

impl PlanModel<'_, '_> {
    /// The image of state `s` under element `g` of `group`, if it is a state of the model.
    pub fn image(&self, group: &SymmetryGroup, g: usize, s: StateId) -> Option<StateId> {
        let st = &self.states[s.0 as usize];
        let el = &group.elements[g];
        let slot = self.slot_of[el.face_map[st.face.0]?.0]?;
        match st.kind {
            StateKind::Flush { edge } => {
                let e = group.map_edge(el, &self.land.faces, st.face, edge)?;
                let base = self.faces[slot].flush[e.0];
                match st.releases {
                    0 => Some(base),
                    n => self.released.get(&(base, n)).copied(),
                }
            }
            StateKind::Rolled { turn, spread } => {
                let t = turn + group.yaw(el, &self.land.faces, st.face)?;
                // The group's tolerance is a length: it turns the image face's outline by at
                // most this angle (as `SymmetryGroup::map_edge` bounds an edge's turn).
                let image = &self.land.faces[self.faces[slot].face.0];
                let tol = self.angle_tol.max(image.frame_turn(group.tolerance));
                nearest_rolled(&self.states, &self.rolled[slot], t, spread, tol).map(|n| n.s)
            }
        }
    }

    /// Whether some element of `group` maps state `a` onto state `b`.
    pub fn equivalent(&self, group: &SymmetryGroup, a: StateId, b: StateId) -> bool {
        a == b || (1..group.order()).any(|g| self.image(group, g, a) == Some(b))
    }

    /// The symmetry slack (module doc) of pushes, tilts and squeezes: the largest difference
    /// between the critical values of a state and of its images (`images[s]`, one per non-identity
    /// group element), radians. A face without a squeeze function has no squeeze values to compare
    /// (its squeezes are undecided).
    ///
    /// The push and squeeze distances are metrics (circular Hausdorff distances), so a pair
    /// (s, t) is at most d(s, a) + d(a, t) apart for any state a. Each state's distance to its
    /// smallest image (`anchor[s]`) is measured first; a pair with a common anchor whose two
    /// distances to it add up to less than the running maximum (by more than [`SLACK_GUARD`],
    /// for the rounding of the three distances) cannot raise it and is not measured. A group of
    /// order k has up to k(k − 1)/2 pairs per orbit and most of them are skipped so; the slack is
    /// the one every pair gives. The tilt difference is one subtraction and is taken for every
    /// pair.
    fn symmetry_slack(&self, images: &[Vec<StateId>], anchor: &[StateId]) -> Margins {
        let id = |s: usize| StateId(s as u32);
        let has_squeeze = |s: usize| self.faces[self.states[s].slot].squeeze.is_some();
        let mut slack = Margins::default();
        // Per state, its push and squeeze distances to its anchor (∞ where not comparable), each
        // also a pair of the slack: the anchor is one of the state's images or the state itself.
        let to_anchor: Vec<(f64, f64)> = anchor
            .iter()
            .enumerate()
            .map(|(s, &a)| {
                let a = a.0 as usize;
                if a == s {
                    // Its own anchor (every state of an asymmetric part): no distance to take.
                    return (0.0, if has_squeeze(s) { 0.0 } else { f64::INFINITY });
                }
                let push = circular_hausdorff_above(
                    self.push_cuts.of(id(s)),
                    self.push_cuts.of(id(a)),
                    0.0,
                );
                slack.push = slack.push.max(push);
                let squeeze = if has_squeeze(s) && has_squeeze(a) {
                    let d = circular_hausdorff_above(
                        self.squeeze_cuts.of(id(s)),
                        self.squeeze_cuts.of(id(a)),
                        0.0,
                    );
                    slack.squeeze = slack.squeeze.max(d);
                    d
                } else {
                    f64::INFINITY
                };
                (push, squeeze)
            })
            .collect();
        // Only through a common anchor: where a state lacks an image under some element, two
        // states of one orbit can have different smallest images.
        let bounded = |s: usize, t: usize, k: fn(&(f64, f64)) -> f64, high: f64| {
            anchor[s] == anchor[t] && k(&to_anchor[s]) + k(&to_anchor[t]) + SLACK_GUARD <= high
        };
        // Every distance here is symmetric, so each unordered pair of a state and an image is
        // measured once (a group of order k lists it up to 2(k − 1) times).
        let mut pairs: Vec<(usize, usize)> = images
            .iter()
            .enumerate()
            .flat_map(|(s, ts)| {
                ts.iter()
                    .map(move |t| (s.min(t.0 as usize), s.max(t.0 as usize)))
            })
            .filter(|(s, t)| s != t)
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        for &(s, t) in &pairs {
            if !bounded(s, t, |d| d.0, slack.push) {
                let (ps, pt) = (self.push_cuts.of(id(s)), self.push_cuts.of(id(t)));
                slack.push = circular_hausdorff_above(ps, pt, slack.push);
            }
            if has_squeeze(s) && has_squeeze(t) && !bounded(s, t, |d| d.1, slack.squeeze) {
                let (qs, qt) = (self.squeeze_cuts.of(id(s)), self.squeeze_cuts.of(id(t)));
                slack.squeeze = circular_hausdorff_above(qs, qt, slack.squeeze);
            }
        }
        // No tilt slack: every state's tilt table is the consensus of its orbit's, which holds
        // every breakpoint of every one of them (`set_representatives`).
        slack
    }

    /// Marks the footprint stops ([`JawStop::ambiguous`]) whose flush state has an image (in
    /// `images`, per state) that is no flush stop of the image's face: where the footprints of
    /// symmetric faces end pushes differently, the quotient would carry one face's outcome to the
    /// other.
    fn mark_ambiguous_stops(&mut self, images: &[Vec<StateId>]) {
        let flush_stops: Vec<Vec<StateId>> = self
            .faces
            .iter()
            .map(|f| {
                let starts = f.starts();
                starts.iter().filter(|x| x.flush).map(|x| x.state).collect()
            })
            .collect();
        for slot in 0..self.faces.len() {
            for i in 0..self.faces[slot].footprint_stops.len() {
                let stop = self.faces[slot].footprint_stops[i];
                if !stop.flush {
                    continue;
                }
                let consistent = images[stop.state.0 as usize].iter().all(|t| {
                    let face = self.states[t.0 as usize].slot;
                    flush_stops[face].contains(t)
                });
                self.faces[slot].footprint_stops[i].ambiguous = !consistent;
            }
        }
    }

    fn set_representatives(&mut self, group: &SymmetryGroup) {
        // Every state's images under the non-identity elements, computed once for the slack, the
        // representatives and the tip check.
        let images: Vec<Vec<StateId>> = (0..self.states.len() as u32)
            .map(|s| {
                (1..group.order())
                    .filter_map(|g| self.image(group, g, StateId(s)))
                    .collect()
            })
            .collect();
        self.rep = images
            .iter()
            .enumerate()
            .map(|(s, ts)| ts.iter().copied().fold(StateId(s as u32), StateId::min))
            .collect();
        let slack = self.symmetry_slack(&images, &self.rep);
        self.mark_ambiguous_stops(&images);
        self.margin = Margins {
            push: self.angle_tol + slack.push,
            tilt: self.angle_tol + slack.tilt,
            squeeze: self.angle_tol + slack.squeeze,
        };
        // A tilt's landing is found by rolling, which can depend on mesh detail below the
        // symmetry tolerance: every state gets the consensus of its orbit's tilt tables, whose
        // breakpoints are all of theirs and whose pieces are undecided (as a marginal landing
        // is, never guessed) wherever two of them land in different orbits. A state whose orbit
        // lacks a table somewhere keeps only its fall-back piece.
        let rep = self.rep.clone();
        let max_tilt = self.device.max_tilt;
        let mut ambiguous = 0;
        let mut first = None;
        let consensus: Vec<Option<TiltTable>> = images
            .iter()
            .enumerate()
            .map(|(s, ts)| {
                let own = self.tilts[s].as_ref()?;
                if ts.is_empty() {
                    return Some(own.clone());
                }
                let mut tables = vec![own];
                for t in ts {
                    match &self.tilts[t.0 as usize] {
                        Some(b) => tables.push(b),
                        // Not met (every flush state has a table unless the initial push
                        // lifts the part, and then none has): undecided, not a disagreement.
                        None => {
                            let mut fall_back = own.clone();
                            fall_back.targets.iter_mut().skip(1).for_each(|x| *x = None);
                            return Some(fall_back);
                        }
                    }
                }
                let (merged, disagree) =
                    TiltTable::consensus(&tables, |x| x.map(|x| rep[x.0 as usize]), max_tilt);
                if let Some(d) = disagree {
                    ambiguous += 1;
                    let id = |i: usize| if i == 0 { StateId(s as u32) } else { ts[i - 1] };
                    if let ([Some(la), Some(lb)], None) = (d.landings, &first) {
                        first = Some(TiltDisagreement {
                            states: [id(d.members[0]), id(d.members[1])],
                            range: d.range,
                            landings: [la, lb],
                        });
                    }
                }
                Some(merged)
            })
            .collect();
        self.tilts = consensus;
        self.ambiguous_tips = ambiguous;
        self.tilt_disagreement = first;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The Hausdorff distance on the circle by its definition: every pair of points.
    fn hausdorff_by_definition(a: &[f64], b: &[f64]) -> f64 {
        let one_way = |a: &[f64], b: &[f64]| {
            a.iter()
                .map(|&x| {
                    b.iter()
                        .map(|&y| wrap_pi(y - x).abs())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        };
        match (a.is_empty(), b.is_empty()) {
            (true, true) => 0.0,
            (true, false) | (false, true) => PI,
            _ => one_way(a, b).max(one_way(b, a)),
        }
    }

    #[test]
    fn the_circular_hausdorff_distance_above_a_floor_is_the_larger_of_both() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..3000 {
            let mut set = |n: usize| {
                let mut v: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TAU)).collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let a = set(case % 7);
            // Near copies of a (the symmetry slack's case) and unrelated sets.
            let b = if case % 2 == 0 {
                a.iter()
                    .map(|&x| wrap_tau(x + 1e-6 * ((case % 5) as f64 - 2.0)))
                    .collect()
            } else {
                set(case % 5)
            };
            let (mut a, mut b) = (a, b);
            // Both windows of one turn the model uses: [0, 2π) and (−π, π].
            if case % 3 == 0 {
                a = a.into_iter().map(wrap_pi).collect();
                b = b.into_iter().map(wrap_pi).collect();
                a.sort_by(f64::total_cmp);
            }
            b.sort_by(f64::total_cmp);
            let floor: f64 = [0.0, 1e-7, 0.5, 4.0][case % 4];
            let want = floor.max(hausdorff_by_definition(&a, &b));
            assert_eq!(
                circular_hausdorff_above(&a, &b, floor),
                want,
                "{a:?} {b:?} {floor}"
            );
        }
    }

    #[test]
    fn merging_two_sorted_runs_is_sorting_their_concatenation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // Repeats, signed zeros and the window's ends as well as values at random.
        let special = [-PI, -0.0, 0.0, 1e-300, PI, 1.0];
        for case in 0..3000 {
            let mut run = |n: usize| {
                let mut v: Vec<f64> = (0..n)
                    .map(|_| {
                        if rng.random_bool(0.3) {
                            special[rng.random_range(0..special.len())]
                        } else {
                            rng.random_range(-PI..PI)
                        }
                    })
                    .collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let (a, b) = (run(case % 9), run(case % 7));
            let mut want = [a.clone(), b.clone()].concat();
            want.sort_by(f64::total_cmp);
            let mut got = vec![7.0];
            merge_sorted(&a, &b, &mut got);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got[1..]), bits(&want), "{a:?} {b:?}");
            assert_eq!(got[0], 7.0);
        }
    }

    #[test]
    fn the_symmetry_slack_is_the_largest_distance_over_every_pair_of_symmetric_states() {
        use crate::hull::convex_hull;
        use crate::plan::symmetry_group;
        use crate::Tolerances;
        use nalgebra::{Point3, Vector3};
        // Prisms (groups of order 2n) with each vertex coordinate moved by up to a third of the
        // symmetry tolerance, so that symmetric states' critical values differ by varied amounts
        // and the triangle bound both skips pairs and must not skip the largest.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let tol = Tolerances::default();
        for (n, seed) in [(5, 0.0), (8, 1.0), (12, 2.0), (12, 3.0)] {
            let shape = crate::shapes::prism(n, 1.0, 0.7 + 0.1 * seed).unwrap();
            let diagonal = convex_hull(&shape.vertices, &tol).unwrap().diagonal;
            let jitter = tol.marginal * diagonal / 3.0;
            let points: Vec<Point3<f64>> = shape
                .vertices
                .iter()
                .map(|p| p + Vector3::from_fn(|_, _| rng.random_range(-jitter..jitter)))
                .collect();
            let hull = convex_hull(&points, &tol).unwrap();
            let com = Point3::from(
                points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64,
            );
            let land = Landscape::new(&hull, com, &tol);
            // Every vertex is within √3 × jitter of its exact place: a rotated copy within twice
            // that of the hull, and the frames the candidates are built from turn a little more.
            let group = symmetry_group(&hull, &com, 4.0 * 3f64.sqrt() * jitter);
            assert!(
                group.order() > 2,
                "prism {n}: group of order {}",
                group.order()
            );
            let model = PlanModel::new(&land, &group, &PlanOptions::default()).unwrap();
            let mut want = Margins::default();
            for s in 0..model.states.len() {
                for g in 1..group.order() {
                    let Some(t) = model.image(&group, g, StateId(s as u32)) else {
                        continue;
                    };
                    let (s, t) = (StateId(s as u32), t);
                    want.push = want.push.max(hausdorff_by_definition(
                        model.push_cuts.of(s),
                        model.push_cuts.of(t),
                    ));
                    let squeeze = |x: StateId| {
                        model.faces[model.states[x.0 as usize].slot]
                            .squeeze
                            .is_some()
                    };
                    if squeeze(s) && squeeze(t) {
                        want.squeeze = want.squeeze.max(hausdorff_by_definition(
                            model.squeeze_cuts.of(s),
                            model.squeeze_cuts.of(t),
                        ));
                    }
                }
            }
            assert!(want.push > 0.0, "prism {n}: the jitter leaves a push slack");
            assert_eq!(model.margin.push, model.angle_tol + want.push, "prism {n}");
            assert_eq!(
                model.margin.squeeze,
                model.angle_tol + want.squeeze,
                "prism {n}"
            );
            // Tilts need no slack: symmetric states share their orbit's consensus table.
            assert_eq!(model.margin.tilt, model.angle_tol, "prism {n}");
            for s in 0..model.states.len() {
                for t in
                    (1..group.order()).filter_map(|g| model.image(&group, g, StateId(s as u32)))
                {
                    let (a, b) = (&model.tilts[s], &model.tilts[t.0 as usize]);
                    assert_eq!(a.as_ref().map(|a| &a.breaks), b.as_ref().map(|b| &b.breaks));
                }
            }
        }
    }

    #[test]
    fn sorting_angles_by_buckets_is_sorting_by_comparison() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        // Sorted runs as a belief's cuts are, clusters, repeats, signed zeros, the window's ends,
        // and sizes on both sides of the bucket sort's threshold.
        let special = [-PI, -0.0, 0.0, 1e-300, -1e-300, PI, 1.0];
        for case in 0..200 {
            let runs = 1 + case % 97;
            let run_len = [1, 3, 20][case % 3];
            let cluster = rng.random_bool(0.3);
            let mut v = Vec::new();
            for _ in 0..runs {
                let mut run: Vec<f64> = (0..run_len)
                    .map(|_| {
                        if rng.random_bool(0.2) {
                            special[rng.random_range(0..special.len())]
                        } else if cluster {
                            rng.random_range(0.5..0.5 + 1e-9)
                        } else {
                            rng.random_range(-PI..PI)
                        }
                    })
                    .collect();
                run.sort_by(f64::total_cmp);
                v.extend(run);
            }
            let mut want = v.clone();
            want.sort_by(f64::total_cmp);
            sort_angles(&mut v);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&v), bits(&want), "case {case}");
        }
    }

    /// A tilt table from (breakpoint, band) pairs in degrees and the targets between them.
    fn table(breaks: &[(f64, f64)], targets: &[Option<u32>]) -> TiltTable {
        TiltTable {
            breaks: breaks.iter().map(|b| b.0.to_radians()).collect(),
            bands: breaks.iter().map(|b| b.1.to_radians()).collect(),
            kinds: vec![BreakKind::Transitional; breaks.len()],
            targets: targets.iter().map(|t| t.map(StateId)).collect(),
        }
    }

    #[test]
    fn the_consensus_of_symmetric_tilts_is_undecided_where_they_differ_and_names_the_first() {
        let same = |x: Option<StateId>| x;
        // A breakpoint one table has and the other has 0.5° away, within their bands: the
        // consensus is undecided between them, and that is no disagreement.
        let a = table(&[(30.0, 1.0)], &[Some(0), Some(5)]);
        let b = table(&[(30.5, 1.0)], &[Some(0), Some(5)]);
        let (c, d) = TiltTable::consensus(&[&a, &b], same, MAX_TILT_DEG.to_radians());
        assert!(d.is_none());
        assert_eq!(c.target_at(30.25f64.to_radians()), None);
        assert_eq!(c.target_at(60f64.to_radians()), Some(StateId(5)));
        // Beyond 40° one lands on 5 and the other on 6, both decided: a disagreement on the tilts
        // clear of the bands, 41°–49°, and undecided there.
        let a = table(&[(30.0, 1.0), (50.0, 1.0)], &[Some(0), Some(5), Some(7)]);
        let b = table(
            &[(30.0, 1.0), (40.0, 1.0), (50.0, 1.0)],
            &[Some(0), Some(5), Some(6), Some(7)],
        );
        let (c, d) = TiltTable::consensus(&[&a, &b], same, MAX_TILT_DEG.to_radians());
        let d = d.expect("a disagreement");
        assert_eq!(d.members, [0, 1]);
        assert_eq!(d.landings, [Some(StateId(5)), Some(StateId(6))]);
        assert!(
            (d.range[0].to_degrees() - 41.0).abs() < 1e-9,
            "{:?}",
            d.range
        );
        assert!(
            (d.range[1].to_degrees() - 49.0).abs() < 1e-9,
            "{:?}",
            d.range
        );
        assert_eq!(c.target_at(45f64.to_radians()), None);
        assert_eq!(c.target_at(35f64.to_radians()), Some(StateId(5)));
        // The same tables on a device that tilts at most 40°: nothing it can command disagrees.
        let (_, d) = TiltTable::consensus(&[&a, &b], same, 40f64.to_radians());
        assert!(d.is_none());
        // Symmetric images compared through their orbit: 6 stands for 5.
        let rep = |x: Option<StateId>| x.map(|s| if s == StateId(6) { StateId(5) } else { s });
        let (c, d) = TiltTable::consensus(&[&a, &b], rep, MAX_TILT_DEG.to_radians());
        assert!(d.is_none());
        assert_eq!(c.target_at(45f64.to_radians()), Some(StateId(5)));
    }

    const MAX_TILT_DEG: f64 = 90.0;

    #[test]
    fn rolled_landings_within_the_resolution_are_one_state_that_covers_them() {
        let (mut states, mut unc) = (Vec::new(), Vec::new());
        let mut rolled = vec![Vec::new(); 2];
        let resolution = [1e-3, 1e-7];
        let mut released = FastMap::default();
        let mut build = StateBuilder {
            states: &mut states,
            jaw_uncertainty: &mut unc,
            rolled: &mut rolled,
            resolution: &resolution,
            released: &mut released,
            release_yaw: 0.0,
        };
        let a = build.rolled(0, FaceId(3), 1.0, 0.0);
        let b = build.rolled(0, FaceId(3), 1.5, 0.0);
        // 4e-4 from a, 0.5 from b: a, widened to cover it.
        assert_eq!(build.rolled(0, FaceId(3), 1.0004, 1e-4), a);
        // Across the turn's wrap, and the nearest of two within the resolution.
        let c = build.rolled(0, FaceId(3), TAU - 2e-4, 0.0);
        assert_ne!(c, a);
        assert_eq!(build.rolled(0, FaceId(3), 1.5 + 9e-4, 0.0), b);
        // Two within the resolution (1.0 and 1.0015 are not one state): the nearer.
        let e = build.rolled(0, FaceId(3), 1.0015, 0.0);
        assert_ne!(e, a);
        assert_eq!(build.rolled(0, FaceId(3), 1.0009, 0.0), e);
        assert_eq!(build.rolled(0, FaceId(3), -1e-4, 0.0), c);
        // Another face slot, at the numerical resolution: 1e-6 apart is another state.
        let d = build.rolled(1, FaceId(4), 1.0, 0.0);
        assert_ne!(build.rolled(1, FaceId(4), 1.0 + 1e-6, 0.0), d);
        let spread = |s: StateId| match states[s.0 as usize].kind {
            StateKind::Rolled { spread, .. } => spread,
            StateKind::Flush { .. } => unreachable!(),
        };
        assert!((spread(a) - 5e-4).abs() < 1e-12, "{}", spread(a));
        assert!((unc[a.0 as usize] - 5e-4).abs() < 1e-12);
        assert!((spread(b) - 9e-4).abs() < 1e-12);
        assert!((spread(c) - 1e-4).abs() < 1e-12, "{}", spread(c));
        assert_eq!(spread(d), 0.0);
    }
}
