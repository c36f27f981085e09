//! The lighting lab (`illum lab`). A local web server (axum on tokio) serving one page where a
//! student moves sliders for k_a, k_d, k_s, n, the lights, the viewer and the depth cue and
//! sees the picture change at once, and clicks a pixel to see every term of its equation.
//!
//! The page is plain HTML and JavaScript embedded in the binary ([`INDEX_HTML`]); it needs no
//! network beyond this server. Its API:
//!
//! | method and path | body | answer |
//! |---|---|---|
//! | `GET /` | — | the page |
//! | `GET /api/scenes` | — | the picker: `{ "default": ID, "scenes": [{ id, title, group, caption }] }` |
//! | `GET /api/scene?id=ID` | — | the scene's values in scene-file form, to fill the controls |
//! | `POST /api/render[?format=png]` | a [lab request](request) | the frame: raw RGBA8 (`x-image-width`, `x-image-height`), or a PNG |
//! | `POST /api/explain[?format=text]` | `{ "state": REQUEST, "x": X, "y": Y }` | [`illum::teach::explain::Explanation`] as JSON, or its text |
//! | `POST /api/grade?state=REQUEST[&format=text]` | a student's image, PNG or PPM, ≤ 8 MiB, at the state's size | [`illum::teach::grade::Report`] as JSON (docs/grading.md), or its text |
//!
//! A request that breaks a rule gets `400` (`413` for a body over 64 KiB, `408` for one that
//! does not arrive within [`server::BODY_TIMEOUT`]) and `{ "error": MESSAGE }`; see [`request`]
//! for the checks and the limits. A request from another site, or naming another host, gets
//! `403`, and with `--listen-any` one without the launch's token too (see `access.rs`); one
//! past the [`server::MAX_WAITING`] renders waiting gets `503`. Every render reports where its
//! time went in a `server-timing` header.
//!
//! Stale frames are dropped, not queued: the page keeps one render request in flight and, when
//! it returns, sends only the latest state; and a render request carrying the page's
//! `x-lab-client` id cancels that page's render still running (which then answers `409`).
//!
//! The picker lists the lecture's figures (built into the binary) and every `*.toml` in the
//! scenes folder (`--scenes`, default `scenes/` relative to the working directory), loaded when
//! first picked, with their meshes relative to that folder; plus the scene given on the command
//! line, opened first.

#![deny(missing_docs)]

mod access;
mod catalog;
mod frame;
pub mod request;
pub mod server;
#[cfg(test)]
mod tests;

use axum::body::Body;
use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use catalog::Catalog;
use frame::{Frame, HitCache};
use request::{ExplainRequest, LabRequest, Rejection};
use serde::Deserialize;
use server::{CancelOnDrop, Turns};
use std::collections::HashMap;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The page, embedded: plain HTML, CSS and JavaScript, no external resources.
pub const INDEX_HTML: &str = include_str!("index.html");

/// The port the lab listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8000;

/// How to run the lab.
#[derive(Clone, Debug)]
pub struct LabOptions {
    /// A scene file (TOML) or an OBJ model to open first; `None`: the lecture's Phong figure.
    pub scene: Option<PathBuf>,
    /// The port to listen on; 0 picks a free one (the URL printed says which).
    pub port: u16,
    /// The address to listen on (default 127.0.0.1). An address other machines can reach
    /// needs `listen_any` as well.
    pub address: Option<IpAddr>,
    /// Allow other machines to connect: listen on 0.0.0.0, or on a non-loopback `address`.
    pub listen_any: bool,
    /// The folder of example scenes the picker lists (its `*.toml` files).
    pub scenes: PathBuf,
    /// No summary on stderr.
    pub quiet: bool,
}

impl Default for LabOptions {
    fn default() -> LabOptions {
        LabOptions {
            scene: None,
            port: DEFAULT_PORT,
            address: None,
            listen_any: false,
            scenes: PathBuf::from("scenes"),
            quiet: false,
        }
    }
}

/// Why the lab cannot run.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum LabError {
    /// The options or the scene to open are wrong (a bad-input exit).
    #[error("{0}")]
    BadInput(miette::Report),
    /// The server cannot start or stopped (a failure exit).
    #[error("{0}")]
    Failed(miette::Report),
}

impl LabError {
    /// The report, for printing.
    #[must_use]
    pub fn report(self) -> miette::Report {
        match self {
            LabError::BadInput(r) | LabError::Failed(r) => r,
        }
    }
}

/// Run the lab: load the catalog, bind, print the URL on stdout and serve until Ctrl-C.
///
/// # Errors
/// [`LabError::BadInput`] for an address that needs `listen_any` or a scene that cannot be
/// opened; [`LabError::Failed`] if the server cannot start or listen.
pub fn serve(options: &LabOptions) -> Result<(), LabError> {
    let addr = listen_address(options)?;
    let catalog = Catalog::new(options.scene.as_deref(), &options.scenes)?;
    let app = Lab::new(catalog);
    let failed = |m: String| LabError::Failed(miette::miette!("{m}"));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_io()
        .enable_time()
        .build()
        .map_err(|e| failed(format!("cannot start the server: {e}")))?;
    let served = runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr).await.map_err(|e| {
            let hint = if e.kind() == std::io::ErrorKind::AddrInUse {
                " (another program has the port: choose one with --port, or --port 0 for any free one)"
            } else {
                ""
            };
            failed(format!("cannot listen on {addr}: {e}{hint}"))
        })?;
        let bound = listener
            .local_addr()
            .map_err(|e| failed(format!("cannot listen on {addr}: {e}")))?;
        let access = access::Access::new(bound, options.address, options.listen_any);
        match access.token() {
            Some(token) => println!("illum lab: http://{bound}/?token={token}"),
            None => println!("illum lab: http://{bound}/"),
        }
        if !options.quiet {
            eprintln!(
                "illum lab: serving {} scenes; Ctrl-C to stop",
                app.catalog.len()
            );
        }
        server::run(listener, app_router(app, access), stop_signal()).await;
        Ok(())
    });
    // Renders still running were cancelled as their requests were dropped; give them a moment.
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    served
}

/// Ctrl-C or SIGTERM.
async fn stop_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}

/// Where to listen: loopback unless `listen_any` says otherwise.
fn listen_address(options: &LabOptions) -> Result<SocketAddr, LabError> {
    let ip = match (options.address, options.listen_any) {
        (Some(ip), _) if ip.is_loopback() => ip,
        (Some(ip), true) => ip,
        (Some(ip), false) => {
            return Err(LabError::BadInput(miette::miette!(
                "--address {ip} is not a loopback address: the lab serves this machine only \
                 unless you also pass --listen-any (then anyone who can reach port {} can use it)",
                options.port
            )))
        }
        (None, true) => IpAddr::V4(Ipv4Addr::UNSPECIFIED),
        (None, false) => IpAddr::V4(Ipv4Addr::LOCALHOST),
    };
    Ok(SocketAddr::new(ip, options.port))
}

/// The server's state, shared by every request.
struct Lab {
    catalog: Catalog,
    /// What each camera sample of the last frame hit, reused while only shading changes.
    hits: HitCache,
    /// The cancel flag of each page's render in flight, by the page's `x-lab-client` id.
    in_flight: Mutex<HashMap<String, Arc<AtomicBool>>>,
    /// Turns to render: a few at once, a bounded line behind them.
    turns: Turns,
}

impl Lab {
    fn new(catalog: Catalog) -> Arc<Lab> {
        Arc::new(Lab {
            catalog,
            hits: HitCache::default(),
            in_flight: Mutex::new(HashMap::new()),
            turns: Turns::default(),
        })
    }

    /// Register a render for `client`, cancelling the one it had running.
    fn start(&self, client: Option<&str>) -> Arc<AtomicBool> {
        let flag = Arc::new(AtomicBool::new(false));
        if let Some(c) = client {
            let mut map = self.in_flight.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(old) = map.insert(c.to_owned(), flag.clone()) {
                old.store(true, Ordering::Relaxed);
            }
        }
        flag
    }

    fn finish(&self, client: Option<&str>, flag: &Arc<AtomicBool>) {
        if let Some(c) = client {
            let mut map = self.in_flight.lock().unwrap_or_else(|e| e.into_inner());
            if map.get(c).is_some_and(|f| Arc::ptr_eq(f, flag)) {
                map.remove(c);
            }
        }
    }
}

/// The router behind its guard: only requests that name the lab (and carry its token, when it
/// has one) reach it.
fn app_router(lab: Arc<Lab>, access: access::Access) -> Router {
    router(lab).layer(axum::middleware::from_fn_with_state(
        Arc::new(access),
        access::guard,
    ))
}

/// The router: the page and its API.
fn router(lab: Arc<Lab>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/api/scenes", get(scenes))
        .route("/api/scene", get(scene))
        .route("/api/render", post(render))
        .route("/api/explain", post(explain))
        .route("/api/grade", post(grade))
        .with_state(lab)
}

async fn index() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        INDEX_HTML,
    )
        .into_response()
}

async fn scenes(State(lab): State<Arc<Lab>>) -> Response {
    json_response(&lab.catalog.listing())
}

#[derive(Deserialize)]
struct SceneQuery {
    id: String,
}

async fn scene(
    State(lab): State<Arc<Lab>>,
    query: Result<Query<SceneQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let Ok(Query(q)) = query else {
        return Rejection::bad("expected /api/scene?id=ID, with an id from /api/scenes")
            .into_response();
    };
    match lab.catalog.get(&q.id).await {
        Ok(s) => json_response(&catalog::describe(lab.catalog.entry(&q.id), &s.scene)),
        Err(r) => r.into_response(),
    }
}

#[derive(Deserialize, Default)]
struct FormatQuery {
    format: Option<String>,
}

/// The body, at most [`request::MAX_BODY`] bytes.
async fn read_body(headers: &HeaderMap, body: Body) -> Result<axum::body::Bytes, Rejection> {
    read_body_within(headers, body, request::MAX_BODY).await
}

/// The body, at most `max` bytes: a declared length over it is refused before anything is
/// read, and the read stops at it.
async fn read_body_within(
    headers: &HeaderMap,
    body: Body,
    max: usize,
) -> Result<axum::body::Bytes, Rejection> {
    let too_large = || Rejection {
        status: StatusCode::PAYLOAD_TOO_LARGE,
        message: format!("the request body is larger than {} KiB", max / 1024),
    };
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > max as u64) {
        return Err(too_large());
    }
    match tokio::time::timeout(server::BODY_TIMEOUT, axum::body::to_bytes(body, max)).await {
        Ok(read) => read.map_err(|_| too_large()),
        Err(_) => Err(Rejection {
            status: StatusCode::REQUEST_TIMEOUT,
            message: format!(
                "the request body did not arrive within {} s",
                server::BODY_TIMEOUT.as_secs()
            ),
        }),
    }
}

/// A turn to render, or `503` when too many are waiting already.
async fn take_turn(lab: &Lab) -> Result<server::Turn, Rejection> {
    lab.turns.take().await.ok_or_else(|| Rejection {
        status: StatusCode::SERVICE_UNAVAILABLE,
        message: format!(
            "the lab is busy ({} renders running, {} waiting): try again",
            server::MAX_RENDERS,
            server::MAX_WAITING
        ),
    })
}

/// The page's id, from `x-lab-client` (ignored unless short and printable).
fn client_of(headers: &HeaderMap) -> Option<String> {
    headers
        .get("x-lab-client")
        .and_then(|v| v.to_str().ok())
        .filter(|s| !s.is_empty() && s.len() <= 64)
        .map(str::to_owned)
}

async fn render(
    State(lab): State<Arc<Lab>>,
    query: Result<Query<FormatQuery>, axum::extract::rejection::QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let format = query.map(|Query(q)| q).unwrap_or_default().format;
    let png = match format.as_deref() {
        None | Some("rgba") => false,
        Some("png") => true,
        Some(other) => {
            return Rejection::bad(format!(
                "`format` is \"{other}\": expected \"rgba\" (the default) or \"png\""
            ))
            .into_response()
        }
    };
    match render_inner(&lab, &headers, body, png).await {
        Ok(r) => r,
        Err(r) => r.into_response(),
    }
}

async fn render_inner(
    lab: &Arc<Lab>,
    headers: &HeaderMap,
    body: Body,
    png: bool,
) -> Result<Response, Rejection> {
    let start = Instant::now();
    let bytes = read_body(headers, body).await?;
    let req = LabRequest::parse(&bytes)?;
    let turn = take_turn(lab).await?;
    let base = lab.catalog.get(&req.scene).await?;
    let scene = req.apply(&base)?;
    let checked = start.elapsed();
    let client = client_of(headers);
    let cancel = lab.start(client.as_deref());
    // If this request is dropped (its client went away), the render stops.
    let _abandoned = CancelOnDrop(cancel.clone());
    let worker = {
        let lab = lab.clone();
        let cancel = cancel.clone();
        tokio::task::spawn_blocking(move || {
            let _turn = turn;
            lab.hits.render(&base.scene, &scene, &cancel, png)
        })
    };
    let result = worker.await;
    lab.finish(client.as_deref(), &cancel);
    let frame: Frame = match result {
        Ok(Some(frame)) => frame,
        Ok(None) => {
            return Err(Rejection {
                status: StatusCode::CONFLICT,
                message: "superseded by a newer request from the same page".into(),
            })
        }
        Err(e) => {
            return Err(Rejection {
                status: StatusCode::INTERNAL_SERVER_ERROR,
                message: format!("the render failed: {e}"),
            })
        }
    };
    let total = start.elapsed();
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let timing = format!(
        "check;dur={:.3}, visibility;dur={:.3}, shade;dur={:.3}, encode;dur={:.3}, total;dur={:.3}",
        ms(checked),
        ms(frame.visibility),
        ms(frame.shade),
        ms(frame.encode),
        ms(total)
    );
    let mut response = Response::new(Body::from(frame.bytes));
    let h = response.headers_mut();
    let content_type = if png {
        "image/png"
    } else {
        "application/octet-stream"
    };
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert("x-image-width", HeaderValue::from(frame.width));
    h.insert("x-image-height", HeaderValue::from(frame.height));
    h.insert(
        "x-hits-cached",
        HeaderValue::from_static(if frame.cached { "1" } else { "0" }),
    );
    if let Ok(v) = HeaderValue::from_str(&timing) {
        h.insert("server-timing", v);
    }
    Ok(response)
}

async fn explain(
    State(lab): State<Arc<Lab>>,
    query: Result<Query<FormatQuery>, axum::extract::rejection::QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let text = match query
        .map(|Query(q)| q)
        .unwrap_or_default()
        .format
        .as_deref()
    {
        None | Some("json") => false,
        Some("text") => true,
        Some(other) => {
            return Rejection::bad(format!(
                "`format` is \"{other}\": expected \"json\" (the default) or \"text\""
            ))
            .into_response()
        }
    };
    let result = async {
        let bytes = read_body(&headers, body).await?;
        let req = ExplainRequest::parse(&bytes)?;
        let turn = take_turn(&lab).await?;
        let base = lab.catalog.get(&req.state.scene).await?;
        let scene = req.state.apply(&base)?;
        let (w, h) = (scene.image.width, scene.image.height);
        if req.x >= w || req.y >= h {
            return Err(Rejection::bad(format!(
                "pixel ({}, {}) is outside the {w}×{h} image: expected 0 ≤ x < {w}, 0 ≤ y < {h}",
                req.x, req.y
            )));
        }
        let (x, y) = (req.x, req.y);
        tokio::task::spawn_blocking(move || {
            let _turn = turn;
            illum::teach::explain::explain(&scene, x, y)
        })
        .await
        .map_err(|e| Rejection {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: format!("explain failed: {e}"),
        })
    }
    .await;
    match result {
        Ok(e) if text => (
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            e.to_text(),
        )
            .into_response(),
        Ok(e) => json_response(&e),
        Err(r) => r.into_response(),
    }
}

/// The largest image `/api/grade` takes, in bytes.
pub const MAX_GRADE_IMAGE: usize = 8 * 1024 * 1024;

#[derive(Deserialize)]
struct GradeQuery {
    /// The lab state the image should match, as `/api/render` takes it (JSON).
    state: String,
    format: Option<String>,
}

/// `POST /api/grade?state=JSON`: the body is a student's image (PNG or PPM, at most
/// [`MAX_GRADE_IMAGE`] bytes, at the state's image size: a header claiming another size is
/// refused before the image is inflated), graded by `illum grade`'s grader against the
/// state's scene. The answer is the report as JSON (docs/grading.md), or `format=text`.
async fn grade(
    State(lab): State<Arc<Lab>>,
    query: Result<Query<GradeQuery>, axum::extract::rejection::QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    let result = async {
        let q = query.map_err(|e| {
            Rejection::bad(format!(
                "expected ?state= with the lab state as JSON (and optionally format=json or text): {e}"
            ))
        })?;
        let text = match q.format.as_deref() {
            None | Some("json") => false,
            Some("text") => true,
            Some(other) => {
                return Err(Rejection::bad(format!(
                    "`format` is \"{other}\": expected \"json\" (the default) or \"text\""
                )))
            }
        };
        if q.state.len() > request::MAX_BODY {
            return Err(Rejection {
                status: StatusCode::PAYLOAD_TOO_LARGE,
                message: format!("`state` is larger than {} KiB", request::MAX_BODY / 1024),
            });
        }
        let req = LabRequest::parse(q.state.as_bytes())?;
        let bytes = read_body_within(&headers, body, MAX_GRADE_IMAGE).await?;
        let turn = take_turn(&lab).await?;
        let base = lab.catalog.get(&req.scene).await?;
        let scene = req.apply(&base)?;
        let student = illum::teach::grade::StudentImage::decode(
            "the uploaded image",
            &bytes,
            scene.image.width,
            scene.image.height,
        )
        .map_err(|e| Rejection::bad(e.to_string()))?;
        let cancel = Arc::new(AtomicBool::new(false));
        let _abandoned = CancelOnDrop(cancel.clone());
        let report = tokio::task::spawn_blocking(move || {
            let _turn = turn;
            let options = illum::RenderOptions {
                progress: None,
                cancel: Some(&cancel),
            };
            illum::teach::grade::grade(
                &scene,
                &student,
                illum::teach::grade::Tolerance::default(),
                &options,
            )
        })
        .await
        .map_err(|e| Rejection {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: format!("grading failed: {e}"),
        })?
        .map_err(|_| Rejection {
            status: StatusCode::CONFLICT,
            message: "the grading was cancelled".into(),
        })?;
        Ok((report, text))
    }
    .await;
    match result {
        Ok((report, true)) => (
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            report.to_text(),
        )
            .into_response(),
        Ok((report, false)) => json_response(&report),
        Err(r) => r.into_response(),
    }
}

fn json_response<T: serde::Serialize>(value: &T) -> Response {
    match serde_json::to_vec(value) {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, "application/json"),
                (header::CACHE_CONTROL, "no-store"),
            ],
            bytes,
        )
            .into_response(),
        Err(e) => Rejection {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            message: format!("cannot write the answer as JSON: {e}"),
        }
        .into_response(),
    }
}
