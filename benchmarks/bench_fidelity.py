"""What the physics beyond the paper costs a design (docs/model.md, "Beyond the paper").

    python benchmarks/bench_fidelity.py [--repeat 3]

The reference problem designed on the paper's model and on the machine's
(problems/machine.yaml: kinetic loss 1.5, a compressible 120 mm column of 1.6 GPa oil),
side by side, with both transcriptions: the median over ``--repeat`` designs of the
whole design (build, stages, verification) and of IPOPT's own solve time, each run in a
fresh process (the first solve builds the solver: that is what a user waits for).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

ONE = """
import json, sys, time
import shockopt
from shockopt.config.schema import load_problem
problem = load_problem(sys.argv[1])
update = {"solver": problem.solver.model_copy(update={"transcription": sys.argv[2]})}
if sys.argv[2] == "profile":  # its own default: no taper limit (the time one's is 0.5)
    update["design"] = problem.design.model_copy(update={"taper_limit": None})
problem = problem.model_copy(update=update)
t0 = time.perf_counter()
r = shockopt.design(problem, baseline=False)
print(json.dumps({"design_s": time.perf_counter() - t0, "solve_s": r.ocp.solve_time_s,
                  "iterations": r.ocp.iterations, "status": r.status,
                  "predicted": r.ocp.fit_nrmse, "verified": r.verified.metrics["nrmse"]}))
"""


def one_design(problem: str, transcription: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", ONE, problem, transcription],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(
        f"{platform.node()}: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores; median of {args.repeat} fresh processes"
    )
    for transcription in ("time", "profile"):
        base = None
        for problem in ("problems/reference.yaml", "problems/machine.yaml"):
            runs = [one_design(problem, transcription) for _ in range(args.repeat)]
            design = statistics.median(r["design_s"] for r in runs)
            solve = statistics.median(r["solve_s"] for r in runs)
            r = runs[0]
            base = base or design
            print(
                f"{transcription:7s} {Path(problem).stem:9s} design {design:6.2f} s "
                f"(x{design / base:.2f}), IPOPT {solve:6.2f} s, {r['iterations']} iterations, "
                f"{r['status']}, predicted {r['predicted'] * 100:.2f} %, verified "
                f"{r['verified'] * 100:.2f} %"
            )


if __name__ == "__main__":
    main()
