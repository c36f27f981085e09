#!/usr/bin/env bash
# Bounded fuzzing: each cargo-fuzz target of fuzz/ (scene, mtl, obj, shade, lab_request) for FUZZ_SECONDS
# (default 30) from a corpus seeded by fuzz/seed-corpus.sh. Needs a nightly toolchain and
# cargo-fuzz: without nightly it prints a notice and exits 0; with nightly but no cargo-fuzz it
# installs it (`cargo install cargo-fuzz --locked --debug`, under a minute on 2 cores) unless
# FUZZ_INSTALL=0, in which case it skips with a notice.
#
# A crash fails the check; libFuzzer's reproducer is left in fuzz/artifacts/<target>/. Turn it
# into a regression file under crates/illum/tests/regressions/ (see docs/reliability.md).
#
# Environment: FUZZ_SECONDS (per target), FUZZ_TARGETS (default: all five), FUZZ_LOG (a folder
# to keep each target's libFuzzer output in).
set -euo pipefail
cd "$(dirname "$0")/../.."
exec </dev/null

seconds=${FUZZ_SECONDS:-30}
targets=${FUZZ_TARGETS:-scene mtl obj shade lab_request}

if ! rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
  echo "fuzz: no nightly toolchain installed; skipping the fuzz targets (rustup toolchain install nightly to run them)"
  exit 0
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  if [ "${FUZZ_INSTALL:-1}" = 0 ]; then
    echo "fuzz: cargo-fuzz is not installed and FUZZ_INSTALL=0; skipping the fuzz targets"
    exit 0
  fi
  # A debug build: cargo-fuzz only runs cargo, and its release build took two of CI's
  # minutes on every clean machine.
  echo "fuzz: installing cargo-fuzz (cargo install cargo-fuzz --locked --debug)"
  if ! cargo install cargo-fuzz --locked --debug; then
    echo "fuzz: cargo-fuzz could not be installed; skipping the fuzz targets"
    exit 0
  fi
fi

bash fuzz/seed-corpus.sh
echo "fuzz: building the targets"
(cd fuzz && cargo +nightly fuzz build)
status=0
for t in $targets; do
  log=$(mktemp)
  echo "fuzz: $t for ${seconds}s"
  case $t in
    scene) dict=(-dict=dicts/scene.dict) ;;
    obj | mtl) dict=(-dict=dicts/obj.dict) ;;
    lab_request) dict=(-dict=dicts/lab_request.dict) ;;
    *) dict=() ;;
  esac
  if (cd fuzz && cargo +nightly fuzz run "$t" "corpus/$t" -- \
        -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 -max_len=65536 \
        -print_final_stats=1 "${dict[@]}") >"$log" 2>&1; then
    runs=$(sed -n 's/^Done \([0-9]*\) runs in.*/\1/p' "$log" | tail -n 1)
    echo "fuzz: $t: ${runs:-?} inputs, no crash"
  else
    echo "fuzz: $t FAILED; the end of its output:"
    tail -n 60 "$log"
    status=1
  fi
  if [ -n "${FUZZ_LOG:-}" ]; then
    mkdir -p "$FUZZ_LOG" && cp "$log" "$FUZZ_LOG/$t.log"
  fi
  rm -f "$log"
done
exit $status
