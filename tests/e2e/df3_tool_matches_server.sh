#!/usr/bin/env bash
# `povstream df3` quantizes a raw volume exactly as the server does: the solver's final density, dumped
# raw by lbm-mini on 3 ranks, converted offline, is byte-identical to the df3 the server wrote from the
# stream, for every precision.
source "$(dirname "$0")/lib.sh"
for p in 1 2 4; do
  sed "s/%P%/$p/" "$HERE/cases/whole-domain.prm" > "$WORK/case$p.prm"
  ep=$(free_endpoint)
  out="$WORK/out$p"
  start_server "$ep" "$out"
  run_solver 3 "$ep" "$WORK/case$p.prm" --dump-fields "$WORK/final$p" > "$WORK/solver$p.log" 2>&1 ||
    { cat "$WORK/solver$p.log"; fail "solver failed"; }
  wait_server "$SERVER_PID" 180
  "$BIN/povstream" df3 --in "$WORK/final$p.rho" --dims 20,16,12 --type f64 --range 0.99..1.03 --precision "$p" \
    --out "$WORK/offline$p.df3" | tee "$WORK/df3.txt"
  grep -q "NaN->0: 0" "$WORK/df3.txt" || fail "unexpected NaN count"
  cmp "$WORK/offline$p.df3" "$out/dat/DensField0_0.df3" || fail "precision $p: offline df3 differs from the server's"
  [[ $(stat -c %s "$WORK/offline$p.df3") == $((6 + 20 * 16 * 12 * p)) ]] || fail "precision $p: wrong size"
done
# Bad input is a clear error, not a crash: a raw file of the wrong size.
head -c 100 "$WORK/final1.rho" > "$WORK/short.raw"
if "$BIN/povstream" df3 --in "$WORK/short.raw" --dims 20,16,12 --type f64 --range 0..1 --precision 1 \
  --out "$WORK/bad.df3" 2> "$WORK/err.txt"; then
  fail "a short raw file was accepted"
fi
grep -q "short.raw" "$WORK/err.txt" || { cat "$WORK/err.txt"; fail "the error does not name the file"; }
[[ ! -e "$WORK/bad.df3" ]] || fail "a df3 was written from bad input"
echo "PASS"
