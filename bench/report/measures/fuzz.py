"""The libFuzzer targets (fuzz/): executions and executions per second of each in one bounded run, from the
checked-in corpus, with AddressSanitizer and UndefinedBehaviorSanitizer. A crash, leak or timeout fails
the measure: a fuzz figure is only reported for a run that found nothing."""
from __future__ import annotations

import re
import shutil

import common

TITLE = "Fuzzing: executions of each target with sanitizers, none finding a problem"
REPEATS = (1, 1)
BETWEEN_RUNS = 1.5  # timed figures of two runs agree within this factor
# Executions in a fixed time depend on the machine's speed: compared between runs as timed figures.
VARIES = {"executions", "per_second", "total"}
SECONDS = (5, 60)  # each target, quick and full


def run(ctx) -> dict:
    seconds = SECONDS[0 if ctx.quick else 1]
    tree = ctx.build / "fuzz-tree"  # the tree fuzz.short builds: reused, so a report after `make test` is quick
    p = ctx.run(["bash", ctx.root / "fuzz/run.sh", "--build", tree, "--work", ctx.tmp / "work",
                 "--seconds", seconds], check=False, timeout=3600, env={"JOBS": ctx.env.get("JOBS", "2")})
    if p.returncode == 77:
        raise common.Skip(p.stdout.strip().splitlines()[-1] if p.stdout.strip() else "fuzz/run.sh skipped")
    if p.returncode != 0:
        # The inputs that found something outlive the run's temporary directory: they are the bug report.
        kept = ctx.build / "fuzz-crashes"
        found = sorted((ctx.tmp / "work" / "crashes").glob("*")) if (ctx.tmp / "work" / "crashes").is_dir() else []
        if found:
            kept.mkdir(parents=True, exist_ok=True)
            for f in found:
                shutil.copy2(f, kept / f.name)
        raise common.MeasureError(f"fuzz/run.sh exited {p.returncode} (a target found a problem, or the build "
                                  f"failed){f'; its inputs are kept in {kept}' if found else ''}:\n"
                                  f"{p.stdout[-4000:]}")
    targets = []
    for m in re.finditer(r"^\s*(fuzz_\w+)\s+(\d+) executions \((\d+)/s\)", p.stdout, re.M):
        targets.append({"target": m[1], "executions": int(m[2]), "per_second": int(m[3])})
    if not targets:
        raise common.MeasureError(f"fuzz/run.sh printed no summary:\n{p.stdout[-3000:]}")
    return {"seconds_each": seconds, "targets": targets, "total": sum(t["executions"] for t in targets)}


def plots(data, env, out):
    fig, ax = common.figure(f"libFuzzer targets, {data['seconds_each']} s each, ASan + UBSan",
                            "target", "executions per second", logy=True)
    ts = data["targets"]
    ax.bar([t["target"] for t in ts], [t["per_second"] for t in ts], color="#4878a8")
    return [(common.save(fig, env, out, "fuzz_rate.png", "one run of each target (no spread: a rate, not a timing claim)"),
             "Executions per second of each fuzz target")]


def _millions(n: int) -> str:
    return f"{common.sig(n / 1e6, 2)} million" if n >= 1e6 else f"{n:,}".replace(",", " ")


def blocks(data):
    rows = [[f"`{t['target']}`", f"{t['executions']:,}".replace(",", " "), f"{t['per_second']:,}".replace(",", " ")]
            for t in data["targets"]]
    return {"table": common.md_table(["target", "executions", "per second"], rows),
            "total": f"{_millions(data['total'])} executions in the report's run ({data['seconds_each']} s per target)"}


def section(data):
    ts = sorted(data["targets"], key=lambda t: t["per_second"])
    return "\n".join([
        f"`fuzz/run.sh --seconds {data['seconds_each']}` builds the targets with clang, libFuzzer, ASan and UBSan and "
        "runs each from `fuzz/corpus/`; the measure fails if any target finds a crash, a leak or a timeout.", "",
        blocks(data)["table"], "",
        f"**Reading.** No target found a problem in {_millions(data['total'])} executions. The slowest target, "
        f"`{ts[0]['target']}`, runs {ts[0]['per_second']} inputs a second; `make fuzz FUZZ_SECONDS=N` runs "
        "longer and merges what it finds into the corpus with `FUZZ_MERGE=1`."])
