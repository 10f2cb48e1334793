#!/usr/bin/env bash
# `--preview DIR` on a real run: lbm-mini on 4 MPI ranks streams Listing 10's cells to `povstream serve
# --preview`, whose lane renders each frame with real POV-Ray; headless Chromium opens DIR/index.html from
# a file:// URL and its screenshot shows the frame (the grey solid block in the centre, the blue moving
# wall above it). A second run of 12 frames has a reader polling latest.png and index.html in a loop:
# every read is a complete PNG and a complete page, the page's frame only goes forward. Then
# `povstream render DIR --preview` previews every frame in order into a strip bounded to 3.
source "$(dirname "$0")/lib.sh"
command -v chromium > /dev/null || fail "no chromium: deploy/install-deps.sh installs it"

# --- 1. the page in a browser ---------------------------------------------------------------------------
ep=$(free_endpoint)
out="$WORK/cells"
prev="$WORK/cells-preview"
start_server "$ep" "$out" --preview "$prev"
run_solver 4 "$ep" "$HERE/cases/cellfield-listing10.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
cat "$out.log"
# Frame 1 is always previewed; frame 0 too unless frame 1 came before the lane took it (then it is skipped).
grep -Eq "previews in $prev: (2 rendered, 0 skipped|1 rendered, 1 skipped) \(newer frames came first\), 0 failed" "$out.log" ||
  fail "the summary does not count 2 frames previewed or skipped"
for f in index.html latest.png latest.json; do [[ -s "$prev/$f" ]] || fail "no $prev/$f"; done
grep -q '"frame": 1,' "$prev/latest.json" || fail "latest.json is not frame 1: $(cat "$prev/latest.json")"
grep -q '"step": 20,' "$prev/latest.json" || fail "latest.json has not frame 1's step 20"

# Chromium as root needs --no-sandbox; a profile of its own keeps parallel runs apart.
screenshot() {  # screenshot PAGE PNG
  timeout 180 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --force-device-scale-factor=1 \
    --user-data-dir="$WORK/chromium" --window-size=800,800 --screenshot="$2" "file://$1" > "$WORK/chromium.log" 2>&1 ||
    { cat "$WORK/chromium.log"; fail "chromium failed"; }
  [[ -s "$2" ]] || { cat "$WORK/chromium.log"; fail "chromium wrote no screenshot"; }
}
screenshot "$prev/index.html" "$WORK/shot.png"
# The page draws the latest preview 640 px wide at the body's 8 px margin: 160x120 is shown as 640x480.
ffmpeg -loglevel error -y -i "$WORK/shot.png" -vf "crop=640:480:8:8" -f image2 -vcodec ppm "$WORK/shown.ppm"
ffmpeg -loglevel error -y -i "$prev/latest.png" -vf "scale=640:480" -f image2 -vcodec ppm "$WORK/latest.ppm"
python3 "$HERE/image_check.py" "$WORK/shown.ppm" cells || fail "the screenshot does not show the cells"
python3 - "$WORK/shown.ppm" "$WORK/latest.ppm" << 'PY' || fail "the screenshot does not show latest.png"
import sys
def body(p):
    d = open(p, "rb").read()
    return d.split(maxsplit=4)[4]
a, b = body(sys.argv[1]), body(sys.argv[2])
diff = sum(abs(x - y) for x, y in zip(a, b)) / len(a)
print(f"screenshot against latest.png: mean difference {diff:.2f} of 255")
sys.exit(not (len(a) == len(b) and diff < 12))
PY
# The text under the picture: its frame, step and time, and the strip of both frames (the DOM as Chromium
# built it from the file).
timeout 180 chromium --headless --no-sandbox --disable-gpu --user-data-dir="$WORK/chromium" --dump-dom \
  "file://$prev/index.html" > "$WORK/dom.html" 2> "$WORK/chromium.log" || { cat "$WORK/chromium.log"; fail "chromium --dump-dom failed"; }
grep -q "frame 1 · step 20 · written 20[0-9-]* [0-9:]* UTC" "$WORK/dom.html" || fail "the page does not show frame 1, step 20 and its time"
grep -q 'src="strip/Cam0_1.png"' "$WORK/dom.html" || fail "the strip has no frame 1"

# --- 2. a reader polling while 12 frames arrive --------------------------------------------------------
ep=$(free_endpoint)
out="$WORK/canal"
prev="$WORK/canal-preview"
sed 's/spacing 50;/spacing 25;/' "$HERE/cases/canal-small.prm" > "$WORK/case.prm"  # 12 frames
cp "$HERE/cases/Densities.dat" "$WORK/"
python3 - "$prev" "$WORK/stop-reader" > "$WORK/reader.log" 2>&1 << 'PY' &
import hashlib, os, re, struct, sys, zlib
d, stop = sys.argv[1], sys.argv[2]
def png_problem(b):
    if b[:8] != b"\x89PNG\r\n\x1a\n":
        return "no PNG signature"
    i = 8
    while i + 12 <= len(b):
        n, kind = struct.unpack(">I", b[i:i + 4])[0], b[i + 4:i + 8]
        if i + 12 + n > len(b):
            return f"chunk {kind} cut off"
        if zlib.crc32(b[i + 4:i + 8 + n]) != struct.unpack(">I", b[i + 8 + n:i + 12 + n])[0]:
            return f"chunk {kind} has a bad CRC"
        i += 12 + n
        if kind == b"IEND":
            return "" if i == len(b) else "bytes after IEND"
    return "no IEND: cut off"
def read(p):
    try:
        with open(p, "rb") as f:
            return f.read()
    except FileNotFoundError:
        return None
reads, versions, frames = 0, set(), []
while True:
    last = os.path.exists(stop)  # one more round after the server is gone
    b = read(d + "/latest.png")
    if b is not None:
        reads += 1
        problem = png_problem(b)
        if problem:
            sys.exit(f"read {reads}: latest.png is not a complete PNG ({len(b)} bytes): {problem}")
        versions.add(hashlib.sha1(b).hexdigest())
    h = read(d + "/index.html")
    if h is not None:
        if not h.endswith(b"</html>\n"):
            sys.exit(f"index.html is cut off ({len(h)} bytes)")
        m = re.search(rb'data-frame="([0-9]+)"', h)
        if m:
            f = int(m.group(1))
            if frames and f < frames[-1]:
                sys.exit(f"the page went back from frame {frames[-1]} to {f}")
            if not frames or f != frames[-1]:
                frames.append(f)
    if last:
        break
# How many versions the reader catches depends on the machine's speed; that none is partial does not.
print(f"{reads} complete reads of latest.png, {len(versions)} different pictures; the page showed frames {frames}")
if not versions or not frames or frames[-1] != 11:
    sys.exit("the reader did not see the preview of the last frame")
PY
reader=$!
start_server "$ep" "$out" --preview "$prev"
run_solver 1 "$ep" "$WORK/case.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 180
touch "$WORK/stop-reader"
wait "$reader" || { cat "$WORK/reader.log" "$out.log"; fail "the reader saw a partial file"; }
cat "$WORK/reader.log"
[[ $(frames_in_manifest "$out") == 12 ]] || fail "expected 12 frames in manifest.tsv"
step11=$(awk '$1 == 11 {print $2}' "$out/manifest.tsv")
python3 - "$prev" "$step11" << 'PY' || { cat "$out.log"; fail "latest.json, strip/ and index.html do not agree"; }
import json, os, re, sys
d, step11 = sys.argv[1], int(sys.argv[2])
j = json.load(open(d + "/latest.json"))
print({k: j[k] for k in ("frame", "step", "rendered", "skipped", "failed")})
# The newest frame is always previewed (the lane renders what waits when the run ends).
assert j["frame"] == 11 and j["step"] == step11, "latest is not frame 11"
assert j["failed"] == 0 and j["rendered"] + j["skipped"] == 12, "every frame is rendered or skipped"
strip = sorted(f for f in os.listdir(d + "/strip") if f.endswith(".png"))
assert len(strip) == min(j["rendered"], 12), f"strip {strip}"
page = open(d + "/index.html").read()
assert sorted(re.findall(r'src="strip/([^"]+)"', page)) == strip, "the page's strip is not strip/"
assert sorted(e["file"] for e in j["strip"]) == ["strip/" + f for f in strip]
assert open(d + "/latest.png", "rb").read() == open(d + "/strip/Cam0_11.png", "rb").read()
PY
grep -q "previews in $prev: [0-9]* rendered, [0-9]* skipped (newer frames came first), 0 failed" "$out.log" ||
  fail "no preview summary in the log"
[[ -z "$(find "$out" "$prev" -name '*.tmp*')" ]] || fail "temporaries left: $(find "$out" "$prev" -name '*.tmp*')"

# --- 3. render DIR --preview: every frame in order, the strip bounded -----------------------------------
prev2="$WORK/render-preview"
"$BIN/povstream" render "$out" --frames 6..11 --size 32x24 --preview "$prev2" --preview-strip 3 > "$WORK/render.log" 2>&1 ||
  { cat "$WORK/render.log"; fail "render --preview failed"; }
grep -q "previews in $prev2: 6 rendered, 0 failed" "$WORK/render.log" || { cat "$WORK/render.log"; fail "not 6 previews"; }
grep -q '"rendered": 6,' "$prev2/latest.json" && grep -q '"skipped": 0,' "$prev2/latest.json" ||
  fail "latest.json does not count 6 previews, none skipped: $(cat "$prev2/latest.json")"
[[ "$(LC_ALL=C ls "$prev2/strip" | tr '\n' ' ')" == "Cam0_10.png Cam0_11.png Cam0_9.png " ]] ||
  fail "the strip is not the last 3 frames: $(ls "$prev2/strip")"
grep -q "frame 11 · step $step11 · written" "$prev2/index.html" || fail "the page is not frame 11 with step $step11"
# Nothing to render any more, the previews still come.
rm -rf "$prev2"
"$BIN/povstream" render "$out" --frames 3 --preview "$prev2" > "$WORK/render.log" 2>&1 || fail "render --preview of rendered frames failed"
grep -q '"frame": 3,' "$prev2/latest.json" || fail "no preview of frame 3"

# Usage errors: exit 2, the cause named.
set +e
"$BIN/povstream" render "$out" --preview "$out" > "$WORK/err.log" 2>&1
[[ $? == 2 ]] && grep -q "is the output directory" "$WORK/err.log" || { cat "$WORK/err.log"; fail "--preview OUT is not refused"; }
"$BIN/povstream" render "$out" --preview "$prev2" --preview-camera 7 > "$WORK/err.log" 2>&1
[[ $? == 2 ]] && grep -q "no camera 7" "$WORK/err.log" || { cat "$WORK/err.log"; fail "--preview-camera 7 is not refused"; }
"$BIN/povstream" serve --out "$WORK/x" --preview "$WORK/p" --preview-size 0x5 > "$WORK/err.log" 2>&1
[[ $? == 2 ]] && grep -q -- "--preview-size" "$WORK/err.log" || { cat "$WORK/err.log"; fail "--preview-size 0x5 is not refused"; }
set -e

# --- 4. Ctrl-C while a (big, slow) preview renders: exit 0, its povray stopped, no temporaries ----------
ep=$(free_endpoint)
out="$WORK/stop"
prev="$WORK/stop-preview"
sed 's/timesteps 300;/timesteps 1000000;/; s/progressEvery 300;/progressEvery 1000000;/' \
  "$HERE/cases/canal-small.prm" > "$WORK/long.prm"
"$BIN/povstream" serve --listen "$ep" --out "$out" --preview "$prev" --preview-size 3200x2400 > "$out.log" 2>&1 &
pid=$!
SERVERS+=("$pid")
wait_for 60 "the server did not start" grep -q "listening on" "$out.log"
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 1 "$BIN/lbm-mini" "$WORK/long.prm" > "$WORK/solver.log" 2>&1 &
solver=$!
SERVERS+=("$solver")
previewing() { [[ -n "$(povray_children "$pid")" ]]; }
wait_for 120 "no preview povray started by the server" previewing
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
kill "$solver" 2> /dev/null || true
wait "$solver" 2> /dev/null || true
tail -3 "$out.log"
[[ $rc == 0 ]] || fail "SIGINT with a preview rendering: exit $rc, expected 0"
[[ -z "$(povray_in "$out")" ]] || fail "povray still running in $out after the server exited"
grep -q "previews in $prev: [0-9]* rendered, [0-9]* skipped (newer frames came first), 0 failed" "$out.log" ||
  fail "no preview summary after SIGINT (a cancelled preview is no failure)"
[[ -z "$(find "$out" "$prev" -name '*.tmp*')" ]] || fail "temporaries left: $(find "$out" "$prev" -name '*.tmp*')"
grep -q "</html>" "$prev/index.html" || fail "no complete index.html after SIGINT"
echo "PASS"
