#!/usr/bin/env bash
# The server stalls mid-run (SIGSTOP) and comes back (SIGCONT), in policy drop and in policy block. The
# solver runs on: in drop mode frames are dropped once the queue is full, in block mode each waits at most
# block_timeout and is then dropped (the adaptor says so); the ranks find the server gone (said once per
# change) and back, its counts add up on every rank (frames sent + dropped = produced), and the server,
# once it runs again, hears the ranks again (a Hello on the connection made again) and the Byes with the
# same counts, and closes the run by itself. The solver is paced (lbm-mini --step-time) so that it is still
# running when the server comes back, whatever the machine's speed. Frames lost: those dropped while the
# queue was full.
source "$(dirname "$0")/lib.sh"
source "$HERE/survive_lib.sh"

lines_at_least() { (($(grep -c "$1" "$2" || true) >= $3)); }  # lines_at_least PATTERN FILE N

stall() {  # stall drop|block
  local mode="$1" ep out log
  ep=$(free_endpoint)
  out="$WORK/$mode"
  log="$WORK/$mode.solver.log"
  sed "s/  queue_mb 8;/  queue $mode; queue_mb 0.2; block_timeout 0.2; heartbeat 0.2; server_timeout 1;/" \
    "$HERE/cases/restart.prm" > "$CASE"
  start_server "$ep" "$out" --max-pending 100
  local server=$SERVER_PID
  start_solver "$ep" "$log" --steps 1200 --step-time 0.003
  wait_for 120 "frames at the server" at_least_frames "$out" 3
  pause_solver
  kill -STOP "$server"
  resume_solver
  # Both ranks find the server gone (no answer for server_timeout), then 30 more frames (3 progress lines)
  # go with the server still stopped: the queue fills. The paced solver has 90 frames to go at the fault.
  wait_for 120 "both ranks finding the server gone" lines_at_least "\] warning: server gone: " "$log" 2
  local steps
  steps=$(grep -c "^step " "$log" || true)
  wait_for 120 "30 more frames" lines_at_least "^step " "$log" $((steps + 3))
  kill -0 "$SOLVER" 2> /dev/null || fail "$mode: the solver finished before the server came back: nothing was tested"
  kill -CONT "$server"
  wait "$SOLVER" || { cat "$log"; fail "$mode: solver failed"; }
  # The server, running again, hears the ranks' Hellos and Byes and exits by itself.
  wait_server "$server" 120
  cat "$log" "$out.log"
  check_counts "$log" 120
  for r in 0 1; do
    (($(grep -c "adaptor rank $r\] warning: server gone: " "$log") == 1)) || fail "$mode: rank $r did not say 'server gone' once"
    (($(grep -c "adaptor rank $r\] server back: " "$log") == 1)) || fail "$mode: rank $r did not say 'server back' once"
    grep -q "adaptor rank $r\] said Hello again" "$log" || fail "$mode: rank $r did not say Hello again"
  done
  grep -q "server gone: \(no answer from $ep for\|the connection to $ep was lost\)" "$log" || fail "$mode: no reason given"
  if [[ $mode == block ]]; then
    grep -q "dropped: queue full after waiting block_timeout 0.2 s" "$log" || fail "block: no drop that says it waited"
  fi
  # The server's log carries each rank's counts from its Bye: the same as the rank's own.
  for r in 0 1; do
    line=$(grep -E "adaptor rank $r\] (warning: )?closed:" "$log" | tail -1)
    read -r produced sent dropped < <(echo "$line" |
      sed -E 's/.* ([0-9]+) frames produced, ([0-9]+) sent, .* ([0-9]+) dropped.*/\1 \2 \3/')
    grep -q "rank $r closed: $produced frames produced, $sent sent, $dropped dropped" "$out.log" ||
      fail "$mode: the server's log does not carry rank $r's counts ($produced, $sent, $dropped)"
  done
  echo "$mode: $(grep -cE 'frame [0-9]+ \(step [0-9]+\) dropped' "$log") drop warnings, $(grep -c 'server gone' "$log") 'server gone', $(grep -c 'server back' "$log") 'server back', $(grep -c 'said Hello again' "$log") Hello(s) said again"
}

stall drop
stall block
echo "PASS"
