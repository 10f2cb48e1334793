#!/usr/bin/env bash
# 4 MPI ranks of lbm-mini stream to `povstream serve` over TCP on loopback; every frame is written,
# the scene is parsed and rendered by real POV-Ray, and the picture shows the velocity slice.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 4 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 180
cat "$out.log"

# Rank 0's adaptor reports what it cost the solver, once per run: frames, and time per frame.
line=$(grep "adaptor rank 0\] closed: 6 frames produced, 6 sent, 6 delivered (acknowledged by the server), 0 dropped; .* ms per frame" \
  "$WORK/solver.log") || { cat "$WORK/solver.log"; fail "rank 0 did not report the adaptor's cost"; }
[[ $(grep -c "\] closed:" "$WORK/solver.log") == 1 ]] || fail "the cost line must come from rank 0 only"
grep -qE "frames delivered [0-6] dropped 0  adaptor [0-9.]* ms/frame" "$WORK/solver.log" ||
  fail "lbm-mini's progress line lacks the adaptor's time per frame"
echo "$line"

# Steps 0? No: lbm-mini writes after steps 50, 100, ..., 300 -> frames 0..5, numbered from 0.
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames in manifest.tsv"
grep -q "rejected" "$out.log" && grep -q " 0 rejected" "$out.log" || fail "server rejected messages"
for f in 0 1 2 3 4 5; do
  # Listing 4's slice: 24x24x1 cells, 1 byte; Listing 7's box: x 5..19, y 5..12, z 1..24, 4 bytes.
  [[ $(stat -c %s "$out/dat/DensField0_$f.df3") == $((6 + 24 * 24 * 1)) ]] || fail "DensField0_$f.df3 size"
  [[ $(stat -c %s "$out/dat/DensField1_$f.df3") == $((6 + 15 * 8 * 24 * 4)) ]] || fail "DensField1_$f.df3 size"
done
[[ -f "$out/res/resource0.inc" ]] && cmp -s "$out/res/resource0.inc" "$HERE/cases/Densities.dat" ||
  fail "the user resource did not travel intact"
grep -q '#include "colors.inc"' "$out/Globals.inc" || fail "standard resource not included"

# Real POV-Ray parses and renders the last frame.
"$BIN/povstream" render "$out" --frames 5 --size 160x120 || fail "render failed"
png="$out/png/Cam0_5.png"
[[ -f "$png" ]] || fail "no $png"
ffmpeg -loglevel error -y -i "$png" -f image2 -vcodec ppm "$WORK/frame.ppm"
python3 "$HERE/image_check.py" "$WORK/frame.ppm" velocity-slice || fail "the picture does not show the slice"

# A frame that was never written is a clear POV-Ray error, not a silent empty picture.
if (cd "$out" && povray -D +W32 +H24 Declare=timestep=99 +ICam0.pov +O"$WORK/x.png" > "$WORK/missing.log" 2>&1); then
  fail "rendering a missing frame succeeded"
fi
grep -q "99" "$WORK/missing.log" || fail "the error does not name the missing frame"

"$BIN/povstream" movie "$out" > "$WORK/movie.txt" || fail "movie failed"
[[ -s "$out/Cam0.mp4" ]] || fail "no movie"
echo "PASS"
