#!/usr/bin/env python3
"""Paired timing of aeroid's Table 1 against the NumPy/SciPy baseline (issue 19).

Runs, interleaved in one session so that both see the same machine load:

* the baseline, ``baseline/pipeline.py`` (nonlinear 3-DOF RK4 at 100 Hz with an FBW-like
  law and QR least squares of two equations for the twelve cases of Table 1), with NumPy
  and SciPy from a virtual environment this script makes (``--venv``, default
  ``target/numpy-venv`` under the workspace) on its first run;
* ``aeroid run configs/campaigns/table1.toml --quiet`` (the release binary, built by this
  script unless ``--no-build``): the same twelve cases simulated, identified *and* validated
  against CCAR-60 with the project's quality checks, one seed.

For each it reports the median of the process wall times (the command from start to exit,
interpreter start-up and imports included for Python), the CPU time of the process (user +
system, from ``getrusage`` of the children), and for the baseline also the time its own
``time.perf_counter`` gives for the twelve cases alone (without start-up, imports and the
trim). The ratios printed are baseline / aeroid: ``process`` compares process wall with
process wall; ``cases`` compares the baseline's twelve cases alone with aeroid's whole
process, the comparison least favourable to aeroid.

Not part of ``cargo test``: it needs the network once (pip) and takes about a minute per
baseline run on a busy 2-core machine. Usage (from the workspace root)::

    python3 crates/bench/paired_timing.py [--rounds 5] [--aeroid-runs 20] [--json]
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def run_timed(cmd, cwd):
    """Runs cmd; returns (wall seconds, cpu seconds, stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out


def ensure_venv(venv):
    python = os.path.join(venv, "bin", "python")
    probe = [python, "-c", "import numpy, scipy"]
    if os.path.exists(python) and subprocess.run(probe, capture_output=True).returncode == 0:
        return python
    print(f"making {venv} with numpy and scipy ...", file=sys.stderr)
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    subprocess.run([python, "-m", "pip", "install", "-q", "numpy", "scipy"], check=True)
    return python


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5,
                    help="baseline runs; each is followed by --aeroid-runs aeroid runs")
    ap.add_argument("--aeroid-runs", type=int, default=20)
    ap.add_argument("--venv", default=os.path.join(ROOT, "target", "numpy-venv"))
    ap.add_argument("--no-build", action="store_true",
                    help="use the existing release binary")
    ap.add_argument("--binary", help="time this aeroid binary instead (implies --no-build)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    aeroid = args.binary or os.path.join(target, "release", "aeroid")
    if not (args.no_build or args.binary):
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "aeroid"], cwd=ROOT,
                       check=True)
    python = ensure_venv(args.venv)
    baseline = [python, os.path.join(HERE, "baseline", "pipeline.py"), "--json"]
    campaign = [aeroid, "run", "configs/campaigns/table1.toml", "--quiet"]
    run_timed(campaign, ROOT)  # warm the file cache

    b_wall, b_cpu, b_cases, a_wall, a_cpu = [], [], [], [], []
    for _ in range(args.rounds):
        wall, cpu, out = run_timed(baseline, ROOT)
        b_wall.append(wall)
        b_cpu.append(cpu)
        b_cases.append(json.loads(out)["seconds"])
        for _ in range(args.aeroid_runs):
            wall, cpu, _ = run_timed(campaign, ROOT)
            a_wall.append(wall)
            a_cpu.append(cpu)

    med = statistics.median
    result = {
        "rounds": args.rounds,
        "aeroid_runs": len(a_wall),
        "baseline_process_wall_s": med(b_wall),
        "baseline_process_cpu_s": med(b_cpu),
        "baseline_cases_s": med(b_cases),
        "aeroid_process_wall_s": med(a_wall),
        "aeroid_process_cpu_s": med(a_cpu),
        "ratio_process_wall": med(b_wall) / med(a_wall),
        "ratio_process_cpu": med(b_cpu) / med(a_cpu),
        "ratio_cases_to_aeroid_process": med(b_cases) / med(a_wall),
        "load_average": os.getloadavg(),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"baseline (NumPy/SciPy), {args.rounds} runs: process {med(b_wall) * 1e3:.0f} ms wall, "
          f"{med(b_cpu) * 1e3:.0f} ms CPU; its 12 cases alone {med(b_cases) * 1e3:.0f} ms")
    print(f"aeroid run table1 --quiet, {len(a_wall)} runs: process {med(a_wall) * 1e3:.1f} ms wall, "
          f"{med(a_cpu) * 1e3:.1f} ms CPU")
    print(f"baseline / aeroid: process wall {result['ratio_process_wall']:.0f}x, "
          f"CPU {result['ratio_process_cpu']:.0f}x, "
          f"baseline cases alone / aeroid process {result['ratio_cases_to_aeroid_process']:.0f}x")
    print("load average (1, 5, 15 min): %.2f %.2f %.2f" % result["load_average"])


if __name__ == "__main__":
    main()
