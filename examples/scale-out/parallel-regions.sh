#!/usr/bin/env bash
# Render one picture as a grid of regions in parallel on one machine, then merge them.
#
#   examples/scale-out/parallel-regions.sh SCENE OUT.png WIDTH HEIGHT [COLS ROWS] [-- RENDER-ARGS…]
#   examples/scale-out/parallel-regions.sh scenes/teapot.toml poster.png 3840 2160 4 3
#   examples/scale-out/parallel-regions.sh scenes/colored.toml c.png 1920 1080 -- --set shading.shadows=true
#
# Each region is its own `illum render --region` process (so this is the same work a cluster
# would do, only on one machine), and `illum merge` checks that the parts tile the image and
# writes it with the bytes of a full render. Uses GNU parallel when it is installed, else
# `xargs -P`.
#
# Environment: ILLUM the binary (default: `illum` on PATH); JOBS processes at once (default:
# the number of cores); THREADS threads per process (default 1); PARTS the folder for the parts
# and their sidecars (default: OUT.parts, removed after a successful merge unless KEEP=1).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

positional=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  positional+=("$1")
  shift
done
[ $# -gt 0 ] && shift # the "--"
extra=("$@")
if [ ${#positional[@]} -ne 4 ] && [ ${#positional[@]} -ne 6 ]; then
  sed -n '2,8p' "$0" >&2
  exit 2
fi
scene=${positional[0]} out=${positional[1]} width=${positional[2]} height=${positional[3]}
cols=${positional[4]:-4} rows=${positional[5]:-3}
illum=${ILLUM:-illum}
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}
threads=${THREADS:-1}
parts=${PARTS:-$out.parts}
mkdir -p "$parts"

regions=()
for ((i = 0; i < cols * rows; i++)); do
  regions+=("$(sh "$here/tile.sh" "$i" "$cols" "$rows" "$width" "$height")")
done

render=("$illum" render -q --threads "$threads" "$scene" --width "$width" --height "$height"
  "${extra[@]}")
if command -v parallel >/dev/null 2>&1; then
  echo "parallel-regions: ${#regions[@]} regions, GNU parallel -j $jobs" >&2
  parallel --halt now,fail=1 -j "$jobs" -q "${render[@]}" --region {} -o "$parts/part-{}.png" \
    ::: "${regions[@]}"
else
  echo "parallel-regions: ${#regions[@]} regions, xargs -P $jobs (GNU parallel is not installed)" >&2
  printf '%s\n' "${regions[@]}" |
    xargs -P "$jobs" -I{} "${render[@]}" --region {} -o "$parts/part-{}.png"
fi

"$illum" merge -q "$parts"/part-*.png -o "$out"
echo "parallel-regions: wrote $out (${width}×${height} from ${#regions[@]} parts)" >&2
if [ "${KEEP:-0}" != 1 ] && [ -z "${PARTS:-}" ]; then
  rm -rf "$parts"
fi
