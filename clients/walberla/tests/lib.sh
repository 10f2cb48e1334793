# Shared by the waLBerla apps' tests: a povstream server on a free loopback port, the app under mpirun.
#   POVSTREAM_BIN  povstream's bin directory;  APP_BIN  the apps' bin directory;  WORK  a fresh directory
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
: "${POVSTREAM_BIN:?}" "${APP_BIN:?}" "${WORK:?}"
rm -rf "$WORK" && mkdir -p "$WORK"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
SERVER_PID=
trap '[[ -n "$SERVER_PID" ]] && kill "$SERVER_PID" 2>/dev/null; true' EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# start_server OUT: serves one run into OUT and exits after it (SERVER_PID, ENDPOINT).
start_server() {
  ENDPOINT=tcp://127.0.0.1:$(free_port)
  "$POVSTREAM_BIN/povstream" serve --listen "$ENDPOINT" --out "$1" --exit-after-run > "$1.log" 2>&1 &
  SERVER_PID=$!
}

# wait_server SECONDS: the server ends by itself once the run said goodbye.
wait_server() {
  local i
  for ((i = 0; i < $1 * 10; ++i)); do
    kill -0 "$SERVER_PID" 2>/dev/null || { wait "$SERVER_PID" || fail "the server failed: $(tail -5 "$OUT.log")"; SERVER_PID=; return 0; }
    sleep 0.1
  done
  fail "the server did not finish within $1 s"
}

# run_app RANKS APP PRM [ARGS...] in WORK, its output in WORK/app.log
run_app() {
  local ranks=$1 app=$2
  shift 2
  (cd "$WORK" && POVSTREAM_ENDPOINT=$ENDPOINT timeout 300 mpirun -np "$ranks" "$APP_BIN/$app" "$@") > "$WORK/app.log" 2>&1 ||
    { tail -30 "$WORK/app.log"; fail "$app on $ranks ranks failed"; }
  ! grep -q "povstream: streaming ends" "$WORK/app.log" || { grep "povstream" "$WORK/app.log"; fail "streaming ended early"; }
}

# run_case RANKS APP PRM [CHECK_ARGS...]: `povstream check` of the app's parameter file (CHECK_ARGS: what the
# file cannot say, such as --domain), then the app on RANKS ranks streaming to a fresh server (OUT) that
# must reject nothing.
run_case() {
  local ranks=$1 app=$2 prm=$3
  shift 3
  cp "$APP_BIN/$prm" "$WORK/"
  "$POVSTREAM_BIN/povstream" check "$@" "$WORK/$prm" > "$WORK/check.log" 2>&1 ||
    { cat "$WORK/check.log"; fail "povstream check refuses the file"; }
  OUT="$WORK/out"
  start_server "$OUT"
  run_app "$ranks" "$app" "$prm"
  wait_server 60
  grep -q " 0 rejected" "$OUT.log" || { cat "$OUT.log"; fail "the server rejected messages"; }
}
