#!/bin/bash
#SBATCH --job-name=povstream-render
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
# Renders an output directory's frames after the run (again at another quality, say) as a job array:
# array task i renders frames i*FRAMES_PER_TASK .. (i+1)*FRAMES_PER_TASK-1 with `povstream render` on
# the task's CPUs. (While the run goes on, `povstream serve --render slurm` submits a job per picture.)
#
#   sbatch --array=0-9 --export=ALL,POVSTREAM_CONFIG=$PWD/render.conf deploy/slurm/render.sbatch
set -euo pipefail
: "${POVSTREAM_CONFIG:?set POVSTREAM_CONFIG to the render configuration (see render.conf.example)}"
# shellcheck source=render.conf.example
source "$POVSTREAM_CONFIG"
: "${OUT:?OUT is not set in $POVSTREAM_CONFIG}"
POVSTREAM=${POVSTREAM:-povstream}
n=${FRAMES_PER_TASK:-10}
i=${SLURM_ARRAY_TASK_ID:-0}
first=$((i * n + ${FIRST_FRAME:-0}))
# shellcheck disable=SC2086  # RENDER_ARGS are words
exec "$POVSTREAM" render "$OUT" --backend local --workers 1 --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --frames "$first..$((first + n - 1))" ${RENDER_ARGS:-}
