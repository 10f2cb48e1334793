#!/usr/bin/env bash
# Streamlines around the canal's obstacle (solver-mini/cases/canal.prm, the demo's case, its first 1000
# steps: frames 0..3) from lbm-mini on 4 ranks through `povstream serve`: the VectorField's 12 lines,
# integrated on the server through the samples of every rank, never enter the obstacle (cells 20..30,
# lattice coordinates 19..30), the lines beside it are pushed aside, and real POV-Ray
# draws them from camera 0 (straight above) where their points project, in their speed's colour
# (streamlines_check.py). The lines lie in the slice's plane, under the half cell of its translucent media
# that tints them, so 80% of their points, not 90%, must show the colour map's hue.
source "$(dirname "$0")/lib.sh"
out="$WORK/canal"
run_demo_case "$out" canal.prm --steps 1000
[[ -s "$out/dat/VectorField0_3.inc" ]] || fail "no dat/VectorField0_3.inc"
grep -q "vectorfield0_lines = 12;" "$out/dat/VectorField0_3.inc" ||
  fail "not 12 lines: $(head -3 "$out/dat/VectorField0_3.inc")"
/usr/bin/python3 "$HERE/streamlines_check.py" "$out" "$WORK" --frame 3 --camera 0 \
  --solid 19 30 19 30 19 30 --deflect 0.3 --coloured 0.8 ||
  fail "the canal's streamlines are not drawn as they should be"
echo "PASS"
