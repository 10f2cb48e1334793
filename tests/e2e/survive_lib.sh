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
