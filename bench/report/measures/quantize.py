"""The df3 quantizer (scene/include/povstream/scene/df3.hpp): speed against a memcpy of its input, and the
largest error against the bound (hi - lo) / (2 (2^(8p) - 1)), on 256^3 volumes and a 64^3 CFD-like one."""
from __future__ import annotations

import json
from collections import defaultdict

import common

TITLE = "The df3 quantizer: speed against memcpy, error against its bound"
REPEATS = (2, 5)
TARGET = 0.5  # quantizer speed / memcpy of its input


def run(ctx) -> dict:
    out = ctx.tmp / "quantize.json"
    # The generated fuel-like volume, never an optional file: a fresh clone measures the same inputs.
    ctx.run([ctx.bin / "bench_quantize", "--benchmark_filter=Quantize/", f"--benchmark_repetitions={ctx.repeats}",
             "--benchmark_enable_random_interleaving=true", f"--benchmark_out={out}", "--benchmark_out_format=json"],
            env={"POVSTREAM_FUEL64": "generated"})
    runs = defaultdict(list)
    for b in json.loads(out.read_text())["benchmarks"]:
        if b.get("run_type") == "iteration":
            case = "/".join(b["run_name"].split("/")[1:3])  # e.g. uniform_f32/p1
            runs[case].append(b)
    if not runs:
        raise common.MeasureError("bench_quantize reported no Quantize/ case")
    cases = []
    for case, bs in sorted(runs.items()):
        first = bs[0]
        if first["over_bound"] != 0:
            raise common.MeasureError(f"{case}: {first['over_bound']} values over the error bound")
        cases.append({"case": case, "values_M": first["values_M"], "bytes_per_value": first["bytes_per_value"],
                      "max_err": first["max_err"], "bound": first["bound"], "clamped_pct": first["clamped_pct"],
                      "gvalues_s": common.spread([b["q_Gvps"] for b in bs]),
                      "memcpy_gbs": common.spread([b["memcpy_GBps"] for b in bs]),
                      "x_memcpy": common.spread([b["x_memcpy"] for b in bs])})
    return {"cases": cases, "target": TARGET, "cli": _cli(ctx)}


def _cli(ctx) -> list:
    """`povstream df3` as a user runs it, a raw float32 file in and a df3 out, against `povstream --help`
    (process start-up and command-line parsing): what the command costs beyond starting a program."""
    import numpy as np
    rng = np.random.default_rng(7)
    cases = {}
    for n in (64, 256):
        raw = ctx.tmp / f"u{n}.raw"
        (rng.random(n ** 3, dtype=np.float32) * 4 - 1).astype("<f4").tofile(raw)
        for p in (1, 4):
            cases[f"df3 {n}³ p{p}"] = [ctx.bin / "povstream", "df3", "--in", raw, "--dims", f"{n},{n},{n}", "--type",
                                      "f32", "--range=-1..3", "--precision", p, "--out", ctx.tmp / f"u{n}p{p}.df3"]
    cases["povstream --help"] = [ctx.bin / "povstream", "--help"]
    times = {k: [] for k in cases}
    for name, _ in common.interleaved(list(cases), 3 * ctx.repeats, seed=3):
        t, _ = ctx.time(cases[name])
        times[name].append(t)
    return [{"command": k, "seconds": common.spread(v)} for k, v in times.items()]


def _input(case: str) -> str:
    return case.split("/")[0]


def plots(data, env, out):
    fig, ax = common.figure("df3 quantizer: speed against memcpy of its input", "bytes per value written (p)",
                            "quantizer speed / memcpy speed")
    by = defaultdict(list)
    for c in data["cases"]:
        by[_input(c["case"])].append(c)
    for name, cs in sorted(by.items()):
        common.errorbar(ax, [int(c["case"].split("/p")[1]) for c in cs], [c["x_memcpy"] for c in cs], name)
    ax.axhline(data["target"], color="grey", ls="--", lw=1, label=f"target {data['target']}")
    ax.set_xticks([1, 2, 4])
    ax.legend(fontsize=8)
    n = data["cases"][0]["x_memcpy"]["n"]
    return [(common.save(fig, env, out, "quantize_speed.png", f"bars: p10..p90 over {n} runs"),
             "The quantizer's speed against a memcpy of its input, per input and precision")]


def blocks(data):
    rows = []
    for c in data["cases"]:
        rows.append([c["case"], common.sig(c["values_M"], 3), common.fmt_spread(c["gvalues_s"]),
                     common.fmt_spread(c["memcpy_gbs"]), common.sig(c["max_err"]), common.sig(c["bound"]),
                     common.sig(c["max_err"] / c["bound"] if c["bound"] else 0, 4), common.sig(c["clamped_pct"], 2),
                     f"**{common.fmt_spread(c['x_memcpy'])}**"])
    table = common.md_table(["case", "values (M)", "Gvalues/s", "memcpy GB/s", "max error", "bound",
                             "error / bound", "clamped %", "quantizer / memcpy"], rows)
    worst = min(data["cases"], key=lambda c: c["x_memcpy"]["median"])
    met = sum(c["x_memcpy"]["median"] >= data["target"] for c in data["cases"])
    summary = (f"{met} of {len(data['cases'])} cases at or above {data['target']}× memcpy (median); slowest "
               f"{worst['case']} at {common.fmt_spread(worst['x_memcpy'])}")
    cli = common.md_table(["command", "time per run"],
                          [[f"`{c['command']}`", common.fmt_spread(c["seconds"], scale=1000, unit=" ms")] for c in data["cli"]])
    return {"table": table, "target": summary, "cli": cli}


def targets(data):
    worst = min(data["cases"], key=lambda c: c["x_memcpy"]["median"])
    met = all(c["x_memcpy"]["median"] >= data["target"] for c in data["cases"])
    return [(f"quantization ≥ {data['target']}× memcpy of its input", f"slowest of {len(data['cases'])} cases: "
             f"{worst['case']} **{common.fmt_spread(worst['x_memcpy'])}**", "met" if met else "not met")]


def section(data):
    cs = data["cases"]
    big = [c for c in cs if c["values_M"] > 1]
    small = [c for c in cs if c["values_M"] <= 1]
    ratio = lambda sel: f"{common.sig(min(c['x_memcpy']['median'] for c in sel))}-{common.sig(max(c['x_memcpy']['median'] for c in sel))}"
    tight = all(abs(c["max_err"] / c["bound"] - 1) < 1e-3 for c in big if c["bound"])
    lines = [
        "Inputs: 256³ values uniform over [−1, 3] with 1 % outliers (clamped, counted), a smooth 256³ product of "
        "sines, and a generated 64³ volume of integers 0..255 like a CFD fuel field. The quantizer and a memcpy "
        "of the input run in the same loop; the error is the largest |decode(code) − v| over the values inside "
        "the range.", "",
        blocks(data)["table"], "",
        "`povstream df3` on a raw float32 file of uniform values, against starting the program:", "",
        blocks(data)["cli"], "",
        f"**Reading.** On the 256³ volumes the quantizer runs at {ratio(big)}× a memcpy of its input (it reads "
        f"once and writes p bytes per value); on the cache-resident 64³ volume at {ratio(small)}×. "
        + ("The largest error equals the bound on every 256³ input, so the bound is tight; "
           if tight else "The largest error stays within the bound; ")
        + "integers over their own range quantize exactly (error 0).",
    ]
    return "\n".join(lines)
