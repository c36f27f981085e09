#!/usr/bin/env bash
#SBATCH --job-name=illum-sweep
#SBATCH --array=0-9
#SBATCH --cpus-per-task=4
#SBATCH --time=00:20:00
#SBATCH --output=illum-sweep-%A_%a.log
#
# A sweep split over a Slurm job array: task k of K renders its own contiguous slice of the
# FRAMES frames with --frame-range. A frame depends only on its index, so the slices can run
# anywhere, in any order, and a failed task is simply resubmitted (sbatch --array=K).
#
#   sbatch examples/scale-out/slurm-sweep.sh                 # from the repository, on a shared file system
#   sbatch --array=0-39 examples/scale-out/slurm-sweep.sh    # more, smaller tasks
#
# Without Slurm, one task at a time:
#   SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_COUNT=10 bash examples/scale-out/slurm-sweep.sh
# On a one-node cluster (slurm-one-node.sh; what .ci/checks/slurm.sh does):
#   sbatch --wait --array=0-3 --cpus-per-task=1 examples/scale-out/slurm-sweep.sh
#
# Environment (all optional): ILLUM the binary (default `illum`); SCENE (default the single
# Phong sphere); SWEEP KEY=FROM..TO (default material.white.n=1..200); SCALE linear|log
# (default log); FRAMES (default 120); OUT the frame name, numbered OUT-0000.png … (default
# frames/n.png); EXTRA more `render` arguments, e.g. "--width 1920 --height 1080".
set -euo pipefail
illum=${ILLUM:-illum}
scene=${SCENE:-examples/scale-out/sphere.toml}
sweep=${SWEEP:-material.white.n=1..200}
scale=${SCALE:-log}
frames=${FRAMES:-120}
out=${OUT:-frames/n.png}
task=${SLURM_ARRAY_TASK_ID:?not in a Slurm array job: set SLURM_ARRAY_TASK_ID (and SLURM_ARRAY_TASK_COUNT)}
tasks=${SLURM_ARRAY_TASK_COUNT:-1}
threads=${SLURM_CPUS_PER_TASK:-1}

# Task k renders frames ⌊k·F/K⌋ … ⌊(k+1)·F/K⌋ − 1: every frame exactly once.
first=$((task * frames / tasks))
last=$(((task + 1) * frames / tasks - 1))
if [ "$first" -gt "$last" ]; then
  echo "task $task of $tasks: no frames (only $frames)"
  exit 0
fi
mkdir -p "$(dirname "$out")"
# shellcheck disable=SC2086 # EXTRA is a list of arguments
"$illum" render "$scene" --threads "$threads" --sweep "$sweep" --sweep-scale "$scale" \
  --frames "$frames" --frame-range "$first..$last" -o "$out" ${EXTRA:-}
