#!/usr/bin/env python3
"""Pixel checks on a rendered frame (binary PPM, as ffmpeg writes it from the PNG)."""
import sys


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(maxsplit=4)
    assert parts[0] == b"P6", "not a binary PPM"
    w, h, maxval = int(parts[1]), int(parts[2]), int(parts[3])
    assert maxval == 255
    pixels = parts[4]
    return w, h, [tuple(pixels[i:i + 3]) for i in range(0, 3 * w * h, 3)]


def main():
    path, what = sys.argv[1], sys.argv[2]
    w, h, px = read_ppm(path)
    at = lambda x, y: px[y * w + x]
    colourful = sum(1 for r, g, b in px if max(r, g, b) - min(r, g, b) > 60)
    corners = [at(0, 0), at(w - 1, 0), at(0, h - 1), at(w - 1, h - 1)]
    print(f"{w}x{h}: {colourful} colourful pixels ({100.0 * colourful / len(px):.1f} %), corners {corners}")
    if what == "velocity-slice":
        # The colour-mapped slice fills a good part of the picture; outside the domain it is black.
        assert colourful > 0.15 * len(px), "too few colour-mapped pixels"
        assert all(max(c) < 30 for c in corners), "background is not black"
        # Blue-ish (slow, near walls/obstacle) and red/yellow (fast) pixels both exist: a profile, not a flat fill.
        slow = sum(1 for r, g, b in px if b > 150 and r < 120)
        fast = sum(1 for r, g, b in px if r > 180 and b < 120)
        print(f"slow {slow}, fast {fast}")
        assert slow > 0.005 * len(px) and fast > 0.02 * len(px), "no velocity profile visible"
    elif what == "cells":
        # Listing 10's CellField seen from above: the grey solid block covers the centre, the blue
        # moving-wall bar lies above it (towards y = max), outside the domain the picture is black.
        grey = lambda c: max(c) > 90 and max(c) - min(c) < 30
        blue = lambda c: c[2] > 120 and c[2] > c[0] + 60
        centre = at(w // 2, h // 2)
        greys = sum(1 for c in px if grey(c))
        blues = sum(1 for c in px if blue(c))
        upper_blues = sum(1 for y in range(h // 2) for x in range(w) if blue(at(x, y)))
        print(f"centre {centre}, grey {greys}, blue {blues} ({upper_blues} in the upper half)")
        assert grey(centre), "the solid block (flag 256) is not in the centre"
        assert greys > 0.02 * len(px), "too few grey pixels: the solid cells are missing"
        assert blues > 0.005 * len(px), "no blue pixels: the moving-wall cells (flag 512) are missing"
        assert upper_blues > 0.8 * blues, "the moving-wall cells are not on the y = max side"
        assert all(max(c) < 30 for c in corners), "background is not black"
    else:
        raise SystemExit(f"unknown check {what}")


if __name__ == "__main__":
    main()
