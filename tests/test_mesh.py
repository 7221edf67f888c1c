"""Error-controlled mesh refinement (issue 10): the error estimate finds the interval
whose dynamics are off, the split keeps every bound, and the refined design's predicted
and verified force agree within the tolerance."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from shockopt.config.schema import Problem
from shockopt.jobs.design import design
from shockopt.optimal.candidates import part_of
from shockopt.optimal.collocation import TimeCollocation
from shockopt.optimal.mesh import MAX_SPLIT, interval_errors, refined_mesh
from shockopt.optimal.strategy import first_start
from shockopt.optimal.transcriptions import transcribe
from shockopt.physics.model import INDEX


@given(
    widths=st.lists(st.floats(0.01, 1.0), min_size=1, max_size=30),
    errors=st.data(),
    degree=st.integers(1, 5),
)
def test_a_refined_mesh_splits_exactly_the_intervals_above_the_tolerance(widths, errors, degree):
    mesh = np.append(0.0, np.cumsum(widths) / np.sum(widths))
    mesh[-1] = 1.0
    e = np.array(errors.draw(st.lists(st.floats(0, 1e3), min_size=len(widths),
                                      max_size=len(widths))))  # fmt: skip
    tol = 1.0
    new = refined_mesh(mesh, e, tol, degree)
    if not (e > tol).any():
        assert new is None
        return
    assert new[0] == 0.0 and new[-1] == 1.0 and np.all(np.diff(new) > 0)
    assert np.all(np.isin(mesh, new))  # every old bound stays
    for a, b, ek in zip(mesh[:-1], mesh[1:], e, strict=True):
        inside = new[(new > a) & (new < b)]
        parts = len(inside) + 1
        if ek <= tol:
            assert parts == 1
        else:
            # equal parts, as many as error ~ width^(degree + 1) asks, 2 to MAX_SPLIT
            want = int(np.clip(np.ceil((ek / tol) ** (1 / (degree + 1))), 2, MAX_SPLIT))
            assert parts == want
            assert np.allclose(np.diff(np.concatenate([[a], inside, [b]])), (b - a) / parts)


@pytest.fixture(scope="module")
def solved():
    """The reference on 40 intervals, solved from the default guess."""
    pr = Problem(solver={"intervals": 40}).to_domain()
    tr = transcribe(pr)
    res = tr.solve(tr.guess_from(pr, first_start(pr)))
    assert res.status == "converged"
    return pr, tr, res


def test_the_error_estimate_points_at_an_interval_whose_dynamics_are_off(solved):
    """Compress the pad by 20 um more at one interval's start: its re-integration then
    starts from a state the collocation did not have, and its force differs by about
    k_p x 20 um at the first points.  That interval's error becomes the largest, the
    others do not change."""
    pr, tr, res = solved
    part = part_of(pr, res)
    base = interval_errors(tr, res, part)
    k, shift = 12, 20e-6
    start = k * tr.deg  # Radau: an interval's start is the previous one's last point
    assert res.t[start] == pytest.approx(tr.mesh[k] * res.t[-1], rel=1e-12)
    x = res.x.copy()
    x[start, INDEX["x2"]] += shift
    bumped = interval_errors(tr, type(res)(**{**res.__dict__, "x": x}), part)
    assert int(np.argmax(bumped)) == k
    expected = pr.model.pad_stiffness * shift / tr.formulation.F_ref
    assert bumped[k] == pytest.approx(expected, rel=0.5)
    others = np.delete(np.arange(tr.N), k)
    assert np.allclose(bumped[others], base[others], atol=1e-12)


def test_the_error_estimate_sees_a_damper_that_stops_on_the_mesh_only(solved):
    """The collocation's damper force 10 % of the peak lower at the last interval's points
    (as when the end condition, the damper stopped at T, is met by that interval's
    discretization error alone, with the muzzle force barely different): with the
    damper force (``damper``, a part that misses the end condition), that interval's
    error is the 10 %, the others do not change; without, nothing changes."""
    pr, tr, res = solved
    part = part_of(pr, res)
    base = interval_errors(tr, res, part, damper=True)
    F_DM = res.F_DM.copy()
    last = np.arange(len(F_DM) - tr.deg, len(F_DM))  # the last interval's points, T among them
    drop = 0.1 * tr.formulation.F_ref
    F_DM[last] -= drop
    stopped = type(res)(**{**res.__dict__, "F_DM": F_DM})
    bumped = interval_errors(tr, stopped, part, damper=True)
    assert int(np.argmax(bumped)) == tr.N - 1
    assert bumped[-1] == pytest.approx(0.1, abs=base[-1] + 1e-9)
    assert np.allclose(bumped[:-1], base[:-1], atol=1e-12)
    np.testing.assert_array_equal(interval_errors(tr, stopped, part),
                                  interval_errors(tr, res, part))  # fmt: skip


def test_the_error_estimate_falls_with_the_interval_width(solved):
    """Equal intervals 40 -> 100: the largest error falls at least as width^2 (Radau
    degree 3 is of higher order; measured 0.027 % -> 0.001 %)."""
    pr, tr, res = solved
    fine = Problem(solver={"intervals": 100}).to_domain()
    trf = transcribe(fine)
    rf = trf.solve(trf.guess_from(fine, first_start(fine)))
    e40, e100 = (
        interval_errors(tr, res, part_of(pr, res)),
        interval_errors(trf, rf, part_of(fine, rf)),
    )
    assert e100.max() < e40.max() / 2.5**2


def test_a_refined_transcription_on_equal_bounds_is_the_uniform_one(solved):
    """The mesh given explicitly as 40 equal intervals is the same NLP: objective and
    constraints agree at the same point (to rounding; the uniform one keeps its width
    as a constant, the refined one as a parameter of the interval function)."""
    pr, tr, res = solved
    trm = TimeCollocation(tr.formulation, pr.solver, np.linspace(0, 1, 41))
    w = tr.pack(tr.guess_from(pr, first_start(pr)))
    assert np.allclose(trm.pack(trm.guess_from(pr, first_start(pr))), w, rtol=1e-12, atol=1e-12)
    both = [ca.Function("nlp", [t.nlp["x"], t.nlp["p"]], [t.nlp["f"], t.nlp["g"]])
            for t in (tr, trm)]  # fmt: skip
    (f0, g0), (f1, g1) = (
        fn(w, np.append(t.Ft, t.taper_factor)) for fn, t in zip(both, (tr, trm), strict=True)
    )
    assert float(f1) == pytest.approx(float(f0), rel=1e-10)
    np.testing.assert_allclose(np.asarray(g1), np.asarray(g0), rtol=1e-9, atol=1e-9)


def test_refinement_brings_the_prediction_within_the_tolerance():
    """The reference from 40 intervals with a tolerance of 0.05 % of the peak: on 40 its
    part's verified force differs from the predicted by 0.13 %; the refinement splits
    where the error is, ends within the tolerance on fewer intervals than a uniform
    mesh that reaches it (100: 0.013 %), and the design's own summary says the same
    (its verification is a separate simulation)."""
    r = design(Problem(solver={"intervals": 40, "mesh_tolerance": 5e-4}), baseline=False)
    mesh = r.log.mesh
    assert r.status == "converged" and mesh.ended == "within the tolerance"
    assert 40 < mesh.final_intervals < 100
    first = next(s for s in r.log.stages if s.phase == "full" and s.intervals == 40)
    assert first.predicted_vs_verified > 5e-4
    assert r.ocp.verified_pv <= 5e-4 and len(r.ocp.mesh) == mesh.final_intervals + 1
    assert r.summary()["predicted_vs_verified_nrmse"] == pytest.approx(r.ocp.verified_pv, rel=1e-6)
    assert r.verified.metrics["nrmse"] <= first.verified_nrmse + 1e-3
    refined = [s for s in r.log.stages if s.phase == "refined"]
    assert refined and refined[-1].intervals == mesh.final_intervals


def test_no_refinement_when_switched_off():
    r = design(Problem(solver={"intervals": 40, "refine_passes": 0}), baseline=False)
    assert r.log.mesh.final_intervals == 40
    assert r.log.mesh.ended == "no refinement"
    assert not any(s.phase == "refined" for s in r.log.stages)


def test_a_refined_solution_replaces_the_previous_only_when_better(solved):
    """Kept: converged, limits and the end condition held as before, verified no worse
    (0.1 point), predicted better, or nearer the end condition the previous part missed;
    otherwise the reason is named."""
    import dataclasses

    from shockopt.optimal.base import Verification
    from shockopt.optimal.passes import MeshRefinement
    from shockopt.optimal.policy import SolvePolicy

    pr, _, res = solved
    policy = SolvePolicy.of(pr.solver)
    tol, refinement = policy.end_tolerance(), MeshRefinement(policy)

    def replace(r, **changed):  # a candidate with another verification
        names = {f"verified_{k}": k for k in ("nrmse", "limits_ok", "pv", "end")}
        status = changed.pop("status", r.status)
        new = dataclasses.replace(r.verification, **{names[k]: v for k, v in changed.items()})
        return dataclasses.replace(r, status=status, verification=new)

    ver = Verification(nrmse=0.0420, limits_ok=True, pv=2e-3, end=tol / 10, limits={})
    old = dataclasses.replace(res, verification=ver)
    better = replace(old, verified_nrmse=0.0425, verified_pv=1e-3)
    assert refinement.rejected(better, old) is None
    assert refinement.rejected(replace(better, status="failed"), old) == "did not converge"
    assert "breaks a limit" in refinement.rejected(replace(better, verified_limits_ok=False), old)
    assert "local optimum" in refinement.rejected(replace(better, verified_nrmse=0.0431), old)
    assert refinement.rejected(replace(better, verified_pv=2e-3), old) == "did not predict better"
    assert "end condition" in refinement.rejected(replace(better, verified_end=2 * tol), old)
    # a part that broke a limit before may be replaced by one that breaks one too
    broke = replace(old, verified_limits_ok=False)
    assert refinement.rejected(replace(better, verified_limits_ok=False), broke) is None
    # one that missed the end condition by one nearer it, even fitting worse
    missed = replace(old, verified_end=5 * tol)
    nearer = replace(better, verified_nrmse=0.0450, verified_pv=3e-3, verified_end=2 * tol)
    assert refinement.rejected(nearer, missed) is None
    assert "local optimum" in refinement.rejected(replace(nearer, verified_end=6 * tol), missed)
