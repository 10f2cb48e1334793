#!/usr/bin/env bash
# A rank stops sending (kill -STOP) while the others go on, and comes back (kill -CONT): 4 ranks of
# fork_ranks stream to `povstream serve --rank-timeout 3`. While rank 2 is stopped, frames are written
# without it and marked incomplete (the server does not hold them back: they are written while it is still
# stopped); once it sends again it is waited for again, it catches up (fork_ranks keeps a solver's
# schedule), and the last frames are complete. Real POV-Ray parses an incomplete and a later complete frame.
source "$(dirname "$0")/lib.sh"
DRIVER="${2:?usage: $0 BIN_DIR FORK_RANKS}"
ep=$(free_endpoint)
out="$WORK/out"
frames=100
start_server "$ep" "$out" --rank-timeout 3
# Layout patches here (rank_dies.sh has the default, seamless): every stage writes its frame without rank 2.
sed 's/^povray {$/povray {\n  layout patches;/' "$HERE/cases/fork-ranks.prm" > "$WORK/fork-ranks.prm"
cp "$HERE/cases/Densities.dat" "$WORK/"
# The barrier before frame 95 only holds the run if this script is slow to resume rank 2.
"$DRIVER" "$WORK/fork-ranks.prm" "$ep" 4 "$frames" --interval 100 --wait 95 "$WORK/resumed" \
  > "$WORK/driver.out" 2> "$WORK/driver.err" &
driver=$!
wait_for 60 "the driver's ranks" grep -q "rank 3 pid" "$WORK/driver.out"
victim=$(awk '$1 == "rank" && $2 == 2 && $3 == "pid" {print $4}' "$WORK/driver.out")
manifest_has() { [[ $(frames_in_manifest "$out" 2> /dev/null) -ge $1 ]]; }
wait_for 60 "frames 0..3 written" manifest_has 4
kill -STOP "$victim"
# Frames are written while rank 2 is stopped: not held back.
wait_for 120 "rank 2's silence" grep -q "rank 2 silent for" "$out.log"
wait_for 60 "a frame written without rank 2" grep -q "missing rank(s) 2 (silent); written" "$out.log"
kill -CONT "$victim"
wait_for 60 "rank 2 sending again" grep -q "rank 2 sends again" "$out.log"
touch "$WORK/resumed"
wait "$driver" || { cat "$WORK/driver.out" "$WORK/driver.err"; fail "the driver failed"; }
wait_server "$SERVER_PID" 120
cat "$WORK/driver.out"
grep -m 30 -E "silent|sends again|closed|done" "$out.log" || true  # no pipe: head would SIGPIPE grep (pipefail)
grep -q "layout patches" "$out.log" || fail "the run is not in layout patches"

[[ $(grep -c "rank 2 silent for" "$out.log") == 1 ]] || fail "rank 2's silence is not logged once"
[[ $(grep -c "rank 2 sends again" "$out.log") == 1 ]] || fail "rank 2's return is not logged once"
[[ $(frames_in_manifest "$out") == "$frames" ]] || fail "expected $frames frames in manifest.tsv"
for r in 0 1 2 3; do grep -q "rank $r exited 0" "$WORK/driver.out" || fail "rank $r did not exit 0"; done
for r in 0 1 3; do
  grep -q "rank $r: produced $frames sent $frames delivered $frames dropped 0" "$WORK/driver.out" ||
    fail "rank $r's frames were not all delivered"
done
mapfile -t bad < <(sed -n 's/.*\] frame \([0-9]*\) (step [0-9]*) incomplete .*: 3 of 4 ranks, missing rank(s) 2 ([a-z ]*); written, marked incomplete$/\1/p' "$out.log" | sort -n)
[[ $(grep -c "incomplete (" "$out.log") == "${#bad[@]}" ]] || fail "an incomplete frame that does not name rank 2 alone"
(( ${#bad[@]} > 0 )) || fail "no frame was marked incomplete"
first=${bad[0]} last=${bad[-1]}
(( first >= 4 )) || fail "frame $first, before the stop, is incomplete"
(( last < frames - 1 )) || fail "the last frame is incomplete: frames did not wait for rank 2 again"
[[ "${bad[*]}" == "$(seq -s ' ' "$first" "$last")" ]] || fail "incomplete frames ${bad[*]}: not one stretch"
echo "frames 0..$((first - 1)) complete, $first..$last incomplete (3 of 4 ranks), $((last + 1))..$((frames - 1)) complete"
# Rank 2's parts of the incomplete frames came too late: not delivered; all its others were.
if grep -q "rank 2: produced $frames sent $frames .* dropped 0" "$WORK/driver.out"; then
  grep -q "rank 2: produced $frames sent $frames delivered $((frames - ${#bad[@]})) dropped 0" "$WORK/driver.out" ||
    fail "rank 2's delivered frames do not add up"
fi
if grep -q "status" "$out/manifest.tsv"; then
  for ((f = 0; f < frames; ++f)); do
    want="4/4	complete"
    ((f >= first && f <= last)) && want="3/4	incomplete"
    grep -qP "^$f\t[0-9]+\t$want\t" "$out/manifest.tsv" || fail "manifest line of frame $f is not '$want'"
  done
fi
# Every stage wrote the incomplete frame: DensField, CellField, objects, free surface.
f=$first
for file in dat/DensField0_$f.inc dat/CellField0_$f.inc dat/Objects_$f.inc dat/FreeSurface_$f.inc; do
  [[ -s "$out/$file" ]] || fail "frame $f (incomplete) has no $file"
done
for f in "$first" $((frames - 1)); do
  (cd "$out" && povray +W16 +H16 -D Declare=timestep=$f +ICam0.pov +O"$WORK/f$f.png" > "$WORK/pov$f.log" 2>&1) ||
    { cat "$WORK/pov$f.log"; fail "POV-Ray failed on frame $f"; }
  [[ -s "$WORK/f$f.png" ]] || fail "no picture of frame $f"
done
echo "PASS"
