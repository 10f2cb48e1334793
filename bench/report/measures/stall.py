"""Server gone or stalled: what a frame costs the solver (the wall time of its begin_frame, put_field and
end_frame) with a healthy server, with none listening, with one killed (SIGKILL) or stalled (SIGSTOP) a
quarter into the run, in queue policy drop and block, the frames lost, and how long close takes
(bench/server_gone_driver.cpp: a serial solver putting one 64^3 float field, 1 MiB, every period)."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import time

import common

TITLE = "Server gone or stalled: the solver's cost per frame, frames lost, close"
REPEATS = (1, 2)
# Timed figures of two runs agree within this factor: when a stall catches the frames decides how many
# are lost.
BETWEEN_RUNS = 3
VARIES = {"dropped"}  # frames lost while the server stalls depend on when the stall catches the frames
SCENARIOS = ("healthy", "none", "killed", "stalled")
POLICIES = ("drop", "block")
BLOCK_TIMEOUT_S = 0.05


def _port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _prm(path, policy, close_timeout):
    path.write_text(
        "lbm { domain <64,64,64>; }\npovray {\n"
        f"  queue {policy}; queue_mb 16; block_timeout {BLOCK_TIMEOUT_S}; close_timeout {close_timeout};\n"
        "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; "
        "range 0.9..1.2; precision 1; }\n}\n")


def _one(ctx, work, policy, scenario, frames, period_ms):
    ep = f"tcp://127.0.0.1:{_port()}"
    server = None
    log = open(work / f"server-{policy}-{scenario}.log", "w")
    try:
        if scenario != "none":
            server = subprocess.Popen([str(ctx.bin / "povstream"), "serve", "--listen", ep, "--out",
                                       str(work / f"out-{policy}-{scenario}")], stdout=log, stderr=subprocess.STDOUT)
            time.sleep(0.5)
            if server.poll() is not None:
                raise common.MeasureError(f"povstream serve exited {server.returncode}: "
                                          f"{(work / f'server-{policy}-{scenario}.log').read_text()[-2000:]}")
        fault_at = frames // 4
        drv = subprocess.Popen([str(ctx.bin / "server_gone_driver"), str(work / f"{policy}.prm"), ep, str(frames),
                                str(period_ms)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines = []
        for line in drv.stdout:
            lines.append(line)
            if scenario in ("killed", "stalled") and server and server.returncode is None and \
                    line.startswith("frame") and int(line.split()[1]) + 1 == fault_at:
                os.kill(server.pid, signal.SIGKILL if scenario == "killed" else signal.SIGSTOP)
        err = drv.stderr.read()
        if drv.wait() != 0:
            raise common.MeasureError(f"server_gone_driver ({policy}, {scenario}) exited {drv.returncode}: {err[-2000:]}")
    finally:
        if server and server.poll() is None:
            os.kill(server.pid, signal.SIGCONT)
            server.terminate()
            try:
                server.wait(10)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        log.close()
    start = 0 if scenario in ("healthy", "none") else fault_at
    ms, dropped, close = [], 0, None
    for line in lines:
        w = line.split()
        if w[0] == "frame" and int(w[1]) >= start:
            ms.append(float(w[2]))
            dropped += int(w[3])
        elif w[0] == "close":
            close = float(w[1])
    if close is None or not ms:
        raise common.MeasureError(f"server_gone_driver ({policy}, {scenario}) printed no frames or no close")
    if scenario == "healthy" and dropped:
        raise common.MeasureError(f"healthy server, policy {policy}: {dropped} frames dropped")
    return {"mean_ms": sum(ms) / len(ms), "p99_ms": common.percentile(ms, 99), "max_ms": max(ms),
            "dropped": dropped, "frames": len(ms), "close_s": close}


def run(ctx):
    frames, period_ms, close_timeout = (60, 20, 2) if ctx.quick else (300, 20, 5)
    work = ctx.mkdtemp("stall")
    for p in POLICIES:
        _prm(work / f"{p}.prm", p, close_timeout)
    results = {}
    ctx.note(f"{frames} frames every {period_ms} ms per scenario, close_timeout {close_timeout} s")
    for (policy, scenario), _ in common.interleaved([(p, s) for p in POLICIES for s in SCENARIOS], ctx.repeats):
        results.setdefault(f"{policy}/{scenario}", []).append(_one(ctx, work, policy, scenario, frames, period_ms))
    cases = {}
    for key, runs in results.items():
        cases[key] = {k: common.spread([r[k] for r in runs]) for k in ("mean_ms", "p99_ms", "max_ms", "close_s")}
        cases[key]["dropped"] = [r["dropped"] for r in runs]
        cases[key]["frames"] = runs[0]["frames"]
    return {"frames": frames, "period_ms": period_ms, "close_timeout_s": close_timeout,
            "block_timeout_s": BLOCK_TIMEOUT_S, "cases": cases}


def plots(data, env, out):
    import numpy as np
    fig, ax = common.figure("The solver's cost per frame with the server healthy, gone or stalled", "scenario",
                            "adaptor calls per frame (ms)", logy=True)
    x = np.arange(len(SCENARIOS))
    for i, policy in enumerate(POLICIES):
        ss = [data["cases"][f"{policy}/{s}"] for s in SCENARIOS]
        med = [s["mean_ms"]["median"] for s in ss]
        ax.bar(x + (i - 0.5) * 0.38, med, 0.36, label=f"queue {policy}: mean", color=f"C{i}")
        ax.scatter(x + (i - 0.5) * 0.38, [s["p99_ms"]["median"] for s in ss], marker="_", s=300, color="k",
                   label="99th percentile" if i == 0 else None, zorder=3)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{s}" for s in SCENARIOS])
    ax.legend(fontsize=8)
    n = data["cases"]["drop/healthy"]["mean_ms"]["n"]
    return [(common.save(fig, env, out, "stall_cost.png",
                         f"bars: median over {n} runs of each run's mean; marks: 99th percentile of frames"),
             "What a frame costs the solver with the server healthy, not there, killed or stalled, per queue policy")]


def blocks(data):
    rows = []
    for policy in POLICIES:
        for s in SCENARIOS:
            c = data["cases"][f"{policy}/{s}"]
            lost = "..".join(str(v) for v in sorted({min(c["dropped"]), max(c["dropped"])}))
            rows.append([s, policy, common.fmt_spread(c["mean_ms"]), common.fmt_spread(c["p99_ms"]),
                         common.fmt_spread(c["max_ms"]), f"{lost} of {c['frames']}", common.fmt_spread(c["close_s"])])
    c = data["cases"]
    faults = [c[f"drop/{s}"]["mean_ms"]["median"] for s in ("none", "killed", "stalled")]
    readme = (f"{common.sig(min(faults))}..{common.sig(max(faults))} ms on average in queue policy `drop` "
              f"({common.fmt_spread(c['drop/healthy']['mean_ms'])} ms with a healthy server; policy `block` waits "
              f"at most `block_timeout` for room)")
    return {"table": common.md_table(["scenario", "policy", "mean ms", "99th pct ms", "max ms", "frames dropped",
                                      "close s"], rows),
            "readme": readme}


def section(data):
    c = data["cases"]
    drop_faults = [c[f"drop/{s}"]["mean_ms"]["median"] for s in ("none", "killed", "stalled")]
    block_faults = [c[f"block/{s}"]["mean_ms"]["median"] for s in ("none", "killed", "stalled")]
    return "\n".join([
        f"A serial solver puts one 64³ float field (1 MiB, a whole-domain DensField, `queue_mb 16`) every "
        f"{data['period_ms']} ms, {data['frames']} frames; the server is killed or stopped at a quarter of them, "
        "and the figures are over the frames after that (all frames for healthy and none).", "",
        f"Policy drop: with the server gone or stalled a frame costs {common.sig(min(drop_faults))}.."
        f"{common.sig(max(drop_faults))} ms (mean) against {common.fmt_spread(c['drop/healthy']['mean_ms'])} ms "
        "healthy: once the queue is full a frame is dropped at its first payload and copies nothing. "
        f"Policy block: a frame that finds the queue full waits at most `block_timeout` "
        f"({data['block_timeout_s'] * 1000:g} ms here), so without a reader every frame costs about that "
        f"({common.sig(min(block_faults))}..{common.sig(max(block_faults))} ms). Close takes "
        f"{common.fmt_spread(c['drop/none']['close_s'])} s without a server that ever answered, "
        f"{common.fmt_spread(c['drop/healthy']['close_s'])} s with a healthy one, and `close_timeout` "
        f"({data['close_timeout_s']} s here) after one that answered and then vanished "
        f"(killed: {common.fmt_spread(c['drop/killed']['close_s'])} s), since a restarted server would still get "
        "the run's end.",
    ])
