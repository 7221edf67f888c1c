"""What building a solver costs, and what CasADi's serialization would save (issue 30).

    python benchmarks/bench_solver_build.py [--repeat 5]

On the reference problem's 100-interval time transcription, each in a fresh CasADi graph:
the NLP's graph (``transcribe``), IPOPT's solver built from it (``nlpsol``: the
derivative graphs), the same solver written with ``Function.save`` and read back with
``Function.load`` (what a cache between runs would do instead of ``nlpsol``), and a
solve from the constant-gap guess with the solver just built (the first) and again with
the same solver (a repeat).  Medians of ``--repeat`` rounds.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time

import casadi as ca
import numpy as np

from shockopt.config.schema import reference_problem
from shockopt.optimal.collocation import IPOPT_DEFAULTS, IPOPT_TIME
from shockopt.optimal.strategy import first_start
from shockopt.optimal.transcriptions import transcribe


def one_round(pr, folder):
    out = {}
    t0 = time.perf_counter()
    tr = transcribe(pr)
    out["NLP graph (transcribe)"] = time.perf_counter() - t0
    opts = {**IPOPT_DEFAULTS, **IPOPT_TIME, "ipopt.print_level": 0, "ipopt.tol": pr.solver.tol}
    t0 = time.perf_counter()
    solver = ca.nlpsol("shock_ocp", "ipopt", tr.nlp, opts)
    out["IPOPT solver (nlpsol)"] = time.perf_counter() - t0
    path = os.path.join(folder, "solver.casadi")
    t0 = time.perf_counter()
    solver.save(path)
    out["save (Function.save)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ca.Function.load(path)
    out["load (Function.load)"] = time.perf_counter() - t0
    args = {"x0": tr.pack(tr.guess_from(pr, first_start(pr))), "p": np.append(tr.Ft, 1.0)}
    args.update(lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    for label in ("first solve", "repeat solve"):
        t0 = time.perf_counter()
        solver(**args)
        out[label] = time.perf_counter() - t0
    out["iterations"] = solver.stats()["iter_count"]
    out["file [MB]"] = os.path.getsize(path) / 1e6
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    pr = reference_problem().to_domain()
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    print(f"machine: {machine}, CasADi {ca.__version__}; median of {a.repeat}")
    with tempfile.TemporaryDirectory() as folder:
        rounds = [one_round(pr, folder) for _ in range(a.repeat)]
    print("| step | median |")
    print("|---|---:|")
    for key in rounds[0]:
        value = statistics.median(r[key] for r in rounds)
        unit = "" if key in ("iterations", "file [MB]") else " s"
        print(f"| {key} | {value:.3f}{unit} |")


if __name__ == "__main__":
    main()
