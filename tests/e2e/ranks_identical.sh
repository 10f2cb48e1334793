#!/usr/bin/env bash
# The df3 files of a run on 1 rank and on 4 ranks (2x2x1 blocks) are identical byte for byte: the
# solver's fields are, the adaptor ships exact values, and the server stitches them seamlessly.
source "$(dirname "$0")/lib.sh"
for ranks in 1 4; do
  ep=$(free_endpoint)
  out="$WORK/out$ranks"
  start_server "$ep" "$out"
  run_solver "$ranks" "$ep" "$HERE/cases/canal-small.prm" --steps 150 > "$WORK/solver$ranks.log" 2>&1 ||
    { cat "$WORK/solver$ranks.log"; fail "solver on $ranks ranks failed"; }
  wait_server "$SERVER_PID" 180
done
n=0
for f in "$WORK"/out1/dat/*.df3; do
  cmp "$f" "$WORK/out4/dat/$(basename "$f")" || fail "$(basename "$f") differs between 1 and 4 ranks"
  n=$((n + 1))
done
[[ $n == 6 ]] || fail "expected 6 df3 files (3 frames x 2 DensFields), found $n"
echo "PASS: $n df3 files identical"
