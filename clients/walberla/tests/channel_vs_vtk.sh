#!/usr/bin/env bash
# App 1 against waLBerla's own VTK output of the same run:
#   channel_vs_vtk.sh RANKS FIELD_LAYOUT VELOCITY_GHOST_LAYERS SCENE_LAYOUT BLOCKS CELLS_PER_BLOCK CARTESIAN
# e.g. 2 zyxf 2 patches "4,2,2" "16,12,10" false. The povray block is replaced by one with DensFields of
# density, velocity (from the PDF field) and waLBerla's velocity field over the whole domain in every
# interpolation mode, and a CellField of the NoSlip cells (one box per cell); channel_check.py compares
# the last frame as POV-Ray evaluates it with the VTK files of the same step.
source "$(dirname "$0")/lib.sh"
ranks=$1 layout=$2 ghost=$3 scene=$4 blocks=$5 per=$6 cartesian=$7
prm="$WORK/channel.prm"
sed -e "/^povray/,\$d" -e "s/layout          fzyx;/layout          $layout;/" \
    -e "s/velocityGhostLayers 1;/velocityGhostLayers $ghost;/" -e "s/< 4, 2, 2 >/<$blocks>/" -e "s/< 16, 12, 10 >/<$per>/" \
    -e "s/cartesianSetup false;/cartesianSetup $cartesian;/" "$APP_BIN/channel.prm" > "$prm"
grep -q "layout          $layout;" "$prm" && grep -q "velocityGhostLayers $ghost;" "$prm" && grep -q "<$blocks>" "$prm" && grep -q "cartesianSetup $cartesian;" "$prm" ||
  fail "channel.prm changed: the test cannot set up its case"
specs=()
{
  echo "povray {"
  echo "  spacing 50; layout $scene;"
  echo "  camera { position L <32,-40,45>; lookAt L <28,12,8>; sky <0,0,1>; angle 55; pointlight { position L <0,-30,80>; rgb <1,1,1>; } }"
  echo "  CellField { field FLAG_FIELD; merge off; flag { value NoSlip; povvistype 1; } }"
  echo "  PovVisType { id 1; texture pigment{ rgb <0.8,0.8,0.8> }; }"
  echo "  PovVisType { id 2; texture pigment{ rgbt 0.9 }; no_shadow; hollow; }"
  id=0
  for field in density velocity velocity_field; do
    case $field in
      density) name=FIELD_DENSITY lo=0.8 hi=1.2 ;;
      velocity) name=FIELD_VELOCITY lo=0 hi=0.3 ;;
      velocity_field) name=FIELD_VELOCITY_FIELD lo=0 hi=0.3 ;;
    esac
    for interp in 0 1 2; do
      echo "  DensField { field $name; range $lo..$hi; precision 4; interpolation $interp; povvistype 2; }"
      specs+=("$id:$field:$lo:$hi:$interp:4")
      id=$((id + 1))
    done
  done
  echo "}"
} >> "$prm"
"$POVSTREAM_BIN/povstream" check "$prm" > "$WORK/check.log" 2>&1 || { cat "$WORK/check.log"; fail "povstream check refuses the file"; }
OUT="$WORK/out"
start_server "$OUT"
run_app "$ranks" Channel channel.prm
wait_server 60
grep -q "0 rejected" "$OUT.log" || { cat "$OUT.log"; fail "the server rejected messages"; }
bits=$(sed -n 's/.*povstream: flag field FLAG_FIELD: .*NoSlip \([0-9]*\).*/\1/p' "$WORK/app.log" | head -1)
[[ -n "$bits" ]] || { cat "$WORK/app.log"; fail "the app did not say which bits NoSlip has"; }
# Frames after steps 50, 100, 150, 200; waLBerla's VTK files of steps 0, 50, 100, 150 (written before each
# time step): the last step both have is 150.
steps=$(grep -v "^#" "$OUT/manifest.tsv" | awk -F'\t' '{ printf "%s ", $2 }')
[[ "$steps" == "50 100 150 200 " ]] || { cat "$OUT/manifest.tsv"; fail "expected frames of steps 50, 100, 150, 200"; }
step=150
last=$(awk -F'\t' -v s="$step" '!/^#/ && $2 == s { print $1 }' "$OUT/manifest.tsv")
python3 "$HERE/channel_check.py" "$OUT" "$WORK/vtk_out" "$step" "$last" "$bits" "${specs[@]}" ||
  fail "the scene is not waLBerla's last step"
"$POVSTREAM_BIN/povstream" render "$OUT" --frames "$last" --size 160x120 > "$WORK/render.log" 2>&1 ||
  { cat "$WORK/render.log"; fail "POV-Ray cannot render the frame"; }
[[ -s "$OUT/png/Cam0_$last.png" ]] || fail "no picture of the frame"
echo PASS
