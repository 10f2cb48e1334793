#!/usr/bin/env bash
# `make walberla WALBERLA_SOURCE=<dir>`: the three waLBerla apps with povstream (clients/walberla/README.md).
#   1. mirrors the waLBerla tree into $BUILD/walberla/source with Debian 12's two workarounds
#      (prepare-source.sh; the user's tree is never touched);
#   2. brings this povstream build up to date and installs it into $BUILD/walberla/povstream (what find_package(povstream) finds);
#   3. configures and builds clients/walberla in $BUILD/walberla/build: the waLBerla modules the apps link,
#      then the apps, compiled through ccache so that a rebuild after `make clean` is fast.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$(mkdir -p "${BUILD:-$root/build}" && cd "${BUILD:-$root/build}" && pwd)
src=${WALBERLA_SOURCE:-}
if [[ -z "$src" ]]; then
  echo "make walberla: set WALBERLA_SOURCE to a waLBerla source tree (git clone of lssfau/walberla)" >&2
  exit 2
fi
out=$build/walberla
mkdir -p "$out"
prepared=$("$root/clients/walberla/prepare-source.sh" "$src" "$out/source")
# The installed package must be this build's, whole: an adaptor archive older than its headers links and
# then misreads its own structures.
cmake --build "$build" -j "${JOBS:-$(nproc)}" --target povstream_adaptor povstream > "$out/povstream-build.log" 2>&1 ||
  { cat "$out/povstream-build.log"; exit 1; }
cmake --install "$build" --prefix "$out/povstream" > "$out/install.log" 2>&1 ||
  { cat "$out/install.log"; exit 1; }
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
# Paths relative to the build tree, so that two clones share the cache.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$build}
cmake -S "$root/clients/walberla" -B "$out/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DWALBERLA_SOURCE="$prepared" -Dpovstream_DIR="$out/povstream/lib/cmake/povstream" \
  -DPOVSTREAM_BIN="$build/bin" \
  -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache > "$out/configure.log" 2>&1 ||
  { cat "$out/configure.log"; exit 1; }
cmake --build "$out/build" -j "${JOBS:-$(nproc)}" ${WALBERLA_TARGETS:-}
echo "waLBerla apps: $out/build/bin"
