#!/usr/bin/env bash
# What povstream costs a waLBerla application, in waLBerla's own timing pool (app 1, clients/walberla).
#   bench/walberla_cost.sh [BUILD] [ROUNDS]      after `make walberla WALBERLA_SOURCE=<dir>`
# Three runs of the channel on one rank, side by side, ROUNDS times in turn (default 3, medians reported):
#   none       no output (the povray block's spacing beyond the run, VTK writeFrequency 0);
#   povstream  a frame every N steps: density and velocity over the whole domain (2 bytes per voxel) and the
#              NoSlip cells, to `povstream serve` on the other core;
#   vtk        waLBerla's VTK output of the same fields every N steps (binary, as waLBerla writes by default).
# The solver runs on core 0 and the server on core 1 (taskset). Prints a markdown table: the time per step,
# and per frame what povstream's and VTK's functions took in the timing pool. RAW=FILE also appends every
# run's "mode step_seconds povstream_seconds vtk_seconds steps frames" to FILE (the report's walberla measure).
set -euo pipefail
BUILD=$(cd "${1:-build}" && pwd)
ROUNDS=${2:-3}
APP=$BUILD/walberla/build/bin/Channel
[[ -x "$APP" ]] || { echo "no $APP: run make walberla WALBERLA_SOURCE=<dir> first" >&2; exit 2; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
STEPS=400 N=50
BLOCKS="2, 2, 2" PER="48, 32, 32"   # 96 x 64 x 64 cells

prm() {  # prm MODE > file
  local spacing=100000 vtk=0
  [[ $1 == povstream ]] && spacing=$N
  [[ $1 == vtk ]] && vtk=$N
  sed -e "/^povray/,\$d" -e "s/timesteps       200;/timesteps       $STEPS;/" -e "s/< 4, 2, 2 >/< $BLOCKS >/" \
      -e "s/< 16, 12, 10 >/< $PER >/" -e "s/midpoint < 20, 12, 10 >; radius 6;/midpoint < 30, 32, 32 >; radius 12;/" \
      -e "s/writeFrequency 50;/writeFrequency $vtk;/" -e "s/checkFrequency 50;/checkFrequency 0;/" "$APP.prm"
  cat <<PRM
povray {
  spacing $spacing;
  camera { position L <48,-80,90>; lookAt L <48,32,32>; sky <0,0,1>; angle 50; pointlight { position L <0,-60,160>; rgb <1,1,1>; } }
  CellField { field FLAG_FIELD; flag { value NoSlip; povvistype 1; } }
  PovVisType { id 1; texture pigment{ rgb <0.8,0.8,0.8> }; }
  DensField { field FIELD_DENSITY; range 0.95..1.05; precision 2; povvistype 2; }
  DensField { field FIELD_VELOCITY; range 0..0.1; precision 2; povvistype 2; }
  PovVisType { id 2; texture pigment{ rgbt 0.9 }; no_shadow; hollow; }
}
PRM
}
cp "$(dirname "$APP")/channel.prm" "$APP.prm" 2>/dev/null || true

# run MODE: prints "step_seconds povstream_seconds vtk_seconds" (totals of the timing pool)
run() {
  local mode=$1 dir=$WORK/$1.$RANDOM
  mkdir -p "$dir" && prm "$mode" > "$dir/channel.prm"
  local port=$((20000 + RANDOM % 20000)) pid=
  if [[ $mode == povstream ]]; then
    taskset -c 1 "$BUILD/bin/povstream" serve --listen tcp://127.0.0.1:$port --out "$dir/out" --exit-after-run \
      > "$dir/serve.log" 2>&1 &
    pid=$!
  fi
  (cd "$dir" && POVSTREAM_ENDPOINT=tcp://127.0.0.1:$port taskset -c 0 "$APP" channel.prm > run.log 2>&1)
  [[ -z "$pid" ]] || wait "$pid"
  awk -F'|' '/\|/ && $3 ~ /[0-9]/ { name = $1; sub(/^\[0\][^ ]* */, "", name); gsub(/^ +| +$/, "", name);
              t = $3 + 0; total += t; if (name == "povstream") p += t; if (name ~ /^VTK/) v += t }
              END { printf "%.6f %.6f %.6f\n", total, p, v }' "$dir/run.log"
}

median() { sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }'; }
declare -A step pov vtk
for ((r = 0; r < ROUNDS; ++r)); do
  for mode in none povstream vtk; do
    read -r t p v < <(run "$mode")
    step[$mode]+="$t "$'\n'; pov[$mode]+="$p "$'\n'; vtk[$mode]+="$v "$'\n'
    [[ -z ${RAW:-} ]] || echo "$mode $t $p $v $STEPS $((STEPS / N))" >> "$RAW"
  done
done
frames=$((STEPS / N))
m() { printf '%s' "$1" | tr -s ' \n' '\n' | sed '/^$/d' | median; }
t_none=$(m "${step[none]}") t_pov=$(m "${step[povstream]}") t_vtk=$(m "${step[vtk]}")
p=$(m "${pov[povstream]}") v=$(m "${vtk[vtk]}")
echo "| run | time per step (ms) | vs no output | output per frame (ms) | output share of the run |"
echo "|---|---:|---:|---:|---:|"
awk -v s="$STEPS" -v f="$frames" -v tn="$t_none" -v tp="$t_pov" -v tv="$t_vtk" -v p="$p" -v v="$v" 'BEGIN {
  printf "| no output | %.2f | 1.000 | | |\n", 1000 * tn / s
  printf "| povstream every %d steps | %.2f | %.3f | %.2f | %.2f %% |\n", s / f, 1000 * tp / s, tp / tn, 1000 * p / f, 100 * p / tp
  printf "| VTK every %d steps | %.2f | %.3f | %.2f | %.2f %% |\n", s / f, 1000 * tv / s, tv / tn, 1000 * v / f, 100 * v / tv
  printf "\nVTK per frame / povstream per frame: %.1f\n", v / p }'
echo "(96 x 64 x 64 cells on one rank, $STEPS steps, $frames frames, medians of $ROUNDS rounds; timing pool totals)"
