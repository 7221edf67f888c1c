"""The profile transcription: the part h(s) as the decision variable, and scenarios."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from shockopt.config.schema import Problem, ProblemError, load_problem
from shockopt.jobs.design import design
from shockopt.optimal.spline import StrokeSpline
from shockopt.physics.model import INDEX, PAPER, model_function
from shockopt.simulation.metrics import rms_difference


def profile_problem(**solver) -> Problem:
    return Problem(solver={"transcription": "profile", **solver})


# ----------------------------------------------------------------------- spline
@pytest.fixture(scope="module")
def spline():
    rng = np.random.default_rng(3)
    sp = StrokeSpline(20, 0.1)
    return sp, rng.normal(0.0, 1.0, sp.n)


def test_spline_derivatives_match_finite_differences(spline):
    sp, c = spline
    s = np.linspace(2e-4, 0.099, 200)
    ds = 1e-7
    fd1 = (sp.gap(s + ds, c) - sp.gap(s - ds, c)) / (2 * ds)
    d2 = 1e-6  # [m]: well below the finest knot spacing (0.3 mm at s = 0)
    fd2 = (sp.gap(s + d2, c) - 2 * sp.gap(s, c) + sp.gap(s - d2, c)) / d2**2
    np.testing.assert_allclose(sp.taper(s, c), fd1, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(sp.curvature(s, c), fd2, rtol=1e-4, atol=1e-2)


def test_spline_window_is_exact_on_its_range(spline):
    """A window of W coefficients gives the full spline wherever it claims to be exact."""
    sp, c = spline
    W, k0 = 6, 5
    lo, hi = sp.window_strokes(np.array([k0]), W)
    s_sym = ca.SX.sym("s")
    cw = ca.SX.sym("cw", W)
    f = ca.Function("w", [s_sym, cw], [sp.window_value(s_sym, cw, k0)])
    for s in np.linspace(lo[0], hi[0], 50):
        assert float(f(s, c[k0 : k0 + W])) == pytest.approx(sp.design_matrix([s])[0] @ c, abs=1e-12)


def test_spline_fit_reproduces_a_smooth_profile():
    sp = StrokeSpline(40, 0.1)
    s = np.linspace(0, 0.1, 400)
    h = 1e-3 * (1 + 4 * np.exp(-(((s - 0.02) / 0.01) ** 2)))
    c = sp.fit(s, h, np.log(0.2), np.log(12))
    assert np.max(np.abs(sp.gap(s, c) / h - 1)) < 0.02


# ----------------------------------------------------------------------- smooth pad
def test_smooth_pad_is_within_its_rounding_of_the_unilateral_pad():
    p = Problem().model.param_vector()
    smooth, exact = model_function("paper", "smooth"), model_function("paper", "unilateral")
    # the smooth pad rounds max(0, k d + c d'); here d' = 0 (cannon and block together)
    for d in (-1e-3, -1e-5, 1e-6, 1e-4, 5e-3):
        x = np.zeros(PAPER.nx)
        x[INDEX["x2"]] = d
        x[INDEX["v1"]] = x[INDEX["v2"]] = x[INDEX["v3"]] = 15.0
        F_s, F_u = float(smooth(x, 1e-3, p)[1]), float(exact(x, 1e-3, p)[1])
        assert 0.0 <= F_s - F_u <= 2.5e3 + 1e-6


# ----------------------------------------------------------------------- designs
@pytest.fixture(scope="module")
def profile_design():
    return design(profile_problem(), baseline=False)


def test_profile_design_of_the_reference_is_verified(profile_design):
    r = profile_design
    assert r.status == "converged", r.message
    pr = r.problem
    assert r.verified.metrics["nrmse"] <= 0.0415
    # predicted vs verified over the target's duration (the creep after it: issue 9 notes)
    pred, ver = (r.ocp.t, r.ocp.F_n), (r.verified.trajectory.t, r.verified.trajectory.F_n)
    assert rms_difference(pr.curve, pred, ver, span=pr.curve.duration) <= 1e-3
    # the verified part is exactly the optimized spline, over the whole stroke
    assert r.profile.stroke_m[0] == 0.0
    assert r.profile.stroke_m[-1] == pytest.approx(pr.design.stroke_limit)
    assert r.verified.limit_violations == []
    # its NLP bounds the closing speed at the horizon's end, not the damper force: no end
    # condition to verify (the time transcription's, SolvePolicy.end_slack)
    assert r.ocp.verified_end is None and r.summary()["end_condition"] is None
    assert "End of the event" not in r.report()


def test_a_profile_part_above_the_pressure_limit_is_backed_off_until_it_holds():
    """50 intervals: the collocation holds 250 MPa at its points, the part goes above it
    between them (252.7 MPa).  One back-off pass, warm from the solution's windows,
    iterate and multipliers: the part holds every limit, at a fit within 0.01 point."""
    r = design(profile_problem(intervals=50), baseline=False)
    stages = r.log.stages
    before = [s for s in stages if s.phase == "full" and s.start == "coarse solution"]
    passes = [s for s in stages if s.phase == "backoff"]
    assert before[0].converged and before[0].verified_limits_ok is False
    assert r.status == "converged" and r.verified.limit_violations == []
    assert len(passes) == 1 and passes[0].verified_limits_ok
    assert set(r.log.backoff.factors) == {"pressure"} == set(passes[0].factors)
    assert r.log.backoff.factors["pressure"] < 250 / 252
    assert abs(r.verified.metrics["nrmse"] - before[0].verified_nrmse) < 1e-4


@pytest.mark.slow
def test_a_finer_profile_mesh_converges_and_is_not_worse(profile_design):
    """200 intervals (about 1-2 minutes): the plain start from the 80-interval solution
    stalls (dual infeasibility near 8e-7; given way after 100 iterations); its retry
    with IPOPT's inertia-free curvature test converges, and the part verifies no worse than the
    100-interval one.  Before the retry no 200-interval start converged."""
    r = design(profile_problem(intervals=200), baseline=False)
    assert r.status == "converged" and r.log.fallback is None, r.message
    done = [s for s in r.log.stages if s.converged]
    assert done[-1].curvature_test and done[-1].start == "coarse solution"
    assert r.verified.metrics["nrmse"] <= profile_design.verified.metrics["nrmse"] + 1e-3


def test_profile_design_is_at_least_as_good_as_the_time_design(profile_design):
    time_design = design(Problem(), baseline=False)
    assert time_design.status == "converged"
    # the whole-stroke, smooth part must not fit worse than h(t) mapped to h(s)
    assert profile_design.verified.metrics["nrmse"] <= time_design.verified.metrics["nrmse"] + 2e-3


def test_a_scenario_list_of_one_is_the_plain_problem(profile_design):
    one = Problem(solver={"transcription": "profile"}, scenarios={"cases": [{"name": "only"}]})
    a, b = profile_design, design(one, baseline=False)
    assert a.status == b.status == "converged"
    assert b.verified.metrics["nrmse"] == pytest.approx(a.verified.metrics["nrmse"], abs=1e-9)
    np.testing.assert_allclose(b.profile.gap_m, a.profile.gap_m, rtol=1e-9)
    assert [row["name"] for row in b.scenarios] == ["only"]
    assert b.scenarios[0]["metrics"]["nrmse"] == pytest.approx(a.verified.metrics["nrmse"])


def test_taper_limit_holds_on_the_verified_part():
    solver = {"transcription": "profile"}
    r = design(Problem(solver=solver, design={"taper_limit": 2.0}), baseline=False)
    assert r.status == "converged", r.message
    taper = r.verified.trajectory.summary["limits"]["taper"]
    assert taper["limit"] == 2.0 and taper["value"] <= 2.0 * (1 + 1e-3)


# ----------------------------------------------------------------------- problem files
def write(tmp_path, text):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    return path


def test_a_grid_of_scenarios_expands_to_every_combination(tmp_path):
    path = write(
        tmp_path,
        "solver: {transcription: profile}\n"
        "scenarios:\n  grid: {consistency: [0.9, 1.0, 1.1], pad_stiffness: [0.9, 1.0, 1.1]}\n",
    )
    pr = load_problem(path).to_domain()
    cases = pr.scenario_list()
    assert len(cases) == 9
    K = sorted({c[2].model.consistency for c in cases})
    np.testing.assert_allclose(K, [0.495, 0.55, 0.605])


@pytest.mark.parametrize(
    "text, needle",
    [
        ("scenarios: {grid: {consistency: [0.9, 1.1]}}\n", "solver.transcription: profile"),
        (
            "solver: {transcription: profile}\nscenarios: {grid: {colour: [1.0]}}\n",
            "colour: not a model value",
        ),
        (
            "solver: {transcription: profile}\n"
            "scenarios: {cases: [{name: a, model: {flow_index: 3}}]}\n",
            "model.flow_index",
        ),
        (
            "solver: {transcription: profile}\ndesign: {end_time: free, "
            "end_time_bounds: [5 ms, 12 ms]}\n",
            "solver.transcription: time",
        ),
    ],
)
def test_bad_scenarios_are_refused_with_the_key(tmp_path, text, needle):
    with pytest.raises(ProblemError) as e:
        load_problem(write(tmp_path, text))
    assert str(tmp_path / "p.yaml") in str(e.value) and needle in str(e.value)


def test_a_mean_over_pad_batches_is_no_worse_than_the_nominal_part():
    """Three pad stiffnesses, mean objective (about 12 s): the shared part's mean nrmse^2,
    verified, is at most the nominal-only part's on the same scenarios (it is optimal for
    that mean, which starts at the nominal-only part; the margin is the shooting's
    prediction error).  The peak band is 20 % (18 % aimed at): the nominal-only part
    holds it in every scenario, so it is a feasible part of the shared NLP (with the
    default 10 % the soft pad's peak, 13 % low, is not, and the shared part gives up fit
    to hold it: test_shooting.py)."""
    pr = Problem(
        solver={"transcription": "profile"},
        design={"robust": "mean"},
        scenarios={"grid": {"pad_stiffness": [0.9, 1.0, 1.1]}},
        tolerances={"acceptance": {"peak_error": 0.2}},
    )
    r = design(pr, baseline=False)
    assert r.status == "converged", r.message
    assert all(abs(v["metrics"]["peak_error"]) <= 0.18 for v in r.nominal_only)
    shared = np.mean([v["metrics"]["nrmse"] ** 2 for v in r.scenarios])
    alone = np.mean([v["metrics"]["nrmse"] ** 2 for v in r.nominal_only])
    assert shared <= alone * (1 + 1e-3)
    pred = {sc["name"]: sc["fit_nrmse"] for sc in r.ocp.scenarios}
    for v in r.scenarios:  # what is verified is what was optimized, in every scenario
        assert abs(v["metrics"]["nrmse"] - pred[v["name"]]) <= 1e-3
