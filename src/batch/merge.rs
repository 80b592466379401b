//! Joining the outputs of several shards (or runs) into one results file.

use std::collections::HashSet;
use std::path::PathBuf;

use super::row::{read_rows, Row, RowSink};
use super::summary::BatchSummary;
use super::BatchError;

/// The rows of several results files, sorted by path with duplicates removed.
#[derive(Debug, Clone, Default)]
pub struct MergedRows {
    /// The rows, sorted by path; of several rows with one path the first (in argument order, then
    /// file order) is kept.
    pub rows: Vec<Row>,
    /// Paths that occurred more than once, each once, sorted.
    pub duplicates: Vec<String>,
    /// Files whose partial last line was dropped, with its length in bytes.
    pub partial: Vec<(PathBuf, usize)>,
}

impl MergedRows {
    /// Reads every file in `inputs` (see [`read_rows`]) and merges their rows.
    ///
    /// Sorting by path puts the rows in the order an unsharded run writes them, so merging all
    /// shards of a run gives that run's file (up to `seconds`).
    pub fn read(inputs: &[PathBuf]) -> Result<MergedRows, BatchError> {
        let mut rows = Vec::new();
        let mut partial = Vec::new();
        for path in inputs {
            let read = read_rows(path)?;
            if read.partial_bytes > 0 {
                partial.push((path.clone(), read.partial_bytes));
            }
            rows.extend(read.rows);
        }
        // Stable: among equal paths the first read stays first.
        rows.sort_by(|a, b| a.path.cmp(&b.path));
        let mut duplicates = Vec::new();
        let mut seen = HashSet::new();
        rows.retain(|r| {
            if seen.insert(r.path.clone()) {
                true
            } else {
                if duplicates.last() != Some(&r.path) {
                    duplicates.push(r.path.clone());
                }
                false
            }
        });
        Ok(MergedRows {
            rows,
            duplicates,
            partial,
        })
    }

    /// Writes the rows to `sink`, in order.
    pub fn write(&self, sink: &mut dyn RowSink) -> Result<(), BatchError> {
        self.rows.iter().try_for_each(|r| sink.write_row(r))
    }

    /// The summary of the merged rows.
    pub fn summary(&self) -> BatchSummary {
        BatchSummary::of_rows(&self.rows)
    }
}
