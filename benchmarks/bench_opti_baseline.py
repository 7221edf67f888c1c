"""shockopt's reference design against a plain CasADi Opti transcription (issue 10).

    python benchmarks/bench_opti_baseline.py [--repeat 5]

The baseline is what model.md measured: Radau degree 3 on 100 equal intervals over the
target's duration, a piecewise-constant ln h, the muzzle force matched (nrmse^2 by the
collocation quadrature), the gap bounds, the stroke and pressure limits at every point,
V(T) = 0, IPOPT with its defaults (MUMPS), started from the same constant-gap simulation
as shockopt.  Its dynamics are shockopt's own model (``model_function``): the same
equations, no second copy.  Both designs are verified the same way: the part h(s)
machined from h(t), simulated.  Prints the median solve time (IPOPT's wall time), the
iterations and the verified nrmse of each, side by side.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import casadi as ca
import numpy as np

from shockopt.config.schema import reference_problem
from shockopt.jobs.design import verify
from shockopt.optimal.base import OcpResult
from shockopt.optimal.collocation import collocation_coefficients
from shockopt.optimal.strategy import duration_matched_gap, solve_optimal
from shockopt.physics.model import closing_speed, model_function, stroke
from shockopt.simulation.simulate import Gap, simulate

N, DEG = 100, 3


def opti_design(problem, limits: bool = True):
    """(solve time [s], iterations, status, t, x, h) of the plain Opti transcription;
    ``limits``: the stroke and pressure limits at every point (model.md's had none)."""
    d, m, curve = problem.design, problem.model, problem.curve
    D, peak, p = curve.duration, curve.peak, m.param_vector()
    model = model_function(m.shock, "contact")
    NX, SCALES, initial_state = m.shock.nx, m.shock.scales, m.shock.initial_state
    tau = np.array([0.0, *ca.collocation_points(DEG, "radau")])
    C, B = radau_matrices(tau)
    h0 = duration_matched_gap(problem)
    sim = simulate(problem, Gap.constant(h0))
    dt = D / N
    opti = ca.Opti()
    X = opti.variable(NX, N * DEG + 1)  # scaled states at the interval starts and points
    L = opti.variable(1, N)  # ln(h / 1 mm) on each interval
    opti.subject_to(X[:, 0] == initial_state(m.param_vector()) / SCALES)
    fit = 0
    for k in range(N):
        Z = X[:, k * DEG : k * DEG + DEG + 1]
        h = ca.exp(L[k]) * 1e-3
        for j in range(1, DEG + 1):
            x = Z[:, j] * SCALES
            xdot, F_n, _, dp, _, _ = model(x, h, p)
            opti.subject_to(ca.mtimes(Z, C[:, j]) / dt == xdot / SCALES)
            tj = (k + tau[j]) * dt
            fit += B[j] * dt * ((F_n - float(curve.force(np.array([tj]))[0])) / peak) ** 2
            if limits:
                opti.subject_to(stroke(x) <= d.stroke_limit)
                opti.subject_to(dp <= d.pressure_limit)
    opti.subject_to(closing_speed(X[:, -1] * SCALES) == 0)
    opti.subject_to(opti.bounded(np.log(d.gap_min / 1e-3), L, np.log(d.gap_max / 1e-3)))
    opti.minimize(fit / D)
    t_grid = np.array([(k + tau[j]) * dt for k in range(N) for j in range(DEG)] + [D])
    for i in range(NX):
        opti.set_initial(X[i, :], np.interp(t_grid, sim.t, sim.x[:, i]) / SCALES[i])
    opti.set_initial(L, np.log(h0 / 1e-3))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    t0 = time.perf_counter()  # the solve's wall time, as shockopt reports its own
    try:
        sol = opti.solve()
        status = "converged"
    except RuntimeError:
        sol, status = opti.debug, "failed"
    elapsed = time.perf_counter() - t0
    st = opti.stats()
    h_grid = np.repeat(np.exp(sol.value(L)) * 1e-3, DEG)
    x = (sol.value(X).T * SCALES)[:-1]
    return elapsed, st["iter_count"], status, t_grid[:-1], x, h_grid


def radau_matrices(tau):
    """(C, B): C[r, j] the derivative of Lagrange basis r at point j, B[r] its quadrature
    weight over the interval (the collocation's own, ``collocation_coefficients``, with
    the interval start's column and weight, 0, in place)."""
    Cp, _, Bp = collocation_coefficients(tau)
    C = np.zeros((len(tau), len(tau)))
    C[:, 1:] = Cp
    return C, np.concatenate([[0.0], Bp])


def verified(problem, t, x, h):
    """The part machined from the gap history h(t) along x(t), simulated as shockopt
    verifies its own (``jobs.design.verify``)."""
    e = np.zeros(0)
    res = OcpResult("converged", "", 0, 0.0, 0.0, 0.0, t, x, h, e, e, e, e, e, {}, e, [])
    return verify(problem, res)


def verified_nrmse(problem, t, x, h) -> float:
    return verified(problem, t, x, h).metrics["nrmse"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    pr = reference_problem().to_domain()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    times = {"shockopt": [], "limits": [], "free": []}
    for _ in range(args.repeat):
        res, _ = solve_optimal(pr)
        times["shockopt"].append(res.solve_time_s)
        runs = {"limits": opti_design(pr, True), "free": opti_design(pr, False)}
        for k, run in runs.items():
            times[k].append(run[0])
    med = {k: statistics.median(v) for k, v in times.items()}
    print("| transcription | status | iterations | solve [s] (median) | verified nrmse [%] |")
    print("|---|---|---:|---:|---:|")
    fit = verify(pr, res).metrics["nrmse"] * 100
    print(f"| shockopt (coarse 40, then 100 intervals; all its limits) | {res.status} | "
          f"{res.iterations} | {med['shockopt']:.2f} | {fit:.2f} |")  # fmt: skip
    for k, label in (("limits", "stroke and pressure limits"), ("free", "no path limits")):
        run = runs[k]
        print(f"| plain Opti, 100 intervals, {label} | {run[2]} | {run[1]} | {med[k]:.2f} | "
              f"{verified_nrmse(pr, *run[3:]) * 100:.2f} |")  # fmt: skip
    for k in ("limits", "free"):
        print(f"shockopt is {med[k] / med['shockopt']:.2f}x faster than the plain Opti ({k})")


if __name__ == "__main__":
    main()
