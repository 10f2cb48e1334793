#!/usr/bin/env bash
# `povstream render --backend slurm` against a real single-node Slurm cluster (munged, slurmctld, slurmd):
# the pictures come from sbatch jobs running POV-Ray and show the scene; every attempt has its line in
# log/jobs.tsv and its output in the job's log; a render that fails is retried (bounded) and reported with
# POV-Ray's error lines; a job killed in the batch system (scancel) is submitted again and succeeds;
# an interrupted render cancels its jobs.
source "$(dirname "$0")/lib.sh"
out="$WORK/out"
make_frames "$out"
R=("$BIN/povstream" render "$out" --backend slurm --poll 0.2 --size 160x120)

# 1. Two frames through sbatch; the pictures show the velocity slice.
"${R[@]}" --frames 4..5 --workers 2 > "$WORK/r1.log" 2>&1 || { cat "$WORK/r1.log"; fail "slurm render failed"; }
for f in 4 5; do
  png="$out/png/Cam0_$f.png"
  [[ -f "$png" ]] || fail "no $png"
  ffmpeg -loglevel error -y -i "$png" -f image2 -vcodec ppm "$WORK/f$f.ppm"
  python3 "$HERE/../e2e/image_check.py" "$WORK/f$f.ppm" velocity-slice || fail "Cam0_$f.png does not show the slice"
  line=$(jobs_tsv "$out" $f 0 1)
  [[ -n "$line" ]] || fail "no jobs.tsv line for frame $f: $(cat "$out/log/jobs.tsv")"
  [[ $(tsv_field 4 <<< "$line") == slurm && $(tsv_field 6 <<< "$line") == COMPLETED && $(tsv_field 7 <<< "$line") == 0 ]] ||
    fail "frame $f: $line"
  id=$(tsv_field 5 <<< "$line")
  # The batch system ran it: slurmctld knows the job by the name povstream gave it.
  scontrol -o show job "$id" | grep -q "JobName=povstream-$f-0 .*JobState=COMPLETED" ||
    fail "slurm does not know job $id as povstream-$f-0: $(scontrol -o show job "$id" 2>&1)"
  grep -q "^# attempt 1 of 2, slurm job $id: povray +ICam0.pov" "$out/log/render_${f}_0.log" ||
    fail "log/render_${f}_0.log lacks the attempt: $(cat "$out/log/render_${f}_0.log")"
done
[[ -z "$(ls -a "$out/png" | grep tmp || true)" ]] || fail "temporaries left in png/: $(ls -a "$out/png")"
[[ ! -e "$out/png/Cam0_3.png" ]] || fail "frame 3 was not asked for"

# 2. A camera whose scene does not parse: two attempts (one retry), both FAILED with POV-Ray's exit status,
# reported with POV-Ray's error line; exit 1.
{
  cat "$out/Cam0.pov"
  echo 'sphere { <0, 0, 0>, 1 pigment { color NoSuchColour } }'
} > "$out/Cam1.pov"
rc=0
"${R[@]}" --frames 5 --camera 1 --retries 1 > "$WORK/r2.log" 2>&1 || rc=$?
cat "$WORK/r2.log"
[[ $rc == 1 ]] || fail "a failing render: exit $rc, expected 1"
grep -q "png/Cam1_5.png: attempt 1 of 2 failed, queued again: slurm job [0-9]* FAILED (exit [1-9][0-9]*): File .Cam1.pov. line [0-9]*: Parse Error" "$WORK/r2.log" ||
  fail "the retry was not reported with POV-Ray's error"
grep -q "error: png/Cam1_5.png: slurm job [0-9]* FAILED (exit [1-9][0-9]*): .*Parse Error" "$WORK/r2.log" ||
  fail "the failure was not reported with POV-Ray's error lines"
for a in 1 2; do
  line=$(jobs_tsv "$out" 5 1 $a)
  [[ $(tsv_field 6 <<< "$line") == FAILED && $(tsv_field 7 <<< "$line") != 0 ]] || fail "attempt $a: '$line'"
done
[[ -z "$(jobs_tsv "$out" 5 1 3)" ]] || fail "more attempts than --retries allows"
[[ $(grep -c '^# attempt' "$out/log/render_5_1.log") == 2 ]] || fail "the log does not hold both attempts"
[[ $(grep -c "Parse Error" "$out/log/render_5_1.log") -ge 2 ]] || fail "POV-Ray's output is not in the job's log"
[[ ! -e "$out/png/Cam1_5.png" ]] || fail "a failed render left a picture"
rm "$out/Cam1.pov"

# 3. A job cancelled in the batch system is submitted again. The node is drained first so that the job
# is surely still pending when it is cancelled; once resumed the second attempt renders the picture.
scontrol update nodename=localhost state=drain reason=povstream-test
"${R[@]}" --frames 3 > "$WORK/r3.log" 2>&1 &
pid=$!
pending() { squeue -h -n povstream-3-0 -t PENDING -o %i | grep -q .; }
wait_for 120 "the render job was not queued" pending
first=$(squeue -h -n povstream-3-0 -o %i)
scancel "$first"
retried() { [[ -n "$(jobs_tsv "$out" 3 0 2)" ]] || squeue -h -n povstream-3-0 -o %i | grep -qv "^$first\$"; }
wait_for 120 "the cancelled job was not submitted again" retried
scontrol update nodename=localhost state=resume
rc=0
wait "$pid" || rc=$?
cat "$WORK/r3.log"
[[ $rc == 0 ]] || fail "render after a cancelled job: exit $rc"
[[ $(jobs_tsv "$out" 3 0 1 | tsv_field 6) == CANCELLED ]] || fail "attempt 1: $(jobs_tsv "$out" 3 0 1)"
line=$(jobs_tsv "$out" 3 0 2)
[[ $(tsv_field 6 <<< "$line") == COMPLETED && $(tsv_field 5 <<< "$line") != "$first" ]] || fail "attempt 2: $line"
[[ -f "$out/png/Cam0_3.png" ]] || fail "no picture after the retry"

# 4. SIGINT while a job waits in the batch system: scancel, exit 130, nothing left in the queue or png/.
scontrol update nodename=localhost state=drain reason=povstream-test
"${R[@]}" --frames 2 > "$WORK/r4.log" 2>&1 &
pid=$!
pending() { squeue -h -n povstream-2-0 -t PENDING -o %i | grep -q .; }
wait_for 120 "the render job was not queued" pending
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
cat "$WORK/r4.log"
[[ $rc == 130 ]] || fail "interrupted slurm render: exit $rc, expected 130"
[[ -z "$(squeue -h -n povstream-2-0 -o %i)" ]] || fail "the job outlived the interrupted render: $(squeue -n povstream-2-0)"
[[ $(jobs_tsv "$out" 2 0 1 | tsv_field 6) == CANCELLED && -z "$(jobs_tsv "$out" 2 0 2)" ]] ||
  fail "a stopped render is not retried: $(jobs_tsv "$out" 2 0 1)"
grep -q "stopped: 0 rendered, 0 failed, 1 not rendered" "$WORK/r4.log" || fail "no account of what was not rendered"
scontrol update nodename=localhost state=resume
[[ ! -e "$out/png/Cam0_2.png" && -z "$(ls -a "$out/png" | grep tmp || true)" ]] || fail "png/ after the stop: $(ls -a "$out/png")"
echo "PASS"
