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
    else:
        raise SystemExit(f"unknown check {what}")


if __name__ == "__main__":
    main()
