"""What a design folder holds beside its plots so that its report can be built again
from the folder alone (``shockopt report DIR``): the problem as designed
(problem.json), the target and its corridor (target.csv), the predicted force
(predicted.csv), the acceptance criteria and the provenance (in summary.json)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from shockopt.folders import write_csv, write_json
from shockopt.physics.parameters import PARAMETERS


def acceptance_of(problem) -> dict:
    """The criteria a design is judged by: the problem's ``tolerances.acceptance`` (the
    same the tolerance analysis counts), else its defaults; the corridor when the target
    has one.  Every design limit must hold as well."""
    given = problem.acceptance_given
    corridor = problem.curve.corridor
    return {
        **problem.acceptance,
        "corridor": None if corridor is None else corridor.describe(),
        "source": "tolerances.acceptance" if given else "defaults (no tolerances: block)",
    }


def problem_record(problem) -> dict:
    """problem.json: the values the design used (SI), whether the file gave each model
    value (``given``) or it is the reference default of model.md."""
    m = problem.model
    given = m.given
    model = {
        p.key: {
            "label": p.label,
            "value": getattr(m, p.key),
            "si": p.si,
            "display": p.display,
            "factor": p.factor,
            "given": p.key in given,
        }
        for p in PARAMETERS
        if p.used_by(m.shock)
    }
    return {
        "name": problem.name,
        "description": problem.description,
        "source": problem.source,
        "damping_law": m.damping_law,
        "oil_temperature_K": m.oil_temperature,
        "effective_consistency": m.effective_consistency,
        "model": model,
        "target": problem.target,
        "design": _fields(problem.design),
        "pulse_threshold": problem.simulation.pulse_threshold,
        "solver": {k: v for k, v in _fields(problem.solver).items() if k != "ipopt"},
    }


def _fields(settings) -> dict:
    """A settings object's fields as problem.json writes them (free bounds as min/max)."""
    out = dataclasses.asdict(settings)
    if "free" in out:
        out["free"] = {k: {"min": b.min, "max": b.max} for k, b in settings.free.items()}
    return out


def write_record(folder: Path, problem, predicted=None) -> None:
    """problem.json, target.csv and (optimal designs) predicted.csv into ``folder``."""
    write_json(folder / "problem.json", problem_record(problem))
    c = problem.curve
    t = np.linspace(0.0, c.duration, 2001)
    cols = {"time_s": t, "target_force_N": c.force(t)}
    if c.corridor is not None:
        cols["corridor_lower_N"], cols["corridor_upper_N"] = c.corridor_at(t)
    write_csv(folder / "target.csv", cols)
    if predicted is not None:
        write_csv(
            folder / "predicted.csv", {"time_s": predicted[0], "muzzle_force_N": predicted[1]}
        )
