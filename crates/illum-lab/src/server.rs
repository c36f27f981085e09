//! The lab's HTTP server: its own accept loop over hyper, so that no client can take it down
//! or hold it.
//!
//! * **Timeouts.** A connection must send a request's whole header within
//!   [`HEADER_TIMEOUT`], whether it is new, idle between requests (keep-alive) or sending it
//!   byte by byte; a body must arrive within [`BODY_TIMEOUT`] (the handlers' `read_body`).
//! * **File descriptors.** When `accept` fails because the process has no descriptor left
//!   (`EMFILE`, `ENFILE`), or [`MAX_CONNECTIONS`] are open, the oldest connections that have no
//!   request in progress are closed to make room, so a page's request is answered however many
//!   idle connections others hold; any other `accept` error is waited out, never fatal. The
//!   runtime has timers, so nothing in it can panic for want of one.
//! * **Renders.** At most [`MAX_RENDERS`] renders (and explanations) run at once, and at most
//!   [`MAX_WAITING`] wait for their turn; past that a request is answered `503` at once. A
//!   request whose client goes away is cancelled: hyper drops its handler, which sets the
//!   render's cancel flag (`CancelOnDrop`), and the render stops within a block of rays.

use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::{Notify, Semaphore};
use tower::ServiceExt;

/// How long a connection has to send a request's header, counted from when the server starts
/// waiting for it (a new connection, or the end of the previous answer).
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);

/// How long a request's body may take to arrive, once its header has.
pub const BODY_TIMEOUT: Duration = Duration::from_secs(10);

/// Most connections open at once; the next one closes the oldest idle one.
pub const MAX_CONNECTIONS: usize = 512;

/// Most renders and explanations running at once: each holds a frame's memory (at most
/// 1024² pixels under [`illum::Limits::lab`]) and the cores are shared anyway.
pub const MAX_RENDERS: usize = 4;

/// Most renders waiting for one of the [`MAX_RENDERS`] turns; past that, `503`.
pub const MAX_WAITING: usize = 64;

/// How many idle connections one descriptor shortage closes.
const EVICT_BATCH: usize = 16;

/// One open connection, as the registry sees it.
struct Conn {
    /// Requests of this connection being handled (a connection with none is idle).
    busy: AtomicUsize,
    /// Told to close.
    close: Notify,
}

/// The open connections, oldest first.
#[derive(Default)]
struct Registry {
    next: u64,
    open: BTreeMap<u64, Arc<Conn>>,
}

impl Registry {
    fn add(&mut self) -> (u64, Arc<Conn>) {
        let id = self.next;
        self.next += 1;
        let conn = Arc::new(Conn {
            busy: AtomicUsize::new(0),
            close: Notify::new(),
        });
        self.open.insert(id, conn.clone());
        (id, conn)
    }

    /// Close up to `n` of the oldest idle connections; how many were told to.
    fn evict(&mut self, n: usize) -> usize {
        let idle: Vec<u64> = self
            .open
            .iter()
            .filter(|(_, c)| c.busy.load(Ordering::Relaxed) == 0)
            .map(|(&id, _)| id)
            .take(n)
            .collect();
        for id in &idle {
            if let Some(c) = self.open.remove(id) {
                c.close.notify_one();
            }
        }
        idle.len()
    }
}

/// The turns renders take: [`MAX_RENDERS`] at once, [`MAX_WAITING`] in line.
pub(crate) struct Turns {
    running: Arc<Semaphore>,
    waiting: AtomicUsize,
}

impl Default for Turns {
    fn default() -> Turns {
        Turns {
            running: Arc::new(Semaphore::new(MAX_RENDERS)),
            waiting: AtomicUsize::new(0),
        }
    }
}

/// A turn to render: held by the work itself, so it ends when the work does.
pub(crate) type Turn = tokio::sync::OwnedSemaphorePermit;

impl Turns {
    /// Turns free now.
    #[cfg(test)]
    pub(crate) fn available(&self) -> usize {
        self.running.available_permits()
    }

    /// Wait for a turn; `None` if [`MAX_WAITING`] are waiting already.
    pub(crate) async fn take(&self) -> Option<Turn> {
        if let Ok(turn) = self.running.clone().try_acquire_owned() {
            return Some(turn);
        }
        if self.waiting.fetch_add(1, Ordering::SeqCst) >= MAX_WAITING {
            self.waiting.fetch_sub(1, Ordering::SeqCst);
            return None;
        }
        // Counted down however the wait ends (also when the request is dropped).
        struct Waiting<'a>(&'a AtomicUsize);
        impl Drop for Waiting<'_> {
            fn drop(&mut self) {
                self.0.fetch_sub(1, Ordering::SeqCst);
            }
        }
        let _waiting = Waiting(&self.waiting);
        self.running.clone().acquire_owned().await.ok()
    }
}

/// Sets a render's cancel flag when dropped: when the request's handler is dropped because
/// its client went away, the render it started stops.
pub(crate) struct CancelOnDrop(pub Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Whether an `accept` error means the process (or system) has no file descriptor left.
fn out_of_descriptors(e: &std::io::Error) -> bool {
    // EMFILE is 24 and ENFILE 23 on Linux, the BSDs and macOS.
    matches!(e.raw_os_error(), Some(23 | 24))
}

/// Serve `app` on `listener` until `shutdown` completes.
pub(crate) async fn run(
    listener: TcpListener,
    app: Router,
    shutdown: impl std::future::Future<Output = ()>,
) {
    let registry = Arc::new(Mutex::new(Registry::default()));
    tokio::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            () = &mut shutdown => break,
            a = listener.accept() => a,
        };
        let stream = match accepted {
            Ok((stream, _)) => stream,
            Err(e) if out_of_descriptors(&e) => {
                let closed = registry
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .evict(EVICT_BATCH);
                // Let the closed connections' tasks run and give their descriptors back.
                let pause = if closed == 0 { 50 } else { 1 };
                tokio::time::sleep(Duration::from_millis(pause)).await;
                continue;
            }
            Err(_) => {
                // A connection reset before it was accepted, and the like: wait a moment.
                tokio::time::sleep(Duration::from_millis(5)).await;
                continue;
            }
        };
        let (id, conn) = {
            let mut r = registry.lock().unwrap_or_else(|e| e.into_inner());
            if r.open.len() >= MAX_CONNECTIONS && r.evict(1) == 0 {
                // Every connection has a request in progress: refuse this one.
                drop(stream);
                continue;
            }
            r.add()
        };
        let app = app.clone();
        let registry = registry.clone();
        tokio::spawn(async move {
            let service = {
                let conn = conn.clone();
                hyper::service::service_fn(move |req: hyper::Request<Incoming>| {
                    let app = app.clone();
                    let conn = conn.clone();
                    async move {
                        conn.busy.fetch_add(1, Ordering::Relaxed);
                        struct Idle(Arc<Conn>);
                        impl Drop for Idle {
                            fn drop(&mut self) {
                                self.0.busy.fetch_sub(1, Ordering::Relaxed);
                            }
                        }
                        let _idle = Idle(conn);
                        app.oneshot(req.map(axum::body::Body::new)).await
                    }
                })
            };
            let serving = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(stream), service);
            tokio::select! {
                _ = serving => {}
                () = conn.close.notified() => {}
            }
            registry
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .open
                .remove(&id);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_24_eviction_closes_the_oldest_idle_connections_only() {
        let mut r = Registry::default();
        let conns: Vec<_> = (0..5).map(|_| r.add()).collect();
        conns[0].1.busy.store(1, Ordering::Relaxed);
        assert_eq!(r.evict(2), 2);
        let left: Vec<u64> = r.open.keys().copied().collect();
        assert_eq!(left, [0, 3, 4], "the busy one stays, the oldest idle go");
        assert_eq!(r.evict(10), 2);
        assert_eq!(r.evict(10), 0, "a busy connection is never closed");
    }

    #[tokio::test]
    async fn issue_24_renders_in_flight_are_capped() {
        let turns = Turns::default();
        let mut held = Vec::new();
        for _ in 0..MAX_RENDERS {
            held.push(turns.take().await.expect("a turn"));
        }
        let turns = Arc::new(turns);
        let waiters: Vec<_> = (0..MAX_WAITING)
            .map(|_| {
                let t = turns.clone();
                tokio::spawn(async move { t.take().await.is_some() })
            })
            .collect();
        while turns.waiting.load(Ordering::SeqCst) < MAX_WAITING {
            tokio::task::yield_now().await;
        }
        assert!(turns.take().await.is_none(), "one too many waits");
        held.clear();
        for w in waiters {
            assert!(w.await.unwrap());
        }
        assert_eq!(turns.waiting.load(Ordering::SeqCst), 0);
    }
}
