"""The best peak the machine as modelled allows, before any solve: ``check``'s peak line.

The pad's rise estimate (k_p V0 t + c_p V0) ignores what sits in series with the pad: the
oil column's compliance (a spring of a 0.4-0.8 ms time constant against a 1.5 ms rise),
the kinetic loss, the masses.  A quick bound simulation has them all: the machine with
its gap held at ``design.gap_min`` all along (the stiffest damper there is, which couples
the masses soonest) and its muzzle force's highest value by the latest time the
acceptance lets the peak come:

- the target's time to peak plus ``tolerances.acceptance.time_to_peak_error`` when given;
- and at most plus the delay the nrmse bound allows: the target delayed by it has the
  nrmse bound's nrmse (a part whose peak comes later fails the fit anyway).

A part's peak by then cannot exceed the bound's (a wider gap somewhere only softens the
coupling), so ``best peak error = bound / target peak - 1``.  When that misses the band
the design aims at (the acceptance's peak bound less ``design.margin``), the check warns
(the design still runs: its best part and the advice are what the user needs) and names,
for each machine value that can close the gap, the value that would: a shorter oil
column, a stiffer oil, a stiffer pad (a bisection of the same bound simulation on each),
the smallest relative change first.
"""

from __future__ import annotations

import numpy as np

from shockopt.domain.problem import DesignProblem

#: each lever: model key, the way it helps, the farthest value tried (times today's), its
#: words, the report unit and factor from SI
LEVERS = (
    ("oil_column", "at most", 0.1, "a column of", "mm", 1e3),
    ("bulk_modulus", "at least", 4.0, "an oil of bulk modulus", "GPa", 1e-9),
    ("pad_stiffness", "at least", 2.0, "a pad of", "MN/m", 1e-6),
)
#: the bisections stop at this relative width of the bracket
RESOLUTION = 0.01


def latest_peak_delay(problem: DesignProblem) -> float:
    """How late after the target's time to peak a part's peak may come [s]: the
    time-to-peak bound when the acceptance has one, and at most the delay of the target
    whose nrmse against itself is the nrmse bound."""
    from shockopt.criteria import bounds_of
    from shockopt.simulation.metrics import nrmse

    bounds = bounds_of(problem.acceptance)
    c = problem.curve
    t = np.linspace(0.0, c.duration, 4000)

    def delayed(d):
        return nrmse(c, t, c.force(np.clip(t - d, 0.0, None)) * (t >= d))

    lo, hi = 0.0, c.duration
    if "nrmse" in bounds:
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if delayed(mid) <= bounds["nrmse"] else (lo, mid)
    else:
        lo = c.duration
    ttp = bounds.get("time_to_peak_error")
    return min(lo, ttp) if ttp is not None else lo


def best_peak_error(problem: DesignProblem, changes: dict | None = None, delay=None) -> float:
    """The bound simulation's peak error (see the module docstring); ``changes``: model
    values (SI) in place of the problem's."""
    from shockopt.simulation.simulate import Gap, simulate

    pr = problem.with_model(**(changes or {}))
    delay = latest_peak_delay(problem) if delay is None else delay
    sim = simulate(pr, Gap.constant(pr.design.gap_min), balance=False, limits=False)
    by = sim.t <= problem.curve.time_to_peak + delay
    return float(np.max(sim.F_n[by])) / problem.curve.peak - 1.0


def lever_value(problem, key: str, farthest: float, band: float, delay: float):
    """The value of ``key`` at which the bound reaches -band (None: not within
    ``farthest`` times today's)."""
    today = float(getattr(problem.model, key))
    end = today * farthest

    def reaches(v):
        return best_peak_error(problem, {key: v}, delay) >= -band

    if not reaches(end):
        return None
    inside, outside = end, today  # bisection between a value that reaches and today's
    while abs(inside - outside) > RESOLUTION * today:
        mid = 0.5 * (inside + outside)
        inside, outside = (mid, outside) if reaches(mid) else (inside, mid)
    return inside


#: the bound of each value a design may free at which the machine's peak is highest:
#: the fastest impact, the stiffest and most damped pad, the stiffest and shortest column
#: (monotone in the bound simulation; the moving mass is not, and is not in it)
HIGHEST_PEAK_AT = {
    "impact_velocity": "max",
    "pad_stiffness": "max",
    "pad_damping": "max",
    "bulk_modulus": "max",
    "oil_column": "min",
    "land_length": "max",
}


def highest_peak_error(problem: DesignProblem) -> float | None:
    """The bound simulation's peak error with every free value at the bound that raises
    the peak most (:data:`HIGHEST_PEAK_AT`): no part of the design, whatever it chooses,
    peaks higher by the latest time the acceptance lets it.  None when a free value's
    direction is not known (the moving mass) or the simulation fails."""
    from shockopt.simulation.simulate import SimulationError

    free = problem.design.free
    if any(k not in HIGHEST_PEAK_AT for k in free):
        return None
    changes = {k: b.max if HIGHEST_PEAK_AT[k] == "max" else b.min for k, b in free.items()}
    try:
        return best_peak_error(problem, changes)
    except SimulationError:
        return None
