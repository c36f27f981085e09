#!/usr/bin/env bash
# Regenerate the committed shader fixtures in tests/fixtures/shader/ (Mesa needed):
#   tools/gl-reference/shader_regen.sh ILLUM_BIN WGSL_TO_GLSL_BIN
# * states.json: the first 50 states of tests/fixtures/gl/cases.json and of
#   cases-extended.json; mesa-states.json: Mesa's fixed-function output for them (cut from the
#   committed mesa.json and mesa-extended.json);
# * programs/: the --uniforms programs of every target, per vertex and per fragment (what
#   crates/illum/tests/shader.rs holds the generator to, byte for byte);
# * runs/TARGET-MODE.json: the colours Mesa read back drawing states.json with them (and,
#   runs/glsl330-bake.json, with the --bake programs of the first 20 states, whose FNV-1a
#   hashes are in runs/bake-programs.json), which the test holds to illum shade and to Mesa.
# cases-extended.json and mesa-extended.json themselves come from
#   gen_cases.py --seed 20260101 --cases 1000 --extended, and gl_reference.py (about 15 min).
set -euo pipefail
illum=$(realpath "$1")
naga=$(realpath "$2")
here=$(cd "$(dirname "$0")" && pwd)
fix=$(cd "$here/../../tests/fixtures" && pwd)
out=$fix/shader
py=${PYTHON:-python3}
export PYOPENGL_PLATFORM=osmesa
cd "$here"
"$py" - "$fix" <<'PYEOF'
import json, sys
fix = sys.argv[1]
def cut(name, n):
    return json.load(open(fix + "/" + name))["cases"][:n]
c = cut("gl/cases.json", 50) + cut("shader/cases-extended.json", 50)
m = cut("gl/mesa.json", 50) + cut("shader/mesa-extended.json", 50)
def dump(cases, path):
    with open(path, "w") as f:
        f.write('{"cases":[\n' + ",\n".join(json.dumps(x, separators=(",", ":")) for x in cases)
                + "\n]}\n")
dump(c, fix + "/shader/states.json")
dump(m, fix + "/shader/mesa-states.json")
dump(c[:20], fix + "/shader/bake-states.json")
PYEOF
rm -rf "$out/programs" "$out/runs"
mkdir -p "$out/programs" "$out/runs"
for t in glsl330 glsl120 es100 es300 wgsl; do
  "$illum" shader "$out/states.json" --target "$t" --uniforms -o "$out/programs/$t" 2>/dev/null
  "$illum" shader "$out/states.json" --target "$t" --uniforms --per-fragment \
    -o "$out/programs/$t-per-fragment" 2>/dev/null
  rm "$out/programs/$t/illum.uniforms.json" "$out/programs/$t-per-fragment/illum.uniforms.json"
  "$py" shader_check.py --illum "$illum" --naga "$naga" --target "$t" --uniforms \
    "$out/states.json" -o "$out/runs/$t-uniforms.json"
  "$py" shader_check.py --illum "$illum" --naga "$naga" --target "$t" --uniforms --per-fragment \
    "$out/states.json" -o "$out/runs/$t-uniforms-per-fragment.json"
done
"$py" shader_check.py --illum "$illum" --naga "$naga" --target glsl330 --bake \
  "$out/bake-states.json" -o "$out/runs/glsl330-bake.json"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$illum" shader "$out/bake-states.json" --target glsl330 --bake -o "$tmp" 2>/dev/null
"$py" - "$tmp" "$out/runs/bake-programs.json" <<'PYEOF'
import json, os, sys
def fnv1a(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h
d = sys.argv[1]
names = sorted(os.listdir(d), key=lambda n: (int(n.split(".")[1]), n))
out = {n: fnv1a(open(os.path.join(d, n), "rb").read()) for n in names}
json.dump({"fnv1a64": out}, open(sys.argv[2], "w"), indent=1)
PYEOF
"$py" gl_reference.py --version > "$out/mesa-version.txt"
glslangValidator --version | head -1 >> "$out/mesa-version.txt"
echo "gen_cases.py --seed 20260101 --cases 1000 --extended (cases-extended.json)" >> "$out/mesa-version.txt"
ls -l "$out" "$out/runs"
