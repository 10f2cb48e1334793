"""Running a Google Benchmark program of bench/ for a measure: its JSON output (--benchmark_out), one
value per repetition of each counter, so every figure becomes a common.spread over the repetitions."""
from __future__ import annotations

import json

import common


def run(ctx, program: str, bench_filter: str, repetitions: int, env=None, args=()) -> dict:
    """{benchmark name: [ {counter: value, ...} per repetition ]}. Repetitions of different benchmarks are
    interleaved in a random order (--benchmark_enable_random_interleaving), so machine phases hit all alike.
    A benchmark that reports an error (a dropped frame, a rejected message) fails the measure: the programs
    exit non-zero then, and an `error_occurred` entry is refused here too."""
    exe = ctx.bin / program
    if not exe.exists():
        raise common.MeasureError(f"{exe} is missing: build it (cmake --build <build> --target {program})")
    out = ctx.mkdtemp(program) / "out.json"
    cmd = [exe, f"--benchmark_filter={bench_filter}", f"--benchmark_repetitions={repetitions}",
           "--benchmark_enable_random_interleaving=true", f"--benchmark_out={out}",
           "--benchmark_out_format=json", *args]
    p = ctx.run(cmd, env=env)
    try:
        doc = json.loads(out.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise common.MeasureError(f"{program} --benchmark_filter={bench_filter} wrote no results ({e}):\n"
                                  f"{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    runs: dict = {}
    for b in doc.get("benchmarks", []):
        if b.get("error_occurred"):
            raise common.MeasureError(f"{program}: {b.get('name')}: {b.get('error_message')}")
        if b.get("run_type") == "aggregate":
            continue
        runs.setdefault(b["run_name"], []).append(b)
    if not runs:
        raise common.MeasureError(f"{program} --benchmark_filter={bench_filter}: no benchmark ran")
    return runs


def spreads(reps: list, keys) -> dict:
    """{counter: spread over the repetitions} for the given counters."""
    return {k: common.spread([r[k] for r in reps]) for k in keys}


def short(name: str) -> str:
    """'Adaptor/f64/dens_whole/iterations:500/manual_time' -> 'f64/dens_whole'."""
    parts = [p for p in name.split("/") if not p.startswith(("iterations:", "manual_time", "repeats:"))]
    return "/".join(parts[1:]) if len(parts) > 1 else name
