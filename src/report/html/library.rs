//! The library report: a batch's verdicts, histograms and parts, linking each analysed part's
//! report.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde_json::Value;

use crate::batch::{BatchSummary, Row, Status};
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
    let summary_value = serde_json::to_value(summary).unwrap_or(Value::Null);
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
    let _ = writeln!(
        b,
        "</tbody></table><p class=\"note\">Parts: {} (status ok {}, error {}, timeout {}, panic \
         {}). <i>found</i> is a verified plan into one pose, or one up to the part's symmetry \
         (<i>found, up to symmetry</i>).</p>",
        summary_num(&summary_value, "/parts"),
        summary_num(&summary_value, "/status/ok/count"),
        summary_num(&summary_value, "/status/error/count"),
        summary_num(&summary_value, "/status/timeout/count"),
        summary_num(&summary_value, "/status/panic/count"),
    );
    let lengths: Vec<f64> = parts
        .iter()
        .filter_map(|p| p.row.field("/plan/length")?.as_f64())
        .collect();
    let margins: Vec<f64> = parts
        .iter()
        .filter_map(|p| p.row.field("/plan/margin/angle_deg")?.as_f64())
        .collect();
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
    let fragile = parts
        .iter()
        .filter(|p| p.row.field("/stability/fragile").and_then(Value::as_bool) == Some(true))
        .count();
    let with_stability = parts
        .iter()
        .filter(|p| p.row.field("/stability/copies").is_some())
        .count();
    let _ = writeln!(
        b,
        "<h2>Verdict stability</h2><p>{fragile} of the {with_stability} parts with a verdict \
         stability check are fragile: their verdict flips within the part's tolerances.</p>"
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
        let at = |x: &str| format!("/rows/{i}/analysis{x}");
        let cell_int = |x: &str| match r.field(x).and_then(Value::as_u64) {
            Some(v) => format!("<td data-v=\"{v}\">{}</td>", int(&at(x), v as usize)),
            None => "<td data-v=\"\">—</td>".to_string(),
        };
        let margin = match r.field("/plan/margin/angle_deg").and_then(Value::as_f64) {
            Some(v) => format!(
                "<td data-v=\"{v:?}\">{}</td>",
                small(&at("/plan/margin/angle_deg"), v, 4)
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
            cell_int("/plan/stable_faces"),
            cell_int("/plan/length"),
            margin,
            match r.field("/stability/fragile").and_then(Value::as_bool) {
                Some(true) => "fragile",
                Some(false) => "no",
                None => "—",
            },
            r.seconds,
            num(&format!("/rows/{i}/seconds"), r.seconds, 2),
        );
    }
    b.push_str("</tbody></table>\n");
    page(&format!("sensorless: {title}"), &b, true)
}

/// A number of the summary document, tagged with its pointer under `/summary`.
fn summary_num(summary: &Value, pointer: &str) -> String {
    match summary.pointer(pointer).and_then(Value::as_u64) {
        Some(v) => int(&format!("/summary{pointer}"), v as usize),
        None => "—".into(),
    }
}

/// The row's verdict in words: the plan status (with the goal for a found plan), or the row's
/// failure kind.
pub fn verdict_of(row: &Row) -> String {
    if row.status != Status::Ok {
        let kind = row.error.as_ref().map_or("", |e| e.kind.as_str());
        return format!("{} ({kind})", row.status.as_str());
    }
    match row.field("/plan/status").and_then(Value::as_str) {
        // As the summary counts them: a found plan its replay did not confirm orients nothing.
        Some("found") if row.field("/plan/verified").and_then(Value::as_bool) != Some(true) => {
            "found, not verified".into()
        }
        Some("found") => match row.field("/plan/goal").and_then(Value::as_str) {
            Some("unique") => "found".into(),
            _ => "found, up to symmetry".into(),
        },
        Some(s) => s.to_string(),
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

    fn row(plan: Value) -> Row {
        Row {
            path: "p.obj".into(),
            status: Status::Ok,
            seconds: 0.0,
            analysis: Some(json!({ "plan": plan })),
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
