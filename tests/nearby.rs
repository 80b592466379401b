//! Nearby devices (`--nearby`, issue "plans a real feeder can execute", item 4: what would make a
//! part orientable): every entry is the plan search of that device itself, built here from the
//! device's own builder rather than from the change; parts of the bundled set are oriented by a
//! smoother table, a finer accuracy, a larger tilt and squeezes; a part with a plan gets none.

use std::f64::consts::PI;
use std::path::Path;

use sensorless::analysis::{plan_report, PlanReportOptions};
use sensorless::device::Device;
use sensorless::part::{Part, PartOptions};
use sensorless::plan::{Change, NearbyDevice};
use sensorless::plan::{PlanOptions, PlanStatus};

fn load(path: &str) -> Part {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets");
    Part::load(&root.join(path), &PartOptions::default()).unwrap()
}

fn report(part: &Part, options: &PlanOptions, nearby: bool) -> sensorless::analysis::PlanReport {
    let asked = PlanReportOptions {
        nearby,
        ..PlanReportOptions::default()
    };
    plan_report(part, options, &asked).unwrap()
}

/// The options of the device `change` names, from the default device's builders.
fn device_of(change: &Change) -> PlanOptions {
    let o = PlanOptions::default();
    match *change {
        Change::Accuracy { to_deg, .. } => {
            o.device(Device::default().accuracy(to_deg.to_radians()))
        }
        Change::MaxTilt { to_deg, .. } => o.max_tilt(to_deg.to_radians()),
        Change::Squeezes => o.squeeze(true),
        Change::TableFriction { to, .. } => o.device(Device::default().table_friction(to)),
        Change::JawHeight { to, .. } => o.device(Device::default().jaw_height(to)),
    }
}

/// The nearby devices of `path` at the defaults, each checked against its own plan search.
fn checked(path: &str) -> Vec<NearbyDevice> {
    let part = load(path);
    let nominal = report(&part, &PlanOptions::default(), true);
    assert_ne!(nominal.doc.result.status, PlanStatus::Found, "{path}");
    let devices = nominal.nearby.expect("asked for");
    assert!(!devices.is_empty(), "{path}");
    for d in &devices {
        let own = report(&part, &device_of(&d.change), false).doc.result;
        assert_eq!(
            (d.status, d.length, d.verified, d.goal),
            (own.status, own.length, own.verified, own.goal),
            "{path}: {:?}",
            d.change
        );
        assert_eq!(
            d.partial_k,
            own.without_plan
                .as_ref()
                .and_then(|w| w.partial.as_ref())
                .map(|p| p.k)
        );
        assert_eq!(d.initial_lift, own.initial_lift.is_some());
    }
    devices
}

fn orients(devices: &[NearbyDevice], setting: fn(&Change) -> bool) -> bool {
    devices.iter().any(|d| setting(&d.change) && d.orients())
}

#[test]
fn a_part_whose_initial_push_lifts_it_is_oriented_on_a_smoother_table() {
    let part = load("bundled/random_007.obj");
    let nominal = report(&part, &PlanOptions::default(), false).doc.result;
    let lift = nominal
        .initial_lift
        .expect("the initial push lifts the part");
    let devices = checked("bundled/random_007.obj");
    let table = devices
        .iter()
        .find(|d| matches!(d.change, Change::TableFriction { .. }))
        .expect("a smoother table is tried");
    match table.change {
        Change::TableFriction { from, to } => {
            assert_eq!(from, 0.4);
            assert!((to - 0.9 * lift.friction).abs() < 1e-12, "{to}");
        }
        _ => unreachable!(),
    }
    assert!(table.orients(), "{table:?}");
    // Nothing else changes the initial push's lift: the other devices still have no plan.
    for d in devices.iter().filter(|d| {
        !matches!(
            d.change,
            Change::TableFriction { .. } | Change::JawHeight { .. }
        )
    }) {
        assert!(
            d.initial_lift && d.status == PlanStatus::NotOrientable,
            "{d:?}"
        );
    }
}

#[test]
fn a_finer_accuracy_and_a_larger_tilt_orient_parts_the_device_cannot_and_squeezes_are_tried() {
    let finer = checked("real/pybullet_data/toys__shape_sorter.obj");
    assert!(orients(&finer, |c| matches!(c, Change::Accuracy { .. })));
    let tray = checked("real/pybullet_data/tray__tray_textured4.obj");
    assert!(orients(&tray, |c| matches!(
        c,
        Change::MaxTilt { to_deg, .. } if *to_deg == 180.0
    )));
    // Squeezes are tried on a part without a plan. Since the gripper's jaws lift a part whose
    // sides lean out over them (`sensorless::lift`, "Squeezes"), they orient no part of
    // datasets/ or of the real set that the device cannot (random_000 was one before, and its
    // squeeze plan succeeded in none of 20 simulated trials).
    let squeezed = checked("bundled/random_000.obj");
    assert!(squeezed
        .iter()
        .any(|d| matches!(d.change, Change::Squeezes)));
    assert!(!orients(&squeezed, |c| matches!(c, Change::Squeezes)));
}

#[test]
fn a_part_with_a_plan_or_a_device_already_there_gets_no_such_change() {
    let part = load("bundled/box_1x2x3.obj");
    let r = report(&part, &PlanOptions::default(), true);
    assert_eq!(r.doc.result.status, PlanStatus::Found);
    assert_eq!(r.nearby, Some(Vec::new()));
    // On a device that already tilts to 180° with squeezes, neither is tried again (random_007
    // has no plan there either: its initial push still lifts it).
    let part = load("bundled/random_007.obj");
    let options = PlanOptions::default().max_tilt(PI).squeeze(true);
    let r = report(&part, &options, true);
    assert_eq!(r.doc.result.status, PlanStatus::NotOrientable);
    let devices = r.nearby.expect("asked for");
    assert!(!devices.is_empty());
    assert!(devices
        .iter()
        .all(|d| !matches!(d.change, Change::MaxTilt { .. } | Change::Squeezes)));
}
