#!/usr/bin/env bash
# A coupling that outlives walberla::Environment closes during MPI_Finalize on every rank: each rank says
# so, the server hears every rank's goodbye and writes all three frames.
source "$(dirname "$0")/lib.sh"
cp "$APP_BIN/finalize.prm" "$WORK/"
OUT="$WORK/out"
start_server "$OUT"
run_app 2 FinalizeOrder finalize.prm
wait_server 30
[[ $(grep -c "povstream closed before MPI_Finalize ended: yes" "$WORK/app.log") == 2 ]] ||
  { cat "$WORK/app.log"; fail "a rank had not closed povstream when MPI_Finalize ended"; }
[[ $(grep -c "rank [01] closed" "$OUT.log") == 2 ]] || { cat "$OUT.log"; fail "the server did not hear both goodbyes"; }
[[ $(grep -vc "^#" "$OUT/manifest.tsv") == 3 ]] || { cat "$OUT/manifest.tsv"; fail "expected 3 frames"; }
echo PASS
