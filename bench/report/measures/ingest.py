"""Ingest MB/s against frame size: raw ZeroMQ DEALER/ROUTER, the same messages plus the end of frame, the
server (hand-made frames into povstream::server::Server, write=false) and the real adaptor to a server end to
end (bench_ingest, all in one process over tcp://127.0.0.1)."""
from __future__ import annotations

import common
from measures import _gbench

TITLE = "Ingest: MB/s against frame size, raw ZeroMQ, the server, adaptor to server"
REPEATS = (1, 3)
# Timed figures of two runs agree within this factor: raw ZeroMQ throughput at small frames, the
# baseline, is bimodal between runs.
BETWEEN_RUNS = 3
TARGET = 0.8  # server / raw

ROWS = (("raw_MBps", "raw ZeroMQ"), ("raw_eof_MBps", "raw + end of frame"), ("server_MBps", "server"),
        ("adaptor_MBps", "adaptor → server"))


def run(ctx):
    ctx.note("bench_ingest: 4 KiB to 1 MiB frames")
    runs = _gbench.run(ctx, "bench_ingest", "Ingest/bulk_bytes/", ctx.repeats)
    sizes = []
    for name, reps in runs.items():
        s = _gbench.spreads(reps, [k for k, _ in ROWS] + ["x_raw", "x_adaptor", "frames_per_batch", "drops", "lost"])
        if s["drops"]["max"] or s["lost"]["max"]:
            raise common.MeasureError(f"{name}: frames dropped, rejected or discarded")
        s["frame_bytes"] = int(name.split("/")[2])
        s["case"] = common.fmt_bytes(s["frame_bytes"])
        sizes.append(s)
    sizes.sort(key=lambda s: s["frame_bytes"])
    return {"sizes": sizes, "target": TARGET}


def plots(data, env, out):
    fig, ax = common.figure("Ingest rate against frame size (tcp://127.0.0.1)", "bytes per frame", "MB/s of bulk",
                            logx=True, logy=True)
    xs = [s["frame_bytes"] for s in data["sizes"]]
    for i, (key, label) in enumerate(ROWS):
        common.errorbar(ax, xs, [s[key] for s in data["sizes"]], label, color=f"C{i}")
    ax.legend(fontsize=8)
    n = data["sizes"][0]["server_MBps"]["n"]
    return [(common.save(fig, env, out, "ingest_rate.png", f"bars: p10..p90 over {n} runs"),
             "Ingest MB/s against frame size: raw ZeroMQ, the server, the adaptor to a server end to end")]


def blocks(data):
    rows = []
    for s in data["sizes"]:
        rows.append([common.fmt_bytes(s["frame_bytes"]), int(s["frames_per_batch"]["median"])]
                    + [common.fmt_spread(s[k], digits=3) for k, _ in ROWS]
                    + [common.fmt_spread(s["x_raw"]), common.fmt_spread(s["x_adaptor"])])
    table = common.md_table(["frame", "frames/batch"] + [f"{label} MB/s" for _, label in ROWS]
                            + ["server / raw", "adaptor→server / raw"], rows)
    return {"table": table, "target": _target(data)}


def _target(data):
    ratios = [s["x_raw"]["median"] for s in data["sizes"]]
    met = all(r >= data["target"] for r in ratios)
    return (f"Server / raw ZeroMQ: {common.sig(min(ratios))}..{common.sig(max(ratios))} over frames of "
            f"{common.fmt_bytes(data['sizes'][0]['frame_bytes'])} to {common.fmt_bytes(data['sizes'][-1]['frame_bytes'])} "
            f"(medians): target ≥ {data['target']} {'met' if met else 'missed'}.")


def section(data):
    first, last = data["sizes"][0], data["sizes"][-1]
    return "\n".join([
        "One batch of frames at a time (16 000 small frames, else ~128 MiB), four rows in a shuffled order: raw "
        "DEALER/ROUTER messages, the same with povstream's end-of-frame message, hand-made povstream frames "
        "into a `Server` (write=false: gathered and assembled, not written), and the real adaptor streaming "
        "a DensField box of the frame's size into a second server. Rate = bulk bytes from the first send "
        "until the receiver counted the last frame.", "",
        _target(data),
        f"The rate grows with the frame from {common.fmt_spread(first['server_MBps'])} MB/s at "
        f"{common.fmt_bytes(first['frame_bytes'])} (a per-message cost) to {common.fmt_spread(last['server_MBps'])} "
        f"MB/s at {common.fmt_bytes(last['frame_bytes'])}; the adaptor end to end reaches "
        f"{common.fmt_spread(first['x_adaptor'])} and {common.fmt_spread(last['x_adaptor'])} × raw there, "
        "bounded by its copy on the same two cores as the server, which is not the server's limit.",
    ])


def targets(data):
    res = "; ".join(f"{common.fmt_bytes(s['frame_bytes'])}: **{common.fmt_spread(s['x_raw'], 2)}**" for s in data["sizes"])
    every = all(s["x_raw"]["min"] >= data["target"] for s in data["sizes"])
    met = all(s["x_raw"]["median"] >= data["target"] for s in data["sizes"])
    return [(f"server ingest ≥ {data['target']}× raw ZeroMQ DEALER/ROUTER (frames of 4 KiB to 1 MiB)", res,
             "met in every run" if every else ("met (median)" if met else "not met"))]
