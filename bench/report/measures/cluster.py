"""A K-process server (`mpiexec -n K povstream serve`): ingest and stage throughput against K, the bytes the
server processes exchange per frame, the time to publish a frame, and a model for 10 000 solver ranks.

`bench_cluster` (bench/bench_cluster.cpp) under `mpiexec --oversubscribe -n K`, K = 1, 2, 4 in one run (in
an order shuffled per run): every process takes its share (cluster::share_of) of a frame of 64 solver ranks
(4 x 4 x 4 blocks of a 128^3 domain: a DensField, a dam's free surface, a CellField, 1000 objects), ingests it
with the real Ingest (its messages queued on an inproc ROUTER first, then read and handled: decode and
assembly, not the network's copy), and writes it with the real stages through the real FramePipeline
(K = 1: today's server, no Comm; K > 1: every frame over an MPI Comm, process 0 commits). Ingest alone is
also timed for 8 and 512 ranks (the per-rank cost against the per-byte one). Per frame: each stage's write
(slowest process), the publish (the last process's write done to process 0's commit done), bytes sent
between processes and written into shared files. The model (model() below) is computed from these figures
and the assumptions stated next to its table, never typed.
"""
from __future__ import annotations

import json
import os
import shutil
import statistics

import common

TITLE = "Several server processes: ingest and stages against K, bytes exchanged, publish, a model for 10 000 ranks"
REPEATS = (2, 5)
BETWEEN_RUNS = 3  # K = 4 shares 2 cores: the stages' collectives wait on descheduled processes
VARIES = {"fit"}

PROCESSES = [1, 2, 4]
N, RANKS, INGEST_RANKS = 128, 64, [8, 512]
FRAMES = {True: (4, 1), False: (12, 2)}  # (frames, warm-up)
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_mpi_yield_when_idle": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}
KINDS = ["DensField", "CellField", "Surface", "Objects"]
LABEL = {"DensField": "DensField", "CellField": "CellField", "Surface": "FreeSurface", "Objects": "Objects"}

# The model's assumptions (stated in the text from these constants).
BIG_RANKS, BIG_RANK_BYTES = 10_000, 3e6
NODES = [1, 16, 64]
LINK_GBIT = 100           # per server node, each way
GATHERED = {"Objects"}    # kinds gathered to process 0: their cost does not divide by K


def _median(v):
    return statistics.median(v)


def one_run(ctx, k: int) -> dict:
    frames, warmup = FRAMES[ctx.quick]
    work = ctx.mkdtemp(f"cluster-{k}-")
    p = ctx.run(["mpiexec", "--oversubscribe", "-n", k, ctx.bin / "bench_cluster", "--n", N, "--ranks", RANKS,
                 "--frames", frames, "--warmup", warmup, "--ingest-ranks", ",".join(map(str, INGEST_RANKS)),
                 "--out", work], env=MPI_ENV, timeout=1200)
    shutil.rmtree(work, ignore_errors=True)
    lines = [line for line in p.stdout.splitlines() if line.startswith("{")]
    if not lines:
        raise common.MeasureError(f"bench_cluster -n {k}: no JSON:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    d = json.loads(lines[-1])
    if d["processes"] != k:
        raise common.MeasureError(f"bench_cluster -n {k} ran {d['processes']} processes")
    per_frame = lambda by_process: [sum(x) for x in zip(*by_process)]  # summed over processes, by frame
    r = {"frame_bytes": sum(d["kind_bytes"].values()), "kind_bytes": d["kind_bytes"], "ingest": {}, "stage_ms": {},
         "sent_by_kind": {}}
    for row in d["ingest"]:
        cpu = [_median(c) for c in row["cpu_s"]]
        wall = [_median(w) for w in row["wall_s"]]
        r["ingest"][row["ranks"]] = {"share_ranks": row["share_ranks"], "share_bytes": row["share_bytes"],
                                     "cpu_ms": 1e3 * max(cpu), "wall_ms": 1e3 * max(wall),
                                     "per_process_MBps": _median([b / c / 1e6 for b, c in zip(row["share_bytes"], cpu)]),
                                     "points": [[n, b, c] for n, b, c in zip(row["share_ranks"], row["share_bytes"], cpu)]}
    for kind, s in d["stages"].items():
        slowest = [max(x) for x in zip(*s["wall_s"])]  # by frame, the slowest process
        if kind in KINDS:
            r["stage_ms"][kind] = 1e3 * _median(slowest)
            r["sent_by_kind"][kind] = _median(per_frame(s["sent_bytes"]))
    # Every stage of a frame on one process, by frame; the slowest process's.
    by_process = [[sum(f) for f in zip(*[s["wall_s"][q] for s in d["stages"].values()])] for q in range(k)]
    total = [max(x) for x in zip(*by_process)]
    r["stage_total_ms"] = 1e3 * _median(total)
    r["publish_ms"] = 1e3 * _median(d["publish_s"])
    r["crc_ms"] = 1e3 * _median(d["crc_s"])
    r["sent_bytes"] = _median(per_frame(d["sent_bytes"]))
    r["shared_file_bytes"] = _median(per_frame(d["shared_file_bytes"]))
    r["files_bytes"] = _median(d["files_bytes"])
    return r


def _fit(points):
    """Least squares t = a * ranks + b * bytes (no constant) over (ranks, bytes, t) points."""
    srr = sum(n * n for n, _, _ in points)
    srb = sum(n * b for n, b, _ in points)
    sbb = sum(b * b for _, b, _ in points)
    srt = sum(n * t for n, _, t in points)
    sbt = sum(b * t for _, b, t in points)
    det = srr * sbb - srb * srb
    a = (srt * sbb - sbt * srb) / det
    b = (sbt * srr - srt * srb) / det
    worst = max(abs(a * n + b * by - t) / t for n, by, t in points)
    return {"per_rank_s": a, "per_byte_s": b, "worst_error": worst, "points": len(points)}


def _tcp_ingest(ctx):
    """The committed ingest measure's server rate over tcp loopback at its largest frames, if there is one."""
    path = ctx.root / "docs" / "report" / ("quick" if ctx.quick else "") / "ingest.json"
    if not path.exists():
        return None
    sizes = json.loads(path.read_text())["data"]["sizes"]
    big = max(sizes, key=lambda s: s["frame_bytes"])
    return {"frame_bytes": big["frame_bytes"], "MBps": big["server_MBps"]["median"]}


def run(ctx) -> dict:
    if not shutil.which("mpiexec"):
        raise common.Skip("mpiexec is not installed (deploy/install-deps.sh)")
    runs = {k: [] for k in PROCESSES}
    for k, _ in common.interleaved(PROCESSES, ctx.repeats):
        r = one_run(ctx, k)
        runs[k].append(r)
        ctx.note(f"K = {k}: stages {r['stage_total_ms']:.1f} ms, publish {r['publish_ms']:.1f} ms, "
                 f"{r['sent_bytes'] / 1e3:.0f} kB exchanged")
    rows, points = [], []
    for k, rs in runs.items():
        first = rs[0]
        for r in rs[1:]:
            for key in ("frame_bytes", "sent_bytes", "shared_file_bytes", "files_bytes"):
                if r[key] != first[key]:
                    raise common.MeasureError(f"K = {k}: {key} differs between runs ({first[key]} against {r[key]})")
        row = {"processes": k, "runs": len(rs), "frame_bytes": first["frame_bytes"], "kind_bytes": first["kind_bytes"],
               "sent_bytes": first["sent_bytes"], "sent_by_kind": first["sent_by_kind"],
               "shared_file_bytes": first["shared_file_bytes"], "files_bytes": first["files_bytes"],
               "stage_total_ms": common.spread([r["stage_total_ms"] for r in rs]),
               "publish_ms": common.spread([r["publish_ms"] for r in rs]),
               "crc_ms": common.spread([r["crc_ms"] for r in rs]),
               "stage_ms": {kind: common.spread([r["stage_ms"][kind] for r in rs]) for kind in KINDS},
               "ingest": []}
        for ranks in sorted(first["ingest"]):
            ing = [r["ingest"][ranks] for r in rs]
            row["ingest"].append({"ranks": int(ranks), "share_ranks_max": max(first["ingest"][ranks]["share_ranks"]),
                                  "cpu_ms": common.spread([i["cpu_ms"] for i in ing]),
                                  "wall_ms": common.spread([i["wall_ms"] for i in ing]),
                                  "per_process_MBps": common.spread([i["per_process_MBps"] for i in ing])})
            for i in ing:
                points += i["points"]
        rows.append(row)
    return {"n": N, "ranks": RANKS, "ingest_ranks": INGEST_RANKS, "frames": FRAMES[ctx.quick][0], "cores": os.cpu_count(),
            "rows": rows, "fit": _fit(points), "tcp_ingest": _tcp_ingest(ctx)}


# ------------------------------------------------------------------------------------------------ the model

def _row(data, k):
    return next(r for r in data["rows"] if r["processes"] == k)


def model(data) -> dict:
    """10 000 ranks of 3 MB a frame on K = 1, 16, 64 nodes, one server process each, from the measured costs."""
    one = _row(data, 1)
    multi = _row(data, 2)  # the K-process path (exchanges, shared files) without more processes than cores
    far = _row(data, max(PROCESSES))
    big = BIG_RANKS * BIG_RANK_BYTES
    scale = big / one["frame_bytes"]          # every kind's bytes grow alike
    link = LINK_GBIT * 1e9 / 8
    fit = data["fit"]
    tcp = data.get("tcp_ingest")
    area = scale ** (2 / 3)                   # a seam's cells: the domain's cross-section, grown isotropically
    # Bytes one seam between neighbouring shares carries (the FreeSurface's boundary layers), per frame,
    # from the largest K measured; what is gathered to process 0 (objects) and the core's per-process
    # summaries, the rest.
    seams = far["processes"] - 1
    per_seam = far["sent_by_kind"]["Surface"] / seams
    gathered_kind = sum(far["sent_by_kind"][kd] for kd in GATHERED) * far["processes"] / seams  # all of it
    core_per_process = (far["sent_bytes"] - sum(far["sent_by_kind"].values())) / seams
    # Publish: process 0's read-back of the files it wrote alone grows with their bytes (a file written
    # together is read back in the stages, a K-th by each process); the rest as measured.
    out = {"scale": scale, "link_Bps": link, "rows": []}
    for nodes in NODES:
        ref = one if nodes == 1 else multi
        share = big / nodes
        ingest_cpu = fit["per_rank_s"] * BIG_RANKS / nodes + fit["per_byte_s"] * share
        ingest_link = share / link
        ingest_tcp = share / (tcp["MBps"] * 1e6) if tcp else 0.0
        ingest = max(ingest_cpu, ingest_link, ingest_tcp)

        def stage_time(r):
            t = 0.0
            for kd in KINDS:
                cost = r["stage_ms"][kd]["median"] * 1e-3
                if kd in GATHERED:  # process 0 does all of it
                    t += cost / r["kind_bytes"][kd] * r["kind_bytes"][kd] * scale if r["kind_bytes"][kd] else 0
                else:  # the slowest process's share of the kind's bytes
                    per_byte = cost / (r["kind_bytes"][kd] / r["processes"]) if r["kind_bytes"][kd] else 0
                    t += per_byte * r["kind_bytes"][kd] * scale / nodes
            return t
        stage = stage_time(ref)
        stage_one = stage_time(one)
        if nodes == 1:
            seam_b = gathered_b = core_b = 0.0
        else:
            seam_b = per_seam * area * (nodes - 1)
            gathered_b = gathered_kind * scale * (nodes - 1) / nodes
            core_b = core_per_process * (nodes - 1)
        # The seams are exchanged between neighbours at once (each node carries its part of two seams);
        # what is gathered converges on process 0's link.
        exchange = (per_seam * area / link if nodes > 1 else 0.0) + (gathered_b + core_b) / link
        crc = ref["crc_ms"]["median"] * 1e-3
        publish = crc * scale + max(ref["publish_ms"]["median"] * 1e-3 - crc, 0.0)
        writer = stage + exchange + publish
        out["rows"].append({"nodes": nodes, "ingest_s": ingest, "ingest_cpu_s": ingest_cpu, "ingest_link_s": ingest_link,
                            "ingest_tcp_s": ingest_tcp, "stage_s": stage, "stage_one_s": stage_one,
                            "exchange_bytes": seam_b + gathered_b + core_b, "exchange_s": exchange,
                            "publish_s": publish, "fps": 1 / max(ingest, writer),
                            "fps_one": 1 / max(ingest, stage_one + exchange + publish),
                            "bound": "ingest" if ingest >= writer else "writer"})
    return out


# ------------------------------------------------------------------------------------------------ output

def plots(data, env, out):
    fig, ax = common.figure("A frame of 64 ranks (128³) against K server processes", "server processes K",
                            "MB/s (frame bytes / time)", logy=True)
    rows = data["rows"]
    ks = [r["processes"] for r in rows]
    fb = rows[0]["frame_bytes"]
    inv = lambda s, scale=1e-3: {q: (fb / (s[q] * scale) / 1e6 if q != "n" else s[q]) for q in s}
    flip = lambda s: {**s, "p10": s["p90"], "p90": s["p10"]}
    ing = [next(i for i in r["ingest"] if i["ranks"] == data["ranks"]) for r in rows]
    common.errorbar(ax, ks, [flip(inv(i["wall_ms"])) for i in ing], "ingest, all processes at once (wall)", color="C0")
    common.errorbar(ax, ks, [flip(inv(r["stage_total_ms"])) for r in rows], "stages, slowest process", color="C1")
    common.errorbar(ax, ks, [flip(inv(r["publish_ms"])) for r in rows], "publish", color="C2")
    ax.set_xscale("log", base=2)
    ax.set_xticks(ks)
    ax.set_xticklabels([str(k) for k in ks])
    ax.legend(fontsize=8)
    return [(common.save(fig, env, out, "cluster_k.png",
                         f"medians, bars p10..p90 over {rows[0]['runs']} runs of {data['frames']} frames; "
                         f"K = {ks[-1]} on {env['machine']['cores']} cores"),
             "Ingest, stages and publish of one frame against the number of server processes")]


def _measured(data):
    rows = []
    for r in data["rows"]:
        ing = next(i for i in r["ingest"] if i["ranks"] == data["ranks"])
        rows.append([str(r["processes"]), f"{common.fmt_spread(ing['cpu_ms'])} / {common.fmt_spread(ing['wall_ms'])}",
                     common.fmt_spread(ing["per_process_MBps"])]
                    + [common.fmt_spread(r["stage_ms"][kd]) for kd in KINDS]
                    + [f"**{common.fmt_spread(r['stage_total_ms'])}**", common.fmt_spread(r["publish_ms"]),
                       common.fmt_spread(r["crc_ms"]), common.fmt_bytes(r["sent_bytes"]),
                       common.fmt_bytes(r["shared_file_bytes"])])
    return common.md_table(["K", "ingest ms (CPU / wall)", "ingest MB/s per process"]
                           + [f"{LABEL[kd]} ms" for kd in KINDS]
                           + ["stages ms", "publish ms", "of it CRC-32 ms", "exchanged per frame", "into shared files"], rows)


def _ingest(data):
    rows = []
    for r in data["rows"]:
        rows.append([str(r["processes"])] + [f"{common.fmt_spread(i['cpu_ms'], 2)} ({i['share_ranks_max']} ranks)"
                                             for i in r["ingest"]])
    ranks = [i["ranks"] for i in data["rows"][0]["ingest"]]
    f = data["fit"]
    return (common.md_table(["K"] + [f"{n} ranks: ms CPU per process (its share)" for n in ranks], rows) + "\n\n"
            f"Fitted over every process and run ({f['points']} points), t = a × ranks + b × bytes: "
            f"a = {common.sig(f['per_rank_s'] * 1e6)} µs per rank, b = {common.sig(f['per_byte_s'] * 1e9)} ns per byte "
            f"({common.sig(1 / f['per_byte_s'] / 1e9)} GB/s), worst point {100 * f['worst_error']:.0f} % off.")


def _exchanged(data):
    rows = []
    for r in data["rows"]:
        if r["processes"] == 1:
            continue
        core = r["sent_bytes"] - sum(r["sent_by_kind"].values())
        rows.append([str(r["processes"])] + [common.fmt_bytes(r["sent_by_kind"][kd]) for kd in KINDS]
                    + [common.fmt_bytes(core), f"**{common.fmt_bytes(r['sent_bytes'])}**",
                       f"{100 * r['sent_bytes'] / r['frame_bytes']:.1f} %"])
    return common.md_table(["K"] + [LABEL[kd] for kd in KINDS] + ["the core (agreement, written frame)", "total",
                                                                  "of the frame's bytes"], rows)


def _model(data):
    m = model(data)
    tcp = data.get("tcp_ingest")
    rows = []
    for r in m["rows"]:
        rows.append([str(r["nodes"]), f"{common.sig(r['ingest_s'])} s", f"{common.sig(r['stage_s'])} s "
                     f"({common.sig(r['stage_one_s'])} s)", f"{common.fmt_bytes(r['exchange_bytes'])} in "
                     f"{common.sig(r['exchange_s'])} s", f"{common.sig(r['publish_s'])} s",
                     f"**{common.sig(r['fps'])}** ({common.sig(r['fps_one'])})", r["bound"]])
    one, multi = _row(data, 1), _row(data, 2)
    f = data["fit"]
    lines = [common.md_table(["server nodes K", "ingest", "stages (at one process's per-byte cost)", "exchanged",
                              "publish", "frames/s", "bound by"], rows), "",
             f"Assumptions: {BIG_RANKS} solver ranks of {common.sig(BIG_RANK_BYTES / 1e6)} MB a frame "
             f"({common.sig(BIG_RANKS * BIG_RANK_BYTES / 1e9)} GB), the measured frame's mix of kinds with every kind's "
             f"bytes {common.sig(m['scale'])} × the measured frame's; one server process per node; a link of "
             f"{LINK_GBIT} Gb/s per node. "
             f"*Ingest*: the slowest of a node's decode and assembly (the fit above: per rank and per byte, on its "
             f"share), its link"
             + (f", and the server's receive on its one ZeroMQ I/O thread ({common.sig(tcp['MBps'])} MB/s: the ingest measure's server rate "
                f"at {common.fmt_bytes(tcp['frame_bytes'])} frames over tcp loopback)" if tcp else "") + ". "
             f"*Stages*: each kind's measured cost per byte of the slowest process's share, times the node's share "
             f"(K = 1: one process's costs, K > 1: those measured with K = 2, the K-process path with as many "
             f"processes as cores; in brackets one process's costs throughout); "
             f"{', '.join(sorted(GATHERED))} gathered to process 0, its cost not divided. "
             f"*Exchanged*: a seam between neighbouring shares (the FreeSurface's boundary layers) grows with the "
             f"share's surface, the domain's cross-section: {common.sig(m['scale'] ** (2 / 3))} × the measured per seam, "
             f"K - 1 seams; the objects gathered to process 0 grow with the frame, the core's summaries by K - 1; "
             f"time at the link rate, the seams in parallel, the gathers one after the other into process 0. "
             f"*Publish*: the measured time, its read-back (CRC-32) of the files process 0 wrote alone grown with "
             f"their bytes (K = 1: every file; K > 1: a file written together, a DensField's df3 or the mesh, is "
             f"read back within the stages, each process its K-th of it). "
             f"*Frames/s*: 1 / the larger of ingest and the writer's stages + exchange + publish (ingest reads the "
             f"next frame while the writer writes this one)."]
    return "\n".join(lines)


def blocks(data):
    return {"measured": _measured(data), "ingest": _ingest(data), "exchanged": _exchanged(data), "model": _model(data)}


def _notes(data):
    rows = data["rows"]
    one, two, far = _row(data, 1), _row(data, 2), _row(data, max(PROCESSES))
    d1, d2 = one["stage_ms"]["DensField"]["median"], two["stage_ms"]["DensField"]["median"]
    return (f"In this run K = {far['processes']} processes shared {data['cores']} cores (mpiexec --oversubscribe), "
            "so its wall times measure the neighbours too; the ingest's CPU time does not. With K > 1 the DensField "
            f"stage takes {common.sig(d2 / d1, 2)} × its one-process time: each process writes its rows into the one "
            "df3 with MPI-IO, one write per row of each patch (a patch narrower than the domain's x is not one piece), "
            "so the cost is per row, not per byte; the model's K > 1 rows carry it.")


def section(data):
    rows = data["rows"]
    m = model(data)
    return "\n".join([
        f"Each of K server processes takes its share of a frame of {data['ranks']} solver ranks "
        f"({data['n']}³ in 4 × 4 × 4 blocks; a DensField, a dam's free surface, a CellField, 1000 objects: "
        f"{common.fmt_bytes(rows[0]['frame_bytes'])} of payload), ingests it with the real Ingest and writes it with the "
        "real stages and pipeline; process 0 commits. " + _notes(data), "",
        _measured(data), "", _exchanged(data), "", _ingest(data), "", _model(data)])
