"""The soak (`make soak`, bench/soak/soak.sh): the server's and a rank's resident set over a long run,
frames delivered and dropped.

soak.sh runs RANKS MPI ranks of soak_driver (a float32 DensField block, a CellField flag field whose mask
changes every frame, and a rigid object per rank and step, as fast as the machine allows) through one
`povstream serve --render none`; rss_sampler.py reads the server's VmRSS every 0.1 s, and this measure
reads rank 0's the same way. check.py then checks every count against every other, every written frame's
files (POV-Ray parses and renders each one) and the server's RSS against its bound; the measure is valid
only if soak.sh says PASS for every variant (the slow variants must drop frames: that is what they test).
Variants: *steady* (the server as deployed, 64 MB adaptor queues) and *slow* (`--writers 1`, the server
stopped with SIGSTOP for STALL s every EVERY s, 0.25 MB adaptor queues).
"""
from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from pathlib import Path

import common

TITLE = "Soak: the server's and a rank's memory over a long run, frames delivered and dropped"
REPEATS = (1, 1)    # one soak per variant is the measurement (its RSS is a time series)
# Timed figures of two runs agree within this factor: the slow reader falls behind by as much as the
# machine lets it.
BETWEEN_RUNS = 3
# A soak's counts and memory depend on its timing (the slow variant's reader falls behind by as much as the
# machine lets it); its settings and what the adaptor produced are exact.
VARIES = {"bound_observed", "bound_static", "driver_s", "rank_rss", "rank_rss_max", "rss_drift", "rss_idle",
          "rss_max", "rss_median", "rss_min", "server_rss", "t0", "complete", "delivered", "discarded",
          "dropped", "dropped_frames", "expected_written", "loop_s", "mb", "messages", "seconds", "sent",
          "stalls", "written", "wall_s"}

# name -> environment for soak.sh (VARIANTS steady|slow and its SLOW_* knobs)
VARIANTS = {
    True: {"ranks": 4, "frames": 400,
           "runs": {"steady": {"VARIANTS": "steady"},
                    "slow": {"VARIANTS": "slow", "SLOW_EVERY": "0.5", "SLOW_STALL": "0.5"}}},
    False: {"ranks": 16, "frames": 1000,
            "runs": {"steady": {"VARIANTS": "steady"},
                     "slow": {"VARIANTS": "slow", "SLOW_EVERY": "3", "SLOW_STALL": "3"},
                     "slow, stopped 1.5 s every 3 s": {"VARIANTS": "slow", "SLOW_EVERY": "3", "SLOW_STALL": "1.5"}}},
}

NUM = r"([0-9.]+)"
CHECK = {
    "wall_s": re.compile(r"; wall ([0-9.]+) s \(mpiexec"),
    "loop_s": re.compile(r"the time loop ([0-9.]+) s"),
    "counts": re.compile(r"produced (\d+), sent (\d+), dropped (\d+) \(over (\d+) frame numbers\), delivered (\d+), "
                         r"reconnects (\d+); written (\d+) \((\d+) complete\), discarded (\d+); expected written (\d+)"),
    "server": re.compile(r"server: (\d+) messages, ([0-9.]+) MB, (\d+) rejected"),
    "rss": re.compile(r"idle ([0-9.]+) MiB; during the run min ([0-9.]+), median ([0-9.]+), max ([0-9.]+) MiB; "
                      r"last quarter's median minus the second quarter's: ([-+0-9.]+) MiB"),
    "bound": re.compile(r"-> ([0-9.]+) MiB; static .* -> ([0-9.]+) MiB"),
    "verdict": re.compile(r"^- verdict: (.*)$", re.M),
}


def _ppid(pid: int) -> int:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return 0


def _descends(pid: int, root: int) -> bool:
    for _ in range(16):
        if pid == root:
            return True
        pid = _ppid(pid)
        if pid <= 1:
            return False
    return False


def _rank0(root: int):
    """The soak_driver process of MPI rank 0 under `root` (the soak.sh we started), or None."""
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            # Only our own soak.sh's ranks: no other process's environment is read.
            if d.joinpath("comm").read_text().strip() != "soak_driver" or not _descends(int(d.name), root):
                continue
            env = d.joinpath("environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"OMPI_COMM_WORLD_RANK=0" in env:
            return int(d.name)
    return None


def sample_rank(root: int, out: list, stop: threading.Event, period=0.1):
    """(epoch s, VmRSS KiB) of rank 0 of every soak_driver run under root, until stop."""
    pid = None
    pat = re.compile(r"^VmRSS:\s+(\d+) kB", re.M)
    while not stop.is_set():
        if pid is None:
            pid = _rank0(root)
        if pid is not None:
            try:
                m = pat.search(Path(f"/proc/{pid}/status").read_text())
            except OSError:
                m = None
            if m:
                out.append((time.time(), int(m[1])))
            else:
                pid = None
        time.sleep(period)


def parse_variant(d: Path, name: str) -> dict:
    text = (d / "check.txt").read_text()
    got = {k: p.search(text) for k, p in CHECK.items()}
    missing = [k for k, m in got.items() if not m]
    if missing:
        raise common.MeasureError(f"soak {name}: check.txt lacks {', '.join(missing)}:\n{text[-2000:]}")
    if got["verdict"][1].strip() != "PASS":
        raise common.MeasureError(f"soak {name}: verdict {got['verdict'][1]}:\n{text[-2000:]}")
    c = [int(x) for x in got["counts"].groups()]
    r = {"wall_s": float(got["wall_s"][1]), "loop_s": float(got["loop_s"][1]),
         "produced": c[0], "sent": c[1], "dropped": c[2], "dropped_frames": c[3], "delivered": c[4],
         "reconnects": c[5], "written": c[6], "complete": c[7], "discarded": c[8], "expected_written": c[9],
         "messages": int(got["server"][1]), "mb": float(got["server"][2]), "rejected": int(got["server"][3]),
         "rss_idle": float(got["rss"][1]), "rss_min": float(got["rss"][2]), "rss_median": float(got["rss"][3]),
         "rss_max": float(got["rss"][4]), "rss_drift": float(got["rss"][5]),
         "bound_observed": float(got["bound"][1]), "bound_static": float(got["bound"][2])}
    if r["rejected"]:
        raise common.MeasureError(f"soak {name}: the server rejected {r['rejected']} messages")
    if r["sent"] + r["dropped"] != r["produced"] or r["written"] != r["expected_written"]:
        raise common.MeasureError(f"soak {name}: counts do not add up: {r}")
    events = []
    for line in (d / "events.tsv").read_text().splitlines():
        t, what = line.split("\t")
        events.append((float(t), what))
    t0 = next(t for t, w in events if w == "driver_start")
    t1 = next(t for t, w in events if w == "driver_end")
    r["t0"], r["driver_s"] = t0, t1 - t0
    r["stalls"] = []
    stop = None
    for t, w in events:
        if w == "stop":
            stop = t
        elif w == "cont" and stop is not None:
            r["stalls"].append([round(stop - t0, 3), round(t - t0, 3)])
            stop = None
    series = []
    for line in (d / "rss.tsv").read_text().splitlines():
        if line and not line.startswith("#"):
            t, kib = line.split("\t")
            series.append([round(float(t) - t0, 2), round(int(kib) / 1024, 1)])
    r["server_rss"] = series
    return r


def run(ctx) -> dict:
    cfg = VARIANTS[ctx.quick]
    out = {"ranks": cfg["ranks"], "frames": cfg["frames"], "variants": []}
    for name, env in cfg["runs"].items():
        soak_out = ctx.mkdtemp("soak-")
        e = dict(os.environ, RANKS=str(cfg["ranks"]), FRAMES=str(cfg["frames"]), SOAK_OUT=str(soak_out), **env)
        rank_samples, stop = [], threading.Event()
        t0 = time.perf_counter()
        p = subprocess.Popen(["bash", str(ctx.root / "bench/soak/soak.sh"), str(ctx.build)], env=e,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        th = threading.Thread(target=sample_rank, args=(p.pid, rank_samples, stop), daemon=True)
        th.start()
        log, _ = p.communicate(timeout=3600)
        stop.set()
        th.join()
        if p.returncode != 0:
            raise common.MeasureError(f"soak {name}: soak.sh exited {p.returncode}:\n{log[-3000:]}")
        r = parse_variant(soak_out / env["VARIANTS"], name)
        if env["VARIANTS"] == "steady" and r["dropped"]:
            raise common.MeasureError(f"soak {name}: the steady variant dropped {r['dropped']} rank-frames")
        r["name"] = name
        r["settings"] = {k: v for k, v in env.items() if k != "VARIANTS"}
        r["rank_rss"] = [[round(t - r["t0"], 2), round(k / 1024, 1)] for t, k in rank_samples
                         if r["t0"] - 0.5 <= t <= r["t0"] + r["driver_s"] + 0.5]
        if not r["rank_rss"]:
            raise common.MeasureError(f"soak {name}: rank 0's RSS could not be sampled")
        r["rank_rss_max"] = max(k for _, k in r["rank_rss"])
        r["seconds"] = round(time.perf_counter() - t0, 1)
        out["variants"].append(r)
        ctx.note(f"{name}: {r['sent']} sent, {r['dropped']} dropped, {r['written']} written; server RSS max "
                 f"{r['rss_max']} MiB (bound {r['bound_observed']}), rank 0 max {r['rank_rss_max']} MiB; {r['seconds']} s")
    return out


# ------------------------------------------------------------------------------------------------ output

def _label(v):
    s = v["settings"]
    return v["name"] if "SLOW_STALL" not in s else f"slow, stopped {s['SLOW_STALL']} s every {s['SLOW_EVERY']} s"


def plots(data, env, out):
    fig, ax = common.figure(f"Soak, {data['ranks']} ranks x {data['frames']} frames: resident set over time",
                            "seconds since the ranks started", "VmRSS (MiB)")
    colors = ["C0", "C1", "C2", "C3"]
    for v, c in zip(data["variants"], colors):
        ax.plot([t for t, _ in v["server_rss"]], [m for _, m in v["server_rss"]], "-", color=c, label=f"server, {_label(v)}")
        ax.plot([t for t, _ in v["rank_rss"]], [m for _, m in v["rank_rss"]], ":", color=c, label=f"rank 0, {_label(v)}")
        ax.axhline(v["bound_observed"], color=c, lw=0.8, ls="--", alpha=0.6)
        for a, b in v["stalls"]:
            ax.axvspan(a, b, color=c, alpha=0.06)
    ax.plot([], [], "k--", lw=0.8, label="the server's bound (observed lag), per variant")
    ax.legend(fontsize=7)
    return [(common.save(fig, env, out, "soak_rss.png", "one run per variant, sampled every 0.1 s; shaded: the server stopped"),
             "Soak: the server's and rank 0's resident set over time")]


def _table(data):
    rows = []
    for v in data["variants"]:
        rows.append([_label(v), f"{v['wall_s']} s ({v['loop_s']} s)", v["produced"], v["sent"], v["dropped"], v["written"],
                     v["discarded"], f"{v['rss_min']} / {v['rss_median']} / {v['rss_max']}",
                     f"{common.sig(v['bound_observed'])} / {common.sig(v['bound_static'])}", v["rank_rss_max"], "PASS"])
    return common.md_table(["run", "wall (time loop)", "produced", "sent", "dropped", "written", "discarded",
                            "server RSS MiB min / median / max", "bound MiB (observed / static)", "rank 0 RSS max MiB",
                            "verdict"], rows)


def _reliability(data):
    """RELIABILITY.md's form: counts, frames written against what every rank sent, peak RSS against bound."""
    rows = []
    for v in data["variants"]:
        how = _label(v).replace("steady", "steady server").replace("slow,", "slow server,")
        lost = "none" if not v["dropped"] else "only frames the ranks dropped (their queue was full)"
        rows.append([how, f"{v['produced']} / {v['sent']} / {v['dropped']}", f"{v['written']} ({v['expected_written']})",
                     f"{common.sig(v['rss_max'], 3)} MiB ({common.sig(v['bound_observed'], 3)} MiB)",
                     "all checks hold", lost])
    return common.md_table(["run", "rank-frames produced / sent / dropped", "frames written (every rank sent)",
                            "server RSS peak (bound)", "result", "frames lost"], rows)


def blocks(data):
    steady = data["variants"][0]
    return {"table": _table(data), "reliability": _reliability(data),
            "steady": (f"{data['ranks']} ranks × {data['frames']} frames: server RSS at most {steady['rss_max']} MiB "
                       f"(bound {common.sig(steady['bound_observed'])} MiB), {steady['dropped']} frames dropped, "
                       f"{steady['written']} of {data['frames']} frames written")}


def section(data):
    st = data["variants"][0]
    slow = data["variants"][1:]
    out = [
        f"`soak.sh` runs {data['ranks']} ranks × {data['frames']} frames of soak_driver through one server; the server's",
        "and rank 0's VmRSS are sampled every 0.1 s, and check.py checks every count and every written frame",
        "(POV-Ray parses each) and the server's RSS against its bound. One run per variant.",
        "",
        _table(data), "",
        f"Steady: {st['written']} frames written of {st['produced']} rank-frames produced, none dropped, the server's RSS "
        f"at most {st['rss_max']} MiB against a bound of {common.sig(st['bound_observed'])} MiB "
        f"({st['rss_drift']:+g} MiB between the run's second and last quarters), rank 0 at most {st['rank_rss_max']} MiB.",
    ]
    if slow:
        out.append("Slow server: the ranks dropped " + ", ".join(
            f"{v['dropped']} of {v['produced']} ({_label(v)})" for v in slow) +
            "; every frame every rank sent whole was written, and the RSS stayed within the bound "
            f"(at most {max(v['rss_max'] for v in slow)} MiB).")
    return "\n".join(out)
