#!/usr/bin/env python3
"""Is the water where the fill levels say? (dam_freesurface.sh)

dam_check.py WET.ppm DRY.ppm FILL.raw NX,NY,NZ CX,CY,H,ANGLE

WET is the frame as the server wrote it, DRY the same frame with its free surface left out. FILL is the
solver's fill levels of that step (float64, x fastest). The camera sits at (CX, CY, H) looking straight down
(-z) with sky +y and a horizontal field of view ANGLE (degrees). Every pixel's ray is cast through the fill
levels: where it runs through at least two cells' length of liquid (fill > 0.5) the picture must differ
from the dry one (refraction and absorption of the water); where it passes more than a cell away from any
wet cell it must be the same.
"""
import math
import struct
import sys


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(maxsplit=4)
    assert parts[0] == b"P6", "not a binary PPM"
    w, h = int(parts[1]), int(parts[2])
    return w, h, parts[4]


def main():
    wet_path, dry_path, fill_path, dims, cam = sys.argv[1:6]
    nx, ny, nz = (int(v) for v in dims.split(","))
    cx, cy, height, angle = (float(v) for v in cam.split(","))
    with open(fill_path, "rb") as f:
        raw = f.read()
    assert len(raw) == 8 * nx * ny * nz, f"{fill_path}: {len(raw)} bytes, expected {8 * nx * ny * nz}"
    fill = struct.unpack(f"<{nx * ny * nz}d", raw)
    at = lambda i, j, k: fill[(k * ny + j) * nx + i]
    # near[i,j,k]: some cell within one cell (26-neighbourhood) holds any liquid.
    near = bytearray(nx * ny * nz)
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                if at(i, j, k) <= 0:
                    continue
                for c in range(max(k - 1, 0), min(k + 2, nz)):
                    for b in range(max(j - 1, 0), min(j + 2, ny)):
                        for a in range(max(i - 1, 0), min(i + 2, nx)):
                            near[(c * ny + b) * nx + a] = 1

    w, h, wet = read_ppm(wet_path)
    w2, h2, dry = read_ppm(dry_path)
    assert (w, h) == (w2, h2), "the two pictures differ in size"
    t = math.tan(math.radians(angle) / 2)
    deep = far = deep_diff = far_diff = 0
    tint_wet = tint_dry = 0.0
    step = 0.05
    for py in range(h):
        for px in range(w):
            u = (px + 0.5) / w - 0.5
            v = 0.5 - (py + 0.5) / h
            dx, dy = 2 * u * t, 2 * v * t * h / w  # per unit of depth below the camera
            inside = 0.0
            close = False
            z = nz
            while z > 0:
                x, y = cx + dx * (height - z), cy + dy * (height - z)
                i, j, k = int(math.floor(x)), int(math.floor(y)), int(math.floor(z - 1e-9))
                if 0 <= i < nx and 0 <= j < ny and 0 <= k < nz:
                    if at(i, j, k) > 0.5:
                        inside += step
                    close |= near[(k * ny + j) * nx + i] == 1
                z -= step
            o = 3 * (py * w + px)
            a, b = wet[o:o + 3], dry[o:o + 3]
            differs = max(abs(a[c] - b[c]) for c in range(3)) > 10
            if inside >= 2.0:
                deep += 1
                deep_diff += differs
                tint_wet += a[2] - 0.5 * (a[0] + a[1])
                tint_dry += b[2] - 0.5 * (b[0] + b[1])
            elif not close:
                far += 1
                far_diff += differs
    print(f"{w}x{h}: {deep} pixels see >= 2 cells of water, {deep_diff} of them differ from the dry picture; "
          f"{far} pixels see none, {far_diff} of them differ")
    assert deep > 0.05 * w * h, "too few pixels look through the water (is the camera right?)"
    assert far > 0.05 * w * h, "too few pixels miss the water (is the camera right?)"
    assert deep_diff >= 0.95 * deep, "the water is missing where the fill levels have liquid"
    assert far_diff <= 0.02 * far, "the picture changes where the fill levels have no liquid"
    tint_wet /= deep
    tint_dry /= deep
    print(f"blue tint through the water {tint_wet:.1f}, without it {tint_dry:.1f}")
    # WaterInt's media absorbs red and green (absorption <0.05, 0.05, 0>): the floor looks bluer.
    assert tint_wet > tint_dry + 3, "the floor seen through the water is not bluer: not the water material?"


if __name__ == "__main__":
    main()
