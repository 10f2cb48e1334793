#!/usr/bin/env bash
# The user's check of the scene against the solver: lbm-mini on 2 ranks streams the small canal (density
# DensField with `interpolation 1` and `2`, both layouts) to `povstream serve`, dumps its final density
# (--dump-fields), and POV-Ray evaluates the scene's FIELD_DENS1 at the centres of 3000 random cells of
# the density box in the last frame: each is the solver's value within the quantization bound.
source "$(dirname "$0")/lib.sh"
for layout in seamless patches; do
  for interp in 1 2; do
    dir="$WORK/$layout-$interp"
    mkdir -p "$dir"
    sed -e "s/precision 4;/precision 4; interpolation $interp;/" -e "s/spacing 50;/spacing 50; layout $layout;/" \
      "$HERE/cases/canal-small.prm" > "$dir/case.prm"
    cp "$HERE/cases/Densities.dat" "$dir/"
    grep -q "interpolation $interp;" "$dir/case.prm" || fail "the case has no density DensField to change"
    ep=$(free_endpoint)
    start_server "$ep" "$dir/out"
    run_solver 2 "$ep" "$dir/case.prm" --steps 100 --dump-fields "$dir/final" > "$dir/solver.log" 2>&1 ||
      { cat "$dir/solver.log"; fail "$layout/$interp: solver failed"; }
    wait_server "$SERVER_PID" 120
    last=$(($(frames_in_manifest "$dir/out") - 1))
    [[ $last == 1 ]] || fail "$layout/$interp: expected 2 frames (steps 50 and 100), found $((last + 1))"
    python3 "$HERE/interp/probe_centres.py" "$dir/out" "$dir/final.rho" "$last" "$interp" > "$dir/probe.txt" 2>&1 ||
      { tail -20 "$dir/probe.txt"; fail "$layout/$interp: FIELD_DENS1 is not the solver's density at the cell centres"; }
    echo "$layout, interpolation $interp: $(tail -1 "$dir/probe.txt")"
  done
done
echo "PASS"
