#!/usr/bin/env bash
# A standing server killed with SIGKILL and started again with the same --out: what it had written stays
# as it was (every manifest line, every file byte for byte, the checksums right), a run that goes on
# resumes in its own directory without writing a frame number again, and ranks of the run the new server
# does not know are asked to say hello again (Ack.resend).
#   1. a hand-made rank (the run id chosen by the test) that answers Ack.resend as the adaptor does;
#   2. lbm-mini on 2 ranks, killed mid-run.
source "$(dirname "$0")/lib.sh"
RANK="${2:?usage: $0 BIN_DIR WIRE_RANK}"
listening() { grep -q "listening on" "$1"; }
serve() {  # serve EP OUT LOG: a standing server in the background; sets pid
  "$BIN/povstream" serve --listen "$1" --out "$2" >> "$3" 2>&1 &
  pid=$!
  SERVERS+=("$pid")
}
# snapshot DIR FILE: the manifest's frame lines and a checksum of every file they name.
snapshot() {
  python3 - "$1" > "$2" << 'PY'
import sys, hashlib
d = sys.argv[1]
for l in open(d + "/manifest.tsv"):
    if l.startswith("#"): continue
    print(l.rstrip("\n"))
    for f in l.split("\t")[4].split(","):
        print(" ", f, hashlib.sha256(open(d + "/" + f, "rb").read()).hexdigest())
PY
}
# checksums_right DIR: every file the manifest names has the CRC-32 it gives; no frame number twice.
checksums_right() {
  python3 - "$1" << 'PY'
import sys, zlib
d = sys.argv[1]
rows = [l.rstrip("\n").split("\t") for l in open(d + "/manifest.tsv") if not l.startswith("#")]
frames = [int(r[0]) for r in rows]
assert len(frames) == len(set(frames)), frames
for r in rows:
    for f, s in zip(r[4].split(","), r[6].split(",")):
        assert zlib.crc32(open(d + "/" + f, "rb").read()) == int(s, 16), (f, s)
PY
}

# --- 1. The hand-made rank: frames 0..4, server killed, frames 3..9 after the restart ------------------
ep=$(free_endpoint)
out="$WORK/out"
run=00c0ffee12345678
serve "$ep" "$out" "$WORK/a.log"
wait_for 60 "the server did not start" listening "$WORK/a.log"
"$RANK" "$ep" "$run" 0 4 > "$WORK/rank1.log" 2>&1 || { cat "$WORK/rank1.log" "$WORK/a.log"; fail "rank 1 failed"; }
has5() { [[ -f "$out/manifest.tsv" && $(frames_in_manifest "$out") == 5 ]]; }
wait_for 60 "frames 0..4 not written" has5
kill -9 "$pid"
wait "$pid" 2> /dev/null || true
snapshot "$out" "$WORK/before.txt"
cp "$out/manifest.tsv" "$WORK/manifest.before"
globals=$(stat -c %i "$out/Globals.inc")
serve "$ep" "$out" "$WORK/b.log"
wait_for 60 "the restarted server did not start" listening "$WORK/b.log"
"$RANK" "$ep" "$run" 3 9 --resume --bye > "$WORK/rank2.log" 2>&1 || { cat "$WORK/rank2.log" "$WORK/b.log"; fail "rank 2 failed"; }
grep -q "asked to say hello again" "$WORK/rank2.log" || fail "the rank was not asked to say hello again"
done_run() { grep -q "\] run $run done:" "$WORK/b.log"; }
wait_for 60 "the restarted server did not finish the run" done_run
kill -TERM "$pid"
wait "$pid" || fail "the restarted server exited with $?"
cat "$WORK/b.log"
grep -q "run $run is not known here (the server was restarted?): asked rank 0 to say hello again" "$WORK/b.log" ||
  fail "no resend request in the log"
grep -q "run $run resumed in $out: 5 frames already there (last frame 4)" "$WORK/b.log" || fail "no resume line"
grep -q "frame 3 (step 30) is already in $out/manifest.tsv: not written again" "$WORK/b.log" || fail "frame 3 written again?"
grep -q "frame 4 (step 40) is already in $out/manifest.tsv: not written again" "$WORK/b.log" || fail "frame 4 written again?"
[[ $(frames_in_manifest "$out") == 10 ]] || { cat "$out/manifest.tsv"; fail "expected frames 0..9"; }
# The old lines are kept as they were, at the start; the old files are byte for byte the same.
cmp -s <(head -c "$(stat -c %s "$WORK/manifest.before")" "$out/manifest.tsv") "$WORK/manifest.before" ||
  { diff "$WORK/manifest.before" "$out/manifest.tsv"; fail "the old manifest lines changed"; }
snapshot "$out" "$WORK/after.txt"
cmp -s <(head -n "$(wc -l < "$WORK/before.txt")" "$WORK/after.txt") "$WORK/before.txt" ||
  { diff "$WORK/before.txt" "$WORK/after.txt"; fail "files of frames 0..4 changed"; }
checksums_right "$out" || fail "a checksum in the manifest does not match its file"
[[ $(stat -c %i "$out/Globals.inc") == "$globals" ]] || fail "the unchanged static scene was written again"
[[ -z "$(find "$out" -name 'run-*')" ]] || fail "the resumed run went to another directory"
grep -q "1 run(s) served (1 resumed), 2 frame(s) already written not written again" "$WORK/b.log" ||
  fail "the summary does not say what was resumed"

# --- 2. lbm-mini killed mid-run ------------------------------------------------------------------------
ep=$(free_endpoint)
out="$WORK/lbm"
cp "$HERE/cases/Densities.dat" "$WORK/"
serve "$ep" "$out" "$WORK/c.log"
wait_for 60 "the server did not start" listening "$WORK/c.log"
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$BIN/lbm-mini" "$HERE/cases/canal-small.prm" --steps 1200 \
  > "$WORK/solver.log" 2>&1 &
solver=$!
SERVERS+=("$solver")
has3() { [[ -f "$out/manifest.tsv" && $(frames_in_manifest "$out") -ge 3 ]]; }
wait_for 120 "no frames written while the solver streams" has3
kill -9 "$pid"
wait "$pid" 2> /dev/null || true
snapshot "$out" "$WORK/lbm-before.txt"
old=$(frames_in_manifest "$out")
last_old=$(grep -v '^#' "$out/manifest.tsv" | tail -1 | cut -f1)
serve "$ep" "$out" "$WORK/d.log"
wait_for 60 "the restarted server did not start" listening "$WORK/d.log"
running=0
kill -0 "$solver" 2> /dev/null && running=1
wait "$solver" || { cat "$WORK/solver.log"; fail "the solver failed when its server was killed"; }
# Once every rank has said goodbye to the new server (adaptors that say hello again), its run is over.
resumed=0
grep -q "resumed in $out" "$WORK/d.log" && resumed=1
if ((resumed)); then wait_for 60 "the resumed run did not end" grep -q "\] run [0-9a-f]* done:" "$WORK/d.log"; fi
kill -TERM "$pid"
wait "$pid" || fail "the restarted server exited with $?"
tail -20 "$WORK/d.log"
snapshot "$out" "$WORK/lbm-after.txt"
cmp -s <(head -n "$(wc -l < "$WORK/lbm-before.txt")" "$WORK/lbm-after.txt") "$WORK/lbm-before.txt" ||
  { diff "$WORK/lbm-before.txt" "$WORK/lbm-after.txt"; fail "frames written before the kill changed"; }
checksums_right "$out" || fail "a checksum in the manifest does not match its file"
if ((running)); then
  # The ranks went on sending to the new server, which did not know their run: asked to say hello again.
  grep -q "is not known here (the server was restarted?): asked rank [01] to say hello again" "$WORK/d.log" ||
    fail "the new server did not ask the ranks of the unknown run to say hello again"
fi
if ((resumed)); then
  # The adaptor said hello again: the run went on in its directory, after the frames already there.
  grep -q "resumed in $out: $old frames already there (last frame $last_old)" "$WORK/d.log" || fail "wrong resume line"
  (($(frames_in_manifest "$out") > old)) || fail "no frame written after the restart"
  # After the restart: frames numbered after the last one there, marked as they are (a frame around the
  # restart may hold only the ranks that had said hello again: incomplete, heard < 2), and whole ones.
  awk -F'\t' -v last="$last_old" '!/^#/ && $1 > last {
      split($3, r, "/"); if (($4 == "complete") != (r[1] == r[2] && r[2] == 2)) bad = 1; if ($4 == "complete") whole++ }
    END {exit bad || whole == 0}' "$out/manifest.tsv" || { cat "$out/manifest.tsv"; fail "no whole frame after the restart, or a frame marked wrong"; }
  [[ -z "$(find "$out" -name 'run-*')" ]] || fail "the resumed run went to another directory"
else
  echo "the adaptor did not say hello again: nothing written after the restart"
  [[ $(frames_in_manifest "$out") == "$old" ]] || fail "frames written for a run the server did not know"
fi
echo "PASS"
