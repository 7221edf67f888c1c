"""Reliability of the default design over target kinds and meshes (issue 10).

    python benchmarks/bench_targets.py [--meshes 50 100 200 400] [--kinds ...]
                                       [--transcriptions time profile]

The target kinds are the problem files of problems/targets/ and the reference
(breech): half sine, terminal-peak sawtooth, trapezoid, a double exponential and a
noisy measured-looking CSV, each with the reference's impulse (27.5 kN s, which the
impact momentum sets) and the reference values otherwise.  Each is designed with the
default settings at each mesh.  One row per design: status, iterations, solve time,
verified nrmse, the verified damper force at the end time T (the end condition: the
damper stopped, met when at most the policy's end_slack x solver.mesh_tolerance
of the peak), the intervals after the mesh refinement and the stages that did not
converge.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

from shockopt.config.schema import Problem, load_problem, reference_problem
from shockopt.jobs.design import design

FOLDER = Path(__file__).resolve().parent.parent / "problems" / "targets"
KINDS = ["breech", "half_sine", "sawtooth", "trapezoid", "double_exp", "noisy_csv"]


def target_problem(kind: str, transcription: str = "time", intervals: int = 100) -> Problem:
    """The kind's problem file (the reference for 'breech') with the mesh set."""
    pr = reference_problem() if kind == "breech" else load_problem(FOLDER / f"{kind}.yaml")
    solver = pr.solver.model_copy(update={"transcription": transcription, "intervals": intervals})
    return pr.model_copy(update={"solver": solver})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", type=int, nargs="*", default=[50, 100, 200, 400])
    ap.add_argument("--kinds", nargs="*", default=KINDS)
    ap.add_argument("--transcriptions", nargs="*", default=["time", "profile"])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    print("| target | transcription | intervals | status | iterations | solve [s] | "
          "wall [s] | verified nrmse [%] | damper force at T [% of peak] | final intervals | "
          "stages not converged |")  # fmt: skip
    print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---|")
    for kind in args.kinds:
        for tr in args.transcriptions:
            for n in args.meshes:
                t0 = time.perf_counter()
                r = design(target_problem(kind, tr, n), baseline=False)
                wall = time.perf_counter() - t0
                bad = [s.label for s in r.log.failed()]
                fit = r.verified.metrics["nrmse"] * 100 if r.verified else float("nan")
                its, solve = (r.ocp.iterations, r.ocp.solve_time_s) if r.ocp else (0, 0.0)
                end = getattr(r.ocp, "verified_end", None)
                end = "-" if end is None else f"{end * 100:.2f}"
                final = r.log.mesh.final_intervals if r.log.mesh else n
                print(f"| {kind} | {tr} | {n} | {r.status} | {its} | {solve:.2f} | {wall:.2f} | "
                      f"{fit:.2f} | {end} | {final} | {'; '.join(bad) or '-'} |",
                      flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
