"""What would make the next shot meet when no velocity does (P_TARGET): each lever's
probability at its own best velocity, by the plan's Monte Carlo with fewer draws
(ADVICE_SAMPLES): the oil cooled or warmed to the nearest temperature that reaches
P_TARGET (TEMPERATURE_STEPS from the next shot's), the next batch's spring rate
inspected (known to the inspection's spread instead of the prior's), another batch
mounted (its learned rate)."""

from __future__ import annotations

import numpy as np

from shockopt.config.campaign import INSPECTED_REL_STD
from shockopt.jobs.campaign import Estimate, unknowns_of
from shockopt.jobs.campaign_plan import (
    ADVICE_GRID,
    ADVICE_SAMPLES,
    P_TARGET,
    TEMPERATURE_STEPS,
    _met,
    _run,
    best_velocity,
    conditions,
)

#: the oil temperatures the advice may name [K] (5-80 degC: a hall's oil conditioning)
TEMPERATURE_RANGE = (278.15, 353.15)


def _scan_meets(c, est, batch, T) -> bool:
    """Whether the estimate meets at some velocity of the range at T (the cheap test
    before a lever's Monte Carlo)."""
    lo, hi = c.velocity_range
    pr = conditions(c, est, batch, T)
    return any(
        _met(pr, _run(pr.with_model(impact_velocity=float(v)), c.part))
        for v in np.linspace(lo, hi, 21)
    )


def _lever(c, est, batch, T, seed, **kw) -> dict:
    b = best_velocity(c, est, batch, T, ADVICE_SAMPLES, ADVICE_GRID, seed, **kw)
    return {"impact_velocity_m_s": b["v"], "p_meet": b["p_curve"]}


def _celsius(T: float) -> str:
    return f"{T - 273.15:.0f} degC"


def advise(c, learned, planned: dict) -> list[dict]:
    """The levers that reach P_TARGET, nearest first: each {lever, value, p_meet,
    impact_velocity_m_s, sentence}."""
    est: Estimate = learned.final
    batch, T, seed = c.spec.next_batch, c.next_temperature, c.spec.seed
    out = []
    if T is not None:
        for sign, verb in ((-1, "cool"), (1, "warm")):
            for step in TEMPERATURE_STEPS:
                T2 = T + sign * step
                if not TEMPERATURE_RANGE[0] <= T2 <= TEMPERATURE_RANGE[1]:
                    break
                if not _scan_meets(c, est, batch, T2):
                    continue
                r = _lever(c, est, batch, T2, seed)
                if r["p_meet"] >= P_TARGET:
                    out.append(
                        {
                            "lever": "oil_temperature",
                            "value": T2,
                            **r,
                            "sentence": (
                                f"{verb} the oil to {_celsius(T2)} (from {_celsius(T)}): "
                                f"p_meet {r['p_meet']:.0%} at {r['impact_velocity_m_s']:.2f} m/s"
                            ),
                        }
                    )
                    break
    u = unknowns_of(c)
    if "pad_stiffness" in u.keys:
        j = u.index("pad_stiffness", batch)
        k, sd = float(est.mean[j]), float(est.std[j])
        if sd > 1.5 * INSPECTED_REL_STD * k:
            r = _lever(c, est, batch, T, seed, pad=k)
            if r["p_meet"] >= P_TARGET:
                out.append(
                    {
                        "lever": "inspect_pad_batch",
                        "value": batch,
                        **r,
                        "sentence": (
                            f"inspect pad batch {batch}'s spring rate (known to "
                            f"+-{1.96 * sd / k:.0%} now): at about {k / 1e6:.0f} MN/m, "
                            f"p_meet {r['p_meet']:.0%} at {r['impact_velocity_m_s']:.2f} m/s"
                        ),
                    }
                )
        for other in dict.fromkeys(b for b in u.batches if b not in (None, batch)):
            jo = u.index("pad_stiffness", other)
            ko = float(est.mean[jo])
            r = _lever(c, est, other, T, seed)
            if r["p_meet"] >= P_TARGET:
                out.append(
                    {
                        "lever": "pad_batch",
                        "value": other,
                        **r,
                        "sentence": (
                            f"mount pads of batch {other} ({ko / 1e6:.0f} MN/m as learned): "
                            f"p_meet {r['p_meet']:.0%} at {r['impact_velocity_m_s']:.2f} m/s"
                        ),
                    }
                )
    return out
