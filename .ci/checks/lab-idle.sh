#!/usr/bin/env bash
# Issue 24's reproduction of the lab's descriptor exhaustion, at its scale: `illum lab` under
# `ulimit -n 1024`, 2,000 idle and half-sent connections held open against it, then the page
# must be answered within 1 s, a foreign Host refused with 403, and the server still running.
# (crates/illum-cli/tests/lab_load.rs runs the same at a tenth of the scale.) Needs python3,
# which raises its own descriptor limit for the 2,000 sockets. About 5 s.
set -euo pipefail
cd "$(dirname "$0")/../.."
CHECK=lab-idle
# shellcheck source=../lib.sh
. .ci/lib.sh
if ! command -v python3 >/dev/null 2>&1; then
  echo "lab-idle: no python3; skipping"
  exit 0
fi
cargo build -q --release -p illum-cli
illum=$(cargo_target_dir)/release/illum
out=$(mktemp)
(ulimit -n 1024 && exec "$illum" --quiet lab --port 0 >"$out") &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; rm -f "$out"' EXIT
for _ in $(seq 100); do
  grep -q 'http://' "$out" && break
  sleep 0.05
done
url=$(sed -n 's|^illum lab: \(http://[^ ]*\)$|\1|p' "$out")
[ -n "$url" ] || { echo "lab-idle: the lab printed no URL" >&2; exit 1; }
python3 - "$url" <<'PY'
import resource, socket, sys, time
url = sys.argv[1]
host, port = url[len("http://"):].rstrip("/").rsplit(":", 1)
port = int(port)
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (min(max(soft, 4096), hard), hard))
held = []
for i in range(2000):
    s = socket.create_connection((host, port), timeout=5)
    if i % 2:
        s.sendall(b"GET / HTTP/1.1\r\nhost: 127.0.0.1\r\n")
    held.append(s)
time.sleep(0.5)
def get(h):
    t = time.monotonic()
    s = socket.create_connection((host, port), timeout=10)
    s.sendall(b"GET / HTTP/1.1\r\nhost: %s\r\nconnection: close\r\n\r\n" % h.encode())
    data = b""
    while chunk := s.recv(65536):
        data += chunk
    return data.split(b"\r\n", 1)[0].decode(), time.monotonic() - t
status, took = get(f"{host}:{port}")
print(f"lab-idle: 2000 connections held at ulimit -n 1024: the page answered {status!r} in {took * 1e3:.0f} ms")
assert status == "HTTP/1.1 200 OK" and took < 1.0, (status, took)
status, _ = get("evil.example")
print(f"lab-idle: Host evil.example: {status!r}")
assert status == "HTTP/1.1 403 Forbidden", status
PY
kill -0 "$pid" || { echo "lab-idle: the lab died" >&2; exit 1; }
echo "lab-idle: the lab is still running"
