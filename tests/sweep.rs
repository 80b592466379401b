//! Feeder-design sweeps (`sensorless::sweep`): cells equal direct plan calls, rejected parts are
//! rows for every design, output independent of the thread count, CSV shape.

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use sensorless::batch::BatchOptions;
use sensorless::part::Part;
use sensorless::plan::{shortest_plan, Goal, PlanStatus};
use sensorless::sweep::{run_sweep, Design, DesignFile, Jaw, SweepOptions, SweepReport};

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("datasets/bundled")
        .join(name)
}

/// A folder with a cube, the 1 × 2 × 3 box, the L-bracket and a truncated STL.
fn library() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for name in ["cube.obj", "box_1x2x3.obj", "l_bracket.obj"] {
        std::fs::copy(bundled(name), dir.path().join(name)).unwrap();
    }
    // A binary STL that promises 12 triangles and holds a few bytes of one.
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&12u32.to_le_bytes());
    stl.extend_from_slice(&[0u8; 10]);
    std::fs::write(dir.path().join("a_broken.stl"), stl).unwrap();
    dir
}

fn designs() -> Vec<Design> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/designs.json");
    DesignFile::read(&path).unwrap()
}

/// Sweep options with a small belief budget (deterministic: the wall-time net is far away).
fn options() -> SweepOptions {
    let mut o = SweepOptions::default();
    o.plan = o.plan.budget_beliefs(2_000).budget_seconds(600.0);
    o
}

/// A design file holding `text`, in a folder kept while the returned guard lives.
fn design_file(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("designs.json");
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

fn sweep(dir: &Path, jobs: usize) -> SweepReport {
    let mut o = options();
    o.batch = BatchOptions::new().jobs(NonZeroUsize::new(jobs).unwrap());
    run_sweep(&[dir.to_path_buf()], &designs(), &o).unwrap()
}

#[test]
fn every_part_has_a_row_and_cells_equal_direct_plans() {
    let dir = library();
    let r = sweep(dir.path(), 2);
    let ds = designs();
    assert_eq!(r.parts.len(), 4);
    assert_eq!(r.designs.len(), ds.len());
    // Sorted by path: a_broken.stl first, rejected for every design.
    assert!(r.parts[0].path.ends_with("a_broken.stl"));
    assert!(r.parts[0].cells.is_empty());
    assert_eq!(r.parts[0].error.as_ref().unwrap().kind, "truncated");
    for d in &r.designs {
        assert_eq!((d.parts, d.rejected), (4, 1));
    }
    // Each cell is what the planner says for that design directly.
    let o = options();
    for row in &r.parts[1..] {
        let part = Part::load(Path::new(&row.path), &Default::default()).unwrap();
        let land = part.landscape();
        for (cell, d) in row.cells.iter().zip(&ds) {
            let direct = shortest_plan(&land, &d.plan_options(&o.plan)).unwrap();
            assert_eq!(cell.status, Some(direct.status), "{} {}", row.path, d.name);
            assert_eq!(cell.length, direct.length, "{} {}", row.path, d.name);
            assert_eq!(cell.goal, Some(direct.goal));
            if direct.status == PlanStatus::Found {
                assert!(cell.verified);
                assert!(cell.angle_margin_deg.is_some_and(|m| m >= 0.0));
            }
            let f = cell.alpha_t_fraction.unwrap();
            assert!((0.0..=1.0).contains(&f), "{f}");
        }
    }
    // The cube is oriented by its first push up to its 24 rotations, whatever the device.
    let cube = r
        .parts
        .iter()
        .find(|p| p.path.ends_with("cube.obj"))
        .unwrap();
    for c in &cube.cells {
        assert_eq!(
            (c.status, c.goal, c.length),
            (
                Some(PlanStatus::Found),
                Some(Goal::UniqueUpToSymmetry),
                Some(1)
            )
        );
    }
    // Counts add up per design.
    for d in &r.designs {
        let analysed = d.parts - d.rejected;
        assert_eq!(
            d.unique + d.up_to_symmetry + d.not_orientable + d.budget_exhausted + d.planner_errors,
            analysed,
            "{}",
            d.design.name
        );
    }
}

#[test]
fn restricted_fences_are_honoured_and_no_tilt_cannot_change_the_face() {
    let dir = library();
    let r = sweep(dir.path(), 1);
    let ds = designs();
    let no_tilt = ds
        .iter()
        .position(|d| !d.tilt)
        .expect("a design without tilt");
    let bx = r
        .parts
        .iter()
        .find(|p| p.path.ends_with("box_1x2x3.obj"))
        .unwrap();
    // Without tilting, pushes and squeezes never change the resting face: the box's three face
    // pairs can never be merged.
    assert_eq!(bx.cells[no_tilt].status, Some(PlanStatus::NotOrientable));
    assert!(ds.iter().any(|d| d.jaw == Jaw::Gripper));
}

#[test]
fn output_is_the_same_for_one_and_two_threads() {
    let dir = library();
    let strip = |mut r: SweepReport| {
        r.seconds = 0.0;
        for p in &mut r.parts {
            p.seconds = 0.0;
        }
        r
    };
    let a = strip(sweep(dir.path(), 1));
    let b = strip(sweep(dir.path(), 2));
    assert_eq!(a, b);
    let mut csv = Vec::new();
    a.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 4 * a.designs.len());
    assert!(text
        .lines()
        .next()
        .unwrap()
        .starts_with("path,design,status"));
    assert!(text.lines().nth(1).unwrap().contains(",truncated,"));
}

/// The jaw's speed is a design dimension: the 1 × 2 × 3 box's plan meets its 10 × 20 face, whose
/// kick speed is √(2 g Δh / D) with Δh = √(5² + 15²) − 15 and D = 10 √14, so a design driving its
/// jaw 10 % slower is clear of the jaw's impact and one driving it 10 % faster is not; the plans
/// themselves are the same. Within the default tolerances (a thousandth of the diagonal each for
/// the surface and the centre of mass, s their sum) Δh is lower by s √(2 − 2h / r), h = 15 and
/// r = √(5² + 15²): a design between the two kick speeds is fragile.
#[test]
fn a_design_s_jaw_speed_decides_whether_its_pushes_may_tip_the_part() {
    let kick = (2.0 * sensorless::device::GRAVITY * (5f64.hypot(15.0) - 15.0)
        / (10.0 * 14f64.sqrt()))
    .sqrt();
    let diagonal = 10.0 * 14f64.sqrt();
    let r = 5f64.hypot(15.0);
    let barrier = r - 15.0 - 2e-3 * diagonal * (2.0 - 2.0 * 15.0 / r).sqrt();
    let at_tolerance = (2.0 * sensorless::device::GRAVITY * barrier / diagonal).sqrt();
    let (slow, fast, between) = (0.9 * kick, 1.1 * kick, (kick + at_tolerance) / 2.0);
    let text = format!(
        r#"{{"designs": [{{"name": "slow", "jaw_speed": {slow}}}, {{"name": "fast", "jaw_speed": {fast}}}, {{"name": "between", "jaw_speed": {between}}}]}}"#
    );
    let (_dir, file) = design_file(&text);
    let ds = DesignFile::read(&file).unwrap();
    assert_eq!(ds[0].device.jaw_speed, slow);
    let part = Part::load(&bundled("box_1x2x3.obj"), &Default::default()).unwrap();
    let cells = sensorless::sweep::evaluate(&part, &ds, &options());
    assert_eq!(cells[0].status, Some(PlanStatus::Found));
    assert_eq!(cells[0].length, cells[1].length);
    assert_eq!(cells[0].kick_exceeded, Some(false));
    assert_eq!(cells[1].kick_exceeded, Some(true));
    assert_eq!(cells[2].kick_exceeded, Some(false));
    let fragile: Vec<_> = cells.iter().map(|c| c.kick_fragile).collect();
    assert_eq!(fragile, [Some(false), Some(false), Some(true)]);
    // A design file rejects a jaw speed out of range.
    std::fs::write(&file, r#"{"designs": [{"jaw_speed": 0}]}"#).unwrap();
    let e = DesignFile::read(&file).unwrap_err().to_string();
    assert!(e.contains("jaw_speed"), "{e}");
}

/// Two designs that differ only in the jaw's width, either side of the width the 1 × 2 × 3 box's
/// plan needs (2 √(10² + 15²) / (10 √14) diagonals, across its 20 × 30 face; the bundled box is
/// 10 × 20 × 30): the same plan, reported narrow on the narrower jaw only.
#[test]
fn a_design_s_jaw_width_decides_whether_its_plan_is_reported_narrow() {
    let needed = 2.0 * 10f64.hypot(15.0) / (10.0 * 14f64.sqrt());
    let (narrow, wide) = (0.9 * needed, 1.1 * needed);
    let text = format!(
        r#"{{"designs": [{{"name": "narrow", "jaw_width": {narrow}}}, {{"name": "wide", "jaw_width": {wide}}}]}}"#
    );
    let (_dir, file) = design_file(&text);
    let ds = DesignFile::read(&file).unwrap();
    assert_eq!(ds[0].device.jaw_width, narrow);
    let part = Part::load(&bundled("box_1x2x3.obj"), &Default::default()).unwrap();
    let cells = sensorless::sweep::evaluate(&part, &ds, &options());
    assert_eq!(cells[0].status, Some(PlanStatus::Found));
    assert_eq!(cells[0].length, cells[1].length);
    let verdicts: Vec<_> = cells
        .iter()
        .map(|c| (c.jaw_narrow, c.jaw_reach_fragile))
        .collect();
    assert_eq!(
        verdicts,
        [(Some(true), Some(false)), (Some(false), Some(false))]
    );
    std::fs::write(&file, r#"{"designs": [{"jaw_width": -1}]}"#).unwrap();
    let e = DesignFile::read(&file).unwrap_err().to_string();
    assert!(e.contains("jaw_width"), "{e}");
}
