"""Optimal-design speed and mesh scaling on the reference problem.

    python benchmarks/bench_design.py [--repeat 5] [--meshes 50 100 200 400 800]

Solve time = IPOPT wall time of all stages (coarse and fine mesh), the same
figure summary.json reports; build = NLP construction and the initial guess.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

from shockopt.config.schema import reference_problem
from shockopt.jobs.design import verify
from shockopt.optimal.strategy import solve_optimal


def run(problem):
    t0 = time.perf_counter()
    res, _ = solve_optimal(problem)
    wall = time.perf_counter() - t0
    ver = verify(problem, res)
    return res, wall, ver.metrics["nrmse"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--meshes", type=int, nargs="*", default=[50, 100, 200, 400, 800])
    args = ap.parse_args()
    ref = reference_problem().to_domain()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    solves, walls = [], []
    for _ in range(args.repeat):
        res, wall, nrmse = run(ref)
        solves.append(res.solve_time_s)
        walls.append(wall)
    print(
        f"reference, {ref.solver.intervals} intervals: IPOPT solve median of {args.repeat} "
        f"{statistics.median(solves):.2f} s (wall incl. build {statistics.median(walls):.2f} s), "
        f"{res.iterations} iterations, verified nrmse {nrmse * 100:.2f} %"
    )
    print("| intervals | iterations | solve time [s] | wall [s] | verified nrmse [%] |")
    print("|---:|---:|---:|---:|---:|")
    for n in args.meshes:
        pr = ref.with_solver(intervals=n)
        res, wall, nrmse = run(pr)
        print(
            f"| {n} | {res.iterations} | {res.solve_time_s:.2f} | {wall:.2f} | "
            f"{nrmse * 100:.3f} | {res.status}"
        )


if __name__ == "__main__":
    main()
