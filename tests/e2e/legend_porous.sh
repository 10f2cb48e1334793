#!/usr/bin/env bash
# The legend's place on the real porous demo (solver-mini/cases/porous.prm, 600 steps: frames 0..2) from
# lbm-mini on 4 ranks through `povstream serve`, rendered by POV-Ray at the demo's 480x360 with and
# without the overlay (legend_check.py): in both cameras the labels are drawn and the overlay covers
# nothing of the domain's projection. The colours are not compared: the solids show through the plane's
# translucent media look (the canal's slice is the media look's colour test).
source "$(dirname "$0")/lib.sh"
out="$WORK/porous"
run_demo_case "$out" porous.prm
[[ -s "$out/dat/Frame_2.inc" ]] || fail "no dat/Frame_2.inc"
/usr/bin/python3 "$HERE/legend_check.py" "$out" "$WORK" --frame 2 --domain 64 64 12 \
  --points 31 31 0 12 0 64 --camera 0 --camera 1 ||
  fail "the legend is not beside the porous demo's domain"
echo "PASS"
