#!/usr/bin/env bash
# The server is killed (SIGKILL) mid-run and started again on the same endpoint and --out: the ranks'
# connections are made again, each says Hello again before its next frame (rank 0 with its Config, every
# CellField mask whole again), and every frame from the later rank's Hello on is written complete, its df3
# volume, CellField mask and sphere the bytes of an undisturbed run. The frames in between are lost: those
# the killed server had not written, and those a rank sent before its Hello reached the new server.
source "$(dirname "$0")/lib.sh"
source "$HERE/survive_lib.sh"
reference "$(free_endpoint)" "$WORK/ref"

ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out" --max-pending 100
first=$SERVER_PID
start_solver "$ep" "$WORK/solver.log"
wait_for 120 "frames at the first server" at_least_frames "$out" 3
pause_solver
kill -9 "$first"
wait "$first" 2> /dev/null || true
before=$(frames_at "$out" | sort -n | tail -1)
start_server "$ep" "$out" --max-pending 100
resume_solver
wait "$SOLVER" || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
cat "$WORK/solver.log" "$out.log"
check_counts "$WORK/solver.log"
for r in 0 1; do
  grep -q "adaptor rank $r\] said Hello again" "$WORK/solver.log" || fail "rank $r did not say Hello again"
  grep -qE "adaptor rank $r\] .*closed: .*said Hello again [0-9]+ time\(s\), 2 server instance\(s\)" "$WORK/solver.log" ||
    fail "rank $r did not count its Hellos said again and two server instances"
done
grep -q "adaptor rank 0\] said Hello again and sent the Config" "$WORK/solver.log" || fail "rank 0 did not send its Config again"
again=$(resync_frame "$WORK/solver.log")
echo "the first server wrote frames up to $before; the ranks said Hello again before frame $again (the later rank)"
same_frames "$WORK/ref" "$out" "$again" 59
echo "PASS"
