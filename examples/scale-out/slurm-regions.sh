#!/usr/bin/env bash
#SBATCH --job-name=illum-poster
#SBATCH --array=0-11
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=illum-poster-%A_%a.log
#
# One large picture split over a Slurm job array: task k renders tile k of a COLS × ROWS grid
# (examples/scale-out/tile.sh), and a job that waits for all of them merges the parts:
#
#   jid=$(sbatch --parsable examples/scale-out/slurm-regions.sh)
#   sbatch --dependency=afterok:$jid --wrap 'illum merge poster.parts/*.png -o poster.png'
#
# Environment (all optional): ILLUM (default `illum`); SCENE (default scenes/teapot.toml);
# WIDTH, HEIGHT (default 7680 × 4320); COLS, ROWS (default 4 × 3: --array must be
# 0-$((COLS*ROWS-1))); PARTS the folder of the parts (default poster.parts); EXTRA more
# `render` arguments.
set -euo pipefail
here=${SLURM_SUBMIT_DIR:-$(pwd)}/examples/scale-out
illum=${ILLUM:-illum}
scene=${SCENE:-scenes/teapot.toml}
width=${WIDTH:-7680} height=${HEIGHT:-4320}
cols=${COLS:-4} rows=${ROWS:-3}
parts=${PARTS:-poster.parts}
task=${SLURM_ARRAY_TASK_ID:?not in a Slurm array job: set SLURM_ARRAY_TASK_ID}
threads=${SLURM_CPUS_PER_TASK:-1}

region=$(sh "$here/tile.sh" "$task" "$cols" "$rows" "$width" "$height")
mkdir -p "$parts"
# shellcheck disable=SC2086 # EXTRA is a list of arguments
"$illum" render "$scene" --threads "$threads" --width "$width" --height "$height" \
  --region "$region" -o "$parts/part-$task.png" ${EXTRA:-}
