#!/usr/bin/env bash
# Mirrors a waLBerla source tree into DEST (default build/walberla/source) and applies there, never in the
# user's tree, the two changes Debian 12 needs:
#   - waLBerla asks for CMake 3.26; Debian 12 has 3.25, which configures and builds it fine;
#   - a snapshot without extern/sqlite3/sqlite3.c (the amalgamation) gets Debian's libsqlite3 in its place.
# Only files that changed are copied (rsync), and a patched file is rewritten only when its content changes,
# so an unchanged tree rebuilds nothing.
set -euo pipefail
src=${1:?usage: prepare-source.sh WALBERLA_SOURCE [DEST]}
dest=${2:-build/walberla/source}

if [[ ! -f "$src/CMakeLists.txt" || ! -d "$src/src/core" ]] || ! grep -qi '^ *project *( *walberla' "$src/CMakeLists.txt"; then
  echo "prepare-source: $src is not a waLBerla source tree (no CMakeLists.txt with project(walberla) and src/core)" >&2
  exit 2
fi
mkdir -p "$dest"
src=$(cd "$src" && pwd)
dest=$(cd "$dest" && pwd)
[[ "$src" != "$dest" ]] || { echo "prepare-source: the copy cannot be the source itself" >&2; exit 2; }

# The two files patched below are excluded from the mirror and written from their originals.
rsync -a --delete --exclude=/.git --exclude=/CMakeLists.txt --exclude=/extern/sqlite3/CMakeLists.txt \
  "$src/" "$dest/"

write_if_changed() {  # write_if_changed FILE < content
  local tmp
  tmp=$(mktemp)
  cat > "$tmp"
  if [[ -f "$1" ]] && cmp -s "$tmp" "$1"; then rm -f "$tmp"; else mv "$tmp" "$1"; fi
}

cmake_version=$(cmake --version | sed -n 's/^cmake version \([0-9]*\.[0-9]*\).*/\1/p')
sed "s/cmake_minimum_required *( *VERSION 3\.2[6-9][^)]*)/cmake_minimum_required (VERSION ${cmake_version})/" \
  "$src/CMakeLists.txt" | write_if_changed "$dest/CMakeLists.txt"

if [[ -f "$src/extern/sqlite3/sqlite3.c" ]]; then
  write_if_changed "$dest/extern/sqlite3/CMakeLists.txt" < "$src/extern/sqlite3/CMakeLists.txt"
else
  # The original builds the amalgamation; Debian's library (libsqlite3-dev) is the same code, prebuilt.
  # The original's last line quiets lodepng's warnings; it is kept.
  write_if_changed "$dest/extern/sqlite3/CMakeLists.txt" <<'CMAKE'
# Written by povstream's prepare-source.sh: this waLBerla snapshot has no sqlite3.c; Debian's libsqlite3 stands in.
find_package(SQLite3 REQUIRED)
add_library(sqlite3 INTERFACE)
target_link_libraries(sqlite3 INTERFACE SQLite::SQLite3)
target_compile_options( lodepng PRIVATE -w )
CMAKE
fi
echo "$dest"
