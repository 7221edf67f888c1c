"""The second cut of a shot part (design.recut_of): a lathe only removes material."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import load_problem
from shockopt.physics.shaft import Profile, material_left, recut

ROOT = Path(__file__).parent.parent
SHOT_PART = ROOT / "results/reference/design/profile.csv"


def machine_recut(tmp_path, transcription="time", intervals=None) -> Path:
    extra = "" if intervals is None else f", intervals: {intervals}"
    text = (ROOT / "problems/machine.yaml").read_text().replace("name: machine", "name: recut")
    text += f"design:\n  recut_of: {SHOT_PART}\nsolver: {{transcription: {transcription}{extra}}}\n"
    path = tmp_path / "recut.yaml"
    path.write_text(text)
    return path


@settings(max_examples=40, deadline=None)
@given(
    a=st.lists(st.floats(0.3, 3.0), min_size=3, max_size=12),
    b=st.lists(st.floats(0.3, 3.0), min_size=3, max_size=12),
)
def test_the_recut_is_the_larger_gap_exactly(a, b):
    """max(new, old) of two piecewise-linear parts, with their crossings: never below
    either, and at every point equal to one of them."""
    sa, sb = np.linspace(0, 0.1, len(a)), np.linspace(0, 0.1, len(b))
    new = Profile(sa, np.array(a) * 1e-3, 0.1)
    old = np.column_stack([sb, np.array(b) * 1e-3])
    cut = recut(new, old)
    fine = np.linspace(0, 0.1, 2001)
    hn, ho = np.interp(fine, sa, new.gap_m), np.interp(fine, sb, old[:, 1])
    hc = np.interp(fine, cut.stroke_m, cut.gap_m)
    assert np.all(hc >= np.maximum(hn, ho) - 1e-15)
    assert np.max(hc - np.maximum(hn, ho)) < 1e-15  # the max, not above it
    least, ratio = material_left(cut, old)
    assert least >= -1e-15 and ratio >= 1 - 1e-12


@pytest.mark.parametrize("transcription, intervals", [("time", None), ("profile", 50)])
def test_a_second_cut_of_the_shot_part_only_removes_material(tmp_path, transcription, intervals):
    """The reference part (designed on the paper's model) cut again for the machine's
    model: the gap is at least the shot part's everywhere (within 1 um), the verified
    run holds its limits.  The profile transcription on 50 intervals (its recut rows are
    16 points per knot span on any mesh; 14 s on its default 100, 7 s here)."""
    from shockopt.jobs.design import design

    problem = load_problem(machine_recut(tmp_path, transcription, intervals))
    r = design(problem, baseline=False)
    assert r.status == "converged", r.message
    old = np.loadtxt(SHOT_PART, delimiter=",", skiprows=1)
    s = np.union1d(r.profile.stroke_m, old[:, 0])
    gap = np.interp(s, r.profile.stroke_m, r.profile.gap_m)
    assert np.min(gap - np.interp(s, old[:, 0], old[:, 1])) >= -1e-6
    row = r.verified.trajectory.summary["limits"]["recut"]
    assert row["ok"] and row["value"] >= 1 - 1e-9
    assert r.verified.limit_violations == []
    # and it removes material somewhere: the shot part is not the machine's part
    assert np.max(gap - np.interp(s, old[:, 0], old[:, 1])) > 1e-5
    # the machining table says, per station, how much diameter to take off the shot part
    from shockopt.output.machining import machining_rows

    R = problem.model.gap_radius
    rows = machining_rows(*r.profile.as_table(), R, r.profile.reached_m, None, old)
    removed = [float(row[4].split()[1]) for row in rows]
    assert all(row[4].startswith("remove ") for row in rows) and min(removed) >= 0
    assert max(removed) > 0.01  # mm


def test_a_missing_shot_part_is_one_message(tmp_path, run_cli):
    path = tmp_path / "p.yaml"
    path.write_text("design: {recut_of: nope.csv}\n")
    code, _, err = run_cli("check", path)
    assert code == 2 and "design.recut_of" in err and "nope.csv" in err
    assert len(err.strip().splitlines()) == 1
