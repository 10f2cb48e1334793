"""Rendering a run's frames: `povstream render` with a povray process per picture against a Slurm job per
picture (a private single-node cluster, tests/slurm/cluster.sh), and the live preview's defaults against a
full-quality picture of the same frame (one POV-Ray thread, CPU time)."""
from __future__ import annotations

import os
import re
import resource
import socket
import subprocess
import time

import common

TITLE = "Rendering: a povray process against a Slurm job per picture, a preview against a full picture"
REPEATS = (2, 4)
BETWEEN_RUNS = 1.5  # timed figures of two runs agree within this factor
SIZE, WORKERS = "320x240", 2
CASE = "tests/e2e/cases/canal-small.prm"


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stream(ctx, out, preview):
    """Streams the e2e canal from 2 ranks into out/ (and the preview lane's wrapper into preview/)."""
    port = _port()
    serve = subprocess.Popen([ctx.bin / "povstream", "serve", "--listen", f"tcp://127.0.0.1:{port}", "--out", out,
                              "--preview", preview, "--exit-after-run"], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        ctx.run(["mpiexec", "--oversubscribe", "-n", "2", ctx.bin / "lbm-mini", ctx.root / CASE], timeout=600,
                env={"POVSTREAM_ENDPOINT": f"tcp://127.0.0.1:{port}", "OMPI_ALLOW_RUN_AS_ROOT": 1,
                     "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": 1})
        log, _ = serve.communicate(timeout=120)
    finally:
        if serve.poll() is None:
            serve.kill()
    if serve.returncode != 0:
        raise common.MeasureError(f"povstream serve exited {serve.returncode}:\n{log[-3000:]}")
    rows = [l.split("\t") for l in (out / "manifest.tsv").read_text().splitlines() if l and not l.startswith("#")]
    if not rows or any(r[3] != "complete" for r in rows):
        raise common.MeasureError(f"{out}/manifest.tsv: not every frame is complete")
    return rows


def _cpu_seconds(ctx, cmd, cwd) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    ctx.run(cmd, cwd=cwd, timeout=600)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _render(ctx, out, backend, env):
    t0 = time.perf_counter()
    ctx.run([ctx.bin / "povstream", "render", out, "--backend", backend, "--poll", "0.2", "--workers", WORKERS,
             "--threads", "1", "--size", SIZE, "--force"], env=env, timeout=900)
    wall = time.perf_counter() - t0
    jobs = [l.split("\t") for l in (out / "log/jobs.tsv").read_text().splitlines() if l and not l.startswith("#")]
    return wall, jobs


def run(ctx) -> dict:
    out, preview = ctx.tmp / "out", ctx.tmp / "preview"
    rows = _stream(ctx, out, preview)
    frames = len(rows)
    frame = rows[-1][0]

    # Preview against full quality: the preview lane's wrapper at its defaults, the camera file at 640x480.
    wrapper = next(out.glob(".preview-Cam*.pov"), None)
    if wrapper is None:
        raise common.MeasureError(f"{out}: serve --preview wrote no .preview-Cam*.pov")
    cam = wrapper.name[len(".preview-"):]
    # As the preview lane and the render queue call povray: the frame number, photons off in the preview.
    common_args = ["+Q9", "+WT1", "-D", "-GA", f"Declare=timestep={frame}"]
    cases = {"preview": ["povray", f"+I{wrapper.name}", "+Opreview.png", "+W160", "+H120", "Declare=povstream_photons=0"] + common_args,
             "full": ["povray", f"+I{cam}", "+Ofull.png", "+W640", "+H480", "Declare=povstream_photons=1"] + common_args}
    cpu = {k: [] for k in cases}
    for name, _ in common.interleaved(cases, ctx.repeats):
        cpu[name].append(_cpu_seconds(ctx, cases[name], out))

    # Backends: local against Slurm, alternating.
    slurm_env, cluster = None, ctx.tmp / "cluster"
    can = ctx.run(["bash", ctx.root / "tests/slurm/cluster.sh", "can-run"], check=False)
    backends = {"local": {"wall": [], "per_render": []}}
    slurm_note = can.stdout.strip()
    if can.returncode == 0:
        start = ctx.run(["bash", ctx.root / "tests/slurm/cluster.sh", "start", cluster, os.getpid()], timeout=300)
        m = re.search(r"export SLURM_CONF=(\S+)", start.stdout)
        slurm_env = {"SLURM_CONF": m[1]}
        backends["slurm"] = {"wall": [], "per_render": []}
    try:
        for backend, _ in common.interleaved(list(backends), ctx.repeats, seed=2):
            wall, jobs = _render(ctx, out, backend, slurm_env if backend == "slurm" else None)
            done = jobs[-frames:]
            if len(done) != frames:
                raise common.MeasureError(f"{backend}: jobs.tsv has {len(done)} renders, expected {frames}")
            backends[backend]["wall"].append(wall)
            backends[backend]["per_render"] += [float(j[7]) for j in done]
    finally:
        if slurm_env:
            ctx.run(["bash", ctx.root / "tests/slurm/cluster.sh", "stop", cluster], check=False)
    return {"frames": frames, "size": SIZE, "workers": WORKERS, "camera": cam,
            "preview_cpu_s": common.spread(cpu["preview"]), "full_cpu_s": common.spread(cpu["full"]),
            "backends": {b: {k: common.spread(v) for k, v in d.items()} for b, d in backends.items()},
            "slurm_missing": None if "slurm" in backends else slurm_note}


def plots(data, env, out):
    fig, ax = common.figure(f"povstream render: {data['frames']} frames at {data['size']}, {data['workers']} workers",
                            "", "seconds per picture (submission to picture)")
    names = list(data["backends"])
    sp = [data["backends"][b]["per_render"] for b in names]
    ax.bar(names, [s["median"] for s in sp], yerr=[[s["median"] - s["p10"] for s in sp], [s["p90"] - s["median"] for s in sp]],
           capsize=4, color=["#4878a8", "#dd8452"][:len(names)])
    return [(common.save(fig, env, out, "render_backends.png", f"bars: p10..p90 over {sp[0]['n']} renders"),
             "Seconds per picture: a povray process against a Slurm job")]


def blocks(data):
    f = common.fmt_spread
    rows = [[b, f(d["wall"], unit=" s"), f(d["per_render"], unit=" s")] for b, d in data["backends"].items()]
    t = common.md_table(["backend", f"wall, {data['frames']} pictures", "per picture"], rows)
    ratio = data["full_cpu_s"]["median"] / data["preview_cpu_s"]["median"]
    prev = (f"the preview's defaults (160x120, no antialiasing, photons off) take {f(data['preview_cpu_s'], unit=' s')} "
            f"of CPU, a 640x480 picture at the same quality {f(data['full_cpu_s'], unit=' s')} "
            f"({common.sig(ratio, 2)}× as long)")
    return {"backends": t, "preview": prev}


def section(data):
    b = data["backends"]
    lines = [f"The {data['frames']} frames of `{CASE}`, rendered with `povstream render --workers {data['workers']} "
             f"--threads 1 --size {data['size']}`; per picture is `log/jobs.tsv`'s time from the start of povray "
             "(local) or from `sbatch` (slurm) to the picture renamed into `png/`.", "", blocks(data)["backends"], ""]
    if "slurm" in b:
        sl, lo = b["slurm"]["per_render"], b["local"]["per_render"]
        extra = sl["median"] - lo["median"]
        if sl["p10"] > lo["p90"]:
            cost = (f"A Slurm job adds {common.sig(extra, 2)} s per picture here (submission, scheduling, job start, "
                    "the polls): the batch system pays off for pictures that take much longer than that, or when the "
                    "cluster has more nodes than the server's host has cores.")
        else:
            cost = (f"A Slurm job costs no more per picture than a povray process within the spread "
                    f"(medians {common.sig(sl['median'], 3)} s and {common.sig(lo['median'], 3)} s): at this picture "
                    "size the render dominates submission and scheduling, so the batch system costs nothing and "
                    "gains every node the cluster has.")
        lines.append(f"**Reading.** {cost} For the live view, {blocks(data)['preview']}.")
    else:
        lines.append(f"Slurm was not measured: {data['slurm_missing']}. For the live view, {blocks(data)['preview']}.")
    return "\n".join(lines)
