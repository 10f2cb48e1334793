#!/usr/bin/env bash
# `report.py compare OLD NEW` is how a run judges its results against the committed ones: timed figures
# (spreads over runs, and the numbers under a measure's VARIES keys) may lie apart by the factor the
# measure states, times within 2 ms are equal, exact figures must not change. Run on copies of the
# committed quantize and stall results, edited one way at a time.
#   report_compare.sh PYTHON REPO
set -euo pipefail
source "$(dirname "$0")/report_lib.sh"
report_setup report_compare "$@"

mkdir -p "$work/committed"
cp "$repo/docs/report/quantize.json" "$repo/docs/report/stall.json" "$work/committed/"

# edit NAME NEW-STATEMENTS [OLD-STATEMENTS]: new/ (and old/) = the committed results with the statements
# applied to q (quantize's data) and s (stall's)
edit() {
  rm -rf "$work/new" "$work/old" && cp -r "$work/committed" "$work/new" && cp -r "$work/committed" "$work/old"
  apply "$work/new" "$2"
  apply "$work/old" "${3:-pass}"
}
apply() {
  "$py" - "$1" "$repo/bench/report" "$2" << 'PY'
import json, sys
d, lib, code = sys.argv[1:]
sys.path.insert(0, lib)
from measures import quantize, stall  # noqa: E402
import report  # noqa: E402
fq = report.between_runs(quantize)
qe, se = json.load(open(f"{d}/quantize.json")), json.load(open(f"{d}/stall.json"))
q, s = qe["data"], se["data"]
exec(code)
json.dump(qe, open(f"{d}/quantize.json", "w")); json.dump(se, open(f"{d}/stall.json", "w"))
PY
}
expect() {  # expect STATUS WHAT: compare old new, its exit status must be STATUS
  local rc=0
  "$py" "$report" compare "$work/old" "$work/new" > "$work/log" 2>&1 || rc=$?
  [[ $rc == "$1" ]] || { cat "$work/log"; fail "$2: exit $rc, expected $1"; }
}
spread='[q["cases"][0]["gvalues_s"].__setitem__(k, q["cases"][0]["gvalues_s"][k] * F) for k in ("min", "p10", "median", "p90", "max")]'

edit same 'pass'
expect 0 "identical results"
grep -q " 0 timed ones beyond" "$work/log" || fail "identical results: no count of timed figures beyond the spread"
edit within "F = 0.9 * fq; $spread"
expect 0 "a timed figure within the stated factor"
edit beyond "F = 1.1 * fq; $spread"
expect 1 "a timed figure beyond the stated factor"
grep -q "gvalues_s" "$work/log" || fail "the figure beyond the spread is not named"
edit exact 'q["cases"][3]["max_err"] *= 1.001'
expect 1 "an exact figure changed"
grep -q "changed: .*max_err" "$work/log" || fail "the changed exact figure is not named"
edit varies 'c = next(c for c in s["cases"].values() if c.get("dropped") and min(c["dropped"]) > 0); c["dropped"] = [x + 1 for x in c["dropped"]]'
expect 0 "frames dropped during a stall (VARIES) a little apart"
edit tick 's["cases"]["block/healthy"]["close_s"]["median"] = 0.0019' 's["cases"]["block/healthy"]["close_s"]["median"] = 0.0001'
expect 0 "two times within 2 ms (a factor of 19)"
edit no-tick 's["cases"]["block/healthy"]["close_s"]["median"] = 0.0401' 's["cases"]["block/healthy"]["close_s"]["median"] = 0.0021'
expect 1 "two times 38 ms apart (a factor of 19)"
echo "ok: compare holds timed figures to their measure's stated spread and exact ones to their value"
