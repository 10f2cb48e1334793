#!/usr/bin/env python3
"""The load test's verdict on one variant (bench/soak/soak.sh runs it). Exit 0 if every check held, 1 on
any violation (each printed as `VIOLATION: ...`), 2 on a usage error.

    check.py --variant NAME --dir DIR --ranks N --frames F --wall S --driver-rc RC --server-rc RC
             [--povray-jobs J] [--expect-drops 0|1] [--row FILE]
    check.py --header          (prints the summary table's header)

DIR holds what soak.sh collected: stats/rank-<R>.tsv (soak_driver), server.log, out/ (what the server
wrote), rss.tsv (rss_sampler.py), events.tsv (driver start and end, stalls), soak.prm.

Nothing lost:
  - every rank: the frames it began (counted by the driver) = the adaptor's frames_produced = FRAMES;
    sent + dropped = produced (povstream_close_stats); the drops end_frame reported = frames_dropped;
    delivered (acknowledged by the server) = sent; nothing left in flight; no object refused;
  - the server's log: each rank's Bye counts (`rank R closed: ...`) are the rank's; the summary line says
    `done`, 0 rejected, 0 incomplete at shutdown;
  - the frames written (summary and manifest.tsv) are exactly the frames every rank sent (none that any
    rank dropped, none missing); a frame that some rank dropped is discarded (or, where the manifest has a
    status column, written and marked incomplete).
Every written frame valid:
  - manifest: step = frame; with the ranks/status/files/checksums columns, ranks heard = RANKS, every
    listed file exists and its CRC-32 matches;
  - the DensField df3: header = the domain, size = 6 + cells, and sampled voxels in every rank's block
    equal the driver's wave quantized (+-1 code);
  - the CellField include: the moving ball's box set covers exactly the cells the driver flagged (its cell
    count is recomputed here), the bottom layer all of the domain's x * y cells, boxes as many as said;
  - the Objects include: every rank's object declared;
  - real POV-Ray parses and renders every written frame at 8x8 (POVRAY_JOBS processes, each an animation
    over a contiguous range of frames: +KFI/+KFF).
Bounded memory: see rss_bound().
"""
import argparse
import math
import os
import re
import statistics
import struct
import subprocess
import sys
import zlib
from concurrent.futures import ThreadPoolExecutor

MIB = 1024 * 1024
# The server's bounds (server/include/povstream/server/server.hpp, server.cpp), in frames or messages.
RCVHWM_MESSAGES = 10000  # the ROUTER's receive high-water mark, per connection (one per rank)
MAX_PENDING = 16  # --max-pending's default: frames being gathered
WRITER_QUEUE = 64  # frames queued or being written
WRITER_QUEUE_BYTES = 1 << 30
REORDER_WINDOW = 64  # frames written, waiting for their turn to commit
SLACK = 64 * MIB  # allocator arenas, thread stacks, per-writer scratch: a fixed allowance


class Checker:
    def __init__(self):
        self.violations = []

    def check(self, ok, what):
        if not ok:
            self.violations.append(what)
            print(f"VIOLATION: {what}")
        return ok


def read_rank(path):
    out = {}
    with open(path) as f:
        for line in f:
            k, _, v = line.rstrip("\n").partition("\t")
            out[k] = v
    return out


def ranges(frames):
    """Contiguous runs of sorted frame numbers: [(first, last), ...]."""
    out = []
    for f in sorted(frames):
        if out and out[-1][1] == f - 1:
            out[-1][1] = f
        else:
            out.append([f, f])
    return [tuple(r) for r in out]


def read_manifest(path):
    """Entries as dicts keyed by the header's column names (the old 4-column form too)."""
    columns = ["frame", "step", "files", "bytes"]
    entries = []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("# frame"):
                columns = line[2:].split("\t")
                continue
            if not line or line.startswith("#"):
                continue
            entries.append(dict(zip(columns, line.split("\t"))))
    return columns, entries


def ball_cells(frame, frames, domain):
    """The cells soak_driver flags with bit 1 in `frame` (its Block::update, the same arithmetic)."""
    cx = domain[0] * (frame + 0.5) / frames
    cy, cz, r = 0.5 * domain[1], 0.5 * domain[2], 0.3 * domain[2]
    n = 0
    for z in range(max(1, int(cz - r) - 1), min(domain[2], int(cz + r) + 2) + 1):
        for y in range(max(1, int(cy - r) - 1), min(domain[1], int(cy + r) + 2) + 1):
            for x in range(max(1, int(cx - r) - 1), min(domain[0], int(cx + r) + 2) + 1):
                dx, dy, dz = x - 0.5 - cx, y - 0.5 - cy, z - 0.5 - cz
                if dx * dx + dy * dy + dz * dz <= r * r:
                    n += 1
    return n


def wave_code(x, y, z, frame):
    """soak_driver's field at global cell (x, y, z), 1-based, quantized as the DensField's range 0..1."""
    v = 0.5 + 0.5 * math.sin(0.2 * (x - 0.5) + 0.13 * (y - 0.5) + 0.07 * (z - 0.5) - 0.05 * frame)
    v = struct.unpack("f", struct.pack("f", v))[0]  # float32 on the rank
    return math.floor(v * 255 + 0.5)


def check_df3(c, path, frame, domain, block, px, py):
    with open(path, "rb") as f:
        data = f.read()
    if not c.check(len(data) >= 6, f"{path}: {len(data)} bytes, no df3 header"):
        return
    dims = struct.unpack(">3H", data[:6])
    cells = domain[0] * domain[1] * domain[2]
    if not c.check(list(dims) == domain and len(data) == 6 + cells,
                   f"{path}: header {dims}, {len(data)} bytes; expected {tuple(domain)} and {6 + cells}"):
        return
    # Two cells of every rank's block (a corner and the centre), so every rank's part is where it belongs.
    bad = []
    for by in range(py):
        for bx in range(px):
            for off in ((0, 0, 0), (block // 2, block // 2, block // 2), (block - 1, 1, block - 1)):
                x, y, z = bx * block + 1 + off[0], by * block + 1 + off[1], 1 + off[2]
                got = data[6 + (x - 1) + domain[0] * ((y - 1) + domain[1] * (z - 1))]
                want = wave_code(x, y, z, frame)
                if abs(got - want) > 1:
                    bad.append(f"cell <{x},{y},{z}> {got}, expected {want}")
    c.check(not bad, f"{path}: values not the rank's: {'; '.join(bad[:4])}")


def check_cellfield(c, path, frame, frames, domain):
    with open(path) as f:
        text = f.read()
    sections = re.findall(r"// CellField 0 flag (\d) \(value (\d+)\) in .*?: (\d+) cells as (\d+) boxes\n(.*?)\n   cellfield0_flag\1_look\(\)",
                          text, re.S)
    found = {int(s[0]): s for s in sections}
    if not c.check(sorted(found) == [0, 1], f"{path}: flag sections {sorted(found)}, expected [0, 1]"):
        return
    for flag, want in ((0, ball_cells(frame, frames, domain)), (1, domain[0] * domain[1])):
        _, _, cells, boxes, body = found[flag]
        c.check(int(cells) == want, f"{path}: flag {flag} has {cells} cells, the driver flagged {want}")
        c.check(body.count("box{") == int(boxes), f"{path}: flag {flag} says {boxes} boxes, has {body.count('box{')}")


def check_objects(c, path, ranks):
    with open(path) as f:
        text = f.read()
    ids = {int(i) for i in re.findall(r"#declare object(\d+)_position = <", text)}
    c.check(ids == set(range(1, ranks + 1)), f"{path}: objects {sorted(ids)[:5]}..., expected 1..{ranks}")


def povray_range(out, first, last, scratch):
    os.makedirs(scratch, exist_ok=True)
    prefix = os.path.join(scratch, f"f{first}_")
    log = os.path.join(scratch, f"f{first}-{last}.log")
    with open(log, "w") as lf:
        r = subprocess.run(["povray", "-D", "+WT1", "+W8", "+H8", "+ICam0.pov", f"+O{prefix}.png",
                            f"+KFI{first}", f"+KFF{last}"], cwd=out, stdout=lf, stderr=subprocess.STDOUT)
    pngs = [p for p in os.listdir(scratch) if p.startswith(f"f{first}_") and p.endswith(".png")]
    with open(log, errors="replace") as lf:
        errors = [l.strip() for l in lf if "Parse Error" in l or "Error" in l and "File" in l]
    return first, last, r.returncode, len(pngs), errors, log


def percentile(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * (len(s) - 1) + 0.5))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--header", action="store_true")
    ap.add_argument("--variant")
    ap.add_argument("--dir")
    ap.add_argument("--ranks", type=int)
    ap.add_argument("--frames", type=int)
    ap.add_argument("--wall", type=float)
    ap.add_argument("--driver-rc", default="0")
    ap.add_argument("--server-rc", default="0")
    ap.add_argument("--povray-jobs", type=int, default=8)
    ap.add_argument("--expect-drops", type=int, default=0)
    ap.add_argument("--row")
    ap.add_argument("--max-pending", type=int, default=MAX_PENDING, help="the server's --max-pending")
    a = ap.parse_args()
    if a.header:
        print("| variant | ranks x frames | wall s | produced | sent | dropped | written | discarded "
              "| server RSS MiB min / median / max | bound MiB (observed lag / static) | verdict |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---|---|---|")
        return 0
    if not (a.variant and a.dir and a.ranks and a.frames):
        ap.error("--variant, --dir, --ranks and --frames are required")
    c = Checker()
    d = a.dir
    out = os.path.join(d, "out")
    c.check(a.driver_rc == "0", f"soak_driver exited with {a.driver_rc} (driver.log)")
    c.check(a.server_rc == "0", f"the server exited with {a.server_rc} (server.log)")

    # --- the ranks' counts ---
    ranks = {}
    for r in range(a.ranks):
        p = os.path.join(d, "stats", f"rank-{r}.tsv")
        if c.check(os.path.exists(p), f"rank {r} wrote no counts ({p})"):
            ranks[r] = read_rank(p)
    produced = sent = dropped = delivered = 0
    dropped_any = set()
    domain = None
    for r, s in sorted(ranks.items()):
        n = {k: int(s[k]) for k in ("produced_counted", "dropped_counted", "frames_produced", "frames_sent",
                                    "frames_dropped", "frames_delivered", "bytes_in_flight", "objects_rejected")}
        mine = set() if s["dropped_frames"] == "-" else {int(x) for x in s["dropped_frames"].split(",")}
        dropped_any |= mine
        domain = [int(x) for x in s["domain"].split(",")]
        c.check(n["produced_counted"] == n["frames_produced"] == a.frames,
                f"rank {r}: began {n['produced_counted']} frames, the adaptor counts {n['frames_produced']}, expected {a.frames}")
        c.check(n["frames_sent"] + n["frames_dropped"] == n["frames_produced"],
                f"rank {r}: sent {n['frames_sent']} + dropped {n['frames_dropped']} != produced {n['frames_produced']}")
        c.check(n["dropped_counted"] == n["frames_dropped"] == len(mine),
                f"rank {r}: end_frame reported {n['dropped_counted']} drops ({len(mine)} listed), the adaptor counts {n['frames_dropped']}")
        # Delivered: the server read the rank's part of the frame whole while the frame was still being
        # gathered (a frame another rank's drop had discarded already does not count).
        c.check(n["frames_delivered"] <= n["frames_sent"],
                f"rank {r}: {n['frames_delivered']} frames delivered (acknowledged), only {n['frames_sent']} sent")
        c.check(n["bytes_in_flight"] == 0, f"rank {r}: {n['bytes_in_flight']} bytes still in flight after close")
        c.check(n["objects_rejected"] == 0, f"rank {r}: {n['objects_rejected']} objects rejected")
        produced += n["frames_produced"]
        sent += n["frames_sent"]
        dropped += n["frames_dropped"]
        delivered += n["frames_delivered"]
    # Liveness (where the adaptor reports it): the server answered at the end, and with no server stopped
    # no rank had to say Hello again.
    alive = [s.get("server_alive", "-") for s in ranks.values()]
    reconnects = [int(s["reconnects"]) for s in ranks.values() if s.get("reconnects", "-") != "-"]
    c.check(all(x in ("-", "1") for x in alive), f"ranks that found the server gone at close: "
            f"{[r for r, s in ranks.items() if s.get('server_alive', '-') == '0']}")
    if not a.expect_drops:
        c.check(sum(reconnects) == 0, f"{sum(reconnects)} reconnects with a server that was never stopped")
    if a.expect_drops:
        c.check(dropped > 0, "no rank dropped a frame: the slow server did not exercise the drop path")
    expected = set(range(a.frames)) - dropped_any

    # --- the server's log ---
    log = open(os.path.join(d, "server.log"), errors="replace").read()
    for r, s in sorted(ranks.items()):
        m = re.search(rf"\] rank {r} closed: (\d+) frames produced, (\d+) sent, (\d+) dropped", log)
        if c.check(m is not None, f"the server's log has no `rank {r} closed` line"):
            c.check([int(x) for x in m.groups()] == [int(s["frames_produced"]), int(s["frames_sent"]), int(s["frames_dropped"])],
                    f"the server's log says rank {r} closed with {m.groups()}, the rank counted "
                    f"{s['frames_produced']}, {s['frames_sent']}, {s['frames_dropped']}")
    m = re.findall(r"\] (done|stopped): (\d+) messages \(([\d.]+) MB\), (\d+) rejected, (\d+) frames written, "
                   r"(\d+) discarded, (\d+) incomplete", log)
    summary = None
    if c.check(len(m) == 1, f"the server's log has {len(m)} summary lines, expected 1"):
        how, messages, mb, rejected, written, discarded, incomplete = m[0]
        summary = dict(messages=int(messages), mb=float(mb), rejected=int(rejected), written=int(written),
                       discarded=int(discarded), incomplete=int(incomplete))
        c.check(how == "done", f"the server {how} instead of ending with the run")
        c.check(summary["rejected"] == 0, f"the server rejected {rejected} messages")
        c.check(summary["incomplete"] == 0, f"{incomplete} frames incomplete at shutdown")

    # --- manifest.tsv against what the ranks sent ---
    mpath = os.path.join(out, "manifest.tsv")
    entries, columns = [], []
    if c.check(os.path.exists(mpath), "no manifest.tsv"):
        columns, entries = read_manifest(mpath)
    by_frame = {int(e["frame"]): e for e in entries}
    c.check(len(by_frame) == len(entries), "manifest.tsv lists a frame twice")
    status_col = "status" in columns
    complete = {f for f, e in by_frame.items() if not status_col or e.get("status") == "complete"}
    marked = set(by_frame) - complete
    missing, extra = sorted(expected - complete), sorted(complete - expected)
    c.check(not missing, f"{len(missing)} frames sent by every rank are not written complete: {missing[:10]}")
    c.check(not extra, f"{len(extra)} frames written complete that some rank dropped: {extra[:10]}")
    c.check(marked <= dropped_any, f"frames marked incomplete that every rank sent: {sorted(marked - dropped_any)[:10]}")
    if summary:
        c.check(summary["written"] == len(entries),
                f"the server says {summary['written']} frames written, manifest.tsv lists {len(entries)}")
        c.check(summary["discarded"] + len(marked) == len(dropped_any),
                f"{len(dropped_any)} frames dropped on some rank; the server discarded {summary['discarded']} "
                f"and marked {len(marked)} incomplete")
    for r, s in sorted(ranks.items()):
        got = int(s["frames_delivered"])
        c.check(got >= len(complete), f"rank {r}: {got} frames delivered (acknowledged), {len(complete)} written")
        if not dropped_any:
            c.check(got == int(s["frames_sent"]), f"rank {r}: no frame was dropped, but only {got} of "
                    f"{s['frames_sent']} sent were delivered (acknowledged)")
    for f, e in sorted(by_frame.items()):
        if not c.check(int(e["step"]) == f, f"manifest: frame {f} has step {e['step']} (the driver's step = frame)"):
            break

    # --- every written frame's files ---
    px = py = 1
    for dd in range(1, int(math.isqrt(a.ranks)) + 1):
        if a.ranks % dd == 0:
            py = dd
    px = a.ranks // py
    block = domain[2] if domain else 0
    checksummed = "checksums" in columns and "ranks" in columns
    before = len(c.violations)
    for f in sorted(by_frame):
        e = by_frame[f]
        if checksummed:
            heard = e["ranks"].split("/")
            if f in complete:
                c.check(heard == [str(a.ranks)] * 2, f"manifest: frame {f} complete with ranks {e['ranks']}")
            for rel, crc in zip(e["files"].split(","), e["checksums"].split(",")):
                p = os.path.join(out, rel)
                if c.check(os.path.isfile(p), f"manifest: frame {f} lists {rel}, which is not there"):
                    with open(p, "rb") as fh:
                        got = f"{zlib.crc32(fh.read()):08x}"
                    c.check(got == crc.lower(), f"{rel}: CRC-32 {got}, the manifest says {crc}")
        if f not in complete:
            continue
        paths = {k: os.path.join(out, "dat", f"{k}_{f}.{x}") for k, x in
                 (("DensField0", "df3"), ("CellField0", "inc"), ("Objects", "inc"))}
        present = {k: os.path.isfile(p) for k, p in paths.items()}
        if not c.check(all(present.values()), f"frame {f}: missing {[k for k, v in present.items() if not v]}"):
            continue
        if domain:
            check_df3(c, paths["DensField0"], f, domain, block, px, py)
            check_cellfield(c, paths["CellField0"], f, a.frames, domain)
        check_objects(c, paths["Objects"], a.ranks)
        if len(c.violations) - before > 20:
            c.check(False, "more than 20 invalid files: stopped looking")
            break

    # --- real POV-Ray over every complete frame ---
    rendered = 0
    if a.povray_jobs > 0 and complete:
        chunk = max(1, math.ceil(len(complete) / a.povray_jobs))
        jobs = []
        for first, last in ranges(complete):
            while first <= last:
                jobs.append((first, min(last, first + chunk - 1)))
                first += chunk
        scratch = os.path.join(out, ".soak-povray")
        with ThreadPoolExecutor(a.povray_jobs) as pool:
            for first, last, rc, pngs, errors, plog in pool.map(lambda j: povray_range(out, j[0], j[1], scratch), jobs):
                ok = c.check(rc == 0 and pngs == last - first + 1,
                             f"POV-Ray over frames {first}..{last}: exit {rc}, {pngs} pictures of {last - first + 1}"
                             f" ({plog}): {'; '.join(errors[:3])}")
                rendered += pngs if ok else 0

    # --- the server's memory ---
    rss, events = [], {}
    with open(os.path.join(d, "rss.tsv")) as f:
        for line in f:
            if not line.startswith("#"):
                t, k = line.split()
                rss.append((float(t), int(k) * 1024))
    with open(os.path.join(d, "events.tsv")) as f:
        for line in f:
            t, what = line.split()
            events.setdefault(what, []).append(float(t))
    start = events["driver_start"][0]
    idle = [b for t, b in rss if t < start]
    during = [b for t, b in rss if t >= start]
    c.check(len(idle) > 0 and len(during) > 0, f"no RSS sample {'before' if not idle else 'during'} the run")
    baseline = max(idle) if idle else 0
    bf = max((int(s["bytes_sent"]) / max(1, int(s["frames_sent"])) for s in ranks.values()), default=0)
    frame_bytes = a.ranks * bf
    messages_per_frame = summary["messages"] / (a.ranks * a.frames) if summary else 1
    # Static: what the server's limits allow. ZeroMQ holds up to RCVHWM_MESSAGES messages per rank's
    # connection (a count, not bytes: at this message size that is every frame of the run); assembly,
    # the writer queue and the reorder window hold frames.
    zmq_frames = min(a.frames, math.ceil(RCVHWM_MESSAGES / max(1, messages_per_frame)) + 1)
    pipeline = a.max_pending * frame_bytes + min(WRITER_QUEUE * frame_bytes, WRITER_QUEUE_BYTES) + REORDER_WINDOW * frame_bytes
    static = baseline + a.ranks * zmq_frames * bf + pipeline + SLACK
    # Observed: ZeroMQ held at most what the ranks had sent and the server not yet read (each rank's
    # largest lag of acknowledgements), so the bound with that lag in place of the high-water mark.
    lag_bytes = sum(int(s.get("max_lag", "0")) * bf for s in ranks.values())
    observed = baseline + lag_bytes + pipeline + SLACK
    peak = max(during) if during else 0
    c.check(peak <= observed, f"server RSS peaked at {peak / MIB:.1f} MiB, above the bound {observed / MIB:.1f} MiB "
            f"(observed lag) derived below")
    c.check(peak <= static, f"server RSS peaked at {peak / MIB:.1f} MiB, above the static bound {static / MIB:.1f} MiB")
    quarter = max(1, len(during) // 4)
    growth = (statistics.median(during[-quarter:]) - statistics.median(during[quarter:2 * quarter])) if len(during) >= 8 else 0
    stalls = len(events.get("stop", []))

    loop = max((float(s.get("loop_seconds", "0")) for s in ranks.values()), default=0)
    print(f"- ranks {a.ranks}, frames {a.frames}, domain {domain}, blocks {px} x {py} of {block}^3 cells; wall {a.wall:.1f} s "
          f"(mpiexec to its exit), of which the time loop {loop:.1f} s ({a.frames / max(loop, 1e-9):.0f} frames/s)"
          f"{f'; server stopped {stalls} times' if stalls else ''}")
    print(f"- frames: produced {produced}, sent {sent}, dropped {dropped} (over {len(dropped_any)} frame numbers), "
          f"delivered {delivered}{f', reconnects {sum(reconnects)}' if reconnects else ''}; written {len(entries)} ({len(complete)} complete), "
          f"discarded {summary['discarded'] if summary else '?'}; expected written {len(expected)}")
    if summary:
        print(f"- server: {summary['messages']} messages, {summary['mb']:.1f} MB, {summary['rejected']} rejected")
    print(f"- files checked: {len(complete)} frames x (df3 header, size, values; CellField cells; objects)"
          f"{'; manifest checksums' if checksummed else '; manifest has no checksums column'}; "
          f"POV-Ray parsed and rendered {rendered} frames at 8x8")
    print(f"- server RSS: {len(rss)} samples; idle {baseline / MIB:.1f} MiB; during the run min {min(during or [0]) / MIB:.1f}, "
          f"median {statistics.median(during or [0]) / MIB:.1f}, max {peak / MIB:.1f} MiB; last quarter's median minus "
          f"the second quarter's: {growth / MIB:+.1f} MiB")
    print(f"- bound: idle {baseline / MIB:.1f} MiB + ZeroMQ's receive buffers + pipeline {pipeline / MIB:.1f} MiB "
          f"(({a.max_pending} pending + {WRITER_QUEUE} writer queue + {REORDER_WINDOW} reorder) x {frame_bytes / 1024:.1f} KiB "
          f"per frame) + {SLACK // MIB} MiB slack; ZeroMQ's buffers: observed lag {lag_bytes / MIB:.1f} MiB "
          f"(sum over ranks of the largest unacknowledged frames x {bf / 1024:.1f} KiB) -> {observed / MIB:.1f} MiB; "
          f"static {RCVHWM_MESSAGES} messages per rank = {zmq_frames} frames of {messages_per_frame:.1f} messages "
          f"-> {static / MIB:.1f} MiB")
    verdict = "PASS" if not c.violations else f"FAIL ({len(c.violations)})"
    print(f"- verdict: {verdict}")
    if a.row:
        with open(a.row, "w") as f:
            f.write(f"| {a.variant} | {a.ranks} x {a.frames} | {a.wall:.1f} | {produced} | {sent} | {dropped} | "
                    f"{len(entries)} | {summary['discarded'] if summary else '?'} | "
                    f"{min(during or [0]) / MIB:.1f} / {statistics.median(during or [0]) / MIB:.1f} / {peak / MIB:.1f} | "
                    f"{observed / MIB:.0f} / {static / MIB:.0f} | {verdict} |\n")
    return 0 if not c.violations else 1


if __name__ == "__main__":
    sys.exit(main())
