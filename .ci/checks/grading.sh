#!/usr/bin/env bash
# `illum grade` against an independent test set: tools/grade/wrong_renderer.py, a NumPy renderer
# of the lecture's equation written from docs/scene-format.md alone (no code shared with illum),
# renders every example scene (scenes/*.toml and tools/grade/scenes/*.toml) at 160 x 90
# correctly and with each catalogued mistake of docs/grading.md, alone and in pairs (4 sampled
# per scene), with +-1/255 noise; tools/grade/evaluate.py grades each with `illum grade --json`.
# Fails unless detection >= 99 %, the first diagnosis of a single mistake is right >= 90 %,
# both mistakes of a pair are in the first two diagnoses >= 70 %, and no correct image (ours,
# illum's own, POV-Ray's phong grid when povray is installed) is flagged.
#
# Needs python3 (3.11+, for tomllib) and NumPy: the system's when it has one, else a virtualenv
# under the cargo target dir with NumPy from PyPI (python3-venv installed with apt-get when
# venv is missing, as root or with sudo -n). Works from a clean clone, with CI=true and no
# stdin. About 3 to 5 minutes on two cores.
# Environment: PYTHON (default python3), GRADING_PAIRS (pairs per scene, default 4), KEEP=1
# keeps the images and writes the report's JSON beside them.
set -euo pipefail
cd "$(dirname "$0")/../.."
exec </dev/null
export DEBIAN_FRONTEND=noninteractive PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 \
  PIP_PROGRESS_BAR=off

CHECK=grading
# shellcheck source=../lib.sh
. .ci/lib.sh

start=$(date +%s)
target=$(cargo_target_dir)
python=${PYTHON:-python3}
"$python" -c 'import sys, tomllib; assert sys.version_info >= (3, 11)' ||
  { echo "grading: need python3 >= 3.11" >&2; exit 1; }
if ! "$python" -c 'import numpy' >/dev/null 2>&1; then
  venv="$target/grading-check/venv"
  if [ ! -x "$venv/bin/python" ]; then
    rm -rf "$venv"
    if ! "$python" -m venv "$venv" >/dev/null 2>&1; then
      echo "grading: installing python3-venv"
      apt_install python3-venv
      rm -rf "$venv"
      "$python" -m venv "$venv"
    fi
  fi
  python="$venv/bin/python"
  "$python" -c 'import numpy' >/dev/null 2>&1 || "$python" -m pip install -q numpy
fi
echo "grading: $("$python" --version), numpy $("$python" -c 'import numpy; print(numpy.__version__)')"

cargo build --release --quiet --bin illum
illum="$target/release/illum"

args=(--illum "$illum" --jobs 2 --pairs "${GRADING_PAIRS:-4}")
if [ "${KEEP:-}" = 1 ]; then
  work=$(mktemp -d)
  echo "grading: images and report.json in $work"
  args+=(--keep "$work" --json "$work/report.json")
fi
status=0
"$python" tools/grade/evaluate.py "${args[@]}" || status=$?
echo "grading: $([ $status = 0 ] && echo ok || echo FAILED) in $(($(date +%s) - start)) s"
exit $status
