#!/usr/bin/env python3
"""Identification time per sample by record length, two builds of the `estimate_scale`
example in alternation (issue 19: "identification linear in record length").

Each round runs both binaries (the order flips each round) on each record length; a run
makes the record once and times `ident_ls::estimate` on it several times. The first call of
a process (FFT plans, fresh pages) is dropped; the median of the others is printed, in ns per
sample, with the fastest.

    cargo build --release -p aeroid-bench --example estimate_scale   # each build, then copy it
    python3 crates/bench/scale_pair.py OLD_EXAMPLE NEW_EXAMPLE [--rounds 3] [--cli-allocator]

``--cli-allocator`` runs both with the malloc settings the ``aeroid`` binary makes at start-up
(read from ``crates/cli/src/alloc.rs`` and passed as ``GLIBC_TUNABLES``): the example alone
runs with glibc's defaults, as a program using ``ident_ls`` as a library would, while
``aeroid identify`` estimates on its main thread with the binary's settings.

Not part of ``cargo test``.
"""
import argparse
import os
import re
import statistics
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ALLOC_RS = os.path.join(HERE, "..", "cli", "src", "alloc.rs")

# record length -> timed calls per process (the first is dropped)
LENGTHS = {10_000: 40, 100_000: 12, 1_000_000: 4, 10_000_000: 3}


def cli_tunables():
    """``GLIBC_TUNABLES`` equal to the ``mallopt`` settings of ``crates/cli/src/alloc.rs``."""
    src = open(ALLOC_RS).read()
    names = {"MMAP_THRESHOLD_BYTES": "mmap_threshold", "TRIM_THRESHOLD_BYTES": "trim_threshold",
             "TOP_PAD_BYTES": "top_pad"}
    parts = []
    for const, tunable in names.items():
        m = re.search(rf"const {const}: i32 = ([^;]+);", src)
        if m is None:
            raise SystemExit(f"{ALLOC_RS}: no `const {const}: i32 = ...;`")
        expr = m.group(1).strip().replace("i32::MAX", str(2**31 - 1))
        m2 = re.fullmatch(r"(\d+)(?:\s*<<\s*(\d+))?", expr)
        if m2 is None:
            raise SystemExit(f"{ALLOC_RS}: {const} = {expr}: expected N or N << K")
        value = int(m2.group(1)) << int(m2.group(2) or 0)
        parts.append(f"glibc.malloc.{tunable}={value}")
    return ":".join(parts)


def calls(binary, n, repeats, env=None):
    out = subprocess.run([binary, str(n), str(repeats)], check=True, capture_output=True,
                         text=True, env=env).stdout
    ns = [float(m) for m in re.findall(r"([0-9.]+) ns per sample", out)]
    return ns[1:]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cli-allocator", action="store_true",
                    help="run with the aeroid binary's malloc settings (crates/cli/src/alloc.rs)")
    o = ap.parse_args()
    env = None
    if o.cli_allocator:
        env = dict(os.environ, GLIBC_TUNABLES=cli_tunables())
        print(f"GLIBC_TUNABLES={env['GLIBC_TUNABLES']}")
    times = {(b, n): [] for b in (o.a, o.b) for n in LENGTHS}
    for i in range(o.rounds):
        for n, repeats in LENGTHS.items():
            for binary in (o.a, o.b) if i % 2 == 0 else (o.b, o.a):
                times[(binary, n)] += calls(binary, n, repeats, env)
    print(f"{'samples':>10}  {'A median':>9} {'A best':>7}  {'B median':>9} {'B best':>7}  (ns per sample)")
    for n in LENGTHS:
        a, b = sorted(times[(o.a, n)]), sorted(times[(o.b, n)])
        print(f"{n:>10}  {statistics.median(a):>9.0f} {a[0]:>7.0f}  {statistics.median(b):>9.0f} {b[0]:>7.0f}")
    print(f"A = {o.a}\nB = {o.b}")


if __name__ == "__main__":
    main()
