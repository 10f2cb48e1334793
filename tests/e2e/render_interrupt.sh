#!/usr/bin/env bash
# `povstream render` does not leave povray behind: killed with -9 its povray child dies with it (and the
# next run removes the temporary picture it left); interrupted, it stops povray, removes its temporaries
# and exits 130.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 2 "$ep" "$HERE/cases/canal-small.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames in manifest.tsv"
big=(--size 3200x2400 --antialias 0.1 --force)  # long enough that povray is caught rendering
rendering() { [[ -n "$(povray_children "$1")" ]]; }

# 1. kill -9: the povray child must not survive its parent.
"$BIN/povstream" render "$out" --frames 0..5 "${big[@]}" > "$WORK/render1.log" 2>&1 &
pid=$!
wait_for 120 "render started no povray" rendering "$pid"
children=$(povray_children "$pid")
kill -9 "$pid"
wait "$pid" 2> /dev/null || true
gone() { for c in $children; do alive "$c" && return 1; done; return 0; }
# SIGKILL from the kernel is immediate; the bound is only for a machine that is very busy.
wait_for 30 "povray ($children) outlived a killed povstream render" gone
[[ -z "$(povray_in "$out")" ]] || fail "povray still running in $out: $(povray_in "$out")"

# 2. The next run removes temporaries of renders that are gone, in both the old name and the new one,
# and keeps those of a render still running (this shell's pid stands for one).
touch "$out/png/.Cam0_3.tmp.png" "$out/png/.Cam0_4.$pid.tmp.png" "$out/png/.Cam0_1.$$.tmp.png" \
  "$out/png/.Cam0_4.$pid.tmp.pov-state"
"$BIN/povstream" render "$out" --frames 5 --size 64x48 > "$WORK/render2.log" 2>&1 || { cat "$WORK/render2.log"; fail "render after the kill failed"; }
cat "$WORK/render2.log"
[[ ! -e "$out/png/.Cam0_3.tmp.png" && ! -e "$out/png/.Cam0_4.$pid.tmp.png" && ! -e "$out/png/.Cam0_4.$pid.tmp.pov-state" ]] ||
  fail "stale temporaries were not removed: $(ls -a "$out/png")"
[[ -e "$out/png/.Cam0_1.$$.tmp.png" ]] || fail "the temporary of a live render was removed"
grep -q "removed 2 temporary picture(s) of killed renders from $out/png" "$WORK/render2.log" ||
  fail "the removal was not reported"
rm "$out/png/.Cam0_1.$$.tmp.png"
[[ -f "$out/png/Cam0_5.png" ]] || fail "no picture from the second run"

# 3. SIGINT: povray is stopped, nothing temporary is left, exit 130.
"$BIN/povstream" render "$out" --frames 0..5 "${big[@]}" > "$WORK/render3.log" 2>&1 &
pid=$!
wait_for 120 "render started no povray" rendering "$pid"
children=$(povray_children "$pid")
kill -INT "$pid"
rc=0
wait "$pid" || rc=$?
cat "$WORK/render3.log"
[[ $rc == 130 ]] || fail "interrupted render: exit $rc, expected 130"
grep -q "stopped: .* not rendered" "$WORK/render3.log" || fail "no account of what was not rendered"
for c in $children; do alive "$c" && fail "povray $c outlived an interrupted render"; done
ls -a "$out/png" | grep -q '\.tmp\.png$' && fail "temporaries left after SIGINT: $(ls -a "$out/png")"
echo "PASS"
