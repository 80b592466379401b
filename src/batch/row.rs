//! One result row per part, the JSONL results file, and the sinks rows are written to.

use std::fs::{File, OpenOptions};
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::findings::Findings;
use super::BatchError;
use crate::analysis::Analysis;
use crate::deadline::Stage;
use crate::part::PartError;

/// What happened to a part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Analysed; the row has `analysis`.
    Ok,
    /// Rejected (unreadable, not a valid solid, …); the row has `error`.
    Error,
    /// Did not finish within the time limit; the row has `error` of kind `timeout`.
    Timeout,
    /// The analysis panicked; the row has `error` of kind `panic` with the panic message.
    Panic,
}

impl Status {
    /// The snake_case name used in rows.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Error => "error",
            Status::Timeout => "timeout",
            Status::Panic => "panic",
        }
    }
}

/// Why a part has no analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowError {
    /// Stable snake_case kind: a [`crate::part::PartError::kind`], or `timeout`, `panic`,
    /// `not_a_regular_file`.
    pub kind: String,
    /// For a `timeout` stopped at a checkpoint: the analysis stage that was running (absent
    /// otherwise, and for a part abandoned in a stage without checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<Stage>,
    /// Human-readable message naming the file.
    pub message: String,
}

impl RowError {
    /// The row of a part that could not be loaded: its error's kind and message, or a `timeout`
    /// in stage `load` when it stopped at a loading checkpoint.
    pub fn part(path: &Path, error: PartError) -> Self {
        match error {
            PartError::Expired { .. } => RowError::timeout(path, Stage::Load),
            e => RowError::new(e.kind(), e.to_string()),
        }
    }

    /// The `timeout` of the part at `path`, stopped at a checkpoint during `stage`.
    pub fn timeout(path: &Path, stage: Stage) -> Self {
        RowError {
            kind: "timeout".to_string(),
            stage: Some(stage),
            message: format!(
                "{}: analysis stopped at its time limit during stage {stage}",
                path.display()
            ),
        }
    }

    /// An error of `kind` with `message`, no stage.
    pub fn new(kind: impl Into<String>, message: impl Into<String>) -> Self {
        RowError {
            kind: kind.into(),
            stage: None,
            message: message.into(),
        }
    }
}

/// The result of one part: one line of the JSONL results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The part's path as discovered (`Path::display`).
    pub path: String,
    /// What happened.
    pub status: Status,
    /// Wall-clock seconds spent on the part (the only field that differs between runs).
    pub seconds: f64,
    /// The analysis document, when `status` is `ok`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<Value>,
    /// What the batch counts of that analysis, typed ([`Findings`]); absent from rows whose
    /// document is not an analysis (a sweep's) and from rows of earlier versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub findings: Option<Findings>,
    /// The failure, otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<RowError>,
    /// SHA-256 of the part file's bytes when it was analysed (hex; absent in rows of earlier
    /// versions): a resumed run analyses a part again whose file changed since.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub content: Option<String>,
    /// Fingerprint of the tool version and every option the row was computed with
    /// ([`super::BatchOptions::fingerprint`]): a run with other options does not resume on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub options: Option<String>,
}

/// What an analyzer made of a part: the document its row carries and, when that document is a
/// part's analysis, its findings.
#[derive(Debug, Clone, PartialEq)]
pub struct Analyzed {
    /// The row's `analysis`.
    pub document: Value,
    /// The row's `findings`.
    pub findings: Option<Findings>,
}

impl Analyzed {
    /// The row content of the analysis of the part at `path`: the document serialised, and its
    /// findings.
    pub fn analysis(path: &Path, analysis: &Analysis) -> Result<Analyzed, RowError> {
        let document = serde_json::to_value(analysis).map_err(|e| {
            RowError::new(
                "serialize",
                format!("{}: analysis could not be serialised: {e}", path.display()),
            )
        })?;
        Ok(Analyzed {
            document,
            findings: Some(Findings::of(analysis)),
        })
    }

    /// A document that is not a part's analysis (a sweep's cells, a test's stand-in): no
    /// findings.
    pub fn document(document: Value) -> Analyzed {
        Analyzed {
            document,
            findings: None,
        }
    }
}

/// SHA-256 of the file at `path`, hex; None when it cannot be read.
pub fn content_hash(path: &Path) -> Option<String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).ok()?;
    Some(
        Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
    )
}

/// The key a part is matched by on resume: its canonical path when it exists (so `in/a.obj`
/// and `/abs/in/a.obj` are one part), else the path as written.
pub(crate) fn canonical_key(path: &str) -> String {
    std::fs::canonicalize(path).map_or_else(|_| path.to_string(), |p| p.display().to_string())
}

impl Row {
    /// The row as one JSON line, with its newline.
    pub fn to_line(&self) -> Vec<u8> {
        // A row holds only strings, numbers and JSON values, so serialisation cannot fail; the
        // fallback keeps the line a valid row anyway.
        let mut line = serde_json::to_vec(self).unwrap_or_else(|e| {
            format!(
                "{{\"path\":{},\"status\":\"error\",\"seconds\":0,\"error\":{{\"kind\":\"serialize\",\"message\":{}}}}}",
                Value::String(self.path.clone()),
                Value::String(e.to_string())
            )
            .into_bytes()
        });
        line.push(b'\n');
        line
    }
}

/// The key a part is known by in rows (and matched by on resume and merge).
pub(crate) fn path_key(path: &Path) -> String {
    path.display().to_string()
}

/// Where a run's rows go, in input order.
pub trait RowSink {
    /// Takes the next row. An error stops the run.
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError>;

    /// Before the run's first row: the rows of an earlier run that are kept (resume), in
    /// their order; the sink holds exactly these before the new rows. The default writes them.
    fn keep(&mut self, rows: &[Row]) -> Result<(), BatchError> {
        rows.iter().try_for_each(|r| self.write_row(r))
    }

    /// After the run's last row: rows arrive as they finish, and the run ends by putting them in
    /// order. `order[k]` is the position, among every row the sink holds (the kept ones first),
    /// of the row that belongs k-th. The default leaves the rows as they arrived.
    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        let _ = order;
        Ok(())
    }
}

impl RowSink for Vec<Row> {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        self.push(row.clone());
        Ok(())
    }

    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        let mut rows: Vec<Option<Row>> = std::mem::take(self).into_iter().map(Some).collect();
        *self = order
            .iter()
            .filter_map(|&w| rows.get_mut(w)?.take())
            .collect();
        Ok(())
    }
}

/// Rewrites the lines of `path` after its first `header` lines in `order` (`order[k]`: the
/// index of the line that belongs k-th): written beside it, synced and renamed over it, so that
/// a crash leaves the old file or the new one. Only line offsets are held in memory; each line
/// is copied from the old file. Returns the new file, opened for appending.
pub(super) fn reorder_lines(path: &Path, header: usize, order: &[usize]) -> io::Result<File> {
    use std::io::{BufRead, Seek, SeekFrom};
    let mut spans = Vec::with_capacity(order.len() + header);
    let mut offset = 0u64;
    let mut reader = BufReader::new(File::open(path)?);
    let mut line = Vec::new();
    loop {
        line.clear();
        let n = reader.read_until(b'\n', &mut line)? as u64;
        if n == 0 {
            break;
        }
        spans.push((offset, n));
        offset += n;
    }
    if spans.len() != header + order.len() || order.iter().any(|&w| w >= order.len()) {
        return Err(io::Error::other(format!(
            "{}: {} lines where the run wrote {}",
            path.display(),
            spans.len(),
            header + order.len()
        )));
    }
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".reorder");
    let tmp = PathBuf::from(tmp_name);
    let written = (|| {
        let mut src = File::open(path)?;
        let mut out = BufWriter::new(File::create(&tmp)?);
        let mut buf = Vec::new();
        for &(start, len) in spans[..header]
            .iter()
            .chain(order.iter().map(|&w| &spans[header + w]))
        {
            buf.resize(len as usize, 0);
            src.seek(SeekFrom::Start(start))?;
            src.read_exact(&mut buf)?;
            out.write_all(&buf)?;
        }
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    OpenOptions::new().append(true).open(path)
}

/// Whether `order` leaves every row where it is.
pub(super) fn in_place(order: &[usize]) -> bool {
    order.iter().enumerate().all(|(k, &w)| k == w)
}

/// Writes to both.
impl<A: RowSink, B: RowSink> RowSink for (A, B) {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        self.0.write_row(row)?;
        self.1.write_row(row)
    }
    fn keep(&mut self, rows: &[Row]) -> Result<(), BatchError> {
        self.0.keep(rows)?;
        self.1.keep(rows)
    }
    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        self.0.finish(order)?;
        self.1.finish(order)
    }
}

/// Writes when present.
impl<S: RowSink> RowSink for Option<S> {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        match self {
            Some(s) => s.write_row(row),
            None => Ok(()),
        }
    }
    fn keep(&mut self, rows: &[Row]) -> Result<(), BatchError> {
        match self {
            Some(s) => s.keep(rows),
            None => Ok(()),
        }
    }
    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        match self {
            Some(s) => s.finish(order),
            None => Ok(()),
        }
    }
}

impl<S: RowSink + ?Sized> RowSink for &mut S {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        (**self).write_row(row)
    }
    fn keep(&mut self, rows: &[Row]) -> Result<(), BatchError> {
        (**self).keep(rows)
    }
}

/// How [`JsonlWriter::open`] treats an existing file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenMode {
    /// Create the file; refuse ([`BatchError::OutputExists`]) if it exists and is not empty.
    New,
    /// Create or truncate the file.
    Overwrite,
    /// Keep the complete rows of an existing file, drop a partial last line, append after them.
    Resume,
}

/// The rows of a results file.
#[derive(Debug, Clone, Default)]
pub struct RowsRead {
    /// Every complete row, in file order.
    pub rows: Vec<Row>,
    /// Bytes of a partial last line (no newline) that were dropped; 0 if none.
    pub partial_bytes: usize,
    /// Length of the file up to the end of its last complete line.
    pub complete_len: u64,
}

/// Reads a results file: every complete line must be a [`Row`] (blank lines are skipped); a
/// partial last line — what a killed writer leaves — is dropped and reported in
/// [`RowsRead::partial_bytes`].
pub fn read_rows(path: &Path) -> Result<RowsRead, BatchError> {
    let mut data = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut data))
        .map_err(|cause| BatchError::ReadResults {
            path: path.to_path_buf(),
            cause,
        })?;
    let complete_len = data.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut rows = Vec::new();
    for (i, line) in data[..complete_len].split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let row = serde_json::from_slice(line).map_err(|cause| BatchError::CorruptResults {
            path: path.to_path_buf(),
            line: i + 1,
            cause,
        })?;
        rows.push(row);
    }
    Ok(RowsRead {
        rows,
        partial_bytes: data.len() - complete_len,
        complete_len: complete_len as u64,
    })
}

/// The JSONL results file. Each row is written as one line and flushed, so the file always ends
/// with a complete row except while a write is in progress.
///
/// One writer at a time: opening takes an exclusive lock on `<file>.lock` (an OS advisory lock,
/// released when the writer is dropped or the process dies, so a stale lock file is harmless)
/// and a second writer is refused ([`BatchError::OutputLocked`]). The lock is on a file of its
/// own so that the results file can be replaced atomically while it is held ([`RowSink::keep`]).
#[derive(Debug)]
pub struct JsonlWriter {
    path: PathBuf,
    out: BufWriter<File>,
    /// Rows the file held when opened (resume): `keep` rewrites it only if it keeps fewer.
    held: usize,
    _lock: File,
}

/// The lock file of results file `path`.
fn lock_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

/// The exclusive lock of a results file, held while a writer that is not a [`JsonlWriter`] (the
/// Python package's Ray batch) writes it: the same lock, so that it and the CLI exclude each
/// other. Released when dropped or when the process dies.
#[derive(Debug)]
pub struct OutputLock {
    _file: File,
}

impl OutputLock {
    /// Takes the lock of results file `path`; [`BatchError::OutputLocked`] while another writer
    /// holds it.
    pub fn take(path: &Path) -> Result<OutputLock, BatchError> {
        lock(path).map(|file| OutputLock { _file: file })
    }
}

/// Takes the exclusive lock of results file `path`.
fn lock(path: &Path) -> Result<File, BatchError> {
    let lock_file = lock_path(path);
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_file)
        .map_err(|cause| BatchError::Output {
            path: lock_file.clone(),
            cause,
        })?;
    // fs4 rather than std's `File::try_lock`, which is newer than the crate's MSRV.
    match fs4::fs_std::FileExt::try_lock_exclusive(&file) {
        Ok(true) => Ok(file),
        Ok(false) => Err(BatchError::OutputLocked {
            path: path.to_path_buf(),
        }),
        Err(cause) => Err(BatchError::Output {
            path: lock_file,
            cause,
        }),
    }
}

impl JsonlWriter {
    /// Opens `path` for writing rows.
    ///
    /// Returns the writer and, for [`OpenMode::Resume`], what the file already held (the rows to
    /// pass as [`super::BatchOptions::already_done`]); a partial last line is truncated away so
    /// the next row starts on its own line. For the other modes the [`RowsRead`] is empty.
    pub fn open(path: &Path, mode: OpenMode) -> Result<(JsonlWriter, RowsRead), BatchError> {
        let output_err = |cause| BatchError::Output {
            path: path.to_path_buf(),
            cause,
        };
        let lock = lock(path)?;
        let mut previous = RowsRead::default();
        let file = match mode {
            OpenMode::New => {
                if std::fs::metadata(path).is_ok_and(|m| m.len() > 0) {
                    return Err(BatchError::OutputExists {
                        path: path.to_path_buf(),
                    });
                }
                File::create(path).map_err(output_err)?
            }
            OpenMode::Overwrite => File::create(path).map_err(output_err)?,
            OpenMode::Resume => {
                if path.exists() {
                    previous = read_rows(path)?;
                }
                let file = OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(path)
                    .map_err(output_err)?;
                if previous.partial_bytes > 0 {
                    file.set_len(previous.complete_len).map_err(output_err)?;
                }
                file
            }
        };
        Ok((
            JsonlWriter {
                path: path.to_path_buf(),
                out: BufWriter::new(file),
                held: previous.rows.len(),
                _lock: lock,
            },
            previous,
        ))
    }

    /// The file written to.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl RowSink for JsonlWriter {
    fn write_row(&mut self, row: &Row) -> Result<(), BatchError> {
        self.out
            .write_all(&row.to_line())
            .and_then(|()| self.out.flush())
            .map_err(|cause| BatchError::Write {
                path: self.path.clone(),
                cause,
            })
    }

    /// The file already holds the rows it was opened with; when some are not kept, it is
    /// replaced by the kept ones: written beside it, synced, renamed over it (atomic), so that a
    /// crash leaves the old file or the new one, never a mix.
    fn keep(&mut self, rows: &[Row]) -> Result<(), BatchError> {
        if rows.len() == self.held {
            return Ok(());
        }
        let write_err = |cause| BatchError::Write {
            path: self.path.clone(),
            cause,
        };
        let mut tmp_name = self.path.as_os_str().to_owned();
        tmp_name.push(".rewrite");
        let tmp = PathBuf::from(tmp_name);
        {
            let mut out = BufWriter::new(File::create(&tmp).map_err(write_err)?);
            for r in rows {
                out.write_all(&r.to_line()).map_err(write_err)?;
            }
            let file = out.into_inner().map_err(|e| write_err(e.into_error()))?;
            file.sync_all().map_err(write_err)?;
        }
        std::fs::rename(&tmp, &self.path).map_err(write_err)?;
        let file = OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(write_err)?;
        self.out = BufWriter::new(file);
        self.held = rows.len();
        Ok(())
    }

    /// Puts the file's rows in `order`: rewritten beside it, synced and renamed over it (only the
    /// lines' offsets are held in memory; nothing is rewritten when they are already in order).
    fn finish(&mut self, order: &[usize]) -> Result<(), BatchError> {
        if in_place(order) {
            return Ok(());
        }
        let write_err = |cause| BatchError::Write {
            path: self.path.clone(),
            cause,
        };
        self.out.flush().map_err(write_err)?;
        let file = reorder_lines(&self.path, 0, order).map_err(write_err)?;
        self.out = BufWriter::new(file);
        Ok(())
    }
}
