#!/usr/bin/env bash
# Installs everything povstream's build, tests, demo and benchmarks need (Debian 12).
# Idempotent: when every package is present it returns at once without touching apt.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  gfortran
  libzmq3-dev cppzmq-dev
  zlib1g-dev  # manifest checksums (CRC-32)
  protobuf-compiler libprotobuf-dev
  libopenmpi-dev openmpi-bin
  libgtest-dev libgmock-dev libbenchmark-dev
  libspdlog-dev libfmt-dev libcli11-dev
  povray povray-includes
  ffmpeg
  python3
  # `make report` (bench/report): the plots of docs/REPORT.md
  python3-matplotlib python3-numpy
  # The render farm's tests run a real single-node Slurm cluster (tests/slurm/cluster.sh).
  slurm-wlm munge
  chromium  # headless, for the test of the --preview page
  # Selenium drives that Chromium in the test that steps through the preview's strip (e2e.preview_browse);
  # PIL reads its screenshots.
  python3-selenium chromium-driver python3-pil
  # libFuzzer targets (fuzz/, `make fuzz`, the ctest test fuzz.short): clang with its fuzzer and
  # sanitizer runtimes.
  clang libclang-rt-14-dev
  # `make walberla` (clients/walberla): a mirror of the user's waLBerla tree, and the SQLite that stands in
  # for a snapshot's missing amalgamation.
  rsync libsqlite3-dev ccache
)
# VTK is only the reference in benchmarks (`make report` installs it); install it with POVSTREAM_WITH_VTK=1.
if [[ "${POVSTREAM_WITH_VTK:-0}" == 1 ]]; then
  PACKAGES+=(libvtk9-dev)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  SUDO="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
