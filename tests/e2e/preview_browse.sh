#!/usr/bin/env bash
# The preview page in a real browser, driven by Selenium (headless Chromium through chromedriver): lbm-mini
# streams the small canal (a velocity slice with a legend) to `povstream serve`; `povstream render
# --preview --preview-size 320x240` previews its frames with real POV-Ray, as the server's lane does. Then
# preview_browse.py opens DIR/index.html from a file:// URL and checks that
#   - the picture shown has the legend: against the same frame rendered by POV-Ray with the overlay off,
#     the bar's place differs, and the bar's colours are a ramp (the same check on the picture without
#     the overlay must fail);
#   - "◀ older", "newer ▶", the ← and → keys, a click on a thumbnail and "latest" show the strip's frames:
#     the picture's file, its caption (frame and step from latest.json), the marked thumbnail, the URL's
#     fragment and the pixels shown are the strip picture's;
#   - the frame chosen survives a reload, and the page's own reload (a page of `render --preview` that
#     reloads every second); a frame that has left the strip shows the oldest kept, and the page says so.
source "$(dirname "$0")/lib.sh"
command -v chromium > /dev/null || fail "no chromium: deploy/install-deps.sh installs it"
[[ -x /usr/bin/chromedriver ]] || fail "no /usr/bin/chromedriver: deploy/install-deps.sh installs it (chromium-driver)"
/usr/bin/python3 -c "import selenium, numpy, PIL" 2> /dev/null ||
  fail "no selenium, numpy or PIL for /usr/bin/python3: deploy/install-deps.sh installs them (python3-selenium ...)"

ep=$(free_endpoint)
out="$WORK/canal"
prev="$WORK/preview"
# The run's 6 frames, then `render --preview`, which previews every frame in order (a live server's lane
# skips frames when newer ones come first: tests/e2e/preview_page.sh), so the strip holds all 6 whatever
# the machine's speed. The page does not reload itself while the browser steps through it
# (--preview-refresh 3600); its own reload is checked below.
start_server "$ep" "$out"
run_solver 1 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 180
"$BIN/povstream" render "$out" --frames 0..5 --size 32x24 --preview "$prev" --preview-size 320x240 \
  --preview-refresh 3600 > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "render --preview failed"; }
grep "previews in" "$WORK/render.log" || { cat "$WORK/render.log"; fail "no preview summary"; }
latest=$(/usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["frame"])' "$prev/latest.json")

# The latest frame as the preview lane renders it (its wrapper .preview-Cam0.pov, its settings), with the
# overlay and without; and where the legend's bar is (the overlay's own macros, as legend_canal.sh).
render() {  # render OUT.png [declares...]
  local img="$1"
  shift
  (cd "$out" && povray +I.preview-Cam0.pov +O"$img" +W320 +H240 +Q9 +FN -D -P -GS -GR \
    Declare=timestep="$latest" Declare=povstream_photons=0 +WT1 "$@") > "$WORK/povray.log" 2>&1 ||
    { cat "$WORK/povray.log"; fail "povray failed"; }
}
render "$WORK/on.png"
render "$WORK/off.png" Declare=povstream_legends=0 Declare=povstream_stamp=0
cat > "$out/bar.pov" << 'POV'
#include "Cam0.pov"
#fopen Out "bar.txt" write
#local Rect = povstream_ov_bar_rect(0);
#write (Out, str(Rect[0], 0, 6), " ", str(Rect[1], 0, 6), " ", str(Rect[2], 0, 6), " ", str(Rect[3], 0, 6), "\n")
#fclose Out
POV
(cd "$out" && povray +W320 +H240 -F -D -GA Declare=timestep="$latest" +Ibar.pov) > "$WORK/bar.log" 2>&1 ||
  { cat "$WORK/bar.log"; fail "the bar probe failed"; }

# A page that reloads itself every second: `render --preview` of frames 0..5 with a strip of 3 (its own
# renders of the frames are small: only the previews matter here).
"$BIN/povstream" render "$out" --frames 0..5 --size 32x24 --preview "$WORK/reload" --preview-size 32x24 --preview-strip 3 \
  --preview-refresh 1 > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "render --preview failed"; }

echo "run, renders and the reloading page: $SECONDS s"
timeout 240 /usr/bin/python3 "$HERE/preview_browse.py" "$prev" "$WORK" "$WORK/reload" "$(cat "$out/bar.txt")" ||
  fail "the preview page does not show the legend or does not step through the strip"
echo "PASS ($SECONDS s)"
