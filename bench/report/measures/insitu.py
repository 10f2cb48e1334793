"""The solver's cost per frame: streamed to povstream against written in situ as the report's module does.

`bench_insitu` (bench/bench_insitu.cpp) runs lbm-mini's real time loop on the canal
(solver-mini/cases/canal.prm, 50^3 cells) with its povray block: Listing 4's velocity slice and Listing 7's
density box. Every frame is written one of two ways, each after its own time step, in an order shuffled
every frame: *stream* (lbm-mini's four adaptor calls to a real `povstream serve --render none` on
loopback, started here as bench/run-benchmarks.sh does) and *in situ* (what the report's module does on
every rank: gather the box's cells, quantize, write the df3 and the include files, fsync each). A frame's
time is the slowest rank's. One run = one `mpiexec ... bench_insitu --reps 1` of F frames of each kind;
the spread is over runs, the rank counts interleaved. Valid only if the ranks dropped nothing, the
server wrote every frame streamed, and (on one rank) the in-situ df3 is the server's byte for byte.
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess

import common

TITLE = "In situ as the report's module writes, against streaming: the solver's cost per frame"
REPEATS = (2, 5)
# Timed figures of two runs agree within this factor: sub-millisecond writes through the page cache.
BETWEEN_RUNS = 2.5

RANKS = [1, 4]
FRAMES = {True: 30, False: 100}
WARMUP = {True: 100, False: 250}
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_mpi_yield_when_idle": "1"}

ROW = re.compile(r"^\| (\d+) \((\d+)x(\d+)x(\d+)\) \| (\d+) x (\d+) \| " + r"([0-9.]+) \| " * 10 + r"(\d+) \| ([0-9.]+) \| \*\*([0-9.]+)\*\*", re.M)
COLS = ["insitu_ms", "quantize_ms", "df3_write_ms", "df3_fsync_ms", "inc_write_ms", "inc_fsync_ms", "df3_kib",
        "stream_ms", "shipped_kib", "step_ms"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def one_run(ctx, cases_dir, ranks: int, k: int) -> dict:
    work = ctx.mkdtemp(f"insitu-{ranks}-{k}-")
    port = free_port()
    srv_out = work / "server"
    with open(work / "server.log", "w") as log:
        server = subprocess.Popen([str(ctx.bin / "povstream"), "serve", "--listen", f"tcp://127.0.0.1:{port}",
                                   "--out", str(srv_out), "--render", "none", "--exit-after-run"],
                                  stdout=log, stderr=subprocess.STDOUT)
    try:
        p = ctx.run(["mpiexec", "--oversubscribe", "-n", ranks, ctx.bin / "bench_insitu", "--endpoint",
                     f"tcp://127.0.0.1:{port}", "--out", work / "insitu", "--prm", cases_dir / "canal.prm",
                     "--frames", FRAMES[ctx.quick], "--reps", 1, "--warmup", WARMUP[ctx.quick], "--no-header"],
                    env=MPI_ENV, timeout=600)
        rc = server.wait(timeout=120)
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    slog = (work / "server.log").read_text(errors="replace")
    if rc != 0:
        raise common.MeasureError(f"bench_insitu {ranks} ranks: povstream serve exited {rc}:\n{slog[-2000:]}")
    out = p.stdout
    m = ROW.search(out)
    streamed = re.search(r"^streamed frames: (\d+)", out, re.M)
    same = re.search(r"^same fields: server frame (\d+), in-situ frame (\d+)", out, re.M)
    if not (m and streamed and same):
        raise common.MeasureError(f"bench_insitu {ranks} ranks: unexpected output:\n{out[-2000:]}")
    vals = [float(x) for x in m.groups()[6:16]] + [float(m[18])]
    drops = int(m[17])
    if drops:
        raise common.MeasureError(f"bench_insitu {ranks} ranks: the adaptor dropped {drops} frames")
    manifest = srv_out / "manifest.tsv"
    written = sum(1 for line in manifest.read_text().splitlines() if line and not line.startswith("#")) if manifest.exists() else 0
    if written != int(streamed[1]):
        raise common.MeasureError(f"bench_insitu {ranks} ranks: {streamed[1]} frames streamed, {written} written by the server")
    if ranks == 1:
        sf, isf = same[1], same[2]
        compared = 0
        for f in sorted((work / "insitu" / "dat" / "0").glob(f"DensField*Patch0_{isf}.df3")):
            fid = f.name[len("DensField"):].split("Patch")[0]
            theirs = srv_out / "dat" / f"DensField{fid}_{sf}.df3"
            if not theirs.exists() or theirs.read_bytes() != f.read_bytes():
                raise common.MeasureError(f"bench_insitu: DensField {fid} written in situ differs from the server's ({theirs})")
            compared += 1
        if not compared:
            raise common.MeasureError("bench_insitu: no in-situ df3 to compare with the server's")
    shutil.rmtree(work, ignore_errors=True)
    r = dict(zip(COLS, vals[:10]))
    r["grid"] = "x".join(m.groups()[1:4])
    r["ratio"] = r["insitu_ms"] / r["stream_ms"]
    r["df3_only_ratio"] = vals[10]
    r["no_fsync_ms"] = r["quantize_ms"] + r["df3_write_ms"] + r["inc_write_ms"]
    return r


def without_block(text: str, name: str) -> str:
    """The parameter text without its `name { ... }` blocks (braces nested to any depth)."""
    out, i = [], 0
    for m in re.finditer(r"\b" + name + r"\s*\{", text):
        if m.start() < i:
            continue
        depth, j = 1, m.end()
        while depth and j < len(text):
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        out.append(text[i:m.start()])
        i = j
    return "".join(out) + text[i:]


def run(ctx) -> dict:
    if not shutil.which("mpiexec"):
        raise common.Skip("mpiexec is not installed (deploy/install-deps.sh)")
    cases = ctx.tmp / "cases"
    shutil.copytree(ctx.root / "solver-mini" / "cases", cases)
    # The report's module writes only the cells of each box; the canal's density box asks for
    # interpolation, for which the stream also ships a halo. Without it both ways write the same cells. The
    # report's module has no VectorField either: the canal's streamlines are left out of both.
    prm = cases / "canal.prm"
    prm.write_text(without_block(re.sub(r"interpolation [12];", "", prm.read_text()), "VectorField"))
    runs = {n: [] for n in RANKS}
    for ranks, k in common.interleaved(RANKS, ctx.repeats):
        r = one_run(ctx, cases, ranks, k)
        runs[ranks].append(r)
        ctx.note(f"{ranks} rank(s): in situ {r['insitu_ms']:.3f} ms, stream {r['stream_ms']:.3f} ms ({r['ratio']:.1f}x)")
    out = []
    for ranks, rs in runs.items():
        row = {"ranks": ranks, "grid": rs[0]["grid"], "frames": FRAMES[ctx.quick], "runs": len(rs),
               "df3_kib": rs[0]["df3_kib"], "shipped_kib": rs[0]["shipped_kib"]}
        for key in COLS + ["ratio", "df3_only_ratio", "no_fsync_ms"]:
            if key not in ("df3_kib", "shipped_kib"):
                row[key] = common.spread([r[key] for r in rs])
        row["no_fsync_ratio"] = common.spread([r["no_fsync_ms"] / r["stream_ms"] for r in rs])
        out.append(row)
    return {"case": "canal.prm (50x50x50, interpolation removed)", "rows": out}


# ------------------------------------------------------------------------------------------------ output

BARS = (("stream_ms", "streamed (adaptor)"), ("no_fsync_ms", "in situ without fsync"),
        ("insitu_ms", "in situ, as the module writes"), ("step_ms", "one LBM time step"))


def plots(data, env, out):
    import numpy as np
    fig, ax = common.figure("The solver's cost per frame: streamed against written in situ (canal, 50³)",
                            "ranks", "ms per frame (slowest rank)", logy=True)
    rows = data["rows"]
    x = np.arange(len(rows))
    w = 0.8 / len(BARS)
    for i, (key, label) in enumerate(BARS):
        s = [r[key] for r in rows]
        med = [v["median"] for v in s]
        err = [[v["median"] - v["p10"] for v in s], [v["p90"] - v["median"] for v in s]]
        ax.bar(x + (i - (len(BARS) - 1) / 2) * w, med, w, yerr=err, capsize=3, label=label)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{r['ranks']} ({r['grid']})" for r in rows])
    ax.legend(fontsize=8)
    n = rows[0]["runs"]
    return [(common.save(fig, env, out, "insitu_cost.png", f"bars: median; whiskers: p10..p90 over {n} runs of {rows[0]['frames']} frames"),
             "In situ against streaming: the solver's cost per frame")]


def _table(data):
    rows = []
    for r in data["rows"]:
        rows.append([f"{r['ranks']} ({r['grid']})", f"{r['runs']} x {r['frames']}", common.fmt_spread(r["stream_ms"]),
                     common.fmt_spread(r["insitu_ms"]), common.fmt_spread(r["quantize_ms"], 2),
                     f"{common.fmt_spread(r['df3_write_ms'], 2)} + {common.fmt_spread(r['inc_write_ms'], 2)}",
                     f"{common.fmt_spread(r['df3_fsync_ms'], 2)} + {common.fmt_spread(r['inc_fsync_ms'], 2)}",
                     common.fmt_spread(r["step_ms"]), f"{r['shipped_kib']:.0f} / {r['df3_kib']:.0f}",
                     f"**{common.fmt_spread(r['ratio'], 2)}**", common.fmt_spread(r["no_fsync_ratio"], 2)])
    return common.md_table(["ranks", "runs x frames", "stream ms", "in situ ms", "gather+quantize ms",
                            "write ms (df3 + inc)", "fsync ms (df3 + inc)", "LBM step ms", "KiB shipped / df3",
                            "in situ / stream", "without fsync / stream"], rows)


def _readme(data):
    rows = data["rows"]
    st = [r["stream_ms"]["median"] for r in rows]
    ins = [r["insitu_ms"]["median"] for r in rows]
    fs = [(r["df3_fsync_ms"]["median"] + r["inc_fsync_ms"]["median"]) / r["insitu_ms"]["median"] for r in rows]
    rng = lambda v, d=2: common.sig(min(v), d) if common.sig(min(v), d) == common.sig(max(v), d) else f"{common.sig(min(v), d)}-{common.sig(max(v), d)}"
    return (f"A canal frame streamed costs the solver {rng(st)} ms (the slowest of {' or '.join(str(r['ranks']) for r in rows)} "
            f"ranks); written in situ as the report's module does (each rank quantizes and writes its files, flushed) "
            f"it costs {rng(ins)} ms, {rng([r['ratio']['median'] for r in rows], 2)}× as much, "
            f"{100 * min(fs):.0f}-{100 * max(fs):.0f} % of it waiting for the disk.")


def blocks(data):
    return {"table": _table(data), "readme": _readme(data)}


def section(data):
    rows = data["rows"]
    lo = min(r["ratio"]["median"] for r in rows)
    hi = max(r["ratio"]["median"] for r in rows)
    st = [r["stream_ms"]["median"] for r in rows]
    step = [r["stream_ms"]["median"] / r["step_ms"]["median"] for r in rows]
    fs = [(r["df3_fsync_ms"]["median"] + r["inc_fsync_ms"]["median"]) / r["insitu_ms"]["median"] for r in rows]
    return "\n".join([
        "lbm-mini's canal loop writes each frame both ways, shuffled: streamed through the adaptor to a real",
        "`povstream serve`, or in situ as the report's module does (gather, quantize, df3 and include files,",
        "fsync each). A frame's time is the slowest rank's; 4 ranks share 2 cores with the server.",
        "",
        _table(data), "",
        f"**Streaming costs the solver {common.sig(min(st), 2)}-{common.sig(max(st), 2)} ms a frame, "
        f"{common.sig(lo, 2)}-{common.sig(hi, 2)}× less than writing in situ** "
        f"({100 * min(step):.2g}-{100 * max(step):.2g} % of one LBM step): quantization, files and the disk "
        "are the server's, elsewhere. In situ, gathering and quantizing is the small part; the files' "
        f"creation, writes and above all fsync ({100 * min(fs):.0f}-{100 * max(fs):.0f} % of the in-situ time) "
        f"are the cost; on {rows[-1]['ranks']} ranks writing to one disk at once the slowest rank's in-situ time is "
        f"{common.sig(rows[-1]['insitu_ms']['median'] / rows[0]['insitu_ms']['median'], 2)}× one rank's. A module that skips fsync "
        "still pays the writes (last column), and the page cache writes them back later on the same node.",
    ])


TARGET = 20   # streaming at least this many times cheaper for the solver than writing in situ


def targets(data):
    rows = data["rows"]
    res = "; ".join(f"{r['ranks']} rank{'s' if r['ranks'] > 1 else ''}: **{common.fmt_spread(r['ratio'], 2)}**" for r in rows)
    every = all(r["ratio"]["min"] >= TARGET for r in rows)
    met = all(r["ratio"]["median"] >= TARGET for r in rows)
    return [(f"streaming ≥ {TARGET}× cheaper for the solver than writing in situ (canal, per frame, slowest rank)",
             res, "met in every run" if every else ("met (median)" if met else "not met"))]
