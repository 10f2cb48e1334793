#!/usr/bin/env bash
# Hostile and broken input (docs/RELIABILITY.md): a real `povstream serve` takes a barrage of malformed
# messages of every class from a hostile client (tests/server/hostile_client.cpp) while a real lbm-mini run
# on 2 ranks streams to it. The good run's frames are all there, complete, and byte for byte those of the
# same run streamed to a quiet server; the server's RSS stays bounded; the rejections are logged and
# counted; SIGTERM stops it cleanly. Then, on a fresh server, the hostile client's own run: its malformed
# payloads are refused or discard their frames, its frames of NaN and absurd objects are written and parse
# in POV-Ray, and its valid frames are still acknowledged.
# usage: hostile_barrage.sh BIN_DIR HOSTILE_CLIENT
source "$(dirname "$0")/lib.sh"
CLIENT="${2:?usage: $0 BIN_DIR HOSTILE_CLIENT}"
CASE="$HERE/cases/canal-small.prm"
STEPS=300  # 6 frames
RSS_LIMIT_KB=$((384 * 1024))

serve() {  # serve ENDPOINT OUT: a standing server (no --exit-after-run); sets SERVER_PID
  "$BIN/povstream" serve --listen "$1" --out "$2" > "$2.log" 2>&1 &
  SERVER_PID=$!
  SERVERS+=("$SERVER_PID")
}
manifest_has() { [[ $(frames_in_manifest "$1") == "$2" ]]; }
# The run directory under DIR that holds a manifest with frames ("" if none yet).
run_dir() {
  local m
  for m in $(find "$1" -name manifest.tsv); do
    [[ $(frames_in_manifest "$(dirname "$m")") != 0 ]] && dirname "$m" && return 0
  done
  return 0
}
own_written() { local d; d=$(run_dir "$1"); [[ -n "$d" ]] && manifest_has "$d" "$2"; }
# The directory under DIR of run RUN (its manifest's first line names it; "" if none yet).
dir_of_run() { grep -l "^# povstream manifest: run $2\$" $(find "$1" -name manifest.tsv) 2> /dev/null | head -1 | xargs -r dirname; }
run_has() { local d; d=$(dir_of_run "$1" "$2"); [[ -n "$d" ]] && manifest_has "$d" "$3"; }
stop_server() {  # stop_server PID LOG: SIGTERM, exit 0 within 60 s
  kill -TERM "$1"
  wait_server "$1" 60
  grep -q "stopped: " "$2" || fail "no summary in $2"
}

# The reference: the same run to a quiet server.
ep=$(free_endpoint)
start_server "$ep" "$WORK/ref"
run_solver 2 "$ep" "$CASE" --steps $STEPS > "$WORK/ref-solver.log" 2>&1 ||
  { cat "$WORK/ref-solver.log"; fail "reference solver failed"; }
wait_server "$SERVER_PID" 120
frames=$(frames_in_manifest "$WORK/ref")
[[ $frames == 6 ]] || fail "the reference run wrote $frames frames, expected 6"

# The same run under the barrage.
ep=$(free_endpoint)
out="$WORK/out"
serve "$ep" "$out"
pid=$SERVER_PID
# Paced (--step-time), so that the run is still live when the barrage comes, however fast the machine: the
# good run's id in the barrage must meet a run in progress.
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$BIN/lbm-mini" "$CASE" --steps $STEPS --step-time 0.005 \
  > "$WORK/solver.log" 2>&1 &
solver=$!
wait_for 60 "the good run says hello" grep -q "\] run [0-9a-f]*: 2 ranks" "$out.log"
run=$(sed -n 's/.*\] run \([0-9a-f]*\): 2 ranks.*/\1/p' "$out.log" | head -1)
( while kill -0 "$pid" 2> /dev/null; do
  awk '/VmRSS/ {print $2}' "/proc/$pid/status" 2> /dev/null
  sleep 0.1
done > "$WORK/rss.txt" ) &
sampler=$!
# The ranks wait (SIGSTOP) until a whole round of the barrage is in: it certainly meets the live run, on
# any machine; further rounds go on while the run streams.
ranks=$(pgrep -P "$solver" -x lbm-mini | tr '\n' ' ')
[[ -n "$ranks" ]] || fail "no lbm-mini ranks under mpiexec $solver"
kill -STOP $ranks 2> /dev/null || fail "the good run finished before the barrage: nothing was tested"
"$CLIENT" "$ep" --good-run "$run" --good-ranks 2 --until "$WORK/solver-done" --round-done "$WORK/round" --big \
  > "$WORK/client.log" 2>&1 &
client=$!
wait_for 120 "a round of the barrage" test -e "$WORK/round"
kill -CONT $ranks
wait "$solver" || { cat "$WORK/solver.log"; fail "the good run's solver failed under the barrage"; }
touch "$WORK/solver-done"
wait "$client" || { cat "$WORK/client.log"; fail "the hostile client failed"; }
cat "$WORK/client.log"
# The good run's directory: the output directory or a run-<id> below it, whichever run wrote first (the
# hostile client's own run is live beside it).
wait_for 60 "the good run's frames are written" run_has "$out" "$run" 6
good=$(dir_of_run "$out" "$run")
stop_server "$pid" "$out.log"
wait "$sampler" || true

# Every frame of the good run, complete, byte for byte the reference's.
n=0
for f in "$WORK"/ref/dat/*.df3; do
  cmp "$f" "$good/dat/$(basename "$f")" || fail "$(basename "$f") differs from the quiet server's"
  n=$((n + 1))
done
[[ $n == 12 ]] || fail "expected 12 df3 files (6 frames x 2 DensFields), found $n"
grep -q "adaptor rank 0\] closed: 6 frames produced, 6 sent, 6 delivered" "$WORK/solver.log" ||
  { grep "closed:" "$WORK/solver.log"; fail "the good run's frames were not all delivered"; }
# The rejections: logged (the first in full, then every 100th) and counted in the summary.
tried=$(sed -n 's/^malformed inputs tried: //p' "$WORK/client.log")
must=$(sed -n 's/^inputs the server must reject: //p' "$WORK/client.log")
rejected=$(sed -n 's/.*stopped: .* messages (.* MB), \([0-9]*\) rejected,.*/\1/p' "$out.log")
discarded=$(sed -n 's/.*stopped: .* rejected, .* frames written, \([0-9]*\) discarded,.*/\1/p' "$out.log")
echo "malformed inputs tried: $tried, of which the server must reject $must; rejected: $rejected; frames discarded: $discarded"
# Every input but the part beyond ZMQ_MAXMSGSIZE (its connection is dropped before it is read) and those
# judged in the hostile run's frames is a message the server reads and rejects; those frames are discarded.
[[ -n "$must" && "$must" -gt 0 ]] || fail "the client did not say which inputs must be rejected"
((rejected >= must - 1)) || fail "$must inputs to reject, only $rejected rejected"
((discarded > 0)) || fail "no frame of the hostile run was discarded: its malformed frames were not judged"
grep -q "rejected message #1: " "$out.log" || fail "no rejection logged"
grep -q "run $run done: 6 frames written to .*, 0 discarded" "$out.log" || fail "frames of the good run were discarded"
max_rss=$(sort -n "$WORK/rss.txt" | tail -1)
echo "server VmRSS: at most $((max_rss / 1024)) MiB over $(wc -l < "$WORK/rss.txt") samples"
((max_rss < RSS_LIMIT_KB)) || fail "the server's RSS reached $max_rss kB (limit $RSS_LIMIT_KB kB)"

# The hostile client's own run, on a fresh server.
ep=$(free_endpoint)
own="$WORK/own"
own_log="$own.log"
serve "$ep" "$own"
pid=$SERVER_PID
"$CLIENT" "$ep" --own-frames 3 --big > "$WORK/own-client.log" 2>&1 ||
  { cat "$WORK/own-client.log"; fail "the server did not acknowledge the hostile run's valid frames"; }
wait_for 60 "the hostile run's frames are written" own_written "$own" 5
stop_server "$pid" "$own_log"
# Its `filename ../../../hostile-escape` wrote nothing outside the output directory.
for d in "$own/../../../hostile-escape" "$own/../../hostile-escape" "$own/../hostile-escape" /hostile-escape; do
  [[ ! -e "$d" ]] || fail "the hostile run wrote $d, outside its output directory"
done
own=$(run_dir "$own")
cat "$WORK/own-client.log"
for what in "is not inside the cells the DensField ships" "is not inside the CellField's" \
  "a Surface payload box <0,1,1> to <2,2,2> is not inside the domain" "CellField pieces stored, the most a rank may have" \
  "announced 5 payloads, 0 arrived" "carries configuration digest" "record 2: position\[0\] is nan" \
  "size\[0\] is 1.0000000000000001e+300 (absurd" "1 NaN values written as 0" "normals were NaN or infinite"; do
  grep -q -- "$what" "$own_log" || { grep -v suppressed "$own_log" | head -80; fail "not in the log: $what"; }
done
# The frame of NaN, infinities and absurd objects parses and renders in POV-Ray.
first=$(awk '!/^#/ {print $1}' "$own/manifest.tsv" | sort -n | head -1)
(cd "$own" && povray -D +W16 +H16 Declare=timestep="$first" +ICam0.pov +O"$WORK/hostile.png" > "$WORK/pov.log" 2>&1) ||
  { cat "$WORK/pov.log"; fail "POV-Ray rejects the frame of hostile values"; }
[[ -s "$WORK/hostile.png" ]] || fail "no picture"
echo "PASS: $tried malformed inputs under a live run, its 6 frames intact"
