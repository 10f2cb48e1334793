#!/usr/bin/env python3
"""App 3's objects as POV-Ray sees them, against mesa_pd's own VTK output of the same step.

    objects_check.py OUT VTK_DIR STEP FRAME RANKS

For every sphere in waLBerla's particle VTK files of STEP (each rank writes the spheres it owns: uid,
position, rotation as the body's rotated x axis, the integrator's last force), POV-Ray evaluates the frame's
object<uid>_position, vrotate(x, object<uid>_rotation), object<uid>_force and object<uid>_present. They
must be mesa_pd's (positions in float, as VTK writes points; the rest in double), every sphere present, and
on more than one rank there must be spheres of ranks > 0 (UIDs from 2^53 up: mesa_pd puts the rank into the
top bits).
"""
import glob
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vtk_reader  # noqa: E402

out, vtk_dir, step, frame, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
spheres = {}
files = glob.glob(os.path.join(vtk_dir, "**", "simulation_step_%d.vtu" % step), recursive=True)
files = [f for f in files if "particles" in f]
if not files:
    sys.exit("no particle VTK file of step %d in %s" % (step, vtk_dir))
for path in files:
    for piece in ET.parse(path).getroot().iter("Piece"):
        pts = vtk_reader._values(piece.find("Points/DataArray"))
        data = {}
        for a in piece.find("PointData").iter("DataArray"):
            data[a.get("Name")] = (int(a.get("NumberOfComponents", "1")), vtk_reader._values(a, lambda v: v))
        for n in range(len(pts) // 3):
            rec = {"position": tuple(pts[3 * n:3 * n + 3])}
            for name, (c, vals) in data.items():
                rec[name] = tuple(vals[c * n:c * n + c])
            spheres[int(rec["uid"][0])] = rec
if not spheres:
    sys.exit("the VTK files of step %d hold no sphere" % step)


def pov(v):  # the solver's <x, y, z> is POV-Ray's <x, z, y>
    return (v[0], v[2], v[1])


with open(os.path.join(out, "objects_probe.pov"), "w") as s:
    s.write('#declare timestep = %d;\n#include "Globals.inc"\n#fopen out "objects_probe.txt" write\n' % frame)
    for uid in sorted(spheres):
        o = "object%d" % uid
        s.write('#ifdef (%s_position)\n' % o)
        s.write('#write (out, "%d ", vstr(3, %s_position, " ", 0, 17), " ", vstr(3, vrotate(x, %s_rotation), " ", 0, 17), '
                '" ", vstr(3, %s_force, " ", 0, 17), " ", %s_present, "\\n")\n' % (uid, o, o, o, o))
        s.write('#else\n#write (out, "%d missing\\n")\n#end\n' % uid)
    s.write("#fclose out\ncamera { location <0, 0, -10> look_at <0, 0, 0> }\n")
with open(os.path.join(out, "objects_probe.log"), "w") as log:
    r = subprocess.run(["povray", "-D", "+W8", "+H8", "+Iobjects_probe.pov", "+Oobjects_probe.png"], cwd=out,
                       stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
if r.returncode != 0:
    sys.exit("povray failed: " + open(os.path.join(out, "objects_probe.log")).read()[-3000:])

bad = 0
worst = {"position": 0.0, "rotation": 0.0, "force": 0.0}
for line in open(os.path.join(out, "objects_probe.txt")).read().splitlines():
    f = line.split()
    uid = int(f[0])
    if f[1] == "missing":
        print("sphere %d: not in the scene" % uid)
        bad += 1
        continue
    v = [float(x) for x in f[1:10]]
    present = float(f[10]) != 0
    want = spheres[uid]
    checks = (("position", v[0:3], pov(want["position"]), 1e-6),      # float: 7 digits of ~40 cells
              ("rotation", v[3:6], pov(want["rotation"]), 1e-9),
              ("force", v[6:9], pov(want["force"]), 1e-9))
    for name, got, exp, rel in checks:
        scale = max(1.0, max(abs(e) for e in exp)) if name != "force" else max(1e-300, max(abs(e) for e in exp))
        err = max(abs(a - b) for a, b in zip(got, exp)) / scale
        worst[name] = max(worst[name], err)
        if err > rel * (40 if name == "position" else 1):
            bad += 1
            if bad <= 10:
                print("sphere %d %s: POV-Ray %s, mesa_pd %s" % (uid, name, got, exp))
    if not present:
        print("sphere %d: object%d_present is false" % (uid, uid))
        bad += 1
big = sum(1 for uid in spheres if uid >= 2 ** 53)
print("%d spheres (%d with ids from 2^53 up); largest relative differences: position %.1e, rotation %.1e, "
      "force %.1e" % (len(spheres), big, worst["position"], worst["rotation"], worst["force"]))
if ranks > 1 and big == 0:
    print("no sphere of a rank > 0")
    bad += 1
sys.exit(1 if bad else 0)
