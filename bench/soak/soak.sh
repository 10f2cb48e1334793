#!/usr/bin/env bash
# The load test (`make soak`): RANKS MPI ranks of a solver-like program (soak_driver) stream FRAMES
# frames each (a DensField block, a CellField flag field, a rigid object per rank, every step) through
# one `povstream serve`, whose resident set is sampled every RSS_PERIOD seconds. Then check.py checks
# that nothing was lost and that what the server wrote is valid (its docstring lists every check), and
# this script prints a summary table. Exit 0 if every check of every variant held, 1 on any violation,
# 2 on a usage error.
#
#   bench/soak/soak.sh [BUILD_DIR]        (default: build)
#
# Variants (VARIANTS, default "steady slow"):
#   steady  the server as deployed (--writers 2), the adaptor's queue 64 MB: the machine's own pace
#   slow    a deliberately slow server: --writers 1, and stopped (SIGSTOP) for SLOW_STALL seconds every
#           SLOW_EVERY seconds while the ranks run, with a small adaptor queue (SLOW_QUEUE_MB): frames
#           are dropped on the ranks, and the counts must still add up; the variant fails if none was
#           dropped (then it exercised nothing: a run shorter than SLOW_EVERY needs a smaller one)
# Environment: RANKS (16), FRAMES (1000), BLOCK (16: cells per block edge), RSS_PERIOD (0.1),
# SLOW_EVERY (3), SLOW_STALL (3), SLOW_QUEUE_MB (0.25), SERVE_ARGS (more `povstream serve` flags for
# both variants, e.g. "--max-pending 1000"), POVRAY_JOBS (8: POV-Ray processes parsing and
# rendering every written frame at 8x8, at once; 0 skips it), SOAK_OUT (BUILD_DIR/soak: the RSS series,
# logs, counts and summary are kept there), KEEP=1 (keep the frames the server wrote too).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="$(cd "${1:-$root/build}" 2> /dev/null && pwd)" || {
  echo "soak: no build directory ${1:-$root/build}: build first (make build)" >&2
  exit 2
}
bin="$build/bin"
for b in povstream soak_driver; do
  [[ -x $bin/$b ]] || {
    echo "soak: $bin/$b is missing: build first (cmake --build $build --target povstream soak_driver)" >&2
    exit 2
  }
done
for tool in mpiexec python3 povray; do
  command -v "$tool" > /dev/null || {
    echo "soak: $tool is not installed (deploy/install-deps.sh)" >&2
    exit 2
  }
done

ranks=${RANKS:-16}
frames=${FRAMES:-1000}
block=${BLOCK:-16}
variants=${VARIANTS:-steady slow}
period=${RSS_PERIOD:-0.1}
slow_every=${SLOW_EVERY:-3}
slow_stall=${SLOW_STALL:-3}
slow_queue=${SLOW_QUEUE_MB:-0.25}
povray_jobs=${POVRAY_JOBS:-8}
results=${SOAK_OUT:-$build/soak}
for v in "$ranks" "$frames" "$block" "$povray_jobs"; do
  [[ $v =~ ^[0-9]+$ ]] || {
    echo "soak: RANKS, FRAMES, BLOCK and POVRAY_JOBS are integers, got '$v'" >&2
    exit 2
  }
done
((ranks >= 1 && frames >= 1 && block >= 4)) || {
  echo "soak: RANKS >= 1, FRAMES >= 1, BLOCK >= 4" >&2
  exit 2
}
for v in $variants; do
  [[ $v == steady || $v == slow ]] || {
    echo "soak: unknown variant '$v' in VARIANTS (steady, slow)" >&2
    exit 2
  }
done

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# Oversubscribed ranks must give the CPU away while they wait in the barrier.
export OMPI_MCA_mpi_yield_when_idle=1

work="$(mktemp -d /tmp/povstream-soak.XXXXXX)"
server=""
staller=""
cleanup() {
  [[ -n $staller ]] && kill "$staller" 2> /dev/null || true
  if [[ -n $server ]]; then
    kill -CONT "$server" 2> /dev/null || true
    kill "$server" 2> /dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$results"

samples() { # samples FILE: the RSS samples taken so far
  local n
  n=$(grep -vc '^#' "$1" 2> /dev/null) || true
  echo "${n:-0}"
}
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

echo "# povstream soak: $ranks ranks x $frames frames through one server"
echo
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "- build: $(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt" 2> /dev/null) ($build)"
echo

status=0
rows=()
for variant in $variants; do
  dir="$work/$variant"
  keep="$results/$variant"
  rm -rf "$keep"
  mkdir -p "$dir/stats" "$keep"
  cp "$here/soak.prm" "$root/solver-mini/cases/Densities.dat" "$dir/"
  # shellcheck disable=SC2206
  serve_args=(--render none --exit-after-run ${SERVE_ARGS:-})
  if [[ $variant == slow ]]; then
    sed -i -E "s/^( *queue_mb ).*;/\1$slow_queue;/" "$dir/soak.prm"
    serve_args+=(--writers 1)
  fi
  port=$(free_port)
  endpoint="tcp://127.0.0.1:$port"
  "$bin/povstream" serve --listen "$endpoint" --out "$dir/out" "${serve_args[@]}" > "$dir/server.log" 2>&1 &
  server=$!
  python3 "$here/rss_sampler.py" "$server" "$dir/rss.tsv" "$period" &
  sampler=$!
  # The ranks start once the server listens and its idle resident set has been sampled a few times.
  for ((i = 0; i < 600; ++i)); do
    grep -q "listening on" "$dir/server.log" && (($(samples "$dir/rss.tsv") >= 3)) && break
    kill -0 "$server" 2> /dev/null || break
    sleep 0.1
  done
  grep -q "listening on" "$dir/server.log" && (($(samples "$dir/rss.tsv") >= 3)) || {
    cat "$dir/server.log" >&2
    echo "soak: the server did not start, or its memory could not be sampled" >&2
    exit 1
  }
  # The driver's start and end on the RSS series' clock; stalls of the slow variant likewise.
  : > "$dir/events.tsv"
  if [[ $variant == slow ]]; then
    # Until the ranks say they are closing (soak_driver writes stats/closing): then the server answers
    # again within 0.1 s, so that close gets the server's final counts.
    (
      pause() { # pause SECONDS: false as soon as the ranks are closing
        local until
        until=$(awk -v n="$EPOCHREALTIME" -v s="$1" 'BEGIN { printf "%.3f", n + s }')
        while awk -v n="$EPOCHREALTIME" -v u="$until" 'BEGIN { exit !(n < u) }'; do
          [[ -e $dir/stats/closing ]] && return 1
          sleep 0.1
        done
      }
      while pause "$slow_every"; do
        kill -STOP "$server" 2> /dev/null || break
        echo -e "${EPOCHREALTIME}\tstop" >> "$dir/events.tsv"
        pause "$slow_stall" || true
        kill -CONT "$server" 2> /dev/null || break
        echo -e "${EPOCHREALTIME}\tcont" >> "$dir/events.tsv"
      done
    ) &
    staller=$!
  fi
  echo -e "${EPOCHREALTIME}\tdriver_start" >> "$dir/events.tsv"
  t0=$EPOCHREALTIME
  driver_rc=0
  (cd "$dir" && POVSTREAM_ENDPOINT="$endpoint" timeout "${DRIVER_TIMEOUT:-3600}" \
    mpiexec --oversubscribe -n "$ranks" "$bin/soak_driver" --prm soak.prm --frames "$frames" \
    --block "$block" --stats stats) > "$dir/driver.log" 2>&1 || driver_rc=$?
  t1=$EPOCHREALTIME
  echo -e "${EPOCHREALTIME}\tdriver_end" >> "$dir/events.tsv"
  if [[ -n $staller ]]; then
    kill "$staller" 2> /dev/null || true
    wait "$staller" 2> /dev/null || true
    staller=""
    kill -CONT "$server" 2> /dev/null || true
    echo -e "${EPOCHREALTIME}\tcont" >> "$dir/events.tsv"
  fi
  # The server ends by itself once every rank said goodbye and everything is written.
  server_rc=""
  for ((i = 0; i < ${SERVER_WAIT:-600} * 10; ++i)); do
    if ! kill -0 "$server" 2> /dev/null; then
      server_rc=0
      wait "$server" || server_rc=$?
      break
    fi
    sleep 0.1
  done
  if [[ -z $server_rc ]]; then
    kill "$server" 2> /dev/null || true
    wait "$server" 2> /dev/null || true
    server_rc=timeout
  fi
  server=""
  echo -e "${EPOCHREALTIME}\tserver_end" >> "$dir/events.tsv"
  wait "$sampler" 2> /dev/null || true
  wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')

  echo "## $variant: server ${serve_args[*]}$([[ $variant == slow ]] && echo ", stopped ${slow_stall} s every ${slow_every} s, queue_mb $slow_queue")"
  echo
  if python3 "$here/check.py" --variant "$variant" --dir "$dir" --ranks "$ranks" --frames "$frames" \
    --wall "$wall" --driver-rc "$driver_rc" --server-rc "$server_rc" --povray-jobs "$povray_jobs" \
    --expect-drops "$([[ $variant == slow ]] && echo 1 || echo 0)" --row "$dir/row.md" \
    --max-pending "$(grep -oE -- '--max-pending[ =][0-9]+' <<< "${SERVE_ARGS:-}" | grep -oE '[0-9]+$' || echo 16)" | tee "$dir/check.txt"; then
    :
  else
    status=1
  fi
  rows+=("$(cat "$dir/row.md" 2> /dev/null || echo "| $variant | (check.py failed) |")")
  cp -r "$dir/rss.tsv" "$dir/events.tsv" "$dir/server.log" "$dir/driver.log" "$dir/stats" "$dir/check.txt" "$keep/"
  [[ -f $dir/out/manifest.tsv ]] && cp "$dir/out/manifest.tsv" "$keep/"
  if [[ ${KEEP:-0} == 1 ]]; then cp -r "$dir/out" "$keep/"; fi
  rm -rf "$dir/out"
  echo
done

echo "## Summary"
echo
python3 "$here/check.py" --header
for r in "${rows[@]}"; do echo "$r"; done
echo
echo "(RSS series, logs and per-rank counts: $results/<variant>/; the bound is derived in check.txt)"
if ((status == 0)); then echo "soak: PASS"; else echo "soak: FAIL (see the violations above)"; fi
exit $status
