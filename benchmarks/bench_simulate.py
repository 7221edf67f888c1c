"""Forward-simulation speed on the reference problem (CVODES, built once, reused).

    python benchmarks/bench_simulate.py [--repeat 7]

Prints the median of several runs: one simulation after the first call, and
100 simulations with different constant gaps.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from shockopt.config.schema import reference_problem
from shockopt.simulation.simulate import Gap, simulate


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    pr = reference_problem().to_domain()
    gap = Gap.constant(1.35e-3)  # an event of about the target's length
    t0 = time.perf_counter()
    simulate(pr, gap)
    first = time.perf_counter() - t0
    one = []
    for _ in range(args.repeat * 10):
        t0 = time.perf_counter()
        simulate(pr, gap)
        one.append(time.perf_counter() - t0)
    gaps = np.linspace(0.8e-3, 1.6e-3, 100)
    hundred = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        for h in gaps:
            simulate(pr, Gap.constant(h))
        hundred.append(time.perf_counter() - t0)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    print(f"first call (builds CVODES): {first * 1e3:.1f} ms")
    print(f"one simulation, median of {len(one)}: {statistics.median(one) * 1e3:.2f} ms")
    print(
        f"100 simulations (gaps 0.8-1.6 mm), median of {args.repeat}: "
        f"{statistics.median(hundred):.3f} s"
    )


if __name__ == "__main__":
    main()
