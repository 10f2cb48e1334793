#!/usr/bin/env bash
# The legend on the real canal (solver-mini/cases/canal.prm, the demo's case, its first 1000 steps: frames
# 0..3) from lbm-mini on 4 ranks through `povstream serve`, rendered by POV-Ray at the demo's 480x360 with
# and without the overlay (legend_check.py): the bar of the slice's media look (DensField 0) shows the
# slice's colours at 0, 1/2 and the field's top (camera 0, straight above the slice); its labels are drawn
# and it covers nothing of the domain (both cameras). The isosurface's DensField 1 has no colour map, so
# no legend.
source "$(dirname "$0")/lib.sh"
out="$WORK/canal"
run_demo_case "$out" canal.prm --steps 1000
[[ -s "$out/dat/Frame_3.inc" ]] || fail "no dat/Frame_3.inc"
grep -q "#macro povstream_legend0" "$out/Globals.inc" || fail "no legend for the slice"
! grep -q "#macro povstream_legend1" "$out/Globals.inc" || fail "a legend for the isosurface's DensField"
# The slice's cell centres: POV-Ray <x, 24.5, y> for waLBerla (x, y, 25).
/usr/bin/python3 "$HERE/legend_check.py" "$out" "$WORK" --frame 3 --domain 50 50 50 \
  --points 0 50 24.5 24.5 0 50 --camera 0 --camera 1 --colour-camera 0 ||
  fail "the legend does not show the canal's slice as it should"
echo "PASS"
