#!/usr/bin/env bash
# The meshing tables of docs/BENCHMARKS.md ("Marching cubes"; make report ONLY=mesh): povstream::mesh
# against VTK's vtkFlyingEdges3D
# (when bench_mesh was built with VTK: POVSTREAM_WITH_VTK=1 deploy/install-deps.sh, then reconfigure), and
# the accuracy tables.
#
#   bench/bench_mesh.sh [BUILD_DIR]      default $BUILD, else build/
#
# Environment: SIZES=128,256,512 (volume edges), REPS=3, THREADS=2 (the second thread count).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-${BUILD:-build}}
[[ $build = /* ]] || build="$root/$build"
for b in bench_mesh bench_mesh_accuracy; do
  if [[ ! -x $build/bin/$b ]]; then
    echo "bench_mesh.sh: $build/bin/$b is missing: build first (cmake --build $build --target $b)" >&2
    exit 1
  fi
done
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
echo "- load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
"$build/bin/bench_mesh" --sizes "${SIZES:-128,256,512}" --reps "${REPS:-3}" --threads "${THREADS:-2}"
echo
"$build/bin/bench_mesh_accuracy"
echo
echo "- load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
