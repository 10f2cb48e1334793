#!/usr/bin/env bash
# Wall time of `povstream render` for the same frames with --backend local and --backend slurm (a private
# single-node cluster, tests/slurm/cluster.sh): what a batch job per picture costs over a povray process.
#   bench/render_backends.sh BIN_DIR [SIZE] [WORKERS]     (root, Slurm installed; ~3 min)
set -euo pipefail
BIN=$(cd "${1:?usage: $0 BIN_DIR [SIZE] [WORKERS]}" && pwd)
SIZE=${2:-320x240}
WORKERS=${3:-2}
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
WORK=$(mktemp -d /tmp/povstream-bench.XXXXXX)
trap '"$ROOT/tests/slurm/cluster.sh" stop "$WORK/cluster"; rm -rf "$WORK"' EXIT
eval "$("$ROOT/tests/slurm/cluster.sh" start "$WORK/cluster" $$)"
export SLURM_CONF
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$BIN/povstream" serve --listen "tcp://127.0.0.1:$port" --out "$WORK/out" --exit-after-run > "$WORK/serve.log" 2>&1 &
POVSTREAM_ENDPOINT="tcp://127.0.0.1:$port" mpiexec --oversubscribe -n 2 "$BIN/lbm-mini" \
  "$ROOT/tests/e2e/cases/canal-small.prm" > /dev/null
wait
for backend in local slurm local slurm; do
  t0=$(date +%s.%N)
  "$BIN/povstream" render "$WORK/out" --backend "$backend" --poll 0.2 --workers "$WORKERS" --threads 1 \
    --size "$SIZE" --force > /dev/null 2>&1
  t1=$(date +%s.%N)
  mean=$(grep -v '^#' "$WORK/out/log/jobs.tsv" | tail -6 | awk -F'\t' '{s += $8} END {printf "%.2f", s / NR}')
  printf "%-6s 6 frames %s, %s workers: %.1f s wall, %s s per render (submit to picture)\n" \
    "$backend" "$SIZE" "$WORKERS" "$(echo "$t1 - $t0" | bc)" "$mean"
done
