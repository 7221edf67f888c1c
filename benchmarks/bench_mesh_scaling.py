"""Cost per IPOPT iteration of the time transcription against the mesh (issue 10).

    python benchmarks/bench_mesh_scaling.py [--meshes 50 100 200 400 800 1600] [--iters 30]

For each mesh: the reference problem's NLP is built (timed), then solved from the
default initial guess for a fixed number of iterations (IPOPT's iteration limit), and
the time per iteration is the solve time over the iterations done.  Median of
``--repeat`` runs.  Linear scaling shows as a constant last column (time per
iteration per interval).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

from shockopt.config.schema import Problem
from shockopt.optimal.strategy import first_start
from shockopt.optimal.transcriptions import transcribe


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", type=int, nargs="*", default=[50, 100, 200, 400, 800, 1600])
    ap.add_argument("--iters", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    print("| intervals | NLP variables | build [s] | iterations | per iteration [ms] | "
          "per iteration and interval [us] |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|")
    for n in args.meshes:
        pr = Problem(solver={"intervals": n}).to_domain()
        builds, per_it, its = [], [], 0
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            tr = transcribe(pr)
            builds.append(time.perf_counter() - t0)
            guess = tr.guess_from(pr, first_start(pr))
            res = tr.solve(guess, max_iter=args.iters)
            its = res.iterations
            per_it.append(res.solve_time_s / max(its, 1))
        ms = statistics.median(per_it) * 1e3
        print(f"| {n} | {tr.nlp['x'].numel()} | {statistics.median(builds):.2f} | {its} | "
              f"{ms:.1f} | {ms * 1e3 / n:.0f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
