#!/usr/bin/env bash
# The server may start after the solver: the ranks' ZeroMQ sockets keep dialling and their queues hold
# the configuration and the first frames, so every frame still arrives.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
# Long enough that the solver is surely still running when the server comes up.
run_solver 4 "$ep" "$HERE/cases/canal-small.prm" --steps 3000 > "$WORK/solver.log" 2>&1 &
solver=$!
for ((i = 0; i < 2400; ++i)); do  # up to 120 s: only a solver that never starts fails here
  grep -q "^step 300/" "$WORK/solver.log" 2> /dev/null && break
  kill -0 "$solver" 2> /dev/null || break
  sleep 0.05
done
grep -q "^step 300/" "$WORK/solver.log" || { cat "$WORK/solver.log"; fail "the solver did not get going"; }
# The ranks' queued frames arrive at different speeds per rank: with the default bound of 16 pending
# frames a loaded machine can make the server give up early ones. The bound is not what this tests.
start_server "$ep" "$out" --max-pending 100
wait "$solver" || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
# Frames written before the server started (steps 50..300 at least) are there too: all 60.
[[ $(frames_in_manifest "$out") == 60 ]] || { cat "$out.log"; fail "expected all 60 frames, got $(frames_in_manifest "$out")"; }
echo "PASS"
