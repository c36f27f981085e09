//! Worker threads: rayon's global pool (every core) unless a call asks for a number of
//! threads, as `--threads` does on the command line; such pools are made once per size and
//! kept.

use pyo3::exceptions::PyValueError;
use pyo3::PyResult;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The most threads a call may ask for.
const MAX_THREADS: usize = 1024;

/// A pool of `threads` workers (`None`: rayon's global pool).
pub(crate) fn pool(threads: Option<usize>) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
    let Some(n) = threads else {
        return Ok(None);
    };
    if n == 0 || n > MAX_THREADS {
        return Err(PyValueError::new_err(format!(
            "threads = {n}: expected 1 to {MAX_THREADS} (or None for every core)"
        )));
    }
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS
        .get_or_init(Mutex::default)
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(p) = pools.get(&n) {
        return Ok(Some(Arc::clone(p)));
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start {n} threads: {e}")))?;
    let p = Arc::new(p);
    pools.insert(n, Arc::clone(&p));
    Ok(Some(p))
}

/// Run `f` in `pool` (or the global pool).
pub(crate) fn install<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    f: impl FnOnce() -> T + Send,
) -> T {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}
