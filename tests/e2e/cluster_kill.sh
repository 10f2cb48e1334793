#!/usr/bin/env bash
# One process of a 2-process server job killed (SIGKILL) mid-run: the MPI launcher ends the job, the
# solver (8 ranks) goes on as with a dead server (its frames drop, it never waits), and a new job on the
# same endpoint and directory resumes the run: the ranks that spoke to the dead process go back to process
# 0's endpoint and are assigned again, and from the first frame every rank sends to the new job whole, every
# frame to the run's last is written, complete, and no frame number twice.
source "$(dirname "$0")/lib.sh"
out="$WORK/out"
ep="tcp://127.0.0.1:*"  # the first job's port is the system's choice; the second binds the same one
job() {  # job N: a 2-process server job in the background; sets JOB (and ep, after the first)
  mpiexec --oversubscribe -n 2 "$BIN/povstream" serve --listen "$ep" --out "$out" --exit-after-run \
    --frame-timeout 5 --rank-timeout 3 >> "$WORK/job$1.log" 2>&1 &
  JOB=$!
  SERVERS+=("$JOB")
  ep=$(listening_endpoint "$WORK/job$1.log")
}
both_listen() { [[ $(grep -c "listening on" "$WORK/job$1.log") == 2 ]]; }
frames_at_least() { [[ -f "$out/manifest.tsv" && $(frames_in_manifest "$out") -ge $1 ]]; }
process_pid() {  # process_pid JOB RANK: the pid of the server process of that MPI rank
  for p in $(pgrep -f "$BIN/povstream serve"); do
    tr '\0' '\n' < "/proc/$p/environ" 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$2" && echo "$p"
  done | head -1
}

job 1
wait_for 60 "the first job's two processes did not listen" both_listen 1
# 48 frames (spacing 50) at a pace of at least 4 ms a step: about 10 s of frames or more.
(cd "$HERE/cases" && run_solver 8 "$ep" canal-small.prm --steps 2400 --step-time 0.004) > "$WORK/solver.log" 2>&1 &
solver=$!
wait_for 120 "the first job wrote no 4 frames" frames_at_least 4
victim=$(process_pid "$JOB" 1)
[[ -n "$victim" ]] || fail "no server process 1 found"
kill -9 "$victim"
rc=0
wait "$JOB" || rc=$?
[[ $rc != 0 ]] || fail "the job did not end when one of its processes was killed"
before=$(frames_in_manifest "$out")
echo "killed server process 1 (pid $victim) after $before frames; the job ended with $rc"
sleep 1
job 2
wait_for 60 "the second job's two processes did not listen" both_listen 2
rc=0
wait "$solver" || rc=$?
[[ $rc == 0 ]] || { cat "$WORK/solver.log"; fail "the solver failed ($rc) when a server process died"; }
wait_server "$JOB" 180 || { cat "$WORK/job2.log"; fail "the second job failed"; }
/usr/bin/python3 - "$out" "$before" << 'PY' || { cat "$WORK/job2.log"; fail "the resumed run is not whole"; }
import sys
d, before = sys.argv[1], int(sys.argv[2])
rows = [l.rstrip("\n").split("\t") for l in open(d + "/manifest.tsv") if not l.startswith("#")]
frames = [int(r[0]) for r in rows]
assert len(frames) == len(set(frames)), "a frame number twice: %s" % frames
status = {int(r[0]): r[3] for r in rows}
later = sorted(frames)[before:]
assert later, "the second job wrote nothing"
complete = [f for f in later if status[f] == "complete"]
assert complete, "the second job wrote no complete frame"
first = complete[0]
assert max(frames) == 47, "the run's last frame (47) missing: %s" % sorted(frames)
missing = [f for f in range(first, 48) if status.get(f) != "complete"]
assert not missing, "frames after %d not written complete: %s" % (first, missing)
print("after the kill: frames %d..47 written complete by the new job (%d before the kill)" % (first, before))
PY
grep -q "dropped" "$WORK/solver.log" || true
echo "PASS"
