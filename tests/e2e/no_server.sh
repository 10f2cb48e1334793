#!/usr/bin/env bash
# Nobody listens: the solver runs to the end, its queue bound makes it drop (and count) frames, the
# counts add up on every rank, and close gives up promptly. Heartbeats are on (every 0.2 s, gone after 1 s
# without an answer): nothing is said again and no server comes back.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
# Every 10th step, a queue of 50 kB: a few frames fit, the rest must be dropped.
sed 's/spacing 50;/spacing 10; queue_mb 0.05; heartbeat 0.2; server_timeout 1;/' "$HERE/cases/canal-small.prm" > "$WORK/case.prm"
cp "$HERE/cases/Densities.dat" "$WORK/"
start=$(date +%s)
run_solver 4 "$ep" "$WORK/case.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
cat "$WORK/solver.log"
grep -q "300 steps in" "$WORK/solver.log" || fail "the solver did not finish its steps"
for r in 0 1 2 3; do
  line=$(grep "adaptor rank $r\] warning: the server at $ep never answered:" "$WORK/solver.log") ||
    fail "rank $r did not warn that the server never answered"
  read -r produced sent delivered dropped < <(echo "$line" |
    sed -E 's/.*never answered: ([0-9]+) frames produced, ([0-9]+) sent, ([0-9]+) delivered, ([0-9]+) dropped.*/\1 \2 \3 \4/')
  [[ $produced == 30 ]] || fail "rank $r produced $produced frames, expected 30"
  [[ $delivered == 0 ]] || fail "rank $r says $delivered frames were delivered with no server"
  [[ $((sent + dropped)) == "$produced" ]] || fail "rank $r: $sent sent + $dropped dropped != $produced"
  total_dropped=$((${total_dropped:-0} + dropped))
done
grep -q "closed:" "$WORK/solver.log" && fail "a rank claims a clean close with no server"
grep -q "server back\|said Hello again" "$WORK/solver.log" && fail "a server came back or a rank said Hello again, with no server"
for r in 0 1 2 3; do
  (($(grep -c "adaptor rank $r\] warning: server gone: no answer from $ep for" "$WORK/solver.log") <= 1)) ||
    fail "rank $r said 'server gone' more than once"
done
# Ranks 0 and 2 hold most of Listing 7's box: their frames exceed the queue after a few.
((total_dropped > 0)) || fail "no rank dropped anything with a 50 kB queue and no server"
# Close gives up after a second without progress instead of waiting forever. The run takes seconds; the
# bound is loose enough that only a close that hangs can reach it.
(($(date +%s) - start < 240)) || fail "the run took $(($(date +%s) - start)) s without a server: close did not give up"
echo "PASS"
