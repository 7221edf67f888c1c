"""The compiled path of the Monte Carlo's runs (simulation/compiled.py) against the
interpreted one, its tolerances against the verification's on parts and machines they
were not set on, a new compile for a changed model, and a machine without a compiler."""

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


@pytest.mark.parametrize(
    "problem, part, model",
    [
        ("codesign", "codesign", {}),
        ("yield", "yield", {"pad_stiffness": 4.5e8}),
        ("reference", "reference", {"heating": True, "turbulent_gap": True}),
    ],
)
def test_a_sample_is_the_verified_run_within_a_thousandth_of_the_bands(problem, part, model):
    """Parts and machines the sample tolerances were not set on (they were set on the
    reference, machine and robust parts): a sample's nrmse within 2e-6 and its peak
    error within 5e-5 of the verification's run, against bands of 8 % and 10 %."""
    pr = shockopt.load_problem(ROOT / f"problems/{problem}.yaml").to_domain()
    pr = pr.with_model(**model)
    verified = simulate_part(pr, _part(part), balance=False, limits=False).metrics
    sample = simulate_part(pr, _part(part), balance=False, limits=False, compiled=True).metrics
    assert abs(sample["nrmse"] - verified["nrmse"]) < 2e-6
    assert abs(sample["peak_error"] - verified["peak_error"]) < 5e-5


def test_a_changed_model_is_compiled_anew():
    """The compiled functions are keyed by the model (its submodels) and the part: the
    heated machine is a new integrator, with its own result, never the cached one."""
    part = _part("reference")
    problem = shockopt.reference_problem().to_domain()
    simulate_part(problem, part, balance=False, limits=False, compiled=True)
    before = simulate._integrator.cache_info().misses
    again = simulate_part(problem, part, balance=False, limits=False, compiled=True)
    assert simulate._integrator.cache_info().misses == before  # the same function
    heated = simulate_part(
        problem.with_model(heating=True), part, balance=False, limits=False, compiled=True
    )
    assert simulate._integrator.cache_info().misses == before + 1
    assert heated.metrics["nrmse"] != pytest.approx(again.metrics["nrmse"], rel=1e-3)


def test_without_a_compiler_it_runs_interpreted_and_says_so_once(monkeypatch):
    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    compiled.compiler.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="no C compiler"):
            assert compiled.options(True) == {}
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # once: no second warning
            assert compiled.options(True) == {}
        problem = shockopt.reference_problem().to_domain().with_model(pad_stiffness=5.1e8)
        run = simulate_part(problem, _part("reference"), balance=False, limits=False, compiled=True)
        assert 0 < run.metrics["nrmse"] < 0.1
    finally:
        compiled.compiler.cache_clear()
