"""CURVE (encryption and authentication, `serve --key`) against plaintext on the ingest path: hand-made
frames into a Server and the real adaptor to a Server, each plaintext and CURVE, in one shuffled loop
(bench_curve, tcp://127.0.0.1, one process)."""
from __future__ import annotations

import common
from measures import _gbench

TITLE = "CURVE against plaintext: ingest rate and the solver's cost per frame"
REPEATS = (1, 3)
# Timed figures of two runs agree within this factor: the plain ZeroMQ baseline at small frames is
# bimodal between runs.
BETWEEN_RUNS = 3

KEYS = ("plain_MBps", "curve_MBps", "x_curve", "ad_plain_MBps", "ad_curve_MBps", "x_ad_curve",
        "ad_plain_us_frame", "ad_curve_us_frame", "frames_per_batch", "drops", "lost")


def run(ctx):
    ctx.note("bench_curve: 4 KiB, 64 KiB, 1 MiB frames, plaintext and CURVE")
    runs = _gbench.run(ctx, "bench_curve", "Curve/bulk_bytes/", ctx.repeats)
    sizes = []
    for name, reps in runs.items():
        s = _gbench.spreads(reps, KEYS)
        if s["drops"]["max"] or s["lost"]["max"]:
            raise common.MeasureError(f"{name}: frames dropped, rejected, discarded or refused")
        s["frame_bytes"] = int(name.split("/")[2])
        s["case"] = common.fmt_bytes(s["frame_bytes"])
        sizes.append(s)
    sizes.sort(key=lambda s: s["frame_bytes"])
    return {"sizes": sizes}


def plots(data, env, out):
    fig, ax = common.figure("CURVE against plaintext: ingest rate", "bytes per frame", "MB/s of bulk",
                            logx=True, logy=True)
    xs = [s["frame_bytes"] for s in data["sizes"]]
    for i, (key, label) in enumerate((("plain_MBps", "server, plaintext"), ("curve_MBps", "server, CURVE"),
                                      ("ad_plain_MBps", "adaptor → server, plaintext"),
                                      ("ad_curve_MBps", "adaptor → server, CURVE"))):
        common.errorbar(ax, xs, [s[key] for s in data["sizes"]], label, color=f"C{i // 2}",
                        linestyle="-" if i % 2 == 0 else "--")
    ax.legend(fontsize=8)
    n = data["sizes"][0]["x_curve"]["n"]
    return [(common.save(fig, env, out, "curve_rate.png", f"bars: p10..p90 over {n} runs"),
             "Ingest MB/s with CURVE against plaintext, hand-made frames and the adaptor end to end")]


def blocks(data):
    rows = [[common.fmt_bytes(s["frame_bytes"]), int(s["frames_per_batch"]["median"]),
             common.fmt_spread(s["plain_MBps"]), common.fmt_spread(s["curve_MBps"]), common.fmt_spread(s["x_curve"]),
             common.fmt_spread(s["x_ad_curve"]), common.fmt_spread(s["ad_plain_us_frame"]),
             common.fmt_spread(s["ad_curve_us_frame"])] for s in data["sizes"]]
    return {"table": common.md_table(
        ["frame", "frames/batch", "plain MB/s", "CURVE MB/s", "CURVE / plain time", "adaptor→server CURVE / plain time",
         "solver's calls plain µs/frame", "solver's calls CURVE µs/frame"], rows)}


def section(data):
    lo = min(s["x_curve"]["median"] for s in data["sizes"])
    hi = max(s["x_curve"]["median"] for s in data["sizes"])
    big = data["sizes"][-1]
    return "\n".join([
        "Rows in a shuffled loop: hand-made povstream frames into a `Server` (write=false) in plaintext and with "
        "CURVE (the DEALER's key admitted by the server's ZAP handler), and the real adaptor to a plaintext and "
        "a CURVE server. CURVE / plain is the time of the same batch.", "",
        f"CURVE costs {common.sig(lo)}..{common.sig(hi)} × the time of plaintext through one connection "
        f"(medians, {common.fmt_bytes(data['sizes'][0]['frame_bytes'])} to {common.fmt_bytes(big['frame_bytes'])}): "
        "both ends encrypt or decrypt every byte on ZeroMQ's one I/O thread per side, so one connection is "
        f"bounded by one core's cipher rate ({common.fmt_spread(big['curve_MBps'])} MB/s at "
        f"{common.fmt_bytes(big['frame_bytes'])}). The solver's own calls per frame go from "
        f"{common.fmt_spread(big['ad_plain_us_frame'])} to {common.fmt_spread(big['ad_curve_us_frame'])} µs there: "
        "the cipher runs on another thread, and costs the solver only where it shares the cores. A run "
        "streaming hundreds of MB/s per rank should stay on loopback or a trusted network.",
    ])
