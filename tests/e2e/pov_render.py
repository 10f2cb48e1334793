"""What the e2e picture checks share: running POV-Ray and ffmpeg, reading a binary PPM, and the SDL macro that
projects a point into a camera's picture with the overlay's own camera basis (povstream_ov_*, which
Cam<N>.pov sets), as fractions 0..1 from the picture's bottom left corner."""
import subprocess
import sys

SCREEN_MACRO = """#macro Screen(P)
   #local V = P - povstream_ov_C;
   #local Depth = vdot(V, povstream_ov_D);
   concat(str((vdot(V, povstream_ov_R) / Depth / povstream_ov_tw + 1) / 2, 0, 6), " ",
          str((vdot(V, povstream_ov_U) / Depth / povstream_ov_th + 1) / 2, 0, 6))
#end
"""


def run(cmd, cwd, what):
    """Runs cmd in cwd; exits with FAIL, the command and the end of its output when it fails."""
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit(f"FAIL: {what}: {' '.join(cmd)}\n{r.stdout[-3000:]}")


def ppm(path):
    """(width, height, at) of a binary PPM; at(column, row) is the pixel's (r, g, b), 0..255."""
    d = open(path, "rb").read()
    parts = d.split(maxsplit=4)
    w, h = int(parts[1]), int(parts[2])
    px = parts[4]
    return w, h, lambda c, r: tuple(px[3 * (r * w + c):3 * (r * w + c) + 3])


def png_to_ppm(png, ppm_path, cwd):
    run(["ffmpeg", "-loglevel", "error", "-y", "-i", png, "-f", "image2", "-vcodec", "ppm", ppm_path], cwd,
        "ffmpeg")
