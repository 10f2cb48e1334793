#!/usr/bin/env bash
# A 2-process server job whose process 0 cannot open the run's outputs (the run's `filename` names a
# directory below a regular file): no frame is
# written on any process, and the job neither hangs nor crashes: process 0 decides every frame not written,
# so process 1 never waits in a frame's collectives for a process 0 that has nothing to write. The solver
# (8 ranks) runs to its end as with a server that drops its frames, and the job ends with the run.
source "$(dirname "$0")/lib.sh"
out="$WORK/out"
mkdir -p "$out"
: > "$out/blocked"
cp "$HERE/cases/"* "$WORK/"
sed -i 's|^povray {|povray {\n  filename blocked/run;|' "$WORK/canal-small.prm"
grep -q "filename blocked/run;" "$WORK/canal-small.prm" || fail "the case's povray block was not found"
mpiexec --oversubscribe -n 2 "$BIN/povstream" serve --listen "tcp://127.0.0.1:*" --out "$out" --exit-after-run \
  > "$WORK/job.log" 2>&1 &
JOB=$!
SERVERS+=("$JOB")
ep=$(listening_endpoint "$WORK/job.log")
both_listen() { [[ $(grep -c "listening on" "$WORK/job.log") == 2 ]]; }
wait_for 60 "the job's two processes did not listen" both_listen
(cd "$WORK" && run_solver 8 "$ep" canal-small.prm --steps 400) > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "the solver failed"; }
job_ended() { ! kill -0 "$JOB" 2> /dev/null; }
wait_for 120 "the job still runs after the solver ended" job_ended
rc=0
wait "$JOB" || rc=$?
grep -q "its frames cannot be written: cannot create $out/blocked/run" "$WORK/job.log" ||
  { cat "$WORK/job.log"; fail "process 0 did not say why the run's frames are not written"; }
grep -qi "terminat\|abort\|segmentation" "$WORK/job.log" && { cat "$WORK/job.log"; fail "a server process crashed"; }
[[ ! -s "$out/manifest.tsv" ]] || [[ $(frames_in_manifest "$out") == 0 ]] ||
  fail "frames were written: $(frames_in_manifest "$out")"
[[ -z "$(find "$out" -name '*.df3' -print -quit)" ]] || fail "process 1 wrote df3 files: $(find "$out" -name '*.df3' | head -3)"
echo "the job ended (exit code $rc) after the solver; no frame written, none waited for"
echo "PASS"
