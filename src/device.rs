//! The feeder device: what it can command, how accurately, and how its tilt and jaw behave.
//!
//! A sensorless plan is a sequence of commands to one device: a flat jaw (a fence) that turns
//! about the vertical and pushes along its normal, optionally a parallel-jaw gripper, and a tilt
//! mechanism that turns the part about a horizontal axis along the jaw. [`Device`] gathers every
//! property of that device the mechanics and the planner depend on:
//!
//! * **range** — the largest tilt ([`Device::max_tilt`]) and the fence's limits
//!   ([`DeviceLimits`]: turns within ±`max_rotation`, indexed turns, tilt resolution);
//! * **accuracy** — every commanded jaw turn is executed within ±[`Device::jaw_accuracy`] of the
//!   command and every tilt within ±[`Device::tilt_accuracy`] (errors of one command, not
//!   accumulated: the part aligns with the jaw as it really is, so only the turn since the last
//!   alignment matters; the landings after tilts, below, are what a push aligns again). A plan
//!   found for the device keeps every command at least that far from every critical value of
//!   every state it may meet ([`crate::plan`]), so any execution within the accuracy has the
//!   effect printed;
//! * **jaw friction** μ_j ([`Device::jaw_friction`]): near a push breakpoint (the jaw on a vertex
//!   with the centre of mass almost on the push line) the part turns slowly, and with contact
//!   friction the line of the contact force may lie anywhere in the friction cone, so within
//!   atan(μ_j) of a breakpoint the push's outcome is taken as undetermined (Mason 1986,
//!   *Mechanics and planning of manipulator pushing operations*; Peshkin and Sanderson 1988,
//!   *The motion of a pushed, sliding workpiece*) and excluded like the device's own error. For the
//!   same reason an edge whose perpendicular from the centre of mass misses it by less than
//!   atan(μ_j) holds the part once it comes flush, so a push that turns the part over it may stop
//!   there: the push function leaves those pushes undecided
//!   ([`crate::planar::PushFunction::with_jaw_friction`]);
//! * **jaw height and table friction** ([`Device::jaw_height`], [`Device::table_friction`]): a
//!   jaw of height H touches the hull up to H above the table, and where it meets a face leaning
//!   out over it, or pushes high on a ridge, the push lifts the part over its far edge instead of
//!   sliding it once the table's friction μ_t exceeds the edge's lift friction ([`crate::lift`]).
//!   Such a push has no quasi-static outcome: the planner never uses it and a replay rejects it.
//!   H = 0 is the paper's jaw, which touches only the resting face;
//! * **jaw width** ([`Device::jaw_width`]): the push and squeeze functions are those of a jaw
//!   that reaches every point of the part it can touch, as the paper's jaw does. A jaw met centred
//!   on the part's centre of mass does so while it is wider than the part's footprint is across
//!   about that centre; a narrower jaw may push a vertex off its end or let the part slide off it,
//!   which the quasi-static model does not describe, so plans report where the device's jaw is
//!   that narrow ([`crate::reach::JawReach`]) and the simulator uses the jaw's width;
//! * **tilt model** ([`TiltModel`]) — how a tilt moves the part ([`crate::tip`]): the *rolling*
//!   tilt turns it by the commanded angle about the jaw-aligned axis, rolling over whatever
//!   touches the table on the way (the default), the *pivot* tilt is the paper's Eq. 2, a rotation
//!   about the jaw edge that stops where the face across it meets the table;
//! * **jaw after a tilt** ([`JawAfterTilt`]) — where the one jaw is after a tilt, the same for
//!   every state of a belief;
//! * **release yaw** ([`Device::release_yaw`]) — a part released from a tilt lands, whether it
//!   tipped or fell back, turned about the vertical by up to this against the quasi-static
//!   landing (it slides and bounces as it lands; issue "physics in the loop" measured it in the
//!   simulator, [`crate::simulation`]). Nothing squares the part again until the next push or
//!   squeeze, so the turns of consecutive tilts add up: after n tilts since the last push or
//!   squeeze, the jaw's angle in the face's frame is uncertain by n times this, and the planner
//!   keeps the next push or squeeze that much further from every critical value
//!   ([`crate::plan`]). The tilt itself turns the part about its own edge along the jaw, so its
//!   outcome does not depend on the yaw, as long as that edge stays the one nearest to the jaw.
//!
//! * **jaw speed** ([`Device::jaw_speed`]) — how fast the jaw is driven, in diagonals per second
//!   of the part scaled to a 1 m diagonal ([`SPEED_SCALE`]). The quasi-static model has no speed;
//!   the jaw's impact on a part at rest may tip it over when the jaw is faster than the kick
//!   speed of the face it rests on ([`crate::impact`]), which plans report. The simulator drives
//!   its jaw at this speed.
//!
//! All angles are radians. The defaults describe a good industrial fence and tilting device:
//! ±0.5° on turns and tilts, a dry steel fence on a plastic or steel part (μ_j = 0.03, a band of
//! ±1.7° around each push breakpoint), tilts up to 90°, a low fence (a fiftieth of the part's
//! diagonal high) on a table of friction 0.4 (dry steel or plastic on steel, the friction of the
//! simulator's table, [`crate::simulation`]), and a release yaw of 3.5° (the 95th percentile
//! of the turns of simulated landings after tilts, over the bundled and real parts' plans).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// How a tilt moves the part ([`crate::tip`]).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "snake_case")]
pub enum TiltModel {
    /// The device turns the part by the commanded angle about the horizontal axis along the jaw,
    /// the part rolling over whatever hull edges and faces meet the table on the way, then
    /// releases it into quasi-static rolling. A small facet that touches down first does not stop
    /// the tilt.
    #[default]
    Rolling,
    /// The paper's Eq. 2: a rotation about the jaw edge only, which cannot go beyond the angle at
    /// which the face across that edge meets the table; past the transitional angle the part lands
    /// on that face (and rolls on if it is unstable). Kept to reproduce the paper's Theorem and
    /// TABLE IV.
    Pivot,
}

impl TiltModel {
    /// The snake_case name used in documents and flags.
    pub fn name(self) -> &'static str {
        match self {
            TiltModel::Rolling => "rolling",
            TiltModel::Pivot => "pivot",
        }
    }
}

/// Where the jaw is after a tilt. A sensorless device has one jaw and cannot know which states of
/// a belief tipped over, so the jaw's direction after a tilt is what the device did, the same for
/// every state; each state's relation to it follows from its own motion.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "snake_case")]
pub enum JawAfterTilt {
    /// The jaw keeps its direction: a part that fell back has its jaw edge along the jaw again; a
    /// part that tipped lies beyond the pivot line and the jaw, re-approaching along the same
    /// direction, meets its far side.
    #[default]
    Stays,
    /// The jaw turns by π to the side the part tipped from: a part that tipped has its pivot edge
    /// along the jaw, one that fell back is met on its far side. (The same device as `stays` with
    /// the next jaw turn shifted by π.)
    FarSide,
}

impl JawAfterTilt {
    /// The snake_case name used in documents and flags.
    pub fn name(self) -> &'static str {
        match self {
            JawAfterTilt::Stays => "stays",
            JawAfterTilt::FarSide => "far_side",
        }
    }
}

/// What the device can command, for feeder designs whose fences or grippers cannot turn freely
/// or whose tilt table moves in steps. The defaults (any rotation, continuous tilts) are the
/// paper's idealised device.
///
/// A restricted device does not change the mechanics, only which parameters exist: a push or
/// squeeze rotation α must satisfy |α| ≤ `max_rotation` and, with `rotation_step`, be a multiple of
/// it; a tilt must be a multiple of `tilt_step` when set. The initial push is from an unknown
/// pose, so it is never restricted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeviceLimits {
    /// Largest |α| of a jaw rotation between two actions, radians, in (0, π]. Default π (any).
    pub max_rotation: f64,
    /// Jaw rotations only in multiples of this, radians (e.g. 15° for an indexed fence).
    pub rotation_step: Option<f64>,
    /// Tilts only in multiples of this, radians (the tilt device's resolution).
    pub tilt_step: Option<f64>,
}

impl Default for DeviceLimits {
    fn default() -> Self {
        DeviceLimits {
            max_rotation: PI,
            rotation_step: None,
            tilt_step: None,
        }
    }
}

/// The device (module doc). Build with [`Device::default`] and the builder methods; checked once
/// by [`Device::validate`].
///
/// | field | default | range |
/// |---|---|---|
/// | `max_tilt` | π/2 (90°) | (0, π]: the largest rotation the tilt mechanism can apply |
/// | `tilt_model` | rolling | [`TiltModel`] |
/// | `jaw_after_tilt` | stays | [`JawAfterTilt`] |
/// | `jaw_accuracy` | 0.5° | [0, 10°]: every jaw turn within ± this of its command |
/// | `tilt_accuracy` | 0.5° | [0, 10°]: every tilt within ± this of its command |
/// | `jaw_friction` | 0.03 | [0, 1]: μ_j between jaw and part; atan(μ_j) around every push breakpoint is excluded |
/// | `jaw_height` | 0.02 | [0, 1]: the jaw's height above the table, relative to the part's diagonal; 0 is the paper's jaw |
/// | `jaw_width` | 4 | (0, 100]: the width of the jaw's face, relative to the part's diagonal; the default is wider than any part with room to spare |
/// | `table_friction` | 0.4 | [0, 2]: μ_t between part and table; a push whose lift friction is at most μ_t lifts the part |
/// | `release_yaw` | 3.5° | [0, 10°]: how far a part released from a tilt may land turned about the vertical |
/// | `jaw_speed` | 0.25 | (0, 10]: the jaw's speed, in diagonals per second of the part scaled to a 1 m diagonal ([`SPEED_SCALE`]); a push whose kick speed ([`crate::impact`]) is below it may tip the part |
/// | `limits` | any rotation, continuous tilts | [`DeviceLimits`] |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Device {
    /// Largest tilt, radians.
    pub max_tilt: f64,
    /// How a tilt moves the part.
    pub tilt_model: TiltModel,
    /// Where the jaw is after a tilt.
    pub jaw_after_tilt: JawAfterTilt,
    /// Accuracy of every jaw (and gripper) turn, radians.
    pub jaw_accuracy: f64,
    /// Accuracy of every tilt, radians.
    pub tilt_accuracy: f64,
    /// Coefficient of friction between the jaw and the part.
    pub jaw_friction: f64,
    /// Height of the jaw's face above the table, relative to the part's diagonal
    /// ([`Device::jaw_height_for`] in part units).
    #[serde(default = "default_jaw_height")]
    pub jaw_height: f64,
    /// Width of the jaw's face, relative to the part's diagonal.
    #[serde(default = "default_jaw_width")]
    pub jaw_width: f64,
    /// Coefficient of friction between the part and the table.
    #[serde(default = "default_table_friction")]
    pub table_friction: f64,
    /// How far a part released from a tilt may land turned about the vertical, radians (module
    /// doc); 0 is the quasi-static landing.
    #[serde(default = "default_release_yaw")]
    pub release_yaw: f64,
    /// The speed the jaw is driven at, in diagonals per second of the part scaled to a diagonal
    /// of 1 m ([`SPEED_SCALE`]): the simulator's jaw speed, and the speed the pushes' kick speeds
    /// ([`crate::impact`]) are compared with.
    #[serde(default = "default_jaw_speed")]
    pub jaw_speed: f64,
    /// What the device can command.
    pub limits: DeviceLimits,
}

fn default_jaw_height() -> f64 {
    Device::default().jaw_height
}

fn default_jaw_width() -> f64 {
    Device::default().jaw_width
}

fn default_table_friction() -> f64 {
    Device::default().table_friction
}

fn default_release_yaw() -> f64 {
    Device::default().release_yaw
}

fn default_jaw_speed() -> f64 {
    Device::default().jaw_speed
}

/// Gravity, m/s², in the scaled frame speeds are given in ([`SPEED_SCALE`]).
pub const GRAVITY: f64 = 9.81;

/// The length, metres, a part's diagonal is scaled to for its speeds: the device's jaw speed,
/// the pushes' kick speeds and the simulator's speeds are in diagonals per second of the part
/// at this size. Rigid-body motion under gravity is the same at every size when speeds scale
/// with the square root of the length (times too), so a part of diagonal D metres driven at V
/// m/s moves as the scaled part driven at V / √(D / `SPEED_SCALE`) diagonals per second: a
/// 100 mm part pushed at 25 mm/s is the scaled part at 0.079 diagonals per second.
pub const SPEED_SCALE: f64 = 1.0;

/// The largest jaw speed a device may declare, scaled diagonals per second.
pub const MAX_JAW_SPEED: f64 = 10.0;

/// The widest jaw a device may declare, part diagonals.
pub const MAX_JAW_WIDTH: f64 = 100.0;

/// The largest accuracy a device may declare (a coarser device is better described by its steps).
pub const MAX_ACCURACY_DEG: f64 = 10.0;

impl Default for Device {
    fn default() -> Self {
        Device {
            max_tilt: PI / 2.0,
            tilt_model: TiltModel::Rolling,
            jaw_after_tilt: JawAfterTilt::Stays,
            jaw_accuracy: 0.5f64.to_radians(),
            tilt_accuracy: 0.5f64.to_radians(),
            jaw_friction: 0.03,
            jaw_height: 0.02,
            jaw_width: 4.0,
            table_friction: 0.4,
            release_yaw: 3.5f64.to_radians(),
            jaw_speed: 0.25,
            limits: DeviceLimits::default(),
        }
    }
}

impl Device {
    /// The paper's idealised device: exact commands, no jaw friction, a jaw of zero height (it
    /// never lifts the part), landings as the quasi-static model puts them, the pivot tilt up to
    /// 90°.
    pub fn exact() -> Self {
        Device {
            tilt_model: TiltModel::Pivot,
            jaw_accuracy: 0.0,
            tilt_accuracy: 0.0,
            jaw_friction: 0.0,
            jaw_height: 0.0,
            release_yaw: 0.0,
            ..Device::default()
        }
    }

    /// Sets the largest tilt (radians).
    pub fn max_tilt(mut self, radians: f64) -> Self {
        self.max_tilt = radians;
        self
    }

    /// Sets the tilt model.
    pub fn tilt_model(mut self, model: TiltModel) -> Self {
        self.tilt_model = model;
        self
    }

    /// Sets both accuracies (radians).
    pub fn accuracy(mut self, radians: f64) -> Self {
        self.jaw_accuracy = radians;
        self.tilt_accuracy = radians;
        self
    }

    /// Sets the jaw friction coefficient.
    pub fn jaw_friction(mut self, mu: f64) -> Self {
        self.jaw_friction = mu;
        self
    }

    /// Sets the jaw's height, relative to the part's diagonal (0: the paper's jaw).
    pub fn jaw_height(mut self, relative: f64) -> Self {
        self.jaw_height = relative;
        self
    }

    /// Sets the jaw's width, relative to the part's diagonal.
    pub fn jaw_width(mut self, relative: f64) -> Self {
        self.jaw_width = relative;
        self
    }

    /// Sets the table's friction coefficient.
    pub fn table_friction(mut self, mu: f64) -> Self {
        self.table_friction = mu;
        self
    }

    /// Sets how far a part released from a tilt may land turned about the vertical (radians).
    pub fn release_yaw(mut self, radians: f64) -> Self {
        self.release_yaw = radians;
        self
    }

    /// Sets the jaw's speed, scaled diagonals per second ([`SPEED_SCALE`]).
    pub fn jaw_speed(mut self, speed: f64) -> Self {
        self.jaw_speed = speed;
        self
    }

    /// The jaw's height in the units of a part of diagonal `diagonal`.
    pub fn jaw_height_for(&self, diagonal: f64) -> f64 {
        self.jaw_height * diagonal
    }

    /// Sets the command limits.
    pub fn limits(mut self, limits: DeviceLimits) -> Self {
        self.limits = limits;
        self
    }

    /// Half-width of the band of jaw angles around a push breakpoint in which the outcome is left
    /// undetermined by the jaw's friction, radians: atan(μ_j).
    pub fn friction_band(&self) -> f64 {
        self.jaw_friction.atan()
    }

    /// Checks every field against its documented range; the error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.max_tilt > 0.0 && self.max_tilt <= PI) {
            return Err((
                "max_tilt",
                format!("{}° is not in (0°, 180°]", degrees(self.max_tilt)),
            ));
        }
        let max_acc = MAX_ACCURACY_DEG.to_radians();
        for (name, v) in [
            ("jaw_accuracy", self.jaw_accuracy),
            ("tilt_accuracy", self.tilt_accuracy),
            ("release_yaw", self.release_yaw),
        ] {
            if !(v >= 0.0 && v <= max_acc) {
                return Err((
                    name,
                    format!("{}° is not in [0°, {MAX_ACCURACY_DEG}°]", degrees(v)),
                ));
            }
        }
        if !(self.jaw_friction >= 0.0 && self.jaw_friction <= 1.0) {
            return Err((
                "jaw_friction",
                format!("{} is not in [0, 1]", self.jaw_friction),
            ));
        }
        if !(self.jaw_height >= 0.0 && self.jaw_height <= 1.0) {
            return Err((
                "jaw_height",
                format!("{} is not in [0, 1] (diagonals)", self.jaw_height),
            ));
        }
        if !(self.jaw_width > 0.0 && self.jaw_width <= MAX_JAW_WIDTH) {
            return Err((
                "jaw_width",
                format!(
                    "{} is not in (0, {MAX_JAW_WIDTH}] (diagonals)",
                    self.jaw_width
                ),
            ));
        }
        if !(self.table_friction >= 0.0 && self.table_friction <= 2.0) {
            return Err((
                "table_friction",
                format!("{} is not in [0, 2]", self.table_friction),
            ));
        }
        if !(self.jaw_speed > 0.0 && self.jaw_speed <= MAX_JAW_SPEED) {
            return Err((
                "jaw_speed",
                format!(
                    "{} is not in (0, {MAX_JAW_SPEED}] (scaled diagonals per second)",
                    self.jaw_speed
                ),
            ));
        }
        let d = &self.limits;
        if !(d.max_rotation > 0.0 && d.max_rotation <= PI) {
            return Err((
                "max_rotation",
                format!("{}° is not in (0°, 180°]", degrees(d.max_rotation)),
            ));
        }
        for (name, step, range) in [
            ("rotation_step", d.rotation_step, d.max_rotation),
            ("tilt_step", d.tilt_step, self.max_tilt),
        ] {
            if let Some(st) = step {
                if !(st > 0.0 && st <= range) {
                    return Err((
                        name,
                        format!("{}° is not in (0°, {}°]", degrees(st), degrees(range)),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `radians` in degrees for a message, rounded to 1e-9° so that a value given in degrees reads
/// back as given (500°, not 500.00000000000006°).
fn degrees(radians: f64) -> f64 {
    (radians.to_degrees() * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_out_of_range_fields_are_named() {
        assert!(Device::default().validate().is_ok());
        assert!(Device::exact().validate().is_ok());
        let bad = Device::default().max_tilt(4.0);
        assert_eq!(bad.validate().unwrap_err().0, "max_tilt");
        let bad = Device::default().accuracy(-1e-3);
        assert_eq!(bad.validate().unwrap_err().0, "jaw_accuracy");
        let bad = Device::default().jaw_friction(f64::NAN);
        assert_eq!(bad.validate().unwrap_err().0, "jaw_friction");
        let bad = Device::default().jaw_height(-0.1);
        assert_eq!(bad.validate().unwrap_err().0, "jaw_height");
        let bad = Device::default().jaw_width(0.0);
        assert_eq!(bad.validate().unwrap_err().0, "jaw_width");
        let bad = Device::default().table_friction(f64::INFINITY);
        assert_eq!(bad.validate().unwrap_err().0, "table_friction");
        assert!((Device::default().friction_band().to_degrees() - 1.718).abs() < 1e-3);
    }
}
