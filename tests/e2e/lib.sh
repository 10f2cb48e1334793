# Helpers for the end-to-end tests: real processes, real sockets on loopback, a private directory.
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1

BIN="${1:?usage: $0 BIN_DIR}"
HERE="$(cd "$(dirname "$0")" && pwd)"
WORK="$(mktemp -d /tmp/povstream-e2e.XXXXXX)"
SERVERS=()
cleanup() {
  for p in "${SERVERS[@]:-}"; do [[ -n "$p" ]] && kill "$p" 2> /dev/null || true; done
  # A failed test may leave povray behind (that is what some tests look for): not beyond the test.
  for p in $(pgrep -x povray || true); do
    [[ "$(readlink "/proc/$p/cwd" 2> /dev/null)" == "$WORK"/* ]] && kill -9 "$p" 2> /dev/null
  done
  rm -rf "$WORK"
}
trap cleanup EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

free_endpoint() {
  echo "tcp://127.0.0.1:$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
}

# listening_endpoint LOG: the endpoint a server bound with a port of `*` says it listens on (process 0's in
# a K-process job), once it says so. A port the system picks at bind time cannot be taken by another process
# (an MPI launcher's own listeners) between picking it and binding it, as free_endpoint's can.
listening_endpoint() {
  local log="$1" line
  for ((i = 0; i < 600; ++i)); do
    line=$(grep -v "server process [1-9]" "$log" 2> /dev/null | grep -o "listening on [^ ,]*" | head -1 || true)
    [[ -n "$line" ]] && { echo "${line#listening on }"; return 0; }
    sleep 0.1
  done
  cat "$log" >&2
  fail "no server said where it listens in $log"
}

# start_server ENDPOINT OUT [extra args...]: runs `povstream serve` in the background; sets SERVER_PID.
start_server() {
  local ep="$1" out="$2"
  shift 2
  "$BIN/povstream" serve --listen "$ep" --out "$out" --exit-after-run "$@" > "$out.log" 2>&1 &
  SERVER_PID=$!
  SERVERS+=("$SERVER_PID")
}

# wait_server PID SECONDS: the server must exit by itself (after the run's goodbyes) in time, with 0.
wait_server() {
  local pid="$1" limit="$2"
  for ((i = 0; i < limit * 10; ++i)); do
    if ! kill -0 "$pid" 2> /dev/null; then
      wait "$pid" || fail "server exited with $?"
      return 0
    fi
    sleep 0.1
  done
  fail "server still running after $limit s"
}

run_solver() {  # run_solver RANKS ENDPOINT CASE [args...]
  local ranks="$1" ep="$2" case="$3"
  shift 3
  POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n "$ranks" "$BIN/lbm-mini" "$case" "$@"
}

# run_demo_case OUT CASE [solver args...]: one of the demos' cases (solver-mini/cases/CASE) from lbm-mini
# on 4 ranks through a server of its own that writes OUT and exits after the run.
run_demo_case() {
  local out="$1" case="$2" ep
  shift 2
  ep=$(free_endpoint)
  start_server "$ep" "$out"
  run_solver 4 "$ep" "$HERE/../../solver-mini/cases/$case" "$@" > "$WORK/solver.log" 2>&1 ||
    { cat "$WORK/solver.log"; fail "solver failed on $case"; }
  wait_server "$SERVER_PID" 180
}

frames_in_manifest() { grep -vc '^#' "$1/manifest.tsv" || true; }

# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.1 s; fails after SECONDS. The bound
# only keeps a broken build from hanging the suite: keep it far above what a loaded machine needs.
wait_for() {
  local limit="$1" what="$2"
  shift 2
  for ((i = 0; i < limit * 10; ++i)); do
    "$@" && return 0
    sleep 0.1
  done
  fail "$what: not after $limit s"
}

# alive PID: the process exists and is not a zombie (a dead child not yet reaped by its new parent).
alive() {
  local state
  state=$(awk '{print $3}' "/proc/$1/stat" 2> /dev/null) || return 1
  [[ -n "$state" && "$state" != Z && "$state" != X ]]
}

# povray_children PID: the povray processes PID started.
povray_children() { pgrep -P "$1" -x povray || true; }

# povray_in DIR: povray processes working in DIR (whatever their parent now is).
povray_in() {
  local d p
  d=$(realpath "$1")
  for p in $(pgrep -x povray || true); do
    [[ "$(readlink "/proc/$p/cwd" 2> /dev/null)" == "$d" ]] && alive "$p" && echo "$p"
  done
  return 0
}

