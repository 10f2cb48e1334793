#!/usr/bin/env bash
# The legend on the real canal (solver-mini/cases/canal.prm, the demo's case, its first 1000 steps: frames
# 0..3) from lbm-mini on 4 ranks through `povstream serve`, rendered by POV-Ray at the demo's 480x360 with
# and without the overlay. POV-Ray itself evaluates the slice's field at every cell centre and projects it
# into the picture (probe.pov, with the overlay's own camera basis), so that:
#   - the bar's colour at 0, 1/2 and the field's top of its range is the slice's where the field has that
#     value (camera 0, straight above the slice);
#   - the labels beside the bar are drawn (both cameras);
#   - no pixel of the overlay lies in the domain's projection (both cameras).
source "$(dirname "$0")/lib.sh"
ROOT="$(cd "$HERE/../.." && pwd)"
ep=$(free_endpoint)
out="$WORK/canal"
start_server "$ep" "$out"
run_solver 4 "$ep" "$ROOT/solver-mini/cases/canal.prm" --steps 1000 > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 180
[[ -s "$out/dat/Frame_3.inc" ]] || fail "no dat/Frame_3.inc"

cat > "$out/probe.pov" << 'POV'
// Writes the legend's bar, the domain's corners and every cell centre of DensField 0's slice, each with
// its place in the picture, as the overlay's camera basis has them (povstream_ov_*, set by Cam<N>.pov).
#include concat("Cam", str(povstream_probe_camera, 0, 0), ".pov")
#macro Screen(P)
   #local V = P - povstream_ov_C;
   #local Depth = vdot(V, povstream_ov_D);
   concat(str((vdot(V, povstream_ov_R) / Depth / povstream_ov_tw + 1) / 2, 0, 6), " ",
          str((vdot(V, povstream_ov_U) / Depth / povstream_ov_th + 1) / 2, 0, 6))
#end
#fopen Out "probe.txt" write
#local Rect = povstream_ov_bar_rect(0);
#write (Out, "bar ", str(Rect[0], 0, 6), " ", str(Rect[1], 0, 6), " ", str(Rect[2], 0, 6), " ",
        str(Rect[3], 0, 6), "\n")
#local I = 0;
#while (I < 8)
   #write (Out, "corner ", Screen(<mod(I, 2) * 50, mod(div(I, 2), 2) * 50, div(I, 4) * 50>), "\n")
   #local I = I + 1;
#end
#local X = 0.5;
#while (X < 50)
   #local Y = 0.5;
   #while (Y < 50)
      // waLBerla (X, Y, 25) is POV-Ray <X, 24.5, Y>: the centre of the slice's cell
      #write (Out, "cell ", str(densfield0(X, 24.5, Y), 0, 6), " ", Screen(<X, 24.5, Y>), "\n")
      #local Y = Y + 1;
   #end
   #local X = X + 1;
#end
#fclose Out
POV

render() {  # render CAMERA OUT.ppm [declares...]
  local cam="$1" img="$2"
  shift 2
  (cd "$out" && povray +W480 +H360 +FN -D Declare=timestep=3 "$@" +ICam$cam.pov +O"$WORK/r.png") \
    > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "povray failed on camera $cam"; }
  ffmpeg -loglevel error -y -i "$WORK/r.png" -f image2 -vcodec ppm "$img"
}
for cam in 0 1; do
  render "$cam" "$WORK/on$cam.ppm"
  render "$cam" "$WORK/off$cam.ppm" Declare=povstream_legends=0 Declare=povstream_stamp=0
  (cd "$out" && povray +W480 +H360 -F -D -GA Declare=timestep=3 Declare=povstream_probe_camera=$cam +Iprobe.pov) \
    > "$WORK/probe$cam.log" 2>&1 || { cat "$WORK/probe$cam.log"; fail "the probe failed on camera $cam"; }
  mv "$out/probe.txt" "$WORK/probe$cam.txt"
done

python3 - "$WORK" << 'PY' || fail "the legend does not show the canal's slice as it should"
import sys
work = sys.argv[1]

def ppm(path):
    d = open(path, "rb").read()
    parts = d.split(maxsplit=4)
    w, h = int(parts[1]), int(parts[2])
    px = parts[4]
    return w, h, lambda c, r: tuple(px[3 * (r * w + c):3 * (r * w + c) + 3])

def mean(at, c, r, k=1):
    ps = [at(x, y) for x in range(c - k, c + k + 1) for y in range(r - k, r + k + 1)]
    return tuple(sum(p[i] for p in ps) / len(ps) for i in range(3))

def dist(a, b):
    return max(abs(x - y) for x, y in zip(a, b))

ok = True
for cam in (0, 1):
    w, h, on = ppm(f"{work}/on{cam}.ppm")
    _, _, off = ppm(f"{work}/off{cam}.ppm")
    bar, corners, cells = None, [], []
    for line in open(f"{work}/probe{cam}.txt"):
        f = line.split()
        if f[0] == "bar":
            bar = [float(v) for v in f[1:]]
        elif f[0] == "corner":
            corners.append((float(f[1]), float(f[2])))
        else:
            cells.append((float(f[1]), float(f[2]), float(f[3])))
    px = lambda sx, sy: (sx * w, (1 - sy) * h)
    cs = [px(*c) for c in corners]
    c0, c1 = min(c for c, _ in cs), max(c for c, _ in cs)
    r0, r1 = min(r for _, r in cs), max(r for _, r in cs)
    x0, x1 = bar[0] * w, bar[1] * w
    top, bottom = (1 - bar[3]) * h, (1 - bar[2]) * h
    overlay = inside = labels = 0
    for r in range(h):
        for c in range(w):
            p = on(c, r)
            if dist(p, off(c, r)) <= 8:
                continue
            overlay += 1
            if c0 - 1 <= c <= c1 + 1 and r0 - 1 <= r <= r1 + 1:
                inside += 1
            if min(p) > 150 and c > x1 + 2 and top - 10 <= r <= bottom + 10:
                labels += 1
    print(f"camera {cam}: domain in columns {c0:.0f}..{c1:.0f}, rows {r0:.0f}..{r1:.0f}; bar columns "
          f"{x0:.0f}..{x1:.0f}; {overlay} overlay pixels, {inside} of them over the domain, {labels} of labels")
    ok &= overlay > 1000 and inside == 0 and labels > 60
    if cam != 0:
        continue
    col = int(round((x0 + x1) / 2))
    qmax = max(q for q, _, _ in cells)
    for target in (0.0, 0.5, qmax):
        near = [(abs(q - target), q, sx, sy) for q, sx, sy in cells if abs(q - target) < 0.01]
        if not near:
            print(f"  no cell of the slice holds {target:.3f}"); ok = False; continue
        _, q, sx, sy = min(near)
        c, r = px(sx, sy)
        slice_colour = mean(on, int(c), int(r))
        row = min(max(int(bottom - q * (bottom - top)), int(top)), int(bottom) - 1)
        legend = mean(on, col, row, 0)
        inward = mean(on, col, row + (1 if q > 0.5 else -1), 0)
        limit = 10 + dist(legend, inward)
        d = dist(slice_colour, legend)
        print(f"  field {q:.3f}: slice {tuple(round(v) for v in slice_colour)} at ({c:.0f},{r:.0f}), legend "
              f"{tuple(round(v) for v in legend)} at row {row}: differ by {d:.0f} (at most {limit:.0f})")
        ok &= d <= limit
sys.exit(0 if ok else 1)
PY
echo "PASS"
