#!/usr/bin/python3
"""The speed-against-error report: measures, plots, docs/REPORT.md and the docs' generated blocks.

    report.py run [--quick] [--only a,b] [--repeats N] [--build DIR]
        measures (every registered measure, or --only), writes docs/report/<measure>.json, then renders;
        --quick: smaller cases and fewer runs, its own results docs/report/quick/<measure>.json (compared
        with the committed quick results, like with like), rendered into BUILD/report-quick/ (plots,
        REPORT.md and the docs with their blocks), so that the committed docs keep the full results
    report.py render [--quick DIR]
                         plots docs/report/*.png, writes docs/REPORT.md and rewrites every generated block
                         (--quick: of the quick results, into DIR)
    report.py check      exit 1 when a generated block of README.md or docs/*.md, or docs/REPORT.md, is not
                         what the committed results give (no plots drawn: needs only python3)
    report.py lint       exit 1 when a doc states a measured figure outside a generated block (a number
                         with a decimal point and a unit, a ratio such as 1.5x or 1/145, a percentage)
    report.py compare OLD NEW
                         compares two sets of results (directories of <measure>.json) as a run compares
                         its results with the committed ones: exit 1 when an exact figure changed or a timed
                         one lies beyond its measure's stated spread between runs
    report.py list       the registered measures and whether results are committed

A generated block in a doc is the text between
    <!-- report:<measure>.<key> -->   and   <!-- /report:<measure>.<key> -->
and is owned by the measure's blocks(data)[key]. `make report` runs `run`; `make report QUICK=1` runs
`run --quick`. Exit status: 0 ok, 1 a measurement failed or a check found a difference, 2 usage.
"""
from __future__ import annotations

import argparse
import difflib
import importlib
import json
import os
import re
import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from measures import MEASURES  # noqa: E402

BLOCK = re.compile(r"<!-- report:([a-z0-9_]+)\.([a-z0-9_]+) -->\n(.*?)<!-- /report:\1\.\2 -->", re.S)
OPEN = re.compile(r"<!-- report:([a-z0-9_]+)\.([a-z0-9_]+) -->")


def results_dir(root: Path, quick: bool = False) -> Path:
    """Where the results are: a quick run's are a set of their own, never mixed with the full ones."""
    return root / "docs" / "report" / ("quick" if quick else "")


def load_module(name: str):
    return importlib.import_module(f"measures.{name}")


def load_results(root: Path, quick: bool = False) -> dict:
    """measure -> envelope, for every registered measure with committed results."""
    out = {}
    for name in MEASURES:
        path = results_dir(root, quick) / f"{name}.json"
        if path.exists():
            try:
                out[name] = json.loads(path.read_text())
            except json.JSONDecodeError as e:
                raise SystemExit(f"report: {path}: not JSON ({e})")
    return out


def doc_files(root: Path) -> list[Path]:
    docs = [root / "README.md"] + sorted((root / "docs").glob("*.md")) + [root / "clients/walberla/README.md"]
    return [d for d in docs if d.exists() and d.name != "REPORT.md"]


def command_of(name: str, quick: bool) -> str:
    return f"make report ONLY={name}" + (" QUICK=1" if quick else "")


# --------------------------------------------------------------------------------------------- rendering

def machines_table(results: dict) -> str:
    """The machines the committed results were measured on, and which measures each holds."""
    by = {}
    for name in MEASURES:
        if name in results:
            m = results[name]["machine"]
            key = (common.machine_line(m), m.get("kernel", "?"), m.get("compiler", "?"))
            by.setdefault(key, []).append(name)
    rows = [[line, kernel, cxx, " ".join(names)] for (line, kernel, cxx), names in by.items()]
    return common.md_table(["machine", "kernel", "compiler", "measures"], rows)


def targets_table(results: dict) -> str:
    """Every measure's targets (a module's optional targets(data) -> [(target, result, verdict)]), in the
    registry's order: the table at the top of docs/BENCHMARKS.md."""
    rows = []
    for name in MEASURES:
        mod = load_module(name) if name in results else None
        if mod is not None and hasattr(mod, "targets"):
            rows += [[target, result, verdict, f"[{name}](REPORT.md)"] for target, result, verdict in mod.targets(results[name]["data"])]
    return common.md_table(["target", "result (median; min..max over runs)", "", "measure"], rows)


def expected_blocks(results: dict) -> dict:
    """(measure, key) -> markdown of every block the committed results give; `report.machine` and
    `report.targets` are every measure's."""
    out = {("report", "machine"): machines_table(results) + "\n",
           ("report", "targets"): targets_table(results) + "\n"} if results else {}
    for name, env in results.items():
        for key, text in load_module(name).blocks(env["data"]).items():
            out[(name, key)] = text.strip("\n") + "\n"
    return out


def rewrite_doc(text: str, blocks: dict, where: str, problems: list) -> str:
    for m in OPEN.finditer(text):
        if not re.search(rf"<!-- /report:{m[1]}\.{m[2]} -->", text[m.end():]):
            problems.append(f"{where}: block {m[1]}.{m[2]} is never closed (<!-- /report:{m[1]}.{m[2]} -->)")

    def sub(m):
        key = (m[1], m[2])
        if key not in blocks:
            problems.append(f"{where}: block {m[1]}.{m[2]}: no committed result gives it"
                            f" (docs/report/{m[1]}.json, its measure's blocks())")
            return m[0]
        return f"<!-- report:{m[1]}.{m[2]} -->\n{blocks[key]}<!-- /report:{m[1]}.{m[2]} -->"
    return BLOCK.sub(sub, text)


def _apart(env) -> str:
    b = env.get("between_runs") if env else None
    if not b:
        return "—"
    return (f"×{b['max']:.2f} at most, ×{b['p90']:.2f} p90 over {b['timed']} timed figures"
            + (f"; **{b['outside']} beyond ×{b['factor']:g}**" if b["outside"] else ""))


def between_runs_table(results: dict, quick_results: dict) -> str:
    """Per measure: the spread it states between two runs, and how far its last full and quick runs lay from
    the runs before them (recorded by `run` when it compared them)."""
    rows = []
    for name in MEASURES:
        if name in results or name in quick_results:
            rows.append([name, f"×{between_runs(load_module(name)):g}", _apart(results.get(name)),
                         _apart(quick_results.get(name))])
    return common.md_table(["measure", "stated spread between runs", "full run against the one before",
                            "quick run against the one before"], rows)


def report_md(results: dict, with_plots: dict | None, quick_results: dict | None = None) -> str:
    """docs/REPORT.md. with_plots: measure -> [(png, caption)]; None reuses the captions stored in the results."""
    lines = ["# The povstream report: speed against error, and how cost grows", "",
             "<!-- Generated by bench/report/report.py from docs/report/*.json: edit the measures, not this file. -->",
             "",
             "Every figure here, and every figure between `<!-- report:... -->` markers in the README and in",
             "docs/, is computed from the results in `docs/report/` (one JSON file per measure). `make report`",
             "measures everything again (`ONLY=<measure>`: one measure) and rewrites them; `ctest -R report`",
             "fails when a doc no longer matches the results. `QUICK=1` (smaller cases, fewer runs) keeps results",
             "of its own in `docs/report/quick/` and compares them with the committed quick results.",
             "Times are medians over the runs stated; bars and ranges are p10..p90 or min..max as labelled.", "",
             machines_table(results), "",
             "A range over the runs of one `make report` is narrower than the difference between two of them: a",
             "shared machine's speed drifts between minutes. So each measure states how far its timed figures may",
             "lie apart between two runs (a factor on their medians; times within 2 ms are equal), and every run",
             "compares its results with the committed ones by it and records how far they were (`report.py",
             "compare OLD NEW` does the same for two sets of results). Exact figures (bytes, errors, counts) must",
             "not change at all. A difference of two times within the jitter of one of them (what a frame adds to",
             "the solver's next step) is shown with its spread, never compared. A run of changed code may lie",
             "beyond the spread: that is the change it made.", "",
             between_runs_table(results, quick_results or {}), ""]
    n = 0
    for name in MEASURES:
        if name not in results:
            continue
        env = results[name]
        mod = load_module(name)
        n += 1
        lines += [f"## {n}. {mod.TITLE}", "",
                  f"`{env['command']}` — {env['repeats']} run{'s' if env['repeats'] != 1 else ''}"
                  + (" (quick)" if env.get("quick") else ""), ""]
        pics = with_plots[name] if with_plots is not None else env.get("plots", [])
        for png, caption in pics:
            lines += [f"![{caption}](report/{png})", ""]
        lines += [mod.section(env["data"]).strip("\n"), ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def render(root: Path, only=None, quick_out: Path | None = None) -> int:
    """Plots, REPORT.md and the docs' blocks from the committed results; with quick_out, from the quick
    results, written under quick_out (report/*.png, REPORT.md, the docs at their paths) instead of docs/."""
    quick = quick_out is not None
    results = load_results(root, quick)
    out = quick_out if quick else root
    plot_dir = out / "docs" / "report" if quick else results_dir(root)
    plot_dir.mkdir(parents=True, exist_ok=True)
    plots = {}
    for name, env in results.items():
        if only and name not in only and not quick:
            plots[name] = env.get("plots", [])
            continue
        mod = load_module(name)
        pics = [tuple(p) for p in mod.plots(env["data"], env, plot_dir)]
        plots[name] = pics
        if env.get("plots") != [list(p) for p in pics]:
            env["plots"] = [list(p) for p in pics]
            common.write_json_atomic(results_dir(root, quick) / f"{name}.json", env)
    problems = []
    blocks = expected_blocks(results)
    for doc in doc_files(root):
        text = doc.read_text()
        where = doc.relative_to(root)
        # A quick run gives only some blocks of a doc (its measures): the others keep the committed text.
        new = rewrite_doc(text, blocks, str(where), [] if quick else problems)
        target = out / where
        if new != text or quick:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_name(target.name + ".tmp")
            tmp.write_text(new)
            os.replace(tmp, target)
            if not quick:
                print(f"report: rewrote the generated blocks of {where}")
    (out / "docs" / "REPORT.md").write_text(report_md(results, plots, load_results(root, True)))
    if quick:
        print(f"report: the quick results' plots, REPORT.md and docs are in {out}/docs and {out}/README.md "
              "(the committed docs keep the full results)")
    for p in problems:
        print(f"report: {p}", file=sys.stderr)
    return 1 if problems else 0


def check(root: Path) -> int:
    results = load_results(root)
    blocks = expected_blocks(results)
    problems = []
    for doc in doc_files(root):
        text = doc.read_text()
        new = rewrite_doc(text, blocks, str(doc.relative_to(root)), problems)
        if new != text:
            diff = difflib.unified_diff(text.splitlines(), new.splitlines(), "committed", "from results", lineterm="", n=1)
            problems.append(f"{doc.relative_to(root)}: a generated block differs from docs/report/*.json"
                            " (run `bench/report/report.py render`, or fix the measure):\n  " + "\n  ".join(list(diff)[:40]))
    report = root / "docs" / "REPORT.md"
    quick_results = load_results(root, True)
    want = report_md(results, None, quick_results)
    have = report.read_text() if report.exists() else ""
    if have != want:
        diff = difflib.unified_diff(have.splitlines(), want.splitlines(), "committed", "from results", lineterm="", n=1)
        problems.append("docs/REPORT.md differs from docs/report/*.json:\n  " + "\n  ".join(list(diff)[:40]))
    for name in results:
        for png, _ in results[name].get("plots", []):
            if not (results_dir(root) / png).exists():
                problems.append(f"docs/report/{png}: the plot of {name} is missing")
    for p in problems:
        print(f"report check: {p}", file=sys.stderr)
    if not problems:
        print(f"report check: {len(blocks)} generated blocks and docs/REPORT.md match {len(results)} results")
    return 1 if problems else 0


# ---------------------------------------------------------------------------------------------------- lint

# What a measured figure looks like in prose: 7.5 ms, 1.36x, 34x fewer, 4.48 frames/s, 12 %, 1/145, 145 MiB,
# 5 million. Settings pass: integers in seconds, minutes or hours (a 600 s timeout, 1 h), counts (64 runs,
# 16 ranks x 1000 frames, 8 x 4 x 4 cells), and round sizes and intervals (16 MiB, 384 MiB, 1 GiB, 250 ms: a
# multiple of 64, or a digit or 25 followed by zeros).
UNIT = r"(?:ns|µs|us|ms|s|min|h|B|KiB|MiB|GiB|kB|KB|MB|GB|TB|MB/s|GB/s|Gvalues/s|frames/s|fps|ms/frame|µs/frame)"
FINE = r"(?:ns|µs|us|ms|KiB|MiB|GiB|kB|KB|MB|GB|MB/s|GB/s|Gvalues/s|frames/s|fps)"
FIGURE = re.compile(rf"(?<![\w.\-/])(?:\d+\.\d+\s?{UNIT}(?![\w/])|\d+\s?{FINE}(?![\w/])|\d+(?:\.\d+)?\s(?:million|thousand)\b|\d+(?:\.\d+)?\s?×(?!\s?\d)|\d+(?:\.\d+)?\s?%|\b1/\d{{2,}}\b)")
FENCE = re.compile(r"^\s*```")


def _round_setting(figure: str) -> bool:
    m = re.fullmatch(rf"(\d+)\s?{FINE}", figure)
    if not m:
        return False
    n = int(m[1])
    return n > 0 and (n % 64 == 0 or n & (n - 1) == 0 or re.fullmatch(r"(?:[1-9]|25)0*", m[1]) is not None)


def hand_typed(text: str) -> list[tuple[int, str]]:
    """(line number, figure) of every figure outside generated blocks, code fences and inline code."""
    hits, in_block, in_fence = [], None, False
    for no, line in enumerate(text.splitlines(), 1):
        if in_block:
            if f"<!-- /report:{in_block} -->" in line:
                in_block = None
            continue
        m = OPEN.search(line)
        if m:
            in_block = f"{m[1]}.{m[2]}"
            continue
        if FENCE.match(line):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        prose = re.sub(r"`[^`]*`", "", line)
        prose = re.sub(r"\]\([^)]*\)", "]", prose)  # link targets
        hits += [(no, f[0]) for f in FIGURE.finditer(prose) if not _round_setting(f[0])]
    return hits


def lint(root: Path) -> int:
    bad = 0
    for doc in doc_files(root):
        for no, fig in hand_typed(doc.read_text()):
            print(f"{doc.relative_to(root)}:{no}: '{fig}' looks like a measured figure typed by hand: "
                  "generate it (a measure's blocks()) or state it as a setting", file=sys.stderr)
            bad += 1
    if not bad:
        print(f"report lint: no hand-typed figures in {len(doc_files(root))} docs")
    return 1 if bad else 0


# ---------------------------------------------------------------------------------------------- comparing

def _is_spread(x) -> bool:
    return isinstance(x, dict) and {"median", "min", "max", "n"} <= set(x)


def _identity(old: list, new: list):
    """A key naming each entry of both lists uniquely (a case's name), if there is one."""
    for key in ("case", "name", "command", "target", "variant", "label", "size", "cells", "ranks", "bytes", "n"):
        ok = True
        for lst in (old, new):
            if not lst or not all(isinstance(e, dict) and key in e and isinstance(e[key], (str, int)) for e in lst):
                ok = False
                break
            if len({e[key] for e in lst}) != len(lst):
                ok = False
                break
        if ok:
            return key
    return None


# Times below this many seconds apart are equal: POV-Ray's statistics and the measures' wall clocks read
# milliseconds, so a parse of 0.5 ms against 1 ms is one tick, not a factor of 2.
TICK_S = 0.002


def between_runs(mod) -> float:
    """The factor by which a measure's timed figures may differ between two runs on one machine: the spread
    the report states for it (a measure's BETWEEN_RUNS, chosen from runs of it against each other)."""
    return float(getattr(mod, "BETWEEN_RUNS", 2.0))


def _timed_ratio(old: float, new: float, key: str) -> float | None:
    """How far apart two timed figures are, as a factor >= 1; None when they cannot be compared as a ratio
    (one of them not positive)."""
    if old == new or (key.endswith("_s") and abs(old - new) <= TICK_S):
        return 1.0
    if old > 0 and new > 0:
        return max(old / new, new / old)
    return None


def compare(old, new, path="", varies=frozenset(), timed=False, uncompared=frozenset()) -> tuple[list, list, int]:
    """Walks two results alike. Returns (timed figures as (path, factor between old and new, text), exact
    figures that changed, how many figures were compared). A timed figure is a spread over runs, or any
    number under a key of `varies` (a measure's VARIES: counts and times that depend on the machine's
    timing, such as frames dropped during a stall). Keys of `uncompared` (a measure's UNCOMPARED: differences
    of two times within the jitter of one of them) are not compared, nor keys only one side has (a quick run
    measures fewer cases)."""
    timed_out, changed, n = [], [], 0
    key = path.rsplit(".", 1)[-1].split("[", 1)[0]
    if key in uncompared:
        return timed_out, changed, 0
    timed = timed or key in varies
    if _is_spread(old) and _is_spread(new):
        r = _timed_ratio(old["median"], new["median"], key)
        if r is None:
            return timed_out, changed, 0
        return [(path, r, f"{path}: median {common.sig(old['median'])} -> {common.sig(new['median'])} "
                          f"(min..max {common.sig(old['min'])}..{common.sig(old['max'])} -> "
                          f"{common.sig(new['min'])}..{common.sig(new['max'])})")], changed, 1
    if isinstance(old, dict) and isinstance(new, dict):
        for k in old.keys() & new.keys():
            o, c, m = compare(old[k], new[k], f"{path}.{k}" if path else k, varies, timed, uncompared)
            timed_out += o; changed += c; n += m
    elif isinstance(old, list) and isinstance(new, list):
        ident = _identity(old, new)
        if ident:  # cases matched by name: a quick run measures a subset of them
            olds = {e[ident]: e for e in old}
            for e in new:
                if e[ident] in olds:
                    o, c, m = compare(olds[e[ident]], e, f"{path}[{e[ident]}]", varies, timed, uncompared)
                    timed_out += o; changed += c; n += m
        elif len(old) == len(new):
            for i, (a, b) in enumerate(zip(old, new)):
                o, c, m = compare(a, b, f"{path}[{i}]", varies, timed, uncompared)
                timed_out += o; changed += c; n += m
    elif isinstance(old, (int, float)) and isinstance(new, (int, float)) and not isinstance(old, bool):
        if timed:
            r = _timed_ratio(old, new, key)
            if r is None:
                return timed_out, changed, 0
            return [(path, r, f"{path}: {common.sig(old, 6)} -> {common.sig(new, 6)}")], changed, 1
        n = 1
        if abs(old - new) > 1e-9 * max(abs(old), abs(new), 1e-300):
            changed.append(f"{path}: {common.sig(old, 6)} -> {common.sig(new, 6)}")
    return timed_out, changed, n


def print_comparison(name, old, new) -> tuple[int, int, int]:
    """Prints how new differs from the committed old and records in new["between_runs"] how far its timed
    figures lie from old's; returns (figures compared, timed ones further apart than the measure's stated
    factor, exact ones changed)."""
    if old is None:
        print(f"report: {name}: no committed results to compare with")
        return 0, 0, 0
    mod = load_module(name)
    factor = between_runs(mod)
    timed, changed, n = compare(old["data"], new["data"], varies=frozenset(getattr(mod, "VARIES", ())),
                                uncompared=frozenset(getattr(mod, "UNCOMPARED", ())))
    kinds = {True: "quick", False: "full"}
    if bool(old.get("quick")) != bool(new.get("quick")):
        print(f"report: {name}: a {kinds[bool(new.get('quick'))]} run against {kinds[bool(old.get('quick'))]} results "
              "is not compared: cases of the same name differ in size and runs")
        return 0, 0, 0
    ratios = sorted(r for _, r, _ in timed)
    outside = sorted((t for t in timed if t[1] > factor), key=lambda t: -t[1])
    if ratios:
        new["between_runs"] = {"timed": len(ratios), "max": round(ratios[-1], 4),
                               "p90": round(ratios[min(len(ratios) - 1, int(0.9 * len(ratios)))], 4),
                               "outside": len(outside), "factor": factor}
    print(f"report: {name}: against the committed results: {n} figures compared; {len(ratios)} timed, "
          + (f"at most ×{ratios[-1]:.2f} apart (p90 ×{new['between_runs']['p90']:.2f}), " if ratios else "")
          + f"{len(outside)} beyond the stated ×{factor:g}; {n - len(ratios)} exact, {len(changed)} changed")
    for _, r, line in outside[:10]:
        print(f"    ×{r:.2f} {line}")
    for line in changed[:10]:
        print(f"    changed: {line}")
    return n, len(outside), len(changed)


# ---------------------------------------------------------------------------------------------- measuring

def run(root: Path, build: Path, quick: bool, only, repeats, no_render=False) -> int:
    names = [n for n in MEASURES if not only or n in only]
    unknown = set(only or ()) - set(MEASURES)
    if unknown:
        print(f"report: unknown measure(s) {', '.join(sorted(unknown))}; registered: {' '.join(MEASURES)}", file=sys.stderr)
        return 2
    failed = []
    totals = [0, 0, 0]  # figures compared, timed ones outside the spread, exact ones changed
    mach = common.machine()
    for name in names:
        mod = load_module(name)
        reps = repeats or getattr(mod, "REPEATS", (3, 5))[0 if quick else 1]
        print(f"report: {name}: {mod.TITLE} ({'quick, ' if quick else ''}{reps} runs)", flush=True)
        with tempfile.TemporaryDirectory(prefix=f"povstream-report-{name}-") as tmp:
            ctx = common.Ctx(root=root, build=build, quick=quick, repeats=reps, tmp=Path(tmp))
            t0 = time.time()
            try:
                data = mod.run(ctx)
            except common.Skip as e:
                print(f"report: {name}: not measured: {e} (the committed results stay)", flush=True)
                continue
            except Exception as e:  # one failed measure must not lose the others' results
                failed.append(name)
                print(f"report: {name}: FAILED: {e}", file=sys.stderr)
                traceback.print_exc()
                continue
        env = {"measure": name, "title": mod.TITLE, "command": command_of(name, quick), "quick": quick,
               "repeats": reps, "machine": mach, "seconds": round(time.time() - t0, 1), "data": data}
        path = results_dir(root, quick) / f"{name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        old = json.loads(path.read_text()) if path.exists() else None
        totals = [a + b for a, b in zip(totals, print_comparison(name, old, env))]
        if old and "plots" in old:
            env["plots"] = old["plots"]
        common.write_json_atomic(path, env)
        print(f"report: {name}: {env['seconds']} s -> {path.relative_to(root)}", flush=True)
    print(f"report: against the committed {'quick ' if quick else ''}results: {totals[0]} figures compared, "
          f"{totals[1]} timed ones beyond their measure's stated spread between runs, {totals[2]} exact ones "
          "changed", flush=True)
    status = 0 if no_render else render(root, only=set(names), quick_out=build / "report-quick" if quick else None)
    if failed:
        print(f"report: failed: {' '.join(failed)}", file=sys.stderr)
        return 1
    return status


def compare_dirs(old_dir: Path, new_dir: Path) -> int:
    totals = [0, 0, 0]
    for name in MEASURES:
        a, b = old_dir / f"{name}.json", new_dir / f"{name}.json"
        if a.exists() and b.exists():
            totals = [x + y for x, y in zip(totals, print_comparison(name, json.loads(a.read_text()),
                                                                   json.loads(b.read_text())))]
    print(f"report: {totals[0]} figures compared, {totals[1]} timed ones beyond their measure's stated spread "
          f"between runs, {totals[2]} exact ones changed")
    return 1 if totals[1] or totals[2] else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="report.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", type=Path, default=common.ROOT, help="the repository (default: this script's)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="measure, then render")
    r.add_argument("--quick", action="store_true", help="smaller cases and fewer runs (under 10 minutes on 2 cores)")
    r.add_argument("--only", default="", help="comma- or space-separated measures (default: all)")
    r.add_argument("--repeats", type=int, default=0, help="runs per case (default: the measure's)")
    r.add_argument("--build", type=Path, default=None, help="build tree (default: $BUILD, else build/)")
    r.add_argument("--no-render", action="store_true", help="only the results: no plots, REPORT.md or doc blocks")
    rd = sub.add_parser("render", help="plots, REPORT.md and the docs' blocks from the committed results")
    rd.add_argument("--quick", type=Path, metavar="DIR", default=None,
                    help="from the committed quick results (docs/report/quick/), into DIR instead of docs/")
    sub.add_parser("check", help="do the docs match the committed results?")
    sub.add_parser("lint", help="figures typed by hand outside generated blocks")
    cp = sub.add_parser("compare", help="two sets of results, as a run compares its own with the committed ones")
    cp.add_argument("old", type=Path)
    cp.add_argument("new", type=Path)
    sub.add_parser("list", help="the registered measures")
    a = ap.parse_args(argv)
    root = a.root.resolve()
    if a.cmd == "run":
        build = a.build or Path(os.environ.get("BUILD") or "build")
        build = build if build.is_absolute() else (root / build)
        if not (build / "bin" / "povstream").exists():
            print(f"report: {build}/bin/povstream is missing: build first (make build)", file=sys.stderr)
            return 2
        only = [n for n in re.split(r"[,\s]+", a.only) if n]
        return run(root, build.resolve(), a.quick, only, a.repeats, a.no_render)
    if a.cmd == "render":
        return render(root, quick_out=a.quick.resolve() if a.quick else None)
    if a.cmd == "check":
        return check(root)
    if a.cmd == "lint":
        return lint(root)
    if a.cmd == "compare":
        for d in (a.old, a.new):
            if not d.is_dir():
                print(f"report: {d}: not a directory of results", file=sys.stderr)
                return 2
        return compare_dirs(a.old, a.new)
    results = load_results(root)
    for name in MEASURES:
        print(f"{name:12} {'committed' if name in results else '-'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
