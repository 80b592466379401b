//! The CSV view of the rows: one line per part with the columns a spreadsheet needs.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::findings::Findings;
use super::row::{in_place, reorder_lines, Row, RowSink};
use super::BatchError;
use crate::output::json_name;

/// The CSV header: the row's `path`, `status`, `error_kind` and `seconds`, and between them the
/// findings (`stable_poses` is their count; `lemma_a`/`lemma_b` the Lemma's conditions;
/// `theorem` whether the Theorem holds; `plan_*`, `goal`, `paper_plan_length` and the two
/// margins the plan's, in degrees and part units).
pub const CSV_COLUMNS: [&str; 15] = [
    "path",
    "status",
    "error_kind",
    "stable_poses",
    "lemma_a",
    "lemma_b",
    "theorem",
    "plan_status",
    "goal",
    "plan_length",
    "plan_shortest",
    "paper_plan_length",
    "angle_margin_deg",
    "com_margin",
    "seconds",
];

/// Quotes a field as RFC 4180 requires: when it holds a comma, a quote or a line break.
pub(crate) fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// A cell: an enum by its JSON name, a number or boolean as JSON writes it, nothing for `None`.
fn cell<T: Serialize>(value: Option<T>) -> String {
    value.map(|v| json_name(&v)).unwrap_or_default()
}

/// The cells of the findings' columns, `stable_poses` to `com_margin` (empty without findings).
fn finding_cells(f: Option<&Findings>) -> [String; 11] {
    let lemma = f.and_then(|f| f.lemma);
    let plan = f.and_then(|f| f.plan.as_ref());
    [
        cell(f.map(|f| f.stable_poses)),
        cell(lemma.map(|l| l.condition_a)),
        cell(lemma.map(|l| l.condition_b)),
        cell(f.and_then(|f| f.theorem)),
        cell(plan.map(|p| p.status)),
        cell(plan.map(|p| p.goal)),
        cell(plan.and_then(|p| p.length)),
        cell(plan.map(|p| p.shortest)),
        cell(plan.and_then(|p| p.paper_length)),
        cell(plan.and_then(|p| p.margin_angle_deg)),
        cell(plan.and_then(|p| p.margin_com)),
    ]
}

/// The cells of one row, in [`CSV_COLUMNS`] order.
pub(super) fn csv_cells(row: &Row) -> Vec<String> {
    let mut cells = vec![
        row.path.clone(),
        row.status.as_str().to_string(),
        row.error
            .as_ref()
            .map(|e| e.kind.clone())
            .unwrap_or_default(),
    ];
    cells.extend(finding_cells(row.findings.as_ref()));
    cells.push(row.seconds.to_string());
    cells
}

/// Writes rows as CSV, flushing each line.
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    out: BufWriter<File>,
    /// A written line holds a line break inside a quoted cell.
    multiline: bool,
}

impl CsvWriter {
    /// Creates (or truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<CsvWriter, BatchError> {
        let file = File::create(path).map_err(|cause| BatchError::Output {
            path: path.to_path_buf(),
            cause,
        })?;
        let mut w = CsvWriter {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
            multiline: false,
        };
        w.line(&CSV_COLUMNS.join(","))?;
        Ok(w)
    }

    fn line(&mut self, line: &str) -> Result<(), BatchError> {
        writeln!(self.out, "{line}")
            .and_then(|()| self.out.flush())
            .map_err(|cause| BatchError::Write {
                path: self.path.clone(),
                cause,
            })
    }
}

impl RowSink for CsvWriter {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        let cells: Vec<String> = csv_cells(row).iter().map(|c| quote(c)).collect();
        let line = cells.join(",");
        self.multiline |= line.contains('\n');
        self.line(&line)
    }

    /// Puts the rows (after the header) in `order`, as the JSONL writer does. A quoted cell may
    /// hold a line break (a path with one is the only cell that could), and then the file's lines
    /// are not its rows: such a file is left in the order the rows finished.
    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        if in_place(order) || self.multiline {
            return Ok(());
        }
        let write_err = |cause| BatchError::Write {
            path: self.path.clone(),
            cause,
        };
        self.out.flush().map_err(write_err)?;
        let file = reorder_lines(&self.path, 1, order).map_err(write_err)?;
        self.out = BufWriter::new(file);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::Status;
    use serde_json::json;

    #[test]
    fn fields_with_commas_and_quotes_are_quoted() {
        assert_eq!(quote("plain"), "plain");
        assert_eq!(quote("a,b"), "\"a,b\"");
        assert_eq!(quote("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(quote("two\nlines"), "\"two\nlines\"");
    }

    #[test]
    fn absent_fields_are_empty_cells() {
        let findings = serde_json::from_value(json!({
            "stable_poses": 2, "diagonal": 1.0,
            "plan": {"status": "found", "goal": "unique_up_to_symmetry", "verified": true,
                     "shortest": true, "length": 4, "stable_faces": 2, "steps": [],
                     "margin_angle_deg": 1e-5}}))
        .unwrap();
        let row = Row {
            path: "p.stl".to_string(),
            status: Status::Ok,
            seconds: 0.5,
            analysis: Some(json!({})),
            findings: Some(findings),
            error: None,
            content: None,
            options: None,
        };
        let cells = csv_cells(&row);
        assert_eq!(cells.len(), CSV_COLUMNS.len());
        let by_name = |name: &str| {
            let i = CSV_COLUMNS.iter().position(|&c| c == name).unwrap();
            cells[i].clone()
        };
        assert_eq!(by_name("path"), "p.stl");
        assert_eq!(by_name("stable_poses"), "2");
        assert_eq!(by_name("lemma_a"), "");
        assert_eq!(by_name("plan_status"), "found");
        assert_eq!(by_name("goal"), "unique_up_to_symmetry");
        assert_eq!(by_name("plan_length"), "4");
        assert_eq!(by_name("plan_shortest"), "true");
        // Numbers as JSON writes them.
        assert_eq!(by_name("angle_margin_deg"), json!(1e-5).to_string());
        assert_eq!(by_name("com_margin"), "");
        assert_eq!(by_name("seconds"), "0.5");
    }
}
