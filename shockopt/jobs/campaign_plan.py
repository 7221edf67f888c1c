"""The next shot planned (summary.json's ``next_shot``): the velocity of the highest
probability of meeting (:mod:`shockopt.jobs.campaign_draws`), the probability there run
directly, the estimate's predicted figures, and, when no velocity reaches P_TARGET, the
advice (:mod:`shockopt.jobs.campaign_advice`): the oil cooled or warmed to a named
temperature, the pad batch inspected or another batch mounted, each with its probability;
when none of them does, a second cut of the part for the learned machine, designed and
verified (its predicted verdict).
"""

from __future__ import annotations

from shockopt.config.campaign import Campaign
from shockopt.jobs.campaign import learn
from shockopt.jobs.campaign_advice import advise, recut_lever
from shockopt.jobs.campaign_draws import (
    GRID_POINTS,
    P_TARGET,
    _met,
    _run,
    best_velocity,
    direct_probability,
)


def plan(c: Campaign, learned=None) -> dict:
    """summary.json's ``next_shot`` (see the module docstring)."""
    learned = learn(c) if learned is None else learned
    est, batch, T, seed = learned.final, c.spec.next_batch, c.next_temperature, c.spec.seed
    n = c.spec.plan_samples
    b = best_velocity(c, est, batch, T, n, GRID_POINTS, seed)
    pr, v = b["pr"], b["v"]
    p = direct_probability(c, pr, b["draws"], v)
    nominal = _run(pr.with_model(impact_velocity=v), c.part, limits=True)
    predicted = {
        k: (None if nominal is None else float(nominal[k]))
        for k in ("nrmse", "peak_error", "time_to_peak_error_s")
    }
    predicted["limit_violations"] = [] if nominal is None else list(nominal["limit_violations"])
    out = {
        "impact_velocity_m_s": v,
        "p_meet": p,
        "p_meet_interpolated": b["p_curve"],
        "samples": n,
        "oil_temperature_K": T,
        "pad_batch": batch,
        "predicted": predicted,
        "probability_curve": {
            "impact_velocity_m_s": b["fine"].tolist(),
            "p_meet": b["share"].tolist(),
        },
        "estimate_scan": [
            {
                "impact_velocity_m_s": float(x),
                "met": _met(pr, m),
                "nrmse": None if m is None else float(m["nrmse"]),
                "peak_error": None if m is None else float(m["peak_error"]),
            }
            for x, m in b["scan"]
        ],
        "advice": [],
        "levers": [],
    }
    if p < P_TARGET:
        out["levers"] = advise(c, learned, out)
        out["advice"] = [lv["sentence"] for lv in out["levers"]]
        if not out["advice"]:  # the last lever: the part itself, cut again
            recut = recut_lever(c, learned.final)
            out["levers"] = [recut]
            out["advice"] = [
                f"no velocity in {c.velocity_range[0]:g}-{c.velocity_range[1]:g} m/s reaches "
                f"{P_TARGET:.0%} (best {p:.0%} at {v:.2f} m/s), and neither a cooler or warmer "
                "oil nor another pad batch does",
                recut["sentence"],
            ]
    return out
