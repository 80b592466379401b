//! Running parts: one part guarded against panics and overruns, and many on a pool with their rows
//! released in input order.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Condvar, Mutex, PoisonError};
use std::thread;
use std::time::{Duration, Instant};

use serde_json::Value;

use super::row::{path_key, Row, RowError, Status};
use super::{Analyzer, BatchError};
use crate::deadline::Deadline;
use crate::part::PartOptions;

/// Stack of the threads that analyse parts. A stack overflow aborts the whole process (it cannot
/// be caught like a panic), so parts get far more than the 2 MiB default; the memory is only
/// reserved, not used, until a deep recursion needs it.
const PART_STACK_BYTES: usize = 64 << 20;

/// Rows per worker that may wait in the reorder buffer. A worker does not start part `i` until row
/// `i − window` is out, so one slow part holds back at most `window` finished rows in memory
/// instead of the whole rest of the library. It is wide enough that the other workers go on
/// through a slow part (a 2 s part against parts of 15 ms on average on the real meshes: with 32
/// per worker they stood idle behind it, and the real set took 0.5–0.8 s longer at 2 threads);
/// rows average 0.1 MB there.
const REORDER_WINDOW_PER_WORKER: usize = 256;

/// How long past its limit the watchdog waits for a part to stop at a checkpoint before it
/// abandons the part's thread (see the module doc of [`crate::batch`]). The longest stretches
/// between checkpoints (one Monte Carlo draw, the plan search's own clock checks) are far shorter
/// on the parts measured; reading and hulling a huge mesh is not, and is what this catches.
pub const DEADLINE_GRACE: Duration = Duration::from_secs(1);

/// What one part's analysis came to, before timing is attached.
enum Outcome {
    Ok(Value),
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
        Ok(Ok(v)) => Outcome::Ok(v),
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
    let (status, analysis, error) = match outcome {
        Outcome::Ok(v) => (Status::Ok, Some(v), None),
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
    Row {
        path,
        status,
        seconds,
        analysis,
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

/// Analyses `parts` on a pool of `jobs` threads and calls `emit` with their rows **in input
/// order**, each as soon as it and every earlier row are done.
///
/// Workers claim parts in input order from a shared counter, so rows finish roughly in order, and
/// a worker waits before starting a part more than a window ahead of the last row released, so
/// the reorder buffer stays bounded. If `emit` fails, workers stop claiming parts, the rows in
/// flight are discarded, and the error is returned.
pub(super) fn run_in_order(
    parts: &[PathBuf],
    options: &PartOptions,
    analyzer: &Analyzer,
    jobs: usize,
    timeout: Option<Duration>,
    mut emit: impl FnMut(Row) -> Result<(), BatchError>,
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
    let window = REORDER_WINDOW_PER_WORKER * workers;
    // Rows released so far, and the signal that it grew (or that the run stops).
    let released = (Mutex::new(0usize), Condvar::new());
    let wake_all = || {
        let (count, cv) = &released;
        // Taking the lock orders this wake-up after any worker's check of the condition.
        drop(count.lock().unwrap_or_else(PoisonError::into_inner));
        cv.notify_all();
    };
    let (tx, rx) = mpsc::channel::<(usize, Row)>();
    let mut result = Ok(());
    // `in_place_scope` runs this closure on the calling thread, which becomes the reorder buffer
    // and writer, while the spawned workers run on the pool.
    pool.in_place_scope(|scope| {
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, stop, released) = (&next, &stop, &released);
            scope.spawn(move |_| {
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(path) = parts.get(i) else { break };
                    // No deadlock: the part of the next row to release has a smaller index than
                    // every waiting worker's and is never itself made to wait.
                    let (count, cv) = released;
                    let mut out = count.lock().unwrap_or_else(PoisonError::into_inner);
                    while i >= *out + window && !stop.load(Ordering::Relaxed) {
                        out = cv.wait(out).unwrap_or_else(PoisonError::into_inner);
                    }
                    drop(out);
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let row = run_part(path, options, analyzer, timeout);
                    if tx.send((i, row)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut pending = BTreeMap::new();
        let mut wanted = 0;
        // Ends when every worker has dropped its sender.
        for (i, row) in rx {
            if result.is_err() {
                continue;
            }
            pending.insert(i, row);
            let before = wanted;
            while let Some(row) = pending.remove(&wanted) {
                wanted += 1;
                if let Err(e) = emit(row) {
                    stop.store(true, Ordering::Relaxed);
                    result = Err(e);
                    break;
                }
            }
            if wanted > before {
                *released.0.lock().unwrap_or_else(PoisonError::into_inner) = wanted;
                released.1.notify_all();
            }
            if result.is_err() {
                wake_all();
            }
        }
    });
    result
}

#[cfg(test)]
mod tests {
    use super::*;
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
    fn a_slow_first_part_holds_back_at_most_a_window_of_rows() {
        let first_done = Arc::new(AtomicBool::new(false));
        let furthest_started = Arc::new(AtomicUsize::new(0));
        let (done, furthest) = (first_done.clone(), furthest_started.clone());
        let analyzer: Analyzer = Arc::new(move |path, _, _| {
            let i = index(path);
            if i == 0 {
                std::thread::sleep(Duration::from_millis(300));
                done.store(true, Ordering::SeqCst);
            } else if !done.load(Ordering::SeqCst) {
                furthest.fetch_max(i, Ordering::SeqCst);
            }
            Ok(Value::from(i))
        });
        let parts = parts(500);
        let mut seen = Vec::new();
        run_in_order(&parts, &PartOptions::default(), &analyzer, 2, None, |row| {
            seen.push(row.analysis.and_then(|v| v.as_u64()).unwrap() as usize);
            Ok(())
        })
        .unwrap();
        assert_eq!(seen, (0..500).collect::<Vec<_>>());
        let window = REORDER_WINDOW_PER_WORKER * 2;
        let furthest = furthest_started.load(Ordering::SeqCst);
        // The other worker ran ahead, but not past the window.
        assert!(furthest > 0 && furthest < window, "{furthest}");
    }

    #[test]
    fn a_failing_sink_stops_the_run() {
        let analyzer: Analyzer = Arc::new(|path, _, _| Ok(Value::from(index(path))));
        let parts = parts(1000);
        let mut emitted = 0;
        let e = run_in_order(&parts, &PartOptions::default(), &analyzer, 2, None, |_| {
            emitted += 1;
            if emitted == 10 {
                Err(BatchError::Options("sink full".to_string()))
            } else {
                Ok(())
            }
        })
        .unwrap_err();
        assert!(matches!(e, BatchError::Options(_)));
        assert_eq!(emitted, 10);
    }
}
