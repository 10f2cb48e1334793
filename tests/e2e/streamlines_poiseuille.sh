#!/usr/bin/env bash
# Streamlines of lbm-mini's plane Poiseuille flow (tests/e2e/cases/poiseuille-streamlines.prm) on 4 ranks
# through `povstream serve`: the flow is along y alone, so each of the 14 lines, integrated on the server
# across the ranks' borders, is straight: every point at its seed's x and z, from the box's face y = 0.5 to
# the face y = 39.5 (both ends stop at the box).
source "$(dirname "$0")/lib.sh"
out="$WORK/poiseuille"
ep=$(free_endpoint)
start_server "$ep" "$out"
run_solver 4 "$ep" "$HERE/cases/poiseuille-streamlines.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 120
inc="$out/dat/VectorField0_1.inc"
[[ -s "$inc" ]] || fail "no $inc"
/usr/bin/python3 - "$inc" << 'PY' || fail "the Poiseuille streamlines are not straight"
import re, sys
inc = open(sys.argv[1]).read()
ends = re.findall(r"//   line (\d+): (\d+) points, ends: (\w+) and (\w+)", inc)
assert len(ends) == 14, f"{len(ends)} lines"
for i, n, back, fwd in ends:
    assert (back, fwd) == ("box", "box"), f"line {i} ends at {back} and {fwd}"
# The lines' points, piece by piece (POV-Ray <x, z, y>); a line's pieces share their end points.
lines, cur = [], []
for piece in re.findall(r"sphere_sweep \{ linear_spline \d+, (.*?) vectorfield0_look", inc):
    pts = [tuple(map(float, m)) for m in re.findall(r"<([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)>", piece)]
    if cur and pts[0] != cur[-1]:
        lines.append(cur)
        cur = []
    cur += pts if not cur else pts[1:]
lines.append(cur)
assert len(lines) == 14, f"{len(lines)} drawn lines"
worst = 0
for pts in lines:
    x0, z0 = pts[0][0], pts[0][1]
    worst = max([worst] + [max(abs(x - x0), abs(z - z0)) for x, z, y in pts])
    ys = [y for x, z, y in pts]
    assert abs(min(ys) - 0.5) < 1e-9 and abs(max(ys) - 39.5) < 1e-9, f"y from {min(ys)} to {max(ys)}"
assert worst < 1e-9, f"a line leaves its seed's x or z by {worst}"
print(f"14 straight lines, largest deviation {worst:.3g} cells")
PY
echo "PASS"
