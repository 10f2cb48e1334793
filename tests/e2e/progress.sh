#!/usr/bin/env bash
# Progress of `povstream render` and `povstream movie`: plain lines when stderr is a file or a pipe, one
# line rewritten in place (\r, a bar, n/total) when it is a terminal (a real pseudo-terminal from `script`).
source "$(dirname "$0")/lib.sh"
command -v script > /dev/null || fail "no script(1) (util-linux)"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 1 "$ep" "$HERE/cases/cellfield-listing10.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 60
[[ $(frames_in_manifest "$out") == 2 ]] || fail "expected 2 frames"

cr() { grep -c $'\r' "$1" || true; }

# Not a terminal: one plain line per picture, no carriage return, no escape sequence.
"$BIN/povstream" render "$out" --size 32x24 2> "$WORK/render.err" || { cat "$WORK/render.err"; fail "render failed"; }
grep -q "^rendered png/Cam0_[01].png (1/2, ETA [0-9]* s)$" "$WORK/render.err" || { cat "$WORK/render.err"; fail "no plain line 1/2"; }
grep -q "^rendered png/Cam0_[01].png (2/2, ETA 0 s)$" "$WORK/render.err" || { cat "$WORK/render.err"; fail "no plain line 2/2"; }
[[ $(cr "$WORK/render.err") == 0 ]] && ! grep -q $'\033' "$WORK/render.err" || fail "terminal codes in a log file"

"$BIN/povstream" movie "$out" > "$WORK/movie.out" 2> "$WORK/movie.err" || { cat "$WORK/movie.err"; fail "movie failed"; }
grep -q "^encoded video frames (2/2, ETA 0 s)$" "$WORK/movie.err" || { cat "$WORK/movie.err"; fail "no plain line 2/2 of movie"; }
[[ $(cr "$WORK/movie.err") == 0 ]] && ! grep -q $'\033' "$WORK/movie.err" || fail "terminal codes in movie's log"
grep -q "Cam0.mp4$" "$WORK/movie.out" || fail "movie did not print its file"

# A terminal: the line is rewritten (\r, erase to the end of the line), it ends full, no plain lines.
script -qefc "'$BIN/povstream' render '$out' --size 32x24 --force" /dev/null > "$WORK/render.tty" ||
  { cat "$WORK/render.tty"; fail "render on a terminal failed"; }
grep -q $'\r\033\\[K\\[###*\\.*\\] 1/2' "$WORK/render.tty" || { cat -v "$WORK/render.tty"; fail "no in-place line 1/2"; }
grep -q $'\r\033\\[K\\[##############################\\] 2/2  [0-9]* s elapsed, ETA 0 s' "$WORK/render.tty" ||
  { cat -v "$WORK/render.tty"; fail "no full bar 2/2"; }
! grep -q "^rendered png" "$WORK/render.tty" || { cat -v "$WORK/render.tty"; fail "plain lines on a terminal"; }

script -qefc "'$BIN/povstream' movie '$out' --out '$WORK/tty.mp4'" /dev/null > "$WORK/movie.tty" ||
  { cat -v "$WORK/movie.tty"; fail "movie on a terminal failed"; }
grep -q $'\r\033\\[K\\[##############################\\] 2/2' "$WORK/movie.tty" || { cat -v "$WORK/movie.tty"; fail "no movie bar 2/2"; }
! grep -q "^encoded" "$WORK/movie.tty" || { cat -v "$WORK/movie.tty"; fail "plain movie lines on a terminal"; }
[[ -s "$WORK/tty.mp4" ]] || fail "no movie from the terminal run"
echo "PASS"
