#!/usr/bin/env python3
"""Samples a process's resident set (VmRSS in /proc/PID/status) until it exits.

    rss_sampler.py PID OUT.tsv [PERIOD_S]

Writes `epoch_s<TAB>vmrss_kib` lines (wall-clock seconds, so the caller can place its own events on the
same axis), flushed after each sample. Ends when the process is gone or a zombie (no VmRSS any more).
"""
import re
import sys
import time


def main():
    if len(sys.argv) not in (3, 4):
        sys.stderr.write(__doc__)
        return 2
    pid, out = int(sys.argv[1]), sys.argv[2]
    period = float(sys.argv[3]) if len(sys.argv) == 4 else 0.1
    pattern = re.compile(r"^VmRSS:\s+(\d+) kB", re.M)
    with open(out, "w") as f:
        f.write("# epoch_s\tvmrss_kib\n")
        while True:
            try:
                with open(f"/proc/{pid}/status") as s:
                    m = pattern.search(s.read())
            except OSError:
                break
            if not m:
                break
            f.write(f"{time.time():.3f}\t{m.group(1)}\n")
            f.flush()
            time.sleep(period)
    return 0


if __name__ == "__main__":
    sys.exit(main())
