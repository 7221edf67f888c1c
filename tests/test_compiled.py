"""The compiled path of the Monte Carlo's runs (simulation/compiled.py) against the
interpreted one, a new compile for a changed model and none in the working folder, and
a machine without a compiler."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import shockopt
from shockopt.physics.shaft import Profile
from shockopt.simulation import compiled, simulate
from shockopt.simulation.part import simulate_part

ROOT = Path(__file__).parent.parent


def _part(name: str) -> Profile:
    s, h = np.loadtxt(
        ROOT / f"results/{name}/design/profile.csv", delimiter=",", skiprows=1, usecols=(0, 1)
    ).T
    return Profile(s, h, reached_m=float(s[-1]))


def test_compiled_and_interpreted_runs_agree_on_the_force():
    """The same run, compiled and interpreted, at the same tolerances: the muzzle force
    to 1e-9 of its peak at every sample."""
    problem = shockopt.reference_problem().to_domain()
    gap = simulate.Gap.profile(*_part("reference").as_table())
    plain = simulate.simulate(problem, gap, balance=False, limits=False)
    fast = simulate.simulate(problem, gap, balance=False, limits=False, compiled=True)
    assert len(fast.t) == len(plain.t)
    assert np.max(np.abs(fast.F_n - plain.F_n)) < 1e-9 * plain.F_n.max()


def test_a_changed_model_is_compiled_anew_and_nothing_lands_in_the_working_folder(
    tmp_path, monkeypatch
):
    """The compiled library is named by the hash of its source: the same model and part
    again loads it (no new build), the heated machine is a new library with its own
    result, never the cached one; the working folder stays empty."""
    cache, work = tmp_path / "cache", tmp_path / "work"
    work.mkdir()
    monkeypatch.setenv("SHOCKOPT_CACHE", str(cache))
    monkeypatch.chdir(work)
    simulate._output_function.cache_clear()
    part = _part("reference")
    problem = shockopt.reference_problem().to_domain()
    first = simulate_part(problem, part, balance=False, limits=False, compiled=True)
    built = sorted(cache.iterdir())
    stamps = [f.stat().st_mtime_ns for f in built]
    simulate._output_function.cache_clear()  # a new process would look again
    again = simulate_part(problem, part, balance=False, limits=False, compiled=True)
    assert sorted(cache.iterdir()) == built and [f.stat().st_mtime_ns for f in built] == stamps
    assert again.metrics["nrmse"] == first.metrics["nrmse"]
    heated = simulate_part(
        problem.with_model(heating=True), part, balance=False, limits=False, compiled=True
    )
    assert len(list(cache.iterdir())) == len(built) + 1
    assert heated.metrics["nrmse"] != pytest.approx(first.metrics["nrmse"], rel=1e-3)
    assert list(work.iterdir()) == []


def test_without_a_compiler_it_runs_interpreted_and_says_so_once(monkeypatch):
    import casadi as ca

    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    compiled.compiler.cache_clear()
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [x**2])
    try:
        with pytest.warns(RuntimeWarning, match="no C compiler"):
            assert compiled.library(f) is f
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # once: no second warning
            assert compiled.library(f) is f
        simulate._output_function.cache_clear()
        problem = shockopt.reference_problem().to_domain().with_model(pad_stiffness=5.1e8)
        run = simulate_part(problem, _part("reference"), balance=False, limits=False, compiled=True)
        assert 0 < run.metrics["nrmse"] < 0.1
    finally:
        compiled.compiler.cache_clear()
        simulate._output_function.cache_clear()
