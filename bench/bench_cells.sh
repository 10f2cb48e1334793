#!/usr/bin/env bash
# CellFields: merged boxes against one box per cell (the report), for seeded porous media (random
# overlapping spheres, 40 % solid) at several sizes up to the report's 941x941x45 and a sparse geometry.
# Per case: object count, `povstream cells` build time against a memcpy of the raw flag field, and
# POV-Ray's parse time and peak memory for a 1x1 image (parse only, in effect), each way.
#   bench/bench_cells.sh [BUILD_DIR]        sizes up to 400x400x45 (a minute or two)
#   POVSTREAM_BENCH_CELLS_FULL=1 ...         also 941x941x45; one box per cell there takes ~100 s, 5 GB
# Prints a markdown table. Needs povray and /usr/bin/time (GNU time).
set -euo pipefail
BUILD=${1:-build}
BIN=$(cd "$BUILD/bin" && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

cases=("porous 100 100 45 0.4 1 8" "porous 200 200 45 0.4 1 8" "porous 400 400 45 0.4 1 8"
       "sparse 400 400 45 20 1")
[[ "${POVSTREAM_BENCH_CELLS_FULL:-0}" == 1 ]] && cases+=("porous 941 941 45 0.4 1 8")

# povray parse+bounding time (its own statistics) and peak RSS of one run: "parse+bound_s rss_mb wall_s".
pov_stats() {
  local inc=$1
  printf 'camera { location <0, 200, -100> look_at <50, 0, 50> }\nlight_source { <0, 500, -200> color rgb 1 }\n#include "%s"\n' \
    "$inc" >scene.pov
  /usr/bin/time -v povray +Iscene.pov +W1 +H1 -D +O/dev/null >pov.log 2>&1
  local parse rss wall
  # POV-Ray's parse and bounding (BVH) time: what passes before the first pixel.
  parse=$(sed -n 's/.*Parse Time:.*(\([0-9.]*\) seconds).*/\1/p' pov.log)
  bound=$(sed -n 's/.*Bounding Time:.*(\([0-9.]*\) seconds).*/\1/p' pov.log)
  parse=$(awk -v a="$parse" -v b="$bound" 'BEGIN{printf "%.2f+%.2f", a, b}')
  rss=$(awk '/Maximum resident set size/ {printf "%.0f", $6/1024}' pov.log)
  wall=$(awk '/Elapsed \(wall clock\)/ {n=split($8,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' pov.log)
  echo "${parse:-?} ${rss:-?} ${wall:-?}"
}

echo "| case | cells selected | objects per cell | objects merged | ratio | build s (memcpy s) | parse+bounding s per cell / merged | peak MB per cell / merged |"
echo "|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  read -r mode x y z _ <<<"$c"
  "$BIN/gen_cells" $c field.raw >gen.log
  "$BIN/povstream" cells --in field.raw --dims "$x,$y,$z" --flag 1 --out merged.inc >merged.log
  "$BIN/povstream" cells --in field.raw --dims "$x,$y,$z" --flag 1 --out percell.inc --merge off >percell.log
  om=$(sed -n 's/.*: \([0-9]*\) objects.*/\1/p' merged.log)
  oc=$(sed -n 's/.*: \([0-9]*\) objects.*/\1/p' percell.log)
  sel=$(sed -n 's/.* for \([0-9]*\) of.*/\1/p' merged.log)
  build=$(sed -n 's/time: build \([0-9.]*\) s.*memcpy of the raw field \([0-9.]*\) s/\1 (\2)/p' merged.log)
  read -r pm rm _ <<<"$(pov_stats merged.inc)"
  read -r pc rc _ <<<"$(pov_stats percell.inc)"
  ratio=$(awk -v a="$oc" -v b="$om" 'BEGIN{printf "%.0fx", a/b}')
  echo "| $mode ${x}x${y}x${z} | $sel | $oc | $om | $ratio | $build | $pc / $pm | $rc / $rm |"
  rm -f merged.inc percell.inc
done
