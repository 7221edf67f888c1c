"""The shared-part SQP's Jacobian, as CasADi would choose its mode and in reverse mode
(issue 42).

    python benchmarks/bench_shooting_jacobian.py [--repeat 3] [--only robust yield]

At the shipped part of ``problems/robust.yaml`` (nine events) and of ``problems/yield.yaml``
(25 events), with the paths the SQP takes as rows there (within PATH_MARGIN of their
limits): the time of one evaluation of the NLP's Jacobian (the objective's gradient and
the rows' Jacobian) with CasADi's own choice of mode, and with the events' derivatives
taken in reverse mode (shooting.AD_WEIGHT: one CVODES adjoint sweep per row of an
event), median of the runs; and how far each is from the same Jacobian with CVODES at
rtol 1e-10 (the largest error of a row relative to its largest entry).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ("robust", "yield")


def jacobian(name: str, mode: str, tight: bool, repeat: int) -> tuple[float, np.ndarray]:
    """(median seconds, the Jacobian [gradient; rows]) at the shipped part of ``name``."""
    import casadi as ca

    import shockopt.optimal.shooting as shooting
    from shockopt.config.schema import load_problem
    from shockopt.optimal.formulation import Formulation

    if tight:
        shooting.RTOL, shooting.ATOL = 1e-10, 1e-13
        shooting.ADJOINT_OPTIONS = {"quad_err_con": True, "abstol": 1e-13}
        shooting.YIELD_ADJOINT_OPTIONS = shooting.ADJOINT_OPTIONS
    pr = load_problem(ROOT / "problems" / f"{name}.yaml").to_domain()
    f = Formulation.of(pr)
    tr = shooting.ProfileShooting(f, pr.solver)
    part = ROOT / "results" / name / "design" / "profile.csv"
    table = np.loadtxt(part, delimiter=",", skiprows=1)
    c = tr.spline.fit(table[:, 0], table[:, 1], *tr.ln_bounds)
    S = len(f.scenarios)
    P = np.array([f.scaled(k, pr.model.impact_velocity) for k in f.free])
    start, active = tr.prepared(P, c)  # as the solve starts from that part
    nlp = tr._nlp(start, active, shooting.SQP_SCALE)[0]
    if mode == "reverse":
        nlp = shooting._reverse_mode(nlp)
    w = nlp["x"]
    Ps = [P[f.free.index(k)] for k in tr.shared]
    Pi = [P[f.free.index(k)] for _ in range(S) for k in tr.per_shot]
    x0 = np.concatenate([c, Ps, Pi, [1.0] * (2 if tr.worst else 1)])  # (t, z)
    J = ca.Function("J", [w], [ca.vertcat(ca.gradient(nlp["f"], w).T, ca.jacobian(nlp["g"], w))])
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = np.asarray(J(x0))
        times.append(time.perf_counter() - t)
    print(f"  {len(active)} path rows, {nlp['g'].shape[0]} rows, {w.shape[0]} variables")
    return statistics.median(times), out


def child(name: str, mode: str, tight: bool, repeat: int) -> None:
    seconds, J = jacobian(name, mode, tight, repeat)
    np.save(f"/tmp/bench_jac_{name}_{mode}_{int(tight)}.npy", J)
    print(f"{seconds:.6f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(PROBLEMS))
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        name, mode, tight, repeat = args.child
        return child(name, mode, tight == "1", int(repeat))
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    for name in args.only:
        runs = {}
        for mode, tight, repeat in (("reverse", 1, 1), ("auto", 0, args.repeat),
                                    ("reverse", 0, args.repeat)):  # fmt: skip
            done = subprocess.run(
                [sys.executable, __file__, "--child", name, mode, str(tight), str(repeat)],
                check=True, capture_output=True, text=True,
            )  # fmt: skip
            runs[(mode, tight)] = float(done.stdout.split()[-1])
            if tight:
                print(f"{name}:{done.stdout.splitlines()[0]}")
        ref = np.load(f"/tmp/bench_jac_{name}_reverse_1.npy")
        for mode in ("auto", "reverse"):
            J = np.load(f"/tmp/bench_jac_{name}_{mode}_0.npy")
            scale = np.maximum(np.abs(ref).max(axis=1), 1e-300)
            err = np.abs(J - ref).max(axis=1) / scale
            print(
                f"  {mode:8s} {runs[(mode, 0)]:.2f} s a Jacobian (median of {args.repeat}); "
                f"error against rtol 1e-10: median {np.median(err):.1e}, largest {err.max():.1e}"
            )


if __name__ == "__main__":
    main()
