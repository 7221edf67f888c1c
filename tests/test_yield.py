"""``design.robust: yield``: its samples, its surrogate against the simulation and
against known probabilities, and the part it designs against a Monte Carlo."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import Problem, ProblemError, load_problem
from shockopt.jobs.design import verify_profile
from shockopt.optimal.candidates import part_of
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.shooting import ProfileShooting
from shockopt.optimal.strategy import solve_optimal
from shockopt.optimal.yield_surrogate import BANDWIDTH_FLOOR, YieldSurrogate
from shockopt.physics.shaft import Profile

#: tolerance.yaml's scatter (problems/tolerance.yaml), 6 design samples
SCATTER = {
    "seed": 1,
    "inputs": {
        "oil_temperature": {"distribution": "normal", "std": "1 K"},
        "consistency": {"distribution": "normal", "rel_std": "2 %"},
        "flow_index": {"distribution": "normal", "std": 0.002},
        "pad_stiffness": {"distribution": "uniform", "rel_half_width": "10 %"},
        "impact_velocity": {"distribution": "normal", "std": "0.1 m/s"},
        "gap_offset": {"distribution": "normal", "std": "5 um"},
        "gap_waviness": {"distribution": "normal", "std": "2 um", "wavelength": "20 mm"},
    },
    "acceptance": {"nrmse": "6 %", "peak_error": "10 %", "time_to_peak_error": "0.2 ms"},
}


def yield_problem(samples=6, **design) -> Problem:
    return Problem(
        model={"oil_temperature": "40 degC"},
        solver={"transcription": "profile"},
        design={"robust": "yield", "yield_samples": samples, **design},
        tolerances=SCATTER,
    )


def test_the_samples_are_the_tolerances_seeded_draw():
    """The nominal values and yield_samples samples: the same for the same seed, others
    for another; each sample's machining error and model values are its draw's."""
    pr = yield_problem()
    cases = pr.to_domain().scenario_list()
    assert [c.name for c in cases] == ["nominal"] + [f"sample {i}" for i in range(1, 7)]
    assert cases[0].problem.model == pr.to_domain().model and cases[0].error == (0.0,) * 4
    again = yield_problem().to_domain().scenario_list()
    assert [c.error for c in again] == [c.error for c in cases]
    drawn = pr.tolerances.draw(pr.model, 6, spread=True)
    for i, case in enumerate(cases[1:]):
        assert case.problem.model.impact_velocity == pytest.approx(drawn["impact_velocity"][i])
        assert case.error[0] == pytest.approx(drawn["gap_offset"][i])
        assert case.error[2] == pytest.approx(2 * math.pi / 0.02)
    other = Problem(**{**pr.model_dump(), "tolerances": {**SCATTER, "seed": 2}})
    assert other.to_domain().scenario_list()[1].error != cases[1].error


@pytest.mark.parametrize(
    "change, where",
    [
        ({"tolerances": None}, "design.robust"),
        ({"scenarios": {"grid": {"consistency": [0.9, 1.1]}}}, "scenarios"),
        ({"design": {"free": {"impact_velocity": {"min": 14, "max": 16}}}}, "design.free"),
        ({"solver": {"transcription": "time"}}, "design.robust"),
        # a scatter around a temperature the model does not have (drawn before the check,
        # it once raised a TypeError with a traceback)
        ({"model": None}, "tolerances.inputs.oil_temperature"),
    ],
)
def test_a_yield_design_names_what_it_cannot_take(tmp_path, change, where):
    """Every misuse is one message naming the key: no scatter, a scenarios: block beside
    the samples, free parameters, a transcription of h(t), a temperature scatter with no
    nominal temperature."""
    import yaml

    doc = {
        "name": "y",
        "model": {"oil_temperature": "40 degC"},
        "solver": {"transcription": "profile"},
        "design": {"robust": "yield"},
        "tolerances": SCATTER,
    }
    for k, v in change.items():
        doc[k] = {**doc[k], **v} if isinstance(v, dict) and k in doc and k != "scenarios" else v
    for key in ("tolerances", "model"):
        if doc[key] is None:
            del doc[key]
    path = tmp_path / "y.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ProblemError) as e:
        load_problem(path)
    assert where in str(e.value) and "yield" in str(e.value)


@pytest.fixture(scope="module")
def nominal_part():
    """The part designed for the nominal values alone, the yield transcription and every
    sample's estimates with that part."""
    pr = yield_problem().to_domain()
    res, _ = solve_optimal(pr.nominal())
    tr = ProfileShooting(Formulation.of(pr), pr.solver)
    c = tr.spline.fit(*res.profile, *tr.ln_bounds)
    S = len(tr.formulation.scenarios)
    est = tr._margins(c, [np.array([])] * S)[1]
    # the spline itself over the whole stroke (part_of holds the gap beyond the nominal
    # event's stroke, which samples with a softer pad or thinner oil pass)
    s = tr.spline.samples(50)
    return pr, tr, c, est, Profile(s, tr.spline.gap(s, c), reached_m=float(s[-1]))


def test_the_surrogate_is_the_simulation_near_the_peak(nominal_part):
    """Each sample's nrmse, peak and time to peak as the surrogate has them (the fit's
    quadrature; the local quadratic at the target's peak time) against the part simulated
    with that sample's values and machining error (the verification, rtol 1e-8): the nrmse
    and the peak error to 0.05 point (the optimizer's smooth pad and CVODES at 1e-5;
    measured: at most 0.012 and 0.022), the time to peak to 5 us (measured: 1.4 us)."""
    pr, tr, c, est, prof = nominal_part
    keys = tr.surrogate.keys
    assert keys == ["nrmse", "peak_error", "time_to_peak_error"]
    for case, e in zip(pr.scenario_list(), est, strict=True):
        m = verify_profile(case.problem, prof, case.error).metrics
        assert abs(m["time_to_peak_error_s"]) < 0.3e-3  # the peak is within the model's reach
        assert e[0] == pytest.approx(m["nrmse"], abs=5e-4)
        assert e[1] == pytest.approx(m["peak_error"], abs=5e-4)
        assert e[2] == pytest.approx(m["time_to_peak_error_s"], abs=5e-6)


@settings(max_examples=25, deadline=None)
@given(
    mu=st.tuples(st.floats(-1.0, 2.0), st.floats(-1.0, 2.0)),
    sigma=st.tuples(st.floats(0.3, 1.5), st.floats(0.3, 1.5)),
)
def test_the_share_is_the_probability_of_meeting(mu, sigma):
    """On 4000 samples of independent normal margins the kernel share is
    P(m1 > 0) P(m2 > 0) = Phi(mu1 / s1) Phi(mu2 / s2), to within the sampling error."""
    rng = np.random.default_rng(0)
    m = rng.normal(mu, sigma, size=(4000, 2))
    y = YieldSurrogate.__new__(YieldSurrogate)
    y.set_bandwidths(m)
    share = float(y.share(list(m), np.ones(len(m))))
    phi = [0.5 * (1 + math.erf(a / (b * math.sqrt(2)))) for a, b in zip(mu, sigma, strict=True)]
    assert share == pytest.approx(phi[0] * phi[1], abs=0.02)


def test_the_bandwidth_is_silvermans_rule_with_its_floor():
    """The logistic kernel's scale is Silverman's 0.9 min(std, IQR/1.34) N^-1/5 (as a
    logistic scale, x sqrt 3 / pi), but never below the floor."""
    rng = np.random.default_rng(3)
    m = np.column_stack([rng.normal(0.5, 0.2, 25), np.full(25, 0.5) + 1e-6 * rng.random(25)])
    y = YieldSurrogate.__new__(YieldSurrogate)
    y.set_bandwidths(m)
    iqr = np.subtract(*np.percentile(m[:, 0], [75, 25])) / 1.34
    h = 0.9 * min(m[:, 0].std(ddof=1), iqr) * 25**-0.2 * math.sqrt(3) / math.pi
    assert y.scale[0] == pytest.approx(max(h, BANDWIDTH_FLOOR))
    assert y.scale[1] == BANDWIDTH_FLOOR


@pytest.mark.slow  # 60-75 s: the 7-event SQP takes about 70 iterations
def test_a_yield_design_passes_more_of_the_scatter_than_the_nominal_part():
    """The yield design on 6 samples: it converges, its summary's share is its samples'
    verified verdicts, its verdict is the nominal run's, and on 400 Monte Carlo samples
    of the same scatter (pseudo-random, not the design's) its part passes more shots than
    the part designed for the nominal values alone."""
    from shockopt.jobs.design import design
    from shockopt.jobs.tolerance import run_tolerance

    pr = yield_problem(6)
    r = design(pr, baseline=False)
    assert r.status == "converged"
    y = r.summary()["yield"]
    assert y["samples"] == 7 and y["met"] == round(y["verified_share"] * 7)
    assert 0.0 < y["surrogate_share"] <= 1.0
    assert [s.name for s in r.verdict.scenarios] == []  # the samples are not scenarios
    mc = pr.model_copy(update={"tolerances": pr.tolerances.model_copy(update={"samples": 400})})
    alone = part_of(r.problem, r.log.nominal_only)
    yields = [run_tolerance(mc, p, workers=2).yield_fraction for p in (r.profile, alone)]
    assert yields[0] > yields[1]


def test_a_sample_outside_the_model_is_named():
    """A spread wide enough to draw a negative pad stiffness: the file is refused, naming
    the sample and the value, not designed with a sample the model cannot run."""
    wide = {**SCATTER, "inputs": {"pad_stiffness": {"distribution": "normal", "rel_std": "200 %"}}}
    with pytest.raises(ValueError) as e:
        Problem(solver={"transcription": "profile"}, design={"robust": "yield"}, tolerances=wide)
    assert "sample" in str(e.value) and "pad_stiffness" in str(e.value)
