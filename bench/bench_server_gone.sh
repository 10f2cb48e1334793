#!/usr/bin/env bash
# docs/BENCHMARKS.md, "Server gone or stalled" (make report ONLY=stall): what a frame costs the solver
# with a healthy server, with none, with one killed
# (SIGKILL) or stalled (SIGSTOP) mid-run, in policy drop and policy block; and how long close takes.
#   bench/bench_server_gone.sh [BUILD_DIR] [FRAMES] [PERIOD_MS]
# A serial solver (bench/server_gone_driver.cpp) puts one 64^3 float field (1 MiB) every PERIOD_MS; the
# fault comes at frame FRAMES/4. Per scenario: the adaptor's calls per frame after the fault (mean, 99th
# percentile, max), frames dropped, and close.
set -euo pipefail
BUILD="${1:-build}"
FRAMES="${2:-600}"
PERIOD="${3:-5}"
BIN="$BUILD/bin"
WORK="$(mktemp -d /tmp/povstream-bench-gone.XXXXXX)"
SERVER=""
cleanup() {
  if [[ -n "$SERVER" ]]; then kill -CONT "$SERVER" 2> /dev/null || true; kill "$SERVER" 2> /dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT
port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
prm() {  # prm drop|block
  cat > "$WORK/$1.prm" << EOF2
lbm { domain <64,64,64>; }
povray {
  queue $1; queue_mb 16; block_timeout 0.05; close_timeout 10;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0.9..1.2; precision 1; }
}
EOF2
}
prm drop
prm block
fault_at=$((FRAMES / 4))
printf "%-8s %-6s %10s %10s %10s %8s %8s\n" scenario policy "mean ms" "p99 ms" "max ms" dropped "close s"
for policy in drop block; do
  for scenario in healthy none killed stalled; do
    ep="tcp://127.0.0.1:$(port)"
    SERVER=""
    if [[ $scenario != none ]]; then
      "$BIN/povstream" serve --listen "$ep" --out "$WORK/out-$policy-$scenario" > "$WORK/server.log" 2>&1 &
      SERVER=$!
      sleep 0.5
    fi
    "$BIN/server_gone_driver" "$WORK/$policy.prm" "$ep" "$FRAMES" "$PERIOD" > "$WORK/run.txt" 2> "$WORK/run.err" &
    driver=$!
    if [[ $scenario == killed || $scenario == stalled ]]; then
      while (($(grep -c '^frame' "$WORK/run.txt" || true) < fault_at)); do sleep 0.01; done
      if [[ $scenario == killed ]]; then kill -9 "$SERVER"; else kill -STOP "$SERVER"; fi
    fi
    wait "$driver"
    if [[ -n "$SERVER" ]]; then
      kill -CONT "$SERVER" 2> /dev/null || true
      kill "$SERVER" 2> /dev/null || true
      wait "$SERVER" 2> /dev/null || true
      SERVER=""
    fi
    from=$([[ $scenario == healthy || $scenario == none ]] && echo 0 || echo "$fault_at")
    python3 - "$WORK/run.txt" "$scenario" "$policy" "$from" << 'PY'
import sys
path, scenario, policy, start = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
ms, close, dropped = [], None, 0
for line in open(path):
    w = line.split()
    if w[0] == "frame" and int(w[1]) >= start:
        ms.append(float(w[2]))
        dropped += int(w[3])
    elif w[0] == "close":
        close = float(w[1])
ms.sort()
p99 = ms[min(len(ms) - 1, int(0.99 * len(ms)))]
print(f"{scenario:<8} {policy:<6} {sum(ms)/len(ms):10.3f} {p99:10.3f} {ms[-1]:10.3f} {dropped:8d} {close:8.2f}")
PY
  done
done
