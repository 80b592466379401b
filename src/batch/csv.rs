//! The CSV view of the rows: one line per part with the columns a spreadsheet needs.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::row::{fields, in_place, reorder_lines, Row, RowSink};
use super::BatchError;

/// The CSV header, and for each column the JSON pointer into the analysis it is read from (`None`
/// for the columns of the row itself).
pub const CSV_COLUMNS: [(&str, Option<&str>); 15] = [
    ("path", None),
    ("status", None),
    ("error_kind", None),
    ("stable_poses", Some(fields::STABLE_POSES)),
    ("lemma_a", Some(fields::LEMMA_A)),
    ("lemma_b", Some(fields::LEMMA_B)),
    ("theorem", Some(fields::THEOREM_HOLDS)),
    ("plan_status", Some(fields::PLAN_STATUS)),
    ("goal", Some(fields::PLAN_GOAL)),
    ("plan_length", Some(fields::PLAN_LENGTH)),
    ("plan_shortest", Some(fields::PLAN_SHORTEST)),
    ("paper_plan_length", Some(fields::PLAN_PAPER_LENGTH)),
    ("angle_margin_deg", Some(fields::MARGIN_ANGLE_DEG)),
    ("com_margin", Some(fields::MARGIN_COM)),
    ("seconds", None),
];

/// Quotes a field as RFC 4180 requires: when it holds a comma, a quote or a line break.
pub(crate) fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// A cell from a JSON value: strings bare, numbers and booleans as JSON writes them, arrays by
/// their length for `stable_poses`, anything else as compact JSON.
fn cell(column: &str, v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Array(a) if column == "stable_poses" => a.len().to_string(),
        other => other.to_string(),
    }
}

/// The cells of one row, in [`CSV_COLUMNS`] order.
pub(super) fn csv_cells(row: &Row) -> Vec<String> {
    CSV_COLUMNS
        .iter()
        .map(|&(column, pointer)| match (column, pointer) {
            ("path", _) => row.path.clone(),
            ("status", _) => row.status.as_str().to_string(),
            ("error_kind", _) => row
                .error
                .as_ref()
                .map(|e| e.kind.clone())
                .unwrap_or_default(),
            ("seconds", _) => row.seconds.to_string(),
            (_, Some(p)) => row.field(p).map(|v| cell(column, v)).unwrap_or_default(),
            (_, None) => String::new(),
        })
        .collect()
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
        let header: Vec<&str> = CSV_COLUMNS.iter().map(|c| c.0).collect();
        w.line(&header.join(","))?;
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
        let row = Row {
            path: "p.stl".to_string(),
            status: Status::Ok,
            seconds: 0.5,
            analysis: Some(json!({"stable_poses": [{}, {}], "plan": {"status": "found",
                "goal": {"face": 3}, "length": 4}})),
            error: None,
            content: None,
            options: None,
        };
        let cells = csv_cells(&row);
        let by_name = |name: &str| {
            let i = CSV_COLUMNS.iter().position(|c| c.0 == name).unwrap();
            cells[i].clone()
        };
        assert_eq!(by_name("path"), "p.stl");
        assert_eq!(by_name("stable_poses"), "2");
        assert_eq!(by_name("lemma_a"), "");
        assert_eq!(by_name("plan_status"), "found");
        assert_eq!(by_name("goal"), "{\"face\":3}");
        assert_eq!(by_name("plan_length"), "4");
        assert_eq!(by_name("com_margin"), "");
        assert_eq!(by_name("seconds"), "0.5");
    }
}
