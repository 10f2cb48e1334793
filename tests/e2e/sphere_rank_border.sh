#!/usr/bin/env bash
# A moving sphere crosses the border between two ranks' blocks: lbm-mini on 2 MPI ranks puts the sphere's
# state from whichever rank holds its centre (rank 0, then rank 1), `povstream serve` keys it by id. Every
# frame's dat/Objects_<frame>.inc declares one object, at the position of the prescribed path; the last
# frame's track is one unbroken chain through every frame's position; real POV-Ray renders the frame.
source "$(dirname "$0")/lib.sh"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out"
run_solver 2 "$ep" "$HERE/cases/sphere-border.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 60
cat "$WORK/solver.log" "$out.log"
grep -q "on 2 rank(s) as 2x1x1 blocks" "$WORK/solver.log" || fail "not cut along x into 2 blocks"
grep -q "step 20/240 .* sphere 1 on rank 0 " "$WORK/solver.log" || fail "rank 0 does not own the sphere at first"
grep -q "step 240/240 .* sphere 1 on rank 1 " "$WORK/solver.log" || fail "rank 1 does not own the sphere at the end"
grep -q "object states put 12, rejected 0 (all ranks)" "$WORK/solver.log" ||
  fail "not one state per frame (12 frames) from the owners"
grep -q "adaptor rank 0\] closed: 12 frames produced, 12 sent, 12 delivered" "$WORK/solver.log" ||
  fail "not every frame was delivered"

python3 - "$out" << 'PY' || fail "objects or track wrong"
import re, sys
out = sys.argv[1]
num = r"(-?[0-9.eE+-]+)"
vec = r"<\s*" + num + r"\s*,\s*" + num + r"\s*,\s*" + num + r"\s*>"
path = []
for f in range(12):
    text = open(f"{out}/dat/Objects_{f}.inc").read()
    decl = re.findall(r"#declare object(\d+)_position = " + vec, text)
    assert len(decl) == 1 and decl[0][0] == "1", f"frame {f}: declared objects {decl}"
    x, z, y = (float(v) for v in decl[0][1:])  # POV-Ray <x, z, y>
    step = 20 * (f + 1)
    want = (6 + 0.05 * step, 6.2, 5.9)
    assert max(abs(x - want[0]), abs(y - want[1]), abs(z - want[2])) < 1e-6, f"frame {f}: at {(x, y, z)}, not {want}"
    assert len(re.findall(r"// object 1: sphere", text)) == 1, f"frame {f}: the sphere is not drawn once"
    path.append((x, z, y))
assert path[0][0] < 12 < path[-1][0], "the sphere did not cross x = 12"
last = open(f"{out}/dat/Objects_11.inc").read()
tracks = re.findall(r"// track of object (\d+): (\d+) positions from frame (\d+)", last)
assert tracks == [("1", "12", "0")], f"tracks: {tracks}"
body = last[last.index("// track of object 1"):]
cyl = [tuple(float(v) for v in c) for c in re.findall(r"cylinder \{ " + vec + r", " + vec, body)]
assert len(cyl) == 11, f"{len(cyl)} track segments, not 11"
for i, c in enumerate(cyl):
    a, b = c[:3], c[3:]
    assert max(abs(p - q) for p, q in zip(a, path[i])) < 1e-6, f"segment {i} starts at {a}, not {path[i]}"
    assert max(abs(p - q) for p, q in zip(b, path[i + 1])) < 1e-6, f"segment {i} ends at {b}, not {path[i + 1]}"
print("one object in each of 12 frames, one unbroken track of 12 positions across x = 12")
PY

"$BIN/povstream" render "$out" --frames 11..11 --size 160x120 || fail "render failed"
[[ -s "$out/png/Cam0_11.png" ]] || fail "no Cam0_11.png"
echo "PASS"
