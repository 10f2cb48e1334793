#!/usr/bin/env bash
# A linear field written by a solver through the public adaptor API (tests/e2e/interp/linear_solver.cpp,
# 4 ranks under mpiexec, NaN in every ghost layer), streamed to a real `povstream serve` over loopback,
# read back by POV-Ray through the scene's own FIELD_DENS<id> functions. For interpolation 1 and 2, in
# both layouts: the solver's value at every cell centre, the linear field between the centres, next to
# every face of the box and across the rank borders, the boundary cell's value beyond the last centre at
# the domain's walls (trilinear), 0 outside the box.
source "$(dirname "$0")/lib.sh"
SOLVER="$BIN/povstream_linear_solver"

run_case() {  # run_case LAYOUT INTERPOLATION
  local layout="$1" interp="$2" dir="$WORK/$1-$2"
  mkdir -p "$dir"
  cat > "$dir/linear.prm" << PRM
povray {
  layout $layout;
  close_timeout 30;
  DensField { x L 2..11; y L 3..8; z L 2..7; field FIELD_DENS; range 0..10; precision 4; interpolation $interp; }
  DensField { field FIELD_DENS; range 0..10; precision 4; interpolation $interp; }
  camera { position L <6,5,30>; lookAt L <6,5,4>; pointlight { position L <6,5,30>; } }
}
PRM
  local ep
  ep=$(free_endpoint)
  start_server "$ep" "$dir/out"
  POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 4 "$SOLVER" "$dir/linear.prm" > "$dir/solver.log" 2>&1 ||
    { cat "$dir/solver.log"; fail "$layout/$interp: the solver failed"; }
  wait_server "$SERVER_PID" 120
  python3 "$HERE/interp/probe_linear.py" "$dir/out" "$interp" > "$dir/probe.txt" 2>&1 ||
    { cat "$dir/probe.txt" "$dir/out/probe.log" 2> /dev/null | tail -40; fail "$layout/$interp: the scene is not the solver's field"; }
  echo "$layout, interpolation $interp: $(tail -1 "$dir/probe.txt")"
}

for layout in seamless patches; do
  for interp in 1 2; do run_case "$layout" "$interp"; done
done
echo "PASS: linear field reproduced through the adaptor, the server and POV-Ray"
