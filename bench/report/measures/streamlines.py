"""The VectorField's streamlines (scene/include/povstream/scene/streamlines.hpp): speed against error, against
VTK's vtkStreamTracer.

`bench_streamlines` (bench/bench_streamlines.cpp, Google Benchmark): a 64^3 solid-body rotation about z, 256
seeds at radii 6..26, both directions, one revolution of the outermost circle per direction, one thread;
steps 1, 1/2, 1/4, 1/8. BM_Rotation is povstream's integrator, BM_RotationVtk (when bench_streamlines was
built with VTK's FiltersFlowPaths) vtkStreamTracer on the same samples and seeds, RK4 at the same fixed
step in length units. Counters: lines and points per second, points per line, the largest radius error over
every point (deterministic: the same in every repetition), and ours rounded to float (VTK's output points
are single precision). One run = one Google Benchmark repetition, the cases interleaved at random; the
ratio povstream / VTK is taken within a repetition.
"""
from __future__ import annotations

import math

import common
from measures import _gbench

TITLE = "Streamlines: the integrator's speed against its error, against VTK's vtkStreamTracer"
REPEATS = (3, 7)
QUICK_MIN_TIME = 0.2      # seconds per case and repetition (Google Benchmark's default: 0.5)
IMPLS = {"BM_Rotation": "povstream", "BM_RotationVtk": "vtk"}
COUNTERS = ("lines_per_s", "points_per_s")
EXACT = ("points_per_line", "radius_error", "radius_error_f32", "step")
# VTK's lines must be the circles ours are: the same points per line, and a radius error no larger than
# ours rounded to float (the precision it stores points in), give or take this factor.
SAME_ERROR = 2.0


def _cases(runs) -> list:
    cases = []
    for name, reps in runs.items():
        impl = IMPLS.get(name.split("/")[0])
        if impl is None:
            continue
        inv = int(name.split("inv_step:")[1].split("/")[0])
        first = reps[0]
        for r in reps[1:]:
            for k in EXACT:
                if r[k] != first[k]:
                    raise common.MeasureError(f"{name}: {k} differs between repetitions ({first[k]} against {r[k]})")
        case = {"case": f"{impl}/{inv}", "impl": impl, "inv_step": inv, **{k: first[k] for k in EXACT},
                **_gbench.spreads(reps, COUNTERS),
                "us_per_line": common.spread([1e6 / r["lines_per_s"] for r in reps]),
                "by_repetition": {str(r.get("repetition_index", i)): r["points_per_s"] for i, r in enumerate(reps)}}
        cases.append(case)
    return sorted(cases, key=lambda c: (c["impl"] != "povstream", c["inv_step"]))


def run(ctx) -> dict:
    args = [f"--benchmark_min_time={QUICK_MIN_TIME}"] if ctx.quick else []
    runs = _gbench.run(ctx, "bench_streamlines", "^BM_Rotation", ctx.repeats, args=args)
    cases = _cases(runs)
    ours = {c["inv_step"]: c for c in cases if c["impl"] == "povstream"}
    vtk = {c["inv_step"]: c for c in cases if c["impl"] == "vtk"}
    if not ours:
        raise common.MeasureError("bench_streamlines ran no BM_Rotation case")
    if not vtk:
        ctx.note("bench_streamlines was built without VTK (FiltersFlowPaths): povstream's cases only")
    ratios = []
    for inv, v in sorted(vtk.items()):
        o = ours.get(inv)
        if o is None:
            raise common.MeasureError(f"VTK at step 1/{inv} without povstream's case")
        if abs(v["points_per_line"] - o["points_per_line"]) > 1:
            raise common.MeasureError(f"step 1/{inv}: VTK's lines have {v['points_per_line']} points, ours "
                                      f"{o['points_per_line']}: not the same length")
        if v["radius_error"] > SAME_ERROR * o["radius_error_f32"]:
            raise common.MeasureError(f"step 1/{inv}: VTK's radius error {v['radius_error']} against ours "
                                      f"{o['radius_error_f32']} as float: its lines are not the circles")
        paired = [o["by_repetition"][k] / v["by_repetition"][k] for k in o["by_repetition"] if k in v["by_repetition"]]
        ratios.append({"inv_step": inv, "points_per_s": common.spread(paired)})
    for c in cases:
        del c["by_repetition"]  # in the ratios now; per-repetition figures are not results
    return {"grid": 64, "seeds": 256, "vtk": bool(vtk), "cases": cases, "ratios": ratios, "same_error": SAME_ERROR}


# ------------------------------------------------------------------------------------------------ reading

def _by(data, impl) -> dict:
    return {c["inv_step"]: c for c in data["cases"] if c["impl"] == impl}


def _order(cs: dict, inv: int, key: str = "radius_error"):
    """The observed order of convergence from step 2/inv to step 1/inv: log2 of the error's ratio."""
    coarse, fine = cs.get(inv // 2), cs.get(inv)
    if inv < 2 or coarse is None or fine is None or not (coarse[key] > 0 and fine[key] > 0):
        return None
    return math.log2(coarse[key] / fine[key])


def _ratio(data, inv):
    return next((r["points_per_s"] for r in data["ratios"] if r["inv_step"] == inv), None)


def _step(inv: int) -> str:
    return "1" if inv == 1 else f"1/{inv}"


def _fmt_order(x) -> str:
    return "—" if x is None else common.sig(x, 2)


def blocks(data) -> dict:
    ours, vtk = _by(data, "povstream"), _by(data, "vtk")
    headers = ["step (cells)", "points per line", "povstream Mpoints/s", "radius error (cells)", "order",
               "as float"]
    if vtk:
        headers += ["VTK Mpoints/s", "VTK radius error", "VTK order", "povstream / VTK (points/s)"]
    rows = []
    for inv, o in sorted(ours.items()):
        row = [_step(inv), f"{o['points_per_line']:g}", common.fmt_spread(o["points_per_s"], scale=1e-6),
               common.sig(o["radius_error"]), _fmt_order(_order(ours, inv)), common.sig(o["radius_error_f32"])]
        if vtk:
            v = vtk.get(inv)
            r = _ratio(data, inv)
            row += ([common.fmt_spread(v["points_per_s"], scale=1e-6), common.sig(v["radius_error"]),
                     _fmt_order(_order(vtk, inv)), f"**{common.fmt_spread(r, unit='×')}**"] if v else ["n/a"] * 4)
        rows.append(row)
    return {"table": common.md_table(headers, rows)}


def plots(data, env, out):
    fig, ax = common.figure("Streamlines of a rotation: radius error against time per line",
                            "time per line (µs, one thread)", "largest radius error (cells)", logx=True, logy=True)
    styles = {"povstream": ("o-", "#1f77b4", "povstream"), "vtk": ("s-", "#d62728", "vtkStreamTracer")}
    for impl, (fmt, color, label) in styles.items():
        cs = [c for _, c in sorted(_by(data, impl).items())]
        if not cs:
            continue
        xs = [c["us_per_line"]["median"] for c in cs]
        xerr = [[c["us_per_line"]["median"] - c["us_per_line"]["p10"] for c in cs],
                [c["us_per_line"]["p90"] - c["us_per_line"]["median"] for c in cs]]
        ax.errorbar(xs, [c["radius_error"] for c in cs], xerr=xerr, fmt=fmt, color=color, capsize=3, label=label)
        for c, x in zip(cs, xs):
            ax.annotate(f"h={_step(c['inv_step'])}", (x, c["radius_error"]), textcoords="offset points",
                        xytext=(5, 5), fontsize=7, color=color)
        if impl == "povstream":
            ax.plot(xs, [c["radius_error_f32"] for c in cs], "o:", color=color, alpha=0.5, mfc="none",
                    label="povstream, points rounded to float (as VTK stores them)")
    ax.legend(fontsize=8)
    n = data["cases"][0]["points_per_s"]["n"]
    return [(common.save(fig, env, out, "streamlines_error_time.png", f"bars: p10..p90 over {n} runs"),
             "The largest radius error of a rotation's streamlines against the time per line, per step h")]


def targets(data):
    if not data["vtk"]:
        return []
    parts = [f"step {_step(r['inv_step'])} **{common.fmt_spread(r['points_per_s'], unit='×')}**"
             for r in data["ratios"]]
    met = all(r["points_per_s"]["median"] >= 1 for r in data["ratios"])
    every = all(r["points_per_s"]["min"] >= 1 for r in data["ratios"])
    verdict = "met in every run" if every else ("met" if met else "not met")
    return [("streamlines: povstream ≥ vtkStreamTracer's points per second at equal step (RK4, one thread; "
             "ratio within a run)", "; ".join(parts), verdict)]


def section(data) -> str:
    ours, vtk = _by(data, "povstream"), _by(data, "vtk")
    invs = sorted(ours)
    orders = [x for x in (_order(ours, i) for i in invs) if x is not None]
    lines = [
        f"A {data['grid']}³ grid of a solid-body rotation about z (linear: trilinear interpolation is exact, so "
        f"the error is the integrator's), {data['seeds']} seeds at radii 6..26 cells, both directions, each as "
        "long as the outermost circle, one thread; the error is the largest distance of any point of any line "
        "from its seed's circle. `build/bin/bench_streamlines --benchmark_repetitions=N "
        "--benchmark_enable_random_interleaving=true`.", "",
        blocks(data)["table"], "",
    ]
    reading = "**Reading.**"
    if orders:
        lo, hi = common.sig(min(orders), 2), common.sig(max(orders), 2)
        speeds = [ours[i]["points_per_s"]["median"] * 1e-6 for i in invs]
        reading += (f" povstream's radius error falls with an observed order of {lo if lo == hi else f'{lo}..{hi}'} "
                    "per halving of the step"
                    + (" (RK4's error in a rotation's amplitude is of order 6 a step, so 5 over a fixed length; its "
                       "phase error, of order 4, moves no point off its circle)" if all(abs(x - 5) < 0.3 for x in orders)
                       else "")
                    + f", at {common.sig(min(speeds), 3)}..{common.sig(max(speeds), 3)} million points/s over the "
                      "steps (its cost is per point).")
    if vtk:
        same = all(inv in vtk and vtk[inv]["radius_error"] == ours[inv]["radius_error_f32"] for inv in invs)
        floor = [i for i in invs if i in vtk and ours[i]["radius_error"] < ours[i]["radius_error_f32"] / 10]
        rs = [r["points_per_s"]["median"] for r in data["ratios"]]
        reading += (
            f" vtkStreamTracer integrates the same unit tangent in arc length (it normalizes the velocity inside "
            f"each step) and its lines are the same circles: "
            + ("its radius error equals ours rounded to float at every step, "
               if same else f"its radius error is within {data['same_error']:g}× of ours rounded to float, ")
            + "its output points being single precision"
            + (f", which floors its error from step {_step(floor[0])} on" if floor else "")
            + f". At equal step povstream makes {common.sig(min(rs), 3)}..{common.sig(max(rs), 3)}× VTK's points "
              f"per second (medians over the steps: {'at least' if min(rs) >= 1 else 'NOT always'} VTK's speed).")
    lines.append(reading)
    return "\n".join(lines)
