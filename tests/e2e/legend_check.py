#!/usr/bin/env python3
"""The legend of a demo's DensField 0 as real POV-Ray draws it, in an output directory of `povstream serve`.

Renders FRAME of each CAMERA with and without the overlay (legends and stamp), and lets POV-Ray itself
evaluate the field (the look's function densfield0) at a grid of points of the DensField's surface and
project them into the picture with the overlay's own camera basis (povstream_ov_*, set by Cam<N>.pov).
Then:
  - the bar's colour at the field's lowest value, 1/2 and its highest is the DensField's colour where the
    field has that value (on --colour-camera; a look through which other objects show, as the porous
    demo's solids behind its translucent plane, has no colour of its own to compare);
  - the labels beside the bar are drawn (every camera);
  - no pixel of the overlay lies in the domain's projection (every camera).
With --occluded, objects may stand in front of the DensField (the sphere demo's sphere and track): of the
grid points nearest each value, spread over the DensField, most must show the legend's colour; without it
every one must.

usage: legend_check.py OUT WORK --frame F --domain X Y Z --points X0 X1 Y0 Y1 Z0 Z1
                       --camera C [--camera C ...] [--colour-camera C [--occluded]] [--size WxH]
Points: POV-Ray coordinates; an axis with A0 == A1 is fixed there, the others run over cell centres
A0 + 0.5 .. A1 - 0.5.
"""
import argparse
import os
import sys

from pov_render import SCREEN_MACRO, png_to_ppm, ppm, run

PROBE = """// Writes the legend's bar, the domain's corners and the DensField's value at each grid point, with its
// place in the picture, as the overlay's camera basis has them.
#include concat("Cam", str(povstream_probe_camera, 0, 0), ".pov")
""" + SCREEN_MACRO + """#macro Axis(A0, A1, I) (A0 + (A1 > A0) * (0.5 + I)) #end
#macro Count(A0, A1) max(1, A1 - A0) #end
#fopen Out "probe.txt" write
#local Rect = povstream_ov_bar_rect(0);
#write (Out, "bar ", str(Rect[0], 0, 6), " ", str(Rect[1], 0, 6), " ", str(Rect[2], 0, 6), " ",
        str(Rect[3], 0, 6), "\\n")
#local I = 0;
#while (I < 8)
   #write (Out, "corner ", Screen(<mod(I, 2) * Probe_DX, div(I, 4) * Probe_DZ, mod(div(I, 2), 2) * Probe_DY>), "\\n")
   #local I = I + 1;
#end
#local I = 0;
#while (I < Count(Probe_X0, Probe_X1))
   #local J = 0;
   #while (J < Count(Probe_Y0, Probe_Y1))
      #local K = 0;
      #while (K < Count(Probe_Z0, Probe_Z1))
         #local P = <Axis(Probe_X0, Probe_X1, I), Axis(Probe_Y0, Probe_Y1, J), Axis(Probe_Z0, Probe_Z1, K)>;
         #write (Out, "cell ", str(densfield0(P.x, P.y, P.z), 0, 6), " ", Screen(P), "\\n")
         #local K = K + 1;
      #end
      #local J = J + 1;
   #end
   #local I = I + 1;
#end
#fclose Out
"""


def mean(at, c, r, k=1):
    ps = [at(x, y) for x in range(c - k, c + k + 1) for y in range(r - k, r + k + 1)]
    return tuple(sum(p[i] for p in ps) / len(ps) for i in range(3))


def dist(a, b):
    return max(abs(x - y) for x, y in zip(a, b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("work")
    ap.add_argument("--frame", type=int, required=True)
    ap.add_argument("--domain", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
    ap.add_argument("--points", type=float, nargs=6, required=True)
    ap.add_argument("--camera", type=int, action="append", required=True)
    ap.add_argument("--colour-camera", type=int, default=-1)
    ap.add_argument("--occluded", action="store_true")
    ap.add_argument("--size", default="480x360")
    a = ap.parse_args()
    w, h = a.size.split("x")
    dx, dy, dz = a.domain
    x0, x1, y0, y1, z0, z1 = a.points
    decl = [f"Declare=Probe_{k}={v}" for k, v in
            dict(DX=dx, DY=dy, DZ=dz, X0=x0, X1=x1, Y0=y0, Y1=y1, Z0=z0, Z1=z1).items()]
    with open(os.path.join(a.out, "probe.pov"), "w") as f:
        f.write(PROBE)

    ok = True
    for cam in a.camera:
        # Without the demos' streamlines, which lie on the canal's slice: the legend is about the DensField.
        for name, extra in (("on", ["Declare=povstream_vectorfields=0"]),
                            ("off", ["Declare=povstream_vectorfields=0", "Declare=povstream_legends=0",
                                     "Declare=povstream_stamp=0"])):
            png = os.path.join(a.work, f"{name}{cam}.png")
            run(["povray", f"+W{w}", f"+H{h}", "+FN", "-D", f"Declare=timestep={a.frame}", *extra,
                 f"+ICam{cam}.pov", f"+O{png}"], a.out, f"povray on camera {cam} ({name})")
            png_to_ppm(png, os.path.join(a.work, f"{name}{cam}.ppm"), a.work)
        run(["povray", f"+W{w}", f"+H{h}", "-F", "-D", "-GA", f"Declare=timestep={a.frame}",
             f"Declare=povstream_probe_camera={cam}", *decl, "+Iprobe.pov"], a.out, f"the probe on camera {cam}")
        os.replace(os.path.join(a.out, "probe.txt"), os.path.join(a.work, f"probe{cam}.txt"))

        w_, h_, on = ppm(os.path.join(a.work, f"on{cam}.ppm"))
        _, _, off = ppm(os.path.join(a.work, f"off{cam}.ppm"))
        bar, corners, cells = None, [], []
        for line in open(os.path.join(a.work, f"probe{cam}.txt")):
            f = line.split()
            if f[0] == "bar":
                bar = [float(v) for v in f[1:]]
            elif f[0] == "corner":
                corners.append((float(f[1]), float(f[2])))
            else:
                cells.append((float(f[1]), float(f[2]), float(f[3])))
        px = lambda sx, sy: (sx * w_, (1 - sy) * h_)
        cs = [px(*c) for c in corners]
        c0, c1 = min(c for c, _ in cs), max(c for c, _ in cs)
        r0, r1 = min(r for _, r in cs), max(r for _, r in cs)
        xa, xb = bar[0] * w_, bar[1] * w_
        top, bottom = (1 - bar[3]) * h_, (1 - bar[2]) * h_
        overlay = inside = labels = 0
        for r in range(h_):
            for c in range(w_):
                p = on(c, r)
                if dist(p, off(c, r)) <= 8:
                    continue
                overlay += 1
                if c0 - 1 <= c <= c1 + 1 and r0 - 1 <= r <= r1 + 1:
                    inside += 1
                if min(p) > 150 and c > xb + 2 and top - 10 <= r <= bottom + 10:
                    labels += 1
        print(f"camera {cam}: domain in columns {c0:.0f}..{c1:.0f}, rows {r0:.0f}..{r1:.0f}; bar columns "
              f"{xa:.0f}..{xb:.0f}; {overlay} overlay pixels, {inside} of them over the domain, {labels} of labels")
        ok &= overlay > 1000 and inside == 0 and labels > 60
        if cam != a.colour_camera:
            continue
        col = int(round((xa + xb) / 2))
        # The field's lowest and highest values and the middle of the range (a wall's no-slip cells are
        # not at 0: the lowest is the bar's point to check).
        qmin, qmax = min(q for q, _, _ in cells), max(q for q, _, _ in cells)
        if qmin > 0.25 or qmax < 0.75:
            print(f"  the DensField's values {qmin:.3f}..{qmax:.3f} do not span its range")
            ok = False
        on_picture = [(q, sx, sy) for q, sx, sy in cells if 0.02 < sx < 0.98 and 0.02 < sy < 0.98]
        for target in (qmin, 0.5, qmax):
            near = sorted((abs(q - target), q, sx, sy) for q, sx, sy in on_picture if abs(q - target) < 0.01)
            # Up to 7 points, each at least a twentieth of the picture from those taken before.
            picked = []
            for _, q, sx, sy in near:
                if all(abs(sx - u) + abs(sy - v) > 0.05 for _, u, v in picked):
                    picked.append((q, sx, sy))
                if len(picked) == (7 if a.occluded else 1):
                    break
            if not picked:
                print(f"  no point of the DensField holds {target:.3f}")
                ok = False
                continue
            matches = 0
            for q, sx, sy in picked:
                c, r = px(sx, sy)
                colour = mean(on, int(c), int(r))
                row = min(max(int(bottom - q * (bottom - top)), int(top)), int(bottom) - 1)
                legend = mean(on, col, row, 0)
                inward = mean(on, col, row + (1 if q > 0.5 else -1), 0)
                limit = 10 + dist(legend, inward)
                d = dist(colour, legend)
                matches += d <= limit
                print(f"  field {q:.3f}: DensField {tuple(round(v) for v in colour)} at ({c:.0f},{r:.0f}), "
                      f"legend {tuple(round(v) for v in legend)} at row {row}: differ by {d:.0f} (at most {limit:.0f})")
            need = len(picked) // 2 + 1 if a.occluded else len(picked)
            ok &= matches >= need
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
