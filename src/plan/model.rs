//! The finite state model of a part under pushes and tilts, as a [`BeliefModel`].
//!
//! # States
//! A [`State`] is the part resting on a **stable face** F with, relative to the jaw, either
//! * an edge k of F **flush with the jaw** ([`StateKind::Flush`]) — what a push leaves, and what a
//!   tip leaves when the pivot edge ends up along the jaw line; or
//! * a known **continuous turn** ([`StateKind::Rolled`]) — what a tip leaves when the part rolled
//!   on after landing ([`crate::tip::Landing`] with `edge == None`). Only a push may follow such a
//!   state; it maps the turn to a flush edge through F's push function.
//!
//! Every state stores its **jaw angle** ψ in F's table frame, in the convention of
//! [`crate::planar`]: the direction the flat jaw moves when it pushes, ψ = ν_k + π for edge k
//! flush (ν_k its outward normal), ψ = turn + π for a rolled state (`turn` is the polar angle of
//! the jaw-side normal, [`crate::tip::Landing::turn`]).
//!
//! The state set is built once and closed under every action: all (stable face, edge) pairs, plus
//! the rolled states that tips from them produce. Transitions:
//! * **push P(α)**: the jaw turns by α (counter-clockwise seen from above, relative to its current
//!   normal) and pushes: the part ends with edge `push(F).outcome(ψ + α)` flush (Goldberg 1993;
//!   the paper's f_r, Eq. 1). It changes only where ψ + α crosses a breakpoint of F's push
//!   function (or the end of a marginal edge's contested interval);
//! * **tilt T(θ)**: the part is tilted by θ about the jaw-aligned ground edge k, lifting F, and
//!   released: below k's transitional angle it falls back (same state), above it tips and lands
//!   where [`crate::tip::tip_edge`] says (the paper's f, Eq. 2). It changes only at the θ of the
//!   belief's edges, and is not defined for rolled states.
//!
//! # Actions of a belief
//! The critical parameters of a belief are the union of its states' critical values; between two
//! consecutive ones every state's outcome is constant, so the finitely many open intervals are all
//! the distinct actions. Each is taken at its **centre**, and an interval not wider than
//! 2 × [`Tolerances::angle`](crate::Tolerances) is dropped, so no parameter is ever within the
//! angle tolerance of a critical value (a tie). The interval's width is kept as the action's
//! robustness.
//!
//! # Symmetry
//! With a non-trivial [`SymmetryGroup`], every state is replaced by the smallest-id state of its
//! orbit. Actions commute with symmetries (the mechanics sees only the hull and the centre of
//! mass), so beliefs of orbit representatives evolve exactly like the beliefs they stand for, and a
//! one-element belief is a pose unique up to symmetry.

use std::f64::consts::{PI, TAU};

use serde::Serialize;

use super::error::PlanError;
use super::search::{BeliefModel, Choice};
use super::symmetry::SymmetryGroup;
use super::{ActionSet, Costs};
use crate::hull::FaceId;
use crate::planar::{push_function, wrap_pi, wrap_tau, PushFunction};
use crate::pose::rolling::Landscape;
use crate::pose::Stability;
use crate::tip::tip_edge;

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
        edge: usize,
    },
    /// The jaw-side direction has polar angle `turn` in the face's table frame, no edge along it.
    Rolled {
        /// Polar angle in [0, 2π).
        turn: f64,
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
    #[serde(skip)]
    slot: usize,
}

impl State {
    /// The flush edge, if any.
    pub fn edge(&self) -> Option<usize> {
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
}

impl Action {
    /// The parameter.
    pub fn angle(&self) -> f64 {
        match *self {
            Action::Push { alpha, .. } => alpha,
            Action::Tilt { theta, .. } => theta,
        }
    }

    /// The interval of parameters with the same effect.
    pub fn interval(&self) -> [f64; 2] {
        match *self {
            Action::Push { interval, .. } | Action::Tilt { interval, .. } => interval,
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
        }
    }
}

/// Tipping data of a flush state.
#[derive(Debug, Clone, Copy)]
struct Tip {
    theta: f64,
    reachable: bool,
    /// Where it lands; `None` when the landing is undecided (marginal rest).
    target: Option<StateId>,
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
    /// `flush[k]` is the state with edge k flush.
    pub flush: Vec<StateId>,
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
    tips: Vec<Option<Tip>>,
    /// `rep[s]` is the representative of s's symmetry orbit (s itself without symmetry).
    pub rep: Vec<StateId>,
    actions: ActionSet,
    costs: Costs,
    max_tilt: f64,
    angle_tol: f64,
}

impl<'l, 'h> PlanModel<'l, 'h> {
    /// Builds the model of the part in `land`.
    ///
    /// Arguments: the landscape, the symmetry group of its hull about the centre of mass (the
    /// identity alone disables the quotient), the enabled actions and their costs, the device's
    /// largest tilt.
    ///
    /// Errors: [`PlanError::NoStableFace`], [`PlanError::Planar`] when a stable face's polygon is
    /// rejected by [`push_function`].
    ///
    /// Complexity: one [`tip_edge`] per (stable face, edge) and O(|G| · states) for the quotient.
    pub fn new(
        land: &'l Landscape<'h>,
        symmetry: &SymmetryGroup,
        actions: ActionSet,
        costs: Costs,
        max_tilt: f64,
    ) -> Result<Self, PlanError> {
        let tol = land.tolerances();
        let mut faces = Vec::new();
        let mut slot_of = vec![None; land.faces.len()];
        let mut states = Vec::new();
        for rf in land
            .faces
            .iter()
            .filter(|f| f.stability == Stability::Stable)
        {
            let push = push_function(&rf.polygon, tol).map_err(|source| PlanError::Planar {
                face: rf.face.0,
                source,
            })?;
            let mut critical: Vec<f64> = push
                .breakpoints
                .iter()
                .map(|b| b.jaw_angle)
                .chain(push.contested.iter().flat_map(|&(_, lo, hi)| [lo, hi]))
                .map(wrap_tau)
                .collect();
            critical.sort_by(f64::total_cmp);
            let slot = faces.len();
            slot_of[rf.face.0] = Some(slot);
            let flush = (0..rf.len())
                .map(|k| {
                    states.push(State {
                        face: rf.face,
                        kind: StateKind::Flush { edge: k },
                        jaw: push.flush_jaw_angle(k),
                        slot,
                    });
                    StateId((states.len() - 1) as u32)
                })
                .collect();
            faces.push(FaceModel {
                face: rf.face,
                push,
                critical,
                flush,
            });
        }
        if faces.is_empty() {
            return Err(PlanError::NoStableFace);
        }
        let n_flush = states.len();
        let mut tips = vec![None; n_flush];
        for (s, tip) in tips.iter_mut().enumerate() {
            let st = states[s];
            let StateKind::Flush { edge } = st.kind else {
                unreachable!("only flush states exist yet")
            };
            let te = tip_edge(land, st.face, edge);
            let target = if te.reachable {
                let d = &te.destination;
                match (d.face.and_then(|f| slot_of[f.0]), d.edge, d.turn) {
                    (Some(g), Some(e), _) => Some(faces[g].flush[e]),
                    (Some(g), None, Some(turn)) => {
                        Some(rolled_state(&mut states, g, faces[g].face, turn, tol.angle))
                    }
                    _ => None,
                }
            } else {
                None
            };
            *tip = Some(Tip {
                theta: te.theta,
                reachable: te.reachable,
                target,
            });
        }
        tips.resize(states.len(), None);
        let rep = (0..states.len() as u32).map(StateId).collect();
        let mut model = PlanModel {
            land,
            faces,
            slot_of,
            states,
            tips,
            rep,
            actions,
            costs,
            max_tilt,
            angle_tol: tol.angle,
        };
        if symmetry.order() > 1 {
            model.set_representatives(symmetry);
        }
        Ok(model)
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

    /// Every concrete state the initial push can leave (no symmetry quotient).
    pub fn initial_states(&self) -> impl Iterator<Item = StateId> + '_ {
        self.faces
            .iter()
            .flat_map(|f| f.push.stable_edges.iter().map(|&e| f.flush[e]))
    }

    /// The state with id `s`.
    pub fn state(&self, s: StateId) -> &State {
        &self.states[s.0 as usize]
    }

    /// The concrete effect of `action` on state `s` (no symmetry quotient); `None` when undecided
    /// or not applicable (a tilt of a rolled state).
    pub fn step(&self, action: &Action, s: StateId) -> Option<StateId> {
        let st = &self.states[s.0 as usize];
        match *action {
            Action::Push { alpha, .. } => {
                let f = &self.faces[st.slot];
                f.push.outcome(st.jaw + alpha).edge().map(|e| f.flush[e])
            }
            Action::Tilt { theta, .. } => {
                let tip = self.tips[s.0 as usize]?;
                // The decision of `tip::tilt`, on the precomputed tip data.
                if !tip.reachable || theta < tip.theta - self.angle_tol {
                    Some(s)
                } else if theta <= tip.theta + self.angle_tol {
                    None
                } else {
                    tip.target
                }
            }
        }
    }

    /// Transitional angle of a flush state's jaw edge, if tipping over it is possible.
    pub fn tip_angle(&self, s: StateId) -> Option<f64> {
        self.tips[s.0 as usize]
            .filter(|t| t.reachable)
            .map(|t| t.theta)
    }

    fn push_choices(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        let mut cuts: Vec<f64> = Vec::new();
        for &s in belief {
            let st = &self.states[s.0 as usize];
            cuts.extend(
                self.faces[st.slot]
                    .critical
                    .iter()
                    .map(|&c| wrap_pi(c - st.jaw)),
            );
        }
        cuts.sort_by(f64::total_cmp);
        let n = cuts.len();
        for i in 0..n {
            let lo = cuts[i];
            let hi = if i + 1 < n {
                cuts[i + 1]
            } else {
                cuts[0] + TAU
            };
            self.push_interval(lo, hi, out);
        }
        if n == 0 {
            // No breakpoint at all cannot happen for a polygon (it has at least one stable edge
            // and one breakpoint), but a full circle of identical outcomes would be one action.
            self.push_interval(-PI, PI, out);
        }
    }

    fn push_interval(&self, lo: f64, hi: f64, out: &mut Vec<Choice<Action>>) {
        let width = hi - lo;
        if width > 2.0 * self.angle_tol {
            let mid = lo + width / 2.0;
            let alpha = wrap_pi(mid);
            let shift = alpha - mid;
            out.push(Choice {
                action: Action::Push {
                    alpha,
                    interval: [lo + shift, hi + shift],
                },
                cost: self.costs.push,
                width,
            });
        }
    }

    fn tilt_choices(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        let mut cuts: Vec<f64> = Vec::with_capacity(belief.len() + 1);
        for &s in belief {
            // A rolled state has no edge along the jaw to tilt about.
            let tip = match self.tips[s.0 as usize] {
                Some(t) if self.states[s.0 as usize].edge().is_some() => t,
                _ => return,
            };
            if tip.reachable && tip.theta < self.max_tilt {
                cuts.push(tip.theta);
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts.push(self.max_tilt);
        // Below the smallest transitional angle every state stays: that interval is the identity.
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            if hi - lo > 2.0 * self.angle_tol {
                out.push(Choice {
                    action: Action::Tilt {
                        theta: lo + (hi - lo) / 2.0,
                        interval: [lo, hi],
                    },
                    cost: self.costs.tilt,
                    width: hi - lo,
                });
            }
        }
    }
}

impl BeliefModel for PlanModel<'_, '_> {
    type State = StateId;
    type Action = Action;

    fn actions(&self, belief: &[StateId], out: &mut Vec<Choice<Action>>) {
        if self.actions.push {
            self.push_choices(belief, out);
        }
        if self.actions.tilt {
            self.tilt_choices(belief, out);
        }
    }

    fn apply(&self, action: &Action, s: StateId) -> Option<StateId> {
        self.step(action, s).map(|t| self.rep[t.0 as usize])
    }

    fn is_goal(&self, belief: &[StateId]) -> bool {
        belief.len() == 1 && self.states[belief[0].0 as usize].edge().is_some()
    }
}

/// The rolled state on face slot `slot` with this turn, created if no existing one is within
/// `tol` of it.
fn rolled_state(
    states: &mut Vec<State>,
    slot: usize,
    face: FaceId,
    turn: f64,
    tol: f64,
) -> StateId {
    if let Some(i) = states.iter().position(|s| {
        s.slot == slot
            && matches!(s.kind, StateKind::Rolled { turn: t } if wrap_pi(t - turn).abs() <= tol)
    }) {
        return StateId(i as u32);
    }
    let turn = wrap_tau(turn);
    states.push(State {
        face,
        kind: StateKind::Rolled { turn },
        jaw: wrap_tau(turn + PI),
        slot,
    });
    StateId((states.len() - 1) as u32)
}

impl PlanModel<'_, '_> {
    /// The image of state `s` under element `g` of `group`, if it is a state of the model.
    pub fn image(&self, group: &SymmetryGroup, g: usize, s: StateId) -> Option<StateId> {
        let st = &self.states[s.0 as usize];
        let el = &group.elements[g];
        let slot = self.slot_of[el.face_map[st.face.0].0]?;
        match st.kind {
            StateKind::Flush { edge } => {
                Some(self.faces[slot].flush[group.map_edge(el, &self.land.faces, st.face, edge)])
            }
            StateKind::Rolled { turn } => {
                // The rotation between the two table frames turns edge 0 onto its image edge.
                let e = group.map_edge(el, &self.land.faces, st.face, 0);
                let delta = self.faces[slot].push.normals[e] - self.faces[st.slot].push.normals[0];
                let t = turn + delta;
                self.states
                    .iter()
                    .position(|x| {
                        x.slot == slot
                            && matches!(x.kind, StateKind::Rolled { turn: u } if wrap_pi(u - t).abs() <= self.angle_tol)
                    })
                    .map(|i| StateId(i as u32))
            }
        }
    }

    /// Whether some element of `group` maps state `a` onto state `b`.
    pub fn equivalent(&self, group: &SymmetryGroup, a: StateId, b: StateId) -> bool {
        a == b || (1..group.order()).any(|g| self.image(group, g, a) == Some(b))
    }

    fn set_representatives(&mut self, group: &SymmetryGroup) {
        self.rep = (0..self.states.len())
            .map(|i| {
                let s = StateId(i as u32);
                (1..group.order())
                    .filter_map(|g| self.image(group, g, s))
                    .chain(std::iter::once(s))
                    .min()
                    .expect("the state itself is a candidate")
            })
            .collect();
    }
}
