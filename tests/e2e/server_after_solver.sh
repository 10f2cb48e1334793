#!/usr/bin/env bash
# The server may start after the solver: the ranks' ZeroMQ sockets keep dialling and their queues hold
# the configuration and the first frames, so every frame still arrives.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
run_solver 4 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 &
solver=$!
sleep 2
start_server "$ep" "$out"
wait "$solver" || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 60
[[ $(frames_in_manifest "$out") == 6 ]] || { cat "$out.log"; fail "expected all 6 frames"; }
echo "PASS"
