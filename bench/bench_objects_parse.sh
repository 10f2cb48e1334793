#!/usr/bin/env bash
# POV-Ray's parse time of Objects scenes (issue 10): scenes of 1, 1000 and 100000 spheres with force cones
# (frame 0), and 1000 spheres with tracks at frame 49 (tracks of 50 positions), written by the server's
# own Objects stage (bench_objects --write-scene), parsed and rendered at 64x48 by the real POV-Ray.
# Prints a markdown table: include size, POV-Ray's own "Parse Time" and the wall time of the whole run,
# with the object<id>_* declarations (the default) and without them (Declare=object_declarations=0).
#   bench/bench_objects_parse.sh [BUILD_DIR] [POVRAY]
set -euo pipefail
BUILD="${1:-build}"
POVRAY="${2:-povray}"
WORK="$(mktemp -d /tmp/povstream-objects-parse.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT
echo "| objects | frame | tracks | include MB | POV-Ray parse s | total wall s | parse s, object_declarations=0 | total wall s, object_declarations=0 |"
echo "|---:|---:|---|---:|---:|---:|---:|---:|"
run() {  # run OBJECTS FRAMES
  local n="$1" frames="$2" dir="$WORK/s$1-$2" last=$(($2 - 1))
  mkdir -p "$dir"
  "$BUILD/bin/bench_objects" --write-scene "$dir" "$n" "$frames"
  local inc="$dir/dat/Objects_$last.inc"
  local row
  row=$(printf "| %s | %s | %s | %.2f" "$n" "$last" "$([[ $frames -gt 1 ]] && echo yes || echo no)" \
    "$(echo "$(stat -c %s "$inc") / 1000000" | bc -l)")
  for declarations in 1 0; do
    local t0 t1 parse
    t0=$(date +%s.%N)
    (cd "$dir" && "$POVRAY" -D +W64 +H48 Declare=timestep="$last" Declare=object_declarations=$declarations \
      +ICam0.pov +Oout.png > povray.log 2>&1) ||
      { tail -20 "$dir/povray.log"; echo "povray failed on $n objects" >&2; exit 1; }
    t1=$(date +%s.%N)
    parse=$(grep -o "Parse Time: .*(\([0-9.]*\) seconds)" "$dir/povray.log" | sed 's/.*(\([0-9.]*\) seconds)/\1/' | head -1)
    row+=$(printf " | %s | %.2f" "${parse:-?}" "$(echo "$t1 - $t0" | bc -l)")
  done
  echo "$row |"
}
run 1 1
run 1000 1
run 100000 1
run 1000 50
