"""The adaptor's time per frame against the bytes shipped, with a memcpy line: frames back to back
(bench_adaptor, scalar DensFields from one plane to the whole 64^3 block) and inside lbm-mini's time loop
(bench_solver_frame: every frame after a real LBM step, the case a run is in)."""
from __future__ import annotations

import common
from measures import _gbench

TITLE = "The adaptor: time per frame against the bytes shipped"
REPEATS = (2, 4)

# bench_adaptor: scalar frames of 1, 4, 16 and 64 planes of a 64^3 block, float64 and float32.
BACK_TO_BACK = "Adaptor/f(64|32)/dens_(slice|slab4|slab16|whole)/"
# bench_solver_frame: the whole block's density (the target's case), and the velocity norm's whole block
# and slice (full runs only).
LOOP_QUICK = "SolverFrame/f64/dens_whole"
LOOP_FULL = "SolverFrame/f64/(dens_whole|vel_whole|vel_slice)"
# The target: adaptor / (memcpy of the shipped bytes + their write-back), f64 whole block in the loop. Like
# with like: the adaptor's streaming stores have every byte in memory by the frame's end, as another CPU's
# send needs them; a plain memcpy leaves its dirty lines in this CPU's cache for the next step to write back.
LOOP_TARGET = 1.3
# Differences of two medians within the LBM step's jitter (what an operation adds to the next step, the
# frame less its extraction) and the ratio built on them: shown with their spread, not compared between runs.
UNCOMPARED = {"after_frame_us", "after_memcpy_us", "x_solver", "fixed_us"}

B2B_KEYS = ("shipped_KiB", "adaptor_us", "memcpy_us", "own_copy_us", "x_memcpy", "drops")
LOOP_KEYS = ("shipped_KiB", "read_KiB", "adaptor_us", "memcpy_us", "memcpy_read_us", "extract_us", "x_memcpy",
             "x_memcpy_read", "step_ms", "step_share", "drops",
             # medians over the frames of a run: a frame descheduled by other work moves a mean, not these
             "adaptor_med_us", "memcpy_med_us", "extract_med_us", "x_memcpy_med",
             # the memcpy with its write-back (clwb) inside the timed window, as the streaming stores have it
             "written_med_us", "x_written_med",
             # the cost to the solver: each operation plus what it adds to the next step
             "after_frame_us", "after_memcpy_us", "x_solver")


def _collect(runs, keys):
    out = {}
    for name, reps in runs.items():
        s = _gbench.spreads(reps, keys)
        # Extraction alone against the memcpy, per repetition (both from the same loop).
        if "own_copy_us" in keys:
            s["x_extract_memcpy"] = common.spread([r["own_copy_us"] / r["memcpy_us"] for r in reps])
        else:
            s["x_extract_memcpy"] = common.spread([r["extract_med_us"] / r["memcpy_med_us"] for r in reps])
            # What the frame adds to its extraction (headers, pool, hand-over), per run.
            s["fixed_us"] = common.spread([r["adaptor_med_us"] - r["extract_med_us"] for r in reps])
        s["shipped_bytes"] = int(round(reps[0]["shipped_KiB"] * 1024))
        out[_gbench.short(name)] = s
    return out


def run(ctx):
    frames = 150 if ctx.quick else 500
    ctx.note(f"bench_adaptor: scalar frames back to back, {frames} frames per case")
    b2b = _gbench.run(ctx, "bench_adaptor", BACK_TO_BACK, ctx.repeats, env={"BENCH_FRAMES": frames})
    ctx.note("bench_solver_frame: frames inside lbm-mini's time loop")
    loop = _gbench.run(ctx, "bench_solver_frame", LOOP_QUICK if ctx.quick else LOOP_FULL, ctx.repeats,
                       env={"BENCH_FRAMES": 60 if ctx.quick else 200})
    data = {"back_to_back": _collect(b2b, B2B_KEYS), "loop": _collect(loop, LOOP_KEYS), "target": LOOP_TARGET}
    for part in ("back_to_back", "loop"):
        for case, s in data[part].items():
            if s["drops"]["max"] != 0:
                raise common.MeasureError(f"{part} {case}: frames dropped")
    return data


def _points(ax, xs, spreads, label, **kw):
    """Medians with p10..p90 bars, unjoined (common.errorbar joins its points)."""
    med = [s["median"] for s in spreads]
    ax.errorbar(xs, med, yerr=[[m - s["p10"] for m, s in zip(med, spreads)],
                               [s["p90"] - m for m, s in zip(med, spreads)]], label=label, capsize=3,
                linestyle="none", **kw)


def _series(data, prefix):
    rows = sorted(((s["shipped_bytes"], s) for c, s in data["back_to_back"].items() if c.startswith(prefix)),
                  key=lambda r: r[0])
    return [r[0] for r in rows], [r[1] for r in rows]


def plots(data, env, out):
    fig, ax = common.figure("Adaptor time per frame against bytes shipped", "bytes shipped per frame",
                            "time per frame (µs)", logx=True, logy=True)
    for prefix, colour in (("f64/", "C0"), ("f32/", "C1")):
        xs, ss = _series(data, prefix)
        if not xs:
            continue
        common.errorbar(ax, xs, [s["adaptor_us"] for s in ss], f"adaptor, {prefix[:-1]} frames back to back",
                        color=colour)
        common.errorbar(ax, xs, [s["memcpy_us"] for s in ss], f"memcpy of the same bytes ({prefix[:-1]})",
                        color=colour, linestyle="--", alpha=0.6)
    loop = data["loop"]
    for kind, marker, colour in (("dens", "s", "C3"), ("vel", "^", "C4")):
        ss = [s for c, s in loop.items() if c.split("/")[-1].startswith(kind)]
        if not ss:
            continue
        what = "density" if kind == "dens" else "velocity norm"
        xs = [s["shipped_bytes"] for s in ss]
        _points(ax, xs, [s["adaptor_med_us"] for s in ss], f"adaptor in lbm-mini's loop, f64 {what} (median frame)",
                color=colour, marker=marker)
        _points(ax, xs, [s["memcpy_med_us"] for s in ss], f"memcpy in the loop, {what} (median)",
                color=colour, marker="x", alpha=0.6)
    ax.legend(fontsize=7, loc="lower right")
    n = next(iter(data["back_to_back"].values()))["adaptor_us"]["n"]
    pics = [(common.save(fig, env, out, "adaptor_time.png", f"bars: p10..p90 over {n} runs"),
             "The adaptor's time per frame against the bytes shipped, with a memcpy of the same bytes")]

    fig, ax = common.figure("Adaptor time / memcpy of the shipped bytes", "bytes shipped per frame",
                            "adaptor / memcpy", logx=True)
    for prefix, colour in (("f64/", "C0"), ("f32/", "C1")):
        xs, ss = _series(data, prefix)
        if xs:
            common.errorbar(ax, xs, [s["x_memcpy"] for s in ss], f"{prefix[:-1]} back to back", color=colour)
    for kind, marker, colour in (("dens", "s", "C3"), ("vel", "^", "C4")):
        ss = [s for c, s in loop.items() if c.split("/")[-1].startswith(kind)]
        if ss:
            _points(ax, [s["shipped_bytes"] for s in ss], [s["x_memcpy_med"] for s in ss],
                    f"lbm-mini's loop, f64 {'density' if kind == 'dens' else 'velocity norm'} (medians)",
                    color=colour, marker=marker)
            _points(ax, [s["shipped_bytes"] for s in ss], [s["x_written_med"] for s in ss],
                    f"the same over memcpy + write-back ({'density' if kind == 'dens' else 'velocity norm'})",
                    color=colour, marker="o", mfc="none")
    ax.axhline(data["target"], color="k", linestyle=":",
               label=f"target in the loop over memcpy + write-back: {data['target']}")
    ax.set_yscale("log")
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter
    ax.yaxis.set_major_locator(FixedLocator([0.8, 1, data["target"], 1.5, 2, 3, 4, 6, 8, 12]))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.legend(fontsize=8)
    pics.append((common.save(fig, env, out, "adaptor_ratio.png", f"bars: p10..p90 over {n} runs"),
                 "The adaptor's time over a memcpy of the bytes it ships"))
    return pics


def _row(case, s):
    return [case, common.fmt_bytes(s["shipped_bytes"]), common.fmt_spread(s["adaptor_us"]),
            common.fmt_spread(s["memcpy_us"]), common.fmt_spread(s["x_extract_memcpy"]),
            common.fmt_spread(s["x_memcpy"])]


def blocks(data):
    head = ["case", "shipped", "adaptor µs", "memcpy µs", "extraction alone / memcpy", "adaptor / memcpy"]
    b2b = sorted(data["back_to_back"].items(), key=lambda kv: (kv[0][:3], kv[1]["shipped_bytes"]))
    out = {"back_to_back": common.md_table(head, [_row(c, s) for c, s in b2b])}
    loop = data["loop"]
    rows = []
    for case, s in loop.items():
        rows.append([case, common.fmt_bytes(s["shipped_bytes"]), common.fmt_spread(s["adaptor_med_us"]),
                     common.fmt_spread(s["memcpy_med_us"]), common.fmt_spread(s["x_extract_memcpy"]),
                     common.fmt_spread(s["x_memcpy_med"]), common.fmt_spread(s["x_memcpy"]),
                     common.fmt_spread(s["x_memcpy_read"]), common.fmt_spread(s["x_written_med"]),
                     common.fmt_spread(s["step_share"])])
    out["loop"] = common.md_table(
        ["case", "shipped", "adaptor µs (median frame)", "memcpy µs (median)", "extraction alone / memcpy",
         "adaptor / memcpy (medians)", "adaptor / memcpy (means)", "adaptor / memcpy of read bytes (means)",
         "adaptor / (memcpy + write-back) (medians)", "frame / step %"], rows)
    out["target"] = _target_sentence(data)
    out["readme"] = _readme(data)
    return out


def _readme(data):
    """README's sentence: what a frame costs the solver in a time loop, and a small one back to back."""
    s = data["loop"].get("f64/dens_whole")
    small = data["back_to_back"].get("f64/dens_slice")
    if not s:
        return "The adaptor's cost per frame was not measured in lbm-mini's loop."
    text = (f"A frame of a 64³ block's density ({common.fmt_bytes(s['shipped_bytes'])} of float64) costs the solver "
            f"{common.fmt_spread(s['adaptor_med_us'])} µs in lbm-mini's time loop, "
            f"{common.fmt_spread(s['x_written_med'])}× a memcpy of its bytes written back to memory "
            f"({common.fmt_spread(s['x_memcpy_med'])}× a memcpy that leaves its write-back to the next step) and "
            f"{common.fmt_spread(s['step_share'], 2)} % of a time step (medians over frames, min..max over runs)")
    if small:
        text += f"; a one-plane frame ({common.fmt_bytes(small['shipped_bytes'])}) {common.fmt_spread(small['adaptor_us'])} µs back to back"
    return text + "."


def _target_sentence(data):
    s = data["loop"].get("f64/dens_whole")
    if not s:
        return "The f64 whole block in lbm-mini's loop was not measured."
    r = s["x_written_med"]
    met = r["median"] <= data["target"]
    return (f"In lbm-mini's loop the f64 whole-block frame ({common.fmt_bytes(s['shipped_bytes'])}) costs "
            f"{common.fmt_spread(r)} × a memcpy of its bytes with the copy's lines written back to memory (clwb) "
            f"inside the timed window, as the adaptor's streaming stores have them by the frame's end (the median "
            f"frame over the median copy of a run; median and min..max over {r['n']} runs): target ≤ "
            f"{data['target']} {'met' if met else 'missed'}. Over a plain memcpy, which leaves its write-backs to "
            f"the next step, it is {common.fmt_spread(s['x_memcpy_med'])} × (means: "
            f"{common.fmt_spread(s['x_memcpy'])})."
            + (f" Counted as what each costs the solver, the operation plus what it adds to the step after it "
               f"(the median over iterations of the step after it less the step after no operation: "
               f"{common.fmt_spread(s['after_frame_us'])} µs after a frame, {common.fmt_spread(s['after_memcpy_us'])} µs "
               f"after a memcpy, both within the step's own jitter), the frame costs "
               f"{common.fmt_spread(s['x_solver'])} × the memcpy."
               if "x_solver" in s else ""))


def section(data):
    b2b = data["back_to_back"]
    lines = ["`bench_adaptor` times `begin_frame` + `put_field` + `end_frame` of the real adaptor (a 64³ block, "
             "one ghost layer, streaming to a ROUTER in a child process) for scalar DensFields of 1 to 64 planes, "
             "frames back to back, against a memcpy of the same bytes in the same shuffled loop. "
             "`bench_solver_frame` does the same after a real LBM step of lbm-mini before every operation, "
             "as in a run.", ""]
    def both(case, key, unit=""):
        return ", ".join(f"{t} {common.fmt_spread(b2b[f'{t}/{case}'][key])}{unit}" for t in ("f64", "f32")
                         if f"{t}/{case}" in b2b)
    if "f64/dens_whole" in b2b and "f64/dens_slice" in b2b:
        lines.append(f"Back to back the whole block costs {both('dens_whole', 'x_memcpy')} × a memcpy; a one-plane "
                     f"frame {both('dens_slice', 'adaptor_us', ' µs')}, where the frame's fixed cost (headers, pool, "
                     f"hand-over) dominates a memcpy of {both('dens_slice', 'memcpy_us', ' µs')}.")
    lines.append(_target_sentence(data))
    s = data["loop"].get("f64/dens_whole")
    if s:
        frame = s["adaptor_med_us"]["median"]
        fixed = s["fixed_us"] if "fixed_us" in s else None
        rest = fixed["median"] if fixed else frame - s["extract_med_us"]["median"]
        rest_text = common.fmt_spread(fixed) if fixed else common.sig(rest)
        lines.append(
            f"Of that frame's {common.sig(frame)} µs (medians), the extraction into a cache-line-aligned buffer "
            f"alone takes {common.sig(s['extract_med_us']['median'])} µs, {common.fmt_spread(s['x_extract_memcpy'])} × "
            "the memcpy: streaming stores write every byte to memory within the frame, while the memcpy's ordinary "
            "stores can leave part of their write-backs to the next step. "
            + (f"The rest, {rest_text} µs, is the frame's fixed cost (headers, pool, hand-over) with code and data "
               "evicted by the step. " if rest > 0.05 * frame else
               f"The rest ({rest_text} µs) is within the spread of the two medians: the frame's fixed cost "
               "(headers, pool, hand-over) is small beside its copy. ")
            + f"Writing every step costs {common.fmt_spread(s['step_share'])} % of an LBM step of the block.")
    return "\n".join(lines)


def targets(data):
    s = data["loop"].get("f64/dens_whole")
    if not s:
        return []
    r = s["x_written_med"]
    return [(f"adaptor ≤ {data['target']}× a memcpy + write-back of the shipped bytes in lbm-mini's loop (f64 whole "
             "64³ block, median frame)", f"**{common.fmt_spread(r)}** (over a plain memcpy: "
             f"{common.fmt_spread(s['x_memcpy_med'])})",
             "met in every run" if r["max"] <= data["target"] else
             ("met (median)" if r["median"] <= data["target"] else "not met"))]
