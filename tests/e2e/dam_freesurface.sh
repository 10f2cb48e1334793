#!/usr/bin/env bash
# Listings 11 and 12 drive a real breaking-dam run: lbm-mini's free-surface solver on 4 MPI ranks puts the
# fill levels of its blocks, `povstream serve` meshes the free surface of every frame and composes it with
# the water's vis type, and real POV-Ray renders it with photons. The pixel check casts every pixel's ray
# through the solver's own fill levels of that step (--dump-fields): where the ray runs through water the
# picture differs from the same frame rendered without the surface (and the floor looks bluer, WaterInt's
# absorption); where it misses the water by more than a cell, the two pictures are the same.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
case_dir="$WORK/case"
mkdir -p "$case_dir"
cp "$HERE/cases/dam-small.prm" "$HERE/../../solver-mini/cases/FreeSurface.inc" \
  "$HERE/../../solver-mini/cases/DamTank.inc" "$case_dir/"
out="$WORK/out"
start_server "$ep" "$out"
run_solver 4 "$ep" "$case_dir/dam-small.prm" --dump-fields "$WORK/dump" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
cat "$WORK/solver.log" "$out.log"
grep -q "streaming fill levels" "$WORK/solver.log" || fail "lbm-mini did not stream its fill levels"
grep -q "adaptor rank 0\] closed: 2 frames produced, 2 sent, 2 delivered" "$WORK/solver.log" ||
  fail "not every frame was delivered"
drift=$(sed -n 's/.*largest relative mass drift \([^ ]*\).*/\1/p' "$WORK/solver.log")
python3 -c "import sys; sys.exit(0 if abs(float('$drift')) < 1e-12 else 1)" || fail "mass drift $drift"
grep -q " 0 rejected, 2 frames written, 0 discarded" "$out.log" || fail "the server refused or discarded something"

# Frame 1 (step 300): one mesh2 with the water's vis type.
inc="$out/dat/FreeSurface_1.inc"
[[ -s "$inc" ]] || fail "no $inc"
grep -q "mesh2" "$inc" || fail "$inc has no mesh2"
grep -rqs "WaterInt" "$out/Globals.inc" "$inc" || fail "the free surface does not use Listing 11's interior WaterInt"
grep -rqs "FreeSurface" "$out/Globals.inc" || fail "Globals.inc does not draw the free surface"
grep -rqs "photons" "$out/Globals.inc" "$out/res" || fail "no photons in the scene"

# The frame, and the same frame without its free surface (the include of a frame whose mesh is empty).
"$BIN/povstream" render "$out" --frames 1..1 --size 160x120 || fail "render failed"
cp -r "$out" "$WORK/dry"
rm -rf "$WORK/dry/png"
echo "#declare povstream_freesurface_triangles = 0;" > "$WORK/dry/dat/FreeSurface_1.inc"
"$BIN/povstream" render "$WORK/dry" --frames 1..1 --size 160x120 || fail "render without the surface failed"
for d in "$out" "$WORK/dry"; do [[ -f "$d/png/Cam0_1.png" ]] || fail "no $d/png/Cam0_1.png"; done
ffmpeg -loglevel error -y -i "$out/png/Cam0_1.png" -f image2 -vcodec ppm "$WORK/wet.ppm"
ffmpeg -loglevel error -y -i "$WORK/dry/png/Cam0_1.png" -f image2 -vcodec ppm "$WORK/dry.ppm"
python3 "$HERE/dam_check.py" "$WORK/wet.ppm" "$WORK/dry.ppm" "$WORK/dump.fill" 24,12,16 12,6,80,30 ||
  fail "the water is not where the fill levels say"
echo "PASS"
