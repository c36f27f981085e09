//! Ctrl-C (SIGINT) and SIGTERM stop a render promptly and leave no partial file.
//!
//! The handler only sets a flag ([`signal_hook::flag`]: an atomic store, which is all a signal
//! handler may safely do). The renderer reads that flag through
//! [`illum::RenderOptions::cancel`] before each row, so a render stops within a row's time; the
//! command then returns without writing and `main` exits with 130 (SIGINT) or 143 (SIGTERM),
//! the shell's 128 + signal number. Output files are written with
//! [`illum::film::write_atomically`] (a temporary file beside the destination, renamed over
//! it), and a signal that arrives during that write does not interrupt it: the destination
//! holds the previous file or the whole new one, never a part.
//!
//! Only the render looks at the flag ([`polling`] marks it). Outside it — loading a scene,
//! building a model's BVH, any read that blocks — SIGINT and SIGTERM exit at once with 130 or
//! 143 (`_exit`, from the handler), since nothing would see the flag there: a stop within a
//! moment whatever the phase. Nothing is written before the render ends, so nothing is half
//! written. A second SIGINT while the first is being handled exits at once too, as users
//! expect of a second Ctrl-C; a temporary file may then remain, and the next write to the same
//! destination removes it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit code after SIGINT: 128 + 2.
pub const EXIT_SIGINT: u8 = 130;
/// Exit code after SIGTERM: 128 + 15.
pub const EXIT_SIGTERM: u8 = 143;

struct Flags {
    /// Set by SIGINT and SIGTERM: stop.
    stop: Arc<AtomicBool>,
    /// Set by SIGTERM only, to choose the exit code.
    term: Arc<AtomicBool>,
    /// Set while nothing polls `stop`: a signal then exits at once.
    deaf: Arc<AtomicBool>,
}

static FLAGS: OnceLock<Flags> = OnceLock::new();

fn flags() -> &'static Flags {
    FLAGS.get_or_init(|| Flags {
        stop: Arc::new(AtomicBool::new(false)),
        term: Arc::new(AtomicBool::new(false)),
        deaf: Arc::new(AtomicBool::new(true)),
    })
}

/// Install the handlers (once, at start-up). If the system refuses, the default action stays:
/// the signal ends the process, which still cannot leave a partial destination file.
pub fn install() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let f = flags();
    // Registration order matters: the conditional shutdown runs first, so it sees the flag
    // as the previous signal left it, and only a second SIGINT exits immediately.
    let _ = signal_hook::flag::register_conditional_shutdown(
        SIGINT,
        i32::from(EXIT_SIGINT),
        Arc::clone(&f.stop),
    );
    let _ = signal_hook::flag::register_conditional_shutdown(
        SIGINT,
        i32::from(EXIT_SIGINT),
        Arc::clone(&f.deaf),
    );
    let _ = signal_hook::flag::register_conditional_shutdown(
        SIGTERM,
        i32::from(EXIT_SIGTERM),
        Arc::clone(&f.deaf),
    );
    let _ = signal_hook::flag::register(SIGINT, Arc::clone(&f.stop));
    let _ = signal_hook::flag::register(SIGTERM, Arc::clone(&f.term));
    let _ = signal_hook::flag::register(SIGTERM, Arc::clone(&f.stop));
}

/// Run `f`, a render that polls [`stop_flag`]: meanwhile a signal sets the flag instead of
/// exiting at once.
pub fn polling<T>(f: impl FnOnce() -> T) -> T {
    let deaf = &flags().deaf;
    deaf.store(false, Ordering::SeqCst);
    // A signal that came before the render began is seen by its first look at the flag.
    let out = f();
    deaf.store(true, Ordering::SeqCst);
    out
}

/// The flag to hand to [`illum::RenderOptions::cancel`].
pub fn stop_flag() -> &'static AtomicBool {
    &flags().stop
}

/// Whether SIGINT or SIGTERM has arrived.
pub fn interrupted() -> bool {
    flags().stop.load(Ordering::SeqCst)
}

/// The exit code for the signal that arrived.
pub fn exit_code() -> u8 {
    if flags().term.load(Ordering::SeqCst) {
        EXIT_SIGTERM
    } else {
        EXIT_SIGINT
    }
}

/// [`illum::film::write_output`] (atomic for a file, straight through for `-` and devices),
/// unless a signal has already asked to stop: a render that finished just as Ctrl-C came in is
/// not written.
///
/// # Errors
/// [`std::io::ErrorKind::Interrupted`] after a signal, or the write's own error.
pub fn write_unless_interrupted(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    if interrupted() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "interrupted before writing",
        ));
    }
    illum::film::write_output(path, bytes)
}
