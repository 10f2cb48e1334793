#!/usr/bin/env bash
# Runs every benchmark of docs/BENCHMARKS.md and prints their tables (`make bench` calls this).
#
#   bench/run-benchmarks.sh [BUILD_DIR]        BUILD_DIR: default $BUILD, else build/ (relative to the repo)
#
# Environment:
#   ONLY="a b"         run only these of bench_adaptor bench_solver_frame bench_ingest bench_curve bench_quantize
#                      bench_objects bench_assembly bench_insitu cli (default: all), e.g. ONLY=bench_insitu
#                      (mesh simplification has no Google Benchmark: make report ONLY=simplify measures it)
#   REPS=3             repetitions of every benchmark (Google Benchmark, randomly interleaved)
#   BENCH_ARGS=...     extra Google Benchmark flags for every program, e.g. --benchmark_filter=f64
#   CLI_RUNS=20        runs of `povstream df3` in the CLI timing loop (0 skips it)
#   POVSTREAM_BENCH_CELLS=1  also bench/bench_cells.sh (CellFields merged vs one box per cell, needs povray;
#                      POVSTREAM_BENCH_CELLS_FULL=1 adds the 941x941x45 case: minutes and 5 GB per cell)
#   POVSTREAM_BENCH_OBJECTS_PARSE=1  also bench/bench_objects_parse.sh (POV-Ray's parse time of 1 to 100000
#                      objects, needs povray; minutes)
#   POVSTREAM_FUEL64   the fuel-64.txt volume (default ../shared/data/fuel-64.txt next to the repo, optional:
#                      without it bench_quantize and the df3 timing use a generated volume like it, and say so)
#   INSITU_FRAMES=100  frames of each kind per repetition of bench_insitu (0 skips it)
#   INSITU_RANKS="1 4" rank counts of bench_insitu (mpiexec --oversubscribe)
#
# The full Google Benchmark output of each program goes to BUILD_DIR/bench-results/<program>.txt (and .json);
# only the summary tables are printed. Benchmarks are not tests: this script fails only if a program
# could not run or a measurement is invalid (e.g. the adaptor dropped frames).
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-${BUILD:-build}}
[[ $build = /* ]] || build="$root/$build"
bin="$build/bin"
out="$build/bench-results"
reps=${REPS:-3}
cli_runs=${CLI_RUNS:-20}
fuel=${POVSTREAM_FUEL64:-$root/../shared/data/fuel-64.txt}
if [[ -n ${POVSTREAM_FUEL64:-} || -f $fuel ]]; then export POVSTREAM_FUEL64="$fuel"; fi

only=" ${ONLY:-bench_adaptor bench_solver_frame bench_ingest bench_curve bench_quantize bench_objects bench_assembly bench_insitu cli} "
selected() { [[ $only == *" $1 "* ]]; }
for b in bench_adaptor bench_solver_frame bench_ingest bench_curve bench_quantize bench_objects bench_assembly bench_insitu povstream; do
  if { selected "$b" || [[ $b = povstream ]]; } && [[ ! -x $bin/$b ]]; then
    echo "run-benchmarks: $bin/$b is missing: build first (make build, or cmake --build $build)" >&2
    exit 1
  fi
done
mkdir -p "$out"

echo "# povstream benchmarks"
echo
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "- machine: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores, $(free -g | awk '/^Mem:/{print $2}') GiB"
echo "- kernel: $(uname -r)"
if [[ -f $build/CMakeCache.txt ]]; then
  echo "- build: $(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt") ($build)"
fi
echo "- load average before: $(cut -d' ' -f1-3 /proc/loadavg) (2 cores: anything above ~0.2 is someone else's work)"
echo "- repetitions: $reps (interleaved at random); every ratio is measured within one iteration loop"

status=0
start=$(date +%s)
for b in bench_adaptor bench_solver_frame bench_ingest bench_curve bench_quantize bench_objects bench_assembly; do
  selected "$b" || continue
  t0=$(date +%s)
  # shellcheck disable=SC2086
  if ! "$bin/$b" --benchmark_repetitions="$reps" --benchmark_enable_random_interleaving=true \
      --benchmark_out="$out/$b.json" --benchmark_out_format=json ${BENCH_ARGS:-} >"$out/$b.txt" 2>&1; then
    echo
    echo "**$b failed or measured something invalid** (full output: $out/$b.txt)"
    status=1
  fi
  # The summary starts at the first table heading.
  awk '/^### /{p=1} p' "$out/$b.txt"
  echo "($b: $(( $(date +%s) - t0 )) s, load average after: $(cut -d' ' -f1-3 /proc/loadavg); full output $out/$b.txt)"
done

# Streaming vs in situ (bench_insitu): lbm-mini's canal on each rank count, streaming to a real
# `povstream serve --render none` on loopback, writing in situ to a directory on the local disk.
insitu_frames=${INSITU_FRAMES:-100}
if (( insitu_frames > 0 )) && selected bench_insitu; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_mpi_yield_when_idle=1
  work=$(mktemp -d /tmp/povstream-bench-insitu.XXXXXX)
  # The report's module writes only the cells of each box; the canal's density box asks for trilinear
  # interpolation, for which the stream also ships a halo. Both ways write the same cells here. The
  # report's module has no VectorField either: the canal's streamlines are left out of both.
  cp -r "$root/solver-mini/cases" "$work/cases"
  sed -i -E 's/interpolation [12];//' "$work/cases/canal.prm"
  perl -0pi -e 's/\bVectorField\s*(\{(?:[^{}]++|(?1))*\})//g' "$work/cases/canal.prm"
  header=""
  t0=$(date +%s)
  : >"$out/bench_insitu.txt"
  for ranks in ${INSITU_RANKS:-1 4}; do
    port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    "$bin/povstream" serve --listen "tcp://127.0.0.1:$port" --out "$work/server-$ranks" --render none \
      --exit-after-run >"$work/server-$ranks.log" 2>&1 &
    server=$!
    # shellcheck disable=SC2086
    if mpiexec --oversubscribe -n "$ranks" "$bin/bench_insitu" --endpoint "tcp://127.0.0.1:$port" \
        --out "$work/insitu-$ranks" --prm "$work/cases/canal.prm" --frames "$insitu_frames" --reps "$reps" $header \
        >"$work/insitu-$ranks.txt" 2>&1 && wait "$server"; then
      # Every streamed frame must have been written by the server (delivered, not just queued).
      streamed=$(sed -n 's/^streamed frames: //p' "$work/insitu-$ranks.txt")
      written=$(grep -vc '^#' "$work/server-$ranks/manifest.tsv" || true)
      if [[ $streamed != "$written" ]]; then
        echo "**bench_insitu on $ranks rank(s): $streamed frames streamed, $written written by the server**"
        status=1
      fi
      # On one rank the in-situ patch is the whole DensField box: its df3 must be the server's, byte for byte.
      read -r sf isf < <(sed -n 's/^same fields: server frame \([0-9]*\), in-situ frame \([0-9]*\)$/\1 \2/p' \
        "$work/insitu-$ranks.txt")
      if [[ $ranks = 1 ]]; then
        compared=0
        for f in "$work/insitu-$ranks"/dat/0/DensField*Patch0_"$isf".df3; do
          id=${f##*/DensField}
          id=${id%%Patch*}
          if ! cmp -s "$f" "$work/server-$ranks/dat/DensField${id}_$sf.df3"; then
            echo "**bench_insitu: DensField $id written in situ differs from the server's**"
            status=1
          fi
          compared=$((compared + 1))
        done
        (( compared > 0 )) || { echo "**bench_insitu: no in-situ df3 to compare**"; status=1; }
      fi
    else
      kill "$server" 2>/dev/null || true
      echo "**bench_insitu on $ranks rank(s) failed** (output: $out/bench_insitu.txt)"
      status=1
    fi
    cat "$work/insitu-$ranks.txt" "$work/server-$ranks.log" >>"$out/bench_insitu.txt"
    grep -v '^streamed frames:\|^same fields:\|^\[povstream' "$work/insitu-$ranks.txt" || true
    header=--no-header
  done
  rm -rf "$work"
  echo
  echo "(bench_insitu: $(( $(date +%s) - t0 )) s, load average after: $(cut -d' ' -f1-3 /proc/loadavg); full output $out/bench_insitu.txt)"
fi

# `povstream df3` end to end on fuel-64: process start, read, quantize, write, per run.
if ! selected cli; then
  :
elif (( cli_runs > 0 )) && command -v python3 >/dev/null; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  volume=fuel-64
  if [[ ! -f $fuel ]]; then
    "$bin/bench_quantize" --write-generated-fuel "$tmp/fuel-64.txt"
    fuel="$tmp/fuel-64.txt"
    volume="the generated stand-in for fuel-64 (no fuel-64.txt)"
  fi
  python3 - "$fuel" "$tmp/fuel.raw" <<'EOF'
import array, sys
tokens = open(sys.argv[1]).read().split()
nx, ny, nz = map(int, tokens[:3])
values = array.array("f", map(float, tokens[3:3 + nx * ny * nz]))
assert len(values) == nx * ny * nz and sys.byteorder == "little"
open(sys.argv[2], "wb").write(values.tobytes())
EOF
  declare -A total=()
  declare -A line=()
  run_df3() { "$bin/povstream" df3 --in "$tmp/fuel.raw" --dims 64,64,64 --type f32 --range 0..255 --precision "$1" --out "$tmp/fuel-p$1.df3"; }
  cases=("df3 -p 1" "df3 -p 2" "df3 -p 4" "povstream --help" "cat raw > /dev/null")
  for ((i = 0; i < cli_runs; ++i)); do
    for c in "${cases[@]}"; do
      t0=$EPOCHREALTIME
      case $c in
        "df3 -p "*) line[$c]=$(run_df3 "${c##* }") ;;
        "povstream --help") "$bin/povstream" --help >/dev/null ;;
        *) cat "$tmp/fuel.raw" >/dev/null ;;
      esac
      t1=$EPOCHREALTIME
      total[$c]=$(( ${total[$c]:-0} + (${t1/./} - ${t0/./}) ))
    done
  done
  echo
  echo "### \`povstream df3\` end to end on $volume (64^3 float32, 1 MiB), mean of $cli_runs runs, interleaved"
  echo
  echo "| command | ms per run | vs \`povstream --help\` | output |"
  echo "|---|---:|---:|---|"
  help_us=${total["povstream --help"]}
  for c in "${cases[@]}"; do
    us=${total[$c]}
    printf '| %s | %s | %s | %s |\n' "$c" "$(awk -v t="$us" -v n="$cli_runs" 'BEGIN{printf "%.2f", t/n/1000}')" \
      "$(awk -v t="$us" -v h="$help_us" 'BEGIN{printf "%.2f", t/h}')" "${line[$c]:-}" | sed "s|$tmp/||g"
  done
  echo
  echo "(df3 -p P: \`povstream df3 --in fuel.raw --dims 64,64,64 --type f32 --range 0..255 --precision P --out F.df3\`)"
else
  echo
  echo "(povstream df3 CLI timing skipped: CLI_RUNS=0 or no python3)"
fi
if [[ ${POVSTREAM_BENCH_CELLS:-0} == 1 ]]; then
  echo
  echo "## CellFields: merged boxes vs one box per cell (bench/bench_cells.sh)"
  echo
  "$root/bench/bench_cells.sh" "$build" || status=1
fi
if [[ ${POVSTREAM_BENCH_OBJECTS_PARSE:-0} == 1 ]]; then
  echo
  echo "## Objects: POV-Ray's parse time (bench/bench_objects_parse.sh)"
  echo
  "$root/bench/bench_objects_parse.sh" "$build" || status=1
fi
echo
echo "total: $(( $(date +%s) - start )) s"
exit $status
