#!/usr/bin/env bash
# No partial file is ever visible in a normal run with everything on: lbm-mini (2 ranks, the canal's 6
# frames) through `povstream serve --render local --preview DIR`, with a reader polling the output and the
# preview directory the whole time (every df3, include, PNG of the renders and of the preview, the
# manifest, latest.json and index.html it sees must be whole). The reader itself must fail on a partial file
# (disk_lib.sh's reader_fails_on_partial).
source "$(dirname "$0")/lib.sh"
FAULTLIB="${2:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
READER="${3:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
source "$HERE/disk_lib.sh"
reader_fails_on_partial

ep=$(free_endpoint)
out="$WORK/out"
prev="$WORK/preview"
python3 "$READER" "$out" "$prev" --until "$WORK/stop" > "$WORK/reader.log" 2>&1 &
reader=$!
start_server "$ep" "$out" --render local --workers 1 --size 64x48 --preview "$prev" --preview-size 48x36
run_solver 2 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 240
touch "$WORK/stop"
rc=0
wait "$reader" || rc=$?
cat "$out.log" "$WORK/reader.log"
grep -q "6 frames written, 0 discarded, 0 incomplete, 6 rendered, 0 render failures" "$out.log" ||
  fail "not every frame was written and rendered"
((rc == 0)) || fail "the reader saw a partial file"
for k in df3 inc png manifest json html; do
  grep -Eq "'$k': [1-9]" "$WORK/reader.log" || fail "the reader checked no $k file"
done
# The 6 renders and at least one preview (in the strip and latest.png) were seen by the reader.
n=$(grep -Eo "'png': [0-9]+" "$WORK/reader.log" | grep -Eo "[0-9]+")
((n >= 8)) || fail "the reader saw only $n PNG versions"
echo "PASS"
