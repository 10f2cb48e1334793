#!/usr/bin/env bash
# Listing 10 drives a real run: lbm-mini on 4 MPI ranks puts its flag field, the adaptor sends each flag's
# selection mask (whole once, then `unchanged`), `povstream serve` writes the CellField include of every
# frame and the CellField section of Globals.inc, and real POV-Ray renders the cells: a pixel check finds
# the solid block (flag 256, grey) in the centre and the moving wall (flag 512, blue) towards y = max.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 4 "$ep" "$HERE/cases/cellfield-listing10.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 60
cat "$out.log"
grep -q "streaming FLAG_FIELD" "$WORK/solver.log" || fail "lbm-mini did not stream its flag field"
grep -q "adaptor rank 0\] closed: 2 frames produced, 2 sent, 2 delivered" "$WORK/solver.log" ||
  { cat "$WORK/solver.log"; fail "not every frame was delivered"; }
grep -q " 0 rejected, 2 frames written, 0 discarded" "$out.log" || fail "the server refused or discarded something"

# Steps 10 and 20: frames 0 and 1, the second made of `unchanged` masks resolved by the server's ingest.
for f in 0 1; do
  inc="$out/dat/CellField0_$f.inc"
  [[ -s "$inc" ]] || fail "no $inc"
done
# The same cells in both frames: as many objects in the second (made of unchanged masks) as in the first.
boxes0=$(grep -o "box" "$out/dat/CellField0_0.inc" | wc -l)
boxes1=$(grep -o "box" "$out/dat/CellField0_1.inc" | wc -l)
[[ $boxes0 -gt 0 && $boxes0 == "$boxes1" ]] ||
  fail "frame 0 has $boxes0 boxes, frame 1 $boxes1 (unchanged masks not resolved to the same cells?)"
grep -q "CellField" "$out/Globals.inc" || fail "Globals.inc has no CellField section"

# Real POV-Ray parses and renders both frames; the later one is checked pixel by pixel.
"$BIN/povstream" render "$out" --frames 0..1 --size 160x160 || fail "render failed"
for f in 0 1; do [[ -f "$out/png/Cam0_$f.png" ]] || fail "no Cam0_$f.png"; done
ffmpeg -loglevel error -y -i "$out/png/Cam0_1.png" -f image2 -vcodec ppm "$WORK/frame.ppm"
python3 "$HERE/image_check.py" "$WORK/frame.ppm" cells || fail "the picture does not show the cells"
echo "PASS"
