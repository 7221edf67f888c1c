"""Forward simulation: conservation laws, a hand-checkable limit, events, outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shockopt.config.schema import load_problem
from shockopt.physics.model import state
from shockopt.simulation.simulate import Gap, simulate

PROBLEMS = sorted(Path(__file__).parent.parent.glob("problems/*.yaml"))
NO_RECOIL = {"recuperator_force": 0.0, "friction": 0.0, "brake_coefficient": 0.0}


def test_momentum_conserved_without_recoil_resistance(ref):
    pr = ref.with_model(**NO_RECOIL)
    sim = simulate(pr, Gap.constant(1.2e-3))
    m = pr.model
    v = {k: state(sim.x, k) for k in ("v1", "v2", "v3")}
    P = m.recoil_mass * v["v1"] + m.moving_mass * v["v2"] + m.fixed_mass * v["v3"]
    P0 = m.shock_mass * m.impact_velocity
    assert np.max(np.abs(P - P0)) / P0 < 1e-6
    assert abs(sim.summary["momentum_residual"]) < 1e-6


@pytest.mark.parametrize("h_mm", [0.8, 1.2, 1.6])
def test_energy_balance(ref, h_mm):
    """Kinetic energy lost = damper work + pad work (stored + lost) + recoil work."""
    s = simulate(ref, Gap.constant(h_mm * 1e-3)).summary
    parts = s["damper_work_J"] + s["pad_work_J"] + s["recoil_work_J"]
    assert parts == pytest.approx(s["kinetic_energy_lost_J"], rel=1e-4)
    assert s["damper_work_J"] > 0.5 * s["kinetic_energy_lost_J"]  # the damper does the work
    # momentum with recoil: what is missing went into the recoil resistance's impulse
    assert abs(s["momentum_residual"]) < 1e-6


def test_tiny_gap_blocks_move_as_one_mass_on_the_pad(ref):
    """Damper locked: two masses on a spring, F = V0 sqrt(k mu) sin(w t) until lift-off."""
    pr = ref.with_model(pad_damping=0.0, **NO_RECOIL)
    m = pr.model
    sim = simulate(pr, Gap.constant(0.01e-3))
    mu = m.recoil_mass * m.shock_mass / (m.recoil_mass + m.shock_mass)
    w = np.sqrt(m.pad_stiffness / mu)
    s = sim.summary
    assert s["ended_by"] == "pad_separation"
    assert s["peak_force_N"] == pytest.approx(
        m.impact_velocity * np.sqrt(m.pad_stiffness * mu), rel=2e-3
    )
    assert s["pad_separation_s"] == pytest.approx(np.pi / w, rel=2e-3)
    # the pulse at 10 % of the peak of a half sine: from asin(0.1)/w to (pi - asin(0.1))/w
    assert s["duration_s"] == pytest.approx((np.pi - 2 * np.arcsin(0.1)) / w, rel=2e-3)
    # the event is not cut at the separation: it runs through the target's 10 ms
    assert s["end_time_s"] >= ref.curve.duration
    assert s["impulse_Ns"] == pytest.approx(2 * mu * m.impact_velocity, rel=2e-3)
    t = sim.t[sim.t < 0.95 * np.pi / w]
    analytic = m.impact_velocity * np.sqrt(m.pad_stiffness * mu) * np.sin(w * t)
    assert np.max(np.abs(sim.F_n[: len(t)] - analytic)) < 5e-3 * analytic.max()


def test_smaller_gap_gives_higher_peak_and_shorter_damper_stroke(ref):
    """Paper Sec. 3: the shock wave ends when the closing speed is back to zero."""
    a = simulate(ref, Gap.constant(1.0e-3)).summary
    b = simulate(ref, Gap.constant(1.3e-3)).summary
    assert a["peak_force_N"] > b["peak_force_N"]
    assert a["closing_speed_zero_s"] < b["closing_speed_zero_s"]


def test_wide_gap_bottoms_out(ref):
    s = simulate(ref, Gap.constant(4e-3)).summary
    assert s["ended_by"] == "stroke_limit" and s["bottomed_out"]
    assert s["max_stroke_m"] == pytest.approx(ref.design.stroke_limit, rel=1e-3)


def test_profile_and_schedule_equal_constant_gap_when_flat(ref):
    base = simulate(ref, Gap.constant(1.2e-3))
    for gap in (Gap.profile([0, 0.2], [1.2e-3] * 2), Gap.schedule([0, 0.05], [1.2e-3] * 2)):
        other = simulate(ref, gap)
        assert other.summary["peak_force_N"] == pytest.approx(
            base.summary["peak_force_N"], rel=1e-6
        )
        for key in ("duration_s", "end_time_s", "impulse_Ns"):
            assert other.summary[key] == pytest.approx(base.summary[key], rel=1e-6)


def test_cannon_never_moves_backward(ref):
    sim = simulate(ref, Gap.constant(1.2e-3))
    assert state(sim.x, "v1").min() >= -1e-9


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_every_problem_file_loads_and_simulates(path, run_cli, tmp_path):
    pr = load_problem(path)
    args = ["simulate", path, "--out", tmp_path / "sim"]
    if pr.gap is None:
        args += ["--gap", "1.2 mm"]
    code, out, err = run_cli(*args)
    assert code == 0, err
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    for key in ("peak_force_N", "time_to_peak_s", "duration_s", "impulse_Ns", "max_stroke_m"):
        assert np.isfinite(summary[key])
    assert summary["ended_by"] in ("muzzle_unloaded", "pad_separation", "stroke_limit")
    header = (tmp_path / "sim" / "trajectories.csv").read_text().splitlines()[0].split(",")
    for col in (
        "time_s",
        "muzzle_force_N",
        "damper_force_N",
        "pressure_Pa",
        "stroke_m",
        "closing_speed_m_s",
        "x1_m",
        "v1_m_s",
        "x2_m",
        "v2_m_s",
        "x3_m",
        "v3_m_s",
    ):
        assert col in header
    assert (tmp_path / "sim" / "force.png").stat().st_size > 10_000


def test_results_replace_whole_folders(run_cli, tmp_path):
    """A folder shockopt wrote is replaced whole: a file of the earlier result that the
    new run does not write is gone (the user's files are never: test_out_folders)."""
    import json

    from shockopt.folders import RECORD

    out = tmp_path / "sim"
    code, _, _ = run_cli("simulate", "problems/reference.yaml", "--gap", "1.2mm", "--out", out)
    assert code == 0
    record = json.loads((out / RECORD).read_text())
    (out / "stale.csv").write_text("from an older run")  # as if an older run wrote it
    record["files"].append("stale.csv")
    (out / RECORD).write_text(json.dumps(record))
    code, _, _ = run_cli("simulate", "problems/reference.yaml", "--gap", "1.2mm", "--out", out)
    assert code == 0
    assert not (out / "stale.csv").exists() and (out / "summary.json").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["sim"]  # no temporary folder left


def test_bad_input_keeps_the_earlier_result(run_cli, tmp_path):
    out = tmp_path / "sim"
    assert run_cli("simulate", "problems/reference.yaml", "--gap", "1.2mm", "--out", out)[0] == 0
    before = (out / "summary.json").read_text()
    code, _, err = run_cli("simulate", "problems/reference.yaml", "--gap=-1mm", "--out", out)
    assert code == 2 and "--gap" in err
    assert (out / "summary.json").read_text() == before


def test_an_early_dip_of_the_closing_speed_does_not_end_the_event(ref):
    """A nearly closed gap first (the blocks move as one, V ~ 0), then an open one: the
    closing speed rises to over 10 m/s after 0.7 ms. The event is not cut at the dip."""
    sim = simulate(ref, Gap.schedule([0, 0.7e-3, 0.8e-3, 0.05], [0.05e-3, 0.05e-3, 1.5e-3, 1.5e-3]))
    V = sim.closing_speed
    assert V[sim.t < 0.7e-3].max() < ref.simulation.end_speed and V.max() > 10.0
    s = sim.summary
    assert s["end_time_s"] >= ref.curve.duration and s["ended_by"] == "muzzle_unloaded"
    assert s["final_muzzle_force_N"] <= 0.01 * ref.curve.peak
    assert s["closing_speed_zero_s"] > 5e-3  # the damper stroke ends long after the dip


def test_the_tail_after_the_target_counts_in_the_metrics(ref):
    """nrmse over both spans: a force history that goes on after the target's end adds
    exactly its squared tail to the integral (here a rectangle, by hand)."""
    from shockopt.simulation.metrics import nrmse

    c = ref.curve
    t = np.linspace(0, c.duration, 2001)
    base = nrmse(c, t, c.force(t))
    assert base < 1e-4
    t2 = np.append(t, [c.duration + 1e-9, 2 * c.duration])
    F2 = np.append(c.force(t), [1e6, 1e6])  # 1 MN for another 10 ms
    expected = np.sqrt((1e6**2 * c.duration) / c.duration) / c.peak
    assert nrmse(c, t2, F2) == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("rtol", [1e-8, 1e-5])
def test_without_the_balance_the_force_is_the_same_run(ref, rtol):
    """The Monte Carlo's runs leave out the balance quadratures (their step control):
    the force differs from the run with them only by the integration error, at most
    100 rtol of the peak (measured: 2e-8 at rtol 1e-8, 5e-5 at 1e-5), and the balance entries are
    None rather than numbers."""
    from shockopt.simulation.simulate import BALANCE_KEYS

    pr = ref.with_simulation(rtol=rtol)
    a = simulate(pr, Gap.constant(1.2e-3))
    b = simulate(pr, Gap.constant(1.2e-3), balance=False)
    assert len(a.t) == len(b.t) and a.summary["ended_by"] == b.summary["ended_by"]
    assert np.max(np.abs(a.F_n - b.F_n)) <= 100 * rtol * a.F_n.max()
    assert all(b.summary[k] is None for k in BALANCE_KEYS)
    assert all(np.isfinite(a.summary[k]) for k in BALANCE_KEYS)


def test_the_peak_is_found_between_the_output_samples():
    """A Gaussian pulse peaking between two samples of a 20 us step: its time and force
    from the parabola through the largest sample and its neighbours, to a small fraction
    of the step (the largest sample alone is up to 10 us off)."""
    from shockopt.simulation.metrics import peak_of

    t = np.arange(0.0, 5e-3, 20e-6)
    for t_peak in (1.5e-3, 1.509e-3, 1.5137e-3):
        F = 9.5e6 * np.exp(-(((t - t_peak) / 0.6e-3) ** 2))
        tp, Fp = peak_of(t, F)
        assert abs(tp - t_peak) < 0.05e-6
        assert Fp == pytest.approx(9.5e6, rel=1e-6)
