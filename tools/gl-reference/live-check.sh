#!/usr/bin/env bash
# Live conformance check of `illum shade` against Mesa on fresh random cases.
#   tools/gl-reference/live-check.sh ILLUM_BIN
# Environment: SEED (default 1), CASES (default 200), VERTICES (default 10), TOL (default 5e-5),
# PYTHON (default python3), KEEP=1 keeps the work directory.
# Needs libosmesa6 and requirements.txt installed (the CI script installs them; this installs nothing).
# Exit status: that of compare.py (0 ok, 1 above tolerance, 2 files do not line up), or the
# failing step's.
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 ILLUM_BIN" >&2
  exit 2
fi
illum=$1
here=$(cd "$(dirname "$0")" && pwd)
py=${PYTHON:-python3}
export PYOPENGL_PLATFORM=osmesa
seed=${SEED:-1}
cases=${CASES:-200}
verts=${VERTICES:-10}
tol=${TOL:-5e-5}
work=$(mktemp -d)
if [ "${KEEP:-0}" = 1 ]; then
  echo "work directory: $work"
else
  trap 'rm -rf "$work"' EXIT
fi

echo "live check: seed $seed, $cases cases x $verts vertices, tolerance $tol"
"$py" "$here/gen_cases.py" --seed "$seed" --cases "$cases" --vertices "$verts" -o "$work/c.json"
"$py" "$here/gl_reference.py" "$work/c.json" -o "$work/mesa.json"
"$illum" shade "$work/c.json" > "$work/illum.json"
"$py" "$here/compare.py" "$work/mesa.json" "$work/illum.json" --tol "$tol" --top 5
