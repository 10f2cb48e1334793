#!/usr/bin/env bash
# deploy/slurm/server.sbatch as one MPI job of K = 2 server processes (sbatch --ntasks=2) on the local
# single-node cluster: the solver job (4 ranks) reads process 0's endpoint, each server process ingests its
# share of the ranks, and the frames written are the same bytes as those of one server process.
source "$(dirname "$0")/lib.sh"
DEPLOY="$HERE/../../deploy"
gone() { [[ -z "$(squeue -h -j "$1" -o %T 2> /dev/null)" ]]; }
sub() { sbatch --parsable --chdir="$WORK" "$@"; }
run_pair() {  # run_pair NAME NTASKS: the server job and a solver job after it; their logs in $WORK/NAME-*
  local name="$1" ntasks="$2" out="$WORK/$1" endpoint_file="$WORK/$1.endpoint"
  cat > "$WORK/$name-server.conf" << CONF
OUT=$out
ENDPOINT_FILE=$endpoint_file
POVSTREAM=$BIN/povstream
BIND_HOST=127.0.0.1
ADVERTISE_HOST=127.0.0.1
RENDER=none
MPIEXEC_ARGS=--oversubscribe
SERVE_ARGS="--exit-after-run"
CONF
  cat > "$WORK/$name-solver.conf" << CONF
ENDPOINT_FILE=$endpoint_file
SOLVER=$BIN/lbm-mini
SOLVER_ARGS=$CASES/canal-small.prm
RANKS=4
MPIEXEC_ARGS=--oversubscribe
WAIT=300
CONF
  # --overcommit: the K server processes share one CPU of the node's two, the solver takes the other.
  local server_job solver_job
  server_job=$(sub --ntasks="$ntasks" --cpus-per-task=1 --overcommit --output="$WORK/$name-server-job.log" \
    --export=ALL,POVSTREAM_CONFIG="$WORK/$name-server.conf",OMPI_ALLOW_RUN_AS_ROOT=1,OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    "$DEPLOY/slurm/server.sbatch")
  echo "SERVER_JOB=$server_job" >> "$WORK/$name-solver.conf"
  solver_job=$(sub --ntasks=1 --overcommit --dependency=after:"$server_job" --output="$WORK/$name-solver-job.log" \
    --export=ALL,POVSTREAM_CONFIG="$WORK/$name-solver.conf" "$DEPLOY/slurm/solver.sbatch")
  wait_for 480 "$name: the solver job did not end" gone "$solver_job"
  wait_for 480 "$name: the server job did not end" gone "$server_job"
  cat "$WORK/$name-server-job.log" "$WORK/$name-solver-job.log"
  for j in "$server_job" "$solver_job"; do
    scontrol -o show job "$j" | grep -q "JobState=COMPLETED .*ExitCode=0:0" || fail "$name: job $j: $(scontrol -o show job "$j")"
  done
  [[ $(frames_in_manifest "$out") == 6 ]] || fail "$name: expected 6 frames in manifest.tsv"
}
run_pair one 1
run_pair two 2
grep -q "server process 1 of 2: tcp://127.0.0.1:" "$WORK/two-server-job.log" ||
  fail "the --ntasks=2 server job did not run two server processes"
n=0
for f in "$WORK"/one/dat/*.df3; do
  cmp "$f" "$WORK/two/dat/$(basename "$f")" || fail "$(basename "$f") differs between 1 and 2 server processes"
  n=$((n + 1))
done
[[ $n -gt 0 ]] || fail "no df3 files"
echo "PASS: $n df3 files identical for 1 and 2 server processes under Slurm"
