#!/usr/bin/env python3
"""POV-Ray evaluates FIELD_DENS0/1 of a povstream output at chosen points; compare with the linear field.

    probe_linear.py OUT_DIR INTERPOLATION

DensField 0: cells 2..11 x 3..8 x 2..7 of a 12 x 10 x 8 domain; DensField 1: the whole domain. Both
carry f = 2 + 0.3 x - 0.2 y + 0.45 z at the cell centres, range 0..10 at 4 bytes per voxel.
Exit 0 when every value is within the tolerance; the last line says the largest errors.
"""
import os
import random
import subprocess
import sys

out, interp = sys.argv[1], int(sys.argv[2])
N = (12, 10, 8)
BOXES = {0: ((2, 3, 2), (11, 8, 7)), 1: ((1, 1, 1), N)}
RANK_BORDERS = (6.0, 5.0, None)  # 2 x 2 ranks: x 6|7, y 5|6


def f(p):
    return 2 + 0.3 * p[0] - 0.2 * p[1] + 0.45 * p[2]


# The quantization bound: 10/(2T), T the code of the range's top, M = 2^32-1 or, with interpolation 2,
# floor(M * 128/189) (the tricubic headroom, docs/SCENE.md).
M = 2**32 - 1
T = M if interp < 2 else M * 128 // 189
Q = 10 / (2 * T)
# trilinear: double arithmetic; tricubic: float (2^-24 of the range per value, a few operations deep,
# times the decode factor M/T) and Catmull-Rom's negative weights, which add up the quantization errors
# at most 1.25^3 times.
TOL = Q + 1e-12 if interp == 1 else 1.25**3 * Q + 4 * (M / T) * 10 / 2**24
# Where the interpolation reads only real cells: trilinear up to the first and last cell centre of the
# domain, tricubic one cell further in (past it, it reads the boundary cell repeated beyond the wall).
W = 0.5 if interp == 1 else 1.5

rng = random.Random(14)
probes = []  # (id, point, expected, kind)
for i, (lo, hi) in BOXES.items():
    for k in range(lo[2], hi[2] + 1):
        for j in range(lo[1], hi[1] + 1):
            for c in range(lo[0], hi[0] + 1):
                p = (c - 0.5, j - 0.5, k - 0.5)
                probes.append((i, p, f(p), "centre"))
    # Per axis: the ends of the box, points next to them, the rank border and beside it, uniform ones.
    axes = []
    for a in range(3):
        a0, a1 = lo[a] - 1.0, hi[a] - 1e-9
        b0, b1 = max(a0, W), min(a1, N[a] - W)
        pts = [a0, a0 + 1e-3, b0, b0 + 1e-3, b1 - 1e-3, b1, a1]
        if RANK_BORDERS[a] and a0 < RANK_BORDERS[a] < a1:
            pts += [RANK_BORDERS[a] + d for d in (-0.5, -1e-3, 0, 1e-3, 0.5)]
        pts += [rng.uniform(a0, a1) for _ in range(3)]
        axes.append((pts, b0, b1))
    for x in axes[0][0]:
        for y in axes[1][0]:
            for z in axes[2][0]:
                p = (x, y, z)
                inside = all(axes[a][1] <= p[a] <= axes[a][2] for a in range(3))
                if interp == 1:
                    # the boundary cell's value between the wall and the first cell centre
                    clamped = tuple(min(max(p[a], 0.5), N[a] - 0.5) for a in range(3))
                    probes.append((i, p, f(clamped), "linear" if inside else "wall"))
                elif inside:
                    probes.append((i, p, f(p), "linear"))
# Outside DensField 0: its function is 0, FIELD_DENS0 is fmin.
for p in [(0.99, 4, 4), (11.01, 4, 4), (6, 1.99, 4), (6, 8.01, 4), (6, 4, 0.99), (6, 4, 7.0)]:
    probes.append((0, p, 0.0, "outside"))

with open(os.path.join(out, "probe.pov"), "w") as s:
    s.write('#include "Globals.inc"\n#fopen out "probe.txt" write\n')
    for i, p, _, _ in probes:  # POV-Ray <x, z, y>
        s.write('#write (out, str(FIELD_DENS%d(%.17g, %.17g, %.17g), 0, 14), "\\n")\n' % (i, p[0], p[2], p[1]))
    s.write("#fclose out\ncamera { location <0, 0, -10> look_at <0, 0, 0> }\n")
with open(os.path.join(out, "probe.log"), "w") as log:
    r = subprocess.run(["povray", "-D", "+W8", "+H8", "Declare=timestep=0", "+Iprobe.pov", "+Oprobe.png"],
                       cwd=out, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
if r.returncode != 0:
    sys.exit("povray failed (see probe.log)")
got = [float(v) for v in open(os.path.join(out, "probe.txt")).read().split()]
if len(got) != len(probes):
    sys.exit("povray wrote %d values for %d points" % (len(got), len(probes)))
worst = {}
bad = 0
for (i, p, want, kind), v in zip(probes, got):
    e = abs(v - want)
    worst[kind] = max(worst.get(kind, 0.0), e)
    limit = 0.0 if kind == "outside" else TOL
    if e > limit:
        bad += 1
        if bad <= 10:
            print("DensField %d at %s (%s): %.12g, expected %.12g" % (i, p, kind, v, want))
summary = ", ".join("%s %.2e" % (k, worst[k]) for k in sorted(worst))
print("%d points, largest |error|: %s (tolerance %.2e)" % (len(probes), summary, TOL))
sys.exit(1 if bad else 0)
