"""Frame assembly against rank count and frame bytes: R simulated ranks (1 to 64 DEALER sockets in one
process) each send their z-slab of a frame and its end of frame to a povstream::server::Server (write=false),
which gathers and assembles the frame (bench_assembly)."""
from __future__ import annotations

import common
from measures import _gbench

TITLE = "Frame assembly against rank count and frame bytes"
REPEATS = (1, 3)


def run(ctx):
    filt = "Assembly/(512|8192)KiB/(1|4|16|64)/" if ctx.quick else "Assembly/"
    ctx.note("bench_assembly: " + ("1, 4, 16, 64 ranks" if ctx.quick else "1 to 64 ranks") + ", 512 KiB and 8 MiB frames")
    runs = _gbench.run(ctx, "bench_assembly", filt, ctx.repeats)
    cases = []
    for name, reps in runs.items():
        s = _gbench.spreads(reps, ("us_per_frame", "MBps", "lost"))
        if s["lost"]["max"]:
            raise common.MeasureError(f"{name}: frames rejected or discarded")
        s["ranks"] = int(reps[0]["ranks"])
        s["frame_bytes"] = int(round(reps[0]["frame_KiB"] * 1024))
        s["frames_per_batch"] = int(reps[0]["frames_per_batch"])
        s["case"] = f"{common.fmt_bytes(s['frame_bytes'])} from {s['ranks']} ranks"
        cases.append(s)
    cases.sort(key=lambda s: (s["frame_bytes"], s["ranks"]))
    return {"cases": cases}


def _by_size(data):
    out = {}
    for s in data["cases"]:
        out.setdefault(s["frame_bytes"], []).append(s)
    return out


def plots(data, env, out):
    fig, ax = common.figure("Server: time to assemble a frame against the rank count", "ranks",
                            "time per frame (µs)", logx=True, logy=True)
    for i, (size, ss) in enumerate(sorted(_by_size(data).items())):
        common.errorbar(ax, [s["ranks"] for s in ss], [s["us_per_frame"] for s in ss],
                        f"{common.fmt_bytes(size)} per frame", color=f"C{i}")
    ax.set_xticks([1, 2, 4, 8, 16, 32, 64])
    ax.set_xticklabels(["1", "2", "4", "8", "16", "32", "64"])
    ax.legend(fontsize=8)
    n = data["cases"][0]["us_per_frame"]["n"]
    return [(common.save(fig, env, out, "assembly_ranks.png", f"bars: p10..p90 over {n} runs"),
             "The server's time per frame against the number of ranks that send it, per frame size")]


def blocks(data):
    sizes = _by_size(data)
    ranks = sorted({s["ranks"] for s in data["cases"]})
    rows = []
    for size, ss in sorted(sizes.items()):
        by = {s["ranks"]: s for s in ss}
        rows.append([common.fmt_bytes(size)] + [common.fmt_spread(by[r]["us_per_frame"]) if r in by else "–"
                                                for r in ranks])
    return {"table": common.md_table(["frame"] + [f"{r} ranks µs" for r in ranks], rows)}


def section(data):
    lines = ["Each of R DEALER sockets (one ZeroMQ I/O thread for all) is a rank: Hello, rank 0's Config, then per "
             "frame its slab of 64/R planes of float64 and its end of frame. Timed: a batch of frames until the "
             "server counted all complete; per frame = batch / frames.", ""]
    for size, ss in sorted(_by_size(data).items()):
        one, most = ss[0], ss[-1]
        ratio = most["us_per_frame"]["median"] / one["us_per_frame"]["median"]
        lines.append(f"{common.fmt_bytes(size)} frames: {common.fmt_spread(one['us_per_frame'])} µs from "
                     f"{one['ranks']} rank, {common.fmt_spread(most['us_per_frame'])} µs from {most['ranks']} "
                     f"({common.sig(ratio)} × the time, {common.sig(one['MBps']['median'])} against "
                     f"{common.sig(most['MBps']['median'])} MB/s).")
    return "\n".join(lines)
