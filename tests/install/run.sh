#!/usr/bin/env bash
# The install test: `cmake --install` the build into a fresh prefix, build tests/install/consumer (a solver
# outside this tree) against it with find_package(povstream), and stream from it to the *installed*
# `povstream serve`: the C consumer on 2 MPI ranks, the C++ one serially. Each run must produce its frames'
# df3 files with the right size.
#   run.sh BUILD_DIR
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
build="${1:?usage: $0 BUILD_DIR}"
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d /tmp/povstream-install.XXXXXX)"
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

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || fail "cmake --install (see above)"
for f in bin/povstream bin/lbm-mini include/povstream/adaptor.h include/povstream/adaptor.hpp \
    lib/cmake/povstream/povstreamConfig.cmake; do
  [[ -e $work/prefix/$f ]] || fail "the install has no $f"
done
# Nothing internal leaks into the installed headers.
[[ -z $(find "$work/prefix/include" -name '*.pb.h' -o -name 'sender.hpp' -o -name 'parameter_file.hpp') ]] ||
  fail "internal headers were installed"

generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
cmake -S "$here/consumer" -B "$work/consumer" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "configure"; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build"; }

free_endpoint() {
  echo "tcp://127.0.0.1:$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
}
# stream NAME EXPECTED_FRAMES DF3_BYTES COMMAND...: one run against a fresh installed server.
stream() {
  local name="$1" frames="$2" bytes="$3"
  shift 3
  local ep out="$work/$name"
  ep=$(free_endpoint)
  "$work/prefix/bin/povstream" serve --listen "$ep" --out "$out" --render none --exit-after-run \
    > "$out.log" 2>&1 &
  server=$!
  POVSTREAM_ENDPOINT="$ep" timeout 60 "$@" || { cat "$out.log"; fail "$name: the consumer failed"; }
  for ((i = 0; i < 300; ++i)); do kill -0 "$server" 2> /dev/null || break; sleep 0.1; done
  wait "$server" || { cat "$out.log"; fail "$name: the server exited with $?"; }
  server=""
  local df3
  mapfile -t df3 < <(find "$out/dat" -name '*.df3' | sort)
  ((${#df3[@]} == frames)) || fail "$name: ${#df3[@]} df3 files, expected $frames"
  for f in "${df3[@]}"; do
    [[ $(stat -c %s "$f") == "$bytes" ]] || fail "$name: $f has $(stat -c %s "$f") bytes, expected $bytes"
  done
  [[ -s $out/Globals.inc && -s $out/Cam0.pov ]] || fail "$name: no Globals.inc or Cam0.pov"
  echo "$name: ${#df3[@]} frames from the installed package"
}
# 20 steps, spacing 5: frames 0..3. Seamless layout: one df3 per frame, 6-byte header + 2 bytes a cell.
stream c_2_ranks 4 $((6 + 2 * 16 * 16 * 16)) \
  mpiexec --oversubscribe -n 2 "$work/consumer/attach_c" "$here/consumer/attach.prm" 20
stream cxx_serial 4 $((6 + 2 * 16 * 16 * 16)) "$work/consumer/attach_cxx" "$here/consumer/attach.prm" 20
echo "install test passed"
