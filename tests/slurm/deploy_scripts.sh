#!/usr/bin/env bash
# deploy/slurm and deploy/systemd, run for real against a single-node Slurm cluster:
# 1. server.sbatch (a job) writes its endpoint to a file; solver.sbatch (a job started after it) reads
#    it and runs lbm-mini under mpiexec; the server renders every frame through sbatch (--render slurm).
# 2. render.sbatch as a job array renders the directory again at another size.
# 3. The systemd unit's ExecStart, with the example environment's variables, serves a run and stops
#    cleanly on its KillSignal.
source "$(dirname "$0")/lib.sh"
DEPLOY="$HERE/../../deploy"
out="$WORK/out"
endpoint_file="$WORK/endpoint"
cat > "$WORK/server.conf" << CONF
OUT=$out
ENDPOINT_FILE=$endpoint_file
POVSTREAM=$BIN/povstream
BIND_HOST=127.0.0.1
ADVERTISE_HOST=127.0.0.1
RENDER=slurm
SERVE_ARGS="--exit-after-run --size 96x72 --poll 0.2 --workers 2 --order newest-first"
CONF
cat > "$WORK/solver.conf" << CONF
ENDPOINT_FILE=$endpoint_file
SOLVER=$BIN/lbm-mini
SOLVER_ARGS=$CASES/canal-small.prm
RANKS=2
MPIEXEC_ARGS=--oversubscribe
WAIT=300
CONF
# The server and the solver take one CPU each of the node's two; the render jobs run when one is free.
sub() { sbatch --parsable --chdir="$WORK" "$@"; }
server_job=$(sub --cpus-per-task=1 --output="$WORK/server-job.log" \
  --export=ALL,POVSTREAM_CONFIG="$WORK/server.conf" "$DEPLOY/slurm/server.sbatch")
echo "SERVER_JOB=$server_job" >> "$WORK/solver.conf"
solver_job=$(sub --ntasks=1 --dependency=after:"$server_job" --output="$WORK/solver-job.log" \
  --export=ALL,POVSTREAM_CONFIG="$WORK/solver.conf" "$DEPLOY/slurm/solver.sbatch")
gone() { [[ -z "$(squeue -h -j "$1" -o %T 2> /dev/null)" ]]; }
wait_for 480 "the solver job did not end" gone "$solver_job"
wait_for 480 "the server job did not end" gone "$server_job"
cat "$WORK/server-job.log" "$WORK/solver-job.log"
for j in "$server_job" "$solver_job"; do
  scontrol -o show job "$j" | grep -q "JobState=COMPLETED .*ExitCode=0:0" || fail "job $j: $(scontrol -o show job "$j")"
done
ep=$(sed -n 's/^povstream-server: \(tcp:[^ ]*\) written to .*/\1/p' "$WORK/server-job.log")
[[ "$ep" =~ ^tcp://127\.0\.0\.1:[0-9]+$ ]] || fail "the server job did not write its endpoint"
grep -q "povstream-solver: sending to $ep" "$WORK/solver-job.log" || fail "the solver did not read $ep"
[[ ! -e "$endpoint_file" ]] || fail "the endpoint file outlived the server"
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames in manifest.tsv"
for f in 0 1 2 3 4 5; do
  [[ -f "$out/png/Cam0_$f.png" && $(png_size "$out/png/Cam0_$f.png") == 96x72 ]] || fail "no 96x72 Cam0_$f.png"
  line=$(jobs_tsv "$out" $f 0 1)
  [[ $(tsv_field 4 <<< "$line") == slurm && $(tsv_field 6 <<< "$line") == COMPLETED ]] || fail "frame $f: $line"
done
ffmpeg -loglevel error -y -i "$out/png/Cam0_5.png" -f image2 -vcodec ppm "$WORK/f5.ppm"
python3 "$HERE/../e2e/image_check.py" "$WORK/f5.ppm" velocity-slice || fail "Cam0_5.png does not show the slice"

# 2. A job array of two tasks, three frames each, renders them all again at 64x48.
cat > "$WORK/render.conf" << CONF
OUT=$out
POVSTREAM=$BIN/povstream
FRAMES_PER_TASK=3
RENDER_ARGS="--force --size 64x48"
CONF
array=$(sub --array=0-1 --output="$WORK/render-%a.log" --export=ALL,POVSTREAM_CONFIG="$WORK/render.conf" \
  "$DEPLOY/slurm/render.sbatch")
wait_for 300 "the render array did not end" gone "$array"
cat "$WORK"/render-*.log
for t in 0 1; do
  scontrol -o show job "${array}_$t" | grep -q "JobState=COMPLETED" || fail "array task $t: $(scontrol -o show job "${array}_$t")"
done
for f in 0 1 2 3 4 5; do
  [[ $(png_size "$out/png/Cam0_$f.png") == 64x48 ]] || fail "Cam0_$f.png not rendered again by the array"
done

# 3. The systemd unit: its ExecStart with the example environment's variables (this test's values).
unit="$DEPLOY/systemd/povstream.service"
grep -q '^KillSignal=SIGINT$' "$unit" || fail "the unit must stop the server with one SIGINT"
env_file="$WORK/povstream.env"
sed -e "s|^POVSTREAM_LISTEN=.*|POVSTREAM_LISTEN=$(free_endpoint)|" -e "s|^POVSTREAM_OUT=.*|POVSTREAM_OUT=$WORK/standing|" \
  -e 's|^POVSTREAM_ARGS=.*|POVSTREAM_ARGS=--workers 2 --size 64x48 --order newest-first --retries 2|' \
  "$DEPLOY/systemd/povstream.env.example" > "$env_file"
# systemd's expansion: ${VAR} is one word, $VAR splits at spaces.
exec_start=$(sed -n 's/^ExecStart=//p' "$unit")
while IFS= read -r line; do
  [[ "$line" =~ ^([A-Z_]+)=(.*)$ ]] && export "${BASH_REMATCH[1]}=${BASH_REMATCH[2]}"
done < "$env_file"
read -r -a words <<< "$exec_start"
cmd=()
for w in "${words[@]}"; do
  case "$w" in
    /usr/local/bin/povstream) cmd+=("$BIN/povstream") ;;
    '${'*'}') v=${w:2:-1}; cmd+=("${!v}") ;;
    '$'*) v=${w:1}; read -r -a split <<< "${!v}"; cmd+=("${split[@]}") ;;
    *) cmd+=("$w") ;;
  esac
done
echo "unit runs: ${cmd[*]}"
"${cmd[@]}" > "$WORK/standing.log" 2>&1 &
unit_pid=$!
SERVERS+=("$unit_pid")
listening() { grep -q "listening on" "$WORK/standing.log"; }
wait_for 60 "the unit's server did not listen" listening
run_solver 2 "$POVSTREAM_LISTEN" "$CASES/canal-small.prm" > "$WORK/solver2.log" 2>&1 || { cat "$WORK/solver2.log"; fail "solver failed"; }
all_rendered() { [[ $(ls "$WORK/standing/png" | grep -c '^Cam0_[0-5]\.png$') == 6 ]]; }
wait_for 300 "the unit's server did not render the 6 frames" all_rendered
kill -INT "$unit_pid"
rc=0
wait "$unit_pid" || rc=$?
cat "$WORK/standing.log"
[[ $rc == 0 ]] || fail "the unit's KillSignal did not stop the server cleanly: exit $rc"
grep -q "stopped: .* 6 frames written" "$WORK/standing.log" || fail "no summary after the stop"
echo "PASS"
