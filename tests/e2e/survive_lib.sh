# Helpers for the tests of a solver that outlives its server (server_restart.sh, server_replaced.sh,
# server_stalled.sh): lbm-mini on 2 ranks with cases/restart.prm, paused and resumed with SIGSTOP/SIGCONT
# so that the server's fault falls mid-run whatever the machine's speed.

CASE="$WORK/restart.prm"
cp "$HERE/cases/restart.prm" "$CASE"

# ranks_of PID: the lbm-mini processes below PID (the background job that runs mpiexec).
ranks_of() {
  local p kids=() all=()
  kids=("$1")
  while ((${#kids[@]})); do
    local next=()
    for p in "${kids[@]}"; do
      for c in $(pgrep -P "$p" || true); do
        next+=("$c")
        [[ "$(cat "/proc/$c/comm" 2> /dev/null)" == lbm-mini ]] && all+=("$c")
      done
    done
    kids=("${next[@]:-}")
    [[ -z "${kids[0]}" ]] && kids=()
  done
  echo "${all[@]:-}"
}

# start_solver ENDPOINT LOG [args]: lbm-mini in the background; sets SOLVER (the job) and RANKS (its ranks).
start_solver() {
  local ep="$1" log="$2"
  shift 2
  run_solver 2 "$ep" "$CASE" "$@" > "$log" 2>&1 &
  SOLVER=$!
  RANKS=""
  for ((i = 0; i < 1200; ++i)); do  # 120 s: only a solver that never starts fails here
    RANKS=$(ranks_of "$SOLVER")
    [[ $(wc -w <<< "$RANKS") == 2 ]] && return 0
    kill -0 "$SOLVER" 2> /dev/null || break
    sleep 0.1
  done
  cat "$log"
  fail "the solver's 2 ranks did not start"
}

# frames_at DIR: the frame numbers in DIR's manifest, one per line.
frames_at() { grep -v '^#' "$1/manifest.tsv" 2> /dev/null | cut -f1 || true; }

at_least_frames() { (($(frames_at "$1" | wc -l) >= $2)); }

# The solver must still be running when the fault comes, or the test proves nothing.
pause_solver() {
  kill -STOP $RANKS 2> /dev/null || fail "the solver finished before the fault: nothing was tested"
  for p in $RANKS; do alive "$p" || fail "the solver finished before the fault: nothing was tested"; done
}
resume_solver() { kill -CONT $RANKS 2> /dev/null || true; }

# check_counts LOG [FRAMES]: every rank closed, and frames sent + dropped = produced (FRAMES, 60) on each.
check_counts() {
  local log="$1" frames="${2:-60}" r line produced sent dropped
  for r in 0 1; do
    line=$(grep -E "adaptor rank $r\] (warning: )?(closed|the server at .* never answered):" "$log" | tail -1) ||
      fail "rank $r did not report its counts at close"
    read -r produced sent dropped < <(echo "$line" |
      sed -E 's/.* ([0-9]+) frames produced, ([0-9]+) sent, .* ([0-9]+) dropped.*/\1 \2 \3/')
    [[ $produced == "$frames" ]] || fail "rank $r produced $produced frames, expected $frames"
    [[ $((sent + dropped)) == "$produced" ]] || fail "rank $r: $sent sent + $dropped dropped != $produced"
  done
}

# first_complete_after_resync LOG: the frame before which the last rank said Hello again.
resync_frame() {
  local n
  n=$(grep -oE "said Hello again.* before frame [0-9]+" "$1" | grep -oE "[0-9]+$" | sort -n | tail -1)
  [[ -n "$n" ]] || fail "no rank said Hello again"
  echo "$n"
}

# same_frames REF OUT FIRST LAST: frames FIRST..LAST are in OUT's manifest, each marked complete where
# the manifest says so, and their df3 volumes and CellField and object positions are the reference's bytes.
same_frames() {
  python3 - "$@" << 'PY'
import os, re, sys
ref, out, first, last = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rows = {}
for line in open(os.path.join(out, "manifest.tsv")):
    if line.startswith("#") or not line.strip():
        continue
    cols = line.rstrip("\n").split("\t")
    rows[int(cols[0])] = cols
missing = [f for f in range(first, last + 1) if f not in rows]
assert not missing, f"frames {missing} are not in {out}/manifest.tsv"
for f in range(first, last + 1):
    cols = rows[f]
    # A manifest with a status column (frame, step, ranks, status, ...) says complete or incomplete.
    if len(cols) > 4 and cols[3] in ("complete", "incomplete"):
        assert cols[3] == "complete", f"frame {f} is {cols[3]}"
    for name in (f"dat/DensField0_{f}.df3", f"dat/CellField0_{f}.inc"):
        a = open(os.path.join(ref, name), "rb").read()
        b = open(os.path.join(out, name), "rb").read()
        assert a == b, f"{name} differs from the undisturbed run's"
    pos = lambda d: re.findall(r"#declare object1_position = <[^>]*>", open(os.path.join(d, f"dat/Objects_{f}.inc")).read())
    assert pos(ref) == pos(out) and len(pos(out)) == 1, f"frame {f}: the sphere is at {pos(out)}, not {pos(ref)}"
print(f"frames {first}..{last}: complete, df3 volumes, CellField masks and the sphere as in the undisturbed run")
PY
}

# reference ENDPOINT DIR: the undisturbed run (lbm-mini is deterministic: the same frames, byte for byte).
reference() {
  start_server "$1" "$2"
  run_solver 2 "$1" "$CASE" > "$2.solver.log" 2>&1 || { cat "$2.solver.log"; fail "the reference run failed"; }
  wait_server "$SERVER_PID" 120
  [[ $(frames_at "$2" | wc -l) == 60 ]] || fail "the reference run wrote $(frames_at "$2" | wc -l) frames, not 60"
}

# replace_server restart|replace mid|end: the server goes away mid-run and another takes its endpoint.
#   restart: it is killed (SIGKILL) and started again on the same --out (the run resumes in its directory);
#   replace: it stops (SIGINT) and a second server with an --out of its own binds the endpoint.
#   mid: the solver is paced more slowly, so frames are still to come when it runs again: each rank says
#        Hello again before one of them, and every frame from the later rank's Hello on is the reference's.
#   end: the solver runs on with no server until it has sent its last frame, and only then does the new
#        server come: each rank says Hello again while closing, and the new server closes the run by itself.
# The solver is paused (SIGSTOP) while the server goes, so the fault falls mid-run whatever the machine's
# speed. Needs the reference run in $WORK/ref.
replace_server() {
  local how="$1" order="$2" ep out out2 log first before again pace=()
  ep=$(free_endpoint)
  out="$WORK/$how-$order"
  log="$WORK/$how-$order.solver.log"
  [[ $how == restart ]] && out2="$out" || out2="$out.second"
  # Paced so that the solver is still running at the fault on any machine; mid more slowly, so that frames
  # are still to come when it runs again.
  [[ $order == mid ]] && pace=(--step-time 0.005) || pace=(--step-time 0.002)
  start_server "$ep" "$out" --max-pending 100
  first=$SERVER_PID
  start_solver "$ep" "$log" "${pace[@]}"
  wait_for 120 "frames at the first server" at_least_frames "$out" 3
  pause_solver
  if [[ $how == restart ]]; then kill -9 "$first"; else kill -INT "$first"; fi
  wait "$first" 2> /dev/null || true
  before=$(frames_at "$out" | sort -n | tail -1)
  if [[ $order == mid ]]; then
    start_server "$ep" "$out2" --max-pending 100
    resume_solver
  else
    resume_solver
    # Rank 0 prints the objects' count after every rank's last frame (a collective sum), then closes.
    wait_for 120 "the solver's last frame" grep -q "object states put" "$log"
    start_server "$ep" "$out2" --max-pending 100
  fi
  wait "$SOLVER" || { cat "$log"; fail "$how $order: solver failed"; }
  # The new server closes the run by itself (--exit-after-run): it heard every rank's Hello and Bye.
  wait_server "$SERVER_PID" 120
  cat "$log"
  [[ $how == replace ]] && cat "$out.log"
  cat "$out2.log"
  check_counts "$log"
  for r in 0 1; do
    grep -q "adaptor rank $r\] said Hello again" "$log" || fail "$how $order: rank $r did not say Hello again"
    grep -qE "adaptor rank $r\] .*closed: .*said Hello again [0-9]+ time\(s\), 2 server instance\(s\)" "$log" ||
      fail "$how $order: rank $r did not count its Hellos said again and two server instances"
    grep -q "rank $r closed: 60 frames produced" "$out2.log" || fail "$how $order: the new server did not hear rank $r's Bye"
  done
  grep -q "adaptor rank 0\] said Hello again and sent the Config" "$log" ||
    fail "$how $order: rank 0 did not send its Config again"
  [[ $how == replace ]] && { grep -q "stopped" "$out.log" || fail "the first server did not stop on SIGINT"; }
  again=$(resync_frame "$log")
  echo "$how $order: the first server wrote frames up to $before; the ranks said Hello again before frame $again (the later rank)"
  if [[ $order == mid ]]; then
    grep -q "said Hello again.* while closing" "$log" && fail "$how mid: a rank said Hello again only while closing"
    ((again <= 59)) || fail "$how mid: no frame came after the Hello said again"
    same_frames "$WORK/ref" "$out2" "$again" 59
  else
    for r in 0 1; do
      grep -q "adaptor rank $r\] said Hello again.* while closing" "$log" ||
        fail "$how end: rank $r did not say Hello again while closing"
    done
  fi
}
