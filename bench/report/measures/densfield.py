"""DensFields end to end: what POV-Ray reads back from the df3s, against the bytes shipped and the time spent.

Two fields, each for precision p = 1, 2, 4 bytes and interpolation 0, 1, 2:
  canal  lbm-mini's canal (solver-mini/cases/canal.prm, its lbm block) after CANAL_STEPS steps on 2 ranks,
         dumped with --dump-fields; Listing 7's density box (cells 10..40 x 10..25 x 1..50) and range
         (0.995..1.015, read from canal.prm), which holds the values with room to spare.
  shear  a shear layer: tanh((y - s(x, z)) / DELTA) with a wavy mid-plane s, on a SHEAR_N^3 domain, the
         DensField an interior box (SHEAR_BOX), its range the field's bounds -1..1, which the values reach.
         DELTA = 1 cell: the steep gradient is the interpolation's hard case.
Either volume goes through the real path: bench_field_source streams it from 2 MPI ranks through the adaptor
over loopback TCP to `povstream serve`, which writes the df3s and Globals.inc; POV-Ray then evaluates the
scene's own FIELD_DENS0 with #write at random cell centres (against the double values the ranks held) and at
random points between centres (against the exact field for the shear layer; for the canal against the
trilinear interpolant of the solver's double values, the best the cell values define).
Times: the server's CPU time per frame (all its threads, the process's CPU-time clock, between the first
frame and the last, the ranks holding the run open: its start, static scene and end excluded), and POV-Ray's
own Parse Time and Trace Time of a small render of the server's Cam0.pov on one thread.
"""
from __future__ import annotations

import ctypes
import re
import socket
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

import common

TITLE = "DensFields end to end: POV-Ray's values against the field, bytes on the wire and time"
REPEATS = (2, 5)

PRECISIONS = (1, 2, 4)
INTERPOLATIONS = (0, 1, 2)
INTERP_NAME = {0: "none", 1: "trilinear", 2: "tricubic"}
RANKS = 2
FRAMES = {True: 8, False: 16}        # frames timed per server run (quick, full), after the first
CANAL_STEPS = 600                    # the start-up wave has crossed Listing 7's box: its values span most of
                                     # Listing 7's range, and all lie inside it
SHEAR_N = 64
DELTA = 1.0                          # the shear layer's thickness in cells
SHEAR_BOX = ((9, 17, 9), (56, 48, 56))  # the DensField's cells: inside the domain, so its halo travels
PROBES = 3000                        # centres and as many points between them, per field (seeded)
RENDER_SIZE = (320, 240)
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}


# ------------------------------------------------------------------------------------------------ fields

def shear_midplane(x, z):
    """The shear layer's mid-plane height over (x, z), lattice units (cell i spans [i-1, i])."""
    L = SHEAR_N
    return (L / 2 + 4.0 * np.sin(4 * np.pi * x / L + 0.3) * np.cos(2 * np.pi * z / L)
            + 0.6 * np.sin(10 * np.pi * (x + z) / L + 1.1))


def shear_exact(x, y, z):
    return np.tanh((y - shear_midplane(x, z)) / DELTA)


def centres(n):
    return np.arange(1, n + 1) - 0.5


def shear_volume():
    """The shear layer at the cell centres, indexed [z, y, x] (x fastest on disk)."""
    c = centres(SHEAR_N)
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    return shear_exact(x, y, z)


def trilinear(vol, p):
    """The trilinear interpolant of the cell values vol[z, y, x] (centre of cell i at i - 0.5) at points
    p (n x 3, lattice x, y, z), within the first and last centres."""
    u = p - 0.5
    i0 = np.floor(u).astype(int)
    shape = np.array(vol.shape[::-1])
    i0 = np.clip(i0, 0, shape - 2)
    f = u - i0
    out = np.zeros(len(p))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                w = ((f[:, 0] if dx else 1 - f[:, 0]) * (f[:, 1] if dy else 1 - f[:, 1])
                     * (f[:, 2] if dz else 1 - f[:, 2]))
                out += w * vol[i0[:, 2] + dz, i0[:, 1] + dy, i0[:, 0] + dx]
    return out


# ------------------------------------------------------------------------------------------------ streaming

def free_endpoint() -> str:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return f"tcp://127.0.0.1:{port}"


def server_cpu_seconds(pid: int) -> float:
    """CPU time of the whole process so far, every thread including those that ended (its CPU-time clock,
    clock_getcpuclockid: ns precision, unlike /proc/<pid>/stat's clock ticks)."""
    clk = ctypes.c_int()
    if _libc.clock_getcpuclockid(pid, ctypes.byref(clk)) != 0:
        raise common.MeasureError(f"clock_getcpuclockid({pid}) failed: the server's CPU time cannot be read")
    ts = _Timespec()
    if _libc.clock_gettime(clk.value, ctypes.byref(ts)) != 0:
        raise common.MeasureError(f"clock_gettime of process {pid}'s CPU clock failed (errno {ctypes.get_errno()})")
    return ts.tv_sec + ts.tv_nsec / 1e9


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


_libc = ctypes.CDLL(None, use_errno=True)


def manifest_frames(out: Path) -> int:
    try:
        return sum(1 for line in (out / "manifest.tsv").read_text().splitlines()
                   if line and not line.startswith("#"))
    except OSError:
        return 0


def wait_until(what: str, cond, procs, timeout=120.0, poll=0.003):
    t0 = time.monotonic()
    while not cond():
        for name, p, log in procs:
            if p.poll() is not None:
                raise common.MeasureError(f"{what}: {name} exited {p.returncode} first:\n{Path(log).read_text()[-3000:]}")
        if time.monotonic() - t0 > timeout:
            raise common.MeasureError(f"{what}: not after {timeout} s")
        time.sleep(poll)


def stream(ctx, work: Path, prm: str, raw: Path, dims, frames: int) -> dict:
    """One run: `povstream serve` on loopback and bench_field_source on RANKS ranks sending `frames` frames
    of the volume in `raw`. Returns the bytes the ranks shipped per frame, the server's CPU seconds per frame
    (frames 1..frames-1) and the output directory. Raises MeasureError unless every frame was delivered,
    none rejected, dropped or incomplete, and both programs exited 0."""
    work.mkdir(parents=True, exist_ok=True)
    (work / "case.prm").write_text(prm)
    out = work / "out"
    go = work / "go"
    ep = free_endpoint()
    env = dict(ctx.env, **MPI_ENV)
    serve_log, src_log = work / "serve.log", work / "source.log"
    with open(serve_log, "w") as sl, open(src_log, "w") as fl:
        serve = subprocess.Popen([str(ctx.bin / "povstream"), "serve", "--listen", ep, "--out", str(out),
                                  "--exit-after-run"], stdout=sl, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, env=env)
        try:
            src = subprocess.Popen(["mpiexec", "--oversubscribe", "-n", str(RANKS), str(ctx.bin / "bench_field_source"),
                                    str(work / "case.prm"), str(raw), *map(str, dims), str(frames), "--go", str(go)],
                                   stdout=fl, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                   env=dict(env, POVSTREAM_ENDPOINT=ep), cwd=work)
            procs = [("povstream serve", serve, serve_log), ("bench_field_source", src, src_log)]
            wait_until(f"{work.name}: frame 0 written", lambda: manifest_frames(out) >= 1, procs)
            cpu0 = server_cpu_seconds(serve.pid)
            go.touch()
            wait_until(f"{work.name}: {frames} frames written", lambda: manifest_frames(out) >= frames, procs)
            cpu1 = server_cpu_seconds(serve.pid)
            (work / "go.end").touch()
            src_rc = src.wait(timeout=120)
            serve_rc = serve.wait(timeout=120)
        finally:
            for p in (serve, locals().get("src")):
                if p is not None and p.poll() is None:
                    p.kill()
                    p.wait()
    slog, flog = serve_log.read_text(), src_log.read_text()
    if src_rc != 0:
        raise common.MeasureError(f"{work.name}: bench_field_source exited {src_rc}:\n{flog[-3000:]}")
    if serve_rc != 0:
        raise common.MeasureError(f"{work.name}: povstream serve exited {serve_rc}:\n{slog[-3000:]}")
    done = re.search(r"done: (\d+) messages .*?, (\d+) rejected, (\d+) frames written, (\d+) discarded, "
                     r"(\d+) incomplete", slog)
    if not done or int(done[2]) or int(done[3]) != frames or int(done[4]) or int(done[5]):
        raise common.MeasureError(f"{work.name}: the server did not write all {frames} frames complete,"
                                  f" without rejections:\n{slog[-3000:]}")
    m = re.search(r"frames produced (\d+) sent (\d+) delivered (\d+) dropped (\d+)", flog)
    if not m or int(m[3]) != frames * RANKS or int(m[4]) != 0:
        raise common.MeasureError(f"{work.name}: frames not all delivered:\n{flog[-3000:]}")
    problems = re.findall(r"\[warning\].*|\[error\].*", slog)
    if problems:
        raise common.MeasureError(f"{work.name}: the server warned:\n" + "\n".join(problems[:10]))
    bytes_per_frame = int(re.search(r"bytes_per_frame (\d+)", flog)[1])
    return {"bytes": bytes_per_frame, "server_s": (cpu1 - cpu0) / (frames - 1), "out": out,
            "last": frames - 1}


# ------------------------------------------------------------------------------------------------ POV-Ray

def povray(ctx, out: Path, pov: str, timestep: int, size=(8, 8), threads=None, what="") -> str:
    """Runs POV-Ray on out/pov (no display, no file); returns its output. MeasureError unless it exits 0.
    Without the legend and the stamp: the times are the DensField's (the legend's bar repeats its look)."""
    args = ["povray", f"+I{pov}", "-D", "-P", "+FN", f"+O{out / 'probe_image.png'}", f"+W{size[0]}",
            f"+H{size[1]}", "+Q9", f"Declare=timestep={timestep}", "Declare=povstream_legends=0",
            "Declare=povstream_stamp=0"]
    if threads:
        args.append(f"+WT{threads}")
    p = subprocess.run(args, cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       stdin=subprocess.DEVNULL, timeout=1800)
    if p.returncode != 0:
        raise common.MeasureError(f"{what or out}: povray {pov} exited {p.returncode}:\n{p.stdout[-3000:]}")
    return p.stdout


def pov_seconds(log: str, which: str) -> float:
    m = re.search(rf"{which} Time:.*?\(([\d.]+) seconds\)", log)
    if not m:
        raise common.MeasureError(f"POV-Ray printed no {which} Time:\n{log[-2000:]}")
    return float(m[1])


def render_times(ctx, out: Path, timestep: int, what: str) -> tuple[float, float]:
    """POV-Ray's Parse Time and Trace Time of Cam0.pov at RENDER_SIZE on one thread."""
    log = povray(ctx, out, "Cam0.pov", timestep, RENDER_SIZE, threads=1, what=what)
    return pov_seconds(log, "Parse"), pov_seconds(log, "Trace")


def evaluate(ctx, out: Path, timestep: int, points: np.ndarray, what: str) -> np.ndarray:
    """FIELD_DENS0 at points (n x 3, lattice x, y, z) as POV-Ray evaluates the scene's function."""
    lines = ['#include "Globals.inc"', '#fopen out "probe.txt" write']
    for x, y, z in points:  # lattice <x, y, z> is POV-Ray <x, z, y>
        lines.append(f'#write (out, str(FIELD_DENS0({x:.17g}, {z:.17g}, {y:.17g}), 0, 16), "\\n")')
    lines += ["#fclose out", "camera { location <0, 0, -10> look_at <0, 0, 0> }", ""]
    (out / "probe.pov").write_text("\n".join(lines))
    povray(ctx, out, "probe.pov", timestep, what=what)
    got = np.array([float(v) for v in (out / "probe.txt").read_text().split()])
    if len(got) != len(points):
        raise common.MeasureError(f"{what}: POV-Ray wrote {len(got)} values for {len(points)} points")
    return got


# ------------------------------------------------------------------------------------------------ cases

def densfield_prm(box: str, lo: float, hi: float, p: int, interp: int, camera: str, extra: str = "") -> str:
    return ("povray {\n  queue block;\n  block_timeout 120;\n  close_timeout 120;\n"
            f"  {camera}\n{extra}"
            f"  DensField {{ {box} field FIELD_DENS; range {lo!r}..{hi!r}; precision {p}; interpolation {interp};"
            f"{' povvistype 6;' if extra else ''} }}\n}}\n")


def canal_case(ctx) -> dict:
    """lbm-mini's canal after CANAL_STEPS steps (its dump), Listing 7's box."""
    work = ctx.mkdtemp("canal-solver-")
    text = (ctx.root / "solver-mini/cases/canal.prm").read_text()
    lbm = text[:text.index("\npovray {")]  # the lbm block only: the run dumps, the field source streams
    rng_ = re.search(r"field FIELD_DENS;\s*range ([-\d.eE+]+)\.\.([-\d.eE+]+);", text)
    if not rng_:
        raise common.MeasureError("solver-mini/cases/canal.prm: no `field FIELD_DENS; range A..B;` (Listing 7)")
    (work / "canal.prm").write_text(lbm + "\n")
    ctx.note(f"canal: lbm-mini, {CANAL_STEPS} steps on {RANKS} ranks")
    ctx.run(["mpiexec", "--oversubscribe", "-n", str(RANKS), ctx.bin / "lbm-mini", work / "canal.prm",
             "--steps", str(CANAL_STEPS), "--dump-fields", work / "canal"], env=MPI_ENV, cwd=work)
    n = 50
    rho = np.fromfile(work / "canal.rho", dtype="<f8")
    if rho.size != n ** 3:
        raise common.MeasureError(f"{work}/canal.rho: {rho.size} values, expected {n ** 3}")
    vol = rho.reshape(n, n, n)
    box_lo, box_hi = (10, 10, 1), (40, 25, 50)  # Listing 7: x L 10..'domainX'-10; y L 10..'domainY'/2
    case = {"vol": vol, "dims": (n, n, n), "box_lo": box_lo, "box_hi": box_hi}
    lo, hi = float(rng_[1]), float(rng_[2])
    vlo, vhi = field_range(case)
    if not lo <= vlo <= vhi <= hi:
        raise common.MeasureError(f"canal after {CANAL_STEPS} steps: the density box holds {vlo}..{vhi}, outside "
                                  f"Listing 7's range {lo}..{hi}: clamped values would count as interpolation error")
    return {"name": "canal", "vol": vol, "raw": work / "canal.rho", "dims": (n, n, n), "range": (lo, hi),
            "box": "x L 10..'domainX'-10; y L 10..'domainY'/2; z L 0..'domainZ';",
            "box_lo": box_lo, "box_hi": box_hi, "exact": None,
            "camera": "camera { position L <25,-30,90>; lookAt L <25,18,25>; pointlight { position L <25,-30,90>; } }"}


def shear_case(ctx) -> dict:
    work = ctx.mkdtemp("shear-")
    vol = shear_volume()
    vol.astype("<f8").tofile(work / "shear.raw")
    n = SHEAR_N
    lo, hi = SHEAR_BOX
    return {"name": "shear", "vol": vol, "raw": work / "shear.raw", "dims": (n, n, n), "range": (-1.0, 1.0),
            "box": f"x L {lo[0]}..{hi[0]}; y L {lo[1]}..{hi[1]}; z L {lo[2]}..{hi[2]};",
            "box_lo": lo, "box_hi": hi, "exact": shear_exact,
            "camera": (f"camera {{ position L <{n / 2},{-0.9 * n},{1.6 * n}>; lookAt L <{n / 2},{n / 2},{n / 2}>;"
                       f" pointlight {{ position L <{n / 2},{-0.9 * n},{1.6 * n}>; }} }}")}


def probe_points(case, seed: int):
    """Random cell centres of the box, and random points between the box's second and second-last centres
    (where every interpolation reads cells of the field, never the clamped layers beyond a wall)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(case["box_lo"]), np.array(case["box_hi"])
    cells = rng.integers(lo, hi + 1, size=(PROBES, 3))
    centre_pts = cells - 0.5
    between = rng.uniform(lo + 0.5, hi - 1.5, size=(PROBES, 3))
    return cells, centre_pts, between


def field_range(case) -> tuple[float, float]:
    """min..max of the values the ranks ship (the box grown by the widest halo, 2 cells, in the domain)."""
    v = case["vol"]
    lo = np.maximum(np.array(case["box_lo"]) - 2, 1) - 1
    hi = np.minimum(np.array(case["box_hi"]) + 2, np.array(case["dims"]))
    sub = v[lo[2]:hi[2], lo[1]:hi[1], lo[0]:hi[0]]
    return float(sub.min()), float(sub.max())


def centre_bound(p: int, interp: int) -> float:
    """What docs/SCENE.md states POV-Ray reproduces at a cell centre, relative to the range."""
    m = 2 ** (8 * p) - 1
    t = m if interp < 2 else m * 128 // 189  # the tricubic headroom: fmax is code t of m
    q = 1 / (2 * t)
    return q + 1e-12 if interp < 2 else 1.25 ** 3 * q + 4 * (m / t) / 2 ** 24


def run(ctx) -> dict:
    t_start = time.monotonic()
    frames = FRAMES[ctx.quick] + 1
    cases = [canal_case(ctx), shear_case(ctx)]
    results = {}
    probes = {}
    for case in cases:
        cells, cpts, bpts = probe_points(case, seed=21)
        vol = case["vol"]
        want_c = vol[cells[:, 2] - 1, cells[:, 1] - 1, cells[:, 0] - 1]
        want_b = case["exact"](bpts[:, 0], bpts[:, 1], bpts[:, 2]) if case["exact"] else trilinear(vol, bpts)
        probes[case["name"]] = (np.vstack([cpts, bpts]), want_c, want_b)
    configs = [(c["name"], p, i) for c in cases for p in PRECISIONS for i in INTERPOLATIONS]
    by_name = {c["name"]: c for c in cases}
    timing = {k: {"server": [], "parse": [], "trace": []} for k in configs}
    for (name, p, i), r in common.interleaved(configs, ctx.repeats, seed=21):
        case = by_name[name]
        lo, hi = case["range"]
        prm = densfield_prm(case["box"], lo, hi, p, i, case["camera"])
        key = f"{name}-p{p}-i{i}"
        s = stream(ctx, ctx.tmp / f"{key}-r{r}", prm, case["raw"], case["dims"], frames)
        parse, trace = render_times(ctx, s["out"], s["last"], key)
        t = timing[(name, p, i)]
        t["server"].append(s["server_s"])
        t["parse"].append(parse)
        t["trace"].append(trace)
        if (name, p, i) not in results:
            pts, want_c, want_b = probes[name]
            got = evaluate(ctx, s["out"], s["last"], pts, key)
            rng_ = hi - lo
            ec = np.abs(got[:PROBES] - want_c) / rng_
            eb = np.abs(got[PROBES:] - want_b) / rng_
            if ec.max() > centre_bound(p, i) * 1.0001:
                raise common.MeasureError(
                    f"{key}: POV-Ray's FIELD_DENS0 is {ec.max():.3g} of the range off the streamed value at a"
                    f" cell centre, above the {centre_bound(p, i):.3g} docs/SCENE.md states: the scene or the"
                    " probe is wrong")
            df3 = s["out"] / "dat" / f"DensField0_{s['last']}.df3"
            results[(name, p, i)] = {
                "case": f"{name} p{p} i{i}", "field": name, "precision": p, "interpolation": i, "bytes": s["bytes"],
                "df3_bytes": df3.stat().st_size, "range": [lo, hi],
                "centre_max": float(ec.max()), "centre_rms": float(np.sqrt(np.mean(ec ** 2))),
                "between_max": float(eb.max()), "between_rms": float(np.sqrt(np.mean(eb ** 2)))}
        ctx.note(f"{key} run {r + 1}: {s['bytes']} B/frame, server {s['server_s'] * 1e3:.2f} ms/frame,"
                 f" parse {parse:.3f} s, trace {trace:.3f} s")
        # the frame's files are no longer needed: keep the temp dir small
        shutil.rmtree(ctx.tmp / f"{key}-r{r}", ignore_errors=True)
    rows = []
    for k in configs:
        row = dict(results[k])
        row["server_s"] = common.spread(timing[k]["server"])
        row["parse_s"] = common.spread(timing[k]["parse"])
        row["trace_s"] = common.spread(timing[k]["trace"])
        rows.append(row)
    wall = time.monotonic() - t_start
    ctx.note(f"densfield: {wall:.1f} s")
    cells = {c["name"]: [int(h - l + 1) for l, h in zip(c["box_lo"], c["box_hi"])] for c in cases}
    return {"rows": rows, "frames_timed": frames - 1, "ranks": RANKS, "canal_steps": CANAL_STEPS,
            "shear_n": SHEAR_N, "delta": DELTA, "probes": PROBES, "render_size": list(RENDER_SIZE),
            "box_cells": cells, "ranges": {c["name"]: list(c["range"]) for c in cases},
            "values": {c["name"]: list(field_range(c)) for c in cases}}


# ------------------------------------------------------------------------------------------------ output

COLOURS = {0: "#888888", 1: "#1f77b4", 2: "#d62728"}
FIELDS = ("canal", "shear")


def figure2(title, xlabel, ylabel):
    """Two panels side by side, canal and shear, log-log, in the report's style."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 4.8), dpi=110, sharey=True)
    fig.suptitle(title, fontsize=11)
    for ax, field in zip(axes, FIELDS):
        ax.set_title(field, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].set_ylabel(ylabel)
    return fig, axes


def _lines(ax, rows, field, xkey, ykey, xerr=False, hollow=False, label=""):
    """One line per interpolation across p = 1, 2, 4 (annotated)."""
    for i in INTERPOLATIONS:
        sel = sorted((r for r in rows if r["field"] == field and r["interpolation"] == i),
                     key=lambda r: r["precision"])
        ys = [r[ykey] for r in sel]
        kw = dict(color=COLOURS[i], ls=":" if hollow else "-", marker="o", mfc="none" if hollow else COLOURS[i],
                  label=f"interpolation {i} ({INTERP_NAME[i]}){label}")
        if xerr:
            xs = [r[xkey]["median"] for r in sel]
            err = [[r[xkey]["median"] - r[xkey]["p10"] for r in sel], [r[xkey]["p90"] - r[xkey]["median"] for r in sel]]
            ax.errorbar(xs, ys, xerr=err, capsize=3, **kw)
        else:
            xs = [r[xkey] for r in sel]
            ax.plot(xs, ys, **kw)
        for x, y, r in zip(xs, ys, sel):
            ax.annotate(f"p{r['precision']}", (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7,
                        color=COLOURS[i])


def _total(r):
    return {k: r["parse_s"][k] + r["trace_s"][k] for k in ("median", "p10", "p90")}


def plots(data, env, out):
    rows = data["rows"]
    n = rows[0]["parse_s"]["n"]
    pics = []
    fig, axes = figure2("DensField: largest error between cell centres against bytes per frame",
                        "bytes per frame: shipped (filled), df3 (hollow)", "max |error| / range, between centres")
    for ax, field in zip(axes, FIELDS):
        _lines(ax, rows, field, "bytes", "between_max")
        _lines(ax, rows, field, "df3_bytes", "between_max", hollow=True, label=", df3")
    axes[1].legend(fontsize=6.5)
    pics.append((common.save(fig, env, out, "densfield_error_bytes.png", "errors and bytes: single values"),
                 "DensField error between cell centres against the bytes the ranks ship per frame (float64: the "
                 "same for every p) and the df3 bytes the server writes, p = 1, 2, 4 along each line"))
    rows_t = [dict(r, total_s=_total(r)) for r in rows]
    fig, axes = figure2("DensField: largest error between cell centres against POV-Ray's time",
                        f"parse + trace [s], {data['render_size'][0]}x{data['render_size'][1]}, 1 thread",
                        "max |error| / range, between centres")
    for ax, field in zip(axes, FIELDS):
        _lines(ax, rows_t, field, "total_s", "between_max", xerr=True)
    axes[1].legend(fontsize=6.5)
    pics.append((common.save(fig, env, out, "densfield_error_povray_time.png", f"bars: p10..p90 over {n} runs"),
                 "DensField error between cell centres against POV-Ray's parse and render time of a small picture"))
    fig, axes = figure2("DensField: error at cell centres against the server's time per frame",
                        "server CPU per frame [s], all threads", "max |error| / range, at cell centres")
    for ax, field in zip(axes, FIELDS):
        _lines(ax, rows, field, "server_s", "centre_max", xerr=True)
    axes[1].legend(fontsize=6.5)
    pics.append((common.save(fig, env, out, "densfield_error_server_time.png", f"bars: p10..p90 over {n} runs"),
                 "DensField error at cell centres (the quantization) against the server's CPU time per frame"))
    return pics


def _e(x):
    return common.sig(x, 2)


def blocks(data):
    rows = data["rows"]
    table = common.md_table(
        ["field", "p", "interpolation", "bytes/frame", "df3 bytes", "server ms/frame", "parse ms", "trace ms",
         "centres max", "centres RMS", "between max", "between RMS"],
        [[r["field"], r["precision"], f"{r['interpolation']} {INTERP_NAME[r['interpolation']]}",
          r["bytes"], r["df3_bytes"], common.fmt_spread(r["server_s"], scale=1e3),
          common.fmt_spread(r["parse_s"], scale=1e3), common.fmt_spread(r["trace_s"], scale=1e3),
          _e(r["centre_max"]), _e(r["centre_rms"]), _e(r["between_max"]), _e(r["between_rms"])] for r in rows])
    return {"table": table + "\n\n" + _how(data), "reading": reading(data)}


def _how(data):
    c, rg, v = data["box_cells"], data["ranges"], data["values"]
    return (f"Errors relative to the DensField's `range`, at {data['probes']} random cell centres and "
            f"{data['probes']} random points between centres per field. canal: lbm-mini's density after "
            f"{data['canal_steps']} steps, Listing 7's box ({'x'.join(map(str, c['canal']))} cells) and range "
            f"{common.sig(rg['canal'][0], 4)}..{common.sig(rg['canal'][1], 4)} (values "
            f"{common.sig(v['canal'][0], 5)}..{common.sig(v['canal'][1], 5)}), between centres against the trilinear "
            f"interpolant of the solver's values; shear: tanh((y - s(x,z))/{common.sig(data['delta'], 2)}) on "
            f"{data['shear_n']}^3 cells, a {'x'.join(map(str, c['shear']))} box, range "
            f"{common.sig(rg['shear'][0], 2)}..{common.sig(rg['shear'][1], 2)}, against the exact field. "
            f"Times: median (min..max) over {data['rows'][0]['server_s']['n']} runs; server CPU per frame over "
            f"{data['frames_timed']} frames; POV-Ray's Parse and Trace Time of Cam0.pov at "
            f"{data['render_size'][0]}x{data['render_size'][1]}, 1 thread.")


def _row(rows, field, p, i):
    return next(r for r in rows if r["field"] == field and r["precision"] == p and r["interpolation"] == i)


WRAP = 0.5  # an error of half the range or more between centres: a value wrapped around, not an interpolation


def wrapped(rows):
    return [r for r in rows if r["interpolation"] == 2 and r["between_max"] >= WRAP]


def _pct(a, b):
    return f"{100 * (a / b - 1):+.0f} %"


def reading(data) -> str:
    rows = data["rows"]
    out = []
    cm = {p: max(r["centre_max"] for r in rows if r["precision"] == p and r["interpolation"] < 2) for p in PRECISIONS}
    out.append("- **At cell centres** every setting gives back the value the ranks held within the quantization, "
               "(fmax - fmin)/(2(2^8p - 1)): largest error " + ", ".join(f"p = {p} {_e(cm[p])}" for p in PRECISIONS)
               + " of the range (interpolation 2 adds POV-Ray's float arithmetic: "
               + _e(max(r["centre_max"] for r in rows if r["precision"] == 4 and r["interpolation"] == 2)) + " at p = 4).")
    w = wrapped(rows)
    sh = {i: _row(rows, "shear", 4, i)["between_max"] for i in INTERPOLATIONS}
    sh1 = {i: _row(rows, "shear", 1, i)["between_max"] for i in INTERPOLATIONS}
    sh2 = "wraps (below)" if _row(rows, "shear", 4, 2) in w else _e(sh[2])
    out.append("- **Between centres the interpolation decides, not p.** Shear layer against the exact field, largest "
               f"error at p = 4: interpolation 0 {_e(sh[0])}, 1 {_e(sh[1])}, 2 {sh2} of the range; p = 1 "
               f"changes interpolation 1's by {_pct(sh1[1], sh[1])}. The canal's figures there are the departure "
               "from the trilinear interpolant of the solver's values: interpolation 1 is that interpolant (its "
               f"{_e(_row(rows, 'canal', 4, 1)['between_max'])} at p = 4 is the quantization), interpolation 0 is "
               f"{_e(_row(rows, 'canal', 4, 0)['between_max'])} off it (the step at every cell face).")
    if w:
        which = "; ".join(f"{f}: p = " + ", ".join(str(r["precision"]) for r in w if r["field"] == f)
                          for f in FIELDS if any(r["field"] == f for r in w))
        out.append(f"- **Interpolation 2 wraps around** ({which}; largest error {_e(max(r['between_max'] for r in w))} "
                   "of the range): where POV-Ray's tricubic overshoots the top of the df3's values, the pattern's "
                   "value wraps to near 0 (POV-Ray returns a pattern value above 1 modulo 1). A DensField whose values reach "
                   "the upper end of its `range` shows dark spots and false isosurface sheets with "
                   "`interpolation 2`; interpolation 1 never leaves the range.")
    for f in FIELDS:
        b = {i: _row(rows, f, 4, i)["bytes"] for i in INTERPOLATIONS}
        srv = [r["server_s"]["median"] for r in rows if r["field"] == f]
        pov = [_total(r)["median"] for r in rows if r["field"] == f]
        out.append(f"- **Cost, {f}** ({'x'.join(map(str, data['box_cells'][f]))} cells): the ranks ship {b[0]} bytes "
                   f"per frame, interpolation 1 {_pct(b[1], b[0])}, 2 {_pct(b[2], b[0])} (the halo layers), the same "
                   "for every p (float64 on the wire); p multiplies the df3's bytes. Server CPU "
                   f"{common.sig(min(srv) * 1e3, 2)}..{common.sig(max(srv) * 1e3, 2)} ms per frame, POV-Ray parse + "
                   f"trace {common.sig(min(pov), 2)}..{common.sig(max(pov), 2)} s over the nine settings (medians).")
    ok = [r for r in rows if r not in w]
    step = 1 / (2 * 255)  # half an 8-bit colour step
    pic = [r for r in ok if r["interpolation"] > 0 and r["centre_max"] <= step * 1.0001]
    if pic:
        r = min(pic, key=lambda r: (r["df3_bytes"], r["bytes"], r["interpolation"]))
        out.append(f"- **For a picture:** p = {r['precision']}, interpolation {r['interpolation']}: its quantization "
                   f"({_e(r['centre_max'])} of the range) is within half an 8-bit colour step ({_e(step)}), it is smooth "
                   "between centres" + (" and never wraps" if w else "") + "; more bytes change nothing a colour map "
                   "shows.")
    for f in FIELDS:
        cand = [r for r in ok if r["field"] == f]
        best = min(r["between_max"] for r in cand)
        # a reading to four digits of the range, or within 10 % of the best this field's cells allow
        good = [r for r in cand if r["between_max"] <= max(1.1 * best, 1e-4)]
        r = min(good, key=lambda r: (r["df3_bytes"], r["bytes"]))
        out.append(f"- **For a measurement by eye ({f}):** p = {r['precision']}, interpolation {r['interpolation']}, "
                   f"{_e(r['between_max'])} of the range between centres (the best setting: {_e(best)}"
                   + (" among those that do not wrap" if w else "") + "), "
                   f"{r['df3_bytes']} df3 bytes per frame"
                   + (", if the values keep clear of the top of the `range` (interpolation 2 wraps there)"
                      if r["interpolation"] == 2 and w else "") + ".")
    return "\n".join(out)


def section(data):
    how = ("Every setting streams the same volume from 2 MPI ranks through the adaptor to `povstream serve` over "
           "loopback TCP (`bench_field_source`); POV-Ray evaluates the scene's FIELD_DENS0 with `#write` at random cell "
           "centres (against the values the ranks held) and between them (against the exact field, or for the canal "
           "the trilinear interpolant of the solver's values). A run counts only when every frame was delivered, "
           "none rejected, dropped or incomplete, and POV-Ray exited 0.")
    return how + "\n\n" + reading(data) + "\n\n" + _how(data)
