#!/usr/bin/env python3
"""App 1's last frame as POV-Ray sees it, against waLBerla's own VTK output of the same step.

    channel_check.py OUT VTK_DIR STEP FRAME FLAG_BITS DENSFIELD...

DENSFIELD is ID:FIELD:LO:HI:INTERPOLATION:PRECISION for each DensField of the povray block (whole-domain
boxes), FIELD one of density, velocity. POV-Ray evaluates FIELD_<NAME><ID> at the centre of every cell
waLBerla wrote (its fluid cells) and `inside()` of the CellField's boxes at every cell centre; each value
must be waLBerla's within the quantization bound, and the inside cells exactly those whose flags carry
FLAG_BITS (waLBerla's NoSlip).
"""
import glob
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vtk_reader  # noqa: E402

out, vtk_dir, step, frame, noslip = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
fields = []
for spec in sys.argv[6:]:
    i, name, lo, hi, interp, prec = spec.split(":")
    fields.append((int(i), name, float(lo), float(hi), int(interp), int(prec)))

fluid = {}
for path in sorted(glob.glob(os.path.join(vtk_dir, "fluid_field", "**", "simulation_step_%d.vtu" % step), recursive=True)):
    fluid.update(vtk_reader.cells(path))
flags = {}
for path in sorted(glob.glob(os.path.join(vtk_dir, "flag_field", "**", "simulation_step_%d.vti" % step), recursive=True)):
    flags.update(vtk_reader.image(path, "FlagField"))
if not fluid or not flags:
    sys.exit("no VTK output of step %d in %s" % (step, vtk_dir))
cells = sorted(fluid)
names = {"density": "FIELD_DENSITY", "velocity": "FIELD_VELOCITY", "velocity_field": "FIELD_VELOCITY_FIELD"}


def want(name, c):
    v = fluid[c]
    if name == "density":
        return v["Density"][0]
    return math.sqrt(sum(x * x for x in v["Velocity"]))


def centre(c):  # waLBerla cell (x, y, z), 0-based -> POV-Ray <x, z, y> of its centre
    return "%g, %g, %g" % (c[0] + 0.5, c[2] + 0.5, c[1] + 0.5)


all_cells = sorted(flags)
with open(os.path.join(out, "probe.pov"), "w") as s:
    s.write('#declare timestep = %d;\n#include "Globals.inc"\n' % frame)
    s.write('#declare probe_cells = union { #include "dat/CellField0_%d.inc" box { -100, -99 } }\n' % frame)
    s.write('#fopen out "probe.txt" write\n')
    for i, name, *_ in fields:
        fn = "%s%d" % (names[name], i)
        s.write('#write (out, "%s\\n")\n' % fn)
        for c in cells:
            s.write('#write (out, str(%s(%s), 0, 16), "\\n")\n' % (fn, centre(c)))
    s.write('#write (out, "inside\\n")\n')
    for c in all_cells:
        s.write('#write (out, str(inside(probe_cells, <%s>), 0, 0), "\\n")\n' % centre(c))
    s.write("#fclose out\ncamera { location <0, 0, -10> look_at <0, 0, 0> }\n")
with open(os.path.join(out, "probe.log"), "w") as log:
    r = subprocess.run(["povray", "-D", "+W8", "+H8", "+Iprobe.pov", "+Oprobe.png"], cwd=out, stdout=log,
                       stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
if r.returncode != 0:
    sys.exit("povray failed: " + open(os.path.join(out, "probe.log")).read()[-3000:])
lines = open(os.path.join(out, "probe.txt")).read().split("\n")
pos = 0
bad = 0
for i, name, lo, hi, interp, prec in fields:
    fn = "%s%d" % (names[name], i)
    assert lines[pos] == fn, (lines[pos], fn)
    got = [float(v) for v in lines[pos + 1:pos + 1 + len(cells)]]
    pos += 1 + len(cells)
    # HI is code T of M = 2^(8p)-1: T = M, or floor(M * 128/189) with interpolation 2 (the tricubic
    # headroom, docs/SCENE.md), whose decode factor M/T also scales POV-Ray's float error.
    m = 2 ** (8 * prec) - 1
    t = m if interp < 2 else m * 128 // 189
    q = (hi - lo) / (2 * t)
    # Trilinear at a centre is the voxel; tricubic is evaluated in single precision by POV-Ray's density
    # sampling, and its weights' magnitudes sum to at most 1.25 per axis.
    tol = q + 1e-12 if interp < 2 else 1.25 ** 3 * q + 4 * (m / t) * (hi - lo) / 2 ** 24
    worst, n_bad, clamped = 0.0, 0, 0
    for c, v in zip(cells, got):
        w = want(name, c)
        if w < lo or w > hi:
            clamped += 1
        e = abs(v - min(max(w, lo), hi))
        worst = max(worst, e)
        if e > tol:
            n_bad += 1
            if n_bad <= 5:
                print("%s at cell %s: POV-Ray %.16g, waLBerla %.16g" % (fn, c, v, w))
    print("%s (interpolation %d): %d cells, largest |error| %.2e, bound %.2e, %d outside the range"
          % (fn, interp, len(cells), worst, tol, clamped))
    bad += n_bad + clamped
assert lines[pos] == "inside", lines[pos]
inside = [int(float(v)) for v in lines[pos + 1:pos + 1 + len(all_cells)]]
expected = [1 if (flags[c] & noslip) == noslip else 0 for c in all_cells]
wrong = [c for c, a, b in zip(all_cells, inside, expected) if a != b]
print("CellField 0: %d cells inside, waLBerla flags %d NoSlip (bits %d); %d differ"
      % (sum(inside), sum(expected), noslip, len(wrong)))
for c in wrong[:5]:
    print("  cell %s: inside %d, flags %d" % (c, inside[all_cells.index(c)], flags[c]))
if sum(expected) == 0:
    print("no NoSlip cell: nothing was compared")
    bad += 1
sys.exit(1 if bad or wrong else 0)
