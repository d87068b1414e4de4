#!/usr/bin/env python3
"""Wall time of two aeroid binaries on one command, in alternation (issue 19).

The machine's speed drifts by 10 % within an hour, so two binaries are compared only in runs
interleaved in the same minutes: A B, B A, A B, ... (the order flips each round so that
neither always runs second). Prints the fastest and the median process wall of each.

    python3 crates/bench/alternate.py OLD_BINARY NEW_BINARY [--rounds 40] [-- run CAMPAIGN ...]

The command defaults to ``run configs/campaigns/table1.toml --quiet``, run from the workspace
root. Not part of ``cargo test``.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=40)
    argv = sys.argv[1:]
    cut = argv.index("--") if "--" in argv else len(argv)
    o = ap.parse_args(argv[:cut])
    args = argv[cut + 1:] or ["run", "configs/campaigns/table1.toml", "--quiet"]
    times = {o.a: [], o.b: []}
    for i in range(o.rounds):
        for binary in (o.a, o.b) if i % 2 == 0 else (o.b, o.a):
            t0 = time.perf_counter()
            subprocess.run([binary] + args, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            times[binary].append(time.perf_counter() - t0)
    for binary in (o.a, o.b):
        v = sorted(times[binary])
        print(f"{binary}: fastest {v[0] * 1e3:.2f} ms, median {statistics.median(v) * 1e3:.2f} ms "
              f"({len(v)} runs)")
    print("load average (1, 5, 15 min): %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
