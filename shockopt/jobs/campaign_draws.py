"""The next shot's Monte Carlo: the impact velocity, in the campaign's range, at which the
next shot meets the acceptance with the highest probability (:func:`best_velocity`), and
the probability at a velocity (:func:`direct_probability`).

The probability is a Monte Carlo over ``plan_samples`` draws (common to every velocity,
seeded): the learned values from the estimate's Gaussian (:mod:`shockopt.jobs.campaign`,
the next batch's spring rate its own: learned, inspected or the prior), the values not
learned from the problem's ``tolerances.inputs`` (the machining error of the part too),
the oil temperature around the next shot's by its declared spread and the launcher's
error of the velocity (``tolerances.inputs.impact_velocity``).  Each draw runs at
GRID_POINTS velocities placed where the estimate meets (a scan of the estimate first);
its metrics at the aimed velocity plus its launcher error are interpolated between them
(cubic, per draw); the velocity chosen is the middle of the widest run of velocities
whose share of draws meeting is within the Monte Carlo's standard error of the best.  The
probability reported is the direct one: every draw run again at the chosen velocity with
its error, and judged.

The plan (:mod:`shockopt.jobs.campaign_plan`) gives advice when no velocity reaches
P_TARGET (:mod:`shockopt.jobs.campaign_advice`).
"""

from __future__ import annotations

import numpy as np

from shockopt import progress
from shockopt.config.campaign import Campaign
from shockopt.jobs.campaign import Estimate, unknowns_of

#: the probability of meeting below which the plan gives advice
P_TARGET = 0.8
#: the estimate's scan of the velocity range, and the Monte Carlo's velocities
SCAN_POINTS, GRID_POINTS = 21, 7
#: the fine velocity grid the interpolated probability is maximized on [m/s]
FINE_STEP = 0.02
#: the advice's oil temperatures: this far from the next shot's, each way [K]
TEMPERATURE_STEPS = (4.0, 8.0, 12.0, 16.0)
#: the advice's Monte Carlo (fewer draws: a ranking of levers, not the plan itself)
ADVICE_SAMPLES, ADVICE_GRID = 32, 5
#: the forked processes the Monte Carlo's draws run on (at most the machine's cores)
WORKERS = 2
SHOT_TO_SHOT = ("impact_velocity", "oil_temperature")
GAP_INPUTS = ("gap_offset", "gap_waviness", "gap_waviness_phase")


class _Draws:
    """The plan's draws: model changes (SI) and machining error per draw, the velocity
    error of each (absolute, or relative when ``relative``) and the temperature offset."""

    def __init__(self, c: Campaign, est: Estimate, batch: str, n: int, seed: int, pad=None):
        u = unknowns_of(c)
        rng = np.random.default_rng(seed)
        w, V = np.linalg.eigh(0.5 * (est.cov + est.cov.T))
        z = rng.standard_normal((n, len(w)))
        theta = est.mean + (z * np.sqrt(np.maximum(w, 0.0))) @ V.T
        theta = np.clip(theta, u.lo, u.hi)
        learned = {}
        for j, (key, b) in enumerate(zip(u.keys, u.batches, strict=True)):
            if b is None or b == batch:
                learned[key] = theta[:, j]
        if pad is not None:  # a batch known exactly (an inspected or changed pad)
            learned["pad_stiffness"] = np.full(n, pad)
        tol = c.problem.tolerances
        spread = {}
        if tol is not None and tol.inputs:
            spread = tol.model_copy(update={"seed": seed}).draw(c.problem.model, n)
        m = c.problem.model
        self.n = n
        self.velocity_error = np.zeros(n)
        self.temperature_offset = np.zeros(n)
        if "impact_velocity" in spread:
            s = tol.inputs["impact_velocity"]
            self.velocity_error = spread["impact_velocity"] - m.impact_velocity
            self.relative = bool(s.relative)
            if s.relative:
                self.velocity_error = self.velocity_error / m.impact_velocity
        else:
            self.relative = False
        if "oil_temperature" in spread and m.oil_temperature is not None:
            self.temperature_offset = spread["oil_temperature"] - m.oil_temperature
        others = {
            k: v for k, v in spread.items() if k not in (*SHOT_TO_SHOT, *learned, *GAP_INPUTS)
        }
        self.changes = [
            {
                **{k: float(v[i]) for k, v in others.items()},
                **{k: float(v[i]) for k, v in learned.items()},
            }
            for i in range(n)
        ]
        wavelength = tol.wavelength if tol is not None else None
        k = 2 * np.pi / wavelength if wavelength else 0.0
        self.errors = [
            (
                float(spread.get("gap_offset", np.zeros(n))[i]),
                float(spread.get("gap_waviness", np.zeros(n))[i]),
                k,
                float(spread.get("gap_waviness_phase", np.zeros(n))[i]),
            )
            for i in range(n)
        ]

    def actual(self, aimed, i):
        e = self.velocity_error[i]
        return aimed * (1 + e) if self.relative else aimed + e


def _run(pr, part, error=(0.0, 0.0, 0.0, 0.0), limits=False) -> dict | None:
    """The run's metrics (its SRS band's too), None when it cannot be simulated or
    bottoms out."""
    from shockopt.jobs.tolerance import ENDED_OK
    from shockopt.simulation.part import simulate_part
    from shockopt.simulation.simulate import SimulationError
    from shockopt.simulation.srs import history_metrics

    try:
        sim = simulate_part(pr, part, error, balance=False, limits=limits, compiled=True)
    except (SimulationError, ValueError, RuntimeError):
        return None
    m = {**sim.metrics, **history_metrics(pr, sim)}
    m["limit_violations"] = sim.summary.get("limit_violations", [])
    return m if m["ended_by"] in ENDED_OK else None


def _judged_keys(pr) -> list[str]:
    """The metrics the acceptance reads (the ones interpolated between velocities)."""
    from shockopt.criteria import BY_KEY, CORRIDOR_METRIC, SRS_METRICS, bounds_of

    keys = [BY_KEY[k].metric for k in bounds_of(pr.acceptance)]
    if pr.acceptance.get("srs") is not None:
        keys += list(SRS_METRICS)
    if pr.curve.corridor is not None:
        keys.append(CORRIDOR_METRIC)
    return keys


def _met(pr, m: dict | None) -> bool:
    from shockopt.criteria import criteria_met

    return m is not None and criteria_met(pr, m, srs=True)


def _badness(pr, m: dict | None) -> float:
    """How far a run is from meeting: the largest of |metric| / bound (1: at a bound)."""
    from shockopt.criteria import BY_KEY, bounds_of

    if m is None:
        return np.inf
    return max(
        abs(float(m[BY_KEY[k].metric])) / b if b > 0 else 0.0
        for k, b in bounds_of(pr.acceptance).items()
    )


def conditions(c: Campaign, est: Estimate, batch: str, T: float | None):
    """The domain problem of the estimate at the next shot's conditions."""
    from shockopt.jobs.campaign import machine_values

    pr = c.problem.to_domain()
    tol = c.problem.tolerances
    if tol is not None:  # the Monte Carlo's integration tolerances (tolerances.rtol)
        pr = pr.with_simulation(rtol=tol.rtol, atol=tol.atol)
    changes = machine_values(c, est, batch)
    if T is not None:
        changes["oil_temperature"] = T
    return pr.with_model(**changes)


def _scan_run(j: int) -> dict | None:
    """The job's estimate at its j-th velocity."""
    pr, c, grid = _JOB["pr"], _JOB["c"], _JOB["grid"]
    return _run(pr.with_model(impact_velocity=float(grid[j])), c.part)


def scan(c, pr, grid) -> list:
    """The estimate's runs (metrics or None) at the velocities of ``grid``, on the cores."""
    return _on_cores(_scan_run, {"c": c, "pr": pr, "grid": grid}, len(grid))


def _window(c, pr, lo, hi) -> tuple[float, float, list]:
    """The estimate's scan: the velocities that meet (widened by a scan step), else
    a step and a half around the least-bad one; and the scan's rows."""
    grid = np.linspace(lo, hi, SCAN_POINTS)
    runs = scan(c, pr, grid)
    ok = [v for v, m in zip(grid, runs, strict=True) if _met(pr, m)]
    step = grid[1] - grid[0]
    if ok:
        a, b = min(ok) - step, max(ok) + step
    else:
        best = grid[int(np.argmin([_badness(pr, m) for m in runs]))]
        a, b = best - 1.5 * step, best + 1.5 * step
    return max(a, lo), min(b, hi), list(zip(grid, runs, strict=True))


def _draw_base(pr, draws: _Draws, i: int):
    """The estimate's problem with draw i's values and oil temperature."""
    base = pr.with_model(**draws.changes[i])
    if draws.temperature_offset[i] and pr.model.oil_temperature is not None:
        T = pr.model.oil_temperature + draws.temperature_offset[i]
        base = base.with_model(oil_temperature=T)
    return base


#: the job the forked workers read (inherited, not pickled)
_JOB: dict = {}


def _draw_row(i: int) -> np.ndarray:
    """Draw i's judged metrics at each velocity of the job's grid (NaN: no run)."""
    c, pr, draws, grid, keys = (_JOB[k] for k in ("c", "pr", "draws", "grid", "keys"))
    base = _draw_base(pr, draws, i)
    row = np.full((len(grid), len(keys)), np.nan)
    for j, v in enumerate(grid):
        m = _run(base.with_model(impact_velocity=float(v)), c.part, draws.errors[i])
        if m is not None and all(m.get(k) is not None for k in keys):
            row[j] = [float(m[k]) for k in keys]
    return row


def _on_cores(fn, job: dict, n: int, say: str | None = None) -> list:
    """[fn(i) for i in range(n)] on the machine's cores (at most WORKERS) by forked
    processes, which inherit ``job`` (fn reads it from _JOB); in order, the same whatever
    the number of workers.  The command's supervisor kills their process group with it
    (Ctrl-C)."""
    import multiprocessing as mp
    import os

    _JOB.clear()
    _JOB.update(job)
    workers = min(os.cpu_count() or 1, WORKERS, n)
    try:
        if workers < 2 or "fork" not in mp.get_all_start_methods():
            return [fn(i) for i in range(n)]
        with mp.get_context("fork").Pool(workers) as pool:
            out = []
            for k, row in enumerate(pool.imap(fn, range(n), chunksize=max(1, min(4, n // 8)))):
                if say:
                    progress.say(f"{say} {k + 1}/{n}")
                out.append(row)
            return out
    finally:
        _JOB.clear()


def probability_curve(c, pr, draws: _Draws, a: float, b: float, points: int):
    """(fine velocities, share of draws meeting at each): every draw run at ``points``
    velocities over [a, b], its metrics at the aimed velocity plus its error interpolated."""
    from scipy.interpolate import CubicSpline

    from shockopt.criteria import criteria_met

    grid = np.linspace(a, b, points)
    keys = _judged_keys(pr)
    job = {"c": c, "pr": pr, "draws": draws, "grid": grid, "keys": keys}
    M = np.array(_on_cores(_draw_row, job, draws.n, "campaign: planning, draw"))
    fine = np.arange(a, b + FINE_STEP / 2, FINE_STEP)
    share = np.zeros(len(fine))
    for i in range(draws.n):
        good = np.isfinite(M[i]).all(axis=1)
        if good.sum() < 2:
            continue
        g, Mi = grid[good], M[i, good]
        at = np.array([draws.actual(v, i) for v in fine])
        inside = np.flatnonzero((at >= g[0]) & (at <= g[-1]))
        if len(g) > 3:
            vals = CubicSpline(g, Mi, axis=0)(at)
        else:
            vals = np.column_stack([np.interp(at, g, Mi[:, q]) for q in range(len(keys))])
        for f in inside:
            share[f] += criteria_met(pr, dict(zip(keys, vals[f], strict=True)), srs=True)
    return fine, share / draws.n


def _plateau_middle(fine, share, n: int) -> float:
    """The middle of the widest run of velocities whose share is within the Monte Carlo's
    standard error (at least one draw's share) of the best: between them the draws cannot
    tell, and the middle is the farthest from both edges of the meeting window."""
    best = share.max()
    tol = max(np.sqrt(best * (1 - best) / n), 1.0 / n)
    top = np.flatnonzero(share >= best - tol - 1e-12)
    runs = np.split(top, np.flatnonzero(np.diff(top) > 1) + 1)
    widest = max(runs, key=len)
    return float(fine[widest[len(widest) // 2]])


def _direct_row(i: int) -> np.ndarray:
    """1.0 when draw i meets at the job's aimed velocity plus its error, else 0.0."""
    c, pr, draws, v = (_JOB[k] for k in ("c", "pr", "draws", "v"))
    at = _draw_base(pr, draws, i).with_model(impact_velocity=float(draws.actual(v, i)))
    return np.array(float(_met(pr, _run(at, c.part, draws.errors[i]))))


def direct_probability(c, pr, draws: _Draws, v: float) -> float:
    """The share of draws that meet at the aimed velocity v, each run at v plus its error."""
    job = {"c": c, "pr": pr, "draws": draws, "v": v}
    return float(np.sum(_on_cores(_direct_row, job, draws.n))) / draws.n


def best_velocity(c, est, batch, T, n, points, seed, pad=None) -> dict:
    """The velocity of the highest probability at the conditions (T, batch), with the
    probability curve, the estimate's scan and the draws."""
    lo, hi = c.velocity_range
    pr = conditions(c, est, batch, T)
    if pad is not None:
        pr = pr.with_model(pad_stiffness=pad)
    a, b, scan = _window(c, pr, lo, hi)
    draws = _Draws(c, est, batch, n, seed, pad)
    fine, share = probability_curve(c, pr, draws, a, b, points)
    v = _plateau_middle(fine, share, draws.n)
    return {
        "v": v,
        "p_curve": float(share.max()),
        "fine": fine,
        "share": share,
        "scan": scan,
        "pr": pr,
        "draws": draws,
    }
