"""Speed of the tolerance analysis of the reference part (problems/tolerance.yaml).

    python benchmarks/bench_tolerance.py [--repeat 3] [--samples 2000]

1. The whole command (``shockopt tolerance``: imports, cluster start, the samples, the
   sensitivities, the operating chart, the plots), wall time of a subprocess.
2. The samples alone (no operating chart; the sensitivities, about 30 runs, still run
   beside them), cluster start and stop included, on 1 and 2 local workers: the scaling.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "problems" / "tolerance.yaml"
PART = ROOT / "results" / "reference" / "design" / "profile.csv"


def command(samples: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        args = ["tolerance", str(PROBLEM), "--profile", str(PART), "--samples", str(samples)]
        t = time.perf_counter()
        subprocess.run([shutil.which("shockopt"), *args, "--out", out], check=True,
                       capture_output=True)  # fmt: skip
        return time.perf_counter() - t


def samples_alone(samples: int, workers: int) -> float:
    import numpy as np

    from shockopt.config.schema import load_problem
    from shockopt.jobs.tolerance import run_tolerance
    from shockopt.physics.shaft import Profile

    pr = load_problem(PROBLEM)
    spec = pr.tolerances.model_copy(update={"operating_chart": None, "samples": samples})
    pr = pr.model_copy(update={"tolerances": spec})
    table = np.loadtxt(PART, delimiter=",", skiprows=1)  # stroke_m, gap_m, ...
    part = Profile(table[:, 0], table[:, 1], reached_m=float(table[-1, 0]))
    t = time.perf_counter()
    run_tolerance(pr, part, workers=workers)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=2000)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}; {args.samples} samples")  # fmt: skip
    walls = [command(args.samples) for _ in range(args.repeat)]
    print(f"shockopt tolerance (whole command): median {statistics.median(walls):.2f} s "
          f"(min {min(walls):.2f}, max {max(walls):.2f})")  # fmt: skip
    for workers in (1, 2):
        runs = [samples_alone(args.samples, workers) for _ in range(args.repeat)]
        med, lo, hi = statistics.median(runs), min(runs), max(runs)
        print(f"samples alone, {workers} worker(s), cluster start included: median "
              f"{med:.2f} s (min {lo:.2f}, max {hi:.2f})")  # fmt: skip


if __name__ == "__main__":
    main()
