"""FATROP against IPOPT on the time transcription's own NLP (issue 30).

    python benchmarks/bench_fatrop.py [--repeat 5] [--intervals 100]

FATROP (shipped in CasADi's wheel) solves an optimal control problem by a Riccati
recursion over its stages; it needs the variables in stage order (x0, u0, x1, u1, ...,
xN) and, per stage, the gap-closing rows x_{k+1} - F(x_k, u_k) before the stage's other
rows.  This script takes the reference problem's fine-mesh NLP exactly as shockopt builds
it (``TimeCollocation.nlp``: the same model function, limits, taper and end conditions),
permutes its variables and rows into that order and hands the same NLP to FATROP (manual
structure: state = the interval's start values, control = its collocation values and its
ln h rate; the path rows are the collocation equations, limits, gap rate and taper) and
to IPOPT with shockopt's own options.  Both start from the same constant-gap guess.

Prints, per solver: the median wall time of a solve (after one solve that builds it),
its iterations, the time per iteration and the objective reached.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import casadi as ca
import numpy as np

from shockopt.config.schema import reference_problem
from shockopt.optimal.collocation import IPOPT_DEFAULTS, IPOPT_TIME
from shockopt.optimal.strategy import first_start
from shockopt.optimal.transcriptions import transcribe


def stage_order(tr):
    """(variable permutation, row permutation, ng per stage) of a TimeCollocation."""
    N, deg, nz = tr.N, tr.deg, tr.nz
    iXk = np.arange(nz * N).reshape(N, nz)
    iXc = nz * N + np.arange(nz * deg * N).reshape(N, nz * deg)
    iU = nz * (deg + 1) * N + np.arange(N)
    iXN = nz * (deg + 1) * N + N + np.arange(nz)
    perm = [i for k in range(N) for i in (*iXk[k], *iXc[k], iU[k])] + list(iXN)
    blocks, offset = {}, 0
    for name, count in tr.g_names:
        blocks.setdefault(name, []).append((offset, count))
        offset += count
    stages = [[] for _ in range(N)]
    dynamics, terminal = [[] for _ in range(N)], []
    for name, parts in blocks.items():
        for start, count in parts:
            rows = np.arange(start, start + count)
            if name == "continuity":
                for k, r in enumerate(np.split(rows, N)):
                    dynamics[k] += list(r)
            elif name == "initial state":
                stages[0] += list(rows)
            elif count % N == 0 and not name.startswith("final"):
                for k, r in enumerate(np.split(rows, N)):
                    stages[k] += list(r)
            else:
                terminal += list(rows)
    rows = [r for k in range(N) for r in (*dynamics[k], *stages[k])] + terminal
    assert sorted(rows) == list(range(offset)) and sorted(perm) == list(range(len(perm)))
    return np.array(perm), np.array(rows), [len(s) for s in stages] + [len(terminal)]


def solvers(tr):
    """{name: (solver, permutation of x, permutation of g)} for the same NLP."""
    nlp = tr.nlp
    perm, rows, ng = stage_order(tr)
    w = ca.MX.sym("w", len(perm))
    p = ca.MX.sym("p", nlp["p"].shape[0])
    f_g = ca.Function("f_g", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    f, g = f_g(w[np.argsort(perm).tolist()], p)
    staged = {"x": w, "p": p, "f": f, "g": g[rows.tolist()]}
    N, nz, deg = tr.N, tr.nz, tr.deg
    fatrop_opts = {
        "structure_detection": "manual",
        **{"N": N, "nx": [nz] * (N + 1), "nu": [nz * deg + 1] * N + [0], "ng": ng},
        "equality": [bool(e) for e in tr.lbg[rows] == tr.ubg[rows]],
        "expand": False,
        "print_time": False,
        "fatrop.print_level": 0,
        "fatrop.tol": tr.solver.tol,
    }
    ipopt_opts = {**IPOPT_DEFAULTS, **IPOPT_TIME, "ipopt.print_level": 0}
    ipopt_opts["ipopt.tol"] = tr.solver.tol
    return {
        "IPOPT (shockopt's options)": (ca.nlpsol("ip", "ipopt", nlp, ipopt_opts), None, None),
        "FATROP (stage order)": (ca.nlpsol("fa", "fatrop", staged, fatrop_opts), perm, rows),
    }


def run(tr, solver, perm, rows, x0, repeat):
    args = {"x0": x0, "p": np.append(tr.Ft, 1.0), "lbx": tr.lbx, "ubx": tr.ubx}
    args.update(lbg=tr.lbg, ubg=tr.ubg)
    if perm is not None:
        args.update(x0=x0[perm], lbx=tr.lbx[perm], ubx=tr.ubx[perm])
        args.update(lbg=tr.lbg[rows], ubg=tr.ubg[rows])
    times = []
    for _ in range(repeat + 1):  # the first solve builds what the solver caches
        t0 = time.perf_counter()
        sol = solver(**args)
        times.append(time.perf_counter() - t0)
    st = solver.stats()
    status = f"{st['return_status']} (success: {st['success']})"
    return statistics.median(times[1:]), st["iter_count"], status, float(sol["f"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--intervals", type=int, default=100)
    a = ap.parse_args()
    pr = reference_problem().to_domain().with_solver(intervals=a.intervals)
    tr = transcribe(pr)
    x0 = tr.pack(tr.guess_from(pr, first_start(pr)))
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    size = f"{tr.nlp['x'].numel()} variables, {tr.nlp['g'].numel()} rows"
    print(f"machine: {machine}, CasADi {ca.__version__}; reference, {tr.N} intervals, {size}")
    print("| solver | status | iterations | solve [s] (median) | per iteration [ms] | objective |")
    print("|---|---|---:|---:|---:|---:|")
    for name, (solver, perm, rows) in solvers(tr).items():
        t, it, status, f = run(tr, solver, perm, rows, x0, a.repeat)
        print(f"| {name} | {status} | {it} | {t:.2f} | {1e3 * t / max(it, 1):.1f} | {f:.6e} |")


if __name__ == "__main__":
    main()
