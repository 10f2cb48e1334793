#!/usr/bin/env bash
# walberla_apps.sh SOURCE_DIR BUILD_DIR: builds clients/walberla against $WALBERLA_SOURCE and runs its tests.
set -euo pipefail
if [[ -z "${WALBERLA_SOURCE:-}" ]]; then
  echo "skipped: the waLBerla apps need a waLBerla source tree: make test WALBERLA_SOURCE=<dir> (or make test-walberla WALBERLA_SOURCE=<dir>)"
  exit 77
fi
BUILD=$2 "$1/clients/walberla/build.sh"
cd "$2/walberla/build" && ctest --output-on-failure --timeout 600
