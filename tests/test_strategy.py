"""The solve strategy (issue 10): no converged stage is lost, a stalled solve is named,
one still progressing goes on, a finer mesh is not worse than the coarser one."""

from __future__ import annotations

import functools
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from shockopt.config.schema import Problem, load_problem
from shockopt.jobs.design import design, diagnosis
from shockopt.optimal.backoff import MARGINS, tightened
from shockopt.optimal.base import (
    FEASIBLE,
    INFEASIBILITY_GROWTH,
    PROGRESS_INFEASIBILITY,
    PROGRESS_OBJECTIVE,
    progress_of,
)
from shockopt.optimal.candidates import end_tolerance
from shockopt.optimal.strategy import initial_guess
from shockopt.optimal.transcriptions import transcribe
from shockopt.output.report import report_for
from shockopt.output.summaries import design_summary


def trend(objective, inf_pr):
    return {"iteration": [0, 100], "objective": list(objective), "inf_pr": list(inf_pr)}


@given(
    o=st.floats(1e-4, 1e2),
    i=st.floats(1e-10, 1e2),
    do=st.floats(-0.5, 0.5),
    di=st.floats(1e-3, 1e3),
)
def test_progress_is_read_from_the_last_quarter_of_the_iterations(o, i, do, di):
    """Stopped by its iteration limit: progressing when an infeasibility above FEASIBLE
    fell by the factor, or the objective fell by the fraction without the infeasibility
    growing by more than INFEASIBILITY_GROWTH (from FEASIBLE at least); stalled
    otherwise.  Any other stop is a failure, whatever the trend."""
    t = trend([o, o * (1 - do)], [i, i * di])
    (o0, o1), (i0, i1) = t["objective"], t["inf_pr"]  # as stored (o * do rounds otherwise)
    fell = i0 > FEASIBLE and i1 * PROGRESS_INFEASIBILITY <= i0
    lower = o0 - o1 >= PROGRESS_OBJECTIVE * o0 and i1 <= INFEASIBILITY_GROWTH * max(i0, FEASIBLE)
    expected = "progressing" if fell or lower else "stalled"
    assert progress_of("Maximum_Iterations_Exceeded", t) == expected
    assert progress_of("Restoration_Failed", t) == "failed"


def test_a_crawl_on_a_feasible_point_is_stalled():
    """The last quarter of the profile breech's first 100 iterations at 200 intervals from
    the coarse solution (measured): feasible, its infeasibility down from 2.4e-7 to
    2.6e-10, the objective 1.8e-4 lower, the dual infeasibility stuck at 8.5e-7.  It
    crawled for 100 more iterations when counted as progressing."""
    crawl = trend([0.0017085, 0.0017082], [2.4e-7, 2.6e-10])
    assert progress_of("Maximum_Iterations_Exceeded", crawl) == "stalled"


def test_an_objective_falling_while_the_infeasibility_wanders_is_progress():
    """The last quarter of the terminal-peak sawtooth's refined 202-interval solve's first
    100 iterations (measured): the objective 6 % lower, the infeasibility from 1.2e-5 to
    3.5e-5.  Cut as stalled there, the refinement was lost; going on, it converged in
    206.  An infeasibility 20 x higher is not progress, whatever the objective does."""
    wander = trend([0.0915055, 0.0857181], [1.2079e-5, 3.4686e-5])
    assert progress_of("Maximum_Iterations_Exceeded", wander) == "progressing"
    away = trend([0.0915055, 0.0857181], [1.2079e-5, 2.4e-4])
    assert progress_of("Maximum_Iterations_Exceeded", away) == "stalled"


def test_a_fine_mesh_that_fails_from_the_coarse_solution_is_solved_from_the_guess(
    monkeypatch,
):
    """The fine stage from the converged coarse solution fails (issue 10: the terminal-peak
    sawtooth's 100-interval stage hit the iteration limit there on a Xeon, and the design
    failed; on an EPYC the same stage converges in 325 iterations, so the failure is made
    here: that stage alone gets 5 iterations).  The design goes on and solves the fine
    mesh from the initial guess, which converges; that is the design, not the coarse one."""
    import shockopt.optimal.strategy as strategy

    real = strategy._attempt

    def starved(problem, tr, guess, info, name, *args, **kw):
        if "from the coarse solution" in name:
            s = problem.solver.model_copy(update={"max_iter": 5})
            problem = problem.model_copy(update={"solver": s})
        return real(problem, tr, guess, info, name, *args, **kw)

    monkeypatch.setattr(strategy, "_attempt", starved)
    r = design(Problem(), baseline=False)
    coarse, first, second = r.info["stages"][:3]
    assert coarse["status"] == "converged" and coarse["verified_nrmse"] is not None
    assert "from the coarse solution" in first["stage"] and first["status"] == "failed"
    assert first["iterations"] == 5 and first["trend"]["objective"]
    assert second["stage"] == "gap, 100 intervals" and second["status"] == "converged"
    assert r.ocp.status == "converged" and r.ocp.verified_nrmse == second["verified_nrmse"]
    assert "fallback" not in r.info


def test_when_every_fine_optimum_verifies_worse_the_coarse_part_is_the_design(monkeypatch):
    """The reference at 150 MPa with no tolerance, with a fine part required to verify 1
    point better than the coarse one's (WORSE_THAN_COARSE = -1 %; the real rule is 'no
    more than 0.1 point worse'): no start of the 100-interval mesh does (4.22 % against
    4.21 %), every start is tried, and the design is the coarse solution, said so as the
    fallback, not the best fine one.  That 40-interval part goes above 150 MPa between
    its points: it is backed off on its own mesh (it was returned above the limit), and
    holds it.  (That part keeps 3.7 % of the peak at T, simulated: END_SLACK is raised
    so that it counts as meeting the end condition, else it is no reference to compare
    the fine parts with.)"""
    import shockopt.optimal.candidates as candidates
    import shockopt.optimal.strategy as strategy

    monkeypatch.setattr(strategy, "WORSE_THAN_COARSE", -0.01)
    monkeypatch.setattr(candidates, "END_SLACK", 50)
    # without the taper limit, as it was measured (with 0.5 mm/mm its third fine start,
    # the reverse method's, runs to 500 iterations)
    tight = {"pressure_limit": "150 MPa", "limit_tolerance": 0, "taper_limit": None}
    r = design(Problem(design=tight), baseline=False)
    coarse, stages = r.info["stages"][0], r.info["stages"]
    fine = [s for s in stages if s["intervals"] == 100 and "backed off" not in s["stage"]]
    assert "coarse mesh" in coarse["stage"] and coarse["status"] == "converged"
    assert len(fine) == 3 and all(st["status"] == "converged" for st in fine)
    assert "40-interval solution is the design" in r.info["fallback"]
    assert "verifies worse" in r.info["fallback"]
    assert coarse["verified_limits_ok"] is False
    backed = [s for s in stages if "40 intervals, limits backed off" in s["stage"]]
    assert backed and backed[-1]["status"] == "converged" and backed[-1]["intervals"] == 40
    assert r.info["backoff"]["ended"] == "the part holds the path limits"
    assert r.status == "converged" and r.verified.limit_violations == []
    assert r.verified.trajectory.summary["limits"]["chamber_pressure"]["value"] <= 150e6


def test_a_solve_stopped_while_progressing_goes_on_from_where_it_stopped(monkeypatch):
    """The reference's 100-interval mesh from the initial guess, first uncut (n
    iterations), then with IPOPT cut into runs of n - 5 iterations: the first run is
    stopped while it still converges, and goes on from its iterate, multipliers and
    barrier parameter (a warm start), so the two runs together take the uncut run's
    iterations, give or take two, to its optimum.  (With a fresh barrier parameter
    instead, a restart cost from 11 to 58 more iterations, or stalled, by where the cut
    fell.  The cut is relative because n is the machine's: 63 on an AMD EPYC.)"""
    import shockopt.optimal.strategy as strategy

    pr = Problem()
    tr = transcribe(pr)
    guess = strategy.initial_guess(pr, tr)[0]
    uncut = strategy._attempt(pr, tr, guess, {"stages": []}, "uncut", False)
    assert uncut.status == "converged" and uncut.iterations > 20
    monkeypatch.setattr(strategy, "RESTART_ITER", uncut.iterations - 5)
    info = {"stages": []}
    cut = strategy._attempt(pr, tr, guess, info, "cut", False)
    assert info["stages"][0]["restarts"] == 1 and cut.status == "converged"
    assert abs(cut.iterations - uncut.iterations) <= 2
    assert cut.objective == pytest.approx(uncut.objective, rel=1e-6)


@pytest.mark.slow
def test_a_fine_mesh_that_fails_keeps_the_converged_coarse_design():
    """400 intervals, 40 iterations a start (about 30 s): the 160-interval coarse mesh
    converges (34), the fine one (54 from the coarse solution) from no start.  The
    design is the coarse one and says so; its verification is that stage's."""
    r = design(Problem(solver={"intervals": 400, "max_iter": 40}), baseline=False)
    stages = r.info["stages"]
    assert r.ocp.status == "converged" and r.status != "failed"
    assert "160-interval solution is the design" in r.info["fallback"]
    done = [s for s in stages if s["status"] == "converged"]
    assert len(done) == 1 and "coarse mesh (160 intervals)" in done[0]["stage"]
    assert abs(r.verified.metrics["nrmse"] - done[0]["verified_nrmse"]) < 1e-9
    assert any("reverse method's start" in s["stage"] for s in stages)


def test_a_failure_names_every_stage_and_how_the_last_one_ended():
    """Five iterations a solve: nothing converges.  The result is a failure whose message
    names the solver's status, whether the last solve stalled or was still progressing
    (with its objective and infeasibility trend), and every stage tried."""
    r = design(Problem(solver={"max_iter": 5}), baseline=False)
    assert r.status == "failed" and r.ocp.status == "failed"
    assert r.ocp.progress in ("stalled", "progressing")
    text = r.message
    assert "Maximum_Iterations_Exceeded" in text and f", {r.ocp.progress}: from iteration" in text
    assert "Stages tried" in text and "coarse mesh (40 intervals): failed" in text
    assert "reverse method's start: failed" in text
    assert r.message == diagnosis(r.ocp, r.info)


TARGETS = Path(__file__).resolve().parent.parent / "problems" / "targets"


@functools.cache
def designed(kind: str, intervals: int = 100, **solver):
    """The kind's problem file of problems/targets/ (the reference for 'breech'), designed
    once per module for the tests that read it."""
    pr = Problem() if kind == "breech" else load_problem(TARGETS / f"{kind}.yaml")
    update = {"intervals": intervals, **solver}
    pr = pr.model_copy(update={"solver": pr.solver.model_copy(update=update)})
    return design(pr, baseline=False)


KINDS = ["breech", "half_sine", "sawtooth", "trapezoid", "double_exp", "noisy_csv"]


@pytest.mark.parametrize("kind", KINDS)
def test_every_target_kind_converges_at_the_default_mesh(kind):
    """Each built-in target kind and a noisy measured CSV, at the reference values with
    the reference's impulse: the optimizer converges at 100 intervals (whether the part
    then holds every limit is the verification's verdict, not the solver's), and the
    part, simulated, meets the end condition: its damper force at T is within
    candidates.end_tolerance of the peak (the trapezoid's best part at 100 intervals
    kept 6.8 %, the sawtooth's 22 %, before the verification read it), as summary.json
    says.  A part that verifies worse than solver.explore_above (the half sine, the
    sawtooth) is the best of the full mesh's starts, the reverse method's among them,
    those that meet the end condition first.  The sawtooth
    without the limits back-off, which comes after convergence (it takes 110
    iterations, 10-20 s here; the back-off has tests of its own, the sawtooth's a slow
    one)."""
    r = designed(kind, backoff_passes=0) if kind == "sawtooth" else designed(kind)
    assert r.ocp is not None and r.ocp.status == "converged", r.message
    assert r.verified is not None and r.ocp.verified_nrmse == pytest.approx(
        r.verified.metrics["nrmse"], abs=1e-9
    )
    tol = end_tolerance(r.problem.solver)
    end = design_summary(r)["end_condition"]
    assert r.ocp.verified_end <= tol and end["met"]
    assert end["verified_fraction_of_peak"] == pytest.approx(r.ocp.verified_end, rel=1e-9)
    fine = [s for s in r.info["stages"] if s["intervals"] == 100]
    if r.ocp.verified_nrmse > r.problem.solver.explore_above:
        assert any("reverse method's start" in s["stage"] for s in fine)
        # said in summary.json and the report (when the poor fit alone asked for it)
        said = r.info.get("explored") or ""
        assert "explore_above" in said or r.info["stages"][1]["status"] != "converged"
        if said:
            assert design_summary(r)["explored"] == said and said in report_for(r)
        done = [s for s in fine if s["status"] == "converged"]
        starts = [s for s in done if "backed off" not in s["stage"]]
        ranked = min(
            starts,
            key=lambda s: (
                not s["verified_limits_ok"],
                s["verified_end_force"] > tol,
                s["verified_nrmse"],
            ),
        )
        # that start's part, backed off where it breaks a limit (within 0.1 point)
        assert abs(r.ocp.verified_nrmse - ranked["verified_nrmse"]) <= 1e-3


@pytest.mark.slow
def test_the_sawtooth_part_holds_its_limits_and_is_not_worse_than_on_50_intervals():
    """The terminal-peak sawtooth (about 40 s): at 100 intervals its starts reach local
    optima points apart (29.06 % from the guess, 27.57 % from the reverse method's start,
    both above the pressure and gap-rate limits between the points).  The 27.57 % part
    meets the end condition, the damper stopped at T, on its mesh only: simulated, it
    keeps 22 % of the peak at T.  The reverse start is tried (the fit is above
    explore_above), the best part that stops is backed off, going on while its pass
    progresses, until it holds every limit; it verifies within 0.1 point of the
    50-interval design (29.88 %, on a mesh refined to 77 intervals).  (Before the end
    condition was verified: 27.60 % at 100 intervals, 28.40 % at 200.)"""
    coarse, fine = designed("sawtooth", 50), designed("sawtooth", 100)
    assert coarse.status == fine.status == "converged", fine.message
    assert fine.verified.limit_violations == [] and fine.info["backoff"]["factors"]
    assert fine.ocp.verified_end <= end_tolerance(fine.problem.solver)
    assert fine.verified.metrics["nrmse"] <= coarse.verified.metrics["nrmse"] + 1e-3


@pytest.mark.parametrize(
    "kind",
    [
        "breech",
        # the breech curve with measurement noise: the same optimum within 0.04 point
        pytest.param("noisy_csv", marks=pytest.mark.slow),
        # without the pad-unloading terminal row: 10.9 % on 100, 14.2 % verified on 200
        # (10.1 % predicted), its event going on into a second pulse after T.  Slow since
        # its fit (10.8 %) is above explore_above: the reverse start too, 16 s
        pytest.param("double_exp", marks=pytest.mark.slow),
        # 28.63 % on 200 (a mesh refined to 202: every 200-interval start kept 4.4 % of
        # the peak at T, 28.39 %), 29.12 % on 100; 0.8 point worse before the end
        # condition was verified.  About 60 s
        pytest.param("sawtooth", marks=pytest.mark.slow),
    ],
)  # fmt: skip
def test_a_finer_mesh_is_not_worse(kind):
    """200 intervals verify no more than 0.1 point worse than 100."""
    coarse, fine = designed(kind, 100), designed(kind, 200)
    assert coarse.ocp.status == fine.ocp.status == "converged"
    assert fine.verified.metrics["nrmse"] <= coarse.verified.metrics["nrmse"] + 1e-3


def test_max_iter_0_evaluates_the_start_only():
    """``solve(guess, max_iter=0)`` is the diagnostic of a start: no iteration, a failure
    with the start's violations (0 once fell back to solver.max_iter and solved fully)."""
    pr = Problem()
    tr = transcribe(pr)
    res = tr.solve(initial_guess(pr, tr)[0], max_iter=0)
    assert res.iterations == 0 and res.status == "failed" and res.violations


# ----------------------------------------------------------------------- limits back-off
def _tight(backoff_passes: int) -> Problem:
    """The reference with its pressure limit active (150 MPa) and no tolerance, without
    the taper limit, as measured (with the default 0.5 mm/mm its part takes two passes,
    pressure x0.9983 then x0.9980)."""
    return Problem(
        design={"pressure_limit": "150 MPa", "limit_tolerance": 0, "taper_limit": None},
        solver={"intervals": 40, "continuation": False, "backoff_passes": backoff_passes},
    )


def test_a_part_above_a_path_limit_between_the_points_is_backed_off_until_it_holds():
    """The collocation holds 150 MPa and 5 mm/ms at its points; its part, as machined
    (linear between the points) and judged on the continuous run, goes above both
    between them: at 40 intervals the gap rate by 29 % (the piston meets a chord at the
    speed it had at its start, where the speed falls steeply).  Solved again with each
    limit scaled, warm, the part holds both with no tolerance.  The first pass scales by
    limit / verified value; the next ones on the secant through the passes (the gap rate
    went 5.17 -> 5.04 -> 5.006 mm/ms over three proportional passes and stayed 0.12 %
    above; on the secant it holds after three).  The fit moves by 0.06 point: the gap
    rate backed off to 0.74 of its limit at the points."""
    plain, backed = design(_tight(0), baseline=False), design(_tight(3), baseline=False)
    rows = plain.verified.trajectory.summary["limits"]
    peak, rate = rows["chamber_pressure"]["value"], rows["gap_rate"]["value"]
    assert plain.status == "limit_violated" and peak > 150e6 and rate > 1.25 * 5.0
    assert backed.status == "converged" and backed.verified.limit_violations == []
    assert backed.verified.trajectory.summary["limits"]["chamber_pressure"]["value"] <= 150e6
    assert backed.verified.trajectory.summary["limits"]["gap_rate"]["value"] <= 5.0
    passes = [s for s in backed.info["stages"] if "limits backed off" in s["stage"]]
    assert 1 <= len(passes) <= 3 and all(p["status"] == "converged" for p in passes)
    first = re.search(r"pressure x([0-9.]+)", passes[0]["stage"]).group(1)
    assert float(first) == pytest.approx(150e6 / peak * (1 - MARGINS[0]), abs=1e-4)
    assert backed.info["backoff"]["ended"] == "the part holds the path limits"
    nrmse = (plain.verified.metrics["nrmse"], backed.verified.metrics["nrmse"])
    assert abs(nrmse[1] - nrmse[0]) <= 1e-3, nrmse


def test_the_half_sine_part_holds_its_limits_after_the_back_off():
    """The half sine at the default mesh: the collocation's optimum maps to a part above
    the pressure and gap-rate limits between the points; backed off (default settings),
    the part holds every limit, within 0.1 point of that optimum's fit."""
    r = designed("half_sine")
    assert r.status == "converged" and r.verified.limit_violations == [], r.message
    stages = r.info["stages"]
    backed = [i for i, s in enumerate(stages) if "limits backed off" in s["stage"]]
    assert backed and stages[backed[-1]]["verified_limits_ok"]
    # the part it backed off: the last converged stage before it (another start may have
    # been tried and failed in between)
    before = [st for st in stages[: backed[0]] if st["status"] == "converged"][-1]
    assert before["verified_limits_ok"] is False
    assert abs(r.verified.metrics["nrmse"] - before["verified_nrmse"]) <= 1e-3
    # the time transcription's path limits (the part's taper too: 0.5 mm/mm by default)
    assert set(r.info["backoff"]["factors"]) <= {"pressure", "gap_rate", "taper"}


def _limits(**rows):
    """Verified limit rows as simulation.limits gives them, from (value, limit) pairs."""
    out = {}
    for name, (value, limit, ok) in rows.items():
        out[name] = {"value": value, "limit": limit, "kind": "max",
                     "margin": (limit - value) / limit, "ok": ok}  # fmt: skip
    return SimpleNamespace(verified_limits_ok=all(r["ok"] for r in out.values()),
                           verified_limits=out)  # fmt: skip


def test_the_back_off_scales_every_exceeded_path_limit_once():
    m = MARGINS[0]
    res = _limits(
        chamber_pressure=(255e6, 250e6, False),
        damper_force=(18.87e6, 18.5e6, False),  # the same excursion: not counted twice
        gap_rate=(5.002, 5.0, True),  # above, within the tolerance: backed off too
        stroke=(0.05, 0.1, True),
    )
    f = tightened(res, {"pressure": 0.99})
    assert f["pressure"] == pytest.approx(0.99 * min(250 / 255, 18.5 / 18.87) * (1 - m))
    assert f["gap_rate"] == pytest.approx(5.0 / 5.002 * (1 - m))
    assert "stroke" not in f
    assert tightened(_limits(chamber_pressure=(249e6, 250e6, True)), {}) is None
    # a broken limit that no back-off of a collocated path limit moves
    gap = _limits(chamber_pressure=(255e6, 250e6, False), min_gap=(1e-4, 2e-4, False))
    assert tightened(gap, {}) is None
    bottoming = _limits(stroke=(0.1, 0.1, False))  # reached, not exceeded
    assert tightened(bottoming, {}) is None
