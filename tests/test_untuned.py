"""The solve policy on problems it was not tuned on (issue 30).

``problems/untuned/`` was drawn once by ``benchmarks/untuned_targets.py`` (seed 30): the
four target kinds with other peaks, rise, hold and decay times, impact velocities,
masses and pads than the six cases that set the policy's knobs
(docs/solver-decisions.md), each with the impulse its momentum gives.  Every design
converges from the default start and its part holds every limit on the verified run.
The fits are the targets' own (a half sine or a sawtooth is far from what a damper
gives): they are not asserted.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shockopt.config.schema import load_problem
from shockopt.jobs.design import design

FILES = sorted((Path(__file__).resolve().parent.parent / "problems" / "untuned").glob("*.yaml"))


def test_the_grid_is_as_it_was_drawn():
    """Sixteen problems, four of each kind, as the generator wrote them."""
    import sys

    sys.path.insert(0, str(FILES[0].parent.parent.parent / "benchmarks"))
    from untuned_targets import generate

    drawn = {d["name"]: d for d in generate()}
    assert sorted(drawn) == [f.stem for f in FILES] and len(FILES) == 16
    for f in FILES:
        pr, doc = load_problem(f), drawn[f.stem]
        assert pr.target.kind == doc["target"]["kind"]
        peak = float(doc["target"]["peak"].split()[0]) * 1e6
        assert pr.to_domain().curve.peak == pytest.approx(peak)


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda f: f.stem)
def test_every_untuned_design_converges_within_its_limits(path):
    r = design(load_problem(path), baseline=False)
    assert r.status == "converged", r.message
    assert r.verified.limit_violations == []
    assert r.ocp.verified_nrmse == pytest.approx(r.verified.metrics["nrmse"], abs=1e-9)
