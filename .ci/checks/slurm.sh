#!/usr/bin/env bash
# The Slurm examples (docs/scale-out.md, examples/scale-out/) on a real scheduler: a one-node
# cluster (examples/scale-out/slurm-one-node.sh: munged, slurmctld, slurmd, all in a scratch
# folder), then the docs' commands as a user copies them:
#   1. slurm-sweep.sh as a 4-task `sbatch --wait --array`, frame by frame identical to the
#      whole sweep rendered in one process;
#   2. slurm-regions.sh as a 12-task array, merged with `illum merge`, identical to one full
#      render.
# The daemons it started are stopped by PID on every exit, failed or not (trap).
#
# Installs slurmctld, slurmd, slurm-client and munge with apt-get when one is missing. Must run
# as root (slurmd starts the jobs). Works from a clean clone, with CI=true and no stdin.
# Environment: KEEP=1 keeps the work folder (logs, parts, frames).
set -euo pipefail

# Inside the cluster, from the user's folder (examples/ and scenes/ of the checkout): the
# docs' commands, with ILLUM the binary under test.
in_cluster() {
  # `sbatch --wait` returns when the whole array is done, non-zero if a task failed; the
  # timeout only keeps a broken cluster from hanging CI (--foreground: in our process group,
  # so that a signal to the group reaches sbatch too).
  submit() { timeout --foreground 300 sbatch --wait "$@"; }

  # 1. The sweep: 10 frames over 4 tasks, against the whole sweep in one process.
  FRAMES=10 EXTRA="--width 48 --height 48" \
    submit --array=0-3 --cpus-per-task=1 examples/scale-out/slurm-sweep.sh
  mkdir -p whole
  "$ILLUM" render -q examples/scale-out/sphere.toml --width 48 --height 48 \
    --sweep material.white.n=1..200 --sweep-scale log --frames 10 -o whole/n.png
  local n
  n=$(find frames -name 'n-*.png' | wc -l)
  [ "$n" = 10 ] || { echo "slurm: the sweep wrote $n frames, expected 10" >&2; return 1; }
  for f in whole/*.png; do
    cmp "$f" "frames/$(basename "$f")"
  done
  echo "slurm: slurm-sweep.sh (10 frames, 4 tasks): identical to the whole sweep"

  # 2. The poster: 12 tiles, merged, against one full render.
  SCENE=scenes/depth-cue.toml WIDTH=120 HEIGHT=80 \
    submit --array=0-11 --cpus-per-task=1 examples/scale-out/slurm-regions.sh
  "$ILLUM" merge -q poster.parts/*.png -o poster.png
  "$ILLUM" render -q scenes/depth-cue.toml --width 120 --height 80 -o poster-full.png
  cmp poster.png poster-full.png
  echo "slurm: slurm-regions.sh (12 tiles, merged): identical to the full render"
}
if [ "${1:-}" = --jobs ]; then
  in_cluster
  exit
fi

cd "$(dirname "$0")/../.."
root=$(pwd)
exec </dev/null
export DEBIAN_FRONTEND=noninteractive
start=$(date +%s)

CHECK=slurm
# shellcheck source=../lib.sh
. .ci/lib.sh

if [ "$(id -u)" != 0 ]; then
  echo "slurm: must run as root (it starts munged, slurmctld and slurmd)" >&2
  exit 1
fi
for cmd in munged slurmctld slurmd sbatch; do
  if ! command -v "$cmd" >/dev/null 2>&1; then
    echo "slurm: $cmd not found: installing slurmctld slurmd slurm-client munge"
    apt_install --no-install-recommends slurmctld slurmd slurm-client munge
    break
  fi
done
slurmctld -V
installed=$(date +%s)

cargo build -q -p illum-cli
built=$(date +%s)
ILLUM=$(cargo_target_dir)/debug/illum
export ILLUM
work=$(mktemp -d)
chmod 755 "$work" # munged wants every folder above its socket open to all
if [ "${KEEP:-}" = 1 ]; then echo "slurm: work files in $work"; else trap 'rm -rf "$work"' EXIT; fi

# The user's folder: the repository's examples and scenes, so that the docs' relative paths
# work and nothing is written into the checkout.
mkdir -p "$work/run"
ln -s "$root/examples" "$root/scenes" "$work/run/"
cd "$work/run"
# The cluster lives as long as the jobs run. It runs in a process group of its own: on INT or
# TERM the group (the cluster script and the jobs' commands, not the daemons) gets a TERM, and
# the cluster script stops the daemons; it is waited for before the work folder goes.
setsid bash "$root/examples/scale-out/slurm-one-node.sh" "$work/cluster" \
  bash "$root/.ci/checks/slurm.sh" --jobs &
cluster=$!
trap 'kill -TERM -- "-$cluster" 2>/dev/null || true' INT TERM
status=0
wait "$cluster" || status=$?
while kill -0 "$cluster" 2>/dev/null; do
  wait "$cluster" || status=$?
done
trap - INT TERM
if [ $status != 0 ]; then
  echo "slurm: the jobs' logs:" >&2
  tail -n 20 "$work"/run/*.log >&2 2>/dev/null || true
fi
# Nothing the cluster started may be left.
while read -r name pid; do
  if [ -e "/proc/$pid" ] && ! grep -q '^State:.*Z' "/proc/$pid/status" 2>/dev/null; then
    echo "slurm: $name (PID $pid) still runs after the cluster stopped" >&2
    status=1
  fi
done < <(cat "$work/cluster/daemons" 2>/dev/null || true)
for p in /proc/[0-9]*; do
  if { tr '\0' '\n' <"$p/environ"; } 2>/dev/null | grep -qxF "SLURM_CONF=$work/cluster/slurm.conf"; then
    echo "slurm: PID ${p#/proc/} ($(cat "$p/comm" 2>/dev/null)) of the cluster still runs" >&2
    status=1
  fi
done
end=$(date +%s)
echo "slurm: $([ $status = 0 ] && echo ok || echo FAILED) in $((end - start)) s (install" \
  "$((installed - start)) s, build $((built - installed)) s, cluster and jobs $((end - built)) s)"
exit $status
