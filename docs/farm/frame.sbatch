#!/bin/bash
# One part of a frame split into COLS x ROWS tiles x RANGES sample ranges (docs/render-farm.md):
# task t renders tile t / RANGES (row-major) with sample range t % RANGES. Submit all
# COLS*ROWS*RANGES tasks, then docs/farm/merge.sbatch. The defaults: 16 sample ranges.
#SBATCH --job-name=strata-part
#SBATCH --array=0-15
#SBATCH --cpus-per-task=16
#SBATCH --time=02:00:00
#SBATCH --output=logs/%A_%a.log
set -euo pipefail
SCENE=${SCENE:-scenes/cornell-box}
W=${W:-1920} H=${H:-1080} SPP=${SPP:-1024} SEED=${SEED:-1}
COLS=${COLS:-1} ROWS=${ROWS:-1} RANGES=${RANGES:-16}
T=$SLURM_ARRAY_TASK_ID
if (( T >= COLS * ROWS * RANGES )); then
    echo "task $T: there are only $((COLS * ROWS * RANGES)) parts (COLS x ROWS x RANGES)" >&2
    exit 2
fi
TILE=$(( T / RANGES )) R=$(( T % RANGES ))
TW=$(( (W + COLS - 1) / COLS )) TH=$(( (H + ROWS - 1) / ROWS ))
X0=$(( TILE % COLS * TW )) Y0=$(( TILE / COLS * TH ))
X1=$(( X0 + TW < W ? X0 + TW : W )) Y1=$(( Y0 + TH < H ? Y0 + TH : H ))
STEP=$(( SPP / RANGES ))
A=$(( R * STEP )) B=$(( R == RANGES - 1 ? SPP : (R + 1) * STEP ))
# Not a terminal: strata prints a plain progress line every --progress-every seconds. On
# SIGTERM (the --time limit) or SIGINT it writes the whole passes done so far and exits 130.
# `exec`: strata *is* the batch step, so Slurm's SIGTERM reaches it and the step lasts until
# the part is written (a shell dying of SIGTERM first would end the step, and Slurm would then
# SIGKILL strata at once).
exec strata render "$SCENE" --resolution "${W}x$H" --spp "$SPP" --seed "$SEED" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --crop "$X0" "$Y0" "$X1" "$Y1" --sample-range "$A..$B" \
    --progress-every "${PROGRESS_EVERY:-60}" -o "parts/part-$T.exr"
