#!/usr/bin/env bash
# Seed fuzz/corpus/<target>/ from the example scenes and the OBJ/MTL edge cases:
#   scene: scenes/*.toml
#   mtl:   every .mtl of tests/data/obj-edge-cases/ and scenes/models/
#   obj:   every .obj there up to 64 KiB, each followed by a NUL byte and the MTL text it names
#          first (the obj target answers every `mtllib` with the text after the NUL)
#   shade: nothing (its input is arbitrary floats; libFuzzer starts from empty)
#   lab_request: a few request bodies of the kinds the page sends
# The corpus is not committed (fuzz/.gitignore): run this before fuzzing.
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd .. && pwd)
edge=$root/tests/data/obj-edge-cases
mkdir -p corpus/scene corpus/mtl corpus/obj corpus/shade corpus/lab_request

cp "$root"/scenes/*.toml corpus/scene/
for dir in "$edge" "$root/scenes/models"; do
  [ -d "$dir" ] || { echo "seed-corpus: $dir is missing: it is part of the repository" >&2; exit 1; }
  for f in "$dir"/*.mtl; do
    [ -e "$f" ] && cp "$f" "corpus/mtl/$(basename "$f")"
  done
  for f in "$dir"/*.obj; do
    [ -e "$f" ] || continue
    [ "$(stat -c %s "$f")" -le 65536 ] || continue
    out="corpus/obj/$(basename "$f")"
    cp "$f" "$out"
    lib=$(sed -n 's/^[[:space:]]*mtllib[[:space:]]\{1,\}\([^[:space:]]*\).*/\1/p' "$f" | head -n 1)
    if [ -n "$lib" ] && [ -f "$dir/$lib" ]; then
      printf '\0' >>"$out"
      cat "$dir/$lib" >>"$out"
    fi
  done
done
for t in scene mtl obj shade; do
  echo "seed-corpus: corpus/$t: $(find "corpus/$t" -type f | wc -l) files"
done

# The page's requests: a size, shading, lights, a depth cue, material patches.
n=0
for body in \
  '{"scene": "figure:phong-grid"}' \
  '{"scene": "figure:phong-grid", "image": {"width": 64, "height": 36}}' \
  '{"scene": "x", "shading": {"model": "blinn-phong", "ambient": [1, 1, 1], "viewer": "infinite", "max_depth": 2}}' \
  '{"scene": "x", "light": [{"kind": "point", "position": [-20, 20, 40], "intensity": 1, "attenuation": {"kc": 1, "kl": 0.05, "kq": 0.01}}]}' \
  '{"scene": "x", "light": [{"kind": "spot", "position": [0, 5, 5], "direction": [0, -1, -1], "cutoff": 30, "exponent": 2}]}' \
  '{"scene": "x", "depth_cue": {"front": 10, "back": 40, "s_front": 1, "s_back": 0, "color": [0.5, 0.5, 0.5]}}' \
  '{"scene": "x", "depth_cue": false}' \
  '{"scene": "x", "material": [{"target": null, "set": {"ks": 0.5, "n": 27}}, {"target": "ks1_n2", "set": {"color": [1, 0, 0]}}]}'; do
  printf '%s' "$body" >"corpus/lab_request/seed-$n.json"
  n=$((n + 1))
done
