#!/usr/bin/env python3
"""App 2's free surface: is the server's mesh closed and manifold, and does it hold waLBerla's liquid?

    mesh_check.py POVSTREAM OUT VTK_DIR NX,NY,NZ STEP:FRAME...

For each pair, dat/FreeSurface_<FRAME>.inc must be
  - the mesh `povstream mesh` makes of waLBerla's own fill levels of STEP (its VTK file, written as float):
    the same triangles, and vertices within float's rounding;
  - closed and manifold: every edge joins exactly two triangles, in opposite directions, and the triangles
    around each vertex form one fan;
  - of the volume waLBerla's fill levels hold (their sum, in cells), within what marching cubes on
    cell-centred samples allows: a quarter cell per interface cell (0 < fill < 1). (Along one axis, a
    profile 1, f, 0 puts the surface up to 0.086 cells from where the fill says; corners of the interface
    and thin films, where a cell below 1/2 has no liquid neighbour, lose more.)
"""
import os
import re
import struct
import subprocess
import sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vtk_reader  # noqa: E402


def read_mesh(path):
    text = open(path).read()

    def section(name):
        m = re.search(name + r"\s*\{\s*(\d+)\s*,(.*?)\}", text, re.S)
        if not m:
            sys.exit("%s: no %s" % (path, name))
        vecs = re.findall(r"<([^>]*)>", m.group(2))
        if len(vecs) != int(m.group(1)):
            sys.exit("%s: %s says %s entries, has %d" % (path, name, m.group(1), len(vecs)))
        return [tuple(float(v) for v in x.split(",")) for x in vecs]

    verts = section("vertex_vectors")
    faces = [tuple(int(v) for v in f) for f in section("face_indices")]
    return verts, faces


def check(out, vtk_dir, step, frame):
    verts, faces = read_mesh(os.path.join(out, "dat", "FreeSurface_%d.inc" % frame))
    problems = []
    directed = defaultdict(int)
    for f in faces:
        if len(set(f)) != 3:
            problems.append("degenerate triangle %s" % (f,))
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            directed[(a, b)] += 1
    for (a, b), n in directed.items():
        if n != 1 or directed.get((b, a), 0) != 1:
            problems.append("edge %d-%d: %d times this way, %d the other" % (a, b, n, directed.get((b, a), 0)))
    # Manifold at vertices: the triangles around a vertex chain into one cycle (next edge b -> c after a -> b).
    around = defaultdict(dict)
    for f in faces:
        for i in range(3):
            v, a, b = f[i], f[(i + 1) % 3], f[(i + 2) % 3]
            around[v][a] = b
    for v, nxt in around.items():
        start = next(iter(nxt))
        seen, cur = 0, start
        while True:
            cur = nxt.get(cur)
            seen += 1
            if cur is None or cur == start or seen > len(nxt):
                break
        if cur != start or seen != len(nxt):
            problems.append("vertex %d: its %d triangles are not one fan" % (v, len(nxt)))
    # Volume in the solver's frame: POV-Ray's <x, z, y>.
    vol = 0.0
    for a, b, c in faces:
        (ax, az, ay), (bx, bz, by), (cx, cz, cy) = verts[a], verts[b], verts[c]
        vol += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)) / 6.0
    fill = {}
    for path in vtk_files(vtk_dir, step):
        fill.update(vtk_reader.image(path, "fill_level", float))
    if len(fill) != nx * ny * nz:
        sys.exit("VTK of step %d: %d cells, the domain has %d" % (step, len(fill), nx * ny * nz))
    # The reference: povstream's mesher on the dense fill levels waLBerla wrote.
    raw = os.path.join(out, "fill_%d.raw" % step)
    with open(raw, "wb") as f:
        f.write(struct.pack("<%dd" % (nx * ny * nz),
                            *(fill[(i, j, k)] for k in range(nz) for j in range(ny) for i in range(nx))))
    ref = os.path.join(out, "reference_%d.inc" % step)
    subprocess.run([povstream, "mesh", "--in", raw, "--dims", "%d,%d,%d" % (nx, ny, nz), "--type", "f64",
                    "--normals", "none", "--out", ref], check=True)
    rverts, rfaces = read_mesh(ref)
    if rfaces != faces:
        problems.append("the triangles differ from povstream mesh of waLBerla's fill levels (%d and %d)"
                        % (len(faces), len(rfaces)))
    else:
        far = max(max(abs(a - b) for a, b in zip(u, v)) for u, v in zip(verts, rverts))
        if far > 1e-5:
            problems.append("a vertex is %.2e cells from povstream mesh's of waLBerla's fill levels" % far)
    liquid = sum(fill.values())
    interface = sum(1 for v in fill.values() if 0.0 < v < 1.0)
    bound = 0.25 * interface
    print("step %d (frame %d): %d triangles, %d vertices; volume %.3f cells, fill levels %.3f (%d interface "
          "cells), |difference| %.3f, bound %.3f" % (step, frame, len(faces), len(verts), abs(vol), liquid,
                                                     interface, abs(abs(vol) - liquid), bound))
    for p in problems[:5]:
        print("  " + p)
    ok = not problems and abs(abs(vol) - liquid) <= bound and liquid > 0
    return ok


def vtk_files(vtk_dir, step):
    found = []
    for root, _, files in os.walk(vtk_dir):
        found += [os.path.join(root, f) for f in files if f == "simulation_step_%d.vti" % step]
    if not found:
        sys.exit("no VTK file of step %d in %s" % (step, vtk_dir))
    return found


povstream, out, vtk_dir = sys.argv[1], sys.argv[2], sys.argv[3]
nx, ny, nz = (int(v) for v in sys.argv[4].split(","))
results = [check(out, vtk_dir, *(int(v) for v in pair.split(":"))) for pair in sys.argv[5:]]
sys.exit(0 if results and all(results) else 1)
