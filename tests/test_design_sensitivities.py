"""The design's sensitivities to the machine's values (shockopt.optimal.design_sensitivity):
against the NLP re-solved at moved values (the local derivative), against re-designs at
+-5 % (what a user would do), and as the user sees them (the terminal, the report)."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from shockopt.config.schema import load_problem
from shockopt.domain.problem import as_domain
from shockopt.jobs.design import design
from shockopt.optimal.collocation import TimeCollocation
from shockopt.optimal.design_sensitivity import _Rebuilt, moved, values_of, what_helps
from shockopt.optimal.formulation import Formulation

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def reference():
    return design(load_problem(ROOT / "problems" / "reference.yaml"), baseline=False)


def test_the_values_are_those_the_model_reads_and_the_design_does_not_choose(reference):
    keys = values_of(reference.problem)
    assert {"impact_velocity", "pad_stiffness", "moving_mass"} <= set(keys)
    # the reference's oil is incompressible: no column, no bulk modulus
    assert "oil_column" not in keys and "bulk_modulus" not in keys
    machine = as_domain(load_problem(ROOT / "problems" / "machine.yaml"))
    assert {"oil_column", "bulk_modulus"} <= set(values_of(machine))
    free = machine.with_design(free={"oil_column": {"min": 0.04, "max": 0.12}})
    assert "oil_column" not in values_of(free)  # chosen by the design: zero by the envelope


def _tight_resolves(r, key, step):
    """The NLP solved again, warm, to a tight tolerance at the value times 1 -+ step: its
    fit and collocation peak error at each (the local derivative by re-solves)."""
    res, state = r.ocp, r.ocp.nlp_state
    out = []
    for factor in (1.0 - step, 1.0 + step):
        pr = moved(r.problem, key, factor)
        solver = dataclasses.replace(pr.solver, tol=1e-13)
        tr = TimeCollocation(Formulation.of(pr), solver, state["mesh"], state["aim"])
        again = tr.solve(None, warm=res.warm, max_iter=200)
        assert again.status == "converged"
        rebuilt = _Rebuilt(pr, state)
        w = again.warm["x"]
        out.append((np.sqrt(rebuilt.fit(w)), rebuilt.peak_error(w)))
    (n0, p0), (n1, p1) = out
    return (n1 - n0) / (2 * step) / 100, (p1 - p0) / (2 * step) / 100


@pytest.mark.parametrize("key", ["pad_stiffness", "impact_velocity", "moving_mass"])
def test_the_kkt_sensitivity_is_the_nlps_own_derivative(reference, key):
    # the barrier KKT solve against the NLP re-solved at +-0.1 %: the same derivative.
    # The explicit term is half of it: without it the pad's peak term is -0.75 points
    # per %, against +0.165 re-solved
    s = reference.sensitivities[key]
    d_nrmse, d_peak = _tight_resolves(reference, key, 1e-3)
    assert s["peak_error_per_percent"] == pytest.approx(d_peak, rel=0.05)
    assert s["nrmse_per_percent"] == pytest.approx(d_nrmse, rel=0.25, abs=2e-6)


def _redesigned(problem, key, step=0.05):
    """The verified nrmse and peak error of the design at the value times 1 - step, 1,
    1 + step."""
    rows = []
    for factor in (1.0 - step, 1.0, 1.0 + step):
        r = design(moved(problem, key, factor), baseline=False)
        assert r.status == "converged"
        rows.append((r.verified.metrics["nrmse"], r.verified.metrics["peak_error"]))
    return np.array(rows)


def _agrees(predicted_per_percent, lo, mid, hi, step=0.05):
    """The sensitivity against the re-designs at +-step: where the re-designs' linear
    part is larger than their curvature over the step (the secant measures a slope), the
    sign agrees and the size is within a factor of 2; where it is not (the value sits
    at the metric's stationary point), the sensitivity predicts no larger a change over
    the step than the re-designs make."""
    secant = (hi - lo) / 2.0  # the change per step
    curvature = (hi + lo - 2.0 * mid) / 2.0
    linear = predicted_per_percent * step * 100
    if abs(secant) > abs(curvature):
        return np.sign(linear) == np.sign(secant) and 0.5 <= linear / secant <= 2.0
    return abs(linear) <= abs(secant) + abs(curvature)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, key",
    [
        ("reference", "pad_stiffness"),
        ("reference", "impact_velocity"),
        ("machine", "oil_column"),
        ("machine", "pad_stiffness"),
        ("machine", "impact_velocity"),
    ],
)
def test_the_sensitivities_agree_with_re_designs_at_five_percent(name, key):
    problem = as_domain(load_problem(ROOT / "problems" / f"{name}.yaml"))
    s = design(problem, baseline=False).sensitivities[key]
    rows = _redesigned(problem, key)
    for j, metric in enumerate(("nrmse", "peak_error")):
        lo, mid, hi = rows[:, j]
        assert _agrees(s[f"{metric}_per_percent"], lo, mid, hi), (metric, s, rows)


def test_what_helps_ranks_the_missed_criterion_in_the_direction_that_helps():
    sens = {
        "a": {"nrmse_per_percent": 1e-5, "peak_error_per_percent": -2e-3},
        "b": {"nrmse_per_percent": -3e-4, "peak_error_per_percent": 1e-3},
    }
    sens = {
        k: {**v, "value": 1.0, "unit": "-", "nrmse_per_unit": 0.0, "peak_error_per_unit": 0.0}
        for k, v in sens.items()
    }
    # peak 18 % low, outside +-10 %: a lower 'a' raises it by 0.2 points per %, first
    low = what_helps(
        {"impact_velocity": sens["a"], "pad_stiffness": sens["b"]},
        {"nrmse": 0.05, "peak_error": -0.18},
        {"nrmse": 0.08, "peak_error": 0.1},
    )
    assert low["criterion"] == "peak error"
    first, second = low["rows"]
    assert (first["value"], first["change"]) == ("impact_velocity", "lower")
    assert first["peak_error_points_per_percent"] == pytest.approx(0.2)
    assert (second["value"], second["change"]) == ("pad_stiffness", "higher")
    # met: ranked by the fit, the value that lowers the nrmse first
    met = what_helps(
        {"impact_velocity": sens["a"], "pad_stiffness": sens["b"]},
        {"nrmse": 0.05, "peak_error": -0.05},
        {"nrmse": 0.08, "peak_error": 0.1},
    )
    assert met["criterion"] == "nrmse"
    assert met["rows"][0]["value"] == "pad_stiffness" and met["rows"][0]["change"] == "higher"
    assert met["rows"][0]["nrmse_points_per_percent"] == pytest.approx(-0.03)


@pytest.mark.slow
def test_a_design_that_does_not_meet_names_the_two_values_that_help_most(tmp_path, run_cli):
    out = tmp_path / "machine"
    code, _, err = run_cli("design", ROOT / "problems" / "machine.yaml", "--out", out, "--no-pdf")
    assert code == 5
    line = next(ln for ln in err.splitlines() if ln.startswith("would help"))
    assert line.startswith("would help the peak error most")
    pattern = r"the ([a-z ]+) [a-zA-Z_0-9]+ 1 % (higher|lower): peak error ([-+.\d]+)"
    named = re.findall(pattern, line)
    assert len(named) == 2
    s = json.loads((out / "summary.json").read_text())
    rows = s["what_would_help"]["rows"]
    assert [r["label"].rsplit(" ", 1)[0] for r in rows[:2]] == [n for n, _, _ in named]
    for (_, way, points), row in zip(named, rows, strict=False):
        assert way == row["change"] and float(points) == pytest.approx(
            row["peak_error_points_per_percent"], abs=0.006
        )
        assert float(points) > 0  # the peak is low: each raises it
    # every value of the summary's block, as fractions per 1 % and per unit
    for v in s["design_sensitivities"].values():
        assert {"nrmse_per_percent", "peak_error_per_percent", "nrmse_per_unit"} <= set(v)
    # the report's table, as drawn: one row per value, the unit in its header
    html = (out / "report.html").read_text()
    start = html.index('id="what-helps"')
    table = html[start : html.index("</table>", start)]
    assert "[points per 1 %]" in table and table.count("<tr>") == len(rows) + 1
    assert "oil column at stroke 0" in table and "1 % lower" in table
