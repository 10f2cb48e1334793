"""Listing 9's isosurface of a DensField, end to end: where POV-Ray's trace() finds the surface against the
exact level set, per precision and interpolation, against POV-Ray's time.

The field is densfield.py's shear layer, tanh((y - s(x, z)) / DELTA) on SHEAR_N^3 cells: its level 0 is the
wavy plane y = s(x, z), known exactly. bench_field_source streams it from 2 MPI ranks through the adaptor to
`povstream serve`; a resource appended to Globals.inc (`resource { file iso.inc; append; }`, as the canal demo
adds Listing 9) declares Listing 9's isosurface of FIELD_DENS0 at threshold 0, and POV-Ray traces RAYS rays
with trace() from both sides of the layer. The error of a ray is the distance along it between trace()'s hit
and the exact surface (the first root of y - s(x, z) on the ray), in cells.
"""
from __future__ import annotations

import time

import numpy as np

import common
from measures import densfield as df

TITLE = "Isosurfaces (Listing 9) end to end: trace() against the exact surface, against POV-Ray's time"
REPEATS = (2, 5)

RAYS = 400
Y_LO, Y_HI = 20.0, 44.0   # the contained_by box across the layer (lattice y, inside SHEAR_BOX), rays start inside


def max_gradient() -> float:
    """The exact field's largest |grad f| = (1/DELTA) sqrt(1 + |grad s|^2) (at f = 0), on a fine grid."""
    x, z = np.meshgrid(np.linspace(0, df.SHEAR_N, 801), np.linspace(0, df.SHEAR_N, 801))
    h = 1e-4
    sx = (df.shear_midplane(x + h, z) - df.shear_midplane(x - h, z)) / (2 * h)
    sz = (df.shear_midplane(x, z + h) - df.shear_midplane(x, z - h)) / (2 * h)
    return float(np.sqrt(1 + sx ** 2 + sz ** 2).max() / df.DELTA)


def rays(seed=9):
    """Starts and unit directions (lattice x, y, z): half upwards from y = Y_LO + 1, half downwards from
    Y_HI - 1, tilted by up to 0.3 in x and z; and the exact distance to the first crossing of y = s(x, z)."""
    rng = np.random.default_rng(seed)
    n = RAYS
    (x0, _, z0), (x1, _, z1) = df.SHEAR_BOX
    # 6 cells from the box's x and z faces: a ray moves at most 0.3 * 16 / 1.04 < 5 cells sideways
    start = np.column_stack([rng.uniform(x0 + 6, x1 - 6, n), np.where(np.arange(n) % 2, Y_HI - 1, Y_LO + 1),
                             rng.uniform(z0 + 6, z1 - 6, n)])
    d = np.column_stack([rng.uniform(-0.3, 0.3, n), np.where(np.arange(n) % 2, -1.0, 1.0), rng.uniform(-0.3, 0.3, n)])
    d /= np.linalg.norm(d, axis=1)[:, None]
    t = np.arange(0, Y_HI - Y_LO, 0.002)
    exact = np.empty(n)
    for k in range(n):
        p = start[k] + t[:, None] * d[k]
        g = p[:, 1] - df.shear_midplane(p[:, 0], p[:, 2])
        sign = np.sign(g[0])
        j = int(np.argmax(np.sign(g) != sign))
        if j == 0:
            raise common.MeasureError(f"isosurface ray {k} never crosses the exact surface: the rays are wrong")
        a, b = t[j - 1], t[j]
        for _ in range(60):
            m = 0.5 * (a + b)
            pm = start[k] + m * d[k]
            if np.sign(pm[1] - df.shear_midplane(pm[0], pm[2])) == sign:
                a = m
            else:
                b = m
        exact[k] = 0.5 * (a + b)
    return start, d, exact


def iso_inc(grad: float) -> str:
    (x0, _, z0), (x1, _, z1) = df.SHEAR_BOX
    # Listing 9, declared so that trace() can name it, on the shear layer's mid-level; POV-Ray <x, z, y>
    return ("// Listing 9's isosurface on the shear layer's level 0 (bench/report/measures/isosurface.py)\n"
            "#declare Iso = isosurface {\n"
            "   function { FIELD_DENS0(x,y,z) }\n"
            "   threshold 0\n"
            f"   max_gradient {grad:.6g}\n"
            f"   contained_by {{ box{{<{x0},{z0},{Y_LO:g}>,<{x1 - 1},{z1 - 1},{Y_HI:g}>}} }}\n"
            "   open\n"
            "   texture{ pigment{ rgbt <0.9,0.0,0,0.1> } }\n"
            "   finish { phong 0.7 phong_size 20 }\n"
            "   no_shadow\n"
            "}\n"
            "object { Iso }\n")


def trace_probe(ctx, out, timestep, start, d, what):
    lines = ['#include "Globals.inc"', '#fopen out "trace.txt" write']
    for s, v in zip(start, d):
        lines.append(f"#declare N = <0,0,0>;\n#declare P = trace(Iso, <{s[0]:.17g}, {s[2]:.17g}, {s[1]:.17g}>, "
                     f"<{v[0]:.17g}, {v[2]:.17g}, {v[1]:.17g}>, N);\n"
                     '#write (out, vlength(N), " ", str(P.x,0,12), " ", str(P.y,0,12), " ", str(P.z,0,12), "\\n")')
    lines += ["#fclose out", "camera { location <0, 0, -10> look_at <0, 0, 0> }", ""]
    (out / "trace.pov").write_text("\n".join(lines))
    log = df.povray(ctx, out, "trace.pov", timestep, what=what)
    got = np.array([float(v) for v in (out / "trace.txt").read_text().split()]).reshape(-1, 4)
    if len(got) != len(start):
        raise common.MeasureError(f"{what}: POV-Ray wrote {len(got)} hits for {len(start)} rays")
    hit = got[:, 0] > 0.5
    pts = got[:, [1, 3, 2]]  # POV-Ray <x, z, y> -> lattice
    t = np.einsum("ij,ij->i", pts - start, d)
    return hit, t, log


def run(ctx) -> dict:
    t0 = time.monotonic()
    work = ctx.mkdtemp("iso-field-")
    vol = df.shear_volume()
    raw = work / "shear.raw"
    vol.astype("<f8").tofile(raw)
    lo3, hi3 = df.SHEAR_BOX
    case = {"vol": vol, "box_lo": lo3, "box_hi": hi3, "dims": (df.SHEAR_N,) * 3}
    box = f"x L {lo3[0]}..{hi3[0]}; y L {lo3[1]}..{hi3[1]}; z L {lo3[2]}..{hi3[2]};"
    lo, hi = -1.0, 1.0  # the field's bounds, as densfield.py's shear case
    grad = 1.1 * max_gradient()
    (work / "iso.inc").write_text(iso_inc(grad))
    start, d, exact = rays()
    n = df.SHEAR_N
    cam = (f"camera {{ position L <{n / 2},{-0.6 * n},{1.3 * n}>; lookAt L <{n / 2},{n / 2},{n / 2}>;"
           f" pointlight {{ position L <{n / 2},{-0.6 * n},{1.3 * n}>; }} }}")
    extra = (f"  resource {{ file {work / 'iso.inc'}; append; }}\n"
             "  PovVisType { id 6; texture pigment{ rgbt 1.0 }; no_shadow; hollow; }\n")
    configs = [(p, i) for p in df.PRECISIONS for i in df.INTERPOLATIONS]
    # One server run per setting (its time is the DensField measure's); the renders are then repeated on
    # the kept outputs, interleaved over the settings.
    outs, results = {}, {}
    for p, i in configs:
        key = f"iso-p{p}-i{i}"
        s = df.stream(ctx, ctx.tmp / key, df.densfield_prm(box, lo, hi, p, i, cam, extra), raw, case["dims"], 2)
        outs[(p, i)] = s
        hit, t, _ = trace_probe(ctx, s["out"], s["last"], start, d, key)
        e = np.abs(t - exact)[hit]
        results[(p, i)] = {
            "case": f"p{p} i{i}", "precision": p, "interpolation": i, "rays": RAYS, "hits": int(hit.sum()),
            "max": float(e.max()) if e.size else None, "rms": float(np.sqrt(np.mean(e ** 2))) if e.size else None,
            "median": float(np.median(e)) if e.size else None}
    timing = {k: {"parse": [], "trace": []} for k in configs}
    for (p, i), r in common.interleaved(configs, ctx.repeats, seed=9):
        key = f"iso-p{p}-i{i}"
        s = outs[(p, i)]
        log = df.povray(ctx, s["out"], "Cam0.pov", s["last"], df.RENDER_SIZE, threads=1, what=key)
        timing[(p, i)]["parse"].append(df.pov_seconds(log, "Parse"))
        timing[(p, i)]["trace"].append(df.pov_seconds(log, "Trace"))
        ctx.note(f"{key} run {r + 1}: parse {timing[(p, i)]['parse'][-1]:.3f} s, trace {timing[(p, i)]['trace'][-1]:.3f} s")
    rows = []
    for k in configs:
        row = dict(results[k])
        row["parse_s"] = common.spread(timing[k]["parse"])
        row["trace_s"] = common.spread(timing[k]["trace"])
        rows.append(row)
    wall = time.monotonic() - t0
    ctx.note(f"isosurface: {wall:.1f} s")
    return {"rows": rows, "max_gradient": grad, "rays": RAYS, "shear_n": df.SHEAR_N, "delta": df.DELTA,
            "render_size": list(df.RENDER_SIZE)}


def plots(data, env, out):
    rows = data["rows"]
    fig, ax = common.figure("Isosurface (Listing 9): trace() against the exact surface, against render time",
                            f"POV-Ray trace time, {data['render_size'][0]}x{data['render_size'][1]}, 1 thread [s]",
                            "distance along the ray to the exact surface [cells]", logx=True, logy=True)
    for i in df.INTERPOLATIONS:
        sel = sorted((r for r in rows if r["interpolation"] == i and r["max"]), key=lambda r: r["precision"])
        if not sel:
            continue
        xs = [r["trace_s"]["median"] for r in sel]
        xerr = [[r["trace_s"]["median"] - r["trace_s"]["p10"] for r in sel],
                [r["trace_s"]["p90"] - r["trace_s"]["median"] for r in sel]]
        for key, ls, mk in (("max", "-", "o"), ("rms", ":", "^")):
            ys = [max(r[key], 1e-6) for r in sel]
            ax.errorbar(xs, ys, xerr=xerr, color=df.COLOURS[i], ls=ls, marker=mk, capsize=3,
                        label=f"interpolation {i} ({df.INTERP_NAME[i]}), {key}")
            if key == "max":
                for x, y, r in zip(xs, ys, sel):
                    ax.annotate(f"p{r['precision']}", (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7,
                                color=df.COLOURS[i])
    ax.legend(fontsize=7)
    n = rows[0]["trace_s"]["n"]
    return [(common.save(fig, env, out, "isosurface_error_time.png", f"bars: p10..p90 over {n} runs"),
             "Isosurface position from trace() against the exact surface, per precision and interpolation, against "
             "POV-Ray's render time")]


def _e(x):
    return "n/a" if x is None else common.sig(x, 2)


def blocks(data):
    rows = data["rows"]
    table = common.md_table(
        ["p", "interpolation", "rays hit", "max [cells]", "RMS [cells]", "median [cells]", "parse ms", "trace ms"],
        [[r["precision"], f"{r['interpolation']} {df.INTERP_NAME[r['interpolation']]}", f"{r['hits']}/{r['rays']}",
          _e(r["max"]), _e(r["rms"]), _e(r["median"]), common.fmt_spread(r["parse_s"], scale=1e3),
          common.fmt_spread(r["trace_s"], scale=1e3)] for r in rows])
    return {"table": table + "\n\n" + _how(data), "reading": reading(data)}


def _how(data):
    return (f"{data['rays']} rays through the shear layer tanh((y - s(x,z))/{common.sig(data['delta'], 2)}) on "
            f"{data['shear_n']}^3 cells, Listing 9's isosurface at threshold 0 with max_gradient "
            f"{common.sig(data['max_gradient'], 3)} (1.1 times the exact field's); distance along the ray between "
            f"trace()'s hit and the exact surface. Times: POV-Ray's Parse and Trace Time of Cam0.pov at "
            f"{data['render_size'][0]}x{data['render_size'][1]}, 1 thread, median (min..max) over "
            f"{data['rows'][0]['trace_s']['n']} runs.")


def reading(data) -> str:
    rows = data["rows"]

    def row(p, i):
        return next(r for r in rows if r["precision"] == p and r["interpolation"] == i)

    out = []
    for i in df.INTERPOLATIONS:
        r1, r4 = row(1, i), row(4, i)
        out.append(f"- interpolation {i} ({df.INTERP_NAME[i]}): largest distance {_e(r4['max'])} cells with p = 4 "
                   f"(median {_e(r4['median'])}), {_e(r1['max'])} with p = 1; {r4['hits']}/{r4['rays']} rays hit; "
                   f"trace {common.sig(r4['trace_s']['median'], 2)} s at p = 4.")
    false = [r for r in rows if r["max"] is not None and r["max"] > 1]
    if false:
        out.append("- trace() stops more than a cell before the surface with " + ", ".join(
            f"p = {r['precision']}, interpolation {r['interpolation']} ({_e(r['max'])} cells)" for r in false)
            + ": false sheets where the tricubic values wrap around at the top of the range (see the DensField "
            "measure).")
    good = [r for r in rows if r not in false and r["max"] is not None and r["hits"] == r["rays"]]
    if good:
        best = min(good, key=lambda r: (r["max"], r["trace_s"]["median"]))
        # the cheapest setting within twice the best: more bytes buy no visible position
        cheap = min((r for r in good if r["max"] <= 2 * best["max"]),
                    key=lambda r: (r["precision"], r["trace_s"]["median"]))
        out.append(f"- The surface is closest with p = {best['precision']}, interpolation {best['interpolation']} "
                   f"({_e(best['max'])} cells); p = {cheap['precision']}, interpolation {cheap['interpolation']} is "
                   f"within twice that ({_e(cheap['max'])} cells) at {common.sig(cheap['trace_s']['median'], 2)} s: "
                   "the choice for placing a surface by eye. Interpolation 0 puts it on the cell faces.")
    return "\n".join(out)


def section(data):
    how = ("The shear layer streamed through the adaptor and `povstream serve` as in the DensField measure; a "
           "resource appended to Globals.inc holds Listing 9's isosurface of FIELD_DENS0, and POV-Ray's trace() "
           "finds the surface along each ray. A run counts only when every frame was delivered, none rejected, "
           "dropped or incomplete, and POV-Ray exited 0.")
    return how + "\n\n" + reading(data) + "\n\n" + _how(data)
