#!/usr/bin/env bash
# The df3 files of a run on 1 rank and on 4 ranks (2x2x1 blocks) are identical byte for byte: the
# solver's fields are, the adaptor ships exact values, and the server stitches them seamlessly. So are the
# streamlines of a VectorField added to the case, which cross the ranks' borders: the server integrates
# them through one lattice of every rank's samples.
source "$(dirname "$0")/lib.sh"
sed 's|^povray {|povray {\n  VectorField { field FIELD_VELOCITY; stride 2; streamlines { line { from L <3,3,12.5>; to L <21,3,12.5>; count 6; } } }|' \
  "$HERE/cases/canal-small.prm" > "$WORK/case.prm"
cp "$HERE/cases/Densities.dat" "$WORK/"
grep -q "VectorField" "$WORK/case.prm" || fail "no VectorField added to the case"
for ranks in 1 4; do
  ep=$(free_endpoint)
  out="$WORK/out$ranks"
  start_server "$ep" "$out"
  run_solver "$ranks" "$ep" "$WORK/case.prm" --steps 150 > "$WORK/solver$ranks.log" 2>&1 ||
    { cat "$WORK/solver$ranks.log"; fail "solver on $ranks ranks failed"; }
  wait_server "$SERVER_PID" 180
done
n=0
for f in "$WORK"/out1/dat/*.df3; do
  cmp "$f" "$WORK/out4/dat/$(basename "$f")" || fail "$(basename "$f") differs between 1 and 4 ranks"
  n=$((n + 1))
done
[[ $n == 6 ]] || fail "expected 6 df3 files (3 frames x 2 DensFields), found $n"
for f in 0 1 2; do
  inc="dat/VectorField0_$f.inc"
  [[ -s "$WORK/out1/$inc" ]] || fail "no $inc"
  cmp "$WORK/out1/$inc" "$WORK/out4/$inc" || fail "$inc differs between 1 and 4 ranks"
done
grep -q "vectorfield0_lines = 6;" "$WORK/out1/dat/VectorField0_2.inc" ||
  fail "not 6 streamlines in the last frame: $(head -8 "$WORK/out1/dat/VectorField0_2.inc")"
# The lines reach past the ranks' border at y = 12 (POV-Ray <x, z, y>: the third coordinate).
python3 -c "
import re, sys
ys = [float(m) for m in re.findall(r'<[-0-9.e]+, [-0-9.e]+, ([-0-9.e]+)>', open(sys.argv[1]).read())]
sys.exit(0 if ys and min(ys) < 12 < max(ys) else 1)" "$WORK/out1/dat/VectorField0_2.inc" ||
  fail "the streamlines do not cross the ranks' border at y = 12"
echo "PASS: $n df3 files and 3 VectorField includes identical"
