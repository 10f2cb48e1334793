# The disk-full runs shared by disk_fault.sh and disk_full_tmpfs.sh (source lib.sh first). A test defines
# fault_on and fault_off (take the output's space or permission away, give it back) and sets SERVER_ENV.
#
# outage_run NAME WHEN ERRTEXT: a real server (with --preview inside its output directory) and lbm-mini
# on 2 ranks (tests/e2e/cases/disk-full.prm: 200 frames, queue block, paced by --step-time); a reader polls the output the
# whole time. WHEN is "mid" (the output fails after 2 frames were written) or "start" (before the first
# frame: the run's static scene fails too). The ranks are stopped (SIGSTOP) while the fault is switched, so
# where the outage falls does not depend on how fast this machine is. The output stays unwritable until
# the server has lost 10 frames (its summary line says so), then comes back. Asserts what the server said
# (ERRTEXT: the errno text), that every frame was acknowledged, that the frames after the outage are on
# disk whole and render in POV-Ray, that the lost frames left nothing, and that the reader saw no partial
# file. Sets LOST and RESUMED (the first frame written after the outage).
SERVER_ENV=()
FRAMES=200

ranks_of() { pgrep -P "$1" -x lbm-mini || true; }
stop_ranks() { # stop_ranks MPIEXEC_PID SIGNAL
  local r
  r=$(ranks_of "$1")
  [[ -n "$r" ]] || return 0 # the solver has finished
  # shellcheck disable=SC2086
  kill -"$2" $r 2> /dev/null || true
}
frames_written() { [[ -f "$1/manifest.tsv" ]] && [[ $(frames_in_manifest "$1") -ge "$2" ]]; }

outage_run() {
  local name="$1" when="$2" errtext="$3"
  local d="$WORK/$name" out="$WORK/$name/out" ep log
  mkdir -p "$d"
  log="$d/server.log"
  ep=$(free_endpoint)
  python3 "$READER" "$out" --until "$d/reader-stop" > "$d/reader.log" 2>&1 &
  local reader=$!
  env "${SERVER_ENV[@]}" "$BIN/povstream" serve --listen "$ep" --out "$out" --exit-after-run \
    --preview "$out/preview" --preview-size 48x36 > "$log" 2>&1 &
  local server=$!
  SERVERS+=("$server")
  wait_for 60 "the server listening" grep -q "listening on" "$log"
  [[ "$when" == start ]] && fault_on
  # Paced (a frame at most every 8 ms): the server loses frames as fast as they come while its writes fail,
  # and an unpaced solver on a fast machine has sent every frame before the test can give the space back,
  # so that nothing would be left to resume with.
  POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$BIN/lbm-mini" "$HERE/cases/disk-full.prm" --step-time 0.001 \
    > "$d/solver.log" 2>&1 &
  local mpi=$!
  if [[ "$when" == mid ]]; then
    wait_for 120 "2 frames written" frames_written "$out" 2
    stop_ranks "$mpi" STOP
    fault_on
    stop_ranks "$mpi" CONT
  fi
  wait_for 120 "10 frames lost" grep -q "still not writable: 10 frames lost" "$log"
  stop_ranks "$mpi" STOP
  fault_off
  stop_ranks "$mpi" CONT
  wait "$mpi" || { cat "$d/solver.log"; fail "$name: the solver failed"; }
  wait_server "$server" 120
  touch "$d/reader-stop"
  local reader_rc=0
  wait "$reader" || reader_rc=$?
  cat "$log" | grep -v "\] \[info\] frame [0-9]* (step" || true

  # What the server said: the file, the errno text; then that writing resumed.
  grep -E "\[error\] output $out is not writable: frame [0-9]+ lost: .*$out/[^ ]*: $errtext\. The stream goes on" "$log" ||
    fail "$name: no clear first error naming a file under $out and '$errtext'"
  local resumed
  resumed=$(grep -E "writing resumed at frame [0-9]+ after [0-9]+ frames lost" "$log") ||
    fail "$name: no 'writing resumed' line"
  RESUMED=$(sed -E 's/.*writing resumed at frame ([0-9]+) after ([0-9]+) frames lost.*/\1/' <<< "$resumed")
  LOST=$(sed -E 's/.*writing resumed at frame ([0-9]+) after ([0-9]+) frames lost.*/\2/' <<< "$resumed")
  ((LOST >= 10)) || fail "$name: $LOST frames lost, expected at least 10 (the summary said 10)"
  ((RESUMED < FRAMES)) || fail "$name: resumed at frame $RESUMED"
  # Rate-limited: three detailed lines and the summaries at 10, 100, ... frames, not one per frame.
  local errors
  # (The preview's own failures while the output was full are logged by the preview lane, apart.)
  errors=$(grep -Ec "\[error\] (output .* not writable|frame [0-9]+ lost)" "$log" || true)
  ((errors <= 3 + 3)) || fail "$name: $errors error lines for $LOST lost frames"
  grep -q "done: .* $((FRAMES - LOST)) frames written, $LOST discarded, 0 incomplete" "$log" ||
    fail "$name: the summary does not count $((FRAMES - LOST)) frames written and $LOST discarded"

  # The stream stayed alive: every frame produced was sent and acknowledged, none dropped.
  grep -q "closed: $FRAMES frames produced, $FRAMES sent, $FRAMES delivered (acknowledged by the server), 0 dropped" \
    "$d/solver.log" || { cat "$d/solver.log"; fail "$name: not every frame was acknowledged"; }

  # On disk: the manifest lists exactly the frames written; a lost frame left no file, a written one all of
  # its files; the static scene is there (it may have been written only after the outage).
  [[ $(frames_in_manifest "$out") == $((FRAMES - LOST)) ]] || fail "$name: manifest.tsv has $(frames_in_manifest "$out") frames"
  local f first_lost
  first_lost=$((RESUMED - LOST))
  for ((f = 0; f < FRAMES; ++f)); do
    local n
    n=$(find "$out/dat" -name "*_$f.*" | wc -l)
    if ((f >= first_lost && f < RESUMED)); then
      ((n == 0)) || fail "$name: lost frame $f left $n file(s)"
      grep -q "^$f	" "$out/manifest.tsv" && fail "$name: lost frame $f is in the manifest"
    else
      ((n == 7)) || fail "$name: frame $f has $n files, not 7 (its df3s and includes, dat/Frame_$f.inc)"
      grep -q "^$f	" "$out/manifest.tsv" || fail "$name: frame $f is not in the manifest"
    fi
  done
  for s in Globals.inc Cam0.pov; do [[ -s "$out/$s" ]] || fail "$name: no $s"; done
  local tmps
  tmps=$(find "$out" -name ".*tmp*")
  [[ -z "$tmps" ]] || fail "$name: temporaries left behind: $tmps"

  # The first frame after the outage and the last one render in real POV-Ray.
  for f in "$RESUMED" $((FRAMES - 1)); do
    "$BIN/povstream" render "$out" --frames "$f" --size 48x36 > "$d/render.log" 2>&1 ||
      { cat "$d/render.log"; fail "$name: frame $f (after the outage) does not render"; }
    [[ -s "$out/png/Cam0_$f.png" ]] || fail "$name: no png/Cam0_$f.png"
  done

  cat "$d/reader.log"
  ((reader_rc == 0)) || fail "$name: the reader saw a partial file"
  grep -Eq "checked .*'df3': [1-9]" "$d/reader.log" && grep -Eq "'inc': [1-9]" "$d/reader.log" ||
    fail "$name: the reader checked no df3 or no include"
  echo "$name: $LOST frames lost (frames $first_lost..$((RESUMED - 1))), writing resumed at frame $RESUMED"
}

# The reader must be able to fail: a truncated df3, include and PNG are each reported.
reader_fails_on_partial() {
  local d="$WORK/partial"
  mkdir -p "$d"
  printf '\0\4\0\4\0\1abc' > "$d/a.df3"
  printf '#declare A = union {\n  box { 0, 1 }\n' > "$d/b.inc"
  printf '\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10\0\0\0\x10\x08\x02\0\0\0' > "$d/c.png"
  touch "$d/stop"
  if python3 "$READER" "$d" --until "$d/stop" > "$d/reader.log" 2>&1; then
    cat "$d/reader.log"
    fail "the reader accepted partial files"
  fi
  [[ $(grep -c PARTIAL "$d/reader.log") == 3 ]] || { cat "$d/reader.log"; fail "the reader did not report all 3 partial files"; }
  rm -rf "$d"
}
