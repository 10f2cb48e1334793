#!/usr/bin/env bash
# The install test: `cmake --install` the build into a fresh prefix, build solvers outside this tree against
# it and stream from them to the *installed* `povstream serve`:
#   consumer/ with find_package(povstream): the C consumer on 2 MPI ranks, the C++ one serially;
#   fortran/ with find_package(povstream COMPONENTS Fortran) (if the build has the Fortran module): the
#     layout check of its bind(C) types, and the Fortran consumer on 2 MPI ranks;
#   then, with the installed tree moved elsewhere, makefile/ through pkg-config alone: the same C and
#     Fortran consumers built by a plain Makefile, each on 2 MPI ranks.
# Each run must produce its frames' df3 files with the right size; the 2-rank runs put the same values, so
# their df3 files must be the C consumer's byte for byte.
#   run.sh BUILD_DIR [FORTRAN]     FORTRAN: 1 if the build has the Fortran module (default 0)
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
build="${1:?usage: $0 BUILD_DIR [FORTRAN]}"
fortran="${2:-0}"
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

prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log" || fail "cmake --install (see above)"
for f in bin/povstream bin/lbm-mini include/povstream/adaptor.h include/povstream/adaptor.hpp \
    lib/cmake/povstream/povstreamConfig.cmake lib/pkgconfig/povstream-adaptor.pc; do
  [[ -e $prefix/$f ]] || fail "the install has no $f"
done
if ((fortran)); then
  for f in include/povstream/fortran/povstream.mod lib/libpovstream_fortran.a \
      lib/pkgconfig/povstream-adaptor-fortran.pc; do
    [[ -e $prefix/$f ]] || fail "the build has a Fortran compiler but the install has no $f"
  done
fi
# Nothing internal leaks into the installed headers.
[[ -z $(find "$work/prefix/include" -name '*.pb.h' -o -name 'sender.hpp' -o -name 'parameter_file.hpp') ]] ||
  fail "internal headers were installed"

generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
cmake -S "$here/consumer" -B "$work/consumer" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "configure"; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "build"; }
if ((fortran)); then
  # With the MPI wrapper as the Fortran compiler: `use mpi` without FindMPI's slow Fortran probes.
  cmake -S "$here/fortran" -B "$work/fortran" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_Fortran_COMPILER=mpif90 -DCMAKE_PREFIX_PATH="$prefix" > "$work/fortran-configure.log" 2>&1 ||
    { cat "$work/fortran-configure.log"; fail "configure the Fortran consumer"; }
  cmake --build "$work/fortran" > "$work/fortran-build.log" 2>&1 ||
    { cat "$work/fortran-build.log"; fail "build the Fortran consumer"; }
  "$work/fortran/layout" || fail "module povstream's types do not match adaptor.h's structs"
fi

free_endpoint() {
  echo "tcp://127.0.0.1:$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
}
# stream NAME EXPECTED_FRAMES DF3_BYTES COMMAND...: one run against a fresh installed server.
stream() {
  local name="$1" frames="$2" bytes="$3"
  shift 3
  local ep out="$work/$name"
  ep=$(free_endpoint)
  "$prefix/bin/povstream" serve --listen "$ep" --out "$out" --render none --exit-after-run \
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
# same_df3 NAME: NAME's df3 files are c_2_ranks's, byte for byte.
same_df3() {
  local f
  for f in "$work/c_2_ranks"/dat/*.df3; do
    cmp "$f" "$work/$1/dat/${f##*/}" || fail "$1: ${f##*/} differs from the C consumer's"
  done
}
# 20 steps, spacing 5: frames 0..3. Seamless layout: one df3 per frame, 6-byte header + 2 bytes a cell.
stream c_2_ranks 4 $((6 + 2 * 16 * 16 * 16)) \
  mpiexec --oversubscribe -n 2 "$work/consumer/attach_c" "$here/consumer/attach.prm" 20
stream cxx_serial 4 $((6 + 2 * 16 * 16 * 16)) "$work/consumer/attach_cxx" "$here/consumer/attach.prm" 20
if ((fortran)); then
  stream fortran_2_ranks 4 $((6 + 2 * 16 * 16 * 16)) \
    mpiexec --oversubscribe -n 2 "$work/fortran/attach_f" "$here/consumer/attach.prm" 20
  same_df3 fortran_2_ranks
fi

# pkg-config and a plain Makefile, from the installed tree moved elsewhere (the .pc files' prefix is
# relative to them).
mv "$prefix" "$work/moved"
prefix="$work/moved"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
[[ $(realpath "$(pkg-config --variable=prefix povstream-adaptor)") == "$prefix" ]] ||
  fail "pkg-config's prefix is $(pkg-config --variable=prefix povstream-adaptor), not $prefix"
[[ -x $(pkg-config --variable=mpicc povstream-adaptor) ]] || fail "the .pc file's mpicc is not a program"
targets=(attach_c)
((fortran)) && targets+=(attach_f)
mkdir "$work/make"
make -C "$work/make" -f "$here/makefile/Makefile" "${targets[@]}" > "$work/make.log" 2>&1 ||
  { cat "$work/make.log"; fail "the Makefile consumer"; }
stream make_c_2_ranks 4 $((6 + 2 * 16 * 16 * 16)) \
  mpiexec --oversubscribe -n 2 "$work/make/attach_c" "$here/consumer/attach.prm" 20
same_df3 make_c_2_ranks
if ((fortran)); then
  stream make_fortran_2_ranks 4 $((6 + 2 * 16 * 16 * 16)) \
    mpiexec --oversubscribe -n 2 "$work/make/attach_f" "$here/consumer/attach.prm" 20
  same_df3 make_fortran_2_ranks
fi
echo "install test passed"
