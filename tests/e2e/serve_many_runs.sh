#!/usr/bin/env bash
# A standing server serves run after run, and runs at once: lbm-mini runs of different lengths to one
# `povstream serve` (no --exit-after-run; the test stops it with SIGTERM). Each run lands in its own
# directory (the first in --out, the others in --out/run-<id>), with all its frames, complete, and only
# its own: the steps in each manifest are that run's, every file a manifest names has its checksum.
#   serve_many_runs.sh BIN_DIR [K]   K > 1: the server is one job of K processes (mpiexec -n K)
source "$(dirname "$0")/lib.sh"
K="${2:-1}"
listening() { [[ $(grep -c "listening on" "$1") == "$K" ]]; }
serve() {  # serve ARGS...: in the background; sets pid
  if [[ $K == 1 ]]; then
    "$BIN/povstream" serve "$@" &
  else
    mpiexec --oversubscribe -n "$K" "$BIN/povstream" serve "$@" &
  fi
  pid=$!
  SERVERS+=("$pid")
}
# stop: SIGTERM to the server (of a K-process job: to process 0, which stops the job; Open MPI's launcher
# itself would exit 1 when signalled, README "Running across nodes").
stop() {
  local to="$pid"
  if [[ $K != 1 ]]; then
    to=""
    for p in $(pgrep -f "$BIN/povstream serve"); do
      tr '\0' '\n' < "/proc/$p/environ" 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=0" && to="$p" && break
    done
    [[ -n "$to" ]] || fail "no server process 0"
  fi
  kill -TERM "$to"
}
cp "$HERE/cases/Densities.dat" "$WORK/"
cp "$HERE/cases/canal-small.prm" "$WORK/six.prm"                                   # 6 frames, steps 50..300
sed 's/timesteps 300;/timesteps 400;/' "$HERE/cases/canal-small.prm" > "$WORK/eight.prm"  # 8 frames

# check_run DIR FRAMES: DIR holds one run's FRAMES frames, steps 50, 100, ..., complete, checksums right.
check_run() {
  local dir="$1" n="$2"
  [[ -f "$dir/manifest.tsv" ]] || fail "no $dir/manifest.tsv"
  head -1 "$dir/manifest.tsv" | grep -Eq '^# povstream manifest: run [0-9a-f]{16}$' || fail "$dir: no run line"
  [[ $(frames_in_manifest "$dir") == "$n" ]] || { cat "$dir/manifest.tsv"; fail "$dir: expected $n frames"; }
  python3 - "$dir" "$n" << 'PY' || fail "$dir: the manifest does not match the files"
import sys, zlib
d, n = sys.argv[1], int(sys.argv[2])
rows = [l.rstrip("\n").split("\t") for l in open(d + "/manifest.tsv") if not l.startswith("#")]
assert [int(r[0]) for r in rows] == list(range(n)), [r[0] for r in rows]
assert [int(r[1]) for r in rows] == [50 * (f + 1) for f in range(n)], [r[1] for r in rows]
for r in rows:
    assert r[3] == "complete", r
    heard, total = r[2].split("/")
    assert heard == total and int(total) > 0, r
    files, sums = r[4].split(","), r[6].split(",")
    assert len(files) == len(sums) >= 2, r  # the two df3 at least
    for f, s in zip(files, sums):
        assert "/.." not in "/" + f and not f.startswith("/"), f
        crc = zlib.crc32(open(d + "/" + f, "rb").read())
        assert crc == int(s, 16), (f, hex(crc), s)
PY
  for ((f = 0; f < n; ++f)); do
    [[ -s "$dir/dat/DensField0_$f.df3" && -s "$dir/dat/DensField1_$f.df3" ]] || fail "$dir: frame $f has no df3"
  done
  [[ ! -e "$dir/dat/DensField0_$n.df3" ]] || fail "$dir: holds frame $n, of another run"
  [[ -f "$dir/Globals.inc" && -f "$dir/Cam0.pov" ]] || fail "$dir: no scene"
}
run_id_of() { head -1 "$1/manifest.tsv" | awk '{print $5}'; }

# 1. One after the other.
out="$WORK/consecutive"
serve --listen "tcp://127.0.0.1:*" --out "$out" > "$out.log" 2>&1
ep=$(listening_endpoint "$out.log")
wait_for 60 "the server did not start" listening "$out.log"
run_solver 2 "$ep" "$WORK/six.prm" > "$WORK/solver1.log" 2>&1 || { cat "$WORK/solver1.log"; fail "solver 1 failed"; }
run_solver 2 "$ep" "$WORK/eight.prm" > "$WORK/solver2.log" 2>&1 || { cat "$WORK/solver2.log"; fail "solver 2 failed"; }
done_runs() { [[ $(grep -v "server process [1-9]" "$out.log" | grep -c "\] run [0-9a-f]* done:") == 2 ]]; }
wait_for 120 "the server did not finish both runs" done_runs
stop
rc=0
wait "$pid" || rc=$?
cat "$out.log"
[[ $rc == 0 ]] || fail "SIGTERM: exit $rc"
check_run "$out" 6
second=$(find "$out" -mindepth 1 -maxdepth 1 -type d -name 'run-*')
[[ $(echo "$second" | wc -w) == 1 ]] || fail "expected one run-<id> directory beside the first run, got: $second"
check_run "$second" 8
[[ "$(basename "$second")" == "run-$(run_id_of "$second")" ]] || fail "$second is not named by its run id"
[[ "$(run_id_of "$out")" != "$(run_id_of "$second")" ]] || fail "both directories name the same run"
grep -q " 0 rejected, 14 frames written, 0 discarded" "$out.log" || fail "the summary does not count both runs"
grep -q "2 run(s) served (0 resumed)" "$out.log" || fail "the summary does not say 2 runs"
# `povstream render` works on a run directory.
"$BIN/povstream" render "$second" --frames 7 --size 32x24 > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "render of $second failed"; }
[[ -s "$second/png/Cam0_7.png" ]] || fail "no picture of the second run's last frame"

# 2. At once: both solvers started together.
out="$WORK/concurrent"
serve --listen "tcp://127.0.0.1:*" --out "$out" > "$out.log" 2>&1
ep=$(listening_endpoint "$out.log")
wait_for 60 "the server did not start" listening "$out.log"
run_solver 2 "$ep" "$WORK/six.prm" > "$WORK/solver3.log" 2>&1 &
s1=$!
run_solver 2 "$ep" "$WORK/eight.prm" > "$WORK/solver4.log" 2>&1 &
s2=$!
SERVERS+=("$s1" "$s2")
wait "$s1" || { cat "$WORK/solver3.log"; fail "solver 3 failed"; }
wait "$s2" || { cat "$WORK/solver4.log"; fail "solver 4 failed"; }
wait_for 120 "the server did not finish both runs" done_runs
stop
rc=0
wait "$pid" || rc=$?
cat "$out.log"
[[ $rc == 0 ]] || fail "SIGTERM: exit $rc"
other=$(find "$out" -mindepth 1 -maxdepth 1 -type d -name 'run-*')
[[ $(echo "$other" | wc -w) == 1 ]] || fail "expected one run-<id> directory, got: $other"
# Which run came first (and took --out) is up to the machine; each directory holds one whole run.
if [[ $(frames_in_manifest "$out") == 6 ]]; then
  check_run "$out" 6
  check_run "$other" 8
else
  check_run "$out" 8
  check_run "$other" 6
fi
[[ "$(basename "$other")" == "run-$(run_id_of "$other")" ]] || fail "$other is not named by its run id"
grep -q " 0 rejected, 14 frames written, 0 discarded" "$out.log" || fail "the summary does not count both runs"
echo "PASS"
