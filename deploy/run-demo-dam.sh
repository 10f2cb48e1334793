#!/usr/bin/env bash
# `make demo-dam`: the report's breaking dam (Listings 11 and 12) — lbm-mini's free-surface solver on 4 MPI
# ranks streams the fill levels of its blocks to `povstream serve`, which meshes the free surface of every
# frame at fill level 0.5 and renders it as photon-mapped, refracting water (and a movie).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export POVSTREAM_DEMO_CASE="${POVSTREAM_DEMO_CASE:-$root/solver-mini/cases/dam.prm}"
export POVSTREAM_DEMO_OUT="${POVSTREAM_DEMO_OUT:-$root/demo-dam-out}"
export POVSTREAM_DEMO_SIZE="${POVSTREAM_DEMO_SIZE:-400x300}"  # photons and dispersion: each pixel costs
exec "$root/deploy/run-demo.sh"
