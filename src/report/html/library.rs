//! The library report: a batch's verdicts, histograms and parts, linking each analysed part's
//! report.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::batch::{BatchSummary, Findings, PlanFindings, Row, Status};
use crate::plan::{Goal, PlanStatus};
use crate::report::figure;

use super::{common_folder, escape, fig, int, num, page, part_report_name, small};

/// One part of a library report: its row, its index in the row file and the relative link to
/// its part report (None when none was written).
pub struct LibraryPart<'a> {
    /// The row.
    pub row: &'a Row,
    /// The part report, relative to the library report.
    pub link: Option<String>,
}

/// The library report of a batch: counts per verdict, histograms of plan length and margins, the
/// verdict stability, and a sortable table of the parts linking to their part reports. Numbers
/// point into `summary` (`/summary/…`) or into the parts' rows (`/rows/<i>/…`, `i` the row's
/// position in `parts`).
pub fn library_report(title: &str, summary: &BatchSummary, parts: &[LibraryPart]) -> String {
    let mut b = String::new();
    let _ = writeln!(b, "<h1>Sensorless orienting review: {}</h1>", escape(title));
    b.push_str("<h2>Verdicts</h2>\n<table>");
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for p in parts {
        *counts.entry(verdict_of(p.row)).or_default() += 1;
    }
    let _ = writeln!(
        b,
        "<thead><tr><th class=\"l\">verdict</th><th>parts</th><th>share</th></tr></thead><tbody>"
    );
    for (v, n) in &counts {
        let _ = writeln!(
            b,
            "<tr><td class=\"l\">{}</td><td>{n}</td><td>{:.1} %</td></tr>",
            escape(v),
            100.0 * *n as f64 / parts.len().max(1) as f64
        );
    }
    let s = &summary.status;
    let _ = writeln!(
        b,
        "</tbody></table><p class=\"note\">Parts: {} (status ok {}, error {}, timeout {}, panic \
         {}). <i>found</i> is a verified plan into one pose, or one up to the part's symmetry \
         (<i>found, up to symmetry</i>).</p>",
        int("/summary/parts", summary.parts),
        int("/summary/status/ok/count", s.ok.count),
        int("/summary/status/error/count", s.error.count),
        int("/summary/status/timeout/count", s.timeout.count),
        int("/summary/status/panic/count", s.panic.count),
    );
    let plans = || parts.iter().filter_map(|p| plan_of(p.row));
    let lengths: Vec<f64> = plans().filter_map(|p| Some(p.length? as f64)).collect();
    let margins: Vec<f64> = plans().filter_map(|p| p.margin_angle_deg).collect();
    b.push_str("<h2>Plans</h2><div class=\"figs\">");
    b.push_str(&fig(
        figure::histogram(&lengths, 12, "plan length (steps)"),
        &format!("Plan length over the {} parts with a plan.", lengths.len()),
    ));
    b.push_str(&fig(
        figure::histogram(
            &margins
                .iter()
                .map(|m| m.max(1e-6).log10())
                .collect::<Vec<_>>(),
            12,
            "log10 joint jaw margin (°)",
        ),
        &format!(
            "Joint margin of the jaw angle (degrees, log scale) over the {} plans with one.",
            margins.len()
        ),
    ));
    b.push_str("</div>\n");
    let checked: Vec<bool> = parts
        .iter()
        .filter_map(|p| Some(findings_of(p.row)?.stability?.fragile))
        .collect();
    let fragile = checked.iter().filter(|&&f| f).count();
    let _ = writeln!(
        b,
        "<h2>Verdict stability</h2><p>{fragile} of the {} parts with a verdict stability check \
         are fragile: their verdict flips within the part's tolerances.</p>",
        checked.len()
    );
    let prefix = common_folder(parts.iter().map(|p| p.row.path.as_str()));
    let _ = writeln!(
        b,
        "<h2>Parts</h2><p class=\"note\">Paths below {}. Click a column heading to sort.</p>",
        if prefix.is_empty() {
            "as given".to_string()
        } else {
            format!("relative to <code>{}</code>", escape(&prefix))
        }
    );
    b.push_str(
        "<table class=\"parts\">\
         <thead><tr><th class=\"l sort\">part</th><th class=\"l sort\">status</th>\
         <th class=\"l sort\">verdict</th><th class=\"sort\">stable faces</th>\
         <th class=\"sort\">plan length</th><th class=\"sort\">jaw margin (°)</th>\
         <th class=\"l sort\">fragile</th><th class=\"sort\">seconds</th></tr></thead><tbody>\n",
    );
    for (i, p) in parts.iter().enumerate() {
        let r = p.row;
        let plan = plan_of(r);
        let at = |x: &str| format!("/rows/{i}/findings{x}");
        let cell_int = |x: &str, v: Option<usize>| match v {
            Some(v) => format!("<td data-v=\"{v}\">{}</td>", int(&at(x), v)),
            None => "<td data-v=\"\">—</td>".to_string(),
        };
        let margin = match plan.and_then(|p| p.margin_angle_deg) {
            Some(v) => format!(
                "<td data-v=\"{v:?}\">{}</td>",
                small(&at("/plan/margin_angle_deg"), v, 4)
            ),
            None => "<td data-v=\"\">—</td>".to_string(),
        };
        let shown_path = r.path.get(prefix.len()..).unwrap_or(&r.path);
        let name_cell = match &p.link {
            Some(l) => format!("<a href=\"{}\">{}</a>", escape(l), escape(shown_path)),
            None => escape(shown_path),
        };
        let _ = writeln!(
            b,
            "<tr><td class=\"l\">{name_cell}</td><td class=\"l\">{}</td><td class=\"l\">{}</td>{}{}{}\
             <td class=\"l\">{}</td><td data-v=\"{:?}\">{}</td></tr>",
            r.status.as_str(),
            escape(&verdict_of(r)),
            cell_int("/plan/stable_faces", plan.map(|p| p.stable_faces)),
            cell_int("/plan/length", plan.and_then(|p| p.length)),
            margin,
            match findings_of(r).and_then(|f| f.stability) {
                Some(s) if s.fragile => "fragile",
                Some(_) => "no",
                None => "—",
            },
            r.seconds,
            num(&format!("/rows/{i}/seconds"), r.seconds, 2),
        );
    }
    b.push_str("</tbody></table>\n");
    page(&format!("sensorless: {title}"), &b, true)
}

/// The findings of an analysed row.
fn findings_of(row: &Row) -> Option<&Findings> {
    (row.status == Status::Ok).then_some(row.findings.as_ref())?
}

/// The plan of an analysed row.
fn plan_of(row: &Row) -> Option<&PlanFindings> {
    findings_of(row)?.plan.as_ref()
}

/// The row's verdict in words: the plan status (with the goal for a found plan), or the row's
/// failure kind.
pub fn verdict_of(row: &Row) -> String {
    if row.status != Status::Ok {
        let kind = row.error.as_ref().map_or("", |e| e.kind.as_str());
        return format!("{} ({kind})", row.status.as_str());
    }
    let Some(findings) = &row.findings else {
        return "no findings (a row of an earlier version)".into();
    };
    match &findings.plan {
        // As the summary counts them: a found plan its replay did not confirm orients nothing.
        Some(p) if p.status == PlanStatus::Found && !p.verified => "found, not verified".into(),
        Some(p) if p.status == PlanStatus::Found => match p.goal {
            Goal::Unique => "found".into(),
            Goal::UniqueUpToSymmetry => "found, up to symmetry".into(),
        },
        Some(p) => super::name(&p.status),
        None => "no plan model".into(),
    }
}

/// The folder of the part reports beside the library report `report`: `library.html` →
/// `library_parts`.
pub fn parts_dir(report: &std::path::Path) -> std::path::PathBuf {
    let stem = report.file_stem().map_or_else(
        || "library".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    report.with_file_name(format!("{stem}_parts"))
}

/// Writes the library report `report` of `rows` (a row file's rows, in its order) and `summary`,
/// linking every part whose report is in [`parts_dir`]`(report)`.
pub fn write_library_report(
    report: &std::path::Path,
    title: &str,
    rows: &[Row],
    summary: &BatchSummary,
) -> std::io::Result<()> {
    let dir = parts_dir(report);
    let dir_name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let parts: Vec<LibraryPart> = rows
        .iter()
        .map(|row| {
            let name = part_report_name(&row.path);
            LibraryPart {
                row,
                link: dir
                    .join(&name)
                    .is_file()
                    .then(|| format!("{dir_name}/{name}")),
            }
        })
        .collect();
    let html = library_report(title, summary, &parts);
    crate::output::write_atomically(report, |w| std::io::Write::write_all(w, html.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn row(plan: serde_json::Value) -> Row {
        let mut plan = plan;
        for (k, v) in [
            ("goal", json!("unique")),
            ("verified", json!(false)),
            ("shortest", json!(false)),
            ("stable_faces", json!(1)),
            ("steps", json!([])),
        ] {
            plan.as_object_mut().unwrap().entry(k).or_insert(v);
        }
        let findings = json!({"stable_poses": 1, "diagonal": 1.0, "plan": plan});
        Row {
            path: "p.obj".into(),
            status: Status::Ok,
            seconds: 0.0,
            analysis: Some(json!({})),
            findings: Some(serde_json::from_value(findings).unwrap()),
            error: None,
            content: None,
            options: None,
        }
    }

    #[test]
    fn a_found_plan_its_replay_did_not_confirm_is_not_called_found() {
        let found = |verified: bool, goal: &str| {
            verdict_of(&row(
                json!({"status": "found", "goal": goal, "verified": verified}),
            ))
        };
        assert_eq!(found(true, "unique"), "found");
        assert_eq!(
            found(true, "unique_up_to_symmetry"),
            "found, up to symmetry"
        );
        assert_eq!(found(false, "unique"), "found, not verified");
        assert_eq!(
            verdict_of(&row(json!({"status": "not_orientable"}))),
            "not_orientable"
        );
    }
}
