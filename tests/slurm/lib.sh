# Helpers for the Slurm tests: tests/e2e/lib.sh (a private directory, free ports, the solver and server),
# plus a private single-node cluster (cluster.sh) stopped when the test ends, however it ends.
source "$(dirname "$0")/../e2e/lib.sh"
CASES="$HERE/../e2e/cases"
BIN=$(cd "$BIN" && pwd)  # batch jobs run elsewhere
if ! why=$("$HERE/cluster.sh" can-run); then
  echo "SKIP: $why"
  exit 77
fi
CLUSTER="$WORK/cluster"
stop_all() {
  "$HERE/cluster.sh" stop "$CLUSTER" || true
  cleanup
}
trap stop_all EXIT
eval "$("$HERE/cluster.sh" start "$CLUSTER" $$)"
export SLURM_CONF

# jobs_tsv OUT FRAME CAMERA ATTEMPT: that attempt's line of OUT/log/jobs.tsv ("" if none).
jobs_tsv() { awk -F'\t' -v f="$2" -v c="$3" -v a="$4" '$1 == f && $2 == c && $3 == a' "$1/log/jobs.tsv" 2> /dev/null || true; }
tsv_field() { cut -f"$1"; }  # 4 backend, 5 job id, 6 state, 7 exit

# png_size FILE: "WIDTHxHEIGHT" from the PNG header.
png_size() { python3 -c 'import struct, sys; d = open(sys.argv[1], "rb").read(24); print("%dx%d" % struct.unpack(">II", d[16:24]))' "$1"; }

# make_frames OUT: 6 frames of the small canal (tests/e2e/cases) through a real server, no renders.
make_frames() {
  local ep
  ep=$(free_endpoint)
  start_server "$ep" "$1"
  run_solver 2 "$ep" "$CASES/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
  wait_server "$SERVER_PID" 180
  [[ $(frames_in_manifest "$1") == 6 ]] || fail "expected 6 frames in $1/manifest.tsv"
}
