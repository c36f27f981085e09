#!/bin/sh
# tile.sh INDEX COLS ROWS WIDTH HEIGHT
#
# Print X0,Y0,X1,Y1 (what `illum render --region` takes) of tile INDEX of a COLS × ROWS grid
# over a WIDTH × HEIGHT image, row-major and 0-based: tile 0 is the top left, tile COLS the
# first of the second row. The edges are i·WIDTH/COLS rounded down, so the tiles cover the
# image exactly, without gap or overlap, whatever the sizes. A scheduler's task index (Slurm's
# SLURM_ARRAY_TASK_ID, Kubernetes' JOB_COMPLETION_INDEX, GNU parallel's {#} − 1) picks the tile.
#
#   $ examples/scale-out/tile.sh 5 4 3 3840 2160
#   960,720,1920,1440
set -eu
if [ $# -ne 5 ]; then
  echo "usage: $0 INDEX COLS ROWS WIDTH HEIGHT" >&2
  exit 2
fi
i=$1 cols=$2 rows=$3 w=$4 h=$5
if [ "$i" -lt 0 ] || [ "$i" -ge $((cols * rows)) ]; then
  echo "tile.sh: index $i: expected 0 to $((cols * rows - 1)) for a ${cols}×${rows} grid" >&2
  exit 2
fi
c=$((i % cols)) r=$((i / cols))
echo "$((c * w / cols)),$((r * h / rows)),$(((c + 1) * w / cols)),$(((r + 1) * h / rows))"
