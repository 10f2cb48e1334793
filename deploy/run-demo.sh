#!/usr/bin/env bash
# `make demo`: the report's canal — lbm-mini on 4 MPI ranks streams to `povstream serve` on loopback,
# which writes the POV-Ray scene, renders every frame with a pool of povray processes, and a movie.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin="${POVSTREAM_BIN:-$root/build/bin}"
case_file="${POVSTREAM_DEMO_CASE:-$root/solver-mini/cases/canal.prm}"
out="${POVSTREAM_DEMO_OUT:-$root/demo-out}"
ranks="${POVSTREAM_DEMO_RANKS:-4}"
size="${POVSTREAM_DEMO_SIZE:-480x360}"
# none: the scene only, no frame rendered and no movie (make gallery renders the frame it shows itself).
render="${POVSTREAM_DEMO_RENDER:-local}"

rm -rf "$out"
mkdir -p "$out"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
endpoint="tcp://127.0.0.1:$port"

echo "povstream demo: serving on $endpoint, writing to $out"
"$bin/povstream" serve --listen "$endpoint" --out "$out" --render "$render" --workers 2 --size "$size" \
  --exit-after-run > "$out/serve.log" 2>&1 &
server=$!
trap 'kill "$server" 2> /dev/null || true' EXIT

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
start=$(date +%s)
POVSTREAM_ENDPOINT="$endpoint" mpiexec --oversubscribe -n "$ranks" "$bin/lbm-mini" "$case_file"
echo "povstream demo: solver done after $(($(date +%s) - start)) s; waiting for the server"
wait "$server"
trap - EXIT
if [[ $render == none ]]; then
  echo "povstream demo: scene written to $out (render it: $bin/povstream render $out)"
  exit 0
fi
movies=()
for cam in "$out"/Cam*.pov; do
  n=$(basename "$cam" .pov)
  n=${n#Cam}
  movies+=("$("$bin/povstream" movie "$out" --camera "$n")")
done

frames=$(ls "$out"/png/Cam0_*.png 2> /dev/null | wc -l)
echo
echo "povstream demo: $frames frames per camera rendered in $(($(date +%s) - start)) s"
echo "  pictures: $out/png/Cam<camera>_<frame>.png"
for m in "${movies[@]}"; do echo "  movie:    $m"; done
echo "  scene:    $out/Globals.inc, $out/Cam<camera>.pov (render again: build/bin/povstream render $out --force)"
echo "  log:      $out/serve.log"
