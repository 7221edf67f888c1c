"""The oil-temperature law (ASTM D341 / Walther) and the operating chart (issue 11)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from shockopt.config.schema import Problem
from shockopt.criteria import criteria_met
from shockopt.jobs.tolerance import best_velocity
from shockopt.physics.oil import kinematic_viscosity
from shockopt.physics.parameters import PARAM_NAMES
from shockopt.physics.shaft import Profile
from shockopt.simulation.part import simulate_part
from shockopt.simulation.simulate import Gap, simulate

PART = Path(__file__).resolve().parent.parent / "results" / "reference" / "design" / "profile.csv"


def test_walther_through_the_datasheet_points_and_a_third_one():
    """Through 46 and 6.8 mm^2/s at 40 and 100 degC exactly; and at 0 degC near the
    580 mm^2/s an ISO VG 46 hydraulic oil's datasheet gives (Shell Tellus S2 M 46:
    580 / 46 / 6.8 mm^2/s at 0 / 40 / 100 degC), which the law was not given."""
    nu = kinematic_viscosity(np.array([273.15, 313.15, 373.15]), 46e-6, 6.8e-6) * 1e6
    assert nu[1] == pytest.approx(46, rel=1e-12) and nu[2] == pytest.approx(6.8, rel=1e-12)
    assert nu[0] == pytest.approx(580, rel=0.03)
    T = np.linspace(260, 400, 50)
    assert np.all(np.diff(kinematic_viscosity(T, 46e-6, 6.8e-6)) < 0)


def test_the_oil_temperature_sets_the_consistency_of_the_model():
    """At the reference temperature K is the problem's; 5 degC warmer it is K nu(45)/nu(40)
    in the parameter vector the equations use, and the warmer oil damps less: a lower
    peak with the same constant gap."""
    K = PARAM_NAMES.index("K")
    at_ref = Problem(model={"oil_temperature": "40 degC"}).to_domain()
    warm = Problem(model={"oil_temperature": "45 degC"}).to_domain()
    ratio = kinematic_viscosity(318.15, 46e-6, 6.8e-6) / kinematic_viscosity(313.15, 46e-6, 6.8e-6)
    assert at_ref.model.param_vector()[K] == Problem().model.consistency
    assert warm.model.param_vector()[K] == pytest.approx(0.55 * ratio, rel=1e-12)
    peaks = [simulate(p, Gap.constant(1.2e-3)).summary["peak_force_N"] for p in (at_ref, warm)]
    assert peaks[1] < peaks[0]


@pytest.mark.parametrize(
    "model, why",
    [
        ({"oil_temperature": "-300 degC"}, "absolute zero"),
        ({"oil_temperature": "40 mm"}, "temperature"),
        ({"oil": {"viscosity_40C": "6 mm^2/s", "viscosity_100C": "46 mm^2/s"}}, "below"),
    ],
)
def test_bad_oil_values_are_named(tmp_path, run_cli, model, why):
    import yaml

    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump({"model": model}))
    code, _, err = run_cli("check", f)
    assert code == 2 and why in err and "model" in err, err


def test_a_temperature_spread_needs_the_nominal_temperature(tmp_path, run_cli):
    f = tmp_path / "p.yaml"
    f.write_text("tolerances:\n  inputs: {oil_temperature: {std: 2 K}}\n")
    code, _, err = run_cli("check", f)
    assert code == 2 and "needs model.oil_temperature" in err, err


def _reference_part() -> Profile:
    rows = list(csv.DictReader(PART.read_text().splitlines()))
    s = np.array([float(r["stroke_m"]) for r in rows])
    return Profile(s, np.array([float(r["gap_m"]) for r in rows]), reached_m=float(s[-1]))


def _run(problem, part, T, v):
    """The part's run at T [K] and v [m/s], simulated as the chart does: (metrics, met)."""
    pr = problem.with_model(oil_temperature=T, impact_velocity=float(v))
    m = simulate_part(pr, part, balance=False, limits=False).metrics
    return m, criteria_met(pr, m)


def test_where_the_least_nrmse_velocity_meets_the_chart_takes_it():
    """At 42 degC the reference part's least-nrmse run meets the default acceptance: the
    chart's velocity is that minimum of the fit (no worse than the problem's own
    velocity and than 50 mm/s either side, independent simulations)."""
    part, pr = _reference_part(), Problem().to_domain()
    row = best_velocity(pr, part, 315.15, 10.0, 20.0)
    v = row["impact_velocity"]
    assert row["met"] and row["least_nrmse_velocity"] is None and not row["at_range_end"]
    fit = lambda x: _run(pr, part, 315.15, x)[0]["nrmse"]  # noqa: E731
    assert row["nrmse"] == pytest.approx(fit(v), abs=1e-12)
    assert row["nrmse"] <= min(fit(v - 0.05), fit(v + 0.05), row["nrmse_at_own_velocity"])


def test_where_it_misses_the_chart_takes_the_nearest_velocity_that_meets():
    """At 36 degC (K about 1.2 x) the least-nrmse run of the reference part is more than
    10 % low: the chart's velocity is where the run starts to meet the acceptance, on the
    side of the least-nrmse one. Its run meets, 5 mm/s nearer the least-nrmse velocity it
    does not (the boundary, to the chart's 1 mm/s), and it fits better than 50 mm/s
    further into the velocities that meet; the least-nrmse velocity fits better still."""
    part, pr, T = _reference_part(), Problem().to_domain(), 309.15
    row = best_velocity(pr, part, T, 10.0, 20.0)
    v, fitted = row["impact_velocity"], row["least_nrmse_velocity"]
    assert row["met"] and fitted is not None and 10 < fitted < v < 15  # thicker oil: slower
    toward = np.sign(fitted - v)
    (m, met), (m_in, _) = _run(pr, part, T, v), _run(pr, part, T, v - 0.05 * toward)
    assert met and m["nrmse"] == pytest.approx(row["nrmse"], abs=1e-12)
    assert not _run(pr, part, T, v + 0.005 * toward)[1]
    assert not _run(pr, part, T, fitted)[1]
    assert _run(pr, part, T, fitted)[0]["nrmse"] <= m["nrmse"] < m_in["nrmse"]


def test_where_no_velocity_meets_the_chart_says_so():
    """At 35 degC under tolerance.yaml's acceptance (nrmse 6 %, time to peak 0.2 ms) no
    velocity of 12.5-16.5 m/s meets (an independent scan every 0.1 m/s): the chart says
    'not met' and gives the least-nrmse velocity."""
    from shockopt.config.schema import load_problem

    part = _reference_part()
    pr = load_problem(PART.parents[3] / "problems" / "tolerance.yaml").to_domain()
    row = best_velocity(pr, part, 308.15, 10.0, 20.0)
    assert not row["met"] and row["least_nrmse_velocity"] is None
    assert not any(_run(pr, part, 308.15, v)[1] for v in np.arange(12.5, 16.5, 0.1))


def test_the_chart_judges_the_limits_on_the_continuous_run():
    """At 50 degC under tolerance.yaml every velocity that brings the reference part near
    the target makes the gap change faster than its 5 mm/ms limit: the chart does not
    call its velocity meeting, and names the broken limit; an independent simulation at
    that velocity, limits judged, breaks it too."""
    from shockopt.config.schema import load_problem

    part = _reference_part()
    pr = load_problem(PART.parents[3] / "problems" / "tolerance.yaml").to_domain()
    row = best_velocity(pr, part, 323.15, 10.0, 20.0)
    assert not row["met"] and any("gap rate" in v for v in row["limit_violations"])
    run = pr.with_model(oil_temperature=323.15, impact_velocity=row["impact_velocity"])
    sim = simulate_part(run, part, balance=False)
    assert not sim.summary["limits"]["gap_rate"]["ok"]


def test_the_chart_judges_the_srs_band_too():
    """At 42 degC the reference part's least-nrmse run meets the default acceptance (the
    test above); with an SRS band that no run of it holds (+-0.05 dB on every point, its
    spectrum's own misfit is larger) the chart calls no velocity meeting, as the design's
    verdict would."""
    from shockopt.config.schema import validate
    from shockopt.simulation.srs import history_metrics

    tight = {"inner_db": [-0.05, 0.05], "outer_db": [-0.05, 0.05], "inner_share": 1.0}
    raw = {"name": "reference", "tolerances": {"acceptance": {"srs": tight}}}
    pr = validate(raw, "srs.yaml", PART.parent).to_domain()
    part = _reference_part()
    row = best_velocity(pr, part, 315.15, 10.0, 20.0)
    assert not row["met"]
    v = row["impact_velocity"]
    run = simulate_part(pr.with_model(oil_temperature=315.15, impact_velocity=v), part)
    assert not criteria_met(pr, {**run.metrics, **history_metrics(pr, run)}, srs=True)
