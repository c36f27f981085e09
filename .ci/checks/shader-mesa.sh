#!/usr/bin/env bash
# Live check of `illum shader` in Mesa (OSMesa, llvmpipe, 4.5 core profile): every target
# (GLSL 3.30, 1.20, ES 1.00, ES 3.00 through the core profile's ES compatibility, and WGSL
# through naga's GLSL) compiled, checked by glslangValidator for its declared version, and
# run on fresh random states of tools/gl-reference/gen_cases.py (plain and --extended: colour
# material, modelview, GL_NORMALIZE/GL_RESCALE_NORMAL), with a seed other than the fixtures'
# (20240611, 20260101); the colours read back from a float buffer must equal Mesa's
# fixed-function colours within 5e-5, --uniforms per vertex and per fragment, --bake, and
# --match mesa on the documented deviations. Then the scene check: `illum shader
# scenes/phong-grid.toml` drawn by llvmpipe against `illum render --backend raster` (at least
# 99.9 % of the pixels within 1/255), and the 4-light bunny's emitted shader against
# tools/bench/llvmpipe_bunny.py's hand-written one.
#
# Installs what is missing: libosmesa6 and glslang-tools (apt-get), the Python packages of
# tools/gl-reference/requirements.txt (pip; into a virtual environment under the cargo target
# directory when the system Python refuses or lacks pip). Works from a clean clone, as root,
# with CI=true and no stdin. The checks take 74-92 s on this 2-core machine (shared with other
# builds); the first run also builds the wgsl_to_glsl example (naga) in release, 3-4 minutes
# more, while the release `illum` is already there from gl-mesa.sh.
#
# Environment: SHADER_MESA_SEED (default 20260420), SHADER_MESA_CASES (default 40 plain + 40
# extended), SHADER_MESA_BAKE (default 15), PYTHON (default python3), KEEP=1.
set -euo pipefail
cd "$(dirname "$0")/../.."
exec </dev/null
export DEBIAN_FRONTEND=noninteractive PIP_NO_INPUT=1 PIP_DISABLE_PIP_VERSION_CHECK=1
export PYOPENGL_PLATFORM=osmesa

seed=${SHADER_MESA_SEED:-20260420}
cases=${SHADER_MESA_CASES:-40}
bake=${SHADER_MESA_BAKE:-15}
if [ "$seed" = 20240611 ] || [ "$seed" = 20260101 ]; then
  echo "shader-mesa: seed $seed is a fixture's; pick another" >&2
  exit 2
fi

CHECK=shader-mesa
# shellcheck source=../lib.sh
. .ci/lib.sh

have_osmesa() {
  { ldconfig -p 2>/dev/null || /sbin/ldconfig -p 2>/dev/null || true; } | grep -q 'libOSMesa\.so'
}
missing=()
have_osmesa || missing+=(libosmesa6)
command -v glslangValidator >/dev/null 2>&1 || missing+=(glslang-tools)
py=${PYTHON:-python3}
command -v "$py" >/dev/null 2>&1 || missing+=(python3 python3-venv)
if [ ${#missing[@]} -gt 0 ]; then
  echo "shader-mesa: installing ${missing[*]}"
  apt_install "${missing[@]}"
fi

reqs=tools/gl-reference/requirements.txt
pinned_ok() {
  "$1" - "$reqs" <<'PYEOF' >/dev/null 2>&1
import sys
from importlib.metadata import version
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if line:
        name, want = line.split("==")
        assert version(name) == want, (name, version(name), want)
import OpenGL, numpy
PYEOF
}
if ! pinned_ok "$py"; then
  venv=$(cargo_target_dir)/gl-reference-venv
  if [ -x "$venv/bin/python" ] && pinned_ok "$venv/bin/python"; then
    py=$venv/bin/python
  elif ! "$py" -m pip install -q -r "$reqs" 2>/dev/null || ! pinned_ok "$py"; then
    # Debian's Python is externally managed (PEP 668): use a virtual environment.
    if [ ! -x "$venv/bin/python" ]; then
      "$py" -m venv "$venv" 2>/dev/null || { apt_install python3-venv && "$py" -m venv "$venv"; }
    fi
    "$venv/bin/python" -m pip install -q -r "$reqs"
    py=$venv/bin/python
  fi
fi
pinned_ok "$py" || { echo "shader-mesa: cannot get the packages of $reqs for $py" >&2; exit 1; }
glslangValidator --version | head -1

cargo build --release --quiet --bin illum
cargo build --release --quiet -p illum --example wgsl_to_glsl
target=$(cargo_target_dir)
illum=$target/release/illum
naga=$target/release/examples/wgsl_to_glsl

start=$(date +%s)
PYTHON=$py SEED=$seed CASES=$cases BAKE=$bake TOL=5e-5 \
  tools/gl-reference/shader-live.sh "$illum" "$naga"

work=$(mktemp -d)
if [ "${KEEP:-0}" = 1 ]; then echo "work directory: $work"; else trap 'rm -rf "$work"' EXIT; fi
"$illum" render scenes/phong-grid.toml --backend raster -o "$work/grid-raster.png" --quiet
"$py" tools/gl-reference/scene_check.py --illum "$illum" scenes/phong-grid.toml \
  -o "$work/grid-gl.png" --compare "$work/grid-raster.png" --tol 1 --min-share 0.999
"$py" tools/gl-reference/scene_check.py --illum "$illum" --target wgsl --naga "$naga" \
  scenes/phong-grid.toml -o "$work/grid-wgsl.png" --compare "$work/grid-raster.png" \
  --tol 1 --min-share 0.999
bunny=benches/scenes/bunny-4lights-1080p.toml
"$py" tools/bench/llvmpipe_bunny.py --child "$bunny" --frames 1 -o "$work/bunny-hand.png" >/dev/null
"$py" tools/gl-reference/scene_check.py --illum "$illum" "$bunny" -o "$work/bunny-gl.png" \
  --compare "$work/bunny-hand.png" --tol 1 --min-share 0.999
echo "shader-mesa: ok in $(($(date +%s) - start)) s"
