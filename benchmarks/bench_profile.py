"""Profile-transcription speed for 1, 3 and 9 scenarios (issue 9).

    python benchmarks/bench_profile.py [--repeat 3] [--scenarios 1 3 9]

1 scenario: the reference problem; 3: K x {0.9, 1.0, 1.1}; 9: problems/robust.yaml's
grid.  Prints the status, IPOPT iterations, solve time (all stages) and the wall
time of the whole design (guess, build, solve, verification), median of the runs.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

from shockopt.config.schema import Problem
from shockopt.jobs.design import design

GRIDS = {
    1: None,
    3: {"grid": {"consistency": [0.9, 1.0, 1.1]}},
    9: {"grid": {"consistency": [0.9, 1.0, 1.1], "pad_stiffness": [0.9, 1.0, 1.1]}},
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenarios", type=int, nargs="*", default=[1, 3, 9])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    for n in args.scenarios:
        pr = Problem(solver={"transcription": "profile"}, scenarios=GRIDS[n])
        walls, solves = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = design(pr, baseline=False)
            walls.append(time.perf_counter() - t0)
            solves.append(r.ocp.solve_time_s)
        worst = max((s["metrics"]["nrmse"] for s in r.scenarios), default=None)
        worst = "-" if worst is None or r.status != "converged" else f"{worst * 100:.2f} %"
        print(
            f"{n} scenario(s): {r.status}, {r.ocp.iterations} iterations, solve "
            f"{statistics.median(solves):.2f} s, design {statistics.median(walls):.2f} s "
            f"(median of {args.repeat}), worst verified nrmse {worst}"
        )


if __name__ == "__main__":
    main()
