//! Long work with the GIL released and Ctrl-C heard: the work is handed to the worker pool
//! ([`rayon::spawn`], or a sized pool's `spawn`), whose worker then takes part in the work's
//! own parallel loops, while the calling thread waits for it with the GIL released, taking the
//! GIL back every [`POLL`] to run Python's signal handlers (`PyErr_CheckSignals`, which only
//! the main thread can run, and only with the GIL). When a handler raises — Ctrl-C's
//! `KeyboardInterrupt` — the render's cancel flag ([`illum::RenderOptions::cancel`]) is set,
//! the work is waited for (rows already started finish; no new row starts) and the exception
//! is raised.
//!
//! Handing the work to a pool worker rather than to a thread of its own keeps the cost of a
//! call at the library's: when the work ends, one thread wakes (the caller), as when a Rust
//! program calls the library and waits for the pool; a thread of its own was measured at
//! 0.3–3 ms more per 1080p render on a loaded machine (two wake-ups in a row).

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::Duration;

/// How often the waiting thread looks for signals.
const POLL: Duration = Duration::from_millis(20);

/// The work was cancelled: what [`run_cancellable`]'s work returns then.
pub(crate) struct Cancelled;

impl From<illum::render::Cancelled> for Cancelled {
    fn from(_: illum::render::Cancelled) -> Cancelled {
        Cancelled
    }
}

/// What the work and the waiting thread share.
struct Shared<T> {
    cancel: AtomicBool,
    rows: AtomicU32,
    /// The work's outcome (a panic's payload if it panicked), once it is done.
    outcome: Mutex<Option<std::thread::Result<Result<T, Cancelled>>>>,
    done: Condvar,
}

impl<T> Shared<T> {
    /// Wait up to `timeout` (or for ever) for the outcome.
    fn wait(&self, timeout: Option<Duration>) -> Option<std::thread::Result<Result<T, Cancelled>>> {
        let guard = self.outcome.lock().unwrap_or_else(PoisonError::into_inner);
        let mut guard = match timeout {
            Some(t) => {
                self.done
                    .wait_timeout_while(guard, t, |o| o.is_none())
                    .unwrap_or_else(PoisonError::into_inner)
                    .0
            }
            None => self
                .done
                .wait_while(guard, |o| o.is_none())
                .unwrap_or_else(PoisonError::into_inner),
        };
        guard.take()
    }
}

/// Run `work(options)` in `pool` (or rayon's global pool), the GIL released, with a cancel
/// flag set when a Python signal handler raises. `rows` is the number of rows the work
/// reports through its progress, for the message of a `KeyboardInterrupt`: "the render was
/// cancelled after K of ROWS rows".
///
/// # Errors
/// The exception a signal handler raised (a `KeyboardInterrupt` with that message in place of
/// Python's own), or a `RuntimeError` if the work panicked.
pub(crate) fn run_cancellable<T: Send + 'static>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    rows: u32,
    work: impl FnOnce(&illum::RenderOptions) -> Result<T, Cancelled> + Send + 'static,
) -> PyResult<T> {
    let shared = Arc::new(Shared {
        cancel: AtomicBool::new(false),
        rows: AtomicU32::new(0),
        outcome: Mutex::new(None),
        done: Condvar::new(),
    });
    let job = {
        let shared = Arc::clone(&shared);
        move || {
            let progress = |r: u32| {
                shared.rows.fetch_max(r, Ordering::Relaxed);
            };
            let options = illum::RenderOptions {
                progress: Some(&progress),
                cancel: Some(&shared.cancel),
            };
            // A panic must not unwind into the pool (rayon aborts the process then).
            let out = std::panic::catch_unwind(AssertUnwindSafe(|| work(&options)));
            *shared
                .outcome
                .lock()
                .unwrap_or_else(PoisonError::into_inner) = Some(out);
            shared.done.notify_all();
        }
    };
    match pool {
        Some(p) => p.spawn(job),
        None => rayon::spawn(job),
    }
    let mut raised = None;
    let outcome = loop {
        if let Some(out) = py.detach(|| shared.wait(Some(POLL))) {
            break out;
        }
        if let Err(e) = py.check_signals() {
            shared.cancel.store(true, Ordering::Relaxed);
            raised = Some(e);
            // Rows under way finish; wait for them (the work holds the scene).
            let out = py.detach(|| shared.wait(None));
            break out.expect("the work always leaves an outcome");
        }
    };
    let out = match outcome {
        Ok(out) => out,
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_else(|| "a panic".to_owned());
            return Err(PyRuntimeError::new_err(format!("illum failed: {what}")));
        }
    };
    match (raised, out) {
        (Some(e), _) => {
            if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                let k = shared.rows.load(Ordering::Relaxed);
                let new = PyKeyboardInterrupt::new_err(format!(
                    "the render was cancelled after {k} of {rows} rows"
                ));
                new.set_cause(py, Some(e));
                Err(new)
            } else {
                Err(e)
            }
        }
        (None, Ok(v)) => Ok(v),
        // Only a signal sets the flag.
        (None, Err(Cancelled)) => Err(PyKeyboardInterrupt::new_err("the render was cancelled")),
    }
}
