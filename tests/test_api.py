"""The Python interface as a user calls it: the gap bounds and the model's values
checked as the command line checks them, channels plotted by name, and the tolerance
analysis and the calibration as result objects like design()'s."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shockopt

ROOT = Path(__file__).parent.parent
PART = ROOT / "results/reference/design/profile.csv"


@settings(max_examples=30, deadline=None)
@given(h=st.one_of(st.floats(1e-9, 1.9e-4), st.floats(1.21e-2, 10.0)))
def test_a_constant_gap_outside_the_problems_bounds_is_refused(h):
    """gap_m (and gap with a unit) beyond design.gap_min..gap_max (0.2-12 mm): one
    message naming the argument and the bounds, before any simulation."""
    problem = shockopt.reference_problem()
    for kwargs in ({"gap_m": h}, {"gap": f"{h * 1e3!r} mm"}):
        with pytest.raises(shockopt.ProblemError) as e:
            shockopt.simulate(problem, **kwargs)
        assert "gap" in str(e.value) and "0.2-12 mm" in str(e.value)


@settings(max_examples=30, deadline=None)
@given(
    key=st.sampled_from(["impact_velocity", "moving_mass", "pad_stiffness", "land_length"]),
    value=st.one_of(st.floats(-1e6, 0.0), st.just("fast"), st.just(float("nan"))),
)
def test_a_bad_model_value_reads_like_the_files_error(key, value):
    """with_model: a ProblemError naming the problem, model.<key> and what is wrong, not
    a raw pydantic message."""
    with pytest.raises(shockopt.ProblemError) as e:
        shockopt.reference_problem().with_model(**{key: value})
    text = str(e.value)
    assert text.startswith("<built-in reference problem>: model." + key + ":"), text
    assert "validation error" not in text and "pydantic" not in text


def test_an_unknown_model_value_is_named_with_the_allowed_ones():
    with pytest.raises(shockopt.ProblemError, match=r"model\.viscosity: not a model value"):
        shockopt.reference_problem().with_model(viscosity=1.0)


def test_a_trajectory_plots_its_channels_by_name(tmp_path):
    traj = shockopt.simulate(shockopt.reference_problem(), gap="1.2 mm")
    traj.plot(tmp_path / "p.png", "pressure_Pa")
    traj.plot(tmp_path / "f.png", ["muzzle_force_N", "damper_force_N"])
    for name in ("p.png", "f.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="not a channel; allowed: time_s"):
        traj.plot(tmp_path / "x.png", "force")
    with pytest.raises(ValueError, match="one unit"):
        traj.plot(tmp_path / "x.png", ["muzzle_force_N", "stroke_m"])


def test_tolerance_returns_a_result_like_design(tmp_path):
    problem = shockopt.load_problem(ROOT / "problems/tolerance.yaml")
    problem = problem.model_copy(
        update={"tolerances": problem.tolerances.model_copy(update={"operating_chart": None})}
    )
    res = shockopt.tolerance(problem, PART, samples=24, seed=3, workers=1)
    assert len(res.rows) == 24 and 0 <= res.yield_fraction <= 1
    res.save(tmp_path / "tol")
    s = json.loads((tmp_path / "tol" / "summary.json").read_text())
    assert s["samples"] == 24 and s["yield"] == pytest.approx(res.yield_fraction)


def test_calibrate_returns_a_result_like_design(tmp_path):
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_calibrate import write_shots

    path = write_shots(tmp_path, [(14.0, "a")], fit=["pad_stiffness"], channels=("F",))
    cal = shockopt.calibrate(path)
    assert set(cal.values) == {"pad_stiffness"} and cal.ci95["pad_stiffness"][0] > 0
    cal.save(tmp_path / "cal")
    assert (tmp_path / "cal" / "calibrated.yaml").is_file()
    assert json.loads((tmp_path / "cal" / "summary.json").read_text())["parameters"]


@settings(max_examples=10, deadline=None)
@given(row=st.integers(0, 50), shift=st.floats(2e-6, 1e-3))
def test_a_part_file_is_checked_as_the_command_lines_profile_is(tmp_path_factory, row, shift):
    """tolerance(problem, 'part.csv') reads the part as --profile does: a shaft diameter
    that disagrees with 2 (R_p - h) at any row is refused naming 'profile', the file, the
    row and the column, before any sample is drawn."""
    import numpy as np

    lines = PART.read_text().splitlines()
    s, h, d = (float(v) for v in lines[row + 1].split(","))
    lines[row + 1] = f"{s!r},{h!r},{d + shift!r}"
    bad = tmp_path_factory.mktemp("part") / "part.csv"
    bad.write_text("\n".join(lines) + "\n")
    problem = shockopt.load_problem(ROOT / "problems/tolerance.yaml")
    with pytest.raises(shockopt.ProblemError) as e:
        shockopt.tolerance(problem, bad, samples=4, workers=1)
    text = str(e.value)
    assert text.startswith("profile:") and "part.csv" in text and f"data row {row + 2}" in text
    assert "shaft_diameter_m" in text and np.isfinite(d)
