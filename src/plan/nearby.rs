//! Nearby devices: what would make a part orientable that the device cannot orient (issue
//! "plans a real feeder can execute", item 4: "what would make it orientable when something
//! nearby does: a larger tilt, squeezes, a better accuracy").
//!
//! A part without a plan on a device may have one on a device that differs in one setting: a
//! finer accuracy (the next accuracies of [`ACCURACIES_DEG`] below the device's), a tilt
//! mechanism that turns the part up to 180°, a parallel-jaw gripper (squeezes), and, where the
//! jaw lifts the part instead of sliding it ([`crate::lift`]), a smoother table or a taller jaw.
//! Each is one plan search (with the partial plan where there is still none,
//! [`super::partial`]) with that one setting changed and every other as given, so the answer
//! says what each change alone buys. The list is fixed and short: a search per change, each
//! within the plan search's own budget.

use serde::{Deserialize, Serialize};

use super::pareto::ACCURACIES_DEG;
use super::{shortest_or_partial_plan, Goal, PlanError, PlanOptions, PlanResult, PlanStatus};
use crate::device::Device;
use crate::lift::lift_frictions;
use crate::plan::SymmetryGroup;
use crate::pose::Stability;
use crate::tip::Tilts;

/// The jaw heights tried where the jaw lifts the part (relative to the diagonal): a taller jaw
/// meets a face leaning out over it with its face instead of its top edge (`src/lift.rs`).
pub const JAW_HEIGHTS: [f64; 2] = [0.05, 0.1];

/// A table this much smoother than the lift friction of the initial push that lifts the part
/// most easily: below that friction the push slides it from that pose.
const SMOOTHER: f64 = 0.9;

/// One setting of the device changed, from the value given to the one tried.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "setting", rename_all = "snake_case")]
pub enum Change {
    /// Jaw and tilt accuracy, degrees (both set to `to_deg`).
    Accuracy {
        /// The device's (the coarser of its jaw and tilt accuracies).
        from_deg: f64,
        /// Tried.
        to_deg: f64,
    },
    /// The largest tilt, degrees.
    MaxTilt {
        /// The device's.
        from_deg: f64,
        /// Tried.
        to_deg: f64,
    },
    /// Squeezes allowed after the initial push (a parallel-jaw gripper).
    Squeezes,
    /// The table's coefficient of friction.
    TableFriction {
        /// The device's.
        from: f64,
        /// Tried.
        to: f64,
    },
    /// The jaw's height above the table, relative to the part's diagonal.
    JawHeight {
        /// The device's.
        from: f64,
        /// Tried.
        to: f64,
    },
}

/// The setting a [`Change`] changes (its `setting` tag).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Setting {
    /// [`Change::Accuracy`].
    Accuracy,
    /// [`Change::MaxTilt`].
    MaxTilt,
    /// [`Change::Squeezes`].
    Squeezes,
    /// [`Change::TableFriction`].
    TableFriction,
    /// [`Change::JawHeight`].
    JawHeight,
}

impl Change {
    /// The setting this change changes.
    pub fn setting(&self) -> Setting {
        match self {
            Change::Accuracy { .. } => Setting::Accuracy,
            Change::MaxTilt { .. } => Setting::MaxTilt,
            Change::Squeezes => Setting::Squeezes,
            Change::TableFriction { .. } => Setting::TableFriction,
            Change::JawHeight { .. } => Setting::JawHeight,
        }
    }

    /// The plan options with this change applied to `options`.
    fn apply(self, options: &PlanOptions) -> PlanOptions {
        let mut o = *options;
        match self {
            Change::Accuracy { to_deg, .. } => {
                o.device.jaw_accuracy = to_deg.to_radians();
                o.device.tilt_accuracy = to_deg.to_radians();
            }
            Change::MaxTilt { to_deg, .. } => o.device.max_tilt = to_deg.to_radians(),
            Change::Squeezes => o.actions.squeeze = true,
            Change::TableFriction { to, .. } => o.device.table_friction = to,
            Change::JawHeight { to, .. } => o.device.jaw_height = to,
        }
        o
    }

    /// The change in words, with its units.
    pub fn describe(&self) -> String {
        match *self {
            Change::Accuracy { from_deg, to_deg } => {
                format!("jaw and tilt accuracy ±{to_deg}° instead of ±{from_deg}°")
            }
            Change::MaxTilt { from_deg, to_deg } => {
                format!("tilts up to {to_deg}° instead of {from_deg}°")
            }
            Change::Squeezes => "squeezes with a parallel-jaw gripper as well".to_string(),
            Change::TableFriction { from, to } => {
                format!("a table with friction {to:.3} instead of {from}")
            }
            Change::JawHeight { from, to } => {
                format!("a jaw {to} diagonals high instead of {from}")
            }
        }
    }
}

/// What one nearby device does for the part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NearbyDevice {
    /// The one setting changed.
    pub change: Change,
    /// How the plan search ended with it.
    pub status: PlanStatus,
    /// The goal (unique, or up to symmetry).
    pub goal: Goal,
    /// Steps of the plan, initial push included (null unless found).
    pub length: Option<usize>,
    /// Whether that length is proven shortest.
    pub shortest: bool,
    /// Whether the replay confirmed the plan.
    pub verified: bool,
    /// Without a plan: the final poses of the partial plan (null when there is none).
    pub partial_k: Option<usize>,
    /// Whether the initial push still lifts the part (so there is no plan, nor a partial one).
    pub initial_lift: bool,
}

impl NearbyDevice {
    /// Whether the change orients the part: a plan found and confirmed by its replay.
    pub fn orients(&self) -> bool {
        self.status == PlanStatus::Found && self.verified
    }
}

/// The changes tried for the part of `tilts` on `options`' device (module doc).
pub fn changes(tilts: &Tilts, options: &PlanOptions, result: &PlanResult) -> Vec<Change> {
    let device = &options.device;
    let mut out = Vec::new();
    let coarsest = device.jaw_accuracy.max(device.tilt_accuracy).to_degrees();
    // The two accuracies of the series next below the device's.
    let finer: Vec<f64> = ACCURACIES_DEG
        .iter()
        .rev()
        .copied()
        .filter(|&a| a < coarsest - 1e-9)
        .take(2)
        .collect();
    out.extend(finer.into_iter().map(|to_deg| Change::Accuracy {
        from_deg: coarsest,
        to_deg,
    }));
    if device.max_tilt < std::f64::consts::PI {
        out.push(Change::MaxTilt {
            from_deg: device.max_tilt.to_degrees(),
            to_deg: 180.0,
        });
    }
    if !options.actions.squeeze {
        out.push(Change::Squeezes);
    }
    let lifting = result.initial_lift.is_some() || some_push_lifts(tilts, device);
    match &result.initial_lift {
        Some(lift) if lift.friction > 0.0 => out.push(Change::TableFriction {
            from: device.table_friction,
            to: SMOOTHER * lift.friction,
        }),
        Some(_) => {}
        None if lifting => out.push(Change::TableFriction {
            from: device.table_friction,
            to: device.table_friction / 2.0,
        }),
        None => {}
    }
    if lifting {
        out.extend(
            JAW_HEIGHTS
                .into_iter()
                .filter(|&h| h > device.jaw_height)
                .map(|to| Change::JawHeight {
                    from: device.jaw_height,
                    to,
                }),
        );
    }
    out
}

/// Whether a push with some edge of some stable face flush lifts the part on `device`'s table
/// (at the nominal centre of mass).
fn some_push_lifts(tilts: &Tilts, device: &Device) -> bool {
    let land = tilts.landscape();
    let height = device.jaw_height_for(land.hull.diagonal);
    land.faces
        .iter()
        .filter(|f| f.stability == Stability::Stable)
        .any(|f| {
            lift_frictions(land, f.face, height, 0.0)
                .into_iter()
                .any(|m| crate::lift::lifts(m, device))
        })
}

/// The plan search on each nearby device of [`changes`], for a part whose `result` on `options`
/// found no verified plan (empty for one that has, or has no stable pose: no device setting
/// gives a part a stable pose). `tilts` are the part's tilt functions for `options.device`;
/// a change of the largest tilt gets its own. `face_probability` weighs the partial plans'
/// final poses, as in [`shortest_or_partial_plan`].
pub fn nearby_devices(
    tilts: &Tilts,
    group: &SymmetryGroup,
    options: &PlanOptions,
    result: &PlanResult,
    face_probability: &dyn Fn() -> Option<Vec<f64>>,
) -> Result<Vec<NearbyDevice>, PlanError> {
    let found = result.status == PlanStatus::Found && result.verified;
    if found || result.status == PlanStatus::NoStablePose {
        return Ok(Vec::new());
    }
    changes(tilts, options, result)
        .into_iter()
        .map(|change| {
            let o = change.apply(options);
            o.validate()?;
            let own;
            let t = if tilts.serves(&o.device) {
                tilts
            } else {
                own = Tilts::new(tilts.landscape(), &o.device);
                &own
            };
            let r = shortest_or_partial_plan(t, group, &o, face_probability)?;
            let partial = r.without_plan.as_ref().and_then(|w| w.partial.as_ref());
            Ok(NearbyDevice {
                change,
                status: r.status,
                goal: r.goal,
                length: r.length,
                shortest: r.shortest,
                verified: r.verified,
                partial_k: partial.map(|p| p.k),
                initial_lift: r.initial_lift.is_some(),
            })
        })
        .collect()
}
