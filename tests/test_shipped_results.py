"""The committed results re-verified: each shipped profile.csv, simulated again over the
whole pulse with its problem (and its free parameters), gives the metrics its
summary.json reports, within 0.1 point."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shockopt.config.schema import load_problem
from shockopt.physics.parameters import FREEABLE, apply_free, free_key
from shockopt.simulation.metrics import simulation_metrics
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).parent.parent
SHIPPED = [
    ("results/reference/design", "problems/reference.yaml"),
    ("results/codesign/design", "problems/codesign.yaml"),
    ("results/reference/reverse", "problems/reference.yaml"),
]


def shipped_params(problem, summary) -> dict:
    if "moving_mass_kg" in summary and "free_parameters" not in summary:  # reverse method
        return {"moving_mass": summary["moving_mass_kg"]}
    keys = {free_key(n): n for n in FREEABLE}
    return {keys[k]: v for k, v in summary["free_parameters"].items()}


@pytest.mark.parametrize("folder,problem_file", SHIPPED, ids=[s[0] for s in SHIPPED])
def test_shipped_design_reverifies(folder, problem_file):
    summary = json.loads((ROOT / folder / "summary.json").read_text())
    problem = load_problem(ROOT / problem_file).to_domain()
    problem = problem.with_model(
        **apply_free(shipped_params(problem, summary), problem.model.shock_mass)
    )
    data = np.loadtxt(ROOT / folder / "profile.csv", delimiter=",", skiprows=1)
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(problem.design.stroke_limit)
    sim = simulate(problem, Gap.profile(data[:, 0], data[:, 1]))
    again = simulation_metrics(problem, sim)
    shipped = summary["verified"]
    assert again["nrmse"] == pytest.approx(shipped["nrmse"], abs=1e-3)
    assert again["peak_error"] == pytest.approx(shipped["peak_error"], abs=1e-3)
    assert again["impulse_error"] == pytest.approx(shipped["impulse_error"], abs=1e-3)
    assert again["ended_by"] == shipped["ended_by"] != "stroke_limit"
    # the whole pulse: the run went on past the target's end until the muzzle unloaded
    assert sim.t[-1] >= problem.curve.duration and sim.F_n[-1] <= 0.01 * problem.curve.peak


def test_shipped_robust_design_reverifies_in_every_scenario():
    """results/robust/design: its profile.csv, simulated with every scenario's values and
    that scenario's impact velocity (design.per_shot) from summary.json, gives the
    nrmse its summary reports for that scenario, and meets the acceptance criteria in
    every one (issue 31: nrmse <= 8 %, |peak error| <= 10 %; the worst-case fit alone,
    5.68 % worst, left three soft-pad peaks 12.7-13.4 % low), the nominal within 4.4 %."""
    folder = ROOT / "results/robust/design"
    summary = json.loads((folder / "summary.json").read_text())
    problem = load_problem(ROOT / "problems/robust.yaml").to_domain()
    data = np.loadtxt(folder / "profile.csv", delimiter=",", skiprows=1)
    rows = {row["name"]: row for row in summary["scenarios"]}
    fits = {}
    for name, _, p, _ in problem.scenario_list():
        p = p.with_model(**rows[name]["per_shot"])
        sim = simulate(p, Gap.profile(data[:, 0], data[:, 1]))
        m = simulation_metrics(p, sim)
        fits[name] = m["nrmse"]
        assert abs(fits[name] - rows[name]["verified"]["nrmse"]) <= 1e-3
        assert m["nrmse"] <= 0.08 and abs(m["peak_error"]) <= 0.10, (name, m)
    assert fits["K x1 k_p x1"] <= 0.044 and summary["verdict"]["met"]
