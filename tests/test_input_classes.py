"""Input classes that slipped through the one-message contract, each a named test:
impossible geometry, a profile CSV not named, argparse's usage block, non-ASCII names,
YAML anchors and merge keys (with the alias-bomb guard as a size limit), and the Python
API's lengths without a unit; the API's short reprs and its verdict."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

import shockopt
from shockopt.cli import main

ROOT = Path(__file__).parent.parent


def run(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:  # argparse's exit
            code = e.code
    return code, out.getvalue(), err.getvalue()


def one_line(code, err, *words):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, err)


def test_a_gap_radius_outside_the_cylinder_is_refused(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("model:\n  gap_radius: 300 mm\n")
    code, _, err = run("check", f)
    one_line(code, err, str(f), "model.gap_radius", "cylinder_radius")


def test_a_profile_csv_out_of_range_is_named_with_its_row(tmp_path):
    part = tmp_path / "part.csv"
    part.write_text("stroke_m,gap_m\n0,0.001\n0.05,0.2\n0.1,0.001\n")
    f = tmp_path / "p.yaml"
    f.write_text("gap:\n  profile: part.csv\n")
    code, _, err = run("check", f)
    one_line(code, err, str(f), "gap.profile", "part.csv", "data row 3")
    code, _, err = run("simulate", ROOT / "problems/reference.yaml", "--profile", part)
    one_line(code, err, "--profile", str(part), "data row 3")


@pytest.mark.parametrize("args", [["--gap"], ["--gap", "1.2mm", "--nonsense"], ["--jobs", "0"]])
def test_a_usage_error_is_one_line_naming_the_option(args):
    code, out, err = run("simulate", ROOT / "problems/reference.yaml", *args)
    one_line(code, err, "shockopt")
    assert "usage:" not in err and out == ""
    assert any(a.lstrip("-") in err for a in args if a.startswith("--"))


def test_a_name_in_any_script_is_its_folder(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("name: Désign_Übung-1\n")  # NFD input is made NFC
    code, _, err = run("simulate", f, "--gap", "1.2 mm")
    assert code == 0, err
    assert (Path("shockopt-runs") / "Désign_Übung-1" / "simulation" / "summary.json").is_file()
    import shutil

    shutil.rmtree(Path("shockopt-runs") / "Désign_Übung-1")
    for bad in ("a b", "_x", "a/b", "é" * 70):
        f.write_text(f"name: '{bad}'\n")
        code, _, err = run("check", f)
        one_line(code, err, "name", "folder")


def test_yaml_anchors_and_merge_keys_share_blocks(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        "model: &m {pad_stiffness: 4e8 N/m}\n"
        "scenarios:\n"
        "  cases:\n"
        "    - {name: soft, model: {<<: *m, pad_damping: 1e4 N*s/m}}\n"
        "    - {name: same, model: *m}\n"
        "solver: {transcription: profile}\n"
    )
    problem = shockopt.load_problem(f)
    cases = {c[0]: c[2] for c in problem.scenarios.expand(problem.model)}
    assert cases["soft"] == {"pad_stiffness": "4e8 N/m", "pad_damping": "1e4 N*s/m"}
    assert cases["same"] == {"pad_stiffness": "4e8 N/m"}
    assert problem.model.pad_stiffness == 4e8


def test_an_alias_bomb_is_refused_by_its_expanded_size(tmp_path):
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x"]']
    for x, y in zip("bcdefghi", "abcdefgh", strict=True):
        lines.append(f"{x}: &{x} [{', '.join(['*' + y] * 9)}]")
    f = tmp_path / "bomb.yaml"
    f.write_text("\n".join(lines) + "\nmodel: {friction: *i}\n")
    code, _, err = run("check", f)
    one_line(code, err, str(f), "expand to more than")


@pytest.mark.parametrize("gap", [1.2, 1, "1.2", "1.2 s"])
def test_the_api_refuses_a_length_without_its_unit(gap):
    with pytest.raises(shockopt.ProblemError, match="gap"):
        shockopt.simulate(shockopt.reference_problem(), gap=gap)


def test_the_api_takes_a_quantity_or_metres_by_name():
    import pint

    problem = shockopt.reference_problem()
    a = shockopt.simulate(problem, gap="1.2 mm").summary["peak_force_N"]
    b = shockopt.simulate(problem, gap=pint.UnitRegistry().Quantity(1.2, "mm"))
    c = shockopt.simulate(problem, gap_m=1.2e-3)
    assert a == b.summary["peak_force_N"] == c.summary["peak_force_N"]
    assert len(repr(c)) < 200 and "Trajectory(simulated" in repr(c)


@pytest.fixture(scope="module")
def small_design():
    """The reference on 40 intervals, without the reverse method's baseline."""
    p = shockopt.reference_problem()
    p = p.model_copy(update={"solver": p.solver.model_copy(update={"intervals": 40})})
    return shockopt.design(p, baseline=False)


def test_results_have_short_reprs_and_a_verdict(small_design):
    r = small_design
    text = repr(r)
    assert len(text) < 300 and "converged" in text and "nrmse" in text
    assert len(repr(r.profile)) < 200
    assert isinstance(r.met, bool) and r.criteria
    assert {"what", "required", "value", "ok"} <= set(r.criteria[0])
    assert r.met == all(c["ok"] for c in r.criteria)


def test_the_api_functions_have_docstrings_with_examples():
    for name in ("load_problem", "reference_problem", "design", "simulate", "sweep"):
        doc = getattr(shockopt, name).__doc__ or ""
        assert ">>>" in doc, name
