"""Free surfaces: the band on the wire against the dense fill levels, the mesh's volume against the
fill-level sum as the grid is refined, and the server's sustained frame rate on a dam.

- Bytes: `bench_surface_band N...` (bench/surface_band.cpp) runs the adaptor's own encoding
  (classify_band, both masks for the wire, the band's values) on bench/dam_field.hpp's dam, one N^3
  block per rank, and `--ranks 8 N` cuts the domain into 2x2x2 blocks. Bytes are exact; its encode and
  memcpy times are CPU medians inside one run, and the spread here is over runs.
- Volume: the same dam drawn at a fixed shape and refined (every length scales with N), as float32 fill
  levels; `povstream mesh` meshes them at iso 0.5 as the server's FreeSurface stage does (the stage's
  volume rebuilt from the band meshes bit for bit as the dense field: tests/server/surface_stage_test.cpp).
  The mesh's enclosed volume (divergence theorem over its triangles, checked closed) against the sum of
  the fill levels, i.e. the liquid a free-surface LBM conserves.
- Frame rate: `bench_surface_stage N 12 2`: one raw rank sends 12 frames back to back to the real server
  (2 writers), which rebuilds, meshes and writes each; frames written per second from the first message.
"""
from __future__ import annotations

import re

import common

TITLE = "Free surfaces: band bytes against dense bytes, mesh volume against the fill-level sum, frame rate"
REPEATS = (2, 3)

VOLUME_SIZES = {True: [24, 32, 48, 64, 96, 128], False: [24, 32, 48, 64, 96, 128, 192, 256]}
BAND_SIZES = {True: [32, 64, 128], False: [32, 64, 128, 256]}
STAGE_N = {True: 128, False: 256}
STAGE_FRAMES = 12


# ------------------------------------------------------------------------------------------------ fields

def refined_dam(n: int, t: float = 0.3):
    """bench/dam_field.hpp's dam with every length in units of n/64 cells, so that refining the grid
    resolves the same shape (the bench's own dam keeps its waves and droplets a fixed number of cells).
    float32, x fastest; the interface is about one cell thick and every other cell exactly 0 or 1."""
    import numpy as np
    s = n / 64.0
    c = np.arange(n, dtype=np.float64) + 0.5          # cell centres, i - 0.5 for i = 1..n
    z, y, x = np.meshgrid(c, c, c, indexing="ij", copy=False)
    front, top = n * (0.35 + 0.4 * t), n * (0.6 - 0.25 * t)
    h = top * (1 - 0.5 * np.maximum(0.0, x - 0.3 * n) / n) + 2.0 * s * np.sin(0.15 * y / s + 5 * t)
    f = np.minimum(np.clip(front - x + 0.5, 0, 1), np.clip(h - z + 0.5, 0, 1))
    for d in range(6):
        cx, cy, cz = n * (0.5 + 0.07 * d), n * (0.15 + 0.13 * d), n * (0.75 - 0.05 * d)
        r = (2 + d % 3) * s
        dist = np.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2)
        f = np.maximum(f, np.clip(r - dist + 0.5, 0, 1))
    return f.astype("<f4")


def read_mesh2(path):
    """(vertices (V,3), triangles (T,3)) of the mesh2 `povstream mesh` writes."""
    import numpy as np
    text = open(path).read()
    try:
        vpart = text.split("vertex_vectors", 1)[1].split("}", 1)[0]
        fpart = text.split("face_indices", 1)[1].split("}", 1)[0]
    except IndexError:
        raise common.MeasureError(f"{path}: no mesh2 with vertex_vectors and face_indices")
    nums = lambda s: np.array(re.findall(r"-?[0-9.]+(?:[eE][-+]?[0-9]+)?", s.replace("<", " ").replace(">", " ")), dtype=np.float64)
    v, f = nums(vpart), nums(fpart)
    nv, nf = int(v[0]), int(f[0])
    if len(v) != 1 + 3 * nv or len(f) != 1 + 3 * nf:
        raise common.MeasureError(f"{path}: mesh2 counts do not match its lists ({nv} vertices, {nf} faces)")
    return v[1:].reshape(nv, 3), f[1:].reshape(nf, 3).astype(np.int64)


def closed_volume(v, t, where: str) -> float:
    """The enclosed volume of a closed, consistently oriented triangle mesh; MeasureError when an edge
    is not shared by exactly two triangles in opposite directions (then the volume would mean nothing)."""
    import numpy as np
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = len(v) + 1
    fwd = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    fs, rs = np.sort(fwd), np.sort(rev)
    if len(np.unique(fs)) != len(fs) or not np.array_equal(fs, rs):
        raise common.MeasureError(f"{where}: the mesh is not closed and consistently oriented")
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


# ---------------------------------------------------------------------------------------------- measuring

BAND_ROW = re.compile(r"^\| (\d+)\^3 \| (\d+) \| (\d+) \| (\d+) \| (\d+) \| (\d+) \| [0-9.]+ \| ([0-9.]+) \| ([0-9.]+) \|", re.M)
STAGE_ONE = re.compile(r"rebuild ([0-9.]+) ms, mesh ([0-9.]+) ms \((\d+) triangles\), mesh2 text ([0-9.]+) ms \(([0-9.]+) MB\)")
STAGE_RATE = re.compile(r"(\d+) frames of (\d+)\^3 \(([0-9.]+) MB of bands.*written in ([0-9.]+) s: ([0-9.]+) frames/s"
                        r" sustained; ([0-9.]+) CPU s per frame")
STAGE_DONE = re.compile(r"done: .*?(\d+) rejected, (\d+) frames written, (\d+) discarded, (\d+) incomplete")


def band_runs(ctx, args):
    """Rows of bench_surface_band: (n, blocks) -> bytes and lists of encode/memcpy ms over runs."""
    rows = {}
    for _ in range(ctx.repeats):
        out = ctx.run([ctx.bin / "bench_surface_band", *map(str, args)]).stdout
        found = BAND_ROW.findall(out)
        if not found:
            raise common.MeasureError(f"bench_surface_band {' '.join(map(str, args))}: no result rows in\n{out}")
        for n, blocks, per, band, dense, wire, enc, mem in found:
            r = rows.setdefault((int(n), int(blocks)), {"n": int(n), "blocks": int(blocks), "band_cells": int(band),
                                                         "dense_bytes": int(dense), "band_bytes": int(wire),
                                                         "encode_ms": [], "memcpy_ms": []})
            if r["band_bytes"] != int(wire):
                raise common.MeasureError(f"bench_surface_band {n}^3: band bytes differ between runs")
            r["encode_ms"].append(float(enc))
            r["memcpy_ms"].append(float(mem))
    return list(rows.values())


def run(ctx) -> dict:
    import numpy as np
    quick = ctx.quick
    # Bytes and encoding cost.
    band = band_runs(ctx, BAND_SIZES[quick]) + band_runs(ctx, ["--ranks", 8, BAND_SIZES[quick][-1]])
    for r in band:
        r["encode_ms"], r["memcpy_ms"] = common.spread(r["encode_ms"]), common.spread(r["memcpy_ms"])
        r["ratio"] = r["dense_bytes"] / r["band_bytes"]
    ctx.note(f"band: {len(band)} cases")

    # Mesh volume against the fill-level sum.
    volume = []
    for n in VOLUME_SIZES[quick]:
        f = refined_dam(n)
        raw, inc = ctx.tmp / f"dam{n}.raw", ctx.tmp / f"dam{n}.inc"
        f.tofile(raw)
        ctx.run([ctx.bin / "povstream", "mesh", "--in", raw, "--dims", f"{n},{n},{n}", "--type", "f32",
                 "--iso", "0.5", "--normals", "none", "--out", inc])
        v, t = read_mesh2(inc)
        vol = closed_volume(v, t, f"povstream mesh of the {n}^3 dam")
        fill = float(f.astype(np.float64).sum())
        volume.append({"n": n, "fill_sum": fill, "mesh_volume": vol, "rel_error": (vol - fill) / fill,
                       "triangles": int(len(t)), "interface_cells": int(((f > 0) & (f < 1)).sum())})
        raw.unlink()
        inc.unlink()
        ctx.note(f"volume {n}^3: mesh {vol:.1f} against fill sum {fill:.1f} ({100 * (vol - fill) / fill:+.3f} %)")

    # The server's sustained frame rate.
    n = STAGE_N[quick]
    rates, cpus, parts = [], [], []
    for _ in range(ctx.repeats):
        p = ctx.run([ctx.bin / "bench_surface_stage", n, STAGE_FRAMES, 2, ctx.tmp / "stage"])
        out = p.stdout + p.stderr
        one, rate, done = STAGE_ONE.search(out), STAGE_RATE.search(out), STAGE_DONE.search(out)
        if not (one and rate and done):
            raise common.MeasureError(f"bench_surface_stage {n}: unexpected output\n{out[-2000:]}")
        rejected, written, discarded, incomplete = map(int, done.groups())
        if rejected or discarded or incomplete or written != STAGE_FRAMES:
            raise common.MeasureError(f"bench_surface_stage {n}: {written} of {STAGE_FRAMES} frames written, "
                                      f"{rejected} rejected, {discarded} discarded, {incomplete} incomplete")
        rates.append(float(rate[5]))
        cpus.append(float(rate[6]))
        parts.append([float(one[1]), float(one[2]), float(one[4])])
        triangles, text_mb = int(one[3]), float(one[5])
    stage = {"n": n, "frames": STAGE_FRAMES, "writers": 2, "frames_per_s": common.spread(rates),
             "cpu_s_per_frame": common.spread(cpus), "triangles": triangles, "mesh2_mb": text_mb,
             "rebuild_ms": common.spread([p[0] for p in parts]), "mesh_ms": common.spread([p[1] for p in parts]),
             "text_ms": common.spread([p[2] for p in parts])}
    ctx.note(f"stage {n}^3: {common.fmt_spread(stage['frames_per_s'])} frames/s")
    return {"band": band, "volume": volume, "stage": stage}


# ------------------------------------------------------------------------------------------------ output

def plots(data, env, out):
    fig, ax = common.figure("Free surface: bytes per frame on the wire", "cells in the domain (N³)", "bytes per frame",
                            logx=True, logy=True)
    one = [r for r in data["band"] if r["blocks"] == 1]
    cells = [r["n"] ** 3 for r in one]
    ax.plot(cells, [r["dense_bytes"] for r in one], "o-", label="dense float32 fill levels")
    ax.plot(cells, [r["band_bytes"] for r in one], "s-", label="band (masks + band values), 1 block")
    eight = [r for r in data["band"] if r["blocks"] == 8]
    if eight:
        ax.plot([r["n"] ** 3 for r in eight], [r["band_bytes"] for r in eight], "^", ms=9, label="band, 2x2x2 blocks")
    ax.legend()
    a = common.save(fig, env, out, "surface_bytes.png", "bytes are exact (one value per case)")

    fig, ax = common.figure("Free surface: mesh volume against the fill-level sum", "cells per edge N",
                            "|mesh volume − Σ fill| / Σ fill", logx=True, logy=True)
    vol = data["volume"]
    ns = [r["n"] for r in vol]
    err = [abs(r["rel_error"]) for r in vol]
    ax.plot(ns, err, "o-", label="marching cubes at iso 0.5 (povstream mesh = the server's stage)")
    ref = err[-1] * ns[-1]
    ax.plot(ns, [ref / n for n in ns], "--", color="gray", label="∝ 1/N through the finest grid")
    for r in vol:
        ax.annotate("+" if r["rel_error"] > 0 else "−", (r["n"], abs(r["rel_error"])), textcoords="offset points",
                    xytext=(4, 4), fontsize=8)
    ax.legend()
    b = common.save(fig, env, out, "surface_volume.png", "deterministic (one value per grid); sign marked")
    return [(a, "Free surface: band bytes against dense bytes per frame"),
            (b, "Free surface: the mesh's volume error against the fill-level sum as the grid is refined")]


def _ratio(r):
    """encode / memcpy, when the memcpy is long enough for the bench's 0.01 ms resolution."""
    m = r["memcpy_ms"]["median"]
    return common.sig(r["encode_ms"]["median"] / m, 2) if m >= 0.02 else "n/a"


def _ms(s):
    return common.fmt_spread(s, 2) if s["median"] >= 0.01 else "< 0.01"


def _band_table(data):
    rows = []
    for r in data["band"]:
        rows.append([f"{r['n']}³", r["blocks"], r["band_cells"], common.fmt_bytes(r["dense_bytes"]),
                     common.fmt_bytes(r["band_bytes"]), f"1/{common.sig(r['ratio'])}",
                     common.fmt_spread(r["encode_ms"]), _ms(r["memcpy_ms"]), _ratio(r)])
    return common.md_table(["domain", "blocks", "band cells", "dense", "band on the wire", "band / dense",
                            "encode ms (CPU)", "memcpy ms", "encode / memcpy"], rows)


def _volume_table(data):
    rows = [[f"{r['n']}³", r["interface_cells"], r["triangles"], common.sig(r["fill_sum"], 6),
             common.sig(r["mesh_volume"], 6), f"{100 * r['rel_error']:+.3f} %"] for r in data["volume"]]
    return common.md_table(["grid", "interface cells", "triangles", "Σ fill levels", "mesh volume",
                            "volume error"], rows)


def _stage_table(data):
    s = data["stage"]
    rows = [[f"one frame on one thread: rebuild the {s['n']}³ volume from the band", f"{common.fmt_spread(s['rebuild_ms'])} ms"],
            [f"marching cubes ({s['triangles']} triangles)", f"{common.fmt_spread(s['mesh_ms'])} ms"],
            [f"mesh2 text ({common.sig(s['mesh2_mb'])} MB)", f"{common.fmt_spread(s['text_ms'])} ms"],
            [f"sustained, {s['frames']} frames back to back, {s['writers']} writers",
             f"**{common.fmt_spread(s['frames_per_s'])} frames/s**; {common.fmt_spread(s['cpu_s_per_frame'])} CPU s per frame"]]
    return common.md_table(["FreeSurface stage", f"{s['frames_per_s']['n']} runs: median (min..max)"], rows)


def blocks(data):
    return {"band": _band_table(data), "volume": _volume_table(data), "stage": _stage_table(data)}


def section(data):
    one = [r for r in data["band"] if r["blocks"] == 1]
    small, big = one[0], one[-1]
    vol = data["volume"]
    worst = max(vol, key=lambda r: abs(r["rel_error"]))
    fine = vol[-1]
    s = data["stage"]
    enc = [float(_ratio(r)) for r in one if _ratio(r) != "n/a"]
    return "\n".join([
        "`bench_surface_band` encodes a dam's fill levels as the adaptor does (the liquid and band masks,",
        "the band's values) and counts the bytes against the dense float32 block; `povstream mesh` meshes a",
        "dam refined at fixed shape as the server's FreeSurface stage does, and the mesh's enclosed volume is",
        "compared with the sum of the fill levels; `bench_surface_stage` times the real server on a dam.",
        "",
        _band_table(data), "",
        f"The band is 1/{common.sig(small['ratio'])} of the dense bytes at {small['n']}³ and "
        f"1/{common.sig(big['ratio'])} at {big['n']}³: it grows with the surface (N²), the dense field with N³. "
        f"Encoding costs {common.sig(min(enc), 2)}-{common.sig(max(enc), 2)}× a memcpy of the dense block, on the rank.",
        "",
        _volume_table(data), "",
        f"The mesh {'holds less' if all(r['rel_error'] < 0 for r in vol) else 'differs from the'} liquid "
        f"{'than ' if all(r['rel_error'] < 0 for r in vol) else ''}the fill levels sum to: "
        f"{100 * abs(vol[0]['rel_error']):.2g} % at {vol[0]['n']}³, {100 * abs(fine['rel_error']):.2g} % at {fine['n']}³ "
        f"(at most {100 * abs(worst['rel_error']):.2g} %). Marching cubes cuts the corners of convex liquid (the "
        "droplets, the column's edges) by a fraction of a cell, so the error follows the share of interface "
        "cells and falls with refinement, not steadily.",
        "",
        _stage_table(data), "",
        f"The server sustains {common.fmt_spread(s['frames_per_s'])} frames/s on a {s['n']}³ dam with "
        f"{s['writers']} writers; frames beyond that wait in the writer queue and then push back on the ranks.",
    ])


def targets(data):
    one = [r for r in data["band"] if r["blocks"] == 1]
    eight = [r for r in data["band"] if r["blocks"] == 8]
    s = data["stage"]
    res = (f"band 1/{common.sig(one[0]['ratio'])} ({one[0]['n']}³) to 1/{common.sig(one[-1]['ratio'])} ({one[-1]['n']}³) "
           "of the dense bytes" + (f", 1/{common.sig(eight[0]['ratio'])} in 2x2x2 blocks" if eight else "") +
           f"; the server sustains **{common.fmt_spread(s['frames_per_s'])} frames/s** of {s['n']}³ ({s['writers']} writers)")
    return [("free surface: the band against the dense fill levels on the wire; the server's frame rate on a dam",
             res, "measured")]
