//! A bounded load test of `illum lab`, the real binary, from this process over loopback.
//!
//! 10,000 requests, 32 at a time (32 threads, one connection per request): valid renders and
//! explains of small images, renders sharing one page id (so newer ones cancel older ones,
//! which answer 409), malformed JSON, out-of-range values and oversized bodies. Every answer
//! must have its kind's status; the server must still answer at the end; its peak resident
//! memory must stay under the bound derived in [`memory_bound`], and grow by no more than
//! [`SECOND_HALF_GROWTH`] over the second 5,000. With `--nocapture` it prints p50 and p99
//! latency per kind, and the memory figures (docs/reliability.md has a run). It takes about
//! 3 s on 2 cores.
//!
//! It also checks that the lab listens on loopback only (per /proc/net/tcp) and refuses a
//! non-loopback address without --listen-any. Linux only: it reads /proc.
#![cfg(target_os = "linux")]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Requests in all.
const REQUESTS: usize = 10_000;
/// Requests in flight at once.
const CONCURRENCY: usize = 32;
/// The lab's body limit (`request::MAX_BODY`).
const MAX_BODY: usize = 64 * 1024;

const PHONG_GRID: &str = "figure:phong-grid";

/// What a request is, and so which answers it may get.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    /// A render of 32×32 to 64×64 with random k_s and n, no page id: 200.
    Render,
    /// The same as a PNG: 200.
    RenderPng,
    /// A render under a page id shared by every thread: 200, or 409 when a newer one cancelled
    /// it.
    Stale,
    /// An explain of a pixel of a small image: 200.
    Explain,
    /// Not JSON, or JSON of the wrong shape: 400.
    Malformed,
    /// Well-formed JSON with a value out of range: 400.
    OutOfRange,
    /// A body over 64 KiB, with its length declared or sent chunked: 413.
    Oversized,
}

const KINDS: [Kind; 7] = [
    Kind::Render,
    Kind::RenderPng,
    Kind::Stale,
    Kind::Explain,
    Kind::Malformed,
    Kind::OutOfRange,
    Kind::Oversized,
];

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Render => "render (RGBA)",
            Kind::RenderPng => "render (PNG)",
            Kind::Stale => "render, shared page id",
            Kind::Explain => "explain",
            Kind::Malformed => "malformed JSON",
            Kind::OutOfRange => "out-of-range value",
            Kind::Oversized => "oversized body",
        }
    }

    fn allowed(self) -> &'static [u16] {
        match self {
            Kind::Render | Kind::RenderPng | Kind::Explain => &[200],
            Kind::Stale => &[200, 409],
            Kind::Malformed | Kind::OutOfRange => &[400],
            Kind::Oversized => &[413],
        }
    }
}

/// The kind of request `i`: out of every 20, 7 renders, 1 PNG, 2 stale, 1 explain, 3
/// malformed, 4 out of range, 2 oversized.
fn kind_of(i: usize) -> Kind {
    match i % 20 {
        0..=6 => Kind::Render,
        7 => Kind::RenderPng,
        8 | 9 => Kind::Stale,
        10 => Kind::Explain,
        11..=13 => Kind::Malformed,
        14..=17 => Kind::OutOfRange,
        _ => Kind::Oversized,
    }
}

/// A small deterministic generator (splitmix64), so that a failure can be replayed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One POST request: target, extra headers, body, and whether to send it chunked.
struct Req {
    target: String,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
    chunked: bool,
}

fn post(target: &str, body: impl Into<Vec<u8>>) -> Req {
    Req {
        target: target.to_owned(),
        headers: Vec::new(),
        body: body.into(),
        chunked: false,
    }
}

fn valid_state(rng: &mut Rng) -> String {
    let w = 32 + rng.below(33);
    let h = 32 + rng.below(33);
    let ks = rng.unit();
    let n = 1.0 + rng.unit() * 999.0;
    format!(
        r#"{{"scene": "{PHONG_GRID}", "image": {{"width": {w}, "height": {h}}},
            "material": [{{"set": {{"ks": {ks}, "n": {n}}}}}]}}"#
    )
}

const MALFORMED: [&[u8]; 10] = [
    b"{\"scene\": ",
    b"",
    b"not json at all",
    b"{\"scene\": \"figure:phong-grid\",}",
    b"[1, 2, 3]",
    b"{\"scene\": \"figure:phong-grid\", \"lights\": []}",
    b"{\"scene\": 7}",
    b"\xff\xfe{\"scene\": \"\xc3\x28\"}",
    b"{\"scene\": \"figure:phong-grid\", \"image\": {\"width\": 64, \"height\": 64}}}",
    b"{\"scene\": \"figure:phong-grid\", \"material\": [{\"set\": {\"ks\": NaN}}]}",
];

const OUT_OF_RANGE: [&str; 14] = [
    r#""image": {"width": 100000, "height": 64}"#,
    r#""image": {"width": 1e999, "height": 64}"#,
    r#""image": {"width": -5, "height": 64}"#,
    r#""image": {"width": 0, "height": 64}"#,
    r#""image": {"width": 18446744073709551616, "height": 64}"#,
    r#""material": [{"set": {"n": -1}}]"#,
    r#""material": [{"set": {"n": "NaN"}}]"#,
    r#""material": [{"set": {"n": 1e999}}]"#,
    r#""material": [{"set": {"ks": "NaN"}}]"#,
    r#""material": [{"set": {"n": 5000}}]"#,
    r#""shading": {"max_depth": 100}"#,
    r#""light": [{"kind": "point", "position": [0, 0, "inf"]}]"#,
    r#""light": [{"kind": "point", "position": [0, 0, 1e999]}]"#,
    r#""depth_cue": {"front": 10, "back": 5}"#,
];

fn request(i: usize) -> Req {
    let mut rng = Rng(i as u64);
    match kind_of(i) {
        Kind::Render => post("/api/render", valid_state(&mut rng)),
        Kind::RenderPng => post("/api/render?format=png", valid_state(&mut rng)),
        Kind::Stale => {
            let mut r = post("/api/render", valid_state(&mut rng));
            r.headers
                .push(("x-lab-client".into(), "load-test-page".into()));
            r
        }
        Kind::Explain => {
            let (x, y) = (rng.below(32), rng.below(32));
            let body = format!(
                r#"{{"state": {}, "x": {x}, "y": {y}}}"#,
                valid_state(&mut rng)
            );
            post("/api/explain", body)
        }
        Kind::Malformed => {
            let m = MALFORMED[rng.below(MALFORMED.len() as u64) as usize];
            let target = if rng.below(4) == 0 {
                "/api/explain"
            } else {
                "/api/render"
            };
            post(target, m)
        }
        Kind::OutOfRange => {
            let v = OUT_OF_RANGE[rng.below(OUT_OF_RANGE.len() as u64) as usize];
            post(
                "/api/render",
                format!(r#"{{"scene": "{PHONG_GRID}", {v}}}"#),
            )
        }
        Kind::Oversized => {
            // 64 KiB + 1 to 256 KiB: valid JSON but for its size.
            let pad = MAX_BODY + 1 + rng.below(192 * 1024) as usize;
            let body = format!(
                r#"{{"scene": "{PHONG_GRID}", "material": [{{"set": {{"ks": "{}"}}}}]}}"#,
                " ".repeat(pad)
            );
            let mut r = post("/api/render", body);
            r.chunked = rng.below(2) == 0;
            r
        }
    }
}

/// An answer: status, headers (names lowercased), body.
struct Answer {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Answer {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Send `req` on a new connection (`connection: close`) and read the whole answer.
fn send(addr: SocketAddr, req: &Req) -> Result<Answer, String> {
    let mut stream = TcpStream::connect(addr).map_err(|e| format!("connect: {e}"))?;
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .map_err(|e| e.to_string())?;
    let mut head = format!(
        "POST {} HTTP/1.1\r\nhost: {addr}\r\nconnection: close\r\ncontent-type: application/json\r\n",
        req.target
    );
    for (k, v) in &req.headers {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    let mut out = Vec::with_capacity(head.len() + req.body.len() + 64);
    if req.chunked {
        head.push_str("transfer-encoding: chunked\r\n\r\n");
        out.extend_from_slice(head.as_bytes());
        for chunk in req.body.chunks(16 * 1024) {
            out.extend_from_slice(format!("{:x}\r\n", chunk.len()).as_bytes());
            out.extend_from_slice(chunk);
            out.extend_from_slice(b"\r\n");
        }
        out.extend_from_slice(b"0\r\n\r\n");
    } else {
        head.push_str(&format!("content-length: {}\r\n\r\n", req.body.len()));
        out.extend_from_slice(head.as_bytes());
        out.extend_from_slice(&req.body);
    }
    // The server may answer (413) and close before reading all of an oversized body: a failed
    // write is then not an error as long as the answer can be read.
    let wrote = stream.write_all(&out);
    let mut raw = Vec::new();
    let read = stream.read_to_end(&mut raw);
    if raw.is_empty() {
        return Err(format!("no answer (write: {wrote:?}, read: {read:?})"));
    }
    parse_answer(&raw).ok_or_else(|| {
        format!(
            "not an HTTP answer (read: {read:?}): {:?}",
            String::from_utf8_lossy(&raw[..raw.len().min(200)])
        )
    })
}

fn parse_answer(raw: &[u8]) -> Option<Answer> {
    let end = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = std::str::from_utf8(&raw[..end]).ok()?;
    let mut lines = head.split("\r\n");
    let status: u16 = lines.next()?.split(' ').nth(1)?.parse().ok()?;
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_owned()))
        .collect();
    let rest = &raw[end + 4..];
    let chunked = headers
        .iter()
        .any(|(k, v)| k == "transfer-encoding" && v.contains("chunked"));
    let body = if chunked {
        dechunk(rest)?
    } else {
        let len = headers
            .iter()
            .find(|(k, _)| k == "content-length")
            .and_then(|(_, v)| v.parse::<usize>().ok())
            .unwrap_or(rest.len());
        if rest.len() < len {
            return None; // cut short
        }
        rest[..len].to_vec()
    };
    Some(Answer {
        status,
        headers,
        body,
    })
}

fn dechunk(mut rest: &[u8]) -> Option<Vec<u8>> {
    let mut body = Vec::new();
    loop {
        let line_end = rest.windows(2).position(|w| w == b"\r\n")?;
        let size_text = std::str::from_utf8(&rest[..line_end]).ok()?;
        let size = usize::from_str_radix(size_text.split(';').next()?.trim(), 16).ok()?;
        rest = &rest[line_end + 2..];
        if size == 0 {
            return Some(body);
        }
        body.extend_from_slice(rest.get(..size)?);
        rest = rest.get(size + 2..)?;
    }
}

/// Whether `answer` is right for request `i` beyond its status: a frame of the size asked
/// for, a PNG, an explanation, an error message as JSON.
fn check_body(i: usize, answer: &Answer) -> Result<(), String> {
    let kind = kind_of(i);
    match (kind, answer.status) {
        (Kind::Render | Kind::Stale, 200) => {
            let w: usize = answer
                .header("x-image-width")
                .ok_or("no width")?
                .parse()
                .unwrap();
            let h: usize = answer
                .header("x-image-height")
                .ok_or("no height")?
                .parse()
                .unwrap();
            if !(32..=64).contains(&w) || !(32..=64).contains(&h) || answer.body.len() != w * h * 4
            {
                return Err(format!("{w}×{h} frame of {} bytes", answer.body.len()));
            }
        }
        (Kind::RenderPng, 200) => {
            if !answer.body.starts_with(b"\x89PNG\r\n\x1a\n") {
                return Err("not a PNG".into());
            }
        }
        (Kind::Explain, 200) => {
            if !answer.body.starts_with(b"{") {
                return Err("not JSON".into());
            }
        }
        (_, _) => {
            let text = String::from_utf8_lossy(&answer.body);
            if !text.starts_with("{\"error\":\"") {
                return Err(format!("not an error message: {text}"));
            }
        }
    }
    Ok(())
}

/// `VmHWM` and `VmRSS` of process `pid`, in KiB.
fn memory_kib(pid: u32) -> (u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("/proc status");
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .unwrap_or_else(|| panic!("no {name} in /proc/{pid}/status"))
    };
    (field("VmHWM:"), field("VmRSS:"))
}

/// The most the server's peak resident memory (VmHWM) may grow over the load, in KiB, above
/// its resident memory (VmRSS) after the warm-up. Derived from the lab's limits and the
/// server's structure (docs/reliability.md has the same derivation), for 32 requests in flight:
///
/// * per connection, 600 KiB: hyper's read buffer, which grows to at most 8 KiB + 100 × 4 KiB
///   = 408 KiB (hyper's default `max_buf_size`); the body, collected up to the 64 KiB limit
///   and no further; and its parsed forms (JSON values, the TOML document and its text, the
///   patched scene), at most twice the body, 128 KiB;
/// * per render in flight, 384 KiB: the requests cannot set `samples`, and the figure has 1, so
///   a frame of at most 64 × 64 pixels holds one kept hit (40 bytes), the film (16 bytes, PNG
///   only) and the RGBA or PNG bytes (4) a pixel, under 64 bytes, so 256 KiB; and the blocking
///   thread it runs on (tokio starts one per render in flight; the rayon pool does the work),
///   128 KiB of stack and thread state at most;
/// * a margin of 16 MiB for the allocator's per-thread arenas and fragmentation.
///
/// 32 × (600 + 384) KiB + 16,384 KiB = 47,872 KiB (46.75 MiB).
fn memory_bound() -> u64 {
    let per_connection = 408 + 64 + 128;
    let per_render = 256 + 128;
    CONCURRENCY as u64 * (per_connection + per_render) + 16 * 1024
}

/// The most the peak may grow over the second half of the load, in KiB: the allocator's slack
/// only, since the first half already had 32 requests of every kind in flight. Leaking even
/// 1 KiB a request would add about 5 MiB.
const SECOND_HALF_GROWTH: u64 = 4 * 1024;

struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start_lab(args: &[&str]) -> Server {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut child = Command::new(env!("CARGO_BIN_EXE_illum"))
        .arg("--quiet")
        .arg("lab")
        .args(args)
        .current_dir(&repo)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("cannot run illum lab");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .expect("the lab prints its URL");
    let url = line.trim();
    let addr = url
        .strip_prefix("illum lab: http://")
        .and_then(|a| a.strip_suffix('/'))
        .unwrap_or_else(|| panic!("unexpected first line: {url:?}"))
        .parse()
        .unwrap_or_else(|e| panic!("{url:?}: {e}"));
    Server { child, addr }
}

/// The local addresses of listening TCP sockets on `port`, from /proc/net/tcp and tcp6, each
/// address once.
///
/// The kernel writes these tables a page per `read`, walking its socket hash afresh each time:
/// when other sockets come and go between two reads (this binary's other tests start labs of
/// their own, and CI machines run more than one job), a row can be printed twice. One CI run
/// saw `["0100007F", "0100007F"]` that way, so the addresses are compared as a set.
fn listening_on(port: u16) -> Vec<String> {
    let mut found = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let Ok(text) = std::fs::read_to_string(table) else {
            continue;
        };
        for l in text.lines().skip(1) {
            let f: Vec<&str> = l.split_whitespace().collect();
            let (Some(local), Some(&"0A")) = (f.get(1), f.get(3)) else {
                continue;
            };
            if let Some((ip, p)) = local.split_once(':') {
                if u16::from_str_radix(p, 16) == Ok(port) {
                    found.push(ip.to_owned());
                }
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

fn ms(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e3)
}

type Outcome = (Kind, u16, Duration);

/// Send requests `range` from [`CONCURRENCY`] threads, each taking the next request as soon
/// as its last one is answered: their outcomes, the failures, and the wall time.
fn load(addr: SocketAddr, range: std::ops::Range<usize>) -> (Vec<Outcome>, Vec<String>, Duration) {
    let next = Arc::new(AtomicUsize::new(range.start));
    let end = range.end;
    let start = Instant::now();
    let threads: Vec<_> = (0..CONCURRENCY)
        .map(|_| {
            let next = next.clone();
            std::thread::spawn(move || {
                let mut results = Vec::new();
                let mut failures = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= end {
                        break;
                    }
                    let req = request(i);
                    let t = Instant::now();
                    let answer = send(addr, &req);
                    let took = t.elapsed();
                    let kind = kind_of(i);
                    match answer {
                        Ok(a) => {
                            if !kind.allowed().contains(&a.status) {
                                failures.push(format!(
                                    "request {i} ({}): {} {}",
                                    kind.name(),
                                    a.status,
                                    String::from_utf8_lossy(&a.body[..a.body.len().min(300)])
                                ));
                            } else if let Err(e) = check_body(i, &a) {
                                failures.push(format!("request {i} ({}): {e}", kind.name()));
                            }
                            results.push((kind, a.status, took));
                        }
                        Err(e) => failures.push(format!("request {i} ({}): {e}", kind.name())),
                    }
                }
                (results, failures)
            })
        })
        .collect();
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for t in threads {
        let (r, f) = t.join().expect("a client thread panicked");
        results.extend(r);
        failures.extend(f);
    }
    (results, failures, start.elapsed())
}

#[test]
fn the_lab_listens_on_loopback_only_unless_told() {
    for address in ["0.0.0.0", "192.0.2.1", "::"] {
        let o = Command::new(env!("CARGO_BIN_EXE_illum"))
            .args(["lab", "--port", "0", "--address", address])
            .stdin(Stdio::null())
            .output()
            .expect("cannot run illum lab");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{address}: {err}");
        assert!(err.contains("--listen-any"), "{address}: {err}");
        assert!(o.stdout.is_empty(), "{address}: it printed a URL");
    }
}

#[test]
fn ten_thousand_mixed_requests_32_at_a_time() {
    let server = start_lab(&["--port", "0"]);
    let (addr, pid) = (server.addr, server.child.id());
    // Loopback only: the URL, and the socket the kernel has listening.
    assert!(addr.ip().is_loopback(), "{addr}");
    let listening = listening_on(addr.port());
    assert_eq!(listening, ["0100007F"], "listening on {listening:?}");

    // Warm up (the figure is built on first use), then measure from there.
    for i in [0, 7, 10, 11, 14, 18] {
        let a = send(addr, &request(i)).unwrap();
        assert!(kind_of(i).allowed().contains(&a.status), "warm-up {i}");
    }
    let (hwm_before, rss_before) = memory_kib(pid);

    // Two halves, one after the other, 32 at a time in each: the second must not grow the peak
    // past the first's by more than the allocator's slack (a leak per request would).
    let (mut results, mut failures, wall_1) = load(addr, 0..REQUESTS / 2);
    let (hwm_half, rss_half) = memory_kib(pid);
    let (r, f, wall_2) = load(addr, REQUESTS / 2..REQUESTS);
    results.extend(r);
    failures.extend(f);
    let wall = wall_1 + wall_2;
    let (hwm_after, rss_after) = memory_kib(pid);

    // Still alive, still answering.
    let mut server = server;
    assert!(
        server.child.try_wait().unwrap().is_none(),
        "the server exited"
    );
    let a = send(addr, &request(0)).expect("the server answers after the load");
    assert_eq!(a.status, 200);
    check_body(0, &a).unwrap();

    println!(
        "\n{REQUESTS} requests, {CONCURRENCY} at a time, in {:.1} s ({:.0} requests/s)",
        wall.as_secs_f64(),
        REQUESTS as f64 / wall.as_secs_f64()
    );
    println!("| kind | requests | answers | p50 ms | p99 ms | max ms |");
    println!("|---|---|---|---|---|---|");
    for kind in KINDS {
        let mut times: Vec<Duration> = results
            .iter()
            .filter(|r| r.0 == kind)
            .map(|r| r.2)
            .collect();
        if times.is_empty() {
            continue;
        }
        times.sort();
        let mut statuses: Vec<u16> = results
            .iter()
            .filter(|r| r.0 == kind)
            .map(|r| r.1)
            .collect();
        statuses.sort_unstable();
        statuses.dedup();
        let answers: Vec<String> = statuses
            .iter()
            .map(|s| {
                let n = results.iter().filter(|r| r.0 == kind && r.1 == *s).count();
                format!("{n} × {s}")
            })
            .collect();
        println!(
            "| {} | {} | {} | {} | {} | {} |",
            kind.name(),
            times.len(),
            answers.join(", "),
            ms(percentile(&times, 0.50)),
            ms(percentile(&times, 0.99)),
            ms(*times.last().unwrap())
        );
    }
    let bound = memory_bound();
    let growth = hwm_after.saturating_sub(rss_before);
    let second_half = hwm_after.saturating_sub(hwm_half);
    println!(
        "server memory (KiB): VmRSS {rss_before} after the warm-up, {rss_half} after the first \
         half, {rss_after} at the end; VmHWM {hwm_before}, {hwm_half}, {hwm_after}"
    );
    println!(
        "peak growth {growth} KiB (bound {bound} KiB), over the second half {second_half} KiB \
         (bound {SECOND_HALF_GROWTH} KiB)"
    );

    assert!(
        failures.is_empty(),
        "{} of {REQUESTS} requests failed, the first ones:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
    assert_eq!(results.len(), REQUESTS);
    assert!(
        growth <= bound,
        "the server's peak RSS grew by {growth} KiB, more than {bound} KiB"
    );
    assert!(
        second_half <= SECOND_HALF_GROWTH,
        "the server's peak RSS grew by {second_half} KiB over the second half, more than \
         {SECOND_HALF_GROWTH} KiB: memory kept per request?"
    );
}

/// `illum lab` with at most `fds` file descriptors (`ulimit -n`), as [`start_lab`] starts it.
fn start_lab_with_fds(fds: u32) -> Server {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let script = format!("ulimit -n {fds} && exec \"$0\" --quiet lab --port 0",);
    let mut child = Command::new("sh")
        .args(["-c", &script, env!("CARGO_BIN_EXE_illum")])
        .current_dir(&repo)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("cannot run sh");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .expect("the lab prints its URL");
    let addr = line
        .trim()
        .strip_prefix("illum lab: http://")
        .and_then(|a| a.strip_suffix('/'))
        .unwrap_or_else(|| panic!("unexpected first line: {line:?}"))
        .parse()
        .unwrap();
    Server { child, addr }
}

/// GET `/` on a new connection; the status line and how long the answer took.
fn get_page(addr: SocketAddr, host: &str) -> (String, Duration) {
    let start = Instant::now();
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "GET / HTTP/1.1\r\nhost: {host}\r\nconnection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = Vec::new();
    let _ = s.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer);
    let status = text.lines().next().unwrap_or("").to_owned();
    (status, start.elapsed())
}

#[test]
fn issue_24_the_lab_answers_its_page_while_idle_connections_exhaust_its_descriptors() {
    // Four times as many idle (or half-sent) connections as the server has descriptors; the
    // kernel completes the handshakes it cannot accept. Before the fix the runtime panicked
    // ("timers are disabled") as soon as accept failed. .ci/checks/lab-idle.sh runs this at
    // the issue's scale: 2,000 connections at ulimit -n 1024.
    const FDS: u32 = 128;
    let mut server = start_lab_with_fds(FDS);
    let addr = server.addr;
    let mut held = Vec::new();
    for i in 0..4 * FDS as usize {
        let Ok(mut s) = TcpStream::connect(addr) else {
            break; // our own descriptors, or the kernel's backlog: enough
        };
        if i % 2 == 1 {
            // Half a header, never finished.
            let _ = s.write_all(b"GET / HTTP/1.1\r\nhost: 127.0.0.1\r\n");
        }
        held.push(s);
    }
    assert!(
        held.len() >= 2 * FDS as usize,
        "only {} connections",
        held.len()
    );
    std::thread::sleep(Duration::from_millis(300));
    let (status, took) = get_page(addr, &addr.to_string());
    assert_eq!(
        status,
        "HTTP/1.1 200 OK",
        "with {} connections held",
        held.len()
    );
    assert!(took < Duration::from_secs(1), "the page took {took:?}");
    // A foreign Host is refused, also under load.
    let (status, _) = get_page(addr, "evil.example");
    assert_eq!(status, "HTTP/1.1 403 Forbidden");
    assert!(server.child.try_wait().unwrap().is_none(), "the lab died");
    drop(held);
}
