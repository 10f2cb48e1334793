#!/usr/bin/env python3
"""Streamlines of a VectorField in an output directory of `povstream serve`, as real POV-Ray draws them.

Reads the frame's include dat/VectorField<ID>_<FRAME>.inc (its sphere_sweep pieces: points and the look's
speed fraction), lets POV-Ray project every point into CAMERA's picture with the overlay's camera basis
(povstream_ov_*, set by Cam<N>.pov), and renders the frame with and without the vector fields
(Declare=povstream_vectorfields=0; legends and stamp off in both). Then:
  - at most of the points (--visible, default 0.9) the picture differs from the one without the lines, and
    at most of those (--coloured, default 0.9) in the colour the include gives the piece (viridis at its
    speed fraction, lit from the camera);
  - no point lies inside the cells of --solid X0 X1 Y0 Y1 Z0 Z1 (solver frame, lattice coordinates);
  - lines that pass beside the solid on the x axis are pushed away from it (--deflect D: by at least D
    cells at the solid's middle in y).
Prints a summary line; exits 1 with the reason on failure.

usage: streamlines_check.py OUT WORK --frame F --camera C [--id N] [--size WxH] [--visible V] [--coloured C]
                            [--solid X0 X1 Y0 Y1 Z0 Z1] [--deflect D]
"""
import argparse
import os
import re
import sys

from pov_render import SCREEN_MACRO, png_to_ppm, ppm, run

VIRIDIS = [(0, (0.267, 0.005, 0.329)), (0.25, (0.229, 0.322, 0.546)), (0.5, (0.128, 0.567, 0.551)),
           (0.75, (0.369, 0.789, 0.383)), (1, (0.993, 0.906, 0.144))]

PROBE = """#include concat("Cam", str(povstream_probe_camera, 0, 0), ".pov")
""" + SCREEN_MACRO + """#fopen Out "probe.txt" write
#include "probe_points.inc"
#fclose Out
"""


def viridis(t):
    for (a, ca), (b, cb) in zip(VIRIDIS, VIRIDIS[1:]):
        if t <= b:
            u = (t - a) / (b - a)
            return tuple(x + u * (y - x) for x, y in zip(ca, cb))
    return VIRIDIS[-1][1]


def pieces(inc):
    """[(points as solver (x, y, z), speed fraction)] of every sphere_sweep, and the number of lines."""
    out = []
    vec = re.compile(r"<([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)>, [0-9.e]+")
    for line in inc.splitlines():
        if "sphere_sweep" not in line:
            continue
        pts = [(float(a), float(c), float(b)) for a, b, c in vec.findall(line)]  # POV-Ray <x, z, y>
        frac = float(re.search(r"_look\(([0-9.]+)\)", line).group(1))
        out.append((pts, frac))
    lines = int(re.search(r"_lines = (\d+);", inc).group(1))
    return out, lines


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("work")
    ap.add_argument("--frame", type=int, required=True)
    ap.add_argument("--camera", type=int, required=True)
    ap.add_argument("--id", type=int, default=0)
    ap.add_argument("--size", default="480x360")
    ap.add_argument("--visible", type=float, default=0.9)
    ap.add_argument("--coloured", type=float, default=0.9)
    ap.add_argument("--solid", type=float, nargs=6)
    ap.add_argument("--deflect", type=float, default=0)
    a = ap.parse_args()
    inc = open(os.path.join(a.out, f"dat/VectorField{a.id}_{a.frame}.inc")).read()
    ps, lines = pieces(inc)
    if lines == 0 or not ps:
        sys.exit(f"FAIL: no streamlines in frame {a.frame}")

    if a.solid:
        x0, x1, y0, y1, z0, z1 = a.solid
        for pts, _ in ps:
            for x, y, z in pts:
                if x0 < x < x1 and y0 < y < y1 and z0 < z < z1:
                    sys.exit(f"FAIL: a streamline point ({x}, {y}, {z}) lies inside the solid")
        if a.deflect > 0:
            # Per line (pieces of one line share end points): its x where it crosses the solid's middle y,
            # against its x where it started (its lowest y).
            mid = (y0 + y1) / 2
            tracks, cur = [], []
            for pts, _ in ps:
                if cur and pts[0] != cur[-1]:
                    tracks.append(cur)
                    cur = []
                cur += pts if not cur else pts[1:]
            tracks.append(cur)
            pushed = 0
            for t in tracks:
                start = min(t, key=lambda p: p[1])
                cross = [p for p in t if abs(p[1] - mid) < 1.0]
                if not cross:
                    continue
                x = cross[0][0]
                if start[0] < x0 and x < start[0] - a.deflect:
                    pushed += 1
                if start[0] > x1 and x > start[0] + a.deflect:
                    pushed += 1
            if pushed < 2:
                sys.exit(f"FAIL: only {pushed} line(s) beside the solid pushed aside by {a.deflect} cells")

    # POV-Ray projects each point (POV-Ray coordinates <x, z, y>) into the picture.
    with open(os.path.join(a.out, "probe_points.inc"), "w") as f:
        for i, (pts, frac) in enumerate(ps):
            for x, y, z in pts:
                f.write(f'#write (Out, "{i} ", Screen(<{x}, {z}, {y}>), "\\n")\n')
    with open(os.path.join(a.out, "probe.pov"), "w") as f:
        f.write(PROBE)
    w, h = a.size.split("x")
    run(["povray", f"+W{w}", f"+H{h}", "-F", "-D", "-GA", f"Declare=timestep={a.frame}",
         f"Declare=povstream_probe_camera={a.camera}", "+Iprobe.pov"], a.out, "the probe")
    pics = {}
    for name, extra in (("on", []), ("off", ["Declare=povstream_vectorfields=0"])):
        png = os.path.join(a.work, f"lines_{name}.png")
        run(["povray", f"+W{w}", f"+H{h}", "+FN", "-D", f"Declare=timestep={a.frame}", "Declare=povstream_legends=0",
             "Declare=povstream_stamp=0", *extra, f"+ICam{a.camera}.pov", f"+O{png}"], a.out, f"povray ({name})")
        png_to_ppm(png, os.path.join(a.work, f"lines_{name}.ppm"), a.work)
        pics[name] = ppm(os.path.join(a.work, f"lines_{name}.ppm"))
    W, H, on = pics["on"]
    _, _, off = pics["off"]
    seen = right = total = 0
    for line in open(os.path.join(a.out, "probe.txt")):
        i, sx, sy = line.split()
        c, r = int(float(sx) * W), int((1 - float(sy)) * H)
        if not (0 <= c < W and 0 <= r < H):
            continue
        total += 1
        p, q = [v / 255 for v in on(c, r)], [v / 255 for v in off(c, r)]
        if max(abs(u - v) for u, v in zip(p, q)) > 0.08:
            seen += 1
            # Lit from the camera: the tube's side facing it shows the colour map's colour (ambient +
            # diffuse = 1), its flanks darker; so the hue, not the brightness, must match.
            want = viridis(ps[int(i)][1])
            scale = max(p) / max(want) if max(want) > 0 else 1
            if max(abs(u - scale * v) for u, v in zip(p, want)) < 0.12:
                right += 1
    if total == 0:
        sys.exit("FAIL: no streamline point projects into the picture")
    print(f"streamlines: {lines} lines, {total} points in the picture, {seen} drawn, {right} in their colour")
    if seen < a.visible * total:
        sys.exit(f"FAIL: only {seen} of {total} points show a line")
    if right < a.coloured * seen:
        sys.exit(f"FAIL: only {right} of {seen} drawn points have the line's colour")


if __name__ == "__main__":
    main()
