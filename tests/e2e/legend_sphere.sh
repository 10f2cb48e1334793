#!/usr/bin/env bash
# The legend of a pigment look on the real sphere demo (solver-mini/cases/sphere.prm, its first 800 steps:
# frames 0..7) from lbm-mini on 4 ranks through `povstream serve`, rendered by POV-Ray at the demo's
# 480x360 with and without the overlay (legend_check.py): the bar of the velocity plane's viridis pigment
# (solver-mini/cases/PigmentLook.inc) shows the plane's colours at 0, 1/2 and the field's top where the
# sphere and its track leave the plane in view (camera 0); its labels are drawn and it covers nothing of
# the domain (camera 0; camera 1 follows the sphere from close by, so the domain fills its picture).
source "$(dirname "$0")/lib.sh"
out="$WORK/sphere"
run_demo_case "$out" sphere.prm --steps 800
[[ -s "$out/dat/Frame_7.inc" ]] || fail "no dat/Frame_7.inc"
# The plane's face the camera sees: POV-Ray <x, z, 27> for waLBerla (x, 28, z) (cell 28 covers 27..28).
/usr/bin/python3 "$HERE/legend_check.py" "$out" "$WORK" --frame 7 --domain 64 32 32 \
  --points 0 64 0 32 27 27 --camera 0 --colour-camera 0 --occluded ||
  fail "the legend does not show the sphere demo's plane as it should"
echo "PASS"
