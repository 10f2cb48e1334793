#!/bin/bash
#SBATCH --job-name=povstream-server
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=1-00:00:00
# The povstream server on a node of its own. It listens on a free port, writes its endpoint
# (tcp://HOST:PORT) to $ENDPOINT_FILE once it accepts connections, and removes the file when it ends;
# the solver job reads it (solver.sbatch) and hands it to the adaptor as POVSTREAM_ENDPOINT.
#
#   sbatch --export=ALL,POVSTREAM_CONFIG=$PWD/server.conf deploy/slurm/server.sbatch
#
# With --ntasks=K (K > 1) the server is one MPI job of K processes (mpiexec inside the allocation): the
# endpoint below is process 0's, which hands each solver rank to the process of its share; the others
# listen on free ports of their own nodes (README, "Running across nodes").
#
# The configuration is a shell file (server.conf.example). scancel (SIGTERM) stops the server cleanly:
# it writes the frames that are complete and cancels its render jobs.
set -euo pipefail
: "${POVSTREAM_CONFIG:?set POVSTREAM_CONFIG to the server configuration (see server.conf.example)}"
# shellcheck source=server.conf.example
source "$POVSTREAM_CONFIG"
: "${OUT:?OUT (output directory) is not set in $POVSTREAM_CONFIG}"
: "${ENDPOINT_FILE:?ENDPOINT_FILE is not set in $POVSTREAM_CONFIG}"
POVSTREAM=${POVSTREAM:-povstream}
BIND_HOST=${BIND_HOST:-0.0.0.0}            # the interface to listen on
ADVERTISE_HOST=${ADVERTISE_HOST:-$(hostname -f)}  # how the solver's nodes reach this one
RENDER=${RENDER:-slurm}
PORT=${PORT:-$(python3 -c 'import socket, sys; s = socket.socket(); s.bind((sys.argv[1], 0)); print(s.getsockname()[1])' "$BIND_HOST")}
endpoint="tcp://$ADVERTISE_HOST:$PORT"

launch=()
if [[ ${SLURM_NTASKS:-1} -gt 1 ]]; then
  # shellcheck disable=SC2206  # MPIEXEC_ARGS are words
  launch=("${MPIEXEC:-mpiexec}" ${MPIEXEC_ARGS:-} -n "$SLURM_NTASKS")
fi
# shellcheck disable=SC2086  # SERVE_ARGS are words
"${launch[@]}" "$POVSTREAM" serve --listen "tcp://$BIND_HOST:$PORT" --out "$OUT" --render "$RENDER" ${SERVE_ARGS:-} &
server=$!
ended() {
  # Only our endpoint: a newer server may have written its own meanwhile.
  [[ "$(cat "$ENDPOINT_FILE" 2> /dev/null)" == "$endpoint" ]] && rm -f "$ENDPOINT_FILE"
  return 0
}
# scancel signals every process of the job, the server too (its first SIGTERM is the clean stop; a
# second would end it at once): here the script only waits for it.
trap 'wait $server; rc=$?; ended; exit $rc' TERM INT
listening() {
  python3 -c 'import socket, sys; socket.create_connection((sys.argv[1], int(sys.argv[2])), 2).close()' \
    "$([[ $BIND_HOST == 0.0.0.0 ]] && echo 127.0.0.1 || echo "$BIND_HOST")" "$PORT" 2> /dev/null
}
until listening; do
  kill -0 $server 2> /dev/null || { wait $server; exit $?; }
  sleep 0.2
done
# Atomically: a reader sees the whole endpoint or no file.
echo "$endpoint" > "$ENDPOINT_FILE.$$.tmp"
mv -f "$ENDPOINT_FILE.$$.tmp" "$ENDPOINT_FILE"
echo "povstream-server: $endpoint written to $ENDPOINT_FILE"
rc=0
wait $server || rc=$?
ended
exit $rc
