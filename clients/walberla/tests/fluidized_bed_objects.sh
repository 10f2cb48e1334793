#!/usr/bin/env bash
# App 3 on RANKS ranks: the scene's objects (position, rotation, force, present) are mesa_pd's spheres of the
# same step (its particle VTK output), spheres of every rank among them; the planes bounding the bed appear
# once; the camera, given in metres, is where the cells are; POV-Ray renders the last frame with tracks and
# forces.
source "$(dirname "$0")/lib.sh"
ranks=${1:-4}
run_case "$ranks" FluidizedBedMEM fluidized_bed.prm --domain 40,20,80 --dx 0.0005
! grep -q "duplicate record" "$OUT.log" || fail "an object was reported by two ranks"
# Frames after steps 10, 20, ..., 100; mesa_pd's VTK files (before each step) of 0, 10, ..., 90.
checked=0
while IFS=$'\t' read -r frame step _; do
  [[ "$frame" == \#* || "$step" -ge 100 ]] && continue
  python3 "$HERE/objects_check.py" "$OUT" "$WORK/vtk_out" "$step" "$frame" "$ranks" ||
    fail "frame $frame (step $step): the objects are not mesa_pd's"
  checked=$((checked + 1))
done < "$OUT/manifest.tsv"
[[ $checked == 9 ]] || { cat "$OUT/manifest.tsv"; fail "expected frames of steps 10 to 90, checked $checked"; }
# The povray block speaks in metres: its camera lands in cells (dx 0.5 mm), as POV-Ray's <x, z, y>.
grep -q "location <20, 40, -90>" "$OUT/Cam0.pov" && grep -q "look_at <20, 40, 10>" "$OUT/Cam0.pov" ||
  { grep -n "location\|look_at" "$OUT/Cam0.pov"; fail "the camera in metres is not where the cells are"; }
# The bed's bounding half-spaces (global particles, on every rank) are drawn once, as planes.
last=$(grep -vc "^#" "$OUT/manifest.tsv")
planes=$(grep -c "^plane" "$OUT/dat/Objects_$((last - 1)).inc" || true)
[[ "$planes" -ge 1 ]] || fail "no plane in the last frame"
"$POVSTREAM_BIN/povstream" render "$OUT" --frames $((last - 1)) --size 160x240 > "$WORK/render.log" 2>&1 ||
  { cat "$WORK/render.log"; fail "POV-Ray cannot render the last frame"; }
echo PASS
