#!/usr/bin/env bash
# Ctrl-C stops `povstream serve` cleanly: idle, and while lbm-mini streams to it and povray renders.
# It exits 0 with a one-line summary and manifest.tsv, and leaves no povray behind; a second signal
# exits at once (130/143) and takes the povray processes down with it.
source "$(dirname "$0")/lib.sh"
summary_re='\] stopped: [0-9]+ messages \([0-9.]+ MB\), [0-9]+ rejected, [0-9]+ frames written, [0-9]+ discarded, [0-9]+ incomplete, [0-9]+ rendered, [0-9]+ render failures'
listening() { grep -q "listening on" "$1"; }

# 1. Idle.
ep=$(free_endpoint)
out="$WORK/idle"
"$BIN/povstream" serve --listen "$ep" --out "$out" > "$out.log" 2>&1 &
pid=$!
SERVERS+=("$pid")
wait_for 60 "the idle server did not start" listening "$out.log"
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
cat "$out.log"
[[ $rc == 0 ]] || fail "SIGINT to an idle server: exit $rc, expected 0"
grep -q "terminate called" "$out.log" && fail "the idle server aborted"
grep -Eq "$summary_re" "$out.log" || fail "no summary line after SIGINT"
[[ $(grep -Ec "$summary_re" "$out.log") == 1 ]] || fail "more than one summary line"
grep -q "SIGINT: stopping" "$out.log" || fail "the signal was not acknowledged"
[[ -f "$out/manifest.tsv" && $(frames_in_manifest "$out") == 0 ]] || fail "no empty manifest.tsv from the idle server"

# 2. Busy: a long run of 2 ranks streams while every frame is rendered big (povray is busy at SIGINT).
ep=$(free_endpoint)
out="$WORK/busy"
sed 's/timesteps 300;/timesteps 1000000;/; s/progressEvery 300;/progressEvery 1000000;/' \
  "$HERE/cases/canal-small.prm" > "$WORK/long.prm"
cp "$HERE/cases/Densities.dat" "$WORK/"
"$BIN/povstream" serve --listen "$ep" --out "$out" --render local --workers 1 --size 3200x2400 \
  --antialias 0.1 > "$out.log" 2>&1 &
pid=$!
SERVERS+=("$pid")
wait_for 60 "the busy server did not start" listening "$out.log"
# mpiexec itself in the background (not a subshell running it), so that killing $solver ends the ranks.
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$BIN/lbm-mini" "$WORK/long.prm" > "$WORK/solver.log" 2>&1 &
solver=$!
SERVERS+=("$solver")
has_frames() { [[ -f "$out/manifest.tsv" && $(frames_in_manifest "$out") -ge 2 ]]; }
rendering() { [[ -n "$(povray_children "$pid")" ]]; }
wait_for 120 "no frames written while the solver streams" has_frames
wait_for 120 "no povray started by the server" rendering
children=$(povray_children "$pid")
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
still_streaming=0
kill -0 "$solver" 2> /dev/null && still_streaming=1
kill "$solver" 2> /dev/null || true
wait "$solver" 2> /dev/null || true
tail -5 "$out.log"
[[ $rc == 0 ]] || fail "SIGINT to a busy server: exit $rc, expected 0"
[[ $still_streaming == 1 ]] || fail "the solver was not streaming any more at SIGINT (the case is too short)"
grep -q "terminate called" "$out.log" && fail "the busy server aborted"
line=$(grep -E "$summary_re" "$out.log") || fail "no summary line after SIGINT"
written=$(echo "$line" | sed -E 's/.* ([0-9]+) frames written.*/\1/')
((written >= 2)) || fail "the summary says $written frames written"
[[ $(frames_in_manifest "$out") == "$written" ]] ||
  fail "manifest.tsv lists $(frames_in_manifest "$out") frames, the summary says $written"
for f in $(grep -v '^#' "$out/manifest.tsv" | cut -f1); do
  [[ -s "$out/dat/DensField0_$f.df3" && -s "$out/dat/DensField1_$f.df3" ]] || fail "frame $f in the manifest has no df3"
done
echo "$line" | grep -q "renders not done (povstream render" || fail "the summary does not count the renders left"
for c in $children; do alive "$c" && fail "povray $c outlived the server"; done
[[ -z "$(povray_in "$out")" ]] || fail "povray still running in $out: $(povray_in "$out")"
ls -a "$out/png" | grep -q '\.tmp\.png$' && fail "temporary pictures left in $out/png: $(ls -a "$out/png")"

# 3. A second signal while the first is being handled: exit at once, nonzero, povray gone. The server
# is stopped while both signals arrive so that neither can finish the clean stop before the other.
ep=$(free_endpoint)
out="$WORK/twice"
"$BIN/povstream" serve --listen "$ep" --out "$out" --render local --workers 1 --size 3200x2400 \
  --antialias 0.1 > "$out.log" 2>&1 &
pid=$!
SERVERS+=("$pid")
wait_for 60 "the third server did not start" listening "$out.log"
run_solver 1 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver2.log" 2>&1 || fail "solver failed"
wait_for 120 "no povray started by the third server" rendering
children=$(povray_children "$pid")
kill -STOP "$pid"
kill -INT "$pid"
kill -TERM "$pid"
kill -CONT "$pid"
rc=0
wait "$pid" || rc=$?
tail -3 "$out.log"
[[ $rc == 130 || $rc == 143 ]] || fail "a second signal: exit $rc, expected 130 or 143"
grep -q "again: exiting at once" "$out.log" || fail "the second signal was not acknowledged"
gone() { for c in $children; do alive "$c" && return 1; done; return 0; }
wait_for 30 "povray outlived a server that exited at once" gone
echo "PASS"
