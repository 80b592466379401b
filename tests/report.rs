//! The HTML review reports (`sensorless report`, `batch --report`): the pages are well-formed
//! XML with well-formed SVG, every number they show equals the JSON field it is tagged with, the
//! hexahedron's report shows the paper's TABLES II–IV with the paper's values, the library report
//! links every analysed part's report, and a headless Chromium renders both without console
//! errors into pages that are not blank.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::Point3;
use serde_json::Value;

use sensorless::analysis::{analyze_with, review_document, AnalyzeOptions, ReviewDocument};
use sensorless::batch::read_rows;
use sensorless::device::TiltModel;
use sensorless::part::{Part, PartOptions};
use sensorless::report::{part_report, part_report_name};

use common::{face_label, TABLE_II, TABLE_IV, VERTEX_AVERAGE};

const BIN: &str = env!("CARGO_BIN_EXE_sensorless");

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("datasets")
        .join(name)
}

fn review(
    path: &Path,
    part_options: &PartOptions,
    options: &AnalyzeOptions,
    alpha_t: Option<f64>,
) -> (Part, ReviewDocument) {
    let part = Part::load(path, part_options).expect("a part");
    let analysis = analyze_with(&part, options);
    let doc = review_document(&part, path, options, analysis, alpha_t);
    (part, doc)
}

/// One tagged number of a page: its pointer, exact value, unit and the text shown.
#[derive(Debug)]
struct Tagged {
    path: String,
    value: String,
    degrees: bool,
    shown: String,
}

/// Parses `html` as XML (it must be well-formed), checks every `<svg>` in it is well-formed on its
/// own, and returns the tagged numbers.
fn tagged_numbers(html: &str) -> Vec<Tagged> {
    let doc = roxmltree::Document::parse_with_options(
        html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("the page is not well-formed XML: {e}"));
    let mut svgs = 0;
    let mut at = 0;
    while let Some(i) = html[at..].find("<svg") {
        let start = at + i;
        let end = start + html[start..].find("</svg>").expect("a closed svg") + "</svg>".len();
        roxmltree::Document::parse(&html[start..end])
            .unwrap_or_else(|e| panic!("an SVG is not well-formed XML: {e}"));
        svgs += 1;
        at = end;
    }
    assert!(svgs > 0, "the page has pictures");
    doc.descendants()
        .filter(|n| n.tag_name().name() == "data")
        .filter_map(|n| {
            Some(Tagged {
                path: n.attribute("data-path")?.to_string(),
                value: n.attribute("value")?.to_string(),
                degrees: n.attribute("data-unit") == Some("deg"),
                shown: n.text().unwrap_or_default().to_string(),
            })
        })
        .collect()
}

/// Every tagged number equals its field in `json`, and the text shown is that value rounded to
/// the digits shown (in degrees for a radian field). Returns how many were checked.
fn check_against(json: &Value, html: &str) -> usize {
    let tagged = tagged_numbers(html);
    for t in &tagged {
        let field = json
            .pointer(&t.path)
            .unwrap_or_else(|| panic!("{} is not a field of the document", t.path));
        let want = field
            .as_f64()
            .unwrap_or_else(|| panic!("{} is {field}, not a number", t.path));
        let value: f64 = t.value.parse().expect("a number in value");
        assert_eq!(
            value, want,
            "{}: value {} but the field is {field}",
            t.path, t.value
        );
        let shown: f64 = t
            .shown
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{}: shown {:?}", t.path, t.shown));
        let expected = if t.degrees { want.to_degrees() } else { want };
        let digits = t
            .shown
            .split(['e', 'E'])
            .next()
            .and_then(|m| m.split('.').nth(1))
            .map_or(0, str::len) as i32;
        let exponent = t
            .shown
            .split(['e', 'E'])
            .nth(1)
            .map_or(0, |e| e.parse::<i32>().unwrap());
        let slack = 0.5 * 10f64.powi(exponent - digits) * (1.0 + 1e-9) + 1e-12 * expected.abs();
        assert!(
            (shown - expected).abs() <= slack,
            "{}: shows {} for {expected}",
            t.path,
            t.shown
        );
    }
    tagged.len()
}

#[test]
fn every_number_of_a_part_report_is_its_review_document_field() {
    for name in [
        "bundled/box_1x2x3.obj",
        "bundled/wedge.obj",
        "bundled/l_bracket.obj",
        "bundled/random_000.obj",
        "paper/hexahedron.obj",
    ] {
        let (part, doc) = review(
            &data(name),
            &PartOptions::default(),
            &AnalyzeOptions::default(),
            None,
        );
        let html = part_report(&doc, &part.hull);
        let json = serde_json::to_value(&doc).unwrap();
        let n = check_against(&json, &html);
        assert!(n > 60, "{name}: only {n} numbers tagged");
        for section in [
            "What was analysed",
            "Stable poses",
            "Push and squeeze functions",
            "The plan",
        ] {
            assert!(html.contains(section), "{name}: no {section}");
        }
    }
}

#[test]
fn the_pareto_table_and_the_dynamic_distribution_are_tagged_when_asked_for() {
    let mut options = AnalyzeOptions {
        pareto: true,
        ..AnalyzeOptions::default()
    };
    options.drops = Some((
        sensorless::simulation::PhysicsSettings::default(),
        sensorless::simulation::DropSettings {
            trials: 20,
            ..Default::default()
        },
    ));
    let (part, doc) = review(
        &data("bundled/wedge.obj"),
        &PartOptions::default(),
        &options,
        None,
    );
    let html = part_report(&doc, &part.hull);
    let json = serde_json::to_value(&doc).unwrap();
    check_against(&json, &html);
    let tagged = tagged_numbers(&html);
    assert!(tagged
        .iter()
        .any(|t| t.path.starts_with("/analysis/pareto/")));
    assert!(tagged
        .iter()
        .any(|t| t.path.ends_with("/probability/dynamic")));
    assert!(html.contains("probability: simulated drops estimator"));
}

#[test]
fn a_found_plan_has_a_storyboard_that_ends_in_one_state_and_the_claimed_pose() {
    let (_, doc) = review(
        &data("bundled/l_bracket.obj"),
        &PartOptions::default(),
        &AnalyzeOptions::default(),
        None,
    );
    let plan = doc.analysis.plan.as_ref().unwrap();
    let fin = plan.result.final_state.expect("a found plan");
    let sb = doc.storyboard.as_ref().expect("a storyboard");
    assert_eq!(sb.steps.len() + 1, plan.result.steps.len());
    let last = sb.steps.last().unwrap();
    assert_eq!(last.states_after, 1, "the belief ends in one state");
    assert_eq!((last.pose.face, last.pose.edge), (fin.face, Some(fin.edge)));
    // The belief never grows.
    let mut before = sb.initial_states;
    for s in &sb.steps {
        assert!(s.states_after <= before, "{s:?}");
        before = s.states_after;
    }
}

#[test]
fn the_hexahedron_report_shows_tables_ii_to_iv_with_the_papers_values() {
    // The paper's model: the vertex average as centre of gravity, the paper's pivot tilt, α_T = 0
    // (hexahedron.md).
    let part_options = PartOptions {
        com: Some(Point3::from(VERTEX_AVERAGE)),
        ..PartOptions::default()
    };
    let mut options = AnalyzeOptions::default();
    options.plan.device.tilt_model = TiltModel::Pivot;
    let (part, doc) = review(
        &data("paper/hexahedron.obj"),
        &part_options,
        &options,
        Some(0.0),
    );
    let html = part_report(&doc, &part.hull);
    let json = serde_json::to_value(&doc).unwrap();
    check_against(&json, &html);
    for table in ["TABLE II", "TABLE III", "TABLE IV"] {
        assert!(html.contains(table), "no {table}");
    }
    // TABLE II (hexahedron.json, paper.table_II_phi_c): every face's four values within 0.035
    // rad of the paper's, read from the numbers the page shows: its φ_c column for S1, which the
    // paper reads in the table's sense, its φ_a column for the faces the paper reads mirrored.
    let tagged = tagged_numbers(&html);
    let shown = |path: &str| -> f64 {
        tagged
            .iter()
            .find(|t| t.path == path && !t.degrees)
            .unwrap_or_else(|| panic!("{path} not shown"))
            .value
            .parse()
            .unwrap()
    };
    let lemma = doc.analysis.lemma.as_ref().unwrap();
    for (fi, f) in lemma.faces.iter().enumerate() {
        let label = face_label(&part.hull, sensorless::hull::FaceId(f.face));
        let column = if label == "S1" { "phi_c" } else { "phi_a" };
        let mut got: Vec<f64> = (0..4)
            .map(|j| shown(&format!("/analysis/lemma/faces/{fi}/{column}/{j}")))
            .collect();
        let mut want = TABLE_II.iter().find(|x| x.0 == label).unwrap().2;
        got.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(want) {
            // S2's 1.61 is φ_a(v5) = 1.5790 (tests/planar.rs: beyond π/2 in the reconstruction).
            assert!(
                (g - w).abs() <= 0.035,
                "{label} {column}: {got:?} vs {want:?}"
            );
        }
    }
    // TABLE III in the table's sense (the paper's order S3, S5, S1, S2, S6, S4 comes from its
    // mirrored reading, which tests/planar.rs reproduces): each row's ϕ_i is π/2 minus the
    // smallest φ_c TABLE II shows for its face, rows in decreasing ϕ_i, and m_i = 4 (four-sided
    // faces).
    assert_eq!(lemma.strategy.built_from, sensorless::planar::Condition::A);
    let mut last = f64::INFINITY;
    for (g, fe) in lemma.orientation_fixed_edges.iter().enumerate() {
        let fi = lemma.faces.iter().position(|f| f.face == fe.face).unwrap();
        let min = (0..4)
            .map(|j| shown(&format!("/analysis/lemma/faces/{fi}/phi_c/{j}")))
            .fold(f64::INFINITY, f64::min);
        let phi = shown(&format!("/analysis/lemma/phi/{g}"));
        assert!(
            (phi - (std::f64::consts::FRAC_PI_2 - min)).abs() < 1e-12,
            "S_b({})",
            g + 1
        );
        assert!(phi <= last, "rows in decreasing ϕ_i");
        last = phi;
        assert_eq!(shown(&format!("/analysis/lemma/m/{g}")), 4.0);
    }
    // TABLE IV: the paper's arcs S_k → S_l at α_T = 0 pivot about an edge of S_k that the tool's
    // table shows landing on S_l, with θ within 0.0165 rad of the paper's (tests/transfer.rs).
    for (from, to, want) in TABLE_IV {
        let (i, t) = doc
            .analysis
            .tipping
            .iter()
            .enumerate()
            .find(|(_, t)| face_label(&part.hull, t.face) == from)
            .unwrap();
        let landing: Vec<(usize, f64)> = t
            .edges
            .iter()
            .enumerate()
            .filter(|(_, e)| e.destination.face.map(|f| face_label(&part.hull, f)) == Some(to))
            .map(|(k, _)| (k, shown(&format!("/analysis/tipping/{i}/edges/{k}/theta"))))
            .collect();
        assert_eq!(
            landing.len(),
            1,
            "{from}: one edge lands on {to}: {landing:?}"
        );
        let theta = landing[0].1;
        assert!(
            (theta - want).abs() <= 0.0165,
            "{from}→{to}: θ {theta} vs {want}"
        );
    }
    // The graph drawn is the one at α_T = 0 asked for.
    let g = doc.graph.as_ref().expect("the graph at α_T = 0");
    let tau = std::f64::consts::TAU;
    let [lo, hi] = g.interval;
    assert!(
        (lo..hi).contains(&0.0) || (lo..hi).contains(&tau),
        "{:?}",
        g.interval
    );
    assert_eq!(g.arcs.len(), 6);
}

/// A folder with three bundled parts and one broken file.
fn library(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    for name in ["box_1x2x3.obj", "wedge.obj", "random_000.obj"] {
        std::fs::copy(data("bundled").join(name), dir.join(name)).unwrap();
    }
    std::fs::write(dir.join("broken.stl"), b"solid x\nfacet normal 0 0 1\n").unwrap();
}

#[test]
fn a_library_report_tags_row_and_summary_fields_and_links_every_analysed_part() {
    let tmp = tempfile::tempdir().unwrap();
    let parts = tmp.path().join("parts");
    library(&parts);
    let out = tmp.path().join("rows.jsonl");
    let report = tmp.path().join("library.html");
    let run = Command::new(BIN)
        .arg("batch")
        .arg(&parts)
        .arg("-o")
        .arg(&out)
        .arg("--report")
        .arg(&report)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: Value = serde_json::from_slice(&run.stdout).unwrap();
    let rows = read_rows(&out).unwrap().rows;
    assert_eq!(rows.len(), 4);
    let html = std::fs::read_to_string(&report).unwrap();
    let document = serde_json::json!({
        "summary": summary,
        "rows": rows.iter().map(|r| serde_json::to_value(r).unwrap()).collect::<Vec<_>>(),
    });
    let n = check_against(&document, &html);
    assert!(n >= 10, "only {n} numbers tagged");
    // Every analysed part links its report, which exists and is itself a checked page.
    let dir = tmp.path().join("library_parts");
    for r in &rows {
        let name = part_report_name(&r.path);
        let link = format!("href=\"library_parts/{name}\"");
        let page = dir.join(&name);
        if r.analysis.is_some() {
            assert!(html.contains(&link), "{}: no link", r.path);
            let part_html = std::fs::read_to_string(&page).unwrap();
            tagged_numbers(&part_html);
        } else {
            assert!(
                !html.contains(&link) && !page.exists(),
                "{}: a report for a rejected part",
                r.path
            );
            assert!(html.contains("broken.stl"), "the rejected part is listed");
        }
    }
}

#[test]
fn the_report_command_writes_the_page_and_its_json_document() {
    let tmp = tempfile::tempdir().unwrap();
    let page = tmp.path().join("wedge.html");
    let run = Command::new(BIN)
        .args(["report"])
        .arg(data("bundled/wedge.obj"))
        .arg("-o")
        .arg(&page)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["schema_version"], 2);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(check_against(&json, &html) > 60);
    // A rejected part: exit 1, an error document, no page.
    let missing = tmp.path().join("none.html");
    let run = Command::new(BIN)
        .args(["report", "no/such/part.stl", "-o"])
        .arg(&missing)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err: Value = serde_json::from_slice(&run.stdout).unwrap();
    assert!(err["error"]["kind"].is_string(), "{err}");
    assert!(!missing.exists());
}

/// Renders `page` in headless Chromium to a PNG; returns the PNG's path and the console
/// messages Chromium logged at error level or that report an uncaught exception.
fn render(page: &Path, png: &Path, profile: &Path) -> Vec<String> {
    let chromium = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| Path::new(p).exists())
        .expect(
            "the report tests need Chromium (Debian's `chromium` package: `apt-get install \
             chromium`; `.ci/run` installs it)",
        );
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let run = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1200,3000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg(url)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "chromium: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    String::from_utf8_lossy(&run.stderr)
        .lines()
        .filter(|l| l.contains("CONSOLE") && (l.contains("Uncaught") || l.contains("Error")))
        .map(str::to_string)
        .collect()
}

/// Share of the PNG's pixels that are not white, and its number of distinct colours.
fn ink(png: &Path) -> (f64, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels = &buf[..info.buffer_size()];
    let mut colours = std::collections::HashSet::new();
    let mut inked = 0usize;
    let n = pixels.len() / channels;
    for p in pixels.chunks(channels) {
        let rgb = (p[0], p[1 % channels], p[2 % channels]);
        colours.insert(rgb);
        if rgb.0 < 245 || rgb.1 < 245 || rgb.2 < 245 {
            inked += 1;
        }
    }
    (inked as f64 / n as f64, colours.len())
}

#[test]
fn chromium_renders_the_part_and_library_reports_without_console_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let parts = tmp.path().join("parts");
    library(&parts);
    let report = tmp.path().join("library.html");
    let run = Command::new(BIN)
        .arg("batch")
        .arg(&parts)
        .arg("-o")
        .arg(tmp.path().join("rows.jsonl"))
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let part_page = tmp.path().join("library_parts").join(part_report_name(
        &parts.join("wedge.obj").display().to_string(),
    ));
    // The check itself: a page with a script error is caught.
    let broken = tmp.path().join("broken.html");
    std::fs::write(
        &broken,
        "<html><body><p>x</p><script>undefinedFunction();</script></body></html>",
    )
    .unwrap();
    let errors = render(
        &broken,
        &tmp.path().join("broken.png"),
        &tmp.path().join("profile0"),
    );
    assert!(!errors.is_empty(), "a console error is detected");
    for (k, page) in [report, part_page].iter().enumerate() {
        let png = tmp.path().join(format!("page{k}.png"));
        let errors = render(page, &png, &tmp.path().join(format!("profile{}", k + 1)));
        assert!(errors.is_empty(), "{}: {errors:?}", page.display());
        let (share, colours) = ink(&png);
        assert!(
            share > 0.02 && colours > 20,
            "{}: blank? ink {share}, {colours} colours",
            page.display()
        );
    }
}

#[test]
fn a_sweep_report_tags_the_sweep_documents_fields() {
    let tmp = tempfile::tempdir().unwrap();
    let parts = tmp.path().join("parts");
    library(&parts);
    let report = tmp.path().join("sweep.html");
    let run = Command::new(BIN)
        .arg("sweep")
        .arg(&parts)
        .args(["--jaw", "pusher,gripper", "--csv"])
        .arg(tmp.path().join("sweep.csv"))
        .arg("--report")
        .arg(&report)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: Value = serde_json::from_slice(&run.stdout).unwrap();
    let html = std::fs::read_to_string(&report).unwrap();
    let n = check_against(&json, &html);
    assert!(n >= 2 * 8, "only {n} numbers tagged");
    for d in json["designs"].as_array().unwrap() {
        let name = d["design"]["name"].as_str().unwrap();
        assert!(html.contains(name), "design {name} not shown");
    }
    assert!(html.contains("broken.stl"), "the rejected part is listed");
}
