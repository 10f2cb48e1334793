#!/usr/bin/env bash
# Paired A/B comparison of two builds of one Google Benchmark program, with the run-to-run noise measured
# the same way (A against A), so that "slower by more than the noise" has a number.
#
#   bench/ab.sh OLD_PROGRAM NEW_PROGRAM [ROUNDS] [-- BENCHMARK_ARGS...]
#   e.g. bench/ab.sh /tmp/old/build/bin/bench_adaptor build/bin/bench_adaptor 10 \
#          -- --benchmark_filter='Adaptor/f(32|64)/dens_whole'
#
# Each round runs OLD, NEW and OLD again, in a random order, back to back. Per benchmark and round:
#   new/old  = NEW / mean(OLD, OLD again)     the change
#   old/old  = OLD again / OLD                the noise: the same binary twice, minutes apart at most
# and over the rounds the median and the 10th..90th percentile of each. METRIC picks what is compared:
# real_time (default; lower is better) or a counter name (e.g. adaptor_us, bytes_per_second).
# Benchmarks are not tests: run this on a quiet machine (it prints the load average).
set -euo pipefail

[[ $# -ge 2 ]] || { sed -n '2,14p' "$0" >&2; exit 2; }
old=$1 new=$2
shift 2
rounds=10
if [[ $# -gt 0 && $1 != -- ]]; then rounds=$1; shift; fi
[[ $# -gt 0 && $1 == -- ]] && shift
for p in "$old" "$new"; do [[ -x $p ]] || { echo "ab: $p is not an executable" >&2; exit 2; }; done
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "ab: ROUNDS must be a positive integer, not '$rounds'" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "ab: $rounds rounds of OLD=$old NEW=$new $*; load average $(cut -d' ' -f1-3 /proc/loadavg)"
for ((r = 0; r < rounds; ++r)); do
  for which in $(printf '%s\n' old new old2 | shuf); do
    prog=$old
    [[ $which == new ]] && prog=$new
    "$prog" "$@" --benchmark_format=json --benchmark_out_format=json \
      --benchmark_out="$work/$r.$which.json" >/dev/null 2>"$work/$r.$which.err" ||
      { echo "ab: $prog failed:" >&2; cat "$work/$r.$which.err" >&2; exit 1; }
  done
done
echo "ab: load average after $(cut -d' ' -f1-3 /proc/loadavg)"

METRIC=${METRIC:-real_time} python3 - "$work" "$rounds" <<'EOF'
import json, os, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
metric = os.environ["METRIC"]
def load(path):
    out = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        out.setdefault(b["name"], []).append(float(b[metric]))
    return {k: statistics.median(v) for k, v in out.items()}
def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, round(q * (len(v) - 1))))]
runs = [{w: load(f"{work}/{r}.{w}.json") for w in ("old", "new", "old2")} for r in range(rounds)]
print(f"\n| benchmark ({metric}) | old (median) | new (median) | new/old median (p10..p90) | old/old median (p10..p90) |")
print("|---|---|---|---|---|")
for name in runs[0]["old"]:
    ab = [r["new"][name] / ((r["old"][name] + r["old2"][name]) / 2) for r in runs]
    aa = [r["old2"][name] / r["old"][name] for r in runs]
    o = statistics.median(x for r in runs for x in (r["old"][name], r["old2"][name]))
    n = statistics.median(r["new"][name] for r in runs)
    print(f"| {name} | {o:.4g} | {n:.4g} | {statistics.median(ab):.3f} ({pct(ab, .1):.3f}..{pct(ab, .9):.3f}) "
          f"| {statistics.median(aa):.3f} ({pct(aa, .1):.3f}..{pct(aa, .9):.3f}) |")
EOF
