#!/usr/bin/env bash
# Bad command lines: each is refused before anything is done, with a message that names the option and
# the cause, and exit status 2 (1 for a failure at run time, such as a port in use).
source "$(dirname "$0")/lib.sh"
P="$BIN/povstream"

# expect RC PATTERN COMMAND...: COMMAND exits RC and its output matches PATTERN (grep -E).
expect() {
  local want="$1" pattern="$2" rc=0
  shift 2
  # Bounded: a command that should be refused but serves instead must not hang the test.
  timeout 120 "$@" > "$WORK/out.txt" 2>&1 || rc=$?
  if [[ $rc != "$want" ]] || ! grep -Eq -- "$pattern" "$WORK/out.txt"; then
    cat "$WORK/out.txt"
    fail "'${*#"$BIN/"}': exit $rc (expected $want), output must match: $pattern"
  fi
  [[ $want == 0 ]] || (($(wc -c < "$WORK/out.txt") < 400)) || fail "'$*': a message of $(wc -c < "$WORK/out.txt") bytes"
  echo "ok: exit $rc: $(head -1 "$WORK/out.txt")"
}

# A real output directory: one rank of lbm-mini streamed to a server, frames 0..5, camera 0.
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 1 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames"

# Subcommands.
expect 2 "^povstream: unknown subcommand 'bogus'; the subcommands are serve, render, movie, df3, check" "$P" bogus
expect 2 "^povstream: a subcommand is required: serve, render, movie, df3, check" "$P"
expect 0 "Exit status \(every subcommand\): 0 success; 1 the work was started and failed; 2 usage" "$P" --help
expect 0 "Exit status" "$P" render --help
# CLI11's own parse errors are usage errors too.
expect 2 "^povstream serve: error: --out is required" "$P" serve
expect 2 "^povstream render: error: The following argument was not expected: --nonsense" "$P" render "$out" --nonsense

# serve: the endpoint is checked before binding (zmq would bind 99999 - 65536 = 34463).
expect 2 "^povstream serve: error: --listen: port '99999' of 'tcp://127.0.0.1:99999' is not 1..65535 \(or \* for any free port\)" \
  "$P" serve --listen tcp://127.0.0.1:99999 --out "$WORK/s1"
[[ ! -e "$WORK/s1" ]] || fail "a refused serve created its output directory"
expect 2 "--listen: 'foo' is not an endpoint: expected tcp://HOST:PORT \(PORT 1..65535, or \* for any free port\) or ipc://PATH" \
  "$P" serve --listen foo --out "$WORK/s1"
expect 2 "--listen: port '' of 'tcp://127.0.0.1:' is not 1..65535" "$P" serve --listen tcp://127.0.0.1: --out "$WORK/s1"
# A port in use: named, exit 1 (the command line was right, the machine said no).
port=$(free_endpoint)
port=${port##*:}
python3 -c "import socket, time
s = socket.socket(); s.bind(('127.0.0.1', $port)); s.listen(); print('up', flush=True); time.sleep(600)" \
  > "$WORK/listener.txt" &
listener=$!
SERVERS+=("$listener")
wait_for 30 "the port holder did not start" grep -q up "$WORK/listener.txt"
expect 1 "^povstream serve: error: cannot listen on tcp://127.0.0.1:$port: Address already in use" \
  "$P" serve --listen "tcp://127.0.0.1:$port" --out "$WORK/s2"
kill "$listener"
expect 2 "^povstream serve: error: --out: is empty; name a directory \(. for the current one\)" "$P" serve --out ""
expect 2 "--max-pending: must be 1..100000, got 0" "$P" serve --out "$WORK/s1" --max-pending 0
expect 2 "--workers: must be 1..256, got 0" "$P" serve --out "$WORK/s1" --workers 0
expect 2 "--workers: must be 1..256, got 100000" "$P" serve --out "$WORK/s1" --workers 100000
expect 2 "--size: 100000x100000 is larger than the limit of 16384 pixels per side" \
  "$P" serve --out "$WORK/s1" --size 100000x100000
expect 2 "^povstream serve: error: --area-lights: must be 0 \(point lights\) or 2..64 samples per side, got 65" \
  "$P" serve --out "$WORK/s1" --area-lights 65
[[ ! -e "$WORK/s1" ]] || fail "a refused serve created its output directory"
expect 0 "image size WIDTHxHEIGHT, each side 1..16384" "$P" serve --help

# render: the range, the camera and the frames are checked against the directory.
expect 2 "^povstream render: error: --frames: 5..2 is reversed: the first frame comes after the last \(2..5\?\)" \
  "$P" render "$out" --frames 5..2
expect 2 "^povstream render: error: no camera 7 in $out: it has Cam0.pov" "$P" render "$out" --camera 7
expect 2 "^povstream render: error: no frame 99 in $out: manifest.tsv lists frames 0..5" "$P" render "$out" --frames 99..99
expect 2 "^povstream render: error: no frame in 40..50 in $out: manifest.tsv lists frames 0..5" "$P" render "$out" --frames 40..50
expect 2 "--workers: must be 1..256, got 0" "$P" render "$out" --workers 0
expect 2 "--size: 100000x100000 is larger than the limit of 16384 pixels per side" "$P" render "$out" --size 100000x100000
expect 2 "--size: expected WIDTHxHEIGHT \(each side 1..16384\), got '640x'" "$P" render "$out" --size 640x
expect 2 "^povstream render: error: --area-lights: must be 0 \(point lights\) or 2..64 samples per side, got 1 \(one sample is a point light\)" \
  "$P" render "$out" --area-lights 1
expect 2 "--area-lights: must be 0 \(point lights\) or 2..64 samples per side, got -3" "$P" render "$out" --area-lights=-3
expect 2 "--area-lights: must be a whole number 0 or 2..64, got '4x4'" "$P" render "$out" --area-lights 4x4
expect 2 "^povstream render: error: no Cam<N>.pov in $WORK: not a povstream output directory" "$P" render "$WORK"
[[ -z "$(ls "$out/png")" ]] || fail "a refused render wrote pictures: $(ls "$out/png")"
expect 0 "^rendered png/Cam0_2.png" "$P" render "$out" --frames 2 --size 32x24
expect 0 "^nothing to render in $out: all 1 picture\(s\) exist \(--force renders them again\)" "$P" render "$out" --frames 2

# df3: the input must be a regular file; a missing output directory is created (as for every output).
expect 2 "^povstream df3: error: --in: $WORK is a directory, not a regular file" \
  "$P" df3 --in "$WORK" --dims 2,2,2 --range 0..1 --out "$WORK/x.df3"
expect 2 "--in: $WORK/nothing does not exist" "$P" df3 --in "$WORK/nothing" --dims 2,2,2 --range 0..1 --out "$WORK/x.df3"
head -c 32 /dev/zero > "$WORK/raw.f32"
expect 2 "^povstream df3: error: --in: $WORK/raw.f32 has 32 bytes; --dims 2,2,3 of f32 needs 48" \
  "$P" df3 --in "$WORK/raw.f32" --dims 2,2,3 --range 0..1 --out "$WORK/x.df3"
expect 2 "^povstream df3: error: --range: range must have LO < HI, not '1..0'" \
  "$P" df3 --in "$WORK/raw.f32" --dims 2,2,2 --range 1..0 --out "$WORK/x.df3"
expect 0 "values, 14 bytes" "$P" df3 --in "$WORK/raw.f32" --dims 2,2,2 --range 0..1 --out "$WORK/new/dir/x.df3"
[[ $(stat -c %s "$WORK/new/dir/x.df3") == 14 ]] || fail "df3 into a missing directory"
# --interpolation 2: HI is the tricubic headroom's top code, 172 of 255 at 1 byte (docs/SCENE.md).
expect 2 "--interpolation" "$P" df3 --in "$WORK/raw.f32" --dims 2,2,2 --range 0..1 --interpolation 3 --out "$WORK/x.df3"
expect 0 "values, 14 bytes" "$P" df3 --in "$WORK/raw.f32" --dims 2,2,2 --range=-1..0 --interpolation 2 --out "$WORK/i2.df3"
[[ $(od -An -tu1 -j6 "$WORK/i2.df3" | xargs) == "172 172 172 172 172 172 172 172" ]] ||
  fail "df3 --interpolation 2: $(od -An -tu1 -j6 "$WORK/i2.df3" | xargs)"
expect 0 "values, 14 bytes" "$P" df3 --in "$WORK/raw.f32" --dims 2,2,2 --range=-1..0 --interpolation 1 --out "$WORK/i1.df3"
[[ $(od -An -tu1 -j6 "$WORK/i1.df3" | xargs) == "255 255 255 255 255 255 255 255" ]] ||
  fail "df3 --interpolation 1: $(od -An -tu1 -j6 "$WORK/i1.df3" | xargs)"

# movie: the same rule for its output; no pictures is a usage error.
expect 2 "^povstream movie: error: no png/Cam3_<frame>.png in $out \(povstream render $out makes them\)" "$P" movie "$out" --camera 3
expect 2 "--fps: must be a number > 0 and at most 1000, got '0'" "$P" movie "$out" --fps 0
expect 0 "^$WORK/m/n/movie.mp4$" "$P" movie "$out" --out "$WORK/m/n/movie.mp4"
[[ -s "$WORK/m/n/movie.mp4" ]] || fail "movie into a missing directory"
echo "PASS"
