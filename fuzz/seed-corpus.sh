#!/usr/bin/env bash
# Seed fuzz/corpus/<target>/ from the example scenes and the OBJ/MTL edge cases:
#   scene: scenes/*.toml
#   mtl:   every .mtl of tests/data/obj-edge-cases/ and scenes/models/
#   obj:   every .obj there up to 64 KiB, each followed by a NUL byte and the MTL text it names
#          first (the obj target answers every `mtllib` with the text after the NUL)
#   shade: nothing (its input is arbitrary floats; libFuzzer starts from empty)
# The corpus is not committed (fuzz/.gitignore): run this before fuzzing.
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd .. && pwd)
edge=$root/tests/data/obj-edge-cases
mkdir -p corpus/scene corpus/mtl corpus/obj corpus/shade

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
