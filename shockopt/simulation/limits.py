"""Every design limit, checked on a simulated (verified) run.

``check_limits(problem, sim, gap, p)`` returns one row per limit: the value the
run reached, the limit, the margin (fraction of the limit; negative = broken)
and whether it holds within ``design.limit_tolerance``.  The rows go into
summary.json and the report; :func:`violations` lists the broken ones, which
make ``simulate`` and ``design`` exit non-zero unless the user allows them.

Limits (``design:`` keys): chamber pressure, damper force (the pressure limit
times the piston area), stroke, the gap rate |dh/dt| along the run, the gap
bounds, the recoil travel; for a profile h(s), that the run stays on the
machined part, and its taper |dh/ds| (limited by ``design.taper_limit`` when
given).  With ``solver.transcription: profile`` the gap rate is reported without
a limit: the machining limits replace it.
"""

from __future__ import annotations

import numpy as np

from shockopt.physics.model import annulus_area, state, unpack

#: name -> (label, display unit, factor SI -> display unit)
LIMIT_LABELS = {
    "chamber_pressure": ("peak chamber pressure", "MPa", 1e-6),
    "damper_force": ("peak damper force", "MN", 1e-6),
    "stroke": ("maximum stroke", "mm", 1e3),
    "gap_rate": ("maximum gap rate |dh/dt|", "mm/ms", 1.0),
    "min_gap": ("minimum gap", "mm", 1e3),
    "max_gap": ("maximum gap", "mm", 1e3),
    "recoil_travel": ("recoil travel", "mm", 1e3),
    "profile_coverage": ("stroke on the machined profile", "mm", 1e3),
    "taper": ("maximum taper |dh/ds|", "mm/mm", 1.0),
}


def _row(value, limit, kind, tol, broken=False):
    """``broken``: the limit is known to be hit (bottoming out) whatever the margin."""
    if limit is None:
        return {"value": float(value), "limit": None, "kind": kind, "margin": None, "ok": True}
    margin = (limit - value) / limit if kind == "max" else (value - limit) / limit
    return {
        "value": float(value),
        "limit": float(limit),
        "kind": kind,
        "margin": float(margin),
        "ok": bool(margin >= -tol and not broken),
    }


def gap_rate(t, h) -> float:
    """max |dh/dt| [m/s] along the run (differences between output samples)."""
    dt = np.diff(t)
    keep = dt > 0
    return float(np.max(np.abs(np.diff(h)[keep] / dt[keep]), initial=0.0))


def profile_taper(s, h) -> float:
    """max |dh/ds| [-] of a piecewise-linear profile."""
    return float(np.max(np.abs(np.diff(h) / np.diff(s)), initial=0.0))


def check_limits(problem, sim, gap, p) -> dict:
    """The limit rows of one simulated run (SI values), by name."""
    d, tol = problem.design, problem.design.limit_tolerance
    area = np.pi * annulus_area(unpack(p))
    # a part designed as h(s) has the machining limits; the time transcription's h(t)
    # (and a schedule) the gap-rate limit
    rate_limit = d.gap_rate_limit if problem.solver.transcription == "time" else None
    rows = {
        "chamber_pressure": _row(sim.dp.max(), d.pressure_limit, "max", tol),
        "damper_force": _row(sim.F_DM.max(), d.pressure_limit * area, "max", tol),
        "stroke": _row(
            sim.stroke.max(), d.stroke_limit, "max", tol, sim.summary["ended_by"] == "stroke_limit"
        ),
        "gap_rate": _row(gap_rate(sim.t, sim.h), rate_limit, "max", tol),
        "min_gap": _row(sim.h.min(), d.gap_min, "min", tol),
        "max_gap": _row(sim.h.max(), d.gap_max, "max", tol),
        "recoil_travel": _row(state(sim.x, "x1").max(), problem.model.recoil_length, "max", tol),
    }
    if gap.mode == "profile":
        s, h = gap.table[:, 0], gap.table[:, 1]
        rows["profile_coverage"] = _row(sim.stroke.max(), s[-1], "max", tol)
        rows["taper"] = _row(profile_taper(s, h), d.taper_limit, "max", tol)
    return rows


def violations(rows: dict) -> list[str]:
    """One line per broken limit, in display units, e.g. for the exit message."""
    out = []
    for name, r in rows.items():
        if r["ok"]:
            continue
        label, unit, f = LIMIT_LABELS[name]
        if r["margin"] >= 0:  # hit, not exceeded: the stroke limit reached (bottoming out)
            out.append(f"{label} reached its limit {r['limit'] * f:.4g} {unit}: bottoming out")
            continue
        word = "above" if r["kind"] == "max" else "below"
        out.append(
            f"{label} {r['value'] * f:.4g} {unit} is {abs(r['margin']) * 100:.2f} % {word} "
            f"its limit {r['limit'] * f:.4g} {unit}"
        )
    return out
