"""Path limits backed off by what the verified part exceeds them (the time transcription).

The collocation holds a path limit (chamber pressure, gap rate, stroke, recoil travel)
at its collocation points only.  Where the limit is active over a fast part of the
event, the verified run of the machined part goes above it between the points: the
half sine's part at 100 intervals reached 250.8 MPa against 250 MPa and 5.09 mm/ms
against 5 mm/ms, with the collocation exactly at both limits.  The standard remedy
(constraint back-off) solves again with each broken limit scaled by limit / verified
value, so that the excursion lands on the limit; warm from the converged solution it
takes tens of iterations, where a mesh refined around the excursion took 300 from
any start (measured on the half sine, the trapezoid and the sawtooth).
:func:`shockopt.optimal.strategy.back_off` runs the passes.
"""

from __future__ import annotations

from shockopt.optimal.base import OcpResult

#: verified limit rows (simulation.limits) -> the collocation's path constraint
PATH_LIMITS = {
    "chamber_pressure": "pressure",
    "damper_force": "pressure",  # the pressure limit times the piston area
    "gap_rate": "gap_rate",
    "stroke": "stroke",
    "recoil_travel": "recoil_travel",
    "taper": "taper",  # the machined part's |dh/ds| (both transcriptions)
}


def tightened(res: OcpResult, factors: dict, margin: float, previous=None) -> dict | None:
    """The path-limit factors for the next pass: ``factors`` (those of ``res``'s solve),
    each exceeded path limit's scaled by limit / verified value x (1 - margin).  None when
    the part holds every limit, or breaks one that is not a collocated path limit (the
    gap bounds hold between the points; a bottoming-out no factor undoes).

    ``previous``: (factors, verified limit rows) of the pass before ``res``.  Where that
    pass had another factor for a limit and another verified value, the factor comes
    from the secant through both passes when it is tighter (:func:`_secant`): the
    verified value does not scale with the bound.  On the reference at 40 intervals with
    the pressure at 150 MPa the gap rate went 5.17 -> 5.04 -> 5.006 mm/ms over three
    proportional passes (factors 0.773, 0.748, 0.742) and stayed 0.12 % above."""
    rows = res.verified_limits
    if res.verified_limits_ok or not rows:
        return None
    broken = {k: r for k, r in rows.items() if not r["ok"]}
    if any(k not in PATH_LIMITS or r["margin"] >= 0 for k, r in broken.items()):
        return None
    # every path limit the part is above, also within the tolerance: the trapezoid's gap
    # rate alone (0.44 % above) did not converge in 150 iterations, with its pressure
    # (0.07 % above, within the tolerance) in 62
    over = {k: r for k, r in rows.items() if k in PATH_LIMITS and (r["margin"] or 0) < 0}
    ratios = {}
    for k, r in over.items():  # the pressure's and the damper force's are the same
        name = PATH_LIMITS[k]
        ratios[name] = min(ratios.get(name, 1.0), r["limit"] / r["value"] * (1 - margin))
    out = {**factors, **{n: factors.get(n, 1.0) * q for n, q in ratios.items()}}
    if previous is not None:
        for k, r in over.items():
            name = PATH_LIMITS[k]
            f = _secant(previous, k, factors.get(name, 1.0), r, margin)
            if f is not None:
                out[name] = min(out[name], f)
    return out


def _secant(previous, key, f_now, row, margin) -> float | None:
    """The factor at which the verified value of limit ``key`` lands on limit x
    (1 - margin), on the secant through the previous pass and this one (None when they
    do not define one that tightens); at most halving the factor in one pass."""
    f_before = previous[0].get(PATH_LIMITS[key], 1.0)
    r_before = previous[1].get(key) if previous[1] else None
    if r_before is None or abs(f_now - f_before) < 1e-12:
        return None
    slope = (row["value"] - r_before["value"]) / (f_now - f_before)
    if slope <= 0:
        return None
    f = f_now + (row["limit"] * (1 - margin) - row["value"]) / slope
    return max(f, 0.5 * f_now) if f < f_now else None


def describe(factors: dict) -> str:
    """'pressure x0.9964, gap_rate x0.9815'"""
    return ", ".join(f"{name} x{f:.4f}" for name, f in sorted(factors.items()))
