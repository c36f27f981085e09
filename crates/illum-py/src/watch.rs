//! Long work with the GIL released and Ctrl-C heard: the work runs on a thread of its own
//! while the calling thread waits for it with the GIL released, taking the GIL back every
//! [`POLL`] to run Python's signal handlers (`PyErr_CheckSignals`, which only the main thread
//! can run, and only with the GIL). When a handler raises — Ctrl-C's `KeyboardInterrupt` —
//! the render's cancel flag ([`illum::RenderOptions::cancel`]) is set, the work is waited for
//! (rows already started finish; no new row starts) and the exception is raised.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Condvar, Mutex};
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

/// Run `work(options)` on another thread (in `pool`), the GIL released, with a cancel flag set
/// when a Python signal handler raises. `rows` is the number of rows the work reports through
/// its progress, for the message of a `KeyboardInterrupt`: "the render was cancelled after
/// K of ROWS rows".
///
/// # Errors
/// The exception a signal handler raised (a `KeyboardInterrupt` with that message in place of
/// Python's own), or a `RuntimeError` if the work panicked.
pub(crate) fn run_cancellable<T: Send>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    rows: u32,
    work: impl FnOnce(&illum::RenderOptions) -> Result<T, Cancelled> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let done_rows = AtomicU32::new(0);
    let progress = |r: u32| {
        done_rows.fetch_max(r, Ordering::Relaxed);
    };
    // Set by the worker when it is done, with a notification for the waiting thread.
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        let (cancel, progress, done) = (&cancel, &progress, &done);
        let worker = s.spawn(move || {
            let options = illum::RenderOptions {
                progress: Some(progress),
                cancel: Some(cancel),
            };
            let out = crate::pools::install(pool, || work(&options));
            *done
                .0
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = true;
            done.1.notify_all();
            out
        });
        let mut raised = None;
        loop {
            let finished = py.detach(|| {
                let guard = done
                    .0
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                let (guard, _) = done
                    .1
                    .wait_timeout_while(guard, POLL, |finished| !*finished)
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                *guard || worker.is_finished()
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                raised = Some(e);
                break;
            }
        }
        let out = py.detach(|| worker.join());
        let out = match out {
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
                    let k = done_rows.load(Ordering::Relaxed);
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
    })
}
