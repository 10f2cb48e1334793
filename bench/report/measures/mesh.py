"""Marching cubes: accuracy against h^2/8R, time against cells against vtkFlyingEdges3D, the whole process
(raw volume in, mesh2 include out) against VTK plus a %g writer, and the digits the mesh2 writer writes.

  accuracy  bench_mesh_accuracy --convergence: an exact SDF sphere (R = 0.4 of the box) and a gyroid
            (2 periods across the box) sampled in float32 on n^3 grids; every vertex's distance to the exact
            surface (a Newton projection on the analytic field) against h^2/8R (R the smallest radius of
            curvature on the surface), and the gradient normals' angle to the exact normals.
  cells     bench_mesh --json: the extraction alone (into memory), povstream::mesh with 1 and 2 threads and
            vtkFlyingEdges3D with 1 and 2 threads, normals on, the meshers taking turns.
  process   a user's run on one core: `povstream mesh --threads 1` against `bench_mesh --vtk-inc` (VTK's
            vtkFlyingEdges3D on one thread, then fprintf("%g") of vertices, normals and faces), each a whole
            process reading the raw 256^3 float32 volume and writing the include; wall and CPU time.
  digits    `povstream mesh --digits D` on the same volumes: the include read back as POV-Ray holds it
            (single precision) by bench_mesh_accuracy --inc: rounding error against the mesh in memory and
            distance to the exact surface; bytes; the process's time; POV-Ray's own Parse Time of the sphere's
            include (a 16x16 render of a scene holding only it, one render thread).
"""
from __future__ import annotations

import json
import math
import re
import resource
import shutil
import time
from pathlib import Path

import common

TITLE = "Marching cubes: accuracy against h²/8R, time against VTK, digits written against error and cost"
REPEATS = (3, 5)
VARIES = {"measure_seconds"}  # the measure's own wall time

N = 256                                    # the whole-process volumes (issue 21's 256^3 gyroid and sphere)
VOLUMES = ("gyroid", "sphere")
CONV_SIZES = {True: [16, 32, 64, 128], False: [16, 32, 64, 128, 256]}
CELL_SIZES = {True: [32, 64, 128], False: [32, 64, 128, 256]}
DIGITS = {True: [2, 3, 4, 5, 6], False: [1, 2, 3, 4, 5, 6, 7]}
PARSE_DIGITS = {True: [2, 4, 6], False: [1, 2, 3, 4, 5, 6, 7]}
DIGIT_REPEATS = {True: 2, False: 3}
PARSE_REPEATS = {True: 1, False: 3}
TARGET = 1.5                               # issue 21: the whole process >= 1.5x VTK plus the %g writer
WELL_BELOW = 0.1                           # the default's rounding error: at most this share of MC's own

MESHERS = [("povstream::mesh", 1), ("povstream::mesh", 2), ("vtkFlyingEdges3D", 1), ("vtkFlyingEdges3D", 2)]


def _json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(ctx, cmd) -> tuple[float, float, object]:
    """Wall and CPU seconds (user + system) of one process."""
    c0 = _cpu_children()
    wall, p = ctx.time(cmd)
    return wall, _cpu_children() - c0, p


def _default_digits(ctx) -> int:
    """The writer's default, as `povstream mesh --help` states it (kDefaultDigits)."""
    out = ctx.run([ctx.bin / "povstream", "mesh", "--help"]).stdout
    m = re.search(r"--digits\s+INT\S*=(\d+)", out)
    if not m:
        raise common.MeasureError(f"povstream mesh --help names no --digits default:\n{out}")
    return int(m[1])


def _parse_time(ctx, inc: Path, work: Path) -> tuple[float, float]:
    """POV-Ray's own Parse Time (seconds) of a scene holding only `inc`, and the process's CPU time."""
    scene = work / "parse.pov"
    scene.write_text('#version 3.7;\nglobal_settings { assumed_gamma 1 }\n'
                     f'camera {{ location <{N / 2}, {N / 2}, {-N}> look_at <{N / 2}, {N / 2}, {N / 2}> }}\n'
                     f'light_source {{ <0, {4 * N}, {-4 * N}> rgb 1 }}\n'
                     f'object {{ #include "{inc}" pigment {{ rgb 1 }} }}\n')
    wall, cpu, p = _timed(ctx, ["povray", f"+I{scene}", "+O/dev/null", "+W16", "+H16", "-D", "+WT1"])
    log = p.stdout + p.stderr
    if "Parse Error" in log or "Fatal error" in log:
        raise common.MeasureError(f"povray failed on {inc}:\n{log[-2000:]}")
    m = re.search(r"Parse Time:.*\(([0-9.]+) seconds\)", log)
    if not m:
        raise common.MeasureError(f"povray printed no Parse Time for {inc}:\n{log[-2000:]}")
    return float(m[1]), cpu


def _slope(xs, ys) -> float:
    """Least-squares slope of log(y) against log(x)."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


# ---------------------------------------------------------------------------------------------------- run

def run(ctx) -> dict:
    t_start = time.time()
    for b in ("bench_mesh", "bench_mesh_accuracy", "povstream"):
        if not (ctx.bin / b).exists():
            raise common.Skip(f"{ctx.bin / b} is missing (cmake --build {ctx.build} --target {b})")
    if not shutil.which("povray"):
        raise common.Skip("povray is not on PATH (POV-Ray's parse time is part of this measure)")
    probe = ctx.run([ctx.bin / "bench_mesh", "--vtk-inc", "/dev/null", "/dev/null", "--sizes", "2"], check=False)
    if "built without VTK" in probe.stderr:
        raise common.Skip("bench_mesh was built without VTK (libvtk9-dev; POVSTREAM_WITH_VTK=1 "
                          "deploy/install-deps.sh, then reconfigure)")
    q = ctx.quick
    data: dict = {"n": N, "target": TARGET, "well_below": WELL_BELOW, "default_digits": _default_digits(ctx)}
    work = ctx.mkdtemp("mesh-")

    ctx.note("accuracy against grid size")
    sizes = ",".join(str(s) for s in CONV_SIZES[q])
    data["accuracy"] = _json_lines(ctx.run([ctx.bin / "bench_mesh_accuracy", "--convergence", sizes]).stdout)

    ctx.note("extraction time against cells (ours and VTK, 1 and 2 threads)")
    sizes = ",".join(str(s) for s in CELL_SIZES[q])
    rows = _json_lines(ctx.run([ctx.bin / "bench_mesh", "--json", "--sizes", sizes, "--reps", str(ctx.repeats),
                                "--threads", "2"]).stdout)
    data["cells"] = [{**{k: r[k] for k in ("field", "mesher", "n", "threads", "triangles", "vertices")},
                      "cells": r["n"] ** 3, "wall": common.spread(r["wall"]), "cpu": common.spread(r["cpu"])}
                     for r in rows]

    raws = {}
    for vol in VOLUMES:
        raws[vol] = work / f"{vol}.raw"
        ctx.run([ctx.bin / "bench_mesh", "--sizes", str(N), "--field", vol, "--raw", raws[vol]])

    def ours(vol, digits, out):
        return [ctx.bin / "povstream", "mesh", "--in", raws[vol], "--dims", f"{N},{N},{N}", "--iso", "0",
                "--threads", "1", "--digits", str(digits), "--out", out]

    ctx.note(f"whole process on one core, {N}³: povstream mesh against VTK + %g, {ctx.repeats} runs each")
    runs = {(vol, tool): {"wall": [], "cpu": []} for vol in VOLUMES for tool in ("povstream", "vtk")}
    ratios = {vol: {"wall": {}, "cpu": {}} for vol in VOLUMES}
    sizes_out, counts = {}, {}
    for (vol, tool), rep in common.interleaved(list(runs), ctx.repeats):
        out = work / f"{vol}.{tool}.inc"
        cmd = (ours(vol, data["default_digits"], out) if tool == "povstream"
               else [ctx.bin / "bench_mesh", "--vtk-inc", raws[vol], out, "--sizes", str(N), "--threads", "1"])
        wall, cpu, p = _timed(ctx, cmd)
        runs[(vol, tool)]["wall"].append(wall)
        runs[(vol, tool)]["cpu"].append(cpu)
        for k, v in (("wall", wall), ("cpu", cpu)):
            ratios[vol][k].setdefault(rep, {})[tool] = v
        sizes_out[(vol, tool)] = out.stat().st_size
        m = re.search(r"(\d+) vertices, (\d+) triangles", p.stdout)
        if not m:
            raise common.MeasureError(f"`{' '.join(map(str, cmd))}` printed no counts:\n{p.stdout}")
        counts[(vol, tool)] = (int(m[1]), int(m[2]))
    # VTK's include, for its vertices' error and POV-Ray's parse of it (the sphere's).
    vtk_err = {}
    for vol in VOLUMES:
        vtk_err[vol] = _json_lines(ctx.run([ctx.bin / "bench_mesh_accuracy", "--inc", work / f"{vol}.vtk.inc",
                                            "--field", vol, "--n", str(N)]).stdout)[0]
    vtk_parse = [_parse_time(ctx, work / "sphere.vtk.inc", work) for _ in range(PARSE_REPEATS[q])]
    for vol in VOLUMES:
        (work / f"{vol}.vtk.inc").unlink()
    data["process"] = []
    for vol in VOLUMES:
        row = {"volume": vol}
        for tool in ("povstream", "vtk"):
            row[tool] = {"wall": common.spread(runs[(vol, tool)]["wall"]),
                         "cpu": common.spread(runs[(vol, tool)]["cpu"]),
                         "bytes": sizes_out[(vol, tool)], "vertices": counts[(vol, tool)][0],
                         "triangles": counts[(vol, tool)][1]}
        # VTK's time over povstream's in the same repetition (interleaved: the same phase of the machine).
        for k in ("wall", "cpu"):
            row[f"speedup_{k}"] = common.spread([r["vtk"] / r["povstream"] for r in ratios[vol][k].values()])
        row["vtk_max_dist"] = vtk_err[vol]["max_dist"]
        row["vtk_rms_dist"] = vtk_err[vol]["rms_dist"]
        data["process"].append(row)
    data["vtk_sphere_parse"] = common.spread([p for p, _ in vtk_parse])
    data["vtk_sphere_parse_cpu"] = common.spread([c for _, c in vtk_parse])

    ctx.note(f"digits {DIGITS[q]}: error, bytes, povstream mesh time; POV-Ray's parse of the sphere")
    dig: dict = {}
    cases = [(vol, d) for vol in VOLUMES for d in DIGITS[q]]
    for (vol, d), _rep in common.interleaved(cases, DIGIT_REPEATS[q], seed=2):
        out = work / f"{vol}.d{d}.inc"
        wall, cpu, _ = _timed(ctx, ours(vol, d, out))
        e = dig.setdefault((vol, d), {"volume": vol, "digits": d, "wall": [], "cpu": []})
        e["wall"].append(wall)
        e["cpu"].append(cpu)
        e["bytes"] = out.stat().st_size
        if "errors" not in e:
            e["errors"] = _json_lines(ctx.run([ctx.bin / "bench_mesh_accuracy", "--inc", out, "--field", vol,
                                               "--n", str(N)]).stdout)[0]
            if not e["errors"]["same_vertices"]:
                raise common.MeasureError(f"{out}: {e['errors']['vertices']} vertices read back, not the mesh's")
        if vol == "sphere" and d in PARSE_DIGITS[q] and "parse" not in e:
            pr = [_parse_time(ctx, out, work) for _ in range(PARSE_REPEATS[q])]
            e["parse"] = common.spread([p for p, _ in pr])
            e["parse_cpu"] = common.spread([c for _, c in pr])
        if vol == "gyroid":
            out.unlink()
    data["digits"] = []
    for (vol, d), e in sorted(dig.items(), key=lambda kv: (VOLUMES.index(kv[0][0]), kv[0][1])):
        err = e.pop("errors")
        e.update({k: err[k] for k in ("max_dist", "rms_dist", "round_max", "round_rms", "mesh_max_dist",
                                      "mesh_rms_dist", "max_normal_deg", "rms_normal_deg",
                                      "mesh_rms_normal_deg", "round_max_normal_deg")})
        e["wall"] = common.spread(e["wall"])
        e["cpu"] = common.spread(e["cpu"])
        data["digits"].append(e)
    data["measure_seconds"] = round(time.time() - t_start, 1)
    ctx.note(f"mesh: {data['measure_seconds']} s")
    return data


# ------------------------------------------------------------------------------------------------ reading

def _digits_word(n) -> str:
    return f"{n} digit{'' if n == 1 else 's'}"


def _process(data, vol):
    return next(r for r in data["process"] if r["volume"] == vol)


def _digit_rows(data, vol):
    return [r for r in data["digits"] if r["volume"] == vol]


def chosen_digits(data) -> int | None:
    """The fewest digits whose rounding (max, as POV-Ray holds the vertices) is at most WELL_BELOW of
    marching cubes' own max vertex error, on both volumes."""
    ok = None
    for d in sorted({r["digits"] for r in data["digits"]}):
        rows = [r for r in data["digits"] if r["digits"] == d]
        if all(r["round_max"] <= data["well_below"] * r["mesh_max_dist"] for r in rows):
            ok = d
            break
    return ok


def _fits(data):
    """Slopes over the three finest grids (the coarsest are not yet asymptotic): max vertex error (box
    units) and triangles against n; and the extraction's CPU time (ours, one thread: a loaded machine
    disturbs it less than the wall time) against cells over the two largest volumes, averaged over fields."""
    out = {}
    for field in ("sphere", "gyroid"):
        acc = sorted((a for a in data["accuracy"] if a["field"] == field), key=lambda a: a["n"])[-3:]
        out[f"{field}_err"] = _slope([a["n"] for a in acc], [a["max_dist"] / a["n"] for a in acc])
        out[f"{field}_tri"] = _slope([a["n"] for a in acc], [a["triangles"] for a in acc])
    slopes = []
    for field in ("gyroid", "sphere SDF"):
        c = sorted((r for r in data["cells"] if r["mesher"] == "povstream::mesh" and r["threads"] == 1
                    and r["field"] == field), key=lambda r: r["cells"])[-2:]
        slopes.append(_slope([r["cells"] for r in c], [r["cpu"]["median"] for r in c]))
    out["time"] = sum(slopes) / len(slopes)
    return out


# ------------------------------------------------------------------------------------------------- plots

COLORS = {"sphere": "#1f77b4", "gyroid": "#d62728"}


def plots(data, env, out):
    pics = []
    fig, ax = common.figure("Marching cubes: vertex distance to the exact surface", "grid size n (cells per edge)",
                            "distance / box edge", logx=True, logy=True)
    for field in ("sphere", "gyroid"):
        acc = [a for a in data["accuracy"] if a["field"] == field]
        ns = [a["n"] for a in acc]
        ax.plot(ns, [a["max_dist"] / a["n"] for a in acc], "o-", color=COLORS[field], label=f"{field}: max")
        ax.plot(ns, [a["rms_dist"] / a["n"] for a in acc], "s:", color=COLORS[field], label=f"{field}: RMS")
        ax.plot(ns, [a["bound"] / a["n"] for a in acc], "--", color=COLORS[field], alpha=0.6,
                label=f"{field}: bound h²/8R")
    ax.set_xscale("log", base=2)
    ax.legend(fontsize=8)
    pics.append((common.save(fig, env, out, "mesh_accuracy.png", "deterministic: one run"),
                 "Marching cubes' vertex error against grid size, with the h²/8R bound"))

    fig, ax = common.figure("Marching cubes: normal error (3x3x3 gradient)", "grid size n (cells per edge)",
                            "angle to the exact normal (degrees)", logx=True, logy=True)
    for field in ("sphere", "gyroid"):
        acc = [a for a in data["accuracy"] if a["field"] == field]
        ns = [a["n"] for a in acc]
        ax.plot(ns, [a["max_normal_deg"] for a in acc], "o-", color=COLORS[field], label=f"{field}: max")
        ax.plot(ns, [a["rms_normal_deg"] for a in acc], "s:", color=COLORS[field], label=f"{field}: RMS")
    ax.set_xscale("log", base=2)
    ax.legend(fontsize=8)
    pics.append((common.save(fig, env, out, "mesh_normals.png", "deterministic: one run"),
                 "Normal error against grid size"))

    fig, ax = common.figure("Extraction time against cells (normals on)", "cells", "seconds (median)",
                            logx=True, logy=True)
    styles = {("povstream::mesh", 1): ("#2ca02c", "o"), ("povstream::mesh", 2): ("#2ca02c", "^"),
              ("vtkFlyingEdges3D", 1): ("#7f7f7f", "o"), ("vtkFlyingEdges3D", 2): ("#7f7f7f", "^")}
    for field, ls in (("gyroid", "-"), ("sphere SDF", "--")):
        for mesher, th in MESHERS:
            rows = sorted((r for r in data["cells"] if r["field"] == field and r["mesher"] == mesher
                           and r["threads"] == th), key=lambda r: r["cells"])
            if not rows:
                continue
            color, marker = styles[(mesher, th)]
            eb = common.errorbar(ax, [r["cells"] for r in rows], [r["wall"] for r in rows],
                                 f"{field}: {mesher}, {th} thread{'s' if th > 1 else ''}", color=color,
                                 linestyle=ls)
            eb[0].set_marker(marker)
    ax.legend(fontsize=7)
    pics.append((common.save(fig, env, out, "mesh_time.png", f"bars: p10..p90 over {env['repeats']} runs"),
                 "Extraction time against cells: povstream::mesh against vtkFlyingEdges3D"))

    fig, ax = common.figure(f"Whole process on one core, {data['n']}³: raw volume in, mesh2 include out",
                            "", "wall seconds (median)")
    xs, labels = [], []
    for i, vol in enumerate(VOLUMES):
        r = _process(data, vol)
        for j, (tool, name, color) in enumerate((("povstream", "povstream mesh", "#2ca02c"),
                                                 ("vtk", "vtkFlyingEdges3D + %g", "#7f7f7f"))):
            s = r[tool]["wall"]
            x = 3 * i + j
            ax.bar(x, s["median"], color=color, label=name if i == 0 else None,
                   yerr=[[s["median"] - s["p10"]], [s["p90"] - s["median"]]], capsize=4)
            ax.text(x, s["p90"], f"{r[tool]['bytes'] / 1e6:.0f} MB", ha="center", va="bottom", fontsize=8)
            ax.plot([x], [r[tool]["cpu"]["median"]], "kx", label="CPU time (median)" if i == 0 and j == 0 else None)
        xs.append(3 * i + 0.5)
        labels.append(f"{vol}: {common.fmt_spread(r['speedup_wall'], 2)}×")
    ax.set_xticks(xs)
    ax.set_xticklabels(labels)
    ax.legend(fontsize=8)
    pics.append((common.save(fig, env, out, "mesh_process.png", f"bars: p10..p90 over {env['repeats']} runs; "
                             "labels: VTK's time over povstream's, median (min..max)"),
                 "The whole process as a user runs it: povstream mesh against VTK plus a %g writer"))

    fig, ax = common.figure(f"Digits written against vertex error ({data['n']}³)", "digits (decimals, cell units)",
                            "vertex error (cells)", logy=True)
    for vol in VOLUMES:
        rows = _digit_rows(data, vol)
        ds = [r["digits"] for r in rows]
        ax.plot(ds, [r["round_max"] for r in rows], "o-", color=COLORS[vol], label=f"{vol}: rounding, max")
        ax.plot(ds, [r["max_dist"] for r in rows], "s:", color=COLORS[vol],
                label=f"{vol}: distance to the exact surface, max")
        ax.axhline(rows[0]["mesh_max_dist"], color=COLORS[vol], alpha=0.5, linestyle="--",
                   label=f"{vol}: marching cubes' own, max")
    ax.axvline(data["default_digits"], color="black", alpha=0.3, label=f"default ({data['default_digits']})")
    ax.legend(fontsize=7)
    pics.append((common.save(fig, env, out, "mesh_digits_error.png", "deterministic: one run"),
                 "Vertex error as POV-Ray holds the include, against digits written"))

    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.2), dpi=110)
    titles = ("include size (MB)", "povstream mesh, one core (s)", "POV-Ray, sphere's include (s)")
    for a, t in zip(axes, titles):
        a.set_title(t, fontsize=10)
        a.set_xlabel("digits (decimals, cell units)")
        a.grid(True, alpha=0.25)
        a.axvline(data["default_digits"], color="black", alpha=0.3)
    for vol in VOLUMES:
        rows = _digit_rows(data, vol)
        ds = [r["digits"] for r in rows]
        axes[0].plot(ds, [r["bytes"] / 1e6 for r in rows], "o-", color=COLORS[vol], label=vol)
        common.errorbar(axes[1], ds, [r["wall"] for r in rows], f"{vol}: wall", color=COLORS[vol])
        axes[1].plot(ds, [r["cpu"]["median"] for r in rows], "x:", color=COLORS[vol], label=f"{vol}: CPU")
    axes[0].set_yscale("log")
    sp = [r for r in _digit_rows(data, "sphere") if "parse" in r]
    common.errorbar(axes[2], [r["digits"] for r in sp], [r["parse"] for r in sp], "Parse Time", color="#9467bd")
    axes[2].plot([r["digits"] for r in sp], [r["parse_cpu"]["median"] for r in sp], "x:", color="#9467bd",
                 label="CPU of the povray process")
    for a in axes[1:]:
        a.set_ylim(bottom=0)
    for a in axes:
        a.legend(fontsize=7)
    fig.suptitle(f"Digits written against bytes and time ({data['n']}³; grey line: the default)", fontsize=11)
    pics.append((common.save(fig, env, out, "mesh_digits_cost.png", "bars: p10..p90 over the runs stated in "
                             "REPORT.md; x: CPU time, median"),
                 "Include size, povstream mesh time and POV-Ray's parse time against digits written"))
    return pics


# ------------------------------------------------------------------------------------------------ blocks

def _process_table(data) -> str:
    rows = []
    for vol in VOLUMES:
        r = _process(data, vol)
        rows.append([f"{vol} {data['n']}³", f"{r['povstream']['triangles']:,}",
                     common.fmt_spread(r["povstream"]["wall"], 3, unit=" s"),
                     common.fmt_spread(r["vtk"]["wall"], 3, unit=" s"),
                     common.fmt_spread(r["speedup_wall"], 3, unit="×"),
                     common.fmt_spread(r["speedup_cpu"], 3, unit="×"),
                     f"{r['povstream']['bytes'] / 1e6:.0f} / {r['vtk']['bytes'] / 1e6:.0f}"])
    return common.md_table(["volume", "triangles (ours)", "povstream mesh", "VTK + %g", "speed-up (wall)",
                            "speed-up (CPU)", "include MB (ours / VTK)"], rows)


def _digits_table(data) -> str:
    rows = []
    g = {r["digits"]: r for r in _digit_rows(data, "gyroid")}
    for s in _digit_rows(data, "sphere"):
        d = s["digits"]
        gy = g.get(d)
        rows.append([f"**{d}**" if d == data["default_digits"] else str(d),
                     common.sig(s["round_max"], 2), common.sig(s["max_dist"], 3),
                     common.sig(gy["max_dist"], 3) if gy else "n/a",
                     f"{s['bytes'] / 1e6:.1f} / {gy['bytes'] / 1e6:.0f}" if gy else f"{s['bytes'] / 1e6:.1f}",
                     common.fmt_spread(gy["wall"], 3, unit=" s") if gy else "n/a",
                     (common.fmt_spread(s["parse"], 3, unit=" s") + f" ({common.sig(s['parse_cpu']['median'], 3)} s)")
                     if "parse" in s else "-"])
    return common.md_table(["digits", "rounding max (cells)", "sphere: max distance", "gyroid: max distance",
                            "MB (sphere / gyroid)", "gyroid: povstream mesh", "sphere: POV-Ray Parse Time (CPU)"],
                           rows)


def _accuracy_table(data) -> str:
    rows = []
    for a in data["accuracy"]:
        rows.append([a["field"], f"{a['n']}³", f"{a['triangles']:,}", common.sig(a["max_dist"]),
                     common.sig(a["bound"]), common.sig(a["rms_dist"]), common.sig(a["rms_normal_deg"]),
                     common.sig(a["max_normal_deg"])])
    return common.md_table(["field", "grid", "triangles", "max distance (cells)", "bound h²/8R (cells)",
                            "RMS distance", "normal RMS (°)", "normal max (°)"], rows)


def blocks(data) -> dict:
    return {"process": _process_table(data), "digits": _digits_table(data), "accuracy": _accuracy_table(data)}


def section(data) -> str:
    f = _fits(data)
    d0 = data["default_digits"]
    chosen = chosen_digits(data)
    sph = next(a for a in data["accuracy"] if a["field"] == "sphere" and a["n"] == max(
        x["n"] for x in data["accuracy"] if x["field"] == "sphere"))
    gy = [a for a in data["accuracy"] if a["field"] == "gyroid"]
    gy_ratio = max(a["max_dist"] / a["bound"] for a in gy)
    normal_slope = sum(_slope([a["n"] for a in acc], [a["rms_normal_deg"] for a in acc]) for acc in (
        sorted((a for a in data["accuracy"] if a["field"] == fl), key=lambda a: a["n"])[-3:]
        for fl in ("sphere", "gyroid"))) / 2
    # Per decimal digit of accuracy (a tenth of the error): the grid refines by 10^(1/-slope), the
    # triangles and the time grow with it.
    err_slope = -(f["sphere_err"] + f["gyroid_err"]) / 2
    refine = 10 ** (1 / err_slope)
    tri_factor = refine ** ((f["sphere_tri"] + f["gyroid_tri"]) / 2)
    time_factor = refine ** (3 * f["time"])
    pr = {vol: _process(data, vol) for vol in VOLUMES}
    met = all(pr[v]["speedup_wall"]["median"] >= data["target"] for v in VOLUMES)
    dr = {(r["volume"], r["digits"]): r for r in data["digits"]}
    ds = sorted({r["digits"] for r in data["digits"]})
    gb = [dr[("gyroid", d)]["bytes"] for d in ds]
    mb_per_digit = (gb[-1] - gb[0]) / (ds[-1] - ds[0]) / 1e6
    parse = [r for r in _digit_rows(data, "sphere") if "parse" in r]
    p_lo, p_hi = parse[0], parse[-1]
    big = max(r["n"] for r in data["cells"])
    cell = {(r["field"], r["mesher"], r["threads"]): r["wall"]["median"] for r in data["cells"] if r["n"] == big}
    two = {fl: common.sig(cell[(fl, "povstream::mesh", 1)] / cell[(fl, "povstream::mesh", 2)], 3)
           for fl in ("gyroid", "sphere SDF")}
    wall1 = {(r["field"], r["mesher"], r["n"]): r["wall"]["median"] for r in data["cells"] if r["threads"] == 1}
    by_size = {fl: {n: common.sig(wall1[(fl, "vtkFlyingEdges3D", n)] / wall1[(fl, "povstream::mesh", n)], 2)
                    for (f2, m, n) in wall1 if f2 == fl and m == "povstream::mesh"}
               for fl in ("gyroid", "sphere SDF")}
    gc = [dr[("gyroid", d)]["cpu"]["median"] for d in ds]
    cpu_per_digit = (gc[-1] / gc[0]) ** (1 / (ds[-1] - ds[0])) - 1
    lines = [
        "Accuracy (bench_mesh_accuracy --convergence): float32 samples of an exact SDF sphere (R = 0.4 of the box) "
        "and of a gyroid (2 periods across the box); every vertex's distance to the exact surface and every "
        "gradient normal's angle to the exact one. Time: bench_mesh (the extraction into memory) and, as a user "
        f"runs it, whole processes on one core: `povstream mesh --threads 1` against VTK's vtkFlyingEdges3D plus "
        f"a `%g` mesh2 writer (`bench_mesh --vtk-inc`: it reads the volume into a buffer, as a plain program does; "
        f"`povstream mesh` maps the file), raw {data['n']}³ float32 in, include out. Digits: the "
        "include of `povstream mesh --digits D` read back in single precision as POV-Ray holds it, and POV-Ray's "
        "own Parse Time of the sphere's include.",
        "",
        f"- **Accuracy.** The sphere's max vertex distance stays at the bound h²/8R "
        f"({common.sig(sph['max_dist'] / sph['bound'], 3)} of it at {sph['n']}³); the gyroid's is at most "
        f"{common.sig(gy_ratio, 2)} of its bound (R its smallest radius of curvature). Both fall as "
        f"n^-{common.sig(err_slope, 2)} on the finest grids, the normals' RMS angle as "
        f"n^-{common.sig(-normal_slope, 2)}. "
        f"**One more digit of accuracy (a tenth of the vertex error) costs a grid {common.sig(refine, 3)}× finer: "
        f"{common.sig(refine ** 3, 3)}× the cells, {common.sig(tri_factor, 3)}× the triangles (and as much POV-Ray "
        f"parse, which costs per triangle) and {common.sig(time_factor, 3)}× the meshing time** (its CPU time grows "
        f"as cells^{common.sig(f['time'], 2)} between the two largest volumes: classifying cells and emitting "
        f"triangles share it).",
        f"- **Whole process.** `povstream mesh` (default {d0} digits) is "
        f"{common.fmt_spread(pr['gyroid']['speedup_wall'], 3)}× as fast as VTK plus the %g writer on the gyroid and "
        f"{common.fmt_spread(pr['sphere']['speedup_wall'], 3)}× on the sphere (wall time; CPU time "
        f"{common.sig(pr['gyroid']['speedup_cpu']['median'], 3)}× and {common.sig(pr['sphere']['speedup_cpu']['median'], 3)}×): "
        + (f"the {data['target']}× target is met on both." if met else f"the {data['target']}× target is NOT met on both.")
        + f" The extraction alone (bench_mesh, one thread, wall medians, VTK's time over ours) is "
        + ", ".join(f"{n}³ {by_size['gyroid'][n]}×" for n in sorted(by_size["gyroid"])) + " on the gyroid and "
        + ", ".join(f"{n}³ {by_size['sphere SDF'][n]}×" for n in sorted(by_size["sphere SDF"]))
        + " on the sphere (below 1: VTK is faster; our gyroid meshes also carry the caps along the box faces, a "
        f"larger share on small grids); two threads make ours {two['gyroid']}× and {two['sphere SDF']}× its "
        f"one-thread speed at {big}³.",
        f"- **Digits.** Each decimal adds {common.sig(mb_per_digit, 2)} MB to the gyroid's include "
        f"({common.sig(gb[0] / 1e6, 3)} MB at {_digits_word(ds[0])}, {common.sig(gb[-1] / 1e6, 3)} MB at {ds[-1]}; VTK's %g: "
        f"{common.sig(pr['gyroid']['vtk']['bytes'] / 1e6, 3)} MB) and "
        f"{common.sig(100 * cpu_per_digit, 2)} % to `povstream mesh`'s CPU time; POV-Ray's "
        f"parse of the sphere takes {common.fmt_spread(p_lo['parse'], 3, unit=' s')} (CPU "
        f"{common.sig(p_lo['parse_cpu']['median'], 3)} s) at {_digits_word(p_lo['digits'])} and "
        f"{common.fmt_spread(p_hi['parse'], 3, unit=' s')} (CPU {common.sig(p_hi['parse_cpu']['median'], 3)} s) at "
        f"{p_hi['digits']}, VTK's %g include {common.fmt_spread(data['vtk_sphere_parse'], 3, unit=' s')}: the parse "
        f"costs per triangle, hardly per digit. At {d0} digits the rounding is "
        f"{common.sig(dr[('sphere', d0)]['round_max'], 2)} cell at most, "
        f"{common.sig(dr[('sphere', d0)]['round_max'] / dr[('sphere', d0)]['mesh_max_dist'], 2)} of marching cubes' own "
        f"max error on the sphere (the volume with the smaller error); normals rounded to {d0} decimals are off by "
        f"{common.sig(dr[('sphere', d0)]['round_max_normal_deg'], 2)}° at most, against a gradient normal error of "
        f"{common.sig(dr[('gyroid', d0)]['mesh_rms_normal_deg'], 2)}° RMS on the gyroid "
        f"(the exact SDF sphere's gradient normals are closer still, "
        f"{common.sig(dr[('sphere', d0)]['mesh_rms_normal_deg'], 2)}° RMS, below that rounding). At "
        f"{_digits_word(ds[-1])} the rounding is still {common.sig(dr[('sphere', ds[-1])]['round_max'], 2)} cell: the "
        "single precision POV-Ray keeps vertices in, not the text, sets the floor.",
        f"- **Default.** {d0} digits" + (
            f": the fewest whose rounding is at most {data['well_below']} of marching cubes' own error on both "
            f"volumes (from this data: {chosen})." if chosen == d0 else
            f"; this data's rule (the fewest digits with rounding at most {data['well_below']} of marching cubes' "
            f"own error on both volumes) gives {chosen}."),
    ]
    return "\n".join(lines)


def targets(data):
    rows = []
    proc = {p["volume"]: p for p in data["process"]}
    if proc:
        met = all(p["speedup_wall"]["median"] >= data["target"] for p in proc.values())
        result = "; ".join(f"{v} {data['n']}³ **{common.fmt_spread(p['speedup_wall'], 3)}×**" for v, p in proc.items())
        rows.append((f"the whole `povstream mesh` process (raw volume in, mesh2 include out, one core) ≥ "
                     f"{data['target']}× vtkFlyingEdges3D plus a `%g` mesh2 writer", result, "met" if met else "not met"))
    largest = max(c["cells"] for c in data["cells"])
    parts = []
    ok = True
    for field in sorted({c["field"] for c in data["cells"]}):
        ours = [c for c in data["cells"] if c["field"] == field and c["cells"] == largest and c["threads"] == 1]
        by = {c["mesher"]: c for c in ours}
        if "povstream::mesh" in by and "vtkFlyingEdges3D" in by:
            ratio = by["vtkFlyingEdges3D"]["wall"]["median"] / by["povstream::mesh"]["wall"]["median"]
            ok = ok and ratio >= data["target"]
            parts.append(f"{field} **{common.sig(ratio, 3)}×**")
    if parts:
        n = round(largest ** (1 / 3))
        rows.append((f"marching cubes alone ≥ {data['target']}× vtkFlyingEdges3D, one thread, {n}³ (ratio of medians)",
                     "; ".join(parts), "met" if ok else "not met"))
    return rows
