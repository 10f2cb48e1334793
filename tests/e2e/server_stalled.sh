#!/usr/bin/env bash
# The server stalls mid-run (SIGSTOP) and comes back (SIGCONT), in policy drop and in policy block. The
# solver runs on: in drop mode frames are dropped once the queue is full, in block mode each waits at most
# block_timeout and is then dropped (the adaptor says so); the ranks find the server gone (said once per
# change), its counts add up on every rank (frames sent + dropped = produced), close is bounded, and the
# server, once it runs again, hears the ranks again (a Hello on the connection made again) and the Byes
# with the same counts. Frames lost: those dropped while the queue was full.
source "$(dirname "$0")/lib.sh"
source "$HERE/survive_lib.sh"

stall() {  # stall drop|block
  local mode="$1" ep out log
  ep=$(free_endpoint)
  out="$WORK/$mode"
  log="$WORK/$mode.solver.log"
  sed "s/  queue_mb 8;/  queue $mode; queue_mb 0.2; block_timeout 0.2; heartbeat 0.2; server_timeout 1;/" \
    "$HERE/cases/restart.prm" > "$CASE"
  start_server "$ep" "$out" --max-pending 100
  local server=$SERVER_PID
  start_solver "$ep" "$log" --steps 1200
  wait_for 120 "frames at the server" at_least_frames "$out" 3
  pause_solver
  kill -STOP "$server"
  resume_solver
  # Until both ranks found the server gone, or the solver finished (a fast machine) - then go on.
  for ((i = 0; i < 1200; ++i)); do
    (($(grep -c "\] warning: server gone: " "$log") >= 2)) && break
    kill -0 "$SOLVER" 2> /dev/null || break
    sleep 0.1
  done
  # Then 30 more frames (3 progress lines) with the server still stopped: the queue fills.
  local steps
  steps=$(grep -c "^step " "$log" || true)
  for ((i = 0; i < 1200; ++i)); do
    (($(grep -c "^step " "$log" || true) >= steps + 3)) && break
    kill -0 "$SOLVER" 2> /dev/null || break
    sleep 0.1
  done
  kill -CONT "$server"
  wait "$SOLVER" || { cat "$log"; fail "$mode: solver failed"; }
  cat "$log"
  check_counts "$log" 120
  for r in 0 1; do
    (($(grep -c "adaptor rank $r\] warning: server gone: " "$log") <= 1)) || fail "$mode: rank $r said 'server gone' more than once"
  done
  if grep -q "warning: server gone: " "$log"; then
    grep -q "server gone: \(no answer from $ep for\|the connection to $ep was lost\)" "$log" || fail "$mode: no reason given"
  fi
  if [[ $mode == block ]] && grep -qE "frame [0-9]+ \(step [0-9]+\) dropped" "$log"; then
    grep -q "dropped: queue full after waiting block_timeout 0.2 s" "$log" || fail "block: a drop that does not say it waited"
  fi
  # The server, running again, exits after the ranks' Byes (unless they closed while it was stopped:
  # their close gave up, bounded, and nothing more comes).
  for ((i = 0; i < 600; ++i)); do
    kill -0 "$server" 2> /dev/null || break
    sleep 0.1
  done
  if kill -0 "$server" 2> /dev/null; then
    kill "$server"
    wait "$server" || true
    grep -q "close gave up\|did not confirm" "$log" || fail "$mode: the server did not hear the Byes, though the ranks closed with it running"
  else
    wait "$server" || fail "$mode: server exited with $?"
    cat "$out.log"
    # The server's log carries each rank's counts from its Bye: the same as the rank's own.
    for r in 0 1; do
      line=$(grep -E "adaptor rank $r\] (warning: )?closed:" "$log" | tail -1)
      read -r produced sent dropped < <(echo "$line" |
        sed -E 's/.* ([0-9]+) frames produced, ([0-9]+) sent, .* ([0-9]+) dropped.*/\1 \2 \3/')
      grep -q "rank $r closed: $produced frames produced, $sent sent, $dropped dropped" "$out.log" ||
        fail "$mode: the server's log does not carry rank $r's counts ($produced, $sent, $dropped)"
    done
  fi
  echo "$mode: $(grep -cE 'frame [0-9]+ \(step [0-9]+\) dropped' "$log") drop warnings, $(grep -c 'server gone' "$log") 'server gone', $(grep -c 'server back' "$log") 'server back', $(grep -c 'said Hello again' "$log") Hello(s) said again"
}

stall drop
stall block
echo "PASS"
