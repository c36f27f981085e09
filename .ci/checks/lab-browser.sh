#!/usr/bin/env bash
# End-to-end check of `illum lab` in headless Chromium: tests/browser/lab.test.mjs (node's test
# runner, playwright-core driving Debian's chromium) against a release `illum lab` started here
# on a free loopback port. Screenshots land in tests/browser/screenshots/ (not committed).
#
# Installs what is missing: chromium (apt-get, only if /usr/bin/chromium is absent), node and
# npm (apt-get, only if absent), and the pinned playwright-core (npm ci; it downloads no
# browser). Works from a clean clone, as root, with CI=true and no stdin.
#
# Environment: CHROMIUM (default /usr/bin/chromium), LAB_FRAMES (frames timed, default 40).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
exec </dev/null
export DEBIAN_FRONTEND=noninteractive PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm_config_fund=false npm_config_audit=false

CHECK=lab-browser
# shellcheck source=../lib.sh
. .ci/lib.sh

chromium_bin=${CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium_bin" ]; then
  echo "lab-browser: installing chromium"
  apt_install chromium
fi
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "lab-browser: installing nodejs and npm"
  apt_install nodejs npm
fi
node_major=$(node -p 'process.versions.node.split(".")[0]')
if [ "$node_major" -lt 20 ]; then
  echo "lab-browser: node $(node --version) is too old: playwright-core needs node 20 or newer" >&2
  exit 1
fi

(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)

cargo build --release --quiet --bin illum
illum=$(cargo_target_dir)/release/illum

log=$(mktemp)
"$illum" lab --port 0 --quiet >"$log" 2>&1 &
server=$!
cleanup() {
  kill "$server" 2>/dev/null || true
  wait "$server" 2>/dev/null || true
  rm -f "$log"
}
trap cleanup EXIT

url=
for _ in $(seq 1 100); do
  url=$(grep -o 'http://[^ ]*' "$log" | head -n 1 || true)
  [ -n "$url" ] && break
  if ! kill -0 "$server" 2>/dev/null; then
    echo "lab-browser: illum lab exited:" >&2
    cat "$log" >&2
    exit 1
  fi
  sleep 0.1
done
if [ -z "$url" ]; then
  echo "lab-browser: illum lab printed no URL in 10 s:" >&2
  cat "$log" >&2
  exit 1
fi
# The port is bound when the URL is printed; check that the page answers.
for _ in $(seq 1 50); do
  if node -e "fetch(process.argv[1]).then(r => process.exit(r.ok ? 0 : 1), () => process.exit(1))" "$url"; then
    break
  fi
  sleep 0.1
done
echo "lab-browser: illum lab at $url"

start=$(date +%s)
(cd tests/browser && LAB_URL=$url CHROMIUM=$chromium_bin node --test lab.test.mjs)
echo "lab-browser: ok in $(($(date +%s) - start)) s"
