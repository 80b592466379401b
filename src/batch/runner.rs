//! Running parts: one part guarded against panics and overruns, and many on a pool with their rows
//! released as they finish (the sink puts them in input order at the end, [`super::RowSink::finish`]),
//! so that a killed run leaves every finished row behind but those being written.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use super::row::{path_key, Analyzed, Row, RowError, Status};
use super::{Analyzer, BatchError};
use crate::deadline::Deadline;
use crate::part::PartOptions;

/// Stack of the threads that analyse parts. A stack overflow aborts the whole process (it cannot
/// be caught like a panic), so parts get far more than the 2 MiB default; the memory is only
/// reserved, not used, until a deep recursion needs it.
const PART_STACK_BYTES: usize = 64 << 20;

/// How long past its limit the watchdog waits for a part to stop at a checkpoint before it
/// abandons the part's thread (see the module doc of [`crate::batch`]). The longest stretches
/// between checkpoints (one Monte Carlo draw, the plan search's own clock checks) are far shorter
/// on the parts measured; reading and hulling a huge mesh is not, and is what this catches.
pub const DEADLINE_GRACE: Duration = Duration::from_secs(1);

/// What one part's analysis came to, before timing is attached.
enum Outcome {
    Ok(Box<Analyzed>),
    Error(RowError),
    /// Stopped at a checkpoint: the analyzer's `timeout` error, with its stage.
    Stopped(RowError),
    /// Abandoned by the watchdog after the limit and the grace.
    Abandoned(Duration),
    Panic(String),
}

/// Runs the analyzer, turning a panic into [`Outcome::Panic`].
fn guarded(
    analyzer: &Analyzer,
    path: &Path,
    options: &PartOptions,
    deadline: &Deadline,
) -> Outcome {
    // The analyzer holds no state across calls that a panic could leave half-updated, so
    // asserting unwind safety is sound.
    match catch_unwind(AssertUnwindSafe(|| analyzer(path, options, deadline))) {
        Ok(Ok(v)) => Outcome::Ok(Box::new(v)),
        Ok(Err(e)) if e.kind == "timeout" => Outcome::Stopped(e),
        Ok(Err(e)) => Outcome::Error(e),
        Err(payload) => Outcome::Panic(panic_message(payload.as_ref())),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

/// Refuses entries that are neither files nor folders (FIFOs, sockets, devices): reading a FIFO
/// would block the worker forever. Folders and broken links are left to the reader, whose I/O
/// error names them.
fn special_file(path: &Path) -> Option<RowError> {
    let ft = std::fs::metadata(path).ok()?.file_type();
    (!ft.is_file() && !ft.is_dir()).then(|| {
        RowError::new(
            "not_a_regular_file",
            format!("{}: not a regular file", path.display()),
        )
    })
}

/// Analyses one part into its row. Never fails: every failure is a row.
pub(super) fn run_part(
    path: &Path,
    options: &PartOptions,
    analyzer: &Analyzer,
    timeout: Option<Duration>,
) -> Row {
    let start = Instant::now();
    let outcome = if let Some(e) = special_file(path) {
        Outcome::Error(e)
    } else {
        match timeout {
            None => guarded(analyzer, path, options, &Deadline::none()),
            Some(limit) => with_time_limit(path, options, analyzer, limit),
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let path = path_key(path);
    let (status, analyzed, error) = match outcome {
        Outcome::Ok(a) => (Status::Ok, Some(a), None),
        Outcome::Error(e) => (Status::Error, None, Some(e)),
        Outcome::Stopped(e) => (Status::Timeout, None, Some(e)),
        Outcome::Abandoned(limit) => (
            Status::Timeout,
            None,
            Some(RowError::new(
                "timeout",
                format!(
                    "{path}: analysis did not stop within its {} s limit and {} s grace; its \
                     thread was abandoned",
                    limit.as_secs_f64(),
                    DEADLINE_GRACE.as_secs_f64()
                ),
            )),
        ),
        Outcome::Panic(message) => (
            Status::Panic,
            None,
            Some(RowError::new(
                "panic",
                format!("{path}: analysis panicked: {message}"),
            )),
        ),
    };
    let (analysis, findings) = analyzed.map_or((None, None), |a| (Some(a.document), a.findings));
    Row {
        path,
        status,
        seconds,
        analysis,
        findings,
        error,
        // Filled in by the batch when it writes the row.
        content: None,
        options: None,
    }
}

/// Runs the part on its own thread with a deadline `limit` from now, and waits for it at most
/// `limit` + [`DEADLINE_GRACE`]. A part that stops at a checkpoint returns its `timeout` error;
/// one that does not is left running detached (it cannot be cancelled from outside); its late
/// result goes into a channel nobody reads and is dropped.
fn with_time_limit(
    path: &Path,
    options: &PartOptions,
    analyzer: &Analyzer,
    limit: Duration,
) -> Outcome {
    let deadline = Deadline::after(limit);
    let (tx, rx) = mpsc::sync_channel(1);
    let (analyzer, owned_path, options) = (analyzer.clone(), path.to_path_buf(), options.clone());
    let spawned = thread::Builder::new()
        .name("sensorless-part".to_string())
        .stack_size(PART_STACK_BYTES)
        .spawn(move || {
            // The receiver is gone after a timeout: the result is no longer wanted.
            let _ = tx.send(guarded(&analyzer, &owned_path, &options, &deadline));
        });
    if let Err(e) = spawned {
        return Outcome::Error(RowError::new(
            "thread_spawn",
            format!(
                "{}: cannot start a thread for the part: {e}",
                path.display()
            ),
        ));
    }
    match rx.recv_timeout(limit.saturating_add(DEADLINE_GRACE)) {
        Ok(outcome) => outcome,
        Err(mpsc::RecvTimeoutError::Timeout) => Outcome::Abandoned(limit),
        // `guarded` catches panics, so the sender is dropped without sending only if the thread
        // died some other way.
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            Outcome::Panic("the part's thread ended without a result".to_string())
        }
    }
}

/// Analyses `parts` on a pool of `jobs` threads and calls `emit` with each row **as it
/// finishes**, with its index in `parts`.
///
/// Workers claim parts in input order from a shared counter. If `emit` fails, workers stop
/// claiming parts, the rows in flight are discarded, and the error is returned.
pub(super) fn run_as_finished(
    parts: &[PathBuf],
    options: &PartOptions,
    analyzer: &Analyzer,
    jobs: usize,
    timeout: Option<Duration>,
    mut emit: impl FnMut(usize, Row) -> Result<(), BatchError>,
) -> Result<(), BatchError> {
    if parts.is_empty() {
        return Ok(());
    }
    let workers = jobs.clamp(1, parts.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .thread_name(|i| format!("sensorless-batch-{i}"))
        .stack_size(PART_STACK_BYTES)
        .build()
        .map_err(BatchError::ThreadPool)?;
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Row)>();
    let mut result = Ok(());
    // `in_place_scope` runs this closure on the calling thread, which becomes the writer, while
    // the spawned workers run on the pool.
    pool.in_place_scope(|scope| {
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, stop) = (&next, &stop);
            scope.spawn(move |_| {
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(path) = parts.get(i) else { break };
                    let row = run_part(path, options, analyzer, timeout);
                    if tx.send((i, row)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // Ends when every worker has dropped its sender.
        for (i, row) in rx {
            if result.is_err() {
                continue;
            }
            if let Err(e) = emit(i, row) {
                stop.store(true, Ordering::Relaxed);
                result = Err(e);
            }
        }
    });
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;
    use std::sync::Arc;

    /// Parts named by their index; the analyzer never reads them.
    fn parts(n: usize) -> Vec<PathBuf> {
        (0..n)
            .map(|i| PathBuf::from(format!("/nonexistent/{i}.obj")))
            .collect()
    }

    fn index(path: &Path) -> usize {
        path.file_stem().unwrap().to_str().unwrap().parse().unwrap()
    }

    #[test]
    fn a_slow_first_part_holds_back_no_finished_row() {
        // Part 0 finishes only after every other part's row is out: a slow part keeps no
        // finished row waiting in memory, where a kill would lose it.
        let others_out = Arc::new(AtomicUsize::new(0));
        let out = others_out.clone();
        let analyzer: Analyzer = Arc::new(move |path, _, _| {
            let i = index(path);
            if i == 0 {
                while out.load(Ordering::SeqCst) < 499 {
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
            Ok(Analyzed::document(Value::from(i)))
        });
        let parts = parts(500);
        let mut seen = Vec::new();
        run_as_finished(
            &parts,
            &PartOptions::default(),
            &analyzer,
            2,
            None,
            |i, row| {
                assert_eq!(row.analysis.and_then(|v| v.as_u64()), Some(i as u64));
                if i != 0 {
                    others_out.fetch_add(1, Ordering::SeqCst);
                }
                seen.push(i);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(seen.last(), Some(&0));
        seen.sort_unstable();
        assert_eq!(seen, (0..500).collect::<Vec<_>>());
    }

    #[test]
    fn a_failing_sink_stops_the_run() {
        let analyzer: Analyzer =
            Arc::new(|path, _, _| Ok(Analyzed::document(Value::from(index(path)))));
        let parts = parts(1000);
        let mut emitted = 0;
        let e = run_as_finished(
            &parts,
            &PartOptions::default(),
            &analyzer,
            2,
            None,
            |_, _| {
                emitted += 1;
                if emitted == 10 {
                    Err(BatchError::Options("sink full".to_string()))
                } else {
                    Ok(())
                }
            },
        )
        .unwrap_err();
        assert!(matches!(e, BatchError::Options(_)));
        assert_eq!(emitted, 10);
    }
}
