"""Parameter studies (paper Sec. 5): the paper's trends, reproduced by the model."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

STUDIES = Path(__file__).parent.parent / "problems" / "studies"


def sweep(run_cli, tmp_path, name, jobs=1):
    out = tmp_path / name
    code, stdout, err = run_cli("sweep", STUDIES / f"{name}.yaml", "--out", out, "--jobs", jobs)
    assert code == 0, err
    with (out / "points.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert (out / "force.png").stat().st_size > 10_000
    return rows, json.loads((out / "summary.json").read_text()), stdout


def ok(rows):
    good = [r for r in rows if r["ended_by"] in ("muzzle_unloaded", "pad_separation")]
    v = np.array([float(r["value"]) for r in good])
    order = np.argsort(v)
    get = lambda k: np.array([float(good[i][k]) for i in order])  # noqa: E731
    # the paper's duration (Sec. 3): until the closing speed is back to zero
    return v[order], get("peak_force_N"), get("closing_speed_zero_s"), get("time_to_peak_s")


def pulse(rows):
    """The pulse duration a test engineer reads (>= 10 % of the peak), same order."""
    good = sorted(
        (r for r in rows if r["ended_by"] in ("muzzle_unloaded", "pad_separation")),
        key=lambda r: float(r["value"]),
    )
    return np.array([float(r["duration_s"]) for r in good])


def test_fig7_peak_rises_and_duration_falls_as_gap_falls(run_cli, tmp_path):
    rows, s, _ = sweep(run_cli, tmp_path, "gap_width", jobs=2)
    v, peak, dur, _ = ok(rows)
    assert len(v) >= 5
    assert np.all(np.diff(peak) < 0) and np.all(np.diff(dur) > 0)  # v ascending
    # finding (docs/studies.md): the pulse above 10 % of the peak hardly changes for 0.8-1.4 mm
    # (it is set by the pad and the masses); at 1.6 mm the pad reloads and it doubles
    p = pulse(rows)
    assert np.ptp(p[:4]) / p[:4].mean() < 0.06 and p[4] > 1.5 * p[:4].mean()


def test_fig8_peak_rises_and_duration_falls_as_land_length_rises(run_cli, tmp_path):
    v, peak, dur, _ = ok(sweep(run_cli, tmp_path, "land_length")[0])
    assert len(v) >= 5
    assert np.all(np.diff(peak) > 0) and np.all(np.diff(dur) < 0)


def test_fig9_peak_rises_and_duration_falls_as_flow_index_rises(run_cli, tmp_path):
    rows, s, stdout = sweep(run_cli, tmp_path, "flow_index")
    v, peak, dur, _ = ok(rows)
    assert len(v) >= 4
    assert np.all(np.diff(peak) > 0) and np.all(np.diff(dur) < 0)


def test_fig10_peak_rises_with_impact_velocity_at_similar_shape(run_cli, tmp_path):
    v, peak, dur, t_pk = ok(sweep(run_cli, tmp_path, "impact_velocity")[0])
    assert len(v) >= 5
    assert np.all(np.diff(peak) > 0)
    # similar shape: peak time and duration change by under 5 % over V0 = 10-20 m/s
    assert np.ptp(t_pk) / t_pk.mean() < 0.05 and np.ptp(dur) / dur.mean() < 0.05
    # and the peak scales close to linearly with V0
    assert peak / v == pytest.approx(np.full_like(v, peak[0] / v[0]), rel=0.05)


def test_fig11_peak_and_duration_rise_with_shock_mass(run_cli, tmp_path):
    v, peak, dur, _ = ok(sweep(run_cli, tmp_path, "shock_mass")[0])
    assert len(v) >= 5
    assert np.all(np.diff(peak) > 0) and np.all(np.diff(dur) > 0)


def test_failed_points_are_recorded_and_the_sweep_goes_on(run_cli, tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(
        f"name: mixed\nbase: {STUDIES.parent / 'reference.yaml'}\n"
        "vary:\n  gap: [1.0 mm, 5 mm, 1.2 mm]\n"
    )
    code, stdout, _ = run_cli("sweep", study, "--out", tmp_path / "mixed")
    assert code == 0
    s = json.loads((tmp_path / "mixed" / "summary.json").read_text())
    assert s["points"] == 3 and s["failed"] == 1
    assert [r["ended_by"] for r in s["rows"]] == [
        "pad_separation",
        "stroke_limit",
        "pad_separation",
    ]
    assert "1 failed" in stdout and "stroke_limit" in stdout


def test_bad_study_file(run_cli, tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text("name: bad\nbase: ../nope.yaml\nvary:\n  colour: [1, 2]\n")
    code, _, err = run_cli("sweep", study)
    assert code == 2 and "vary" in err and "colour" in err and "cannot be varied" in err


def test_a_sweep_on_the_dask_cluster_gives_the_same_points(tmp_path):
    """--jobs 2 (a local Dask cluster, the tolerance analysis' executor) and --jobs 1
    (in this process): the same rows, in the same order."""
    from shockopt.jobs.sweep import load_study, run_sweep

    path = STUDIES / "gap_width.yaml"
    study, base = load_study(path)
    one = run_sweep(study, base, path, jobs=1).rows
    two = run_sweep(study, base, path, jobs=2).rows
    assert one == two and len(one) == 5
