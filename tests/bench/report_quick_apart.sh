#!/usr/bin/env bash
# Quick results are a set of their own: `report.py render --quick DIR` draws the plots, REPORT.md and the
# docs from docs/report/quick/ into DIR, and leaves the committed docs, their blocks and the full results
# as they were. Run on a copy of the docs (report.py --root) whose quick quantize result is made from the
# committed full one, one of its figures doubled.
#   report_quick_apart.sh PYTHON REPO
set -euo pipefail
source "$(dirname "$0")/report_lib.sh"
report_setup report_quick_apart "$@"

mkdir -p "$work/root/clients/walberla"
cp "$repo/README.md" "$work/root/"
cp -r "$repo/docs" "$work/root/docs"
[[ -f $repo/clients/walberla/README.md ]] && cp "$repo/clients/walberla/README.md" "$work/root/clients/walberla/"
mkdir -p "$work/root/docs/report/quick"
"$py" - "$work/root/docs/report" << 'PY'
import json, os, sys
d = sys.argv[1]
env = json.load(open(f"{d}/quantize.json"))
env["quick"] = True
env["command"] += " QUICK=1"
# How far the committed quick run lay from the one before is in REPORT.md: keep it.
committed = f"{d}/quick/quantize.json"
env.pop("between_runs", None)
if os.path.exists(committed) and "between_runs" in json.load(open(committed)):
    env["between_runs"] = json.load(open(committed))["between_runs"]
case = env["data"]["cases"][0]
for k in ("min", "p10", "median", "p90", "max"):
    case["x_memcpy"][k] *= 2
json.dump(env, open(f"{d}/quick/quantize.json", "w"), indent=1)
PY
cp -r "$work/root" "$work/before"

"$py" "$report" --root "$work/root" render --quick "$work/out" > "$work/log" 2>&1 || { cat "$work/log"; fail "render --quick failed"; }
# The committed side is untouched (the quick result's stored plot list aside).
diff -r -x quick "$work/before" "$work/root" > "$work/diff" || { cat "$work/diff"; fail "render --quick changed the committed docs"; }
"$py" "$report" --root "$work/root" check > /dev/null || fail "the committed docs no longer pass check"
# The quick side: REPORT.md says quick, the quantize plots are drawn, and the doc holding the quantize
# block shows the doubled figure where the committed one does not.
grep -q "(quick)" "$work/out/docs/REPORT.md" || fail "the quick REPORT.md does not say quick"
ls "$work/out/docs/report/"quantize*.png > /dev/null 2>&1 || fail "no quantize plot in $work/out/docs/report"
changed=0
for doc in README.md $(cd "$work/root" && ls docs/*.md); do
  [[ -f $work/out/$doc ]] || fail "no $doc in the quick output"
  cmp -s "$work/root/$doc" "$work/out/$doc" || changed=$((changed + 1))
done
# REPORT.md always differs (it holds only the quick measure); at least one doc with a quantize block too.
((changed >= 2)) || fail "no doc shows the quick result's figure ($changed differ)"
echo "ok: render --quick keeps the committed docs and renders the quick results apart"
