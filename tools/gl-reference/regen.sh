#!/usr/bin/env bash
# Regenerate the OpenGL reference fixtures in tests/fixtures/gl/ with Mesa (OSMesa).
# Needs libosmesa6 and the packages in requirements.txt (see README.md); installs nothing.
#   tools/gl-reference/regen.sh            # takes 5-7 minutes on 2 cores (Mesa compiles a
#                                          # shader variant for almost every case)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
fix=$(cd "$here/../../tests/fixtures/gl" && pwd)
py=${PYTHON:-python3}
export PYOPENGL_PLATFORM=osmesa
seed=${SEED:-20240611}
cases=${CASES:-1000}
verts=${VERTICES:-10}

cd "$here"
"$py" gl_reference.py --version | tee "$fix/mesa-version.txt"
echo "gen_cases.py --seed $seed --cases $cases --vertices $verts" >> "$fix/mesa-version.txt"
"$py" gen_cases.py --seed "$seed" --cases "$cases" --vertices "$verts" -o "$fix/cases.json"
"$py" gl_reference.py --progress "$fix/cases.json" -o "$fix/mesa.json"
"$py" gl_reference.py "$fix/deviations.json" -o "$fix/deviations-mesa.json"

# Sanity check: on the (deviation-free) fixture cases Mesa must agree with the spec model.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$py" spec_model.py "$fix/cases.json" -o "$tmp/spec.json"
"$py" compare.py "$fix/mesa.json" "$tmp/spec.json" --tol 5e-5
ls -l "$fix"
