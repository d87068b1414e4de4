#!/usr/bin/env python3
"""Interleaved process timing of several binaries running the same command.

    python3 crates/bench/interleave.py ROUNDS BINARY... -- ARGS...

Each round runs every binary once, in the order given, with ARGS (from the repository's root,
output discarded); the rounds alternate the binaries so that a change of the machine's speed
(it is virtual and drifts by 10 % or more within minutes) falls on all of them alike. Prints
per binary the median process wall time (with the 10th and 90th percentiles) and the median
CPU time (user + system, of the process and its threads), in ms. Used for the issue-19
figures of docs/PERFORMANCE.md, e.g.

    python3 crates/bench/interleave.py 100 OLD/aeroid NEW/aeroid -- run configs/campaigns/table1.toml --quiet
"""
import os
import resource
import statistics
import subprocess
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def main():
    args = sys.argv[1:]
    if len(args) < 3 or "--" not in args:
        raise SystemExit(__doc__)
    rounds = int(args[0])
    split = args.index("--")
    binaries, rest = args[1:split], args[split + 1:]
    wall = {b: [] for b in binaries}
    cpu = {b: [] for b in binaries}
    for _ in range(rounds):
        for b in binaries:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([b] + rest, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           cwd=ROOT, check=False)
            t1 = time.perf_counter()
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            wall[b].append((t1 - t0) * 1e3)
            cpu[b].append((after.ru_utime - before.ru_utime
                           + after.ru_stime - before.ru_stime) * 1e3)
    for b in binaries:
        w = sorted(wall[b])
        print(f"{b}: wall median {statistics.median(w):.2f} ms "
              f"(p10 {w[len(w) // 10]:.2f}, p90 {w[9 * len(w) // 10]:.2f}), "
              f"cpu median {statistics.median(cpu[b]):.2f} ms")


if __name__ == "__main__":
    main()
