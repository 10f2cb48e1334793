#!/usr/bin/env bash
# Corners of a K-process server job (`mpiexec -n K povstream serve`):
# - one process cannot listen (process 0's port is taken; process 1's ipc path is a directory): it says why
#   and ends the whole job at once with exit code 1, instead of leaving the others waiting for it;
# - more server processes than solver ranks (K = 3, 2 ranks): a process whose share is empty has nothing
#   of any frame and holds none back; every frame is written complete, its df3 files byte for byte those
#   of one server process;
# - CURVE (serve --key/--allow on every process, the keys in the solver's povray block): the ranks that
#   process 0 sends to process 1 complete the same handshake there, and every frame is written complete,
#   the same bytes as a plaintext run with one server process.
source "$(dirname "$0")/lib.sh"
[[ -n "${KEEP:-}" ]] && trap - EXIT  # KEEP=1: the directory stays for a look
cp "$HERE/cases/Densities.dat" "$WORK/"
cp "$HERE/cases/canal-small.prm" "$WORK/canal.prm"

run_job() {  # run_job K RANKS OUT [serve args...]: a K-process job and the solver on RANKS ranks, to the end
  local k="$1" ranks="$2" out="$3" case="$WORK/canal.prm"
  shift 3
  [[ " $* " == *" --key "* ]] && case="$WORK/canal-curve.prm"
  mpiexec --oversubscribe -n "$k" "$BIN/povstream" serve --listen "tcp://127.0.0.1:*" --out "$out" \
    --exit-after-run "$@" > "$out.log" 2>&1 &
  local job=$!
  SERVERS+=("$job")
  local ep
  ep=$(listening_endpoint "$out.log")
  (cd "$WORK" && run_solver "$ranks" "$ep" "$case" --steps 300) > "$out.solver.log" 2>&1 ||
    { cat "$out.solver.log"; fail "$out: the solver failed"; }
  local rc=0
  wait "$job" || rc=$?
  [[ $rc == 0 ]] || { cat "$out.log"; fail "$out: the job exited with $rc"; }
}

all_complete() {  # all_complete OUT FRAMES
  /usr/bin/python3 - "$1/manifest.tsv" "$2" << 'PY'
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if not l.startswith("#")]
bad = [r[0] for r in rows if r[3] != "complete"]
assert not bad, "frames not complete: %s" % bad
assert len(rows) == int(sys.argv[2]), "%d frames, not %s" % (len(rows), sys.argv[2])
PY
}

same_df3() {  # same_df3 A B
  local files
  files=$(cd "$1" && find dat -name '*.df3' | sort)
  [[ -n "$files" ]] || fail "$1 has no df3 files"
  for f in $files; do cmp -s "$1/$f" "$2/$f" || fail "$f differs between $1 and $2"; done
  echo "$(wc -w <<< "$files") df3 files identical: $1 and $2"
}

cannot_listen() {  # cannot_listen ENDPOINT PROCESS WHY: a 2-process job that must end with exit code 1
  local rc=0
  timeout 120 mpiexec --oversubscribe -n 2 "$BIN/povstream" serve --listen "$1" --out "$WORK/never" \
    > "$WORK/cannot.log" 2>&1 || rc=$?
  [[ $rc == 1 ]] || { cat "$WORK/cannot.log"; fail "a job whose process $2 cannot listen exited with $rc, not 1"; }
  grep -qF "povstream serve: error: cannot listen on $3 (server process $2 of 2: the job ends)" "$WORK/cannot.log" ||
    { cat "$WORK/cannot.log"; fail "the job did not say that process $2 cannot listen"; }
  echo "process $2 cannot listen on $3: the job ended with exit code 1"
}
# A port held by a listener of the test's own (bound to port 0: no other process can have it).
python3 -c "
import socket, sys, time
s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen()
open(sys.argv[1] + '.tmp', 'w').write(str(s.getsockname()[1]))
import os; os.rename(sys.argv[1] + '.tmp', sys.argv[1]); time.sleep(300)" "$WORK/taken" &
holder=$!
SERVERS+=("$holder")
wait_for 30 "the test's listener did not start" test -s "$WORK/taken"
taken=$(cat "$WORK/taken")
cannot_listen "tcp://127.0.0.1:$taken" 0 "tcp://127.0.0.1:$taken: Address already in use"
kill "$holder"
mkdir -p "$WORK/ipc/sock.1"
cannot_listen "ipc://$WORK/ipc/sock" 1 "ipc://$WORK/ipc/sock.1: Address already in use"

frames=6  # canal-small: 300 steps, spacing 50
run_job 1 2 "$WORK/one"
all_complete "$WORK/one" $frames || fail "one server process"
run_job 3 2 "$WORK/k3"
all_complete "$WORK/k3" $frames || { cat "$WORK/k3.log"; fail "K = 3 with 2 ranks"; }
same_df3 "$WORK/one" "$WORK/k3"

keys="$WORK/keys"
"$BIN/povstream" keygen --out "$keys/server" > /dev/null
"$BIN/povstream" keygen --out "$keys/rank" > /dev/null
cat "$keys/rank.pub" > "$WORK/clients.allow"
cp "$keys/rank.key" "$WORK/rank.key"
server_pub=$(cut -c1-40 "$keys/server.pub")
# (awk, not sed: a Z85 key may hold '&', which sed's replacement would expand.)
awk -v key="$server_pub" '{ print } /^povray \{/ { print "  server_key \"" key "\";"; print "  client_key rank.key;" }' \
  "$WORK/canal.prm" > "$WORK/canal-curve.prm"
run_job 1 4 "$WORK/plain4"
run_job 2 4 "$WORK/curve" --key "$keys/server.key" --allow "$WORK/clients.allow"
[[ $(grep -c "CURVE: server key" "$WORK/curve.log") == 2 ]] ||
  { cat "$WORK/curve.log"; fail "not every server process says it uses CURVE"; }
grep -Eq "[1-9][0-9]* connections refused|not in the allow-list" "$WORK/curve.log" && { cat "$WORK/curve.log"; fail "a rank was refused"; }
all_complete "$WORK/curve" $frames || { cat "$WORK/curve.log"; fail "CURVE with K = 2"; }
same_df3 "$WORK/plain4" "$WORK/curve"
echo "PASS"
