"""Profile-transcription speed for 1, 3 and 9 scenarios (issue 9).

    python benchmarks/bench_profile.py [--repeat 3] [--scenarios 1 3 9]

1 scenario: the reference problem (profile transcription); 3: K x {0.9, 1.0, 1.1},
worst case; 9: problems/robust.yaml (K x pad stiffness, worst case, the impact
velocity per shot).  Prints the status, the iterations, the solve time (all stages:
the nominal design, then the shared part by single shooting) and the wall time of
the whole design (guess, build, solve, verification), median of the runs.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

from shockopt.config.schema import Problem, load_problem
from shockopt.jobs.design import design

PROBLEMS = {
    1: lambda: Problem(solver={"transcription": "profile"}),
    3: lambda: Problem(
        solver={"transcription": "profile"},
        scenarios={"grid": {"consistency": [0.9, 1.0, 1.1]}},
    ),
    9: lambda: load_problem(Path(__file__).resolve().parent.parent / "problems" / "robust.yaml"),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenarios", type=int, nargs="*", default=[1, 3, 9])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    for n in args.scenarios:
        pr = PROBLEMS[n]()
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
