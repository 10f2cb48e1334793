#!/usr/bin/env bash
# Builds the libFuzzer targets in a tree of their own (clang, POVSTREAM_FUZZ=ON) and runs each for a
# bounded time: `make fuzz` (FUZZ_SECONDS each, default 60) and the ctest test fuzz.short.
#   fuzz/run.sh [--build DIR] [--work DIR] [--seconds N] [--fresh] [target...]
# New corpus entries go to WORK/<target> (the checked-in fuzz/corpus/<target> is only read; merge into it
# with FUZZ_MERGE=1 `make fuzz`); crash, leak and timeout inputs to WORK/crashes/. Prints each target's
# executions, and every crash file with its first lines of report. Exit 0 when no target found anything,
# 1 when one did, 77 (ctest: skipped) when clang or libFuzzer is not installed.
set -uo pipefail

SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD="$SRC/build-fuzz"
WORK=""
SECONDS_EACH="${FUZZ_SECONDS:-60}"
FRESH=0
TARGETS=()
while (($#)); do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --work) WORK="$2"; shift 2 ;;
    --seconds) SECONDS_EACH="$2"; shift 2 ;;
    --fresh) FRESH=1; shift ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
((${#TARGETS[@]})) || TARGETS=(fuzz_decode fuzz_ingest fuzz_parameter_file fuzz_cell_mask)
WORK="${WORK:-$BUILD/work}"
JOBS="${JOBS:-2}"

CXX_FUZZ="${FUZZ_CXX:-$(command -v clang++ || true)}"
CC_FUZZ="${FUZZ_CC:-$(command -v clang || true)}"
if [[ -z "$CXX_FUZZ" || -z "$CC_FUZZ" ]]; then
  echo "fuzz: skipped: clang/clang++ not found (deploy/install-deps.sh installs clang and libclang-rt-14-dev)"
  exit 77
fi
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' >"$probe/p.cpp"
if ! "$CXX_FUZZ" -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" >"$probe/log" 2>&1; then
  echo "fuzz: skipped: $CXX_FUZZ cannot link -fsanitize=fuzzer,address,undefined (libclang-rt-14-dev missing?):"
  sed -n '1,5p' "$probe/log"
  exit 77
fi

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
mkdir -p "$BUILD"
if [[ ! -f "$BUILD/build.ninja" ]]; then
  if ! cmake -S "$SRC" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DPOVSTREAM_FUZZ=ON \
      -DCMAKE_CXX_COMPILER="$CXX_FUZZ" -DCMAKE_C_COMPILER="$CC_FUZZ" "${launcher[@]}" >"$BUILD/configure.log" 2>&1; then
    cat "$BUILD/configure.log"
    echo "fuzz: configuring $BUILD failed"
    exit 1
  fi
fi
if ! cmake --build "$BUILD" -j "$JOBS" --target "${TARGETS[@]}" >"$BUILD/build.log" 2>&1; then
  tail -40 "$BUILD/build.log"
  echo "fuzz: building the fuzz targets failed"
  exit 1
fi

((FRESH)) && rm -rf "$WORK"
mkdir -p "$WORK/crashes"
found=0
summary=()
for t in "${TARGETS[@]}"; do
  corpus="$SRC/fuzz/corpus/$t"
  mkdir -p "$WORK/$t"
  args=(-max_total_time="$SECONDS_EACH" -timeout=25 -rss_limit_mb=2560 -print_final_stats=1
        -artifact_prefix="$WORK/crashes/$t-")
  [[ -f "$SRC/fuzz/$t.dict" ]] && args+=(-dict="$SRC/fuzz/$t.dict")
  [[ "$t" == fuzz_parameter_file ]] && args+=(-max_len=16384)
  [[ "$t" == fuzz_ingest ]] && args+=(-max_len=8192)
  dirs=("$WORK/$t")
  [[ -d "$corpus" ]] && dirs+=("$corpus")
  log="$WORK/$t.log"
  echo "fuzz: $t for ${SECONDS_EACH}s: $BUILD/bin/$t ${args[*]} ${dirs[*]}"
  "$BUILD/bin/$t" "${args[@]}" "${dirs[@]}" >"$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  per_s=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  entries=$(find "$WORK/$t" -type f | wc -l)
  crash=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
  if ((rc != 0)); then
    found=1
    echo "fuzz: $t FOUND A PROBLEM (exit $rc): ${crash:-see $log}"
    grep -m 12 -E 'ERROR|SUMMARY|runtime error|fuzz_[a-z_]+: |deadly|terminate|what\(\)|#[0-9] ' "$log" | sed 's/^/    /'
    echo "    reproduce: $BUILD/bin/$t ${crash:-<crash file>}"
  fi
  summary+=("$(printf '%-20s %12s executions (%s/s), %s new corpus entries in %s%s' "$t" "${execs:-?}" \
    "${per_s:-?}" "$entries" "$WORK/$t" "$( ((rc)) && echo ", CRASH ${crash:-}")")")
done

if [[ "${FUZZ_MERGE:-0}" == 1 ]]; then
  for t in "${TARGETS[@]}"; do
    mkdir -p "$SRC/fuzz/corpus/$t"
    "$BUILD/bin/$t" -merge=1 "$SRC/fuzz/corpus/$t" "$WORK/$t" >"$WORK/$t.merge.log" 2>&1 &&
      echo "fuzz: merged $WORK/$t into fuzz/corpus/$t"
  done
fi
echo "fuzz: summary"
printf '  %s\n' "${summary[@]}"
exit $found
