"""Rigid objects: the adaptor per object, the server's Objects stage per frame, POV-Ray's parse time.

- `bench_objects` (bench/bench_objects.cpp, Google Benchmark): spheres scattered through a 256^3 domain,
  each with a force. Adaptor: one frame (begin_frame + put_objects + end_frame) of N objects to a drain in
  another process, against a memcpy of the caller's records; its `drops` must stay 0. Stage: the server's
  Objects stage for one frame (decode, key by id, history, the include's text, written and committed), also
  with tracks of 1-50 positions. One run = one Google Benchmark repetition.
- Parse: `bench_objects --write-scene DIR N FRAMES` writes the scene with the server's own Objects stage;
  POV-Ray 3.7 renders it at 64x48 and reports its Parse Time, with the object<id>_* declarations (the
  default) and without them (`Declare=object_declarations=0`, the same picture). POV-Ray must exit 0 and
  count at least one finite object per object.
"""
from __future__ import annotations

import json
import re

import common

TITLE = "Rigid objects: the adaptor per object, the Objects stage per frame, POV-Ray's parse time"
REPEATS = (2, 3)

PARSE_COUNTS = {True: [1, 1000, 10000], False: [1, 100, 1000, 10000, 100000]}
TRACK = (1000, 50)      # objects, frames: tracks of up to 50 positions in the last frame
PARSE_TIME = re.compile(r"Parse Time:.*\(([0-9.]+) seconds\)")
FINITE = re.compile(r"Finite Objects:\s+(\d+)")


def bench(ctx) -> dict:
    """case name -> objects and spreads of each counter over the repetitions."""
    out = ctx.tmp / "bench_objects.json"
    args = [ctx.bin / "bench_objects", f"--benchmark_repetitions={ctx.repeats}", f"--benchmark_out={out}",
            "--benchmark_out_format=json"]
    if ctx.quick:
        # 100 000 objects cost seconds per stage frame, tracks 10 s a repetition: the full run has them.
        args.append("--benchmark_filter=^Objects/(adaptor|stage)/(1|1000)/")
    ctx.run(args, cwd=ctx.tmp)
    runs = {}
    for b in json.loads(out.read_text())["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        kind, n = b["name"].split("/")[1], int(b["name"].split("/")[2])
        runs.setdefault((kind, n), []).append(b)
    cases = []
    for (kind, n), bs in sorted(runs.items()):
        keys = [k for k in ("adaptor_us", "per_object_ns", "cpu_per_object_ns", "memcpy_us", "x_memcpy", "KiB",
                            "stage_ms", "cpu_ms", "include_MB") if k in bs[0]]
        drops = sum(b.get("drops", 0) for b in bs)
        if drops:
            raise common.MeasureError(f"bench_objects {kind}/{n}: the adaptor dropped {drops} frames")
        c = {"kind": kind, "objects": n, "runs": len(bs)}
        for k in keys:
            c[k] = common.spread([b[k] for b in bs])
        cases.append(c)
    return cases


def run(ctx) -> dict:
    cases = bench(ctx)
    ctx.note(f"bench_objects: {len(cases)} cases")
    scenes = [(n, 1) for n in PARSE_COUNTS[ctx.quick]] + [TRACK]
    dirs = {}
    for n, frames in scenes:
        d = ctx.mkdtemp(f"objects-{n}-{frames}-")
        ctx.run([ctx.bin / "bench_objects", "--write-scene", d, n, frames])
        inc = d / "dat" / f"Objects_{frames - 1}.inc"
        if not inc.exists():
            raise common.MeasureError(f"bench_objects --write-scene {n} {frames}: no {inc.name}")
        dirs[(n, frames)] = (d, inc.stat().st_size)
    times = {}
    for (scene, decl), _ in common.interleaved([(s, d) for s in scenes for d in (1, 0)], ctx.repeats):
        n, frames = scene
        d, _ = dirs[scene]
        p = ctx.run(["povray", "-D", "+W64", "+H48", f"Declare=timestep={frames - 1}",
                     f"Declare=object_declarations={decl}", "+ICam0.pov", "+Oout.png"], cwd=d)
        log = p.stdout + p.stderr
        parse, finite = PARSE_TIME.search(log), FINITE.search(log)
        if not (parse and finite):
            raise common.MeasureError(f"povray on {n} objects: no Parse Time or object count:\n{log[-2000:]}")
        if int(finite[1]) < n:
            raise common.MeasureError(f"povray on {n} objects: only {finite[1]} finite objects")
        times.setdefault((scene, decl), []).append(float(parse[1]))
    parse = [{"objects": n, "frame": frames - 1, "tracks": frames > 1, "include_bytes": dirs[(n, frames)][1],
              "parse_s": common.spread(times[((n, frames), 1)]),
              "parse_s_no_declarations": common.spread(times[((n, frames), 0)])} for n, frames in scenes]
    for r in parse:
        ctx.note(f"parse {r['objects']} objects{' with tracks' if r['tracks'] else ''}: "
                 f"{common.fmt_spread(r['parse_s'])} s, without declarations {common.fmt_spread(r['parse_s_no_declarations'])} s")
    return {"bench": cases, "parse": parse}


# ------------------------------------------------------------------------------------------------ output

def _of(data, kind):
    return [c for c in data["bench"] if c["kind"] == kind]


def plots(data, env, out):
    pics = []
    fig, ax = common.figure("POV-Ray's parse time against object count (spheres with force cones)", "objects",
                            "POV-Ray Parse Time (s)", logx=True, logy=True)
    plain = [r for r in data["parse"] if not r["tracks"]]
    xs = [r["objects"] for r in plain]
    common.errorbar(ax, xs, [r["parse_s"] for r in plain], "with object<id>_* declarations (default)")
    common.errorbar(ax, xs, [r["parse_s_no_declarations"] for r in plain], "object_declarations=0")
    for r in data["parse"]:
        if r["tracks"]:
            ax.plot([r["objects"]], [r["parse_s"]["median"]], "k^", ms=8,
                    label=f"{r['objects']} objects with tracks (frame {r['frame']})")
    ax.legend()
    n = plain[0]["parse_s"]["n"]
    pics.append((common.save(fig, env, out, "objects_parse.png", f"points: median; bars: p10..p90 over {n} runs"),
                 "Rigid objects: POV-Ray's parse time against object count"))

    fig, ax = common.figure("Objects: the adaptor per frame and the server's stage per frame", "objects",
                            "ms per frame", logx=True, logy=True)
    ad = _of(data, "adaptor")
    common.errorbar(ax, [c["objects"] for c in ad], [_scaled(c["adaptor_us"], 1e-3) for c in ad], "adaptor (rank)")
    common.errorbar(ax, [c["objects"] for c in ad], [_scaled(c["memcpy_us"], 1e-3) for c in ad], "memcpy of the records")
    st = _of(data, "stage")
    common.errorbar(ax, [c["objects"] for c in st], [c["stage_ms"] for c in st], "Objects stage (server)")
    tr = _of(data, "stage_track")
    if tr:
        common.errorbar(ax, [c["objects"] for c in tr], [c["stage_ms"] for c in tr], "Objects stage with tracks")
    ax.legend()
    pics.append((common.save(fig, env, out, "objects_cost.png",
                             f"points: median; bars: p10..p90 over {ad[0]['runs']} repetitions"),
                 "Rigid objects: the adaptor's and the Objects stage's time per frame against object count"))
    return pics


def _scaled(s, f):
    return {k: (v * f if k != "n" else v) for k, v in s.items()}


def _cost_table(data):
    rows = []
    for c in _of(data, "adaptor"):
        rows.append(["adaptor, one frame", c["objects"], f"{common.fmt_spread(c['adaptor_us'])} µs",
                     common.fmt_spread(c["per_object_ns"]), common.fmt_spread(c["cpu_per_object_ns"]),
                     f"{common.fmt_spread(c['x_memcpy'], 2)} × memcpy", "0 drops"])
    for kind, what in (("stage", "Objects stage"), ("stage_track", "Objects stage, tracks of 1-50")):
        for c in _of(data, kind):
            rows.append([what, c["objects"], f"{common.fmt_spread(c['stage_ms'])} ms",
                         common.sig(c["stage_ms"]["median"] * 1e6 / c["objects"]),
                         common.sig(c["cpu_ms"]["median"] * 1e6 / c["objects"]), "",
                         f"include {common.sig(c['include_MB']['median'])} MB"])
    return common.md_table(["", "objects", "per frame", "ns per object", "CPU ns per object", "against memcpy", ""], rows)


def _parse_table(data):
    rows = [[r["objects"], r["frame"], "yes" if r["tracks"] else "no", common.sig(r["include_bytes"] / 1e6),
             common.fmt_spread(r["parse_s"]), common.fmt_spread(r["parse_s_no_declarations"])] for r in data["parse"]]
    return common.md_table(["objects", "frame", "tracks", "include MB", "POV-Ray parse s",
                            "parse s, object_declarations=0"], rows)


def blocks(data):
    return {"cost": _cost_table(data), "parse": _parse_table(data)}


def section(data):
    plain = [r for r in data["parse"] if not r["tracks"]]
    big = plain[-1]
    trk = next(r for r in data["parse"] if r["tracks"])
    st = _of(data, "stage")[-1]
    ad = _of(data, "adaptor")[-1]
    gain = big["parse_s"]["median"] / max(big["parse_s_no_declarations"]["median"], 1e-3)
    return "\n".join([
        "`bench_objects` times the adaptor's frame of N objects (spheres with forces) against a memcpy of the",
        "records, and the server's Objects stage per frame; the server's own stage writes scenes that POV-Ray",
        "renders at 64×48, with and without the `object<id>_*` declarations (the same picture).",
        "",
        _cost_table(data), "",
        _parse_table(data), "",
        f"The adaptor costs {common.sig(ad['cpu_per_object_ns']['median'], 2)} ns of CPU per object at {ad['objects']} "
        f"objects ({common.fmt_spread(ad['x_memcpy'], 2)}× a memcpy of the records); the server's stage "
        f"{common.sig(st['stage_ms']['median'] * 1e6 / st['objects'] / 1e3, 2)} µs per object, which bounds a run of "
        f"{st['objects']} objects at about {common.sig(1e3 / st['stage_ms']['median'], 2)} frames/s. "
        f"POV-Ray parses {big['objects']} objects in {common.fmt_spread(big['parse_s'])} s with their declarations and "
        f"{common.fmt_spread(big['parse_s_no_declarations'])} s without ({common.sig(gain, 2)}×)"
        f"{': for large counts render with `Declare=object_declarations=0`' if gain >= 1.5 else ''}. Tracks dominate long runs: "
        f"{trk['objects']} objects at frame {trk['frame']} are {common.sig(trk['include_bytes'] / 1e6, 2)} MB and "
        f"{common.fmt_spread(trk['parse_s'])} s to parse.",
    ])
