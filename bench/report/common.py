"""What every measure of the report shares: the run context, spreads, tables and plot footers.

A measure module (measures/<name>.py) defines
    TITLE                   one line, the REPORT.md section's heading
    run(ctx) -> dict        measures; returns JSON-serialisable data (written to docs/report/<name>.json)
    plots(data, env, out) -> [(png_name, caption)]   draws into out/ with figure()/save() below
    blocks(data) -> {key: markdown}   the doc blocks <!-- report:<name>.<key> --> ... <!-- /report:<name>.<key> -->
    section(data) -> markdown         the REPORT.md section body after the plots: a short reading
    targets(data) -> [(target, result, verdict)]   optional: rows of BENCHMARKS.md's targets table
and is registered in measures/__init__.py. Everything a block or a section says is computed from `data`,
so the docs change only when the committed results do.
"""
from __future__ import annotations

import json
import math
import os
import platform
import random
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


class MeasureError(RuntimeError):
    """A measurement could not be taken (a program failed, an output is invalid)."""


@dataclass
class Ctx:
    """The run context handed to a measure's run()."""
    root: Path
    build: Path
    quick: bool
    repeats: int
    tmp: Path
    env: dict = field(default_factory=lambda: dict(os.environ))
    log: object = sys.stderr

    @property
    def bin(self) -> Path:
        return self.build / "bin"

    def note(self, msg: str) -> None:
        print(f"  {msg}", file=self.log, flush=True)

    def run(self, cmd, *, cwd=None, env=None, timeout=3600, input=None, check=True) -> subprocess.CompletedProcess:
        """Runs cmd (a list, or a string for bash); raises MeasureError with its output when it fails."""
        e = dict(self.env)
        if env:
            e.update({k: str(v) for k, v in env.items()})
        shell = isinstance(cmd, str)
        args = ["bash", "-c", cmd] if shell else [str(c) for c in cmd]
        p = subprocess.run(args, cwd=cwd, env=e, timeout=timeout, input=input, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if check and p.returncode != 0:
            shown = cmd if shell else " ".join(shlex.quote(a) for a in args)
            raise MeasureError(f"`{shown}` exited {p.returncode}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
        return p

    def time(self, cmd, **kw) -> tuple[float, subprocess.CompletedProcess]:
        """Wall seconds of one run of cmd, and its result."""
        t0 = time.perf_counter()
        p = self.run(cmd, **kw)
        return time.perf_counter() - t0, p

    def mkdtemp(self, prefix: str) -> Path:
        return Path(tempfile.mkdtemp(prefix=prefix, dir=self.tmp))


# ---------------------------------------------------------------------------------------------- statistics

def percentile(values, q: float) -> float:
    """Linear-interpolated percentile q in [0, 100] of values (numpy's default method)."""
    v = sorted(values)
    if not v:
        raise ValueError("percentile of nothing")
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def spread(values) -> dict:
    """The summary every timed figure carries: median, min, max, p10, p90 and the number of runs."""
    v = [float(x) for x in values]
    return {"median": statistics.median(v), "min": min(v), "max": max(v),
            "p10": percentile(v, 10), "p90": percentile(v, 90), "n": len(v)}


def interleaved(cases, repeats: int, seed: int = 1):
    """Yields (case, repetition) for every case `repeats` times in a shuffled order, so slow phases of the
    machine hit all cases alike and none always runs first."""
    order = [(c, r) for r in range(repeats) for c in cases]
    random.Random(seed).shuffle(order)
    yield from order


# ------------------------------------------------------------------------------------------------ formats

def sig(x, digits: int = 3) -> str:
    """x to `digits` significant digits, without an exponent for everyday magnitudes."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if x == 0:
        return "0"
    mag = math.floor(math.log10(abs(x)))
    if mag >= 6 or mag < -4:
        return f"{x:.{digits - 1}e}"
    decimals = max(0, digits - 1 - mag)
    return f"{x:.{decimals}f}"


def fmt_spread(s: dict, digits: int = 3, scale: float = 1.0, unit: str = "") -> str:
    """'1.36 (1.21..1.50)': the median and min..max of a spread()."""
    m, lo, hi = (s[k] * scale for k in ("median", "min", "max"))
    if s.get("n", 2) < 2 or sig(lo, digits) == sig(hi, digits):
        return f"{sig(m, digits)}{unit}"
    return f"{sig(m, digits)}{unit} ({sig(lo, digits)}..{sig(hi, digits)})"


def fmt_bytes(n: float) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if abs(n) >= size:
            return f"{sig(n / size)} {unit}"
    return f"{int(n)} B"


def md_table(headers, rows) -> str:
    """A GitHub-markdown table."""
    out = ["| " + " | ".join(str(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


# ------------------------------------------------------------------------------------------------ machine

def machine() -> dict:
    """The facts a reader needs to compare a figure with their own machine."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem_gib = 0
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem_gib = round(int(line.split()[1]) / (1 << 20))
    except OSError:
        pass
    try:
        cxx = "GCC " + subprocess.run(["c++", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    except OSError:
        cxx = "unknown compiler"
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gib": mem_gib, "kernel": platform.release(),
            "system": _os_release(), "compiler": cxx}


def _os_release() -> str:
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                return line.split("=", 1)[1].strip('"')
    except OSError:
        pass
    return platform.system()


def machine_line(m: dict) -> str:
    return f"{m['cpu']}, {m['cores']} cores, {m['memory_gib']} GiB, {m['system']}"


# ---------------------------------------------------------------------------------------------------- plots

def figure(title: str, xlabel: str, ylabel: str, logx=False, logy=False):
    """A figure and its axes in the report's style."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    return fig, ax


def save(fig, env: dict, out: Path, name: str, spread_note: str) -> str:
    """Writes the figure with its footer (machine, command, spread over runs) and returns its file name."""
    import matplotlib.pyplot as plt
    foot = (f"{machine_line(env['machine'])}\n{env['command']}"
            f"{' (QUICK)' if env.get('quick') else ''} · {spread_note}")
    fig.text(0.01, 0.005, foot, fontsize=6.5, color="#555555", va="bottom", ha="left")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, metadata={"Software": None})
    plt.close(fig)
    os.replace(tmp, path)
    return name


def errorbar(ax, xs, spreads, label, **kw):
    """Medians with p10..p90 bars."""
    med = [s["median"] for s in spreads]
    lo = [s["median"] - s["p10"] for s in spreads]
    hi = [s["p90"] - s["median"] for s in spreads]
    return ax.errorbar(xs, med, yerr=[lo, hi], label=label, marker="o", capsize=3, **kw)


def write_json_atomic(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


class Skip(Exception):
    """A measure cannot run here (an optional input is missing); its committed results stay."""
