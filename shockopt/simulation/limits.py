"""Every design limit, checked on a simulated (verified) run.

``check_limits(problem, sim, gap, p, ext)`` returns one row per limit: the value the
run reached (its extreme on the continuous run, between the output samples too:
:mod:`shockopt.simulation.extremes`; ``limit_extremes`` says what to search), the
limit, the margin (fraction of the limit; negative = broken)
and whether it holds within ``design.limit_tolerance``.  The rows go into
summary.json and the report; :func:`violations` lists the broken ones, which
make ``simulate`` and ``design`` exit non-zero unless the user allows them.

Limits (``design:`` keys): chamber pressure, damper force (the pressure limit
times the piston area), stroke, the gap rate |dh/dt| along the run, the gap
bounds, the recoil travel; for a profile h(s), that the run stays on the
machined part, and its taper |dh/ds| (limited by ``design.taper_limit`` when
given).  With ``solver.transcription: profile`` the gap rate is reported without
a limit: the machining limits replace it.

:func:`stroke_end_land` names a profile's last land (the completion of a design, or
a profile that ends on a constant gap) and what it does if the piston reaches it:
a land narrow enough locks the damper (the reverse method's 0.2 mm land took the
chamber to 2.8 GPa in 2 us).
"""

from __future__ import annotations

import numpy as np

from shockopt.config.transcription_kinds import kind_of
from shockopt.physics.model import (
    annulus_area,
    pressure_speed,
    quasi_static_pressure,
    unpack,
)
from shockopt.physics.shaft import Profile, material_left
from shockopt.quantities import BY_KEY as QUANTITIES
from shockopt.simulation.extremes import Extreme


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


def profile_taper(s, h) -> float:
    """max |dh/ds| [-] of a piecewise-linear profile."""
    return float(np.max(np.abs(np.diff(h) / np.diff(s)), initial=0.0))


def _rate_limit(problem):
    """A part designed as h(s) has the machining limits; a design of h(t) (and a
    schedule) the gap-rate limit."""
    designs = kind_of(problem.solver.transcription).designs
    return problem.design.gap_rate_limit if designs == "h(t)" else None


def limit_extremes(problem, gap, p) -> list[Extreme]:
    """What the continuous run is searched for: each limited signal, max or min, and
    the scale its tolerance is a fraction of (the limit; the value when none)."""
    d = problem.design
    area = float(np.pi * annulus_area(unpack(p)))
    rows = [
        Extreme("chamber_pressure", "pressure", 1.0, d.pressure_limit),
        Extreme("damper_force", "damper_force", 1.0, d.pressure_limit * area),
        Extreme("stroke", "stroke", 1.0, d.stroke_limit),
        Extreme("min_gap", "gap", -1.0, d.gap_min),
        Extreme("max_gap", "gap", 1.0, d.gap_max),
        Extreme("recoil_travel", "recoil", 1.0, problem.model.recoil_length),
    ]
    if gap.mode == "profile":
        rows.append(Extreme("gap_rate", "gap_rate", 1.0, _rate_limit(problem) or 0.0))
    return rows


def check_limits(problem, sim, gap, p, ext: dict) -> dict:
    """The limit rows of one simulated run (SI values), by name; ``ext`` the extremes
    of the continuous run (name -> (value, time)) that the rows judge."""
    d, tol = problem.design, problem.design.limit_tolerance
    area = np.pi * annulus_area(unpack(p))
    value = {name: v for name, (v, _) in ext.items()}
    value.setdefault("gap_rate", 0.0)  # a constant gap
    rows = {
        "chamber_pressure": _row(value["chamber_pressure"], d.pressure_limit, "max", tol),
        "damper_force": _row(value["damper_force"], d.pressure_limit * area, "max", tol),
        "stroke": _row(
            value["stroke"], d.stroke_limit, "max", tol, sim.summary["ended_by"] == "stroke_limit"
        ),
        "gap_rate": _row(value["gap_rate"], _rate_limit(problem), "max", tol),
        "min_gap": _row(value["min_gap"], d.gap_min, "min", tol),
        "max_gap": _row(value["max_gap"], d.gap_max, "max", tol),
        "recoil_travel": _row(value["recoil_travel"], problem.model.recoil_length, "max", tol),
    }
    for name, (_, when) in ext.items():
        if name in rows:
            rows[name]["at_s"] = float(when)
    if "oil_column" in d.free:  # the chosen column holds the stroke with its margin
        column = float(unpack(p)["l_oil"]) - d.column_margin
        rows["column_stroke"] = _row(value["stroke"], column, "max", tol)
    if gap.mode == "profile":
        s, h = gap.table[:, 0], gap.table[:, 1]
        rows["profile_coverage"] = _row(value["stroke"], s[-1], "max", tol)
        rows["taper"] = _row(profile_taper(s, h), d.taper_limit, "max", tol)
        if d.recut_table is not None:  # the second cut takes material off, never adds it
            rows["recut"] = recut_row(Profile(s, h, float(s[-1])), d.recut_table)
    return rows


#: the second cut may leave the gap this much below the shot part's (machining's 1 um)
RECUT_TOLERANCE = 1e-6


def recut_row(part, old) -> dict:
    """The smallest ratio of the part's gap to the shot part's (at least 1), ok while the
    gap is nowhere more than RECUT_TOLERANCE below the shot part's."""
    least, ratio = material_left(part, old)
    return {
        "value": ratio,
        "limit": 1.0,
        "kind": "min",
        "margin": ratio - 1.0,
        "ok": bool(least >= -RECUT_TOLERANCE),
        "least_m": least,
    }


def stroke_end_land(problem, sim, gap, p) -> dict | None:
    """The profile's last land (its constant-gap end, held on to the stroke limit) and
    what it does to the damper if the piston reaches it.

    ``lock_speed_m_s``: the closing speed at which the land's quasi-static chamber
    pressure dp(V, h) (C(h) V^n / A_p with the kinetic loss) reaches the pressure
    limit.  When the run reaches the land, ``arrival_speed_m_s`` (at the last output
    sample before it: the speed carried into the land, whatever the damper does on its approach) and
    ``arrival_pressure_Pa`` (quasi-static at that speed); ``locks``: it arrives faster
    than the lock speed.  None when the profile
    does not end on a land."""
    s, h = gap.table[:, 0], gap.table[:, 1]
    d, law = problem.design, problem.model.shock  # the gap's law: the model's terms
    flat = np.abs(h - h[-1]) <= 1e-12 * max(abs(h[-1]), 1e-3)
    k = len(h) - 1
    while k > 0 and flat[k - 1]:
        k -= 1
    start = float(s[k])
    if d.stroke_limit - start <= 0 or gap.error[0] or gap.error[1]:
        return None
    lock = pressure_speed(d.pressure_limit, h[-1], p, law)
    out = {
        "start_m": start,
        "end_m": float(d.stroke_limit),
        "gap_m": float(h[-1]),
        "lock_speed_m_s": lock,
        "reached": bool(sim.stroke.max() >= start),
        "arrival_speed_m_s": None,
        "arrival_pressure_Pa": None,
        "locks": False,
    }
    if out["reached"]:  # the speed it carries into the land: at the last sample before
        i = int(np.argmax(sim.stroke >= start))
        V = float(sim.closing_speed[max(i - 1, 0)])
        out["arrival_speed_m_s"] = V
        out["arrival_pressure_Pa"] = quasi_static_pressure(V, h[-1], p, law)
        out["locks"] = bool(out["arrival_pressure_Pa"] > d.pressure_limit)
    return out


def describe_land(land: dict | None) -> str | None:
    """One sentence on the stroke-end land, in display units (None: no land)."""
    if land is None:
        return None
    text = (
        f"the part ends on a land of {land['gap_m'] * 1e3:.3f} mm from "
        f"{land['start_m'] * 1e3:.2f} mm to the {land['end_m'] * 1e3:.0f} mm stroke limit; "
        f"it reaches the pressure limit at a closing speed of "
        f"{land['lock_speed_m_s']:.3g} m/s"
    )
    if not land["reached"]:
        return text + "; the run does not reach it"
    text += (
        f"; the run reaches it at {land['arrival_speed_m_s']:.3g} m/s "
        f"(quasi-static {land['arrival_pressure_Pa'] * 1e-6:.4g} MPa)"
    )
    return text + (": the damper locks on it" if land["locks"] else "")


def violations(rows: dict) -> list[str]:
    """One line per broken limit, in display units, e.g. for the exit message."""
    out = []
    for name, r in rows.items():
        if r["ok"]:
            continue
        q = QUANTITIES[name]
        label, unit, f = q.label, q.unit, q.factor
        if r["margin"] >= 0:  # hit, not exceeded: the stroke limit reached (bottoming out)
            out.append(f"{label} reached its limit {r['limit'] * f:.4g} {unit}: bottoming out")
            continue
        word = "above" if r["kind"] == "max" else "below"
        out.append(
            f"{label} {r['value'] * f:.4g} {unit} is {abs(r['margin']) * 100:.2f} % {word} "
            f"its limit {r['limit'] * f:.4g} {unit}"
        )
    return out
