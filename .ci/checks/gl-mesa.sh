#!/usr/bin/env bash
# Live OpenGL conformance check: `illum shade` against Mesa (OSMesa, llvmpipe) on fresh random
# cases, with a seed other than the committed fixture's (20240611). Fails if any channel of any
# vertex differs by more than 5e-5. The generator already steers away from the documented Mesa
# deviations (tools/gl-reference/DEVIATIONS.md), so nothing is excluded here.
#
# Installs what is missing: libosmesa6 (apt-get, only if libOSMesa is absent) and the Python
# packages of tools/gl-reference/requirements.txt (pip; into a virtual environment under
# target/ when the system Python refuses or lacks pip). Works from a clean clone, as root, with
# CI=true and no stdin.
#
# Environment: GL_MESA_SEED (default 20250417), GL_MESA_CASES (default 150), PYTHON (default
# python3), KEEP=1 keeps the work files.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
exec </dev/null
export DEBIAN_FRONTEND=noninteractive PIP_NO_INPUT=1 PIP_DISABLE_PIP_VERSION_CHECK=1
export PYOPENGL_PLATFORM=osmesa

seed=${GL_MESA_SEED:-20250417}
cases=${GL_MESA_CASES:-150}
if [ "$seed" = 20240611 ]; then
  echo "gl-mesa: seed $seed is the fixture's; pick another" >&2
  exit 2
fi

CHECK=gl-mesa
# shellcheck source=../lib.sh
. .ci/lib.sh

have_osmesa() {
  { ldconfig -p 2>/dev/null || /sbin/ldconfig -p 2>/dev/null || true; } | grep -q 'libOSMesa\.so'
}

if ! have_osmesa; then
  echo "gl-mesa: installing libosmesa6"
  apt_install libosmesa6
fi

py=${PYTHON:-python3}
if ! command -v "$py" >/dev/null 2>&1; then
  echo "gl-mesa: installing python3"
  apt_install python3 python3-venv
fi

reqs=tools/gl-reference/requirements.txt
pinned_ok() {
  "$1" - "$reqs" <<'EOF' >/dev/null 2>&1
import sys
from importlib.metadata import version
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if line:
        name, want = line.split("==")
        assert version(name) == want, (name, version(name), want)
import OpenGL, numpy
EOF
}

if ! pinned_ok "$py"; then
  if ! "$py" -m pip install -q -r "$reqs" || ! pinned_ok "$py"; then
    # Debian's Python is externally managed (PEP 668): use a virtual environment.
    venv=$(cargo_target_dir)/gl-reference-venv
    if [ ! -x "$venv/bin/python" ]; then
      "$py" -m venv "$venv" 2>/dev/null || { apt_install python3-venv && "$py" -m venv "$venv"; }
    fi
    "$venv/bin/python" -m pip install -q -r "$reqs"
    py=$venv/bin/python
  fi
fi
pinned_ok "$py" || { echo "gl-mesa: cannot get the packages of $reqs for $py" >&2; exit 1; }
"$py" tools/gl-reference/gl_reference.py --version

cargo build --release --quiet --bin illum
illum=$(cargo_target_dir)/release/illum

start=$(date +%s)
PYTHON=$py SEED=$seed CASES=$cases VERTICES=10 TOL=5e-5 \
  tools/gl-reference/live-check.sh "$illum"
echo "gl-mesa: ok in $(($(date +%s) - start)) s"

# Textures: llvmpipe draws the texture-quad fixture again here (GL_LINEAR_MIPMAP_LINEAR), and
# illum's render of the same scene must agree with that fresh picture within the bounds
# crates/illum/tests/texture_peer.rs holds on the committed one.
start=$(date +%s)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp crates/illum/tests/fixtures/texture-quad/{checker.png,quad.obj,scene.toml} "$work/"
"$py" tools/gl-reference/texture_quad.py --out "$work" --ss 1 >/dev/null
"$illum" render "$work/scene.toml" -o "$work/illum.png" --quiet
bounds=crates/illum/tests/fixtures/texture-quad/bounds.json
bands=$("$py" -c 'import json, sys
bands = json.load(open(sys.argv[1]))["bands"]
print(",".join("%s:%d:%d" % (b["name"], b["rows"][0], b["rows"][1]) for b in bands if b["name"] != "all covered"))' "$bounds")
"$py" tools/gl-reference/texture_quad_compare.py "$work/illum.png" --gl "$work/gl.png" \
  --bands "$bands" --json >"$work/compare.json"
"$py" - "$work/compare.json" "$bounds" <<'PY'
import json, sys
measured = json.load(open(sys.argv[1]))
bounds = json.load(open(sys.argv[2]))["bands"]
by_name = {b["name"]: b for b in measured["bands"] + [measured["all"]]}
ok = measured["coverage_mismatch"] == 0
print(f"gl-mesa: textures, coverage mismatch {measured['coverage_mismatch']} pixels")
for b in bounds:
    m = by_name[b["name"]]
    good = m["mean_abs"] <= b["mean"] and m["max_abs"] <= b["max"]
    ok &= good
    print(f"gl-mesa: textures, {b['name']:<12} mean {m['mean_abs']:.2f} (bound {b['mean']}), "
          f"max {m['max_abs']} (bound {b['max']}){'' if good else '  FAILED'}")
sys.exit(0 if ok else 1)
PY
echo "gl-mesa: textures compared in $(($(date +%s) - start)) s"
