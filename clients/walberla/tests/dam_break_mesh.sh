#!/usr/bin/env bash
# App 2 on RANKS ranks (default 4): every frame's mesh is closed and manifold, is the mesh of waLBerla's own
# fill levels of that step (its VTK output), and holds their volume; frames after load balancing moved
# blocks between ranks are among them; POV-Ray renders the last one.
source "$(dirname "$0")/lib.sh"
ranks=${1:-4}
run_case "$ranks" DamBreakCylindrical dam_break.prm --domain 48,8,48
! grep -a -q "NaN or infinite" "$OUT.log" || fail "non-finite fill levels: the simulation is unstable"
# Frames after steps 20, 40, ..., 200; waLBerla's VTK files (before each step) of 0, 20, ..., 180.
pairs=()
while IFS=$'\t' read -r frame step _; do
  [[ "$frame" == \#* || "$step" -ge 200 ]] || pairs+=("$step:$frame")
done < "$OUT/manifest.tsv"
[[ ${#pairs[@]} == 9 ]] || { cat "$OUT/manifest.tsv"; fail "expected frames of steps 20 to 180"; }
moved=$(grep -a "povstream: step [0-9]*: this rank holds" "$WORK/app.log" | grep -v " 0 arrived and 0 left" | sed -n 's/.*povstream: step \([0-9]*\):.*/\1/p' | sort -un | tr '\n' ' ')
if [[ "$ranks" -gt 1 ]]; then
  [[ -n "$moved" ]] || fail "load balancing moved no block: nothing after a move was tested"
  echo "frames after load balancing moved blocks: steps $moved"
fi
python3 "$HERE/mesh_check.py" "$POVSTREAM_BIN/povstream" "$OUT" "$WORK/vtk-out" 48,8,48 "${pairs[@]}" ||
  fail "a frame's mesh is not waLBerla's free surface"
# POV-Ray parses and renders the last frame: the mesh with waLBerla's own normals, water's vis type.
last=$(($(grep -vc "^#" "$OUT/manifest.tsv") - 1))
"$POVSTREAM_BIN/povstream" render "$OUT" --frames "$last" --size 160x120 > "$WORK/render.log" 2>&1 ||
  { cat "$WORK/render.log"; fail "POV-Ray cannot render the last frame"; }
[[ -s "$OUT/png/Cam0_$last.png" ]] || fail "no picture of the last frame"
echo PASS
