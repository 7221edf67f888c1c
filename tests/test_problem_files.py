"""Problem files: units, defaults, and one clear message for every bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from shockopt.config.schema import Problem, load_problem, reference_problem

ROOT = Path(__file__).parent.parent


def test_reference_file_is_the_builtin_reference_problem():
    from_file = load_problem(ROOT / "problems/reference.yaml")
    builtin = reference_problem()
    for part in ("model", "target", "design", "solver", "simulation"):
        assert getattr(from_file, part) == getattr(builtin, part), part


def test_units_are_converted_to_si(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        yaml.safe_dump(
            {
                "model": {
                    "impact_velocity": "54 km/h",
                    "land_length": "10 cm",
                    "consistency": "550 mPa*s^0.9",
                    "pad_stiffness": "500 kN/mm",
                },
                "target": {"kind": "half_sine", "peak": "9 MN", "duration": "6 ms"},
            }
        )
    )
    m = load_problem(f).model
    assert m.impact_velocity == pytest.approx(15.0)
    assert m.land_length == pytest.approx(0.1)
    assert m.consistency == pytest.approx(0.55)
    assert m.pad_stiffness == pytest.approx(5e8)


def _write(tmp_path, doc: dict, name="bad.yaml") -> Path:
    f = tmp_path / name
    f.write_text(yaml.safe_dump(doc))
    return f


BAD = [
    ({"model": {"recoil_mass": -5}}, "model.recoil_mass", "greater than 0"),
    ({"model": {"moving_mass": 0}}, "model.moving_mass", "greater than 0"),
    ({"model": {"flow_index": 0}}, "model.flow_index", "greater than 0"),
    ({"model": {"rod_radius": 0.3}}, "model.rod_radius", "smaller than cylinder_radius"),
    ({"design": {"gap_min": "3 mm", "gap_max": "2 mm"}}, "design.gap_min", "smaller than gap_max"),
    ({"model": {"pad_stifness": 1e8}}, "model.pad_stifness", "unknown key; allowed here"),
    ({"modell": {}}, "modell", "unknown key"),
    ({"model": {"recoil_mass": "heavy"}}, "model.recoil_mass", "cannot read 'heavy'"),
    ({"model": {"recoil_mass": [1, 2]}}, "model.recoil_mass", "expected a number"),
    ({"model": {"impact_velocity": "15 kg"}}, "model.impact_velocity", "not a quantity in m/s"),
    ({"model": {"consistency": "0.55 Pa*s"}}, "model.consistency", "not a quantity"),
    ({"model": {"land_length": float("nan")}}, "model.land_length", "finite"),
    ({"target": {"kind": "square"}}, "target.kind", "breech, half_sine"),
    ({"target": {"kind": "breech", "peek": 1}}, "target.peek", "allowed here: kind, peak, rise"),
    ({"target": {"kind": "half_sine", "peak": 1e6}}, "target.duration", "Field required"),
    ({"gap": {"constant": "1 mm", "profile": "x.csv"}}, "gap", "exactly one of"),
    (
        {"target": {"kind": "breech", "corridor": {"band": "150 %"}}},
        "target.corridor.band",
        "less than or equal to 1",
    ),
    (
        {"target": {"kind": "breech", "corridor": {"band": 0.1, "time_tolerance": "-1 ms"}}},
        "target.corridor.time_tolerance",
        "greater than or equal to 0",
    ),
    ({"solver": {"degree": 0}}, "solver.degree", "greater than or equal to 1"),
    (
        {"design": {"free": {"fixed_mass": {"min": 1, "max": 2}}}},
        "design.free.fixed_mass",
        "cannot be freed",
    ),
]


@pytest.mark.parametrize("doc,path,allowed", BAD, ids=[b[1] + ":" + b[2][:12] for b in BAD])
def test_bad_value_gives_one_message_and_exit_2(tmp_path, run_cli, doc, path, allowed):
    f = _write(tmp_path, doc)
    code, out, err = run_cli("check", f)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(f) in lines[0] and f": {path}: " in lines[0] and allowed in lines[0]


CSV_BAD = [
    (None, "CSV file not found"),
    ("", "is empty"),
    ("time_s,force_N\n0,0\n1e-3,abc\n2e-3,0\n", "non-numeric"),
    ("time_s,force_N\n0,0\n2e-3,1e6\n1e-3,0\n", "strictly increasing"),
    ("time_s,force_N\n0,0\n1e-3,nan\n2e-3,0\n", "finite"),
    ("t,F\n0,0\n1e-3,1\n2e-3,0\n", "expected time_s, force_N"),
]


@pytest.mark.parametrize("content,allowed", CSV_BAD, ids=[c[1] for c in CSV_BAD])
def test_bad_target_csv(tmp_path, run_cli, content, allowed):
    if content is not None:
        (tmp_path / "target.csv").write_text(content)
    f = _write(tmp_path, {"target": {"kind": "csv", "file": "target.csv"}})
    code, _, err = run_cli("check", f)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "target.file" in err and allowed in err and str(f) in err


@pytest.mark.parametrize(
    "content,allowed",
    [
        ("stroke_m,gap_m\n0,1e-3\n0.05,1e-3\n0.04,1e-3\n", "strictly increasing"),
        ("stroke_m,gap_m\n0,1e-3\n0.05,-1e-3\n", "gap_m must be > 0"),
    ],
)
def test_bad_profile_csv(tmp_path, run_cli, content, allowed):
    (tmp_path / "profile.csv").write_text(content)
    f = _write(tmp_path, {"gap": {"profile": "profile.csv"}})
    code, _, err = run_cli("simulate", f, "--out", tmp_path / "o")
    assert code == 2 and "gap.profile" in err and allowed in err
    assert not (tmp_path / "o").exists()


def test_bad_yaml_and_missing_file(tmp_path, run_cli):
    f = tmp_path / "broken.yaml"
    f.write_text("model: {recoil_mass: 1\n")
    code, _, err = run_cli("check", f)
    assert code == 2 and "not valid YAML" in err and "line" in err
    code, _, err = run_cli("check", tmp_path / "nope.yaml")
    assert code == 2 and "file not found" in err


def test_no_traceback_from_the_console_script(tmp_path):
    f = _write(tmp_path, {"model": {"recoil_mass": -1}})
    proc = subprocess.run(
        [sys.executable, "-m", "shockopt.cli", "check", str(f)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "model.recoil_mass" in proc.stderr


def test_check_prints_units(run_cli):
    code, out, _ = run_cli("check", ROOT / "problems/reference.yaml")
    assert code == 0
    for text in ("15 m/s", "100 mm", "9.5 MN", "27.5", "kN s", "250 MPa"):
        assert text in out


def test_the_target_curve_is_built_once_and_is_the_analytic_one():
    """A Monte Carlo compares thousands of model variants with one target: the curve
    (with its peak and impulse) is built once per target and shared by every
    ``with_model`` copy of the design problem; it is the breech pulse's closed form
    (impulse = P t_r / 2 + P tau (1 - exp(-(T - t_r) / tau))); the design problem
    pickles whole (sent to a Dask worker), its curve the same function."""
    import pickle

    pr = Problem()
    t, problem = pr.target, pr.to_domain()
    curve = problem.curve
    assert curve is pr.target.target_curve()
    assert problem.with_model(impact_velocity=14.0).curve is curve
    P, tr, tau, T = t.peak, t.rise_time, t.decay_time, t.duration
    exact = P * tr / 2 + P * tau * (1 - np.exp(-(T - tr) / tau))
    assert curve.impulse == pytest.approx(exact, rel=1e-12) and curve.peak == P
    copy = pickle.loads(pickle.dumps(problem))
    grid = np.linspace(-1e-3, T + 1e-3, 997)
    assert np.array_equal(copy.curve.force(grid), curve.force(grid))
    assert copy.curve.impulse == curve.impulse and copy.model == problem.model
    again = pickle.loads(pickle.dumps(pr))  # the file's problem leaves its cache behind
    assert again.target._curve is None and again == pr
