"""The marching-cubes mesh simplified within a distance bound (quadric edge collapse, povstream::mesh::simplify):
triangles kept and the distance MEASURED both ways against the bound, POV-Ray's parse time and peak memory
for the simplified include, and the picture: the same view rendered unsimplified and simplified, compared
pixel by pixel, to find the largest bound whose picture does not differ."""
from __future__ import annotations

import json
import re
import time

import common

TITLE = "Mesh simplification: triangles, distance error and POV-Ray's parse time"
REPEATS = (1, 3)
BETWEEN_RUNS = 1.5  # timed figures of two runs agree within this factor
VARIES = {"wall_s", "mesh_s"}  # single wall-clock timings

# Indistinguishable: at most this fraction of the pixels differs by more than LEVELS (of 255) in a channel.
LEVELS = 8
FRACTION = 0.001
W, H = 640, 480

SCENE = """#version 3.7;
global_settings {{ assumed_gamma 1.0 }}
camera {{ location <{cx},{cy},{cz}> look_at <{c},{c},{c}> angle 38 }}
light_source {{ <{lx},{ly},{lz}> color rgb 1 }}
light_source {{ <{c},{c},{c}> + <-2,1,-1>*{n} color rgb 0.35 shadowless }}
background {{ color rgb <0.15,0.18,0.22> }}
object {{ #include "{inc}" pigment {{ color rgb <0.85,0.62,0.35> }} finish {{ diffuse 0.75 specular 0.3 roughness 0.02 }} }}
"""


def _cases(quick: bool):
    if quick:
        return [("sphere", 64, [0, 0.05, 0.25, 1.0]), ("gyroid", 48, [0, 0.05, 0.25, 1.0])]
    return [("sphere", 128, [0, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0]),
            ("gyroid", 80, [0, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0])]


def _scene(path, inc, n):
    c = n / 2
    path.write_text(SCENE.format(c=c, n=n, cx=c + 1.0 * n, cy=c + 1.25 * n, cz=c - 1.7 * n,
                                 lx=c + 3 * n, ly=c + 5 * n, lz=c - 4 * n, inc=inc))


def _povray(ctx, pov, png):
    """One render: parse and trace seconds from POV-Ray's statistics, peak resident memory from time(1)."""
    p = ctx.run(["/usr/bin/time", "-f", "maxrss_kib %M", "povray", f"+I{pov.name}", f"+O{png.name}",
                 f"+W{W}", f"+H{H}", "-D", "+WT1", "-V", "+FN"], cwd=pov.parent)
    out = p.stdout + p.stderr
    parse = re.search(r"Parse Time:.*?\(([\d.]+) seconds\)", out)
    trace = re.search(r"Trace Time:.*?\(([\d.]+) seconds\)", out)
    rss = re.search(r"maxrss_kib (\d+)", out)
    if not (parse and trace and rss) or "Parse Error" in out or not png.exists():
        raise common.MeasureError(f"povray on {pov}: no statistics or no image:\n{out[-2000:]}")
    return float(parse.group(1)), float(trace.group(1)), int(rss.group(1)) * 1024


def _compare(a_png, b_png):
    import matplotlib.image as mpimg
    import numpy as np
    a = (mpimg.imread(a_png)[..., :3] * 255).round().astype(np.int16)
    b = (mpimg.imread(b_png)[..., :3] * 255).round().astype(np.int16)
    d = np.abs(a - b).max(axis=2)
    return {"max": int(d.max()), "mean": float(np.abs(a - b).mean()),
            "fraction_over": float((d > LEVELS).mean())}


def run(ctx) -> dict:
    t_start = time.perf_counter()
    exe = ctx.bin / "bench_simplify"
    if not exe.exists():
        raise common.MeasureError(f"{exe} is missing: build the bench_simplify target")
    results = []
    for field, n, bounds in _cases(ctx.quick):
        d = ctx.mkdtemp(f"simplify_{field}_")
        ctx.note(f"{field} {n}^3: simplify within {bounds}")
        cmd = [exe, "--field", field, "--n", n, "--bounds", ",".join(str(b) for b in bounds), "--out-dir", d]
        if field == "gyroid":
            cmd += ["--periods", n / 32]
        p = ctx.run(cmd)
        rows = [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]
        if len(rows) != len(bounds):
            raise common.MeasureError(f"bench_simplify printed {len(rows)} results for {len(bounds)} bounds")
        for r in rows:
            b = r["bound"]
            # The bound is a promise of the code; the measured distances must keep it.
            if b > 0 and max(r["input_to_output"], r["output_to_input"]) > b * (1 + 1e-6):
                raise common.MeasureError(f"{field} bound {b}: measured distance {r['input_to_output']}, "
                                          f"{r['output_to_input']} beyond the bound")
            r["simplify_s"] = common.spread([r["simplify_s"]])
            r["pov"] = d / f"{field}_{b}.pov"
            _scene(r["pov"], f"{field}_{b:g}.inc", n)
        results.append((field, n, rows, d))
    # Renders, interleaved over every (field, bound) case.
    cases = [(fi, k) for fi, (_, _, rows, _) in enumerate(results) for k in range(len(rows))]
    times = {c: ([], [], []) for c in cases}
    for (fi, k), rep in common.interleaved(cases, ctx.repeats):
        r = results[fi][2][k]
        png = r["pov"].with_suffix(".png")
        parse, trace, rss = _povray(ctx, r["pov"], png)
        for lst, v in zip(times[(fi, k)], (parse, trace, rss)):
            lst.append(v)
    data = {"levels": LEVELS, "fraction": FRACTION, "width": W, "height": H, "fields": []}
    for fi, (field, n, rows, d) in enumerate(results):
        ref = rows[0]["pov"].with_suffix(".png")
        out_rows = []
        for k, r in enumerate(rows):
            parse, trace, rss = times[(fi, k)]
            pix = _compare(ref, r["pov"].with_suffix(".png"))
            out_rows.append({"bound": r["bound"], "triangles": r["triangles"], "vertices": r["vertices"],
                             "input_to_output": r["input_to_output"], "output_to_input": r["output_to_input"],
                             "simplify_s": r["simplify_s"], "parse_s": common.spread(parse),
                             "trace_s": common.spread(trace), "peak_rss": common.spread(rss), "pixels": pix})
        data["fields"].append({"field": field, "n": n, "triangles_in": rows[0]["triangles_in"],
                               "mesh_s": rows[0]["mesh_s"], "rows": out_rows})
    data["wall_s"] = time.perf_counter() - t_start
    ctx.note(f"simplify: {data['wall_s']:.0f} s")
    return data


def _label(f):
    return f"{f['field']} {f['n']}³"


def pick(f, levels_fraction):
    """The largest bound whose picture is indistinguishable from the unsimplified one."""
    best = None
    for r in sorted(f["rows"], key=lambda r: r["bound"]):
        if r["bound"] == 0:
            continue
        if r["pixels"]["fraction_over"] <= levels_fraction:
            best = r
        else:
            break
    return best


def plots(data, env, out):
    names = []
    fig, ax = common.figure("Triangles kept against the distance bound", "bound (cells)", "triangles",
                            logx=True, logy=True)
    for f in data["fields"]:
        rows = [r for r in f["rows"] if r["bound"] > 0]
        ax.plot([r["bound"] for r in rows], [r["triangles"] for r in rows], marker="o", label=_label(f))
        ax.axhline(f["triangles_in"], ls=":", color=ax.lines[-1].get_color(), alpha=0.6)
    ax.legend(title="dotted: unsimplified")
    names.append((common.save(fig, env, out, "simplify_triangles.png", "deterministic (one run)"),
                  "Triangles kept against the bound (both axes log)."))

    fig, ax = common.figure("POV-Ray's parse time against triangles", "triangles", "parse time (s)",
                            logx=True, logy=True)
    for f in data["fields"]:
        rows = sorted(f["rows"], key=lambda r: r["triangles"])
        common.errorbar(ax, [r["triangles"] for r in rows], [r["parse_s"] for r in rows], _label(f))
    ax.legend()
    names.append((common.save(fig, env, out, "simplify_parse.png",
                              f"bars: p10..p90 over {data['fields'][0]['rows'][0]['parse_s']['n']} runs"),
                  "POV-Ray's parse time of the include against its triangles, every bound of both volumes."))

    fig, ax = common.figure(f"Picture error against the bound ({data['width']}×{data['height']})",
                            "bound (cells)", "pixel difference (levels of 255)", logx=True, logy=True)
    for f in data["fields"]:
        rows = [r for r in f["rows"] if r["bound"] > 0]
        xs = [r["bound"] for r in rows]
        line, = ax.plot(xs, [max(r["pixels"]["mean"], 1e-3) for r in rows], marker="o", label=f"{_label(f)} mean")
        ax.plot(xs, [max(r["pixels"]["max"], 1e-3) for r in rows], marker="^", ls="--", color=line.get_color(),
                label=f"{_label(f)} max")
        ax.plot(xs, [max(r["pixels"]["fraction_over"] * 100, 1e-3) for r in rows], marker="s", ls=":",
                color=line.get_color(), label=f"{_label(f)} % pixels > {data['levels']}")
    ax.legend(fontsize=7)
    names.append((common.save(fig, env, out, "simplify_pixels.png", "deterministic (one render per bound)"),
                  f"The simplified picture against the unsimplified one: mean and max difference, and the share "
                  f"of pixels differing by more than {data['levels']} levels."))
    return names


def blocks(data):
    rows = []
    for f in data["fields"]:
        for r in f["rows"]:
            rows.append([_label(f), common.sig(r["bound"]) if r["bound"] else "off", r["triangles"],
                         common.sig(max(r["input_to_output"], r["output_to_input"])) if r["bound"] else "0",
                         common.fmt_spread(r["simplify_s"]), common.fmt_spread(r["parse_s"]),
                         common.fmt_bytes(r["peak_rss"]["median"]),
                         f"{common.sig(r['pixels']['mean'])} / {r['pixels']['max']} / "
                         f"{common.sig(100 * r['pixels']['fraction_over'])} %"])
    table = common.md_table(["volume", "bound (cells)", "triangles", "measured distance (cells)", "simplify (s)",
                             "POV-Ray parse (s)", "peak memory", f"pixels: mean / max / % > {data['levels']}"],
                            rows)
    return {"table": table, "choice": _choice(data)}


def _choice(data):
    out = []
    for f in data["fields"]:
        best = pick(f, data["fraction"])
        base = f["rows"][0]
        if best is None:
            out.append(f"{_label(f)}: every bound measured changes the picture (more than "
                       f"{common.sig(100 * data['fraction'])} % of pixels by more than {data['levels']} levels).")
            continue
        out.append(f"{_label(f)}: bound {common.sig(best['bound'])} cells keeps the picture "
                   f"({common.sig(100 * best['pixels']['fraction_over'])} % of pixels beyond {data['levels']} levels) "
                   f"with {best['triangles']} of {base['triangles']} triangles "
                   f"({common.sig(base['triangles'] / best['triangles'])}× fewer); POV-Ray parses it in "
                   f"{common.fmt_spread(best['parse_s'])} s instead of {common.fmt_spread(base['parse_s'])} s.")
    return "\n".join(f"- {line}" for line in out)


def section(data):
    f0 = data["fields"]
    per_tri = []
    for f in f0:
        base = f["rows"][0]
        per_tri.append(f"{_label(f)} {common.sig(1e6 * base['parse_s']['median'] / base['triangles'])} µs")
    return (
        "`bench_simplify` meshes a sphere SDF and a gyroid, simplifies each within several bounds and measures the "
        "distance both ways (every input vertex to the simplified surface, a grid of points on every simplified "
        "triangle to the input); POV-Ray then renders each include in the same view at "
        f"{data['width']}×{data['height']} (one thread), its statistics giving the parse time, time(1) the peak "
        "memory. A picture counts as unchanged when at most "
        f"{common.sig(100 * data['fraction'])} % of its pixels differ from the unsimplified one by more than "
        f"{data['levels']} levels.\n\n"
        f"POV-Ray's parse costs per triangle ({', '.join(per_tri)} per triangle unsimplified), so the parse time "
        "falls with the triangles. The largest bound whose picture is unchanged:\n\n" + _choice(data) + "\n\n"
        + _cost(data) + "\n")


def _cost(data):
    """What the simplification costs against the parse time it saves, at the chosen bound."""
    parts, ratios = [], []
    for f in data["fields"]:
        best = pick(f, data["fraction"])
        if best is None:
            continue
        saved = f["rows"][0]["parse_s"]["median"] - best["parse_s"]["median"]
        if saved > 0:
            ratios.append(best["simplify_s"]["median"] / saved)
            parts.append(f"{_label(f)} {common.sig(ratios[-1])}×")
    if not parts:
        return ""
    text = f"At that bound, simplifying costs {', '.join(parts)} the parse time it saves per render"
    if min(ratios) > 1:
        text += (": it pays when one include is parsed many times (several views, re-renders of a frame) or when "
                 "POV-Ray's memory is the limit, not for one render per frame")
    return text + "."

