#!/usr/bin/env python3
"""Identification time per sample by record length, two builds of the `estimate_scale`
example in alternation (issue 19: "identification linear in record length").

Each round runs both binaries (the order flips each round) on each record length; a run
makes the record once and times `ident_ls::estimate` on it several times. The first call of
a process (FFT plans, fresh pages) is dropped; the median of the others is printed, in ns per
sample, with the fastest.

    cargo build --release -p aeroid-bench --example estimate_scale   # each build, then copy it
    python3 crates/bench/scale_pair.py OLD_EXAMPLE NEW_EXAMPLE [--rounds 3]

Not part of ``cargo test``.
"""
import argparse
import re
import statistics
import subprocess

# record length -> timed calls per process (the first is dropped)
LENGTHS = {10_000: 40, 100_000: 12, 1_000_000: 4, 10_000_000: 3}


def calls(binary, n, repeats):
    out = subprocess.run([binary, str(n), str(repeats)], check=True, capture_output=True,
                         text=True).stdout
    ns = [float(m) for m in re.findall(r"([0-9.]+) ns per sample", out)]
    return ns[1:]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=3)
    o = ap.parse_args()
    times = {(b, n): [] for b in (o.a, o.b) for n in LENGTHS}
    for i in range(o.rounds):
        for n, repeats in LENGTHS.items():
            for binary in (o.a, o.b) if i % 2 == 0 else (o.b, o.a):
                times[(binary, n)] += calls(binary, n, repeats)
    print(f"{'samples':>10}  {'A median':>9} {'A best':>7}  {'B median':>9} {'B best':>7}  (ns per sample)")
    for n in LENGTHS:
        a, b = sorted(times[(o.a, n)]), sorted(times[(o.b, n)])
        print(f"{n:>10}  {statistics.median(a):>9.0f} {a[0]:>7.0f}  {statistics.median(b):>9.0f} {b[0]:>7.0f}")
    print(f"A = {o.a}\nB = {o.b}")


if __name__ == "__main__":
    main()
