#!/usr/bin/env bash
# The compute-node build: configure the source tree with -DPOVSTREAM_ADAPTOR_ONLY=ON in a fresh directory,
# with the CMake lookups of everything it must not need made impossible (a REQUIRED find_package of a
# disabled package stops the configure), build it, install it, build tests/install/consumer against that
# install, and stream from the consumer to the full build's `povstream serve`.
#   adaptor_only.sh SOURCE_DIR BUILD_DIR [C_COMPILER CXX_COMPILER]
set -euo pipefail
src="${1:?usage: $0 SOURCE_DIR BUILD_DIR [C_COMPILER CXX_COMPILER]}"
full_build="${2:?usage: $0 SOURCE_DIR BUILD_DIR [C_COMPILER CXX_COMPILER]}"
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d /tmp/povstream-adaptor-only.XXXXXX)"
server=""
cleanup() {
  [[ -n $server ]] && kill "$server" 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

not_needed=(spdlog CLI11 GTest benchmark)
args=(-DCMAKE_BUILD_TYPE=Release)
for p in "${not_needed[@]}"; do args+=("-DCMAKE_DISABLE_FIND_PACKAGE_$p=ON"); done
[[ -n ${3:-} ]] && args+=("-DCMAKE_C_COMPILER=$3")
[[ -n ${4:-} ]] && args+=("-DCMAKE_CXX_COMPILER=$4")
command -v ninja > /dev/null && args+=(-G Ninja)

cmake -S "$src" -B "$work/build" -DPOVSTREAM_ADAPTOR_ONLY=ON "${args[@]}" > "$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "configure with POVSTREAM_ADAPTOR_ONLY=ON"; }
# Nothing of the server side was looked for: no POV-Ray, FFmpeg, spdlog, CLI11, GoogleTest or Benchmark.
if grep -i -E '^[^#/]*(povray|ffmpeg|spdlog_DIR|CLI11_DIR|GTest_DIR|GTEST_|benchmark_DIR)' \
    "$work/build/CMakeCache.txt"; then
  fail "the adaptor-only configure looked for the packages above"
fi

cmake --build "$work/build" -j 2 > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build"; }
[[ -f $work/build/lib/libpovstream_adaptor.a ]] || fail "no libpovstream_adaptor.a"
for f in bin/povstream bin/lbm-mini lib/libpovstream_scene.a lib/libpovstream_server.a; do
  [[ ! -e $work/build/$f ]] || fail "the adaptor-only build built $f"
done

cmake --install "$work/build" --prefix "$work/prefix" > "$work/install.log" 2>&1 ||
  { cat "$work/install.log"; fail "cmake --install"; }
for f in include/povstream/adaptor.h include/povstream/adaptor.hpp include/povstream/adaptor/comm.hpp \
    lib/libpovstream_adaptor.a lib/cmake/povstream/povstreamConfig.cmake lib/pkgconfig/povstream-adaptor.pc; do
  [[ -e $work/prefix/$f ]] || fail "the install has no $f"
done
[[ ! -e $work/prefix/bin ]] || fail "the adaptor-only install has programs: $(ls "$work/prefix/bin")"

# A solver built against the install, with the same packages still disabled.
consumer_args=(-DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=$work/prefix")
for p in "${not_needed[@]}"; do consumer_args+=("-DCMAKE_DISABLE_FIND_PACKAGE_$p=ON"); done
command -v ninja > /dev/null && consumer_args+=(-G Ninja)
cmake -S "$here/consumer" -B "$work/consumer" "${consumer_args[@]}" > "$work/consumer.log" 2>&1 ||
  { cat "$work/consumer.log"; fail "configure the consumer against the adaptor-only install"; }
cmake --build "$work/consumer" >> "$work/consumer.log" 2>&1 || { cat "$work/consumer.log"; fail "build the consumer"; }

# It streams: 20 steps, spacing 5, to the full build's server (seamless layout, 2 bytes a cell).
ep="tcp://127.0.0.1:$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
"$full_build/bin/povstream" serve --listen "$ep" --out "$work/out" --render none --exit-after-run \
  > "$work/serve.log" 2>&1 &
server=$!
POVSTREAM_ENDPOINT="$ep" timeout 300 "$work/consumer/attach_cxx" "$here/consumer/attach.prm" 20 ||
  { cat "$work/serve.log"; fail "the consumer failed"; }
wait "$server" || { cat "$work/serve.log"; fail "the server exited with $?"; }
server=""
mapfile -t df3 < <(find "$work/out/dat" -name '*.df3' | sort)
((${#df3[@]} == 4)) || fail "${#df3[@]} df3 files, expected 4"
for f in "${df3[@]}"; do
  [[ $(stat -c %s "$f") == $((6 + 2 * 16 * 16 * 16)) ]] || fail "$f has $(stat -c %s "$f") bytes"
done
echo "adaptor-only build: configured without ${not_needed[*]}, POV-Ray or FFmpeg; installed; a solver built" \
  "against it streamed ${#df3[@]} frames"
