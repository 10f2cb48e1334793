"""CellFields: merged boxes against one box per cell, as POV-Ray parses them; and masks on the wire.

- Scenes: `gen_cells porous X Y 45 SOLID 1 8` (seeded random overlapping spheres of radius 8, the report's
  porous medium) at several domain sizes (40 % solid) and solid fractions; `povstream cells` writes the
  include both ways (`--merge on`: maximal boxes, cells no ray can reach left out; `--merge off`: one box per
  cell, the report's way). POV-Ray 3.7 parses each scene for a 1x1 image (`-D +W1 +H1`): its own Parse and
  Bounding times, and its peak resident set (GNU time's %M). POV-Ray must exit 0 and count as many
  finite objects as `povstream cells` says it wrote.
- Wire: `bench_cell_mask_bytes XxYxZ`: the adaptor's selection and the wire codec per rank block (1, 16,
  64 blocks), bytes against the raw u8 field.
"""
from __future__ import annotations

import os
import re
import subprocess
import time

import common

TITLE = "CellFields: objects, POV-Ray parse time and memory, merged against one box per cell"
REPEATS = (2, 3)

Z = 45
# Domain edges (X = Y) at 40 % solid; the solid-fraction sweep runs on SWEEP_EDGE.
SIZES = {True: [50, 100, 150], False: [100, 200, 400, 941]}
PER_CELL_ONE_RUN = 941          # one box per cell at 941x941x45 parses for minutes in 5 GB: one run there
SWEEP_EDGE = {True: 50, False: 100}
FRACTIONS = {True: [0.1, 0.4, 0.7], False: [0.05, 0.1, 0.2, 0.4, 0.6, 0.8]}
SOLID = 0.4                     # the domain-size series' solid fraction
WIRE_DIMS = {True: "470x470x45", False: "941x941x45"}

CELLS_OUT = re.compile(r": (\d+) objects \((\d+) boxes\) for (\d+) of (\d+) cells, (\d+) enclosed cells left out; (\d+) bytes")
CELLS_TIME = re.compile(r"time: build ([0-9.]+) s")
POV_TIME = {k: re.compile(rf"{k} Time:.*\(([0-9.]+) seconds\)") for k in ("Parse", "Bounding")}
POV_FINITE = re.compile(r"Finite Objects:\s+(\d+)")
WIRE_ROW = re.compile(r"^(\S+)\s+(\d+)x\s*(\d+)x\s*(\d+)\s+([0-9.]+)% solid\s+(\d+) blocks\s+u8 field\s+(\d+) B\s+bitmask\s+(\d+) B"
                      r"\s+wire\s+(\d+) B \(\+\s*(\d+) B headers\).*RUNS in (\d+)/(\d+)\s+select\+encode ([0-9.]+) ms, u8 memcpy ([0-9.]+) ms",
                      re.M)


def povray_parse(ctx, inc, expect_objects: int, where: str) -> dict:
    """POV-Ray's parse and bounding seconds and peak RSS (MiB) for a scene holding `inc`."""
    d = inc.parent
    scene = d / "scene.pov"
    scene.write_text("camera { location <0, 200, -100> look_at <50, 0, 50> }\n"
                     "light_source { <0, 500, -200> color rgb 1 }\n"
                     f'#include "{inc.name}"\n')
    log, rss_file = d / "povray.log", d / "povray.rss"
    # Peak RSS from GNU time, which forks POV-Ray itself: a child forked from this (large) Python process
    # would carry the parent's resident set in its ru_maxrss from before the exec.
    t0 = time.perf_counter()
    with open(log, "w") as f:
        p = subprocess.run(["/usr/bin/time", "-o", str(rss_file), "-f", "%M", "povray", "+Iscene.pov", "+W1", "+H1",
                            "-D", "+O/dev/null"], cwd=d, stdout=f, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    text = log.read_text(errors="replace")
    if p.returncode != 0:
        raise common.MeasureError(f"{where}: povray exited {p.returncode}:\n{text[-2000:]}")
    try:
        rss_kib = int(rss_file.read_text().split()[-1])
    except (OSError, ValueError, IndexError):
        raise common.MeasureError(f"{where}: /usr/bin/time gave no peak RSS ({rss_file})")
    parse, bound, finite = POV_TIME["Parse"].search(text), POV_TIME["Bounding"].search(text), POV_FINITE.search(text)
    if not (parse and bound and finite):
        raise common.MeasureError(f"{where}: povray printed no Parse/Bounding time or object count:\n{text[-2000:]}")
    if int(finite[1]) != expect_objects:
        raise common.MeasureError(f"{where}: POV-Ray counted {finite[1]} finite objects, povstream cells wrote {expect_objects}")
    return {"parse_s": float(parse[1]), "bound_s": float(bound[1]), "rss_mib": rss_kib / 1024.0, "wall_s": wall}


def build(ctx, raw, dims, merge: bool, out, where):
    p = ctx.run([ctx.bin / "povstream", "cells", "--in", raw, "--dims", ",".join(map(str, dims)), "--flag", "1",
                 "--out", out, "--merge", "on" if merge else "off"])
    text = p.stdout + p.stderr
    m, t = CELLS_OUT.search(text), CELLS_TIME.search(text)
    if not (m and t):
        raise common.MeasureError(f"{where}: unexpected output of povstream cells:\n{text}")
    return {"objects": int(m[1]), "selected": int(m[3]), "cells": int(m[4]), "enclosed": int(m[5]),
            "bytes": int(m[6]), "build_s": float(t[1])}


def measure_case(ctx, name, gen_args, dims, runs_per_cell):
    """Both ways of one geometry: objects, include bytes, build time, POV-Ray parse+bounding and peak RSS."""
    d = ctx.mkdtemp(name)
    raw = d / "field.raw"
    ctx.run([ctx.bin / "gen_cells", *gen_args[:1], *map(str, dims), *map(str, gen_args[1:]), raw])
    case = {"name": name, "dims": list(dims), "cells": dims[0] * dims[1] * dims[2]}
    for way, merge in (("merged", True), ("per_cell", False)):
        inc = d / f"{way}.inc"
        runs = ctx.repeats if (merge or dims[0] < PER_CELL_ONE_RUN) else min(ctx.repeats, runs_per_cell)
        builds, povs = [], []
        b = None
        for _ in range(runs):
            b = build(ctx, raw, dims, merge, inc, f"{name} {way}")
            builds.append(b["build_s"])
            povs.append(povray_parse(ctx, inc, b["objects"], f"{name} {way}"))
        inc.unlink()
        case[way] = {"objects": b["objects"], "bytes": b["bytes"], "enclosed": b["enclosed"],
                     "build_s": common.spread(builds),
                     "parse_s": common.spread([p["parse_s"] + p["bound_s"] for p in povs]),
                     "rss_mib": common.spread([p["rss_mib"] for p in povs])}
        case["selected"] = b["selected"]
        ctx.note(f"{name} {way}: {b['objects']} objects, parse+bounding "
                 f"{common.fmt_spread(case[way]['parse_s'])} s, {common.fmt_spread(case[way]['rss_mib'])} MiB")
    raw.unlink()
    return case


def run(ctx) -> dict:
    if not os.access("/usr/bin/time", os.X_OK):
        raise common.Skip("/usr/bin/time (GNU time) is not installed: POV-Ray's peak memory cannot be read")
    q = ctx.quick
    sizes = [measure_case(ctx, f"porous {e}x{e}x{Z}", ["porous", SOLID, 1, 8], (e, e, Z), 1) for e in SIZES[q]]
    same, edge = {c["dims"][0]: c for c in sizes}, SWEEP_EDGE[q]
    # The sweep's case at the size series' fraction is the size series' own (the same seeded field).
    sweep = [same[edge] if s == SOLID and edge in same else
             measure_case(ctx, f"porous {edge}x{edge}x{Z} at {int(100 * s)} %", ["porous", s, 1, 8],
                          (edge, edge, Z), ctx.repeats) for s in FRACTIONS[q]]
    sparse = measure_case(ctx, "sparse 400x400x45 (20 boxes)", ["sparse", 20, 1], (400, 400, Z), ctx.repeats)

    wire = {}
    for _ in range(ctx.repeats):
        out = ctx.run([ctx.bin / "bench_cell_mask_bytes", WIRE_DIMS[q]]).stdout
        rows = WIRE_ROW.findall(out)
        if not rows:
            raise common.MeasureError(f"bench_cell_mask_bytes: no result rows in\n{out}")
        for geo, x, y, z, solid, blocks, u8, bitmask, wb, hb, runs_n, runs_of, enc_ms, mem_ms in rows:
            r = wire.setdefault((geo, int(blocks)), {"geometry": geo, "blocks": int(blocks), "solid_pct": float(solid),
                                                    "u8_bytes": int(u8), "bitmask_bytes": int(bitmask),
                                                    "wire_bytes": int(wb), "header_bytes": int(hb),
                                                    "runs_blocks": int(runs_n), "encode_ms": [], "memcpy_ms": []})
            r["encode_ms"].append(float(enc_ms))
            r["memcpy_ms"].append(float(mem_ms))
    for r in wire.values():
        r["encode_ms"], r["memcpy_ms"] = common.spread(r["encode_ms"]), common.spread(r["memcpy_ms"])
    return {"solid": SOLID, "sizes": sizes, "sweep": sweep, "sparse": sparse, "wire_dims": WIRE_DIMS[q], "wire": list(wire.values())}


# ------------------------------------------------------------------------------------------------ output

WAYS = (("per_cell", "one box per cell", "o-"), ("merged", "merged boxes", "s-"))


def _spread_plot(ax, xs, cases, key):
    for way, label, style in WAYS:
        common.errorbar(ax, xs, [c[way][key] for c in cases], label, linestyle="-")


def plots(data, env, out):
    pics = []
    sizes = data["sizes"]
    cells = [c["cells"] for c in sizes]
    fig, ax = common.figure(f"CellField objects against domain size ({100 * data['solid']:.0f} % solid)", "cells in the domain",
                            "objects in the include", logx=True, logy=True)
    for way, label, style in WAYS:
        ax.plot(cells, [c[way]["objects"] for c in sizes], style, label=label)
    ax.legend()
    pics.append((common.save(fig, env, out, "cells_objects.png", "object counts are exact"),
                 "CellFields: objects against domain size, merged against one box per cell"))
    for key, what, unit, name in (("parse_s", "POV-Ray parse + bounding time", "s", "parse"),
                                  ("rss_mib", "POV-Ray peak memory", "MiB", "memory")):
        fig, ax = common.figure(f"CellFields: {what} against domain size ({100 * data['solid']:.0f} % solid)", "cells in the domain",
                                f"{what} ({unit})", logx=True, logy=True)
        _spread_plot(ax, cells, sizes, key)
        ax.legend()
        pics.append((common.save(fig, env, out, f"cells_{name}_size.png",
                                 f"points: median; bars: p10..p90 over runs ({_runs_note(sizes)})"),
                     f"CellFields: {what} against domain size, merged against one box per cell"))
    sweep = data["sweep"]
    frac = [c["selected"] / c["cells"] for c in sweep]
    fig, ax = common.figure(f"CellFields: POV-Ray parse + bounding against solid fraction ({sweep[0]['dims'][0]}x"
                            f"{sweep[0]['dims'][1]}x{sweep[0]['dims'][2]})", "solid fraction", "seconds",
                            logx=True, logy=True)
    _spread_plot(ax, frac, sweep, "parse_s")
    ax2 = ax.twinx()
    ax2.plot(frac, [c["per_cell"]["objects"] / c["merged"]["objects"] for c in sweep], "k:", label="objects per cell / merged")
    ax2.set_ylabel("objects, per cell / merged")
    ax.legend(loc="upper left")
    ax2.legend(loc="lower right")
    pics.append((common.save(fig, env, out, "cells_fraction.png", f"points: median; bars: p10..p90 over {sweep[0]['merged']['parse_s']['n']} runs"),
                 "CellFields: parse time against solid fraction, and the merge's reduction"))
    return pics


def _runs_note(cases):
    ns = sorted({c[w]["parse_s"]["n"] for c in cases for w in ("merged", "per_cell")})
    return "/".join(map(str, ns)) + " runs" + (" (one box per cell at the largest size: fewer)" if len(ns) > 1 else "")


def _row(c):
    m, p = c["merged"], c["per_cell"]
    return [c["name"], c["selected"], p["objects"], m["objects"], f"{common.sig(p['objects'] / m['objects'], 3)}×",
            f"{common.fmt_spread(p['parse_s'])} / {common.fmt_spread(m['parse_s'])}",
            f"{common.fmt_spread(p['rss_mib'], 3)} / {common.fmt_spread(m['rss_mib'], 3)}",
            f"{common.fmt_spread(p['build_s'], 2)} / {common.fmt_spread(m['build_s'], 2)}",
            f"{common.sig(p['bytes'] / 1e6)} / {common.sig(m['bytes'] / 1e6)}"]


HEAD = ["case", "cells selected", "objects per cell", "objects merged", "ratio",
        "POV-Ray parse+bounding s, per cell / merged", "POV-Ray peak MiB, per cell / merged",
        "`povstream cells` build s, per cell / merged", "include MB, per cell / merged"]


def _wire_table(data):
    rows = []
    for geo in dict.fromkeys(r["geometry"] for r in data["wire"]):
        rs = [r for r in data["wire"] if r["geometry"] == geo]
        one = rs[0]
        cells = [f"{common.fmt_bytes(r['wire_bytes'] + r['header_bytes'])} = 1/{common.sig(r['u8_bytes'] / (r['wire_bytes'] + r['header_bytes']))}"
                 for r in rs]
        enc = "runs" if one["runs_blocks"] == one["blocks"] else ("bit mask" if one["runs_blocks"] == 0 else "mixed")
        rows.append([f"{geo} ({common.sig(one['solid_pct'], 2)} % solid)", enc, *cells,
                     f"{common.fmt_spread(one['encode_ms'], 2)} / {common.fmt_spread(one['memcpy_ms'], 2)}"])
    blocks = [f"{r['blocks']} block{'s' if r['blocks'] > 1 else ''}" for r in data["wire"]
              if r["geometry"] == data["wire"][0]["geometry"]]
    return common.md_table(["geometry", "encoding (1 block)", *[f"wire, {b} (with headers)" for b in blocks],
                            "select+encode ms / u8 memcpy ms (1 block)"], rows)


def _range(lo, hi, digits=2):
    a, b = common.sig(lo, digits), common.sig(hi, digits)
    return a if a == b else f"{a}-{b}"


def _cases(data):
    """Every case once: the sizes, the sweep's other fractions, the sparse geometry."""
    out = list(data["sizes"])
    out += [c for c in data["sweep"] if c not in out]
    return out + [data["sparse"]]


def blocks(data):
    return {"table": common.md_table(HEAD, [_row(c) for c in _cases(data)]),
            "wire": _wire_table(data)}


def section(data):
    sizes, sweep = data["sizes"], data["sweep"]
    big = sizes[-1]
    speed = [c["per_cell"]["parse_s"]["median"] / max(c["merged"]["parse_s"]["median"], 1e-3) for c in sizes]
    mem = [c["per_cell"]["rss_mib"]["median"] / c["merged"]["rss_mib"]["median"] for c in sizes]
    # Where merging pays: the first size at which one box per cell costs POV-Ray a second more than merged.
    pays = next((c for c in sizes if c["per_cell"]["parse_s"]["median"] - c["merged"]["parse_s"]["median"] >= 1.0), None)
    red = [c["per_cell"]["objects"] / c["merged"]["objects"] for c in sweep]
    fr = [c["selected"] / c["cells"] for c in sweep]
    build = [c["merged"]["build_s"]["median"] / max(c["per_cell"]["build_s"]["median"], 1e-3) for c in sizes]
    out = [
        f"Seeded porous media (overlapping spheres of radius 8) at {100 * data['solid']:.0f} % solid and growing domains, and at one",
        "size over a range of solid fractions; `povstream cells` writes each both ways and POV-Ray parses the",
        "scene for a 1×1 image: its Parse + Bounding time and its peak resident set.",
        "",
        common.md_table(HEAD, [_row(c) for c in _cases(data)]), "",
        f"**Where merging pays: everywhere an opaque CellField is drawn.** Merged boxes are "
        f"{_range(min(c['per_cell']['objects'] / c['merged']['objects'] for c in sizes), max(c['per_cell']['objects'] / c['merged']['objects'] for c in sizes))}× fewer objects at {100 * data['solid']:.0f} % "
        f"solid ({common.sig(min(red), 2)}× at {100 * fr[red.index(min(red))]:.0f} % to {common.sig(max(red), 2)}× at "
        f"{100 * fr[red.index(max(red))]:.0f} % solid), and POV-Ray parses them {_range(min(speed), max(speed))}× "
        f"faster in {_range(min(mem), max(mem))}× less memory; "
        f"at {big['name']} one box per cell takes {common.fmt_spread(big['per_cell']['parse_s'])} s and "
        f"{common.sig(big['per_cell']['rss_mib']['median'] / 1024, 2)} GiB against "
        f"{common.fmt_spread(big['merged']['parse_s'])} s and {common.sig(big['merged']['rss_mib']['median'], 2)} MiB.",
        (f"The difference passes a second of parse per frame from {pays['name']} on; below that both are "
         "interactive." if pays else "Below a second of parse per frame both ways are interactive at these sizes."),
        f"Building the merged include takes the server {_range(min(build), max(build))}× the time of "
        "one box per cell (in its writer pool, off the solver): "
        f"{'merging saves text to write' if max(build) < 1 else 'the merge costs more than the text it saves'}. "
        "Transparent or refracting vis types keep one box per cell (docs/SCENE.md).",
        "",
        f"Masks on the wire (`bench_cell_mask_bytes {data['wire_dims']}`: bytes against the raw u8 field):",
        "",
        _wire_table(data), "",
        "A mask travels as a bit mask or as run lengths, whichever is shorter, and only when it changed (whole "
        "every 32 frames); an unchanged frame sends only a header per CellField, flag and block.",
    ]
    return "\n".join(out)


def targets(data):
    big = data["sizes"][-1]
    m, p = big["merged"], big["per_cell"]
    objs = p["objects"] / m["objects"]
    parse = p["parse_s"]["median"] / m["parse_s"]["median"]
    mem = p["rss_mib"]["median"] / m["rss_mib"]["median"]
    porous = [r for r in data["wire"] if r["geometry"] == "porous"]
    worst = max((r["wire_bytes"] + r["header_bytes"]) / r["u8_bytes"] for r in porous)
    others = ", ".join(
        f"{g} 1/{common.sig(min(r['u8_bytes'] / (r['wire_bytes'] + r['header_bytes']) for r in data['wire'] if r['geometry'] == g))}"
        for g in dict.fromkeys(r["geometry"] for r in data["wire"]) if g != "porous")
    return [(f"CellFields: ≥ 20× fewer objects, POV-Ray parse and peak memory ≥ 10× lower than one box per cell "
             f"(porous, {100 * data['solid']:.0f} % solid)",
             f"{big['name']}: {common.sig(objs, 2)}× fewer objects; parse {common.fmt_spread(m['parse_s'])} s against "
             f"{common.fmt_spread(p['parse_s'])} s; {common.sig(m['rss_mib']['median'])} against "
             f"{common.sig(p['rss_mib']['median'])} MiB",
             "met" if objs >= 20 and parse >= 10 and mem >= 10 else "not met"),
            (f"CellField masks ≤ 1/8 of a u8 flag field on the wire (porous medium, {data['wire_dims']})",
             f"porous 1/{common.sig(1 / worst)} at worst over 1-64 blocks; {others}",
             "met" if worst <= 1 / 8 else "not met")]
