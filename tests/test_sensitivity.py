"""Sensitivities of a run (issue 11): CVODES forward sensitivities against finite
differences of the same run and of independent simulations."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from shockopt.jobs.tolerance import sensitivities
from shockopt.physics.parameters import NP, PARAM_NAMES
from shockopt.physics.shaft import Profile
from shockopt.simulation.part import simulate_part
from shockopt.simulation.sensitivity import force_jacobian, force_samples, peak_slopes
from shockopt.simulation.simulate import Gap

PART = Path(__file__).resolve().parent.parent / "results" / "reference" / "design" / "profile.csv"
#: q columns: K, k_p, V0, the gap offset
COLUMNS = [PARAM_NAMES.index(k) for k in ("K", "k_p", "V0")] + [NP]


@pytest.fixture(scope="module")
def part():
    rows = list(csv.DictReader(PART.read_text().splitlines()))
    s = np.array([float(r["stroke_m"]) for r in rows])
    return Profile(s, np.array([float(r["gap_m"]) for r in rows]), reached_m=float(s[-1]))


def test_the_force_jacobian_matches_finite_differences_where_the_dynamics_are_smooth(ref, part):
    """dF_n/dq against central differences of the same chained run, up to 8 ms (after
    that the pad separates and the cannon sticks: the derivatives are not defined).  At
    rtol 1e-10, so that a step of 1e-5 of each value is above CVODES' noise; larger
    steps see the kinks of the part's linear table (the force is only once
    differentiable across them: at 1e-3 they agree to 6e-4, at 1e-5 to 2e-4)."""
    ref = ref.with_simulation(rtol=1e-10, atol=1e-12)
    gap = Gap.profile(*part.as_table())
    sim, F, J = force_jacobian(ref, gap, COLUMNS)
    _, fn, q0 = force_samples(ref, gap)
    # the same run, sample by sample (but the last: the run is cut between two samples)
    assert np.allclose(F[:-1], sim.F_n[:-1], rtol=1e-9, atol=1e-3)
    smooth = sim.t <= 8e-3
    for j, col in enumerate(COLUMNS):
        d = 1e-5 * abs(q0[col]) if q0[col] else 1e-8  # 10 nm of gap offset
        e = np.zeros_like(q0)
        e[col] = d
        fd = (np.asarray(fn(q0 + e)).ravel() - np.asarray(fn(q0 - e)).ravel()) / (2 * d)
        err = np.max(np.abs(fd - J[:, j])[smooth])
        assert err <= 5e-4 * np.max(
            np.abs(J[smooth, j])
        )  # measured: 2e-4, ((*PARAM_NAMES, "offset")[col], err)


def test_the_peak_slope_matches_independent_simulations(ref, part):
    """Central differences of whole simulations (their own end detection) give the
    sensitivities' slope of the peak, for model values and for a gap offset.

    The simulations are the force-only ones the tolerance analysis runs (limits=False:
    the balance's quadratures under error control, as in the sensitivities' graph).  With
    the limits' total variations, whose integration leaves the step choice to the states
    alone, a step of 1e-4 of K moved the peak by 2 % more than its slope: both runs are
    within 1.4e-7 of a run at rtol 1e-11, but their step patterns differ."""

    def peak(problem, error=(0.0, 0.0, 0.0, 0.0)):
        return simulate_part(problem, part, error, limits=False).metrics["peak_error"]

    g = peak_slopes(ref, Gap.profile(*part.as_table()), COLUMNS)
    for j, key in enumerate(("consistency", "pad_stiffness", "impact_velocity")):
        v = getattr(ref.model, key)
        d = 1e-4 * v
        up, down = peak(ref.with_model(**{key: v + d})), peak(ref.with_model(**{key: v - d}))
        assert g[j] == pytest.approx((up - down) / (2 * d), rel=1e-2)
    d = 1e-7  # 0.1 um of gap offset
    up, down = peak(ref, (d, 0, 0, 0)), peak(ref, (-d, 0, 0, 0))
    assert g[3] == pytest.approx((up - down) / (2 * d), rel=1e-2)
    # the signs a test engineer expects: thicker oil and a faster shot raise the peak,
    # a wider gap lowers it
    assert g[0] > 0 and g[2] > 0 and g[3] < 0


def test_the_table_is_ranked_and_its_secants_agree_with_the_local_slope(ref, part):
    rows = sensitivities(ref, part, ["consistency", "pad_stiffness", "gap_offset"])
    assert [r["input"] for r in rows] == sorted(
        [r["input"] for r in rows], key=lambda k: -abs(next(
            x["d_nrmse_per_step"] for x in rows if x["input"] == k))
    )  # fmt: skip
    for r in rows:
        assert r["d_peak_error_per_step"] == pytest.approx(
            r["peak_error_local_slope_per_step"], rel=0.03
        )
        assert "d_nrmse_at_spread" not in r  # the reference problem declares no spreads
