#!/usr/bin/env bash
# A rank dies (kill -9) while the others go on: 4 ranks of fork_ranks (separate processes, the real
# adaptor) stream every kind of data to `povstream serve --rank-timeout 2`. The frames before the death are
# complete; every frame from the one the rank did not finish on is written without it and marked
# incomplete (the log names rank 2); the live ranks' frames are all delivered; the server ends the run once
# they said Bye and rank 2 is gone; real POV-Ray parses the scene of an incomplete frame.
source "$(dirname "$0")/lib.sh"
DRIVER="${2:?usage: $0 BIN_DIR FORK_RANKS}"
ep=$(free_endpoint)
out="$WORK/out"
frames=60
start_server "$ep" "$out" --rank-timeout 2
"$DRIVER" "$HERE/cases/fork-ranks.prm" "$ep" 4 "$frames" --interval 50 > "$WORK/driver.out" 2> "$WORK/driver.err" &
driver=$!
wait_for 60 "the driver's ranks" grep -q "rank 3 pid" "$WORK/driver.out"
victim=$(awk '$1 == "rank" && $2 == 2 && $3 == "pid" {print $4}' "$WORK/driver.out")
manifest_has() { [[ $(frames_in_manifest "$out" 2> /dev/null) -ge $1 ]]; }
wait_for 60 "frames 0..3 written" manifest_has 4
kill -9 "$victim"
wait "$driver" || { cat "$WORK/driver.out" "$WORK/driver.err"; fail "the driver failed"; }
wait_server "$SERVER_PID" 120
cat "$WORK/driver.out"
grep -m 30 -E "silent|incomplete|sends again|closed|done" "$out.log" || true  # no pipe: head would SIGPIPE grep (pipefail)

grep -q "rank 2 killed by signal 9" "$WORK/driver.out" || fail "rank 2 was not killed"
for r in 0 1 3; do
  grep -q "rank $r: produced $frames sent $frames delivered $frames dropped 0" "$WORK/driver.out" ||
    fail "rank $r's frames were not all delivered"
done
[[ $(grep -c "rank 2 silent for" "$out.log") == 1 ]] || fail "rank 2's silence is not logged once"
[[ $(frames_in_manifest "$out") == "$frames" ]] || fail "expected $frames frames in manifest.tsv"
# The incomplete frames: from the first one rank 2 did not finish to the last, each naming rank 2.
mapfile -t bad < <(sed -n 's/.*\] frame \([0-9]*\) (step [0-9]*) incomplete .*: 3 of 4 ranks, missing rank(s) 2 ([a-z ]*); written, marked incomplete$/\1/p' "$out.log" | sort -n)
[[ $(grep -c "incomplete (" "$out.log") == "${#bad[@]}" ]] || fail "an incomplete frame that does not name rank 2 alone"
(( ${#bad[@]} > 0 )) || fail "no frame was marked incomplete"
first=${bad[0]}
(( first >= 4 )) || fail "frame $first, before the kill, is incomplete"
[[ "${bad[*]}" == "$(seq -s ' ' "$first" $((frames - 1)))" ]] || fail "incomplete frames ${bad[*]}: not $first..$((frames - 1))"
echo "frames 0..$((first - 1)) complete, $first..$((frames - 1)) incomplete (3 of 4 ranks)"
# The manifest's ranks and status columns, where the manifest has them.
if grep -q "status" "$out/manifest.tsv"; then
  for ((f = 0; f < frames; ++f)); do
    want="4/4	complete"
    ((f >= first)) && want="3/4	incomplete"
    grep -qP "^$f\t[0-9]+\t$want\t" "$out/manifest.tsv" || fail "manifest line of frame $f is not '$want'"
  done
fi
# Every stage wrote the incomplete frame: DensField, CellField, objects, free surface.
f=$first
for file in dat/DensField0_$f.df3 dat/CellField0_$f.inc dat/Objects_$f.inc dat/FreeSurface_$f.inc; do
  [[ -s "$out/$file" ]] || fail "frame $f (incomplete) has no $file"
done
# An incomplete frame's scene parses and renders in real POV-Ray, and so does a complete one.
for f in $((first - 1)) $((frames - 1)); do
  (cd "$out" && povray +W16 +H16 -D Declare=timestep=$f +ICam0.pov +O"$WORK/f$f.png" > "$WORK/pov$f.log" 2>&1) ||
    { cat "$WORK/pov$f.log"; fail "POV-Ray failed on frame $f"; }
  [[ -s "$WORK/f$f.png" ]] || fail "no picture of frame $f"
done
echo "PASS"
