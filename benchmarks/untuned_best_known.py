"""Faster must not be worse (issue 42): shockopt's designs of ``problems/untuned/`` against
the best part a multi-start plain CasADi Opti search finds for the same problem.

    python benchmarks/untuned_best_known.py --search   # (re)write the best-knowns (slow)
    python benchmarks/untuned_best_known.py            # design each, against them

Both with the taper limit lifted (``design.taper_limit: null``): the plain transcription
has no h(s) to hold it on.  The search is independent of shockopt's solve strategy: one
Radau collocation of degree 3 on 100 equal intervals over the target's duration, ln h
piecewise linear in time, the target matched by the collocation quadrature, the gap's
bounds and rate limit, the stroke and pressure limits at every point, the blocks never
drawing apart, the damper stopped at the end (closing speed at most the smoothing
speed); IPOPT with its defaults; from constant gaps of 0.5, 0.75, 1, 1.5 and 2 times
the duration-matched gap (the gap whose constant-gap event lasts as long as the
target), each simulated.  Its dynamics are shockopt's ``model_function``, the one copy
of the equations.  Every part it finds is judged as shockopt's are: machined h(s),
simulated by the verification (CVODES, the whole pulse, every limit on the continuous
run), and a part that breaks a limit by more than ``design.limit_tolerance`` does not
count.  The best verified nrmse of each problem is kept in untuned_best_known.json
with the start that found it, the machine and the date.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import time
from pathlib import Path

import casadi as ca
import numpy as np
from bench_opti_baseline import radau_matrices, verified

from shockopt.config.schema import load_problem
from shockopt.jobs.design import design
from shockopt.optimal.strategy import duration_matched_gap
from shockopt.physics.model import closing_speed, model_function, stroke
from shockopt.simulation.simulate import Gap, SimulationError, simulate

ROOT = Path(__file__).resolve().parent.parent
FOLDER = ROOT / "problems" / "untuned"
KNOWN = Path(__file__).with_name("untuned_best_known.json")
N, DEG = 100, 3
STARTS = (0.5, 0.75, 1.0, 1.5, 2.0)
#: issue 42's bound: each design within this of the best-known verified nrmse
WITHIN = 0.003


def problem_of(path: Path):
    """The untuned problem with its taper limit lifted (domain, SI)."""
    return load_problem(path).to_domain().with_design(taper_limit=None)


def opti_part(problem, h0: float, scale: dict | None = None):
    """The plain Opti transcription from the constant gap h0: (status, t, x, h) at the
    collocation points (the design's trajectory, for the verification's machining);
    ``scale``: the gap rate, pressure and stroke limits times these factors."""
    scale = {"gap_rate": 1.0, "pressure": 1.0, "stroke": 1.0, **(scale or {})}
    d, m, curve = problem.design, problem.model, problem.curve
    D, peak, p = curve.duration, curve.peak, m.param_vector()
    model, shock = model_function(m.shock, "contact"), m.shock
    tau = np.array([0.0, *ca.collocation_points(DEG, "radau")])
    C, B = radau_matrices(tau)
    sim = simulate(problem, Gap.constant(h0))
    dt = D / N
    opti = ca.Opti()
    X = opti.variable(shock.nx, N * DEG + 1)  # scaled states at the starts and points
    L = opti.variable(1, N + 1)  # ln(h / 1 mm) at the interval bounds, linear between
    opti.subject_to(X[:, 0] == shock.initial_state(p) / shock.scales)
    fit = 0
    for k in range(N):
        Z, slope = X[:, k * DEG : k * DEG + DEG + 1], (L[k + 1] - L[k]) / dt
        for j in range(DEG + 1):
            h = ca.exp(L[k] + tau[j] * (L[k + 1] - L[k])) * 1e-3
            rate = scale["gap_rate"] * d.gap_rate_limit
            opti.subject_to(opti.bounded(-rate, h * slope, rate))
            if j == 0:
                continue
            x = Z[:, j] * shock.scales
            xdot, F_n, _, dp, _, _ = model(x, h, p)
            opti.subject_to(ca.mtimes(Z, C[:, j]) / dt == xdot / shock.scales)
            tj = (k + tau[j]) * dt
            fit += B[j] * dt * ((F_n - float(curve.force(np.array([tj]))[0])) / peak) ** 2
            opti.subject_to(stroke(x) <= scale["stroke"] * d.stroke_limit)
            opti.subject_to(dp <= scale["pressure"] * d.pressure_limit)
            opti.subject_to(closing_speed(x) >= 0)
    end = closing_speed(X[:, -1] * shock.scales)
    opti.subject_to(opti.bounded(0, end, m.speed_smoothing))
    opti.subject_to(opti.bounded(np.log(d.gap_min / 1e-3), L, np.log(d.gap_max / 1e-3)))
    opti.minimize(fit / D)
    t_grid = np.array([(k + tau[j]) * dt for k in range(N) for j in range(DEG)] + [D])
    for i in range(shock.nx):
        opti.set_initial(X[i, :], np.interp(t_grid, sim.t, sim.x[:, i]) / shock.scales[i])
    opti.set_initial(L, np.log(h0 / 1e-3))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    try:
        sol, status = opti.solve(), "converged"
    except RuntimeError:
        sol, status = opti.debug, "failed"
    Lv = np.atleast_1d(sol.value(L))
    lnh = np.concatenate([Lv[k] + tau[:-1] * (Lv[k + 1] - Lv[k]) for k in range(N)] + [Lv[-1:]])
    x = sol.value(X).T * shock.scales
    return status, t_grid, x, np.exp(lnh) * 1e-3  # at X's columns: starts and points


#: the verified limits (summary ``limits`` keys) each transcription limit answers for
BACKED_OFF = {"gap_rate": ("gap_rate",), "pressure": ("chamber_pressure", "damper_force"),
              "stroke": ("stroke", "profile_coverage")}  # fmt: skip
BACKOFF_PASSES = 4


def judged(problem, t, x, h):
    """(verified nrmse, the verified limits) of the part machined from h(t)."""
    v = verified(problem, t, x, h)
    return v.metrics["nrmse"], v.trajectory.summary["limits"]


def held_part(problem, h0: float):
    """The plain Opti's part from h0 that holds every verified limit, by the simplest
    back-off: each limit the verified part breaks is scaled in the transcription by
    its excess (and 0.2 % more), at most BACKOFF_PASSES times.  (status, verified nrmse
    or None, the scale factors, passes)."""
    tol, scale = problem.design.limit_tolerance, {k: 1.0 for k in BACKED_OFF}
    for n in range(1, BACKOFF_PASSES + 1):
        status, t, x, h = opti_part(problem, h0, scale)
        if status != "converged":
            return status, None, scale, n
        nrmse, limits = judged(problem, t, x, h)
        broken = {k: -v["margin"] for k, v in limits.items() if (v["margin"] or 0.0) < -tol}
        if not broken:
            return status, nrmse, scale, n
        answered = False
        for key, rows in BACKED_OFF.items():
            excess = max((broken[r] for r in rows if r in broken), default=0.0)
            if excess > 0:
                scale[key] /= (1.0 + excess) * 1.002
                answered = True
        if not answered:  # a limit the transcription has no row for
            return f"breaks {', '.join(sorted(broken))}", None, scale, n
    return "limits still broken", None, scale, BACKOFF_PASSES


def search() -> None:
    known = {}
    for path in sorted(FOLDER.glob("*.yaml")):
        pr = problem_of(path)
        h_match, rows = duration_matched_gap(pr), []
        for f in STARTS:
            t0 = time.perf_counter()
            try:
                status, nrmse, scale, passes = held_part(pr, f * h_match)
            except (SimulationError, RuntimeError) as e:
                status, nrmse, scale, passes = f"error: {e}"[:80], None, {}, 0
            holds, took = nrmse is not None, time.perf_counter() - t0
            rows.append({"start_gap_m": f * h_match, "status": status, "nrmse": nrmse,
                         "limits_hold": holds, "limit_scale": scale, "passes": passes,
                         "seconds": round(took, 1)})  # fmt: skip
            fit = "-" if nrmse is None else f"{nrmse * 100:.2f} %"
            held = "holds" if holds else "breaks a limit"
            print(f"{path.stem:34s} x{f:<4g} {status:10s} {fit} {held} ({took:.1f} s)", flush=True)
        good = [r for r in rows if r["limits_hold"]]
        best = min(good, key=lambda r: r["nrmse"]) if good else None
        known[path.stem] = {"best_nrmse": None if best is None else best["nrmse"], "starts": rows}
    KNOWN.write_text(json.dumps({
        "machine": f"{platform.machine()}, {platform.processor() or ''}".strip(", "),
        "date": datetime.date.today().isoformat(),
        "problems": known,
    }, indent=1) + "\n")  # fmt: skip
    print(f"wrote {KNOWN.relative_to(ROOT)}")


def compare() -> None:
    known = json.loads(KNOWN.read_text())["problems"]
    print("| problem | shockopt verified nrmse [%] | best-known [%] | difference [points] |")
    print("|---|---:|---:|---:|")
    for path in sorted(FOLDER.glob("*.yaml")):
        r = design(problem_of(path), baseline=False)
        mine, best = r.verified.metrics["nrmse"], known[path.stem]["best_nrmse"]
        diff = "-" if best is None else f"{(mine - best) * 100:+.2f}"
        flag = "" if best is None or mine - best <= WITHIN else " (over 0.3)"
        limits = "" if not r.verified.limit_violations else " (breaks a limit)"
        known_fit = "-" if best is None else f"{best * 100:.2f}"
        row = f"| {path.stem} | {mine * 100:.2f}{limits} | {known_fit} | {diff}{flag} |"
        print(row, flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--search", action="store_true", help="run the multi-start search")
    if ap.parse_args().search:
        search()
    else:
        compare()
