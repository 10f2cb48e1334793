#!/usr/bin/env python3
"""FIELD_DENS1 of the small canal at the centres of random cells against lbm-mini's dumped density.

    probe_centres.py OUT_DIR FINAL.rho TIMESTEP INTERPOLATION

The density box of tests/e2e/cases/canal-small.prm: cells 5..19 x 5..12 x 1..24 of 24^3, range
0.995..1.015 at 4 bytes per voxel. The dump is float64, x fastest.
"""
import os
import random
import struct
import subprocess
import sys

out, raw, timestep, interp = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
N = 24
LO, HI = 0.995, 1.015
data = open(raw, "rb").read()
if len(data) != 8 * N**3:
    sys.exit("%s: %d bytes, expected %d" % (raw, len(data), 8 * N**3))
rho = struct.unpack("<%dd" % N**3, data)

# With interpolation 2, HI is code T = floor(M * 128/189) of M (the tricubic headroom, docs/SCENE.md):
# the quantization bound is (HI - LO)/(2T), and POV-Ray's float error is scaled by the decode factor M/T.
M = 2**32 - 1
T = M if interp < 2 else M * 128 // 189
Q = (HI - LO) / (2 * T)
TOL = Q + 1e-12 if interp == 1 else 1.25**3 * Q + 4 * (M / T) * (HI - LO) / 2**24

rng = random.Random(3000)
cells = [(rng.randint(5, 19), rng.randint(5, 12), rng.randint(1, 24)) for _ in range(3000)]
with open(os.path.join(out, "centres.pov"), "w") as s:
    s.write('#include "Globals.inc"\n#fopen out "centres.txt" write\n')
    for i, j, k in cells:  # cell (i,j,k) -> POV-Ray <i-0.5, k-0.5, j-0.5>
        s.write('#write (out, str(FIELD_DENS1(%g, %g, %g), 0, 14), "\\n")\n' % (i - 0.5, k - 0.5, j - 0.5))
    s.write("#fclose out\ncamera { location <0, 0, -10> look_at <0, 0, 0> }\n")
with open(os.path.join(out, "centres.log"), "w") as log:
    r = subprocess.run(["povray", "-D", "+W8", "+H8", "Declare=timestep=%d" % timestep, "+Icentres.pov",
                        "+Ocentres.png"], cwd=out, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
if r.returncode != 0:
    sys.exit("povray failed: " + open(os.path.join(out, "centres.log")).read()[-2000:])
got = [float(v) for v in open(os.path.join(out, "centres.txt")).read().split()]
if len(got) != len(cells):
    sys.exit("povray wrote %d values for %d cells" % (len(got), len(cells)))
worst, bad = 0.0, 0
for (i, j, k), v in zip(cells, got):
    want = min(max(rho[((k - 1) * N + (j - 1)) * N + (i - 1)], LO), HI)
    e = abs(v - want)
    worst = max(worst, e)
    if e > TOL:
        bad += 1
        if bad <= 10:
            print("cell %d,%d,%d: %.14g, the solver's %.14g" % (i, j, k, v, want))
print("%d cells, largest |error| %.2e (tolerance %.2e)" % (len(cells), worst, TOL))
sys.exit(1 if bad else 0)
