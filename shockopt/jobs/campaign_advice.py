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
from shockopt.jobs.campaign_draws import (
    ADVICE_GRID,
    ADVICE_SAMPLES,
    P_TARGET,
    SCAN_POINTS,
    TEMPERATURE_STEPS,
    _met,
    best_velocity,
    conditions,
    scan,
)

#: the oil temperatures the advice may name [K] (5-80 degC: a hall's oil conditioning)
TEMPERATURE_RANGE = (278.15, 353.15)


def _scan_meets(c, est, batch, T) -> bool:
    """Whether the estimate meets at some velocity of the range at T (the cheap test
    before a lever's Monte Carlo)."""
    lo, hi = c.velocity_range
    pr = conditions(c, est, batch, T)
    return any(_met(pr, m) for m in scan(c, pr, np.linspace(lo, hi, SCAN_POINTS)))


def _lever(c, est, batch, T, seed, **kw) -> dict:
    b = best_velocity(c, est, batch, T, ADVICE_SAMPLES, ADVICE_GRID, seed, **kw)
    return {"impact_velocity_m_s": b["v"], "p_meet": b["p_curve"]}


def _celsius(T: float) -> str:
    return f"{T - 273.15:.0f} degC"


def advise(c, learned, planned: dict) -> list[dict]:
    """The levers that reach P_TARGET, nearest first: each {lever, value, p_meet,
    impact_velocity_m_s, sentence}."""
    est: Estimate = learned.final
    out = _temperature_levers(c, est) if c.next_temperature is not None else []
    if "pad_stiffness" in unknowns_of(c).keys:
        out += _pad_levers(c, est)
    return out


def _temperature_levers(c, est) -> list[dict]:
    """The nearest cooler and the nearest warmer oil temperature that reach P_TARGET."""
    batch, T, seed = c.spec.next_batch, c.next_temperature, c.spec.seed
    out = []
    for sign, verb in ((-1, "cool"), (1, "warm")):
        for step in TEMPERATURE_STEPS:
            T2 = T + sign * step
            if not TEMPERATURE_RANGE[0] <= T2 <= TEMPERATURE_RANGE[1]:
                break
            if not _scan_meets(c, est, batch, T2):
                continue
            r = _lever(c, est, batch, T2, seed)
            if r["p_meet"] >= P_TARGET:
                v, p = r["impact_velocity_m_s"], r["p_meet"]
                sentence = (
                    f"{verb} the oil to {_celsius(T2)} (from {_celsius(T)}): p_meet {p:.0%} "
                    f"at {v:.2f} m/s"
                )
                out.append({"lever": "oil_temperature", "value": T2, **r, "sentence": sentence})
                break
    return out


def _pad_levers(c, est) -> list[dict]:
    """The next batch's rate inspected (when known to worse than 1.5 inspections), and
    each other batch mounted, when they reach P_TARGET."""
    u = unknowns_of(c)
    batch, T, seed = c.spec.next_batch, c.next_temperature, c.spec.seed
    j = u.index("pad_stiffness", batch)
    k, sd = float(est.mean[j]), float(est.std[j])
    out = []
    if sd > 1.5 * INSPECTED_REL_STD * k:
        r = _lever(c, est, batch, T, seed, pad=k)
        if r["p_meet"] >= P_TARGET:
            sentence = (
                f"inspect pad batch {batch}'s spring rate (known to +-{1.96 * sd / k:.0%} now): "
                f"at about {k / 1e6:.0f} MN/m, p_meet {r['p_meet']:.0%} at "
                f"{r['impact_velocity_m_s']:.2f} m/s"
            )
            out.append({"lever": "inspect_pad_batch", "value": batch, **r, "sentence": sentence})
    for other in dict.fromkeys(b for b in u.batches if b not in (None, batch)):
        ko = float(est.mean[u.index("pad_stiffness", other)])
        r = _lever(c, est, other, T, seed)
        if r["p_meet"] >= P_TARGET:
            sentence = (
                f"mount pads of batch {other} ({ko / 1e6:.0f} MN/m as learned): p_meet "
                f"{r['p_meet']:.0%} at {r['impact_velocity_m_s']:.2f} m/s"
            )
            out.append({"lever": "pad_batch", "value": other, **r, "sentence": sentence})
    return out


def recut_lever(c, est) -> dict:
    """The last lever: a second cut of the part for the learned machine at the next
    shot's conditions (``design.recut_of``, the profile transcription, the problem's
    acceptance), designed and verified; its predicted verdict."""
    import tempfile
    from pathlib import Path

    import yaml

    from shockopt.config.schema import load_problem
    from shockopt.config.textfiles import read_yaml_mapping
    from shockopt.jobs.campaign import machine_values
    from shockopt.jobs.design import design

    batch, T = c.spec.next_batch, c.next_temperature
    problem_path = (c.path.parent / c.spec.problem).resolve()
    raw = read_yaml_mapping(problem_path, "name, model, ...")
    model = {**(raw.get("model") or {}), **machine_values(c, est, batch)}
    if T is not None:
        model["oil_temperature"] = float(T)
    target = raw.get("target")
    if isinstance(target, dict) and "file" in target:
        target["file"] = str((problem_path.parent / target["file"]).resolve())
    part = str((c.path.parent / c.spec.part).resolve())
    raw.update(model=model, name=f"{raw.get('name', 'campaign')}_recut")
    raw["design"] = {**(raw.get("design") or {}), "recut_of": part}
    raw["solver"] = {**(raw.get("solver") or {}), "transcription": "profile"}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "recut.yaml"
        path.write_text(yaml.safe_dump(raw, sort_keys=False))
        result = design(load_problem(path), baseline=False)
    if result.verified is None:
        why = result.message.split(";")[0][:200]
        sentence = f"a second cut for the learned machine could not be designed ({why})"
        return {"lever": "recut", "met": False, "sentence": sentence}
    m = result.verified.metrics
    verdict = "MEETS" if result.met else "does not meet (" + "; ".join(result.verdict.missed) + ")"
    where = f" at {T - 273.15:.1f} degC" if T is not None else ""
    return {
        "lever": "recut",
        "met": bool(result.met),
        "nrmse": float(m["nrmse"]),
        "peak_error": float(m["peak_error"]),
        "sentence": (
            f"a second cut of the part for the learned machine{where} (design.recut_of, "
            f"designed now): verified nrmse {m['nrmse'] * 100:.2f} %, peak error "
            f"{m['peak_error'] * 100:+.2f} % at {c.problem.model.impact_velocity:.3g} m/s: "
            f"{verdict}"
        ),
    }
