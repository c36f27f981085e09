#!/usr/bin/env bash
# Run `illum shader`'s programs in Mesa and hold their colours to Mesa's fixed-function ones.
#   tools/gl-reference/shader-live.sh ILLUM_BIN WGSL_TO_GLSL_BIN
# Environment:
#   SEED (default 1)       fresh random states: CASES plain and CASES extended (colour
#   CASES (default 50)     material, modelview, GL_NORMALIZE/GL_RESCALE_NORMAL) from gen_cases.py,
#                          lit by Mesa's fixed function (gl_reference.py) as the reference;
#   FIXTURE=1              instead, the committed states: tests/fixtures/gl/cases.json and
#                          tests/fixtures/shader/cases-extended.json (2,000 states) against their
#                          committed Mesa output (no fixed-function run needed);
#   BAKE (default 20)      --bake on BAKE states, half plain, half extended (one program each);
#   TARGETS (default all five), TOL (default 5e-5), PYTHON (default python3), KEEP=1.
# Every target runs --uniforms per vertex and per fragment, --bake per vertex, and --match mesa
# on tests/fixtures/gl/deviations.json (the documented deviations, against Mesa's output for
# them). Every shader also goes through glslangValidator (shader_check.py), WGSL through naga.
# Needs libosmesa6, glslang-tools and requirements.txt installed (the CI script installs them).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 ILLUM_BIN WGSL_TO_GLSL_BIN" >&2
  exit 2
fi
illum=$1
naga=$2
here=$(cd "$(dirname "$0")" && pwd)
fix=$(cd "$here/../../tests/fixtures" && pwd)
py=${PYTHON:-python3}
export PYOPENGL_PLATFORM=osmesa
seed=${SEED:-1}
cases=${CASES:-50}
bake=${BAKE:-20}
tol=${TOL:-5e-5}
targets=${TARGETS:-glsl330 glsl120 es100 es300 wgsl}
work=$(mktemp -d)
if [ "${KEEP:-0}" = 1 ]; then
  echo "work directory: $work"
else
  trap 'rm -rf "$work"' EXIT
fi

# One states file and its reference: $work/states.json, $work/mesa.json.
if [ "${FIXTURE:-0}" = 1 ]; then
  echo "shader live check: the committed 2,000 states, tolerance $tol"
  "$py" - "$fix" "$work" <<'PYEOF'
import json, sys
fix, work = sys.argv[1], sys.argv[2]
c = json.load(open(fix + "/gl/cases.json"))["cases"] + \
    json.load(open(fix + "/shader/cases-extended.json"))["cases"]
m = json.load(open(fix + "/gl/mesa.json"))["cases"] + \
    json.load(open(fix + "/shader/mesa-extended.json"))["cases"]
json.dump({"cases": c}, open(work + "/states.json", "w"))
json.dump({"cases": m}, open(work + "/mesa.json", "w"))
PYEOF
else
  echo "shader live check: seed $seed, $cases + $cases extended states x 10 vertices, tolerance $tol"
  "$py" "$here/gen_cases.py" --seed "$seed" --cases "$cases" -o "$work/plain.json"
  "$py" "$here/gen_cases.py" --seed "$seed" --cases "$cases" --extended -o "$work/ext.json"
  "$py" - "$work" <<'PYEOF'
import json, sys
w = sys.argv[1]
c = json.load(open(w + "/plain.json"))["cases"] + json.load(open(w + "/ext.json"))["cases"]
json.dump({"cases": c}, open(w + "/states.json", "w"))
PYEOF
  "$py" "$here/gl_reference.py" "$work/states.json" -o "$work/mesa.json"
fi
# --bake: half the programs from the plain states, half from the extended ones.
"$py" - "$work" "$bake" <<'PYEOF'
import json, sys
w, n = sys.argv[1], int(sys.argv[2])
c = json.load(open(w + "/states.json"))["cases"]
m = json.load(open(w + "/mesa.json"))["cases"]
half = len(c) // 2  # the plain states come first, then as many extended ones
pick = list(range(0, (n + 1) // 2)) + list(range(half, half + n // 2))
json.dump({"cases": [c[i] for i in pick]}, open(w + "/bake.json", "w"))
json.dump({"cases": [m[i] for i in pick]}, open(w + "/bake-mesa.json", "w"))
PYEOF

status=0
check() { # NAME REFERENCE STATES ARGS...
  local name=$1 ref=$2 states=$3
  shift 3
  if ! "$py" "$here/shader_check.py" --illum "$illum" --naga "$naga" "$@" "$states" \
      -o "$work/$name.json" 2> "$work/$name.log"; then
    echo "$name: FAILED"; cat "$work/$name.log"; status=1; return
  fi
  local line
  if line=$("$py" "$here/compare.py" "$ref" "$work/$name.json" --keys color --tol "$tol"); then
    :
  else
    status=1
  fi
  printf '%-28s %s | %s\n' "$name" "$(grep -o 'max |A-B| = [^ ]*  at case [0-9]*' <<<"$line")" \
    "$(grep -E 'tolerance|skipped' <<<"$line" | tr '\n' ' ')"
}
for t in $targets; do
  check "$t-uniforms" "$work/mesa.json" "$work/states.json" --target "$t" --uniforms
  check "$t-uniforms-per-fragment" "$work/mesa.json" "$work/states.json" --target "$t" \
    --uniforms --per-fragment
  check "$t-bake" "$work/bake-mesa.json" "$work/bake.json" --target "$t" --bake
  check "$t-mesa-deviations" "$fix/gl/deviations-mesa.json" "$fix/gl/deviations.json" \
    --target "$t" --uniforms --match mesa
done
exit $status
