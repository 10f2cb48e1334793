#!/usr/bin/env bash
# `make demo-sphere`: a moving obstacle (the report's Sec. 4, Listing 3) — lbm-mini's sphere case on 4 MPI
# ranks: a heavy sphere carried down a duct by the flow while it sinks; the rank whose block holds its
# centre puts its state each frame, and `povstream serve` draws it with its track and the force on it,
# from the side and with a camera that follows it (look_at object1_position), and makes the movies.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export POVSTREAM_DEMO_CASE="${POVSTREAM_DEMO_CASE:-$root/solver-mini/cases/sphere.prm}"
export POVSTREAM_DEMO_OUT="${POVSTREAM_DEMO_OUT:-$root/demo-sphere-out}"
exec "$root/deploy/run-demo.sh"
