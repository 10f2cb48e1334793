#!/usr/bin/env bash
# bench_field_source, the solver of the report's DensField measures, ships exactly its volume: a seeded
# float64 volume streamed from 2 ranks to a real `povstream serve` gives, in every frame, the df3 that
# `povstream df3` makes of the same raw file offline, byte for byte; an interior box with interpolation 1
# takes its halo from the neighbour rank's cells, never from the NaN ghost layers (the server would warn);
# every frame is delivered, and the bytes reported per frame are the whole domain's plus the grown box's.
source "$(dirname "$0")/../tests/e2e/lib.sh"
python3 - "$WORK/v.raw" << 'PY'
import random, struct, sys
rng = random.Random(7)
open(sys.argv[1], "wb").write(struct.pack("<%dd" % (20 * 16 * 12), *(rng.uniform(-1, 3) for _ in range(20 * 16 * 12))))
PY
cat > "$WORK/case.prm" << 'PRM'
povray {
  queue block;
  camera { position L <10,8,40>; lookAt L <10,8,6>; pointlight { position L <10,8,40>; } }
  DensField { field FIELD_DENS; range -1..3; precision 2; }
  DensField { x L 3..18; y L 3..14; z L 3..10; field FIELD_DENS; range -1..3; precision 2; interpolation 1; }
}
PRM
ep=$(free_endpoint)
start_server "$ep" "$WORK/out"
touch "$WORK/go" "$WORK/go.end"  # no pause: both waits of --go pass at once
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$BIN/bench_field_source" "$WORK/case.prm" "$WORK/v.raw" \
  20 16 12 3 --go "$WORK/go" > "$WORK/source.log" 2>&1 || { cat "$WORK/source.log"; fail "bench_field_source failed"; }
wait_server "$SERVER_PID" 60
grep -q "^bytes_per_frame $(((20 * 16 * 12 + 18 * 14 * 10) * 8))$" "$WORK/source.log" || { cat "$WORK/source.log"; fail "bytes per frame"; }
grep -q "frames produced 6 sent 6 delivered 6 dropped 0" "$WORK/source.log" || { cat "$WORK/source.log"; fail "frames"; }
grep -q "0 rejected, 3 frames written, 0 discarded, 0 incomplete" "$WORK/out.log" || { cat "$WORK/out.log"; fail "server"; }
! grep -E "\[(warning|error)\]" "$WORK/out.log" || fail "the server warned (NaN from a ghost layer?)"
"$BIN/povstream" df3 --in "$WORK/v.raw" --dims 20,16,12 --type f64 --range -1..3 --precision 2 --out "$WORK/offline.df3" > /dev/null
for f in 0 1 2; do
  cmp "$WORK/offline.df3" "$WORK/out/dat/DensField0_$f.df3" || fail "frame $f: the server's df3 is not the volume's"
done
echo "PASS"
