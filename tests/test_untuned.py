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

import json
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


# --- faster must not be worse (issue 42): against the plain Opti's best-knowns ---------

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
KNOWN = json.loads((BENCHMARKS / "untuned_best_known.json").read_text())
#: problems whose design is, today, more than 0.3 point above the best-known, and what
#: was found of why (benchmarks/untuned_best_known.py; docs/speed.md); strict, so that a
#: design that comes within the bound says so
END_RANK = "a better-fitting candidate that misses the end condition ranks behind"
BEHIND = {
    "untuned_half_sine_1": f"{END_RANK} (10.84 %); without that rank still 0.38 over",
    "untuned_half_sine_3": "the back-off: 26.79 % before it, the gap rate at 0.37 after",
    "untuned_terminal_peak_sawtooth_1": "the back-off: 25.20 % before, 25.88 % after it",
    "untuned_terminal_peak_sawtooth_2": "the back-off: 28.80 % before, 29.32 % after it",
    "untuned_terminal_peak_sawtooth_3": f"{END_RANK} (24.78 %); without that rank 0.07 over",
    "untuned_terminal_peak_sawtooth_4": "the back-off: 24.11 % before, 25.39 % after it",
    "untuned_trapezoid_3": "the back-off: 12.64 % before, 13.12 % after it",
}
#: the problems where no start of the plain Opti's held every limit: no best-known
KNOWN_FILES = [f for f in FILES if KNOWN["problems"][f.stem]["best_nrmse"] is not None]


def _untuned(path):
    return load_problem(path).to_domain().with_design(taper_limit=None)


@pytest.mark.slow
@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            f, marks=pytest.mark.xfail(f.stem in BEHIND, reason=BEHIND.get(f.stem, ""), strict=True)
        )
        for f in KNOWN_FILES
    ],
    ids=lambda f: f.stem,
)
def test_every_design_is_within_0_3_point_of_the_plain_opti_best_known(path):
    """With the taper limit lifted, each design's verified nrmse against the best part a
    multi-start plain Opti search (its parts judged by the same verification, each limit
    held) found for the same problem."""
    best = KNOWN["problems"][path.stem]["best_nrmse"]
    r = design(_untuned(path), baseline=False)
    assert r.status == "converged" and r.verified.limit_violations == []
    assert r.verified.metrics["nrmse"] <= best + 0.003, (r.verified.metrics["nrmse"], best)


@pytest.mark.slow
def test_a_best_known_is_what_the_plain_opti_finds_from_its_start():
    """The benchmark's own record reproduced: untuned_breech_4's best-known from the
    start that found it (the plain Opti and its back-off, judged by the verification)."""
    import sys

    sys.path.insert(0, str(BENCHMARKS))
    from untuned_best_known import held_part

    row = min(
        (r for r in KNOWN["problems"]["untuned_breech_4"]["starts"] if r["limits_hold"]),
        key=lambda r: r["nrmse"],
    )
    status, nrmse, _, _ = held_part(_untuned(FILES[3]), row["start_gap_m"])
    assert FILES[3].stem == "untuned_breech_4" and status == "converged"
    assert nrmse == pytest.approx(row["nrmse"], abs=1e-4)
