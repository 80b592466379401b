//! The command line's edges (issue 18, item 3): every command's `--json` carries
//! `schema_version`, rejected inputs exit 1 with an error document, and human output states the
//! values the user gave, in degrees.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_sensorless");

fn sensorless(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn json(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn a_directory_given_as_a_part_is_named_as_such() {
    let out = sensorless(&["analyze", "datasets/bundled", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let doc = json(&out);
    assert_eq!(doc["error"]["kind"], "not_a_file");
    assert!(doc["error"]["message"]
        .as_str()
        .unwrap()
        .contains("is a directory"));
}

#[test]
fn a_rejected_polygon_exits_1_with_an_error_document() {
    let tmp = tempfile::tempdir().unwrap();
    let flat = tmp.path().join("flat.txt");
    std::fs::write(&flat, "0 0\n1 1\n").unwrap();
    let out = sensorless(&["plan2d", flat.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let doc = json(&out);
    assert_eq!(doc["schema_version"], 2);
    assert_eq!(doc["error"]["kind"], "polygon");
    let square = tmp.path().join("square.txt");
    std::fs::write(&square, "0 0\n2 0\n2 1\n0 1\n").unwrap();
    let out = sensorless(&["plan2d", square.to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("push     found:"), "{text}");
}

#[test]
fn every_document_carries_its_schema_version() {
    let tmp = tempfile::tempdir().unwrap();
    let part = "datasets/bundled/box_1x2x3.obj";
    let rows = tmp.path().join("rows.jsonl");
    let export = tmp.path().join("box.obj");
    let runs: Vec<Vec<&str>> = vec![
        vec!["generate", tmp.path().to_str().unwrap(), "--json"],
        vec![
            "batch",
            "datasets/paper",
            "-o",
            rows.to_str().unwrap(),
            "--json",
        ],
        vec!["plan", part, "--json", "--no-margin"],
        vec!["graph", part, "--json"],
        vec!["margin", part, "--json"],
        vec!["export", part, "-o", export.to_str().unwrap(), "--json"],
    ];
    for args in runs {
        let out = sensorless(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(json(&out)["schema_version"], 2, "{args:?}");
    }
    let generated = json(&sensorless(&[
        "generate",
        tmp.path().to_str().unwrap(),
        "--json",
    ]));
    for f in generated["files"].as_array().unwrap() {
        assert!(Path::new(f.as_str().unwrap()).exists());
    }
}

#[test]
fn graph_prints_the_alpha_t_it_was_given_in_degrees() {
    let out = sensorless(&[
        "graph",
        "datasets/paper/hexahedron.obj",
        "--alpha-t",
        "28.5",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("G_S(α_T) at α_T = 28.500° (0.497419 rad), as asked"),
        "{text}"
    );
}

#[test]
fn every_one_part_command_says_the_mesh_warnings_on_stderr() {
    let tmp = tempfile::tempdir().unwrap();
    let stl = tmp.path().join("cube.stl");
    let stl = stl.to_str().unwrap();
    let html = tmp.path().join("cube.html");
    let html = html.to_str().unwrap();
    let part = "tests/data/inverted.off";
    for args in [
        vec!["plan", part, "--json"],
        vec!["graph", part, "--json"],
        vec!["margin", part, "--json"],
        vec!["export", part, "-o", stl, "--json"],
        vec!["drop", part, "--trials", "2", "--json"],
        vec!["report", part, "-o", html, "--json"],
    ] {
        let out = sensorless(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        json(&out);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("warning: tests/data/inverted.off: mesh was inside out"),
            "{args:?}: {err}"
        );
    }
    // `analyze` keeps them in its document.
    let out = sensorless(&["analyze", part, "--json"]);
    let doc = json(&out);
    assert!(doc["warnings"][0].as_str().unwrap().contains("inside out"));
}

#[test]
fn angle_flags_are_degrees() {
    // --coplanar-angle is read in degrees and reported in radians, like every angle in JSON.
    let doc = json(&sensorless(&[
        "analyze",
        "datasets/bundled/wedge.obj",
        "--coplanar-angle",
        "0.5",
        "--json",
    ]));
    let angle = doc["tolerances"]["numerical"]["coplanar_angle"]
        .as_f64()
        .unwrap();
    assert!((angle - 0.5f64.to_radians()).abs() < 1e-15, "{angle}");
}

#[test]
fn an_out_of_range_angle_is_named_in_the_degrees_it_was_given() {
    for (value, shown) in [("500", "500°"), ("-5", "-5°")] {
        let out = sensorless(&["plan", "datasets/bundled/wedge.obj", "--max-tilt", value]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("--max-tilt: {shown} is not in (0°, 180°]")),
            "{value}: {err}"
        );
    }
}

#[test]
fn perturb_com_adds_both_estimators_averaged_or_says_why_not() {
    let out = sensorless(&[
        "analyze",
        "datasets/bundled/box_1x2x3.obj",
        "--perturb-com",
        "0.01",
        "--perturb-samples",
        "8",
        "--stability-copies",
        "0",
        "--json",
    ]);
    assert!(out.status.success());
    let doc = json(&out);
    for est in ["solid_angle", "gauss_map"] {
        let p = &doc["probabilities"]["perturbed"][est];
        assert_eq!(p["estimator"], est);
        assert_eq!(
            (p["samples"].as_u64(), p["seed"].as_u64()),
            (Some(8), Some(1))
        );
        let mean = &p["mean"];
        let total: f64 = mean["per_face"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum::<f64>()
            + mean["undecided"].as_f64().unwrap();
        assert!((total - 1.0).abs() < 1e-9, "{est}: {total}");
    }
    // Without the flag the field is null; a σ that puts every draw outside the hull is an error
    // in the document, not a failed command.
    let plain = json(&sensorless(&[
        "analyze",
        "datasets/bundled/box_1x2x3.obj",
        "--stability-copies",
        "0",
        "--json",
    ]));
    assert!(plain["probabilities"]["perturbed"].is_null());
    let wide = json(&sensorless(&[
        "analyze",
        "datasets/bundled/box_1x2x3.obj",
        "--perturb-com",
        "10",
        "--stability-copies",
        "0",
        "--json",
    ]));
    let why = wide["probabilities"]["perturbed"]["gauss_map"]["error"]
        .as_str()
        .unwrap();
    assert!(why.contains("fell inside the hull"), "{why}");
}

#[test]
fn the_solver_iterations_are_reported_with_the_physics_and_refused_out_of_range() {
    let part = "datasets/bundled/cube.obj";
    let doc = json(&sensorless(&[
        "drop",
        part,
        "--trials",
        "2",
        "--solver-iterations",
        "3",
        "--json",
    ]));
    assert_eq!(doc["physics"]["solver_iterations"], 3);
    let doc = json(&sensorless(&["drop", part, "--trials", "2", "--json"]));
    assert_eq!(
        doc["physics"]["solver_iterations"],
        sensorless::simulation::SOLVER_ITERATIONS
    );
    let out = sensorless(&["drop", part, "--solver-iterations", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("solver iterations 0 out of range"), "{err}");
}

/// The jaw's width is a device flag: plans report the width they need against it
/// (`plan.jaw_reach`), and a width out of range is refused with the flag named.
#[test]
fn the_jaw_width_is_a_device_flag_that_plans_report_against() {
    let part = "datasets/bundled/cube.obj";
    let doc = json(&sensorless(&["plan", part, "--jaw-width", "0.5", "--json"]));
    assert_eq!(doc["tolerances"]["device"]["jaw_width"], 0.5);
    // The cube's faces are squares of half-diagonal 1/√2 of the edge, its diagonal √3 edges.
    let needed = 2f64.sqrt() / 3f64.sqrt();
    let reach = &doc["jaw_reach"];
    assert!(
        (reach["needed"].as_f64().unwrap() - needed).abs() < 1e-9,
        "{reach}"
    );
    assert_eq!(reach["narrow"], true);
    let sim = json(&sensorless(&[
        "simulate",
        part,
        "--trials",
        "2",
        "--jaw-width",
        "0.5",
        "--json",
    ]));
    assert_eq!(sim["settings"]["jaw"]["width"], 0.5);
    assert_eq!(sim["jaw_reach"], doc["jaw_reach"]);
    assert!(sim["drift"]["max"].as_f64().is_some_and(|d| d >= 0.0));
    let out = sensorless(&["plan", part, "--jaw-width", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--jaw-width"), "{err}");
}
