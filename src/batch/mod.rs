//! Batch classification of part libraries: every mesh under some folders, analysed in parallel, one
//! result row per part, and a summary of the whole library.
//!
//! # Concept
//!
//! [`run_batch`] finds the parts ([`discover`]), optionally keeps one shard of them ([`Shard`]),
//! skips those an earlier run already finished ([`BatchOptions::already_done`]), analyses the rest
//! on a dedicated rayon pool and hands each result as a [`Row`] to a [`RowSink`] (usually a
//! [`JsonlWriter`], optionally with a [`CsvWriter`] beside it). It returns a [`BatchSummary`] of
//! every row, old and new.
//!
//! **Nothing is lost.** A part that cannot be read or is not a valid solid is an `error` row, a
//! panic inside one part is caught and becomes a `panic` row (the default panic hook still prints
//! the message on stderr: the process-wide hook is the application's, not this library's), and a
//! part that exceeds
//! [`BatchOptions::timeout_per_part`] becomes a `timeout` row. Only run-level failures (an
//! unreadable input folder, an unwritable output, a bad shard specification) are a
//! [`BatchError`]. Each row is written and flushed as soon as its part finishes, so a killed run
//! keeps every part finished before the kill (all but the rows being written at that moment), and
//! [`JsonlWriter::open`] with [`OpenMode::Resume`] continues it.
//! What cannot be turned into a row is a failure that kills the process itself — a stack overflow
//! (parts run with a 64 MiB stack to make it unlikely) or running out of memory; the rows before it
//! are kept, and a resumed run will meet the same part again.
//!
//! # Determinism
//!
//! Discovery sorts the parts by their path string, and shards are taken from that sorted list.
//! Workers claim parts in that order and hand each row to the sink as it finishes; when the last
//! one is in, the sink puts every row, the kept ones included, **in input order**
//! ([`RowSink::finish`]: the JSONL and CSV files are rewritten beside themselves and renamed into
//! place, which needs only the lines' offsets in memory). Each part is analysed
//! by one thread with no shared state, so the rows of a run with `--jobs 1` and with `--jobs 8` are
//! identical except for the `seconds` timing field. A run resumed after an interruption, and the
//! [merge](MergedRows) of all shards of a run, both equal the uninterrupted unsharded run (again
//! up to `seconds`), because all three list the same rows sorted by path.
//!
//! # Time limits
//!
//! [`BatchOptions::timeout_per_part`] is a **cooperative deadline** ([`crate::deadline`]): the
//! analyzer receives it, and the default analyzer ([`crate::analysis::analyze_until`]) checks it
//! after every stage, gives the plan search at most the time left as its budget and looks at it
//! before every Monte Carlo draw. A part that reaches it stops computing and becomes a `timeout`
//! row whose `error.stage` names the stage that was running (`"stage": "plan"`, …), so a timed-out
//! part frees its core at once. A part that does not stop by itself — a step without checkpoints
//! (parsing one huge file, one hull: [`crate::deadline`] lists the checkpoints), or an analyzer
//! that ignores the deadline — is
//! caught by a watchdog: the part runs on its own thread, the pool worker waits for it until the
//! limit plus [`DEADLINE_GRACE`], then writes a `timeout` row without a stage and **abandons** the
//! thread, which keeps running detached until its analysis ends (its result is then dropped), so
//! for a while more than `jobs` threads may be busy. An analysis that finishes after the limit
//! but within the grace without meeting a checkpoint past it is an `ok` row. Without a time limit
//! parts run directly on the pool's threads. The limit covers everything the part's thread does,
//! the panic hook included: with `RUST_BACKTRACE=1` a panicking part spends time printing its
//! backtrace, and a limit shorter than that turns its `panic` row into `timeout`.
//!
//! # Analysis options
//!
//! Every part is analysed with [`BatchOptions::analyze`], by default
//! [`AnalyzeOptions::default`] — the options of `sensorless analyze`, so a row's `analysis` is the
//! part's `analyze --json` document, with the plan search's default budget of
//! [`crate::plan::DEFAULT_PLAN_BUDGET_WORK`] state transitions (besides 100 000 beliefs and a 60 s
//! safety net, [`crate::plan::PlanOptions`]), the same as every command's; margins use [`crate::analysis::ANALYZE_MONTE_CARLO_DRAWS`]
//! Monte Carlo draws. The exact search dominates a library run and its cost grows exponentially
//! with the number of states; the work limit is reproducible on any machine and at any load (a
//! wall-time limit is not), and a part whose shortest plan is beyond it still gets a verified
//! plan from merging pairs of states (`shortest: false`, with a lower bound on the shortest
//! cost) when one exists. `--plan-budget-work` / `--plan-budget-beliefs` /
//! `--plan-budget-seconds` change the limits (an exhausted budget is never a proof of
//! `not_orientable`).
//!
//! # File formats
//!
//! **JSONL results** (`-o results.jsonl`): one JSON object per line, in input order once the run
//! has ended (while it runs, and after a kill, in the order the parts finished), each line written
//! whole and flushed:
//!
//! ```text
//! {"path":"parts/a.stl","status":"ok","seconds":0.012,"analysis":{…the analyze document…},"findings":{…}}
//! {"path":"parts/b.stl","status":"error","seconds":0.001,"error":{"kind":"truncated","message":"…"}}
//! {"path":"parts/c.stl","status":"timeout","seconds":5.0,"error":{"kind":"timeout","message":"…"}}
//! {"path":"parts/d.stl","status":"panic","seconds":0.003,"error":{"kind":"panic","message":"…"}}
//! ```
//!
//! `analysis` is the `analyze --json` document (schema in `docs/schema.md`; object keys sorted);
//! `findings` are the verdicts and numbers of it that the batch counts ([`Findings`], taken from
//! the typed analysis; the summary, the CSV and the library report read only them, never the
//! document); `error.kind` is [`crate::part::PartError::kind`] for rejected parts. A last line
//! without its newline is the trace of a killed run: readers drop it (and resume truncates it
//! away).
//!
//! **CSV** (`--csv parts.csv`): a header and one line per part, in the same order, with the columns
//! of [`CSV_COLUMNS`]. Values a row's findings do not have are empty cells; fields are quoted as
//! RFC 4180 says when they contain a comma, quote or line break.
//!
//! **Summary**: [`BatchSummary`] of the rows' findings, printed by its `Display` or serialised as
//! JSON.

mod csv;
mod discover;
mod findings;
mod merge;
mod row;
mod runner;
mod summary;

use std::collections::{HashMap, HashSet};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use thiserror::Error;

use crate::analysis::{analyze_until, AnalyzeOptions};
use crate::deadline::Deadline;
use crate::part::{Part, PartOptions};

pub(crate) use csv::quote as csv_quote;
pub use csv::{CsvWriter, CSV_COLUMNS};
pub use discover::{discover, is_mesh_path, MESH_EXTENSIONS};
pub use findings::{
    AccuracyFindings, Findings, LemmaFindings, NearbyFindings, PartialFindings, PlanFindings,
    PushToppleCounts, SimulationFindings, StabilityFindings,
};
pub use merge::MergedRows;
pub use row::{
    content_hash, read_rows, Analyzed, JsonlWriter, OpenMode, OutputLock, Row, RowError, RowSink,
    RowsRead, Status,
};
pub use runner::DEADLINE_GRACE;
pub use summary::{
    AccuracyCount, BatchSummary, Count, PartialCounts, PlanCounts, Quantiles, ResumeCounts,
    StatusCounts, Timing, Verdicts,
};

/// The layout of a row, part of every row's options fingerprint: a resumed run does not keep rows
/// of another layout (they are refused, or analysed again with `--recompute`). 2: rows carry
/// their [`Findings`].
pub const ROW_LAYOUT: u32 = 2;

/// A function that analyses one part into its JSON document within a deadline. An analyzer that
/// stops at the deadline returns a [`RowError`] of kind `timeout` (with its `stage`), which
/// becomes a `timeout` row. [`default_analyzer`] is `sensorless analyze`; tests and other tools
/// pass their own (e.g. to inject a panic).
pub type Analyzer =
    Arc<dyn Fn(&Path, &PartOptions, &Deadline) -> Result<Analyzed, RowError> + Send + Sync>;

/// The analyzer of `sensorless analyze`: [`analyzer`] with [`AnalyzeOptions::default`].
pub fn default_analyzer() -> Analyzer {
    analyzer(AnalyzeOptions::default())
}

/// [`Part::load_until`] and [`analyze_until`] with `options` and the row's deadline: the
/// analysis serialised, with its findings.
pub fn analyzer(options: AnalyzeOptions) -> Analyzer {
    Arc::new(move |path, part_options, deadline| {
        let part =
            Part::load_until(path, part_options, deadline).map_err(|e| RowError::part(path, e))?;
        let analysis = analyze_until(&part, &options, deadline)
            .map_err(|i| RowError::timeout(path, i.stage))?;
        Analyzed::analysis(path, &analysis)
    })
}

/// A run-level failure. Per-part failures are never errors: they are rows.
///
/// Every message names the file and includes its cause, so the causes are not also exposed as
/// `source` (a reporter walking the chain would print them twice).
#[derive(Debug, Error)]
pub enum BatchError {
    /// An input folder or file given to the run does not exist or a folder cannot be listed.
    /// Fix: check the path and its permissions.
    #[error("cannot read input {path}: {cause}")]
    Input {
        /// The folder or file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// `--shard` is not `K/N` with `0 ≤ K < N`.
    #[error("bad shard {spec:?}: {reason} (expected K/N with 0 <= K < N, K 0-based)")]
    BadShard {
        /// What was given.
        spec: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The output exists and is not empty, and neither resuming nor overwriting was asked for.
    /// Fix: pass `--resume` to continue that run or `--overwrite` to replace it.
    #[error("{path} already exists and is not empty (resume or overwrite it)")]
    OutputExists {
        /// The output file.
        path: PathBuf,
    },
    /// Another batch is writing this output (it holds `<output>.lock`). Fix: wait for it, or
    /// write elsewhere.
    #[error("{path} is being written by another batch (it holds {path}.lock); wait for it to finish or write to another file")]
    OutputLocked {
        /// The output file.
        path: PathBuf,
    },
    /// Resuming with other options (or another version) than the rows were computed with.
    /// Fix: resume with the same options, or pass `--recompute` to analyse those parts again.
    #[error("{rows} rows of the output were computed with other options or another version (e.g. {example}); resume with the same options, or pass --recompute to analyse those parts again")]
    OptionsChanged {
        /// How many rows.
        rows: usize,
        /// One of their parts.
        example: String,
    },
    /// An output file cannot be created, opened or truncated.
    #[error("cannot open output {path}: {cause}")]
    Output {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// Writing a row failed (disk full, closed pipe, …). Rows before it are in the file.
    #[error("cannot write to {path}: {cause}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// An existing results file (to resume or merge) cannot be read.
    #[error("cannot read results {path}: {cause}")]
    ReadResults {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// A complete line of a results file is not a row: the file was edited or is not a results
    /// file. (A partial *last* line is not an error: it is dropped.)
    #[error("{path}: line {line} is not a result row: {cause}")]
    CorruptResults {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The parse error.
        cause: serde_json::Error,
    },
    /// Invalid options (zero time limit, invalid tolerances).
    #[error("invalid batch options: {0}")]
    Options(String),
    /// The worker pool could not be started.
    #[error("cannot start the worker pool: {0}")]
    ThreadPool(rayon::ThreadPoolBuildError),
}

/// One shard of a sorted part list: the parts at positions `index`, `index + count`,
/// `index + 2·count`, … (0-based), for job arrays. Shards `0/N` … `(N-1)/N` partition the list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count` (0-based: `index < count`).
    pub fn new(index: usize, count: usize) -> Result<Shard, BatchError> {
        let spec = format!("{index}/{count}");
        if count == 0 {
            return Err(BatchError::BadShard {
                spec,
                reason: "N must be at least 1",
            });
        }
        if index >= count {
            return Err(BatchError::BadShard {
                spec,
                reason: "K must be less than N",
            });
        }
        Ok(Shard { index, count })
    }

    /// The 0-based shard index `K`.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The number of shards `N`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Keeps the items of this shard, in order.
    pub fn select<T>(&self, items: Vec<T>) -> Vec<T> {
        items
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % self.count == self.index)
            .map(|(_, t)| t)
            .collect()
    }
}

impl FromStr for Shard {
    type Err = BatchError;

    /// Parses `K/N`, e.g. `0/4` … `3/4`.
    fn from_str(s: &str) -> Result<Shard, BatchError> {
        let bad = |reason| BatchError::BadShard {
            spec: s.to_string(),
            reason,
        };
        let (k, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let k = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let n = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        Shard::new(k, n).map_err(|_| {
            bad(if n == 0 {
                "N must be at least 1"
            } else {
                "K must be less than N"
            })
        })
    }
}

/// How a batch runs. Built with [`BatchOptions::new`] and the setters; each default is stated
/// beside its field.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// Options applied to every part (default: [`PartOptions::default`]).
    pub part: PartOptions,
    /// Worker threads (default `None`: [`std::thread::available_parallelism`]).
    pub jobs: Option<NonZeroUsize>,
    /// Keep only one shard of the sorted parts (default `None`: all parts).
    pub shard: Option<Shard>,
    /// Wall-clock limit per part (default `None`: no limit): a cooperative deadline, see the
    /// module doc.
    pub timeout_per_part: Option<Duration>,
    /// How every part is analysed (default: [`AnalyzeOptions::default`], as `sensorless
    /// analyze`; see the module doc).
    pub analyze: AnalyzeOptions,
    /// Draw a progress bar on stderr (default `false`; the CLI turns it on when stderr is a
    /// terminal).
    pub progress: bool,
    /// Rows already in the output (from [`JsonlWriter::open`] with [`OpenMode::Resume`]): their
    /// parts are skipped and the rows count in the summary (default: none). They are matched to
    /// the input by canonical path and kept only when their part's file is unchanged (content
    /// hash) and their options fingerprint is this run's ([`BatchOptions::fingerprint`]).
    pub already_done: Vec<Row>,
    /// Analyse again the parts whose earlier rows were computed with other options, instead of
    /// refusing to resume ([`BatchError::OptionsChanged`]) (default `false`).
    pub recompute: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        let analyze = AnalyzeOptions::default();
        BatchOptions {
            part: PartOptions::default(),
            jobs: None,
            shard: None,
            timeout_per_part: None,
            analyze,
            progress: false,
            already_done: Vec::new(),
            recompute: false,
        }
    }
}

impl BatchOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the part options.
    pub fn part(mut self, part: PartOptions) -> Self {
        self.part = part;
        self
    }
    /// Sets the number of worker threads.
    pub fn jobs(mut self, jobs: NonZeroUsize) -> Self {
        self.jobs = Some(jobs);
        self
    }
    /// Keeps one shard.
    pub fn shard(mut self, shard: Shard) -> Self {
        self.shard = Some(shard);
        self
    }
    /// Sets the per-part time limit.
    pub fn timeout_per_part(mut self, limit: Duration) -> Self {
        self.timeout_per_part = Some(limit);
        self
    }
    /// Sets the analysis options.
    pub fn analyze(mut self, options: AnalyzeOptions) -> Self {
        self.analyze = options;
        self
    }
    /// Turns the progress bar on or off.
    pub fn progress(mut self, on: bool) -> Self {
        self.progress = on;
        self
    }
    /// Sets the rows already done.
    pub fn already_done(mut self, rows: Vec<Row>) -> Self {
        self.already_done = rows;
        self
    }
    /// Analyse again, instead of refusing, the parts whose rows have other options.
    pub fn recompute(mut self, on: bool) -> Self {
        self.recompute = on;
        self
    }

    /// The fingerprint of everything that decides a row's content: the tool version, the rows'
    /// layout ([`ROW_LAYOUT`]), the analysis and part options and the time limit (not the
    /// threads, shard or progress bar). SHA-256 of their debug form, 16 hex digits.
    pub fn fingerprint(&self) -> String {
        use sha2::{Digest, Sha256};
        let text = format!(
            "{} rows {} {:?} {:?} {:?}",
            env!("CARGO_PKG_VERSION"),
            ROW_LAYOUT,
            self.analyze,
            self.part,
            self.timeout_per_part
        );
        Sha256::digest(text.as_bytes())
            .iter()
            .take(8)
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// Checks the options once, before any part runs.
    pub fn validate(&self) -> Result<(), BatchError> {
        if self.timeout_per_part.is_some_and(|t| t.is_zero()) {
            return Err(BatchError::Options(
                "the time limit per part must be positive".to_string(),
            ));
        }
        self.analyze
            .plan
            .validate()
            .map_err(|e| BatchError::Options(e.to_string()))?;
        self.part.tolerances.validate().map_err(BatchError::Options)
    }

    /// The number of worker threads this run uses.
    pub fn effective_jobs(&self) -> usize {
        self.jobs
            .or_else(|| std::thread::available_parallelism().ok())
            .map_or(1, NonZeroUsize::get)
    }
}

/// Runs a batch with [`analyzer`] of [`BatchOptions::analyze`]: discovers the parts under
/// `inputs`, analyses those not already done, writes each row to `sink` as it finishes and at
/// the end has the sink put them all in input order ([`RowSink::finish`]).
///
/// Arguments: folders (searched recursively) or files (taken as given); options; the sink.
/// Returns the summary of every row (already done and new), or the first run-level failure —
/// rows written before it stay in the sink.
///
/// Complexity: one analysis per part, `jobs` at a time; memory holds the rows in flight (one per
/// worker), each row's input position and the summary's numbers, not the analyses; the final
/// reordering copies the output file once.
///
/// # Example
///
/// ```
/// use sensorless::batch::{run_batch, BatchOptions, Row, Status};
/// use std::num::NonZeroUsize;
///
/// let dir = std::env::temp_dir().join(format!("sensorless-batch-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// std::fs::write(
///     dir.join("tetra.off"),
///     "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
/// )
/// .unwrap();
/// std::fs::write(dir.join("broken.stl"), "solid x\nfacet").unwrap();
///
/// let mut rows: Vec<Row> = Vec::new();
/// let options = BatchOptions::new().jobs(NonZeroUsize::new(2).unwrap());
/// let summary = run_batch(&[dir.clone()], &options, &mut rows).unwrap();
/// assert_eq!(summary.parts, 2);
/// // Sorted by path: broken.stl first.
/// assert_eq!(rows[0].status, Status::Error);
/// assert_eq!(rows[1].status, Status::Ok);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn run_batch(
    inputs: &[PathBuf],
    options: &BatchOptions,
    sink: &mut dyn RowSink,
) -> Result<BatchSummary, BatchError> {
    run_batch_with(inputs, options, sink, analyzer(options.analyze.clone()))
}

/// [`run_batch`] with another analyzer.
pub fn run_batch_with(
    inputs: &[PathBuf],
    options: &BatchOptions,
    sink: &mut dyn RowSink,
    analyzer: Analyzer,
) -> Result<BatchSummary, BatchError> {
    options.validate()?;
    let started = Instant::now();
    let fingerprint = options.fingerprint();
    let Pending {
        kept,
        todo,
        resume,
        positions,
    } = pending(inputs, options)?;
    sink.keep(&kept)?;

    let mut summary = summary::Accumulator::default();
    for r in &kept {
        summary.add(r);
    }
    let skipped = kept.len();

    let bar = progress_bar(options.progress, todo.len());
    let jobs = options.effective_jobs();
    // The input position of each row in the sink, in the order they were written: the kept
    // rows, then the new ones as they finish.
    let mut written: Vec<usize> = positions[..kept.len()].to_vec();
    runner::run_as_finished(
        &todo,
        &options.part,
        &analyzer,
        jobs,
        options.timeout_per_part,
        |i, mut row| {
            row.content = row::content_hash(Path::new(&row.path));
            row.options = Some(fingerprint.clone());
            sink.write_row(&row)?;
            written.push(positions[kept.len() + i]);
            summary.add(&row);
            bar.inc(1);
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    // Every row in input order, as if the parts had finished in turn.
    let mut order: Vec<usize> = (0..written.len()).collect();
    order.sort_by_key(|&w| written[w]);
    sink.finish(&order)?;
    let mut summary = summary.finish(skipped, Some((todo.len(), started.elapsed().as_secs_f64())));
    summary.resume = resume;
    Ok(summary)
}

/// The work of a batch before any part is analysed ([`pending`]).
#[derive(Debug, Clone)]
pub struct Pending {
    /// The rows of an earlier run (`options.already_done`) that are kept, in their order.
    pub kept: Vec<Row>,
    /// The parts still to analyse, in row order (their `path` fields are these paths as given).
    pub todo: Vec<PathBuf>,
    /// What the resume dropped (None without earlier rows).
    pub resume: Option<ResumeCounts>,
    /// The position in the input (after the shard) of each part of `kept`, then of `todo`:
    /// the order [`run_batch`] leaves the rows in.
    pub positions: Vec<usize>,
}

/// The parts under `inputs` (after the shard) that a batch with `options` analyses, and the
/// earlier rows it keeps, by [`run_batch`]'s resume rule (the canonical path, the file's content
/// hash and the options' fingerprint). For drivers that schedule the parts elsewhere (the Python
/// package's Ray batch) and write the rows themselves: a row is [`run_batch`]'s on the part's path
/// alone.
///
/// Errors: as [`run_batch`] before its first part (an input that does not exist, rows computed
/// with other options without `recompute`).
pub fn pending(inputs: &[PathBuf], options: &BatchOptions) -> Result<Pending, BatchError> {
    let mut parts = discover(inputs)?;
    if let Some(shard) = options.shard {
        parts = shard.select(parts);
    }
    let fingerprint = options.fingerprint();
    // Each part's resume key, once.
    let keys: Vec<String> = parts
        .iter()
        .map(|p| row::canonical_key(&row::path_key(p)))
        .collect();
    let (kept, done, resume) = resumable(&parts, &keys, options, &fingerprint)?;
    let position: HashMap<&str, usize> = keys
        .iter()
        .enumerate()
        .map(|(i, k)| (k.as_str(), i))
        .collect();
    let mut positions: Vec<usize> = kept
        .iter()
        .map(|r| position[row::canonical_key(&r.path).as_str()])
        .collect();
    let mut todo = Vec::new();
    for (i, (p, k)) in parts.into_iter().zip(&keys).enumerate() {
        if !done.contains(k) {
            todo.push(p);
            positions.push(i);
        }
    }
    Ok(Pending {
        kept,
        todo,
        resume,
        positions,
    })
}

/// What [`resumable`] returns: the kept rows, their parts' keys, the counts.
type Resumed = (Vec<Row>, HashSet<String>, Option<ResumeCounts>);

/// The rows of an earlier run this run keeps, in their order, the keys of their parts, and what
/// was dropped: rows of parts not in this run's input, second rows of one part, rows whose part
/// file changed (their parts are analysed again) and rows computed with other options (an error
/// unless `options.recompute`, then analysed again). `keys[i]` is `parts[i]`'s resume key. No
/// counts when there were no earlier rows.
fn resumable(
    parts: &[PathBuf],
    keys: &[String],
    options: &BatchOptions,
    fingerprint: &str,
) -> Result<Resumed, BatchError> {
    if options.already_done.is_empty() {
        return Ok((Vec::new(), HashSet::new(), None));
    }
    let inputs: HashMap<&str, &PathBuf> = keys.iter().map(String::as_str).zip(parts).collect();
    let mut seen = HashSet::new();
    let mut done = HashSet::new();
    let mut counts = ResumeCounts::default();
    let mut other_options: Vec<&str> = Vec::new();
    let mut kept = Vec::new();
    for r in &options.already_done {
        let key = row::canonical_key(&r.path);
        let Some(part) = inputs.get(key.as_str()) else {
            counts.not_in_input += 1;
            continue;
        };
        if !seen.insert(key.clone()) {
            counts.duplicates += 1;
            continue;
        }
        if r.options.as_deref() != Some(fingerprint) {
            other_options.push(&r.path);
            continue;
        }
        if r.content.is_none() || r.content != row::content_hash(part) {
            counts.changed += 1;
            continue;
        }
        kept.push(r.clone());
        done.insert(key);
    }
    if let Some(example) = other_options.first() {
        if !options.recompute {
            return Err(BatchError::OptionsChanged {
                rows: other_options.len(),
                example: example.to_string(),
            });
        }
    }
    counts.recomputed = other_options.len();
    counts.kept = kept.len();
    Ok((kept, done, Some(counts)))
}

fn progress_bar(on: bool, len: usize) -> ProgressBar {
    if !on {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    // The template is a constant: a bad one is a programming error caught by any run with a bar.
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} parts  {elapsed_precise}  eta {eta}")
    {
        bar.set_style(style);
    }
    bar
}
