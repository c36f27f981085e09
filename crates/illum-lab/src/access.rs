//! Who may use the lab: requests that name the lab itself, and with `--listen-any` only those
//! that carry the launch's token.
//!
//! A web page the user visits can send requests to `http://127.0.0.1:8000` (cross-site request
//! forgery), and by DNS rebinding (a name of the attacker's that resolves to 127.0.0.1) even
//! read the answers. Both show in the request: a browser always sends the `Host` it connected
//! to, and an `Origin` with every cross-origin POST. So:
//!
//! * **`Host`** must be the lab's own address: `127.0.0.1`, `localhost` or `[::1]` with the
//!   port it listens on, or the `--address` it was given (without a port only on port 80).
//!   A request without `Host` (not a browser's: HTTP/1.0 tools) passes this check.
//! * **`Origin`**, when sent, must be `http://` and one of those hosts.
//! * Listening on every address (`--listen-any` without `--address`), the names the machine is
//!   reached by cannot be listed: any `Host` is let through, an `Origin` must be that `Host`
//!   (same origin), and every request must carry the **token** printed in the URL, as Jupyter
//!   does. The page's URL carries it as `?token=…`; the answer sets it as a cookie
//!   (`SameSite=Strict`, so other sites' requests do not carry it), which the page's own
//!   requests then send. A tool may send it as `x-lab-token` instead. `--listen-any` with an
//!   `--address` checks the host as above and asks for the token too.
//!
//! Anything else is answered `403` with a message saying what was expected.

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

/// What the lab accepts: its hosts, and its token when it has one.
#[derive(Clone, Debug)]
pub(crate) struct Access {
    /// The `Host` values that name the lab (lower case).
    hosts: Vec<String>,
    /// Any `Host` (listening on every address); the token then guards it.
    any_host: bool,
    /// The launch's token, with `--listen-any`.
    token: Option<String>,
    /// The cookie that carries the token (per port: cookies do not tell ports apart).
    cookie: String,
}

/// Bytes of randomness in a token (128 bits).
const TOKEN_BYTES: usize = 16;

impl Access {
    /// The access of a lab listening on `bound`, given `--address` `address` and
    /// `--listen-any` `listen_any`.
    pub(crate) fn new(bound: SocketAddr, address: Option<IpAddr>, listen_any: bool) -> Access {
        let port = bound.port();
        let mut names: Vec<String> = vec!["127.0.0.1".into(), "localhost".into(), "[::1]".into()];
        let mut any_host = false;
        match (address, listen_any) {
            (Some(ip), _) if !ip.is_unspecified() => names.push(host_of(ip)),
            (_, true) => any_host = true,
            _ => {}
        }
        let mut hosts: Vec<String> = names.iter().map(|n| format!("{n}:{port}")).collect();
        if port == 80 {
            hosts.extend(names);
        }
        Access {
            hosts,
            any_host,
            token: listen_any.then(new_token),
            cookie: format!("illum-lab-token-{port}"),
        }
    }

    /// The launch's token, if it needs one.
    pub(crate) fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// Why a request with these headers and this query may not use the lab, or `None`.
    pub(crate) fn refusal(&self, headers: &HeaderMap, query: Option<&str>) -> Option<String> {
        let host = match headers.get(header::HOST).map(HeaderValue::to_str) {
            None => None,
            Some(Ok(h)) => Some(h.to_ascii_lowercase()),
            Some(Err(_)) => return Some("the Host header is not text".into()),
        };
        if let Some(h) = &host {
            if !self.any_host && !self.hosts.contains(h) {
                return Some(format!(
                    "Host `{h}` does not name this lab: expected {}",
                    self.hosts.join(", ")
                ));
            }
        }
        if let Some(origin) = headers.get(header::ORIGIN) {
            let origin = origin.to_str().unwrap_or("?").to_ascii_lowercase();
            let ok = match origin.strip_prefix("http://") {
                Some(o) if self.any_host => host.as_deref() == Some(o),
                Some(o) => self.hosts.iter().any(|h| h == o),
                None => false,
            };
            if !ok {
                return Some(format!(
                    "Origin `{origin}` is another site: the lab answers its own page only"
                ));
            }
        }
        let token = self.token.as_deref()?;
        let given = query
            .and_then(|q| query_value(q, "token"))
            .or_else(|| header_text(headers, "x-lab-token"))
            .or_else(|| cookie_value(headers, &self.cookie));
        match given {
            Some(t) if same(t.as_bytes(), token.as_bytes()) => None,
            Some(_) => Some("the token is wrong: open the URL `illum lab` printed".into()),
            None => Some(
                "this lab listens beyond this machine and needs its token: open the URL \
                 `illum lab` printed (…/?token=…)"
                    .into(),
            ),
        }
    }

    /// The `set-cookie` value that hands the token to the page, when the request brought it
    /// in its query.
    fn cookie_for(&self, query: Option<&str>) -> Option<HeaderValue> {
        let token = self.token.as_deref()?;
        query.and_then(|q| query_value(q, "token"))?;
        HeaderValue::from_str(&format!(
            "{}={token}; Path=/; HttpOnly; SameSite=Strict",
            self.cookie
        ))
        .ok()
    }
}

/// The middleware: a request that may not use the lab gets `403` and why.
pub(crate) async fn guard(State(access): State<Arc<Access>>, req: Request, next: Next) -> Response {
    let query = req.uri().query().map(str::to_owned);
    if let Some(why) = access.refusal(req.headers(), query.as_deref()) {
        let body = serde_json::json!({ "error": why }).to_string();
        return (
            StatusCode::FORBIDDEN,
            [(header::CONTENT_TYPE, "application/json")],
            Body::from(body),
        )
            .into_response();
    }
    let mut response = next.run(req).await;
    if let Some(cookie) = access.cookie_for(query.as_deref()) {
        response.headers_mut().insert(header::SET_COOKIE, cookie);
    }
    response
}

/// `ip` as a URL's host: IPv6 in brackets.
fn host_of(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

fn header_text<'h>(headers: &'h HeaderMap, name: &str) -> Option<&'h str> {
    headers.get(name).and_then(|v| v.to_str().ok())
}

/// `key`'s value in a query string (`a=1&token=…`); tokens are hex, so no decoding.
fn query_value<'q>(query: &'q str, key: &str) -> Option<&'q str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

/// The value of cookie `name` in the `cookie` headers.
fn cookie_value<'h>(headers: &'h HeaderMap, name: &str) -> Option<&'h str> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|c| c.trim().split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

/// Equal, in a time that does not depend on where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// A fresh token: 128 bits from the system's random source, in hex.
fn new_token() -> String {
    use std::io::Read;
    let mut bytes = [0u8; TOKEN_BYTES];
    let from_system = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .is_ok();
    if !from_system {
        // No /dev/urandom: std's per-process random hash keys, mixed with the time.
        use std::hash::{BuildHasher, Hasher};
        for chunk in bytes.chunks_mut(8) {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u128(
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos()),
            );
            chunk.copy_from_slice(&h.finish().to_le_bytes()[..chunk.len()]);
        }
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(*k, HeaderValue::from_str(v).unwrap());
        }
        h
    }

    fn loopback() -> Access {
        Access::new("127.0.0.1:8123".parse().unwrap(), None, false)
    }

    #[test]
    fn issue_24_a_foreign_host_or_origin_is_refused() {
        let a = loopback();
        for ok in [
            &[("host", "127.0.0.1:8123")][..],
            &[
                ("host", "localhost:8123"),
                ("origin", "http://localhost:8123"),
            ],
            &[("host", "[::1]:8123"), ("origin", "http://127.0.0.1:8123")],
            &[("host", "LOCALHOST:8123")],
            &[],
        ] {
            assert_eq!(a.refusal(&headers(ok), None), None, "{ok:?}");
        }
        for bad in [
            &[("host", "evil.example")][..],
            &[("host", "evil.example:8123")],
            &[("host", "127.0.0.1:8124")],
            &[("host", "127.0.0.1")],
            &[
                ("host", "127.0.0.1:8123"),
                ("origin", "http://evil.example"),
            ],
            &[("host", "127.0.0.1:8123"), ("origin", "null")],
            &[
                ("host", "127.0.0.1:8123"),
                ("origin", "https://127.0.0.1:8123"),
            ],
            &[("origin", "http://evil.example")],
        ] {
            let why = a.refusal(&headers(bad), None);
            assert!(why.is_some(), "{bad:?} is let through");
        }
        assert_eq!(a.token(), None, "no token on loopback");
        let why = a
            .refusal(&headers(&[("host", "evil.example")]), None)
            .unwrap();
        assert_eq!(
            why,
            "Host `evil.example` does not name this lab: expected 127.0.0.1:8123, \
             localhost:8123, [::1]:8123"
        );
    }

    #[test]
    fn issue_24_the_address_given_is_a_host_of_the_lab() {
        let a = Access::new(
            "192.0.2.1:80".parse().unwrap(),
            Some("192.0.2.1".parse().unwrap()),
            true,
        );
        let token = a.token().unwrap().to_owned();
        let with = |h: &'static str| headers(&[("host", h), ("x-lab-token", &token)]);
        assert_eq!(a.refusal(&with("192.0.2.1"), None), None);
        assert_eq!(a.refusal(&with("192.0.2.1:80"), None), None);
        assert!(a.refusal(&with("evil.example"), None).is_some());
        let v6 = Access::new(
            "[::1]:9000".parse().unwrap(),
            Some("::1".parse().unwrap()),
            false,
        );
        assert_eq!(v6.refusal(&headers(&[("host", "[::1]:9000")]), None), None);
    }

    #[test]
    fn issue_24_listen_any_needs_the_launch_token() {
        let a = Access::new("0.0.0.0:8000".parse().unwrap(), None, true);
        let token = a.token().unwrap().to_owned();
        assert_eq!(token.len(), 2 * TOKEN_BYTES);
        assert!(token.bytes().all(|b| b.is_ascii_hexdigit()));
        let other = Access::new("0.0.0.0:8000".parse().unwrap(), None, true);
        assert_ne!(other.token(), a.token(), "a token per launch");
        let host = ("host", "myhost:8000");
        assert!(a.refusal(&headers(&[host]), None).is_some());
        assert!(a.refusal(&headers(&[host]), Some("token=0000")).is_some());
        assert_eq!(
            a.refusal(&headers(&[host]), Some(&format!("token={token}"))),
            None
        );
        let cookie = format!("a=b; illum-lab-token-8000={token}");
        assert_eq!(
            a.refusal(&headers(&[host, ("cookie", &cookie)]), None),
            None
        );
        assert_eq!(
            a.refusal(&headers(&[host, ("x-lab-token", &token)]), None),
            None
        );
        // Any host, but the origin must be that host.
        let cross = headers(&[
            host,
            ("x-lab-token", &token),
            ("origin", "http://evil.example"),
        ]);
        assert!(a.refusal(&cross, None).is_some());
        let same = headers(&[
            host,
            ("x-lab-token", &token),
            ("origin", "http://myhost:8000"),
        ]);
        assert_eq!(a.refusal(&same, None), None);
        let set = a.cookie_for(Some(&format!("token={token}"))).unwrap();
        assert_eq!(
            set.to_str().unwrap(),
            format!("illum-lab-token-8000={token}; Path=/; HttpOnly; SameSite=Strict")
        );
    }
}
