#!/usr/bin/env bash
# Live image check against POV-Ray 3.7: the Phong grid and the 1,000-sphere benchmark scenes
# (without and with the glass sphere), translated by tools/bench/to_pov.py and rendered by both
# at 480 x 270. Fails unless at least POVRAY_MIN percent (default 99.9) of each image's pixels
# agree within 1/255 on every channel (tools/bench/compare_images.py).
#
# What is left of the difference is where rays start: illum's shadow and secondary rays start
# at P + eps*N (eps = 1e-5 * scene extent, 3.5e-4 here), POV-Ray's at P, ignoring hits nearer
# than 1e-3 (shadows) or 1e-4 (reflection, refraction). Where such a ray grazes a sphere the two
# disagree by that light's (or that ray's) whole term: measured 99.978% (spheres) and 99.955%
# (glass) of pixels within 1/255 at 960 x 540. With eps = 1e-4 the spheres were at 99.77%.
# tools/bench/to_pov.py lists every semantic difference found.
#
# Installs povray with apt-get when it is absent (as root, or with sudo -n). Works from a clean
# clone, with CI=true and no stdin. Needs python3 (3.11+, for tomllib); no Python packages.
# Environment: KEEP=1 keeps the work directory.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
exec </dev/null
export DEBIAN_FRONTEND=noninteractive

CHECK=povray
# shellcheck source=../lib.sh
. .ci/lib.sh

if ! command -v povray >/dev/null 2>&1; then
  echo "povray: installing povray"
  apt_install povray
fi
povray --version 2>&1 | grep -m1 'POV-Ray 3\.7' || { echo "povray: need POV-Ray 3.7" >&2; exit 1; }

cargo build --release --quiet --bin illum
illum=$(cargo_target_dir)/release/illum

work=$(mktemp -d)
if [ "${KEEP:-}" = 1 ]; then echo "povray: work files in $work"; else trap 'rm -rf "$work"' EXIT; fi

w=480 h=270
start=$(date +%s)
status=0
min=${POVRAY_MIN:-99.9}
for scene in scenes/phong-grid.toml benches/scenes/spheres-1000-peer.toml \
             benches/scenes/spheres-1000-glass.toml; do
  name=$(basename "$scene" .toml)
  python3 tools/bench/to_pov.py "$scene" -o "$work/$name.pov" --width $w --height $h
  "$illum" render "$scene" --width $w --height $h -o "$work/$name-illum.png" --threads 2 --quiet
  povray "+I$work/$name.pov" "+O$work/$name-povray.png" +W$w +H$h +FN -D -A File_Gamma=1.0 \
    +WT2 -V >"$work/$name-povray.log" 2>&1 || { cat "$work/$name-povray.log" >&2; exit 1; }
  python3 tools/bench/compare_images.py "$work/$name-illum.png" "$work/$name-povray.png" \
    --threshold "$min" --diff "$work/$name-diff.png" || status=1
done
echo "povray: $([ $status = 0 ] && echo ok || echo FAILED) in $(($(date +%s) - start)) s"
exit $status
