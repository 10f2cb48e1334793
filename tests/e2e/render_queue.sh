#!/usr/bin/env bash
# The render queue with the local backend: priorities (in-order, newest-first), per-camera settings over
# the queue's, photons on/off and area lights reaching the scene, bounded retries with POV-Ray's exit status and error
# lines kept per job (log/render_<frame>_<cam>.log, log/jobs.tsv), --backend none, bad settings.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 2 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 180
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames in manifest.tsv"
cp "$out/Cam0.pov" "$out/Cam1.pov"
R=("$BIN/povstream" render "$out")
png_size() { python3 -c 'import struct, sys; d = open(sys.argv[1], "rb").read(24); print("%dx%d" % struct.unpack(">II", d[16:24]))' "$1"; }
# order: the (frame, camera) of jobs.tsv's lines, in the order the attempts ended.
order() { grep -v '^#' "$out/log/jobs.tsv" | cut -f1,2 | tr '\t\n' ': ' | sed 's/ $//'; }

# 1. --backend none lists the renders in queue order and renders nothing.
"${R[@]}" --backend none --frames 4..5 > "$WORK/none.txt" 2> "$WORK/none.err" || fail "--backend none failed"
[[ "$(tr '\n' ' ' < "$WORK/none.txt")" == "png/Cam0_4.png png/Cam1_4.png png/Cam0_5.png png/Cam1_5.png " ]] ||
  fail "in-order listing: $(cat "$WORK/none.txt")"
"${R[@]}" --backend none --order newest-first > "$WORK/none.txt" 2> /dev/null || fail "--backend none failed"
[[ "$(head -3 "$WORK/none.txt" | tr '\n' ' ')" == "png/Cam0_5.png png/Cam1_5.png png/Cam0_4.png " ]] ||
  fail "newest-first listing: $(cat "$WORK/none.txt")"
grep -q "^--backend none: 4 render(s) not done$" "$WORK/none.err" || fail "no count: $(cat "$WORK/none.err")"
[[ -z "$(ls "$out/png")" && ! -e "$out/log/jobs.tsv" ]] || fail "--backend none rendered something"

# 2. One worker renders in queue order; camera 1 at its own size, quality and without photons.
"${R[@]}" --frames 4..5 --size 80x60 --cam-settings 1:size=40x30,quality=2,photons=off > "$WORK/r1.log" 2>&1 ||
  { cat "$WORK/r1.log"; fail "render failed"; }
[[ "$(order)" == "4:0 4:1 5:0 5:1" ]] || fail "in-order: $(order)"
[[ $(png_size "$out/png/Cam0_4.png") == 80x60 && $(png_size "$out/png/Cam1_4.png") == 40x30 ]] ||
  fail "sizes: $(png_size "$out/png/Cam0_4.png") $(png_size "$out/png/Cam1_4.png")"
grep -q "+W40 +H30 +Q2 .*Declare=povstream_photons=0" "$out/log/render_4_1.log" || fail "camera 1's settings: $(head -1 "$out/log/render_4_1.log")"
grep -q "+W80 +H60 +Q9 .*Declare=povstream_photons=1" "$out/log/render_4_0.log" || fail "the queue's settings: $(head -1 "$out/log/render_4_0.log")"
while IFS=$'\t' read -r f c a b id state ex secs png log err; do
  [[ "$a $b $id $state $ex $png $log $err" == "1 local - COMPLETED 0 png/Cam${c}_$f.png log/render_${f}_$c.log -" ]] ||
    fail "jobs.tsv line: $f $c $a $b $id $state $ex $png $log $err"
done < <(grep -v '^#' "$out/log/jobs.tsv")
rm "$out/log/jobs.tsv"

# 2b. --legend off and --stamp off reach the scene: the same frame again without its overlay.
cp "$out/png/Cam0_4.png" "$WORK/with-overlay.png"
"${R[@]}" --frames 4..4 --size 80x60 --legend off --stamp off --force > "$WORK/r1b.log" 2>&1 ||
  { cat "$WORK/r1b.log"; fail "render --legend off --stamp off failed"; }
grep -q "Declare=povstream_legends=0 Declare=povstream_stamp=0" "$out/log/render_4_0.log" ||
  fail "--legend off --stamp off: $(head -1 "$out/log/render_4_0.log")"
cmp -s "$WORK/with-overlay.png" "$out/png/Cam0_4.png" && fail "the picture is the same without its legend and stamp"
rm "$out/log/jobs.tsv"

# 2c. --area-lights reaches the scene, and camera 1's own count over it: the point lights become area lights.
cp "$out/png/Cam0_4.png" "$WORK/point-lights.png"
"${R[@]}" --frames 4..4 --size 80x60 --legend off --stamp off --area-lights 3 --cam-settings 1:area_lights=0 \
  --force > "$WORK/r1c.log" 2>&1 || { cat "$WORK/r1c.log"; fail "render --area-lights 3 failed"; }
grep -q "Declare=povstream_area_lights=3" "$out/log/render_4_0.log" || fail "--area-lights 3: $(head -1 "$out/log/render_4_0.log")"
grep -q "area_lights" "$out/log/render_4_1.log" && fail "camera 1's area_lights=0: $(head -1 "$out/log/render_4_1.log")"
cmp -s "$WORK/point-lights.png" "$out/png/Cam0_4.png" && fail "the picture is the same with area lights"
rm "$out/log/jobs.tsv"
"${R[@]}" --frames 4..5 --size 80x60 --order newest-first --force > "$WORK/r2.log" 2>&1 || { cat "$WORK/r2.log"; fail "render failed"; }
[[ "$(order)" == "5:0 5:1 4:0 4:1" ]] || fail "newest-first: $(order)"

# 3. photons on/off reaches the scene: this camera refuses to render with photons on.
{
  echo '#if (povstream_photons) #error "photons are on" #end'
  cat "$out/Cam0.pov"
} > "$out/Cam2.pov"
"${R[@]}" --frames 5 --camera 2 --size 40x30 --photons off --retries 0 > "$WORK/r3.log" 2>&1 || { cat "$WORK/r3.log"; fail "photons off failed"; }
rc=0
"${R[@]}" --frames 5 --camera 2 --size 40x30 --force --retries 0 > "$WORK/r4.log" 2>&1 || rc=$?
[[ $rc == 1 ]] && grep -q 'Parse halted by #error directive' "$WORK/r4.log" || { cat "$WORK/r4.log"; fail "photons on: exit $rc"; }
rm "$out/Cam2.pov"

# 4. A scene that does not parse: 1 + 2 attempts, each with POV-Ray's exit status, then reported.
echo 'sphere { <0, 0, 0>, 1 pigment { color NoSuchColour } }' >> "$out/Cam1.pov"
rm "$out/log/jobs.tsv" "$out/png/Cam1_5.png"
rc=0
"${R[@]}" --frames 5 --camera 1 --size 40x30 --retries 2 > "$WORK/r5.log" 2>&1 || rc=$?
cat "$WORK/r5.log"
[[ $rc == 1 ]] || fail "a failing render: exit $rc"
grep -q "png/Cam1_5.png: attempt 1 of 3 failed, queued again: povray failed (exit 1): File 'Cam1.pov' line [0-9]*: Parse Error" "$WORK/r5.log" ||
  fail "attempt 1 not reported"
grep -q "png/Cam1_5.png: attempt 2 of 3 failed" "$WORK/r5.log" || fail "attempt 2 not reported"
grep -q "error: png/Cam1_5.png: povray failed (exit 1): File 'Cam1.pov' line [0-9]*: Parse Error" "$WORK/r5.log" || fail "the failure was not reported"
[[ "$(grep -v '^#' "$out/log/jobs.tsv" | cut -f3,6,7 | tr '\t\n' ', ')" == "1,FAILED,1 2,FAILED,1 3,FAILED,1 " ]] ||
  fail "jobs.tsv: $(cat "$out/log/jobs.tsv")"
[[ $(grep -c '^# attempt [123] of 3, local: povray +ICam1.pov' "$out/log/render_5_1.log") == 3 ]] || fail "log: $(grep '^#' "$out/log/render_5_1.log")"
[[ ! -e "$out/png/Cam1_5.png" ]] || fail "a failed render left a picture"

# 5. Bad settings are usage errors naming the option and the cause.
expect_usage() {
  local want="$1" rc=0
  shift
  "${R[@]}" "$@" > "$WORK/bad.log" 2>&1 || rc=$?
  [[ $rc == 2 ]] && grep -q -- "$want" "$WORK/bad.log" || { cat "$WORK/bad.log"; fail "$* -> exit $rc, expected 2 and '$want'"; }
}
expect_usage "camera 7, but" --cam-settings 7:size=10x10
expect_usage "size 'axb' is not WIDTHxHEIGHT" --cam-settings 1:size=axb
expect_usage "unknown key 'bogus'" --cam-settings 1:bogus=1
expect_usage "no camera number" --cam-settings size=10x10
expect_usage "camera 1 is given twice" --cam-settings 1:quality=1 --cam-settings 1:quality=2
expect_usage "retries" --retries 11
expect_usage "area_lights must be 0 (point lights) or 2..64 samples per side, got 65" --cam-settings 1:area_lights=65
expect_usage "area_lights 'two' is not a whole number" --cam-settings 1:area_lights=two
echo "PASS"
