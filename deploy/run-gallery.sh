#!/usr/bin/env bash
# `make gallery`: the README's pictures. Each demo's case runs as `make demo…` runs it (lbm-mini on 4 MPI
# ranks streaming to `povstream serve`), but the server only writes the scene; then one frame of it is
# rendered at 1280x720 with antialiasing and soft shadows (every point light an area light), timed, and
# copied to docs/images/gallery/<demo>.png. The script records each picture in gallery.json (case, frame,
# step, camera, settings, render seconds, threads, the command) and writes README's gallery block from it.
#   GALLERY_SIZE    picture size (1280x720)
#   GALLERY_OUT     where the pictures and gallery.json go (docs/images/gallery)
#   GALLERY_README  the README whose block is written (README.md)
#   GALLERY_DEMOS   which demos ("canal porous sphere dam"); the others' entries in gallery.json stay
#   GALLERY_WORK    the demos' output directories (build/gallery/<demo>)
#   GALLERY_THREADS POV-Ray threads of each render (the machine's cores)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin="${POVSTREAM_BIN:-$root/build/bin}"
size="${GALLERY_SIZE:-1280x720}"
out="${GALLERY_OUT:-$root/docs/images/gallery}"
readme="${GALLERY_README:-$root/README.md}"
demos="${GALLERY_DEMOS:-canal porous sphere dam}"
work="${GALLERY_WORK:-$root/build/gallery}"
threads="${GALLERY_THREADS:-$(nproc)}"
# antialias 0.3: POV-Ray's default threshold; 5x5 samples per light: 2^n + 1, what adaptive sampling
# subdivides best (docs/SCENE.md, "Soft shadows").
antialias=0.3
area_lights=5
py=/usr/bin/python3
mkdir -p "$out" "$work"

# picture DEMO SCRIPT CASE CAMERA FRAME TITLE ALT SHOWS: runs the demo's case into $work/DEMO, renders
# FRAME ("last": the last frame of the run) of camera CAMERA and records it.
picture() {
  local demo="$1" script="$2" case_rel="$3" cam="$4" frame="$5" title="$6" alt="$7" shows="$8"
  local dir="$work/$demo" target="${script#run-}"
  target="${target%.sh}"
  echo "povstream gallery: $demo: running $case_rel"
  POVSTREAM_DEMO_CASE="$root/$case_rel" POVSTREAM_DEMO_OUT="$dir" POVSTREAM_DEMO_RENDER=none \
    POVSTREAM_BIN="$bin" "$root/deploy/$script" > "$work/$demo.log" 2>&1 ||
    { cat "$work/$demo.log"; echo "povstream gallery: $demo: the run failed" >&2; exit 1; }
  [[ $frame == last ]] && frame=$(grep -v '^#' "$dir/manifest.tsv" | cut -f1 | sort -n | tail -1)
  local step
  step=$(awk -F'\t' -v f="$frame" '!/^#/ && $1 == f { print $2 }' "$dir/manifest.tsv")
  [[ -n $step ]] || { echo "povstream gallery: $demo: no frame $frame in $dir/manifest.tsv" >&2; exit 1; }
  local cmd=(povstream render "$dir" --frames "$frame" --camera "$cam" --size "$size" --antialias "$antialias"
    --area-lights "$area_lights" --threads "$threads" --force)
  echo "povstream gallery: $demo: rendering frame $frame (step $step) of camera $cam at $size"
  local t0 t1
  t0=$(date +%s.%N)
  "$bin/${cmd[0]}" "${cmd[@]:1}" > "$work/$demo.render.log" 2>&1 ||
    { cat "$work/$demo.render.log"; echo "povstream gallery: $demo: the render failed" >&2; exit 1; }
  t1=$(date +%s.%N)
  cp "$dir/png/Cam${cam}_$frame.png" "$out/$demo.png"
  local secs
  secs=$($py -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$t0" "$t1")
  # The command as one would type it in the checkout (the output directory relative to it).
  local typed="${cmd[*]}"
  typed="${typed//$root\//}"
  $py "$root/deploy/gallery.py" record "$out/gallery.json" demo="$demo" command="make $target" \
    case="$case_rel" frame="$frame" step="$step" camera="$cam" size="$size" antialias="$antialias" \
    area_lights="$area_lights" render_seconds="$secs" threads="$threads" render_command="$typed" \
    picture="$demo.png" title="$title" alt="$alt" shows="$shows"
  echo "povstream gallery: $demo: $out/$demo.png in $secs s"
}

for demo in $demos; do
  [[ " canal porous sphere dam " == *" $demo "* ]] ||
    { echo "povstream gallery: GALLERY_DEMOS: unknown demo '$demo' (canal, porous, sphere, dam)" >&2; exit 2; }
done
for demo in $demos; do
  case $demo in
    # The last frame: the flow close to steady, its streamlines around the obstacle, the density's
    # isosurface in front of it.
    canal) picture canal run-demo.sh solver-mini/cases/canal.prm 0 last "canal, velocity, density, streamlines" \
      "canal" "the flow and its streamlines around the obstacle near its steady state" ;;
    # The last frame from the side (camera 1, Fig. 6): the velocity plane in front of the solid half.
    porous) picture porous run-demo-porous.sh solver-mini/cases/porous.prm 1 last \
      "CellField, velocity plane" "porous medium" "the velocity plane in front of the solid cells" ;;
    # Frame 9 (step 1000): the longest track with the sphere still inside the duct, clear of its end and
    # of the legend, its shadow on the velocity slice; later it leaves the duct through the picture's edge.
    sphere) picture sphere run-demo-sphere.sh solver-mini/cases/sphere.prm 0 9 "track, force" \
      "moving sphere" "the sphere with its track, the force on it and its shadow on the slice" ;;
    # Frame 1 (step 600): the collapsing column and its surge across the floor; later frames show water
    # that has mostly settled.
    dam) picture dam run-demo-dam.sh solver-mini/cases/dam.prm 0 1 "free surface, photons" \
      "breaking dam" "the collapsing column's surge, photon-mapped water" ;;
  esac
done
$py "$root/deploy/gallery.py" readme "$out/gallery.json" "$readme"
echo "povstream gallery: $out/gallery.json, the block in $readme"
