"""A waLBerla application with povstream (clients/walberla, app 1: tutorial 01_BasicLBM made 3-D around a
sphere), in waLBerla's own timing pool: no output, povstream every N steps, waLBerla's VTK output every N
steps, side by side in turn (bench/walberla_cost.sh). Needs a waLBerla source tree (WALBERLA_SOURCE)."""
from __future__ import annotations

import os
from collections import defaultdict
from pathlib import Path

import common

TITLE = "A waLBerla application: povstream against waLBerla's own VTK output"
REPEATS = (1, 3)
BETWEEN_RUNS = 1.5  # timed figures of two runs agree within this factor
SHARE_TARGET = 0.02  # povstream's share of the run
PER_FRAME_TARGET = 20  # VTK's time per frame / povstream's


def run(ctx) -> dict:
    app = ctx.build / "walberla/build/bin/Channel"
    source = ctx.env.get("WALBERLA_SOURCE", "")
    if source:
        ctx.note(f"building the waLBerla apps against {source}")
        ctx.run(["bash", ctx.root / "clients/walberla/build.sh"], env={"BUILD": ctx.build, "WALBERLA_SOURCE": source},
                timeout=3600)
    if not app.exists():
        raise common.Skip("needs a waLBerla source tree: make report WALBERLA_SOURCE=<dir> (see clients/walberla)")
    raw = ctx.tmp / "raw.txt"
    ctx.run(["bash", ctx.root / "bench/walberla_cost.sh", ctx.build, ctx.repeats], env={"RAW": raw}, timeout=3600)
    runs = defaultdict(list)
    steps = frames = 0
    for line in raw.read_text().split("\n"):
        if line.strip():
            mode, t, p, v, steps, frames = line.split()
            runs[mode].append((float(t), float(p), float(v)))
    steps, frames = int(steps), int(frames)
    if any(p <= 0 for _, p, _ in runs["povstream"]) or any(v <= 0 for _, _, v in runs["vtk"]):
        raise common.MeasureError("a run logged no povstream or VTK time in its timing pool")
    none = runs["none"]
    return {
        "steps": steps, "frames": frames, "cells": "96 × 64 × 64", "every": steps // frames,
        "step_ms": {m: common.spread([1000 * t / steps for t, _, _ in rs]) for m, rs in runs.items()},
        "pov_frame_ms": common.spread([1000 * p / frames for _, p, _ in runs["povstream"]]),
        "vtk_frame_ms": common.spread([1000 * v / frames for _, _, v in runs["vtk"]]),
        "pov_share": common.spread([p / t for t, p, _ in runs["povstream"]]),
        "vtk_share": common.spread([v / t for t, _, v in runs["vtk"]]),
        "vtk_over_pov": common.spread([v / p for (_, _, v), (_, p, _) in zip(runs["vtk"], runs["povstream"])]),
        "none_step_ms": common.spread([1000 * t / steps for t, _, _ in none]),
    }


def plots(data, env, out):
    fig, ax = common.figure(f"waLBerla channel, {data['cells']} cells, output every {data['every']} steps",
                            "", "time per frame of output (ms)", logy=True)
    names = ["povstream", "waLBerla VTK"]
    sp = [data["pov_frame_ms"], data["vtk_frame_ms"]]
    ax.bar(names, [s["median"] for s in sp], yerr=[[s["median"] - s["min"] for s in sp], [s["max"] - s["median"] for s in sp]],
           color=["#4878a8", "#c44e52"], capsize=4)
    n = sp[0]["n"]
    return [(common.save(fig, env, out, "walberla_frame.png", f"bars: min..max over {n} runs"),
             "Time per frame of output in waLBerla's timing pool: povstream's function against waLBerla's VTK output")]


def blocks(data):
    f = common.fmt_spread
    rows = [["no output", f(data["step_ms"]["none"]), "", ""],
            [f"povstream every {data['every']} steps", f(data["step_ms"]["povstream"]), f(data["pov_frame_ms"]),
             f(data["pov_share"], scale=100, unit=" %")],
            [f"VTK every {data['every']} steps", f(data["step_ms"]["vtk"]), f(data["vtk_frame_ms"]),
             f(data["vtk_share"], scale=100, unit=" %")]]
    table = common.md_table(["run", "time per step (ms)", "output per frame (ms)", "output share of the run"], rows)
    share, ratio = data["pov_share"]["median"], data["vtk_over_pov"]["median"]
    target = (f"povstream **{common.sig(100 * share, 2)} %** of the run ({common.sig(data['pov_frame_ms']['median'], 2)} ms a frame); "
              f"VTK **{common.sig(ratio, 3)}×** as much per frame")
    verdict = "met" if share <= SHARE_TARGET and ratio >= PER_FRAME_TARGET else "not met"
    return {"table": table, "target": target, "verdict": verdict}


def targets(data):
    b = blocks(data)
    return [(f"a waLBerla app: povstream ≤ {SHARE_TARGET:.0%} of the run and ≥ {PER_FRAME_TARGET}× cheaper per frame "
             "than waLBerla's VTK output", b["target"], b["verdict"])]


def section(data):
    return "\n".join([
        f"{data['cells']} cells in 8 blocks on one rank, {data['steps']} steps; the streamed frame is density and "
        "velocity over the whole domain at 2 bytes per voxel and the NoSlip cells; VTK writes the same fields, "
        "binary. Times are totals of waLBerla's timing pool, so the solver measures both outputs alike.", "",
        blocks(data)["table"], "",
        f"**Reading.** {blocks(data)['target']}: writing waLBerla's VTK files costs the solver "
        f"{common.sig(data['vtk_share']['median'] * 100, 2)} % of the run where streaming costs "
        f"{common.sig(data['pov_share']['median'] * 100, 2)} %."])
