#!/bin/bash
#SBATCH --job-name=povstream-solver
#SBATCH --ntasks=2
#SBATCH --time=1-00:00:00
# The solver (lbm-mini or any solver built with the povstream adaptor) under mpiexec, attached to the
# server job: it waits for the server's endpoint file and passes it on as POVSTREAM_ENDPOINT.
#
#   sbatch --dependency=after:$SERVER_JOB --export=ALL,POVSTREAM_CONFIG=$PWD/solver.conf deploy/slurm/solver.sbatch
set -euo pipefail
: "${POVSTREAM_CONFIG:?set POVSTREAM_CONFIG to the solver configuration (see solver.conf.example)}"
# shellcheck source=solver.conf.example
source "$POVSTREAM_CONFIG"
: "${ENDPOINT_FILE:?ENDPOINT_FILE is not set in $POVSTREAM_CONFIG}"
: "${SOLVER:?SOLVER is not set in $POVSTREAM_CONFIG}"
WAIT=${WAIT:-600}  # seconds to wait for the server
for ((i = 0; i < WAIT * 5; ++i)); do
  [[ -s "$ENDPOINT_FILE" ]] && break
  # SERVER_JOB (optional): the server's job id; when it has ended there is nothing to wait for.
  if [[ -n "${SERVER_JOB:-}" && -z "$(squeue -h -j "$SERVER_JOB" -o %T 2> /dev/null)" ]]; then
    echo "povstream-solver: the server job $SERVER_JOB has ended without an endpoint in $ENDPOINT_FILE" >&2
    exit 1
  fi
  sleep 0.2
done
[[ -s "$ENDPOINT_FILE" ]] || { echo "povstream-solver: no server endpoint in $ENDPOINT_FILE after $WAIT s" >&2; exit 1; }
POVSTREAM_ENDPOINT=$(cat "$ENDPOINT_FILE")
export POVSTREAM_ENDPOINT
echo "povstream-solver: sending to $POVSTREAM_ENDPOINT"
# shellcheck disable=SC2086  # MPIEXEC_ARGS and SOLVER_ARGS are words
exec ${MPIEXEC:-mpiexec} -n "${RANKS:-${SLURM_NTASKS:-1}}" ${MPIEXEC_ARGS:-} "$SOLVER" ${SOLVER_ARGS:-}
