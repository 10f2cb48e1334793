#!/usr/bin/env bash
# `povstream movie` gives one video frame per picture, in numeric frame order: 12 pictures rendered by
# POV-Ray from a real run give an MP4 of exactly 12 frames (1.2 s at 10 fps).
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
sed 's/spacing 50;/spacing 25;/' "$HERE/cases/canal-small.prm" > "$WORK/case.prm"  # 12 frames
cp "$HERE/cases/Densities.dat" "$WORK/"
start_server "$ep" "$out"
run_solver 1 "$ep" "$WORK/case.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
[[ $(frames_in_manifest "$out") == 12 ]] || fail "expected 12 frames in manifest.tsv"
"$BIN/povstream" render "$out" --size 64x48 > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "render failed"; }
[[ $(ls "$out/png" | grep -c '^Cam0_[0-9]*\.png$') == 12 ]] || fail "expected 12 pictures: $(ls "$out/png")"

count_frames() {
  ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$1"
}
"$BIN/povstream" movie "$out" > "$WORK/movie.txt" || fail "movie failed"
[[ $(count_frames "$out/Cam0.mp4") == 12 ]] || fail "12 pictures gave $(count_frames "$out/Cam0.mp4") video frames"
duration=$(ffprobe -v error -show_entries format=duration -of csv=p=0 "$out/Cam0.mp4")
python3 -c "import sys; sys.exit(abs($duration - 1.2) > 0.05)" || fail "12 frames at 10 fps last $duration s"

# Gaps and numeric order: frames 0, 2, 9, 10 (10 after 9, not after 0); the 4th video frame is frame 10.
mkdir -p "$WORK/gaps/png"
for f in 0 2 9 10; do cp "$out/png/Cam0_$f.png" "$WORK/gaps/png/"; done
"$BIN/povstream" movie "$WORK/gaps" --fps 4 > /dev/null || fail "movie with gaps failed"
[[ $(count_frames "$WORK/gaps/Cam0.mp4") == 4 ]] || fail "4 pictures gave $(count_frames "$WORK/gaps/Cam0.mp4") frames"
# Compared after the same encoding: the last video frame against picture 10 and against picture 9.
ffmpeg -loglevel error -i "$WORK/gaps/Cam0.mp4" -vf "select=eq(n\,3)" -frames:v 1 -f rawvideo -pix_fmt gray "$WORK/last.raw"
for f in 9 10; do
  ffmpeg -loglevel error -i "$out/png/Cam0_$f.png" -vf "pad=ceil(iw/2)*2:ceil(ih/2)*2" -f rawvideo -pix_fmt gray "$WORK/p$f.raw"
done
python3 - "$WORK/last.raw" "$WORK/p9.raw" "$WORK/p10.raw" << 'PY' || fail "the last video frame is not frame 10"
import sys
last, p9, p10 = (open(p, "rb").read() for p in sys.argv[1:])
d = lambda a, b: sum(abs(x - y) for x, y in zip(a, b))
print("difference to frame 9:", d(last, p9), "to frame 10:", d(last, p10))
sys.exit(not d(last, p10) < d(last, p9))
PY
[[ -z "$(ls -a "$out/png" | grep '^\.movie')" ]] || fail "the movie's temporaries were left in png/"
echo "PASS"
