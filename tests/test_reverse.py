"""The paper's reverse method (Sec. 4, eqs. 47-49)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from shockopt.config.schema import validate
from shockopt.reverse import mass_split, reverse_design, simulate_idealized

NO_RECOIL = {"recuperator_force": 0, "friction": 0, "brake_coefficient": 0}


def test_recovers_a_known_schedule_and_mass_split(ref, tmp_path):
    """Target = damper force of the idealized model driven by a known h(t)."""
    base = ref.with_model(**NO_RECOIL)
    t = np.linspace(0, 0.03, 15001)
    h = 1e-3 * (1.0 + 0.5 * t / 0.03 + 0.2 * np.sin(2 * np.pi * t / 0.006))
    tt, F, V = simulate_idealized(base, t, h, m_v=150.0, m_f=6750.0)
    end = np.flatnonzero(V <= 2e-3)[0]  # the closing speed has (almost) returned to zero
    rows = "\n".join(f"{a:.12g},{b:.12g}" for a, b in zip(tt[: end + 1], F[: end + 1], strict=True))
    (tmp_path / "ideal.csv").write_text("time_s,force_N\n" + rows + "\n")
    problem = validate(
        {"model": NO_RECOIL, "target": {"kind": "csv", "file": "ideal.csv"}}, "ideal", tmp_path
    ).to_domain()
    rd = reverse_design(problem)
    assert rd.moving_mass == pytest.approx(150.0, rel=0.01)
    h_known = np.interp(rd.t, t, h)
    V_known = np.interp(rd.t, tt, V)
    d = problem.design
    inside = (
        (V_known > 0.01 * V_known.max()) & (rd.h > d.gap_min * 1.001) & (rd.h < d.gap_max * 0.999)
    )
    assert inside.mean() > 0.5
    assert np.max(np.abs(rd.h[inside] / h_known[inside] - 1)) < 0.01


def test_mass_split_follows_momentum(ref):
    """m_f (V0 - V_t) = I with V_t the common velocity, eqs. (47)-(49)."""
    m = ref.model
    m_v, m_f = mass_split(ref, recoil_impulse=0.0)
    V_t = m.shock_mass * m.impact_velocity / (m.recoil_mass + m.shock_mass)
    assert m_f * (m.impact_velocity - V_t) == pytest.approx(ref.curve.impulse, rel=1e-12)
    assert m_v + m_f == pytest.approx(m.shock_mass)


def test_inconsistent_impulse_is_reported(tmp_path, run_cli):
    import yaml

    f = tmp_path / "big.yaml"
    f.write_text(yaml.safe_dump({"target": {"kind": "breech", "peak": "12 MN"}}))
    code, out, err = run_cli(
        "design", f, "--method", "reverse", "--out", tmp_path / "rev", "--no-pdf"
    )
    # the reverse method ignores the gap-rate limit: its verified run breaks it (exit 4)
    assert code == 4 and "maximum gap rate" in err
    assert (tmp_path / "rev-failed" / "summary.json").exists() and not (tmp_path / "rev").exists()
    assert "impulse inconsistent with momentum" in out and "kN s" in out


def test_reverse_command_writes_the_baseline(run_cli, tmp_path):
    out = tmp_path / "reverse"
    code, stdout, _ = run_cli(
        "design", "--method", "reverse", "--allow-limit-violations", "--out", out, "--no-pdf"
    )
    s = json.loads((out / "summary.json").read_text())
    # the paper's reverse method misses the acceptance criteria: a result, exit 5
    assert code == 5 and not s["verdict"]["met"] and s["verified"]["nrmse"] > 0.08
    assert s["limit_violations"] and not s["limits"]["gap_rate"]["ok"]  # flagged
    for key in (
        "nrmse",
        "peak_error",
        "time_to_peak_error_s",
        "impulse_error",
        "duration_error_s",
        "max_stroke_m",
        "min_gap_m",
    ):
        assert key in s["verified"]
    assert 0 < s["moving_mass_kg"] < 6900 and s["moving_mass_kg"] + s["fixed_mass_kg"] == 6900
    assert any("pad delays the rise" in n for n in s["notes"])
    for name in ("schedule.csv", "profile.csv", "trajectories.csv", "force.png", "report.md"):
        assert (out / name).exists()
