#!/usr/bin/env python3
"""Pixel checks of a rendered objects frame against the state in its include (dat/Objects_<frame>.inc).

  objects_check.py FRAME.ppm Objects_<frame>.inc CHECKS...

The camera is objects-povray.prm's: straight above the 64 x 32 x 16 domain at solver <32, 16, 70>,
looking at <32, 16, 8>, sky +y, angle 60. Points are solver coordinates (x, y, z); the include writes
POV-Ray's <x, z, y>. CHECKS name what must be seen:
  object        object 1's centre (object1_position) is blue
  track-behind  the track is there between its earlier positions (beyond the sphere), blue
  no-track-ahead  nothing ahead of the sphere along its path
  force         the include's cone (longer than the sphere's radius) is there, nothing on the -y side
  no-force      nothing along +y beyond the sphere
  box           object 2 (the red box) is there
  no-box        object 2 is not drawn
"""
import math
import re
import sys

sys.path.insert(0, __file__.rsplit("/", 2)[0])
from image_check import read_ppm  # noqa: E402

CAM, LOOK_Z, ANGLE = (32.0, 16.0, 70.0), 8.0, 60.0


def project(w, h, x, y, z):
    d = CAM[2] - z
    t = math.tan(math.radians(ANGLE / 2))
    u = 0.5 + (x - CAM[0]) / d * 0.5 / t
    v = 0.5 - (y - CAM[1]) / d * 0.5 * (w / h) / t
    return int(round(u * w - 0.5)), int(round(v * h - 0.5))


def vec(text):
    a, b, c = (float(s) for s in text.strip("<> ").split(","))
    return a, c, b  # POV-Ray <x, z, y> -> solver (x, y, z)


def main():
    ppm, inc_path, checks = sys.argv[1], sys.argv[2], sys.argv[3:]
    w, h, px = read_ppm(ppm)
    inc = open(inc_path).read()
    pos = vec(re.search(r"#declare object1_position = (<[^>]*>);", inc).group(1))
    track = re.search(r"// track of object 1:.*?no_shadow", inc, re.S)
    points = [vec(p) for p in re.findall(r"sphere \{ (<[^>]*>)", track.group(0))] if track else []

    def window(x, y, z, r=2):
        c, row = project(w, h, x, y, z)
        return [px[j * w + i] for j in range(row - r, row + r + 1) for i in range(c - r, c + r + 1)
                if 0 <= i < w and 0 <= j < h]

    blue = lambda p: p[2] > 70 and p[2] > p[0] + 40
    red = lambda p: p[0] > 70 and p[0] > p[2] + 40
    dark = lambda p: max(p) < 25
    seen = lambda pred, *at: any(pred(p) for p in window(*at))
    empty = lambda *at: all(dark(p) for p in window(*at, r=1))
    x, y, z = pos
    print(f"{w}x{h}: object 1 at {pos} -> pixel {project(w, h, *pos)}, track of {len(points)} points")
    failed = []
    for c in checks:
        if c == "object":
            ok = all(blue(p) for p in window(x, y, z, r=1))
        elif c == "track-behind":
            # Midpoints of the track's segments that lie beyond the sphere (radius 2): on the track.
            mids = [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2) for a, b in zip(points, points[1:])]
            mids = [m for m in mids if math.dist(m, pos) > 2.5]
            ok = len(mids) >= 1 and all(seen(blue, *m) for m in mids)
            # ... and nothing beside it (2.5 cells off the path in -y; the track is 0.3 thick).
            ok = ok and all(empty(m[0], m[1] - 2.5, m[2]) for m in mids)
        elif c == "no-track-ahead":
            ok = empty(x + 4, y, z) and empty(x + 7, y, z)
        elif c == "force":
            # Beyond the sphere, halfway up the cone the include draws (along +y here); nothing opposite.
            cone = re.search(r"cone \{ (<[^>]*>), [^,]*, (<[^>]*>), 0", inc)
            tip = vec(cone.group(2)) if cone else pos
            length = math.dist(tip, pos)
            at = [p + 0.55 * (t - p) for p, t in zip(pos, tip)]
            ok = cone is not None and length > 4 and seen(blue, *at) and empty(x, 2 * y - at[1], z)
        elif c == "no-force":
            ok = empty(x, y + 5, z) and empty(x, y + 8, z)
        elif c == "box":
            ok = all(red(p) for p in window(16, 26, 8, r=1))
        elif c == "no-box":
            ok = empty(16, 26, 8)
        else:
            raise SystemExit(f"unknown check {c}")
        print(f"  {c}: {'ok' if ok else 'FAILED'}")
        if not ok:
            failed.append(c)
    if failed:
        raise SystemExit(f"failed: {', '.join(failed)}")


if __name__ == "__main__":
    main()
