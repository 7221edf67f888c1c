"""The reduced-space (single-shooting) design of one part for several scenarios."""

from __future__ import annotations

import json
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from shockopt.config.schema import Problem, ProblemError, load_problem
from shockopt.jobs.design import design, verify_profile
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.profile import PATHS
from shockopt.optimal.shooting import KS_RHO, KS_TAU, ProfileShooting
from shockopt.physics.shaft import Profile
from shockopt.simulation.metrics import nrmse, peak_of
from shockopt.simulation.simulate import Gap, simulate

TAPER = (np.array([0.0, 0.02, 0.1]), np.array([2.0e-3, 1.2e-3, 1.0e-3]))  # a plain part


@pytest.fixture(scope="module")
def shooting():
    pr = Problem(solver={"transcription": "profile"}).to_domain()
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    c = tr.spline.fit(*TAPER, *tr.ln_bounds)
    start = tr._start(np.array([]), c)
    return pr, tr, c, start


def test_adjoint_gradients_match_central_differences(monkeypatch):
    """The CVODES adjoint (chunked, every step a checkpoint) of the fit and of the
    pressure aggregate against central differences along three directions, both at
    tight tolerances (at the optimizer's rtol 1e-5 the differences are noise)."""
    import shockopt.optimal.shooting as shooting_module

    monkeypatch.setattr(shooting_module, "RTOL", 1e-10)
    monkeypatch.setattr(shooting_module, "ATOL", 1e-13)
    pr = Problem(solver={"transcription": "profile"}).to_domain()
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    c = tr.spline.fit(*TAPER, *tr.ln_bounds)
    nlp, names, _, _, fits = tr._nlp(tr._start(np.array([]), c), {(0, PATHS.index("pressure"))})
    assert names[0] == ("pressure", 1)  # the first row; the variables are (c, t)
    row = ca.Function("g", [nlp["x"]], [nlp["g"][0]])
    w = ca.MX.sym("w", c.size)
    outs = ca.Function("o", [w], [ca.vertcat(fits(w), row(ca.vertcat(w, 0.0)))])
    J = np.asarray(ca.Function("J", [w], [ca.jacobian(outs(w), w)])(c))
    rng = np.random.default_rng(1)
    for d in (rng.standard_normal(c.size), np.eye(c.size)[5], np.eye(c.size)[20]):
        eps = 1e-3
        fd = (np.asarray(outs(c + eps * d)) - np.asarray(outs(c - eps * d))).ravel() / (2 * eps)
        assert np.allclose(J @ d, fd, rtol=1e-3, atol=1e-3 * np.abs(J).max(axis=1))


def test_the_prediction_is_the_simulation(shooting):
    """The fit the optimizer sees is the verified nrmse of the same part (smooth pad,
    CVODES at rtol 1e-5, against the simulator's unilateral pad at 1e-8)."""
    pr, tr, c, start = shooting
    fits = tr._nlp(start, set())[4]
    predicted = float(np.sqrt(np.asarray(fits(c)).ravel()[0]))
    s = tr.spline.samples(50)
    verified = verify_profile(pr, Profile(s, tr.spline.gap(s, c), 0.0)).metrics["nrmse"]
    assert abs(predicted - verified) <= 5e-4


def test_each_scenario_is_fitted_to_its_own_target():
    """Two cases, one with its own (half-sine) target: each predicted fit is the verified
    nrmse against that scenario's own target (and they differ)."""
    pr = Problem(
        solver={"transcription": "profile"},
        scenarios={"cases": [{"name": "breech"}, {"name": "sine", "target": {
            "kind": "half_sine", "peak": "9 MN", "duration": "10 ms"}}]},
    ).to_domain()  # fmt: skip
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    c = tr.spline.fit(*TAPER, *tr.ln_bounds)
    fits = tr._nlp(tr._start(np.array([]), c), set())[4]  # of the part (no free values)
    predicted = np.sqrt(np.asarray(fits(c)).ravel())
    s = tr.spline.samples(50)
    part = Profile(s, tr.spline.gap(s, c), 0.0)
    verified = [verify_profile(p, part).metrics["nrmse"] for _, _, p, _ in pr.scenario_list()]
    assert np.allclose(predicted, verified, atol=5e-4)
    assert abs(verified[0] - verified[1]) > 1e-2


def test_the_path_aggregate_bounds_the_maximum(shooting):
    """KS_j >= max g_j - 1 (conservative for peaks wider than tau) and exceeds it by at
    most ln(horizon / tau) / rho (a plateau over the whole horizon)."""
    pr, tr, c, start = shooting
    nlp, names, *_ = tr._nlp(start, {(0, j) for j in range(len(PATHS))})
    assert [name for name, _ in names[: len(PATHS)]] == list(PATHS)
    g = ca.Function("g", [nlp["x"]], [nlp["g"]])
    ks = np.asarray(g(np.append(c, 0.0))).ravel()[: len(PATHS)]  # variables (c, t)
    top = tr._event(0, c, tr._param_vector(0, np.array([])))[1].max(axis=1) - 1
    assert np.all(ks >= top - 1e-3)
    assert np.all(ks <= top + np.log(1 / KS_TAU) / KS_RHO + 1e-3)


def test_the_reverse_mode_jacobian_is_the_forward_one(monkeypatch):
    """The SQP's NLP (``_reverse_mode``: its rows' Jacobian by one adjoint sweep per row of
    an event) against the same NLP differentiated forward (CVODES' forward sensitivities,
    one direction per variable), both at tight tolerances, on two scenarios with every
    path and the peak band as rows: the same values and, row by row, the same Jacobian to
    1e-5 of the row's largest entry."""
    import shockopt.optimal.shooting as shooting_module

    monkeypatch.setattr(shooting_module, "RTOL", 1e-10)
    monkeypatch.setattr(shooting_module, "ATOL", 1e-13)
    monkeypatch.setattr(shooting_module, "ADJOINT_OPTIONS", {"quad_err_con": True, "abstol": 1e-13})
    pr = Problem(
        solver={"transcription": "profile"},
        scenarios={"grid": {"consistency": [0.9, 1.1]}},
    ).to_domain()
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    c = tr.spline.fit(*TAPER, *tr.ln_bounds)
    start = tr._start(np.array([]), c)
    every = {(i, j) for i in range(2) for j in range(len(tr.paths))}
    nlp = tr._nlp(start, every)[0]
    w0 = np.concatenate([c, [1.0, 1.0]])  # (c, t, z)
    out = {}
    for mode, given in (("reverse", shooting_module._reverse_mode(nlp)), ("forward", nlp)):
        w, g = given["x"], ca.vertcat(given["f"], given["g"])
        J = ca.Function("J", [w], [g, ca.jacobian(g, w)], {"ad_weight": 0.0})
        out[mode] = [np.asarray(v) for v in J(w0)]
    (g_r, J_r), (g_f, J_f) = out["reverse"], out["forward"]
    assert np.array_equal(g_r, g_f)
    scale = np.maximum(np.abs(J_f).max(axis=1, keepdims=True), 1e-300)
    assert np.all(np.abs(J_r - J_f) <= 1e-5 * scale)


def test_worst_case_is_active_on_two_scenarios_and_beats_the_nominal_part():
    """Oil 10 % thinner and thicker: at the worst-case optimum both scenarios are at
    the bound (otherwise the epigraph is not working), the worst is lower than the
    nominal-only part's on the same scenarios, and every prediction is verified."""
    pr = Problem(
        solver={"transcription": "profile"},
        design={"robust": "worst"},
        scenarios={"grid": {"consistency": [0.9, 1.1]}},
    )
    r = design(pr, baseline=False)
    assert r.status == "converged", r.message
    pred = sorted(sc["fit_nrmse"] for sc in r.ocp.scenarios)
    assert pred[-1] - pred[-2] <= 1e-3 * pred[-1]
    worst = max(v["metrics"]["nrmse"] for v in r.scenarios)
    assert worst < max(v["metrics"]["nrmse"] for v in r.nominal_only) - 1e-3
    by = {sc["name"]: sc["fit_nrmse"] for sc in r.ocp.scenarios}
    for v in r.scenarios:
        assert abs(v["metrics"]["nrmse"] - by[v["name"]]) <= 1e-3


def test_a_shooting_solve_that_stops_early_is_a_failure_with_its_diagnosis(shooting):
    """Three SQP iterations per attempt from a plain part (scaled, then unscaled from
    where it stopped): reported as failed, with the solver's own status and all six
    iterations, never as a result."""
    from shockopt.jobs.design import diagnosis
    from shockopt.optimal.base import Guess

    pr, *_ = shooting
    pr = pr.with_solver(max_iter=3)
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    res = tr.solve(Guess(None, None, None, {}, TAPER))
    assert res.status == "failed" and res.iterations == 6
    text = diagnosis(res)
    assert "SQP" in text and "Maximum_Iterations_Exceeded" in text and "6 iterations" in text


@pytest.mark.parametrize(
    "text, needle",
    [
        (
            "solver: {transcription: profile}\ndesign: {per_shot: [impact_velocity]}\n"
            "scenarios: {grid: {consistency: [0.9, 1.1]}}\n",
            "must also be in design.free",
        ),
        (
            "solver: {transcription: profile}\ndesign: {per_shot: [impact_velocity], "
            "free: {impact_velocity: {min: 14 m/s, max: 16 m/s}}}\n",
            "needs a scenarios: block",
        ),
        ("design: {per_shot: [moving_mass]}\n", "design.per_shot"),
    ],
)
def test_bad_per_shot_parameters_are_refused(tmp_path, text, needle):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ProblemError) as e:
        load_problem(path)
    assert str(path) in str(e.value) and needle in str(e.value)


@pytest.mark.slow
def test_robust_yaml_holds_nine_scenarios_from_its_exported_part(tmp_path):
    """problems/robust.yaml (about 2 min): the exported profile.csv, simulated with every
    scenario's values and its impact velocity from summary.json, gives the nrmse and peak
    error summary.json reports for that scenario, and meets the file's criteria in all
    nine (|peak error| <= 10 %, nrmse <= 8 %: issue 31).  Since the shared NLP holds each
    scenario's peak in the band, the worst nrmse is no longer the minimax's 6.0 % of
    issue 9 (6.3 %): the part trades fit for the peak band."""
    pr = load_problem("problems/robust.yaml").to_domain()
    r = design(pr, baseline=False)
    assert r.status == "converged", r.message
    out = r.save(tmp_path / "robust")
    table = np.genfromtxt(out / "profile.csv", delimiter=",", names=True)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"]["met"]
    for case, row in zip(pr.scenario_list(), summary["scenarios"], strict=True):
        p = case.problem.with_model(impact_velocity=row["per_shot"]["impact_velocity"])
        sim = simulate(p, Gap.profile(table["stroke_m"], table["gap_m"]))
        fit = nrmse(p.curve, sim.t, sim.F_n)
        peak = peak_of(sim.t, sim.F_n)[1] / p.curve.peak - 1
        # the same part as the design's verification, through profile.csv's 9 digits
        assert abs(fit - row["verified"]["nrmse"]) <= 1e-4, case.name
        assert abs(peak - row["verified"]["peak_error"]) <= 1e-4, case.name
        assert fit <= 0.08 and abs(peak) <= 0.10, (case.name, fit, peak)


def test_a_shared_part_meets_the_peak_band_in_every_scenario():
    """Soft and hard pads (pad stiffness x 0.9 and x 1.1): the part designed for the
    nominal values alone misses the peak band on the soft pad (its peak about 13 % low
    against |peak error| <= 10 %); the shared part, whose NLP holds each scenario's peak
    in the band less design.margin (10 % of it: 9 %), meets every criterion in both,
    verified with each scenario's values."""
    pr = Problem(
        solver={"transcription": "profile"},
        design={"robust": "worst"},
        scenarios={"grid": {"pad_stiffness": [0.9, 1.1]}},
    )
    r = design(pr, baseline=False)
    assert r.status == "converged", r.message
    soft = min(r.nominal_only, key=lambda v: v["metrics"]["peak_error"])
    assert soft["metrics"]["peak_error"] < -0.10
    # predicted (the optimizer's smooth pad) within the aimed band, verified within the bound
    band = 0.10 * (1 - pr.design.margin)
    for sc in r.ocp.scenarios:
        assert abs(sc["F_n"].max() / r.problem.curve.peak - 1) <= band + 1e-6, sc["name"]
    for v in r.scenarios:
        assert abs(v["metrics"]["peak_error"]) <= 0.10, (v["name"], v["metrics"])
    assert r.verdict.met and all(s.met for s in r.verdict.scenarios)


def test_a_band_no_part_can_hold_falls_back_to_the_part_without_it():
    """Pads half and one and a half as stiff with the peak held within 1 %: no shared
    part holds that in both, so the shared solve without the acceptance rows gives the
    part, the log says so, and the verdict says DOES NOT MEET."""
    pr = Problem(
        solver={"transcription": "profile"},
        design={"robust": "worst"},
        scenarios={"grid": {"pad_stiffness": [0.5, 1.5]}},
        tolerances={"acceptance": {"peak_error": 0.01}},
    )
    r = design(pr, baseline=False)
    assert r.status == "converged", r.message
    assert r.log.fallback and "without those rows" in r.log.fallback
    labels = [s.label for s in r.log.stages]
    assert any(label.endswith("without the acceptance rows") for label in labels)
    assert not r.verdict.met


@pytest.mark.slow
def test_robust_yaml_takes_one_path_in_fresh_processes(tmp_path):
    """Two runs of problems/robust.yaml, each `shockopt design` in its own fresh process,
    side by side (about 80 s): the same iterations in every stage and the same part to
    1e-6 relative (issue 42; docs/speed.md: from a start perturbed at round-off the path
    does change, which this does not claim)."""
    runs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "shockopt",
                "design",
                "problems/robust.yaml",
                "--quiet",
                "--no-pdf",
                "--out",
                str(tmp_path / f"run{i}"),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )  # fmt: skip
        for i in (1, 2)
    ]
    assert [p.wait(timeout=900) for p in runs] == [0, 0]
    summaries = [json.loads((tmp_path / f"run{i}/summary.json").read_text()) for i in (1, 2)]
    stages = [[(s["phase"], s["iterations"]) for s in d["stages"]] for d in summaries]
    assert stages[0] == stages[1] and summaries[0]["iterations"] == summaries[1]["iterations"]
    parts = [
        np.genfromtxt(tmp_path / f"run{i}/profile.csv", delimiter=",", names=True) for i in (1, 2)
    ]
    assert np.array_equal(parts[0]["stroke_m"], parts[1]["stroke_m"])
    assert np.allclose(parts[0]["gap_m"], parts[1]["gap_m"], rtol=1e-6, atol=0)
