#!/usr/bin/env bash
# `make demo-porous`: the report's porous medium (Sec. 6.2) — lbm-mini's porous case on 4 MPI ranks
# streams its flag field and velocity to `povstream serve`, which writes the CellField of the solid cells
# and the velocity plane, renders both cameras (top-down as Fig. 5, from the side as Fig. 6) and a movie.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export POVSTREAM_DEMO_CASE="${POVSTREAM_DEMO_CASE:-$root/solver-mini/cases/porous.prm}"
export POVSTREAM_DEMO_OUT="${POVSTREAM_DEMO_OUT:-$root/demo-porous-out}"
exec "$root/deploy/run-demo.sh"
