"""Limits are judged on the continuous run, not on the output samples.

Oracles: a dip in the core shaft far narrower than an output step (its pressure is the
model's own quasi-static pressure at the dip's gap and the speed the piston carries
into it), the shipped parts re-simulated at output steps of 1-100 us (each limit's
value must not move), a schedule's steepest segment, and the range of cos against a
dense evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import load_problem, reference_problem
from shockopt.physics.model import annulus_area, chamber_pressure, coefficient, speed_power, unpack
from shockopt.physics.parameters import FREEABLE, apply_free, free_key
from shockopt.simulation.extremes import _cos_range
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).parent.parent
LIMITED = ("chamber_pressure", "damper_force", "stroke", "gap_rate", "min_gap", "recoil_travel")


def with_step(problem, step):
    return problem.with_simulation(output_step=step)


def shipped(folder, problem_file):
    summary = json.loads((ROOT / folder / "summary.json").read_text())
    problem = load_problem(ROOT / problem_file).to_domain()
    if "free_parameters" in summary:
        keys = {free_key(n): n for n in FREEABLE}
        free = {keys[k]: v for k, v in summary["free_parameters"].items()}
        problem = problem.with_model(**apply_free(free, problem.model.shock_mass))
    elif "moving_mass_kg" in summary:  # the reverse method's mass split
        free = {"moving_mass": summary["moving_mass_kg"]}
        problem = problem.with_model(**apply_free(free, problem.model.shock_mass))
    data = np.loadtxt(ROOT / folder / "profile.csv", delimiter=",", skiprows=1)
    return problem, Gap.profile(data[:, 0], data[:, 1])


def limit_values(problem, gap, step):
    rows = simulate(with_step(problem, step), gap).summary["limits"]
    return {k: rows[k]["value"] for k in LIMITED}


def dip_profile(h0=1.2e-3, dip=0.8e-3, at=0.02, width=2e-6):
    """A constant gap with a V-shaped dip of ``width`` (2 um) of stroke at ``at``."""
    s = np.array([0.0, at - width / 2, at, at + width / 2, 0.1])
    h = np.array([h0, h0, dip, h0, h0])
    return Gap.profile(s, h)


def test_a_dip_narrower_than_the_output_step_is_seen_at_its_quasi_static_pressure():
    """The piston passes the 2 um dip in about 0.15 us, one 130th of an output step.
    Its pressure there is C(dip) V^n / (pi A) at the speed it carries into the dip
    (the dip decelerates it by a few mm/s at most: 2e-4 of V)."""
    problem = reference_problem().to_domain()
    gap = dip_profile()
    sim = simulate(problem, gap)
    rows = sim.summary["limits"]
    p = problem.model.param_vector()
    V = np.interp(0.02, sim.stroke, sim.closing_speed)  # V is smooth: its samples serve
    pv = unpack(p)
    C = coefficient(0.8e-3, p, problem.model.damping_law)[0]
    expected = float(chamber_pressure(C * speed_power(V, pv["n"], pv["v_eps"]), pv))
    plain = simulate(problem, Gap.constant(1.2e-3), limits=False)  # no dip
    assert sim.dp.max() < 1.1 * plain.dp.max()  # the samples do not see the dip
    assert rows["chamber_pressure"]["value"] == pytest.approx(expected, rel=1e-3)
    assert rows["chamber_pressure"]["value"] > 1.5 * sim.dp.max()
    assert rows["min_gap"]["value"] == pytest.approx(0.8e-3, rel=1e-6)
    assert rows["damper_force"]["value"] == pytest.approx(
        expected * np.pi * float(annulus_area(pv)), rel=1e-3
    )
    # the gap rate is the dip's slope (0.4 mm over 1 um) times the speed
    assert rows["gap_rate"]["value"] == pytest.approx(0.4e-3 / 1e-6 * V, rel=1e-3)
    assert sim.summary["max_pressure_Pa"] == rows["chamber_pressure"]["value"]


@pytest.mark.parametrize("step", [5e-6, 1e-4])
def test_the_dip_is_the_same_at_every_output_step(step):
    problem, gap = reference_problem().to_domain(), dip_profile()
    base = limit_values(problem, gap, 2e-5)
    other = limit_values(problem, gap, step)
    for k in LIMITED:
        assert other[k] == pytest.approx(base[k], rel=1e-5), k


@pytest.mark.parametrize("step", [1e-6, 5e-6, 1e-4])
def test_the_shipped_design_holds_its_limits_whatever_the_output_step(step):
    """results/reference/design: every limit's value at 1, 5 and 100 us is the one at
    20 us (the default), and the part holds the gap-rate limit as machined (it was
    5.16 mm/ms on 1 us samples when judged on 20 us ones).

    To 3e-5: the gap rate's maximum sits where the piston passes a profile point, and
    the runs at different output steps pass it up to 1.5 ns apart (CVODES' error in
    the stroke, x3 - x2, at rtol 1e-8), while the speed grows by 7500 m/s^2 there."""
    problem, gap = shipped("results/reference/design", "problems/reference.yaml")
    base = limit_values(problem, gap, 2e-5)
    other = limit_values(problem, gap, step)
    for k in LIMITED:
        assert other[k] == pytest.approx(base[k], rel=3e-5), k
    tol = problem.design.limit_tolerance
    assert base["gap_rate"] <= problem.design.gap_rate_limit * (1 + tol)


def test_the_shipped_codesign_holds_the_gap_rate_limit():
    problem, gap = shipped("results/codesign/design", "problems/codesign.yaml")
    rows = simulate(problem, gap).summary["limits"]
    assert all(r["ok"] for r in rows.values()), rows


@pytest.mark.parametrize("step", [5e-6, 2e-5, 1e-4])
def test_the_reverse_part_locks_on_its_land_at_every_output_step(step):
    """The reverse method's part: the piston meets its 0.46 mm land and the damper locks
    for about 2 us.  On 20 us samples that read 266 MPa; on the continuous run it is
    429 MPa, the same at every step to 1e-3 (the lock's peak is as exact as the stiff
    integration through it: the runs differ by 3e-4), and the report names the land
    that locks.  (With the 1 nm stations of before, the part's last micrometre kept a
    steeper step into a 0.2 mm land: 4.38 GPa.)"""
    problem, gap = shipped("results/reference/reverse", "problems/reference.yaml")
    sim = simulate(with_step(problem, step), gap)
    rows = sim.summary["limits"]
    assert rows["chamber_pressure"]["value"] == pytest.approx(429.25e6, rel=1e-3)
    assert not rows["chamber_pressure"]["ok"]
    assert rows["gap_rate"]["value"] > 200.0  # m/s = mm/ms; 48.5 on 20 us samples
    land = sim.summary["stroke_end_land"]
    assert land["locks"] and land["gap_m"] == pytest.approx(4.637e-4, rel=1e-3)
    assert land["arrival_pressure_Pa"] > problem.design.pressure_limit


@pytest.mark.slow
def test_the_reverse_part_at_1_us_samples():
    problem, gap = shipped("results/reference/reverse", "problems/reference.yaml")
    base, fine = limit_values(problem, gap, 2e-5), limit_values(problem, gap, 1e-6)
    for k in LIMITED:
        assert fine[k] == pytest.approx(base[k], rel=1e-3), k


def test_a_schedule_rate_is_its_steepest_segment_in_the_run():
    """h(t) is linear between its points: its |dh/dt| is the steepest segment that the
    run reaches, wherever the samples fall (here a 0.3 us ramp)."""
    problem = reference_problem().to_domain()
    t = np.array([0.0, 1e-3, 1e-3 + 3e-7, 0.2])
    h = np.array([1.2e-3, 1.2e-3, 1.3e-3, 1.3e-3])
    rows = simulate(problem, Gap.schedule(t, h)).summary["limits"]
    assert rows["gap_rate"]["value"] == pytest.approx(0.1e-3 / 3e-7, rel=1e-9)


def test_a_design_land_that_the_run_does_not_reach_is_named_without_a_lock():
    problem = reference_problem().to_domain()
    s = np.array([0.0, 0.06, 0.1])
    h = np.array([1.2e-3, 1.0e-3, 1.0e-3])  # a land from 60 mm, beyond the stroke
    land = simulate(problem, Gap.profile(s, h)).summary["stroke_end_land"]
    assert land["start_m"] == pytest.approx(0.06) and not land["reached"]
    assert not land["locks"] and land["arrival_speed_m_s"] is None
    # its lock speed is where the model's quasi-static pressure reaches the limit
    p = problem.model.param_vector()
    pv = unpack(p)
    C = coefficient(1e-3, p, problem.model.damping_law)[0]
    V = land["lock_speed_m_s"]
    at_lock = chamber_pressure(C * speed_power(V, pv["n"], 0.0), pv)
    # the lock speed inverts the gap's law numerically (physics/damper.gap_flow), which
    # rounds the pressure at the viscous drop of v_eps as the forward law rounds V^n:
    # both differ from the exact power law by O((v_eps / V)^(2n))
    rounding = (pv["v_eps"] / V) ** (2 * pv["n"])
    assert float(at_lock) == pytest.approx(problem.design.pressure_limit, rel=rounding)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-50.0, 50.0, allow_nan=False),
    st.floats(0.0, 10.0, allow_nan=False),
)
def test_cos_range_against_a_dense_evaluation(a, width):
    lo, hi = _cos_range(np.array([a]), np.array([a + width]))
    c = np.cos(np.linspace(a, a + width, 20001))
    assert lo[0] <= c.min() + 1e-12 and hi[0] >= c.max() - 1e-12
    # and tight: within the dense grid's resolution
    step = width / 20000
    assert lo[0] >= c.min() - step**2 and hi[0] <= c.max() + step**2


def test_the_verdicts_figures_are_those_of_the_continuous_run():
    """The reference part simulated again at a 1 us output step, 20 times finer than the
    verification's: its nrmse equals the shipped summary's within 1e-4 and its peak time
    within 1 us (the quadrature and the parabola through the peak's samples already read
    the continuous force)."""
    import json
    from pathlib import Path

    from shockopt.config.schema import load_problem
    from shockopt.jobs.synthetic import part_gap
    from shockopt.simulation.metrics import simulation_metrics
    from shockopt.simulation.simulate import simulate

    root = Path(__file__).parent.parent
    shipped = json.loads((root / "results/reference/design/summary.json").read_text())["verified"]
    pr = load_problem(root / "problems/reference.yaml").to_domain()
    sim = simulate(
        pr.with_simulation(output_step=1e-6),
        part_gap(root / "results/reference/design/profile.csv"),
    )
    fine = simulation_metrics(pr, sim)
    assert abs(fine["nrmse"] - shipped["nrmse"]) < 1e-4
    assert abs(fine["time_to_peak_s"] - shipped["time_to_peak_s"]) < 1e-6
    assert abs(fine["peak_error"] - shipped["peak_error"]) < 1e-4
