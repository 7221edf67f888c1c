"""The solve strategy and its policy (issues 10, 30): no converged stage is lost, a
stalled solve is named, one still progressing goes on, a finer mesh is not worse than
the coarser one.  The tests pass a :class:`SolvePolicy` and read the
:class:`SolveLog`'s fields: none patches a module or matches a stage's label."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from shockopt.config.schema import Problem, SolverSpec, load_problem
from shockopt.jobs.design import design, diagnosis
from shockopt.optimal.attempts import At, Run, attempt
from shockopt.optimal.backoff import tightened
from shockopt.optimal.policy import DEFAULT, SolvePolicy
from shockopt.optimal.solve_log import SolveLog
from shockopt.optimal.strategy import Planned, _after, first_start
from shockopt.optimal.transcriptions import transcribe
from shockopt.output.report import report_for
from shockopt.output.summaries import design_summary


def trend(objective, inf_pr):
    return {"iteration": [0, 100], "objective": list(objective), "inf_pr": list(inf_pr)}


def test_the_policy_is_the_solver_block_and_its_own_knobs():
    """Every knob has a description; those a problem file sets come from its solver:
    block, the rest keep the policy's defaults; a policy is frozen."""
    solver = SolverSpec(max_iter=123, explore_above=0.2, refine_passes=0)
    policy = SolvePolicy.of(solver)
    assert (policy.max_iter, policy.explore_above, policy.refine_passes) == (123, 0.2, 0)
    for name, default, doc, key in SolvePolicy.knobs():
        assert len(doc) > 20, name
        assert getattr(policy, name) == (getattr(solver, key) if key else default)
    with pytest.raises(dataclasses.FrozenInstanceError):
        policy.max_iter = 1


@given(
    o=st.floats(1e-4, 1e2),
    i=st.floats(1e-10, 1e2),
    do=st.floats(-0.5, 0.5),
    di=st.floats(1e-3, 1e3),
    feasible=st.sampled_from([1e-8, 1e-6, 1e-4]),
    fall=st.sampled_from([1.5, 2.0, 4.0]),
)
def test_progress_is_read_from_the_last_quarter_of_the_iterations(o, i, do, di, feasible, fall):
    """Stopped by its iteration limit: progressing when an infeasibility above the
    policy's ``feasible`` fell by its factor, or the objective fell by the fraction
    without the infeasibility growing by more than ``infeasibility_growth`` (from
    ``feasible`` at least); stalled otherwise.  Any other stop is a failure."""
    p = DEFAULT.replace(feasible=feasible, progress_infeasibility=fall)
    t = trend([o, o * (1 - do)], [i, i * di])
    (o0, o1), (i0, i1) = t["objective"], t["inf_pr"]  # as stored (o * do rounds otherwise)
    fell = i0 > feasible and i1 * fall <= i0
    grew = i1 > p.infeasibility_growth * max(i0, feasible)
    lower = o0 - o1 >= p.progress_objective * o0 and not grew
    expected = "progressing" if fell or lower else "stalled"
    assert p.progress("Maximum_Iterations_Exceeded", t) == expected
    assert p.progress("Restoration_Failed", t) == "failed"


def test_a_crawl_on_a_feasible_point_is_stalled():
    """The last quarter of the profile breech's first 100 iterations at 200 intervals from
    the coarse solution (measured): feasible, its infeasibility down from 2.4e-7 to
    2.6e-10, the objective 1.8e-4 lower, the dual infeasibility stuck at 8.5e-7.  It
    crawled for 100 more iterations when counted as progressing."""
    crawl = trend([0.0017085, 0.0017082], [2.4e-7, 2.6e-10])
    assert DEFAULT.progress("Maximum_Iterations_Exceeded", crawl) == "stalled"


def test_an_objective_falling_while_the_infeasibility_wanders_is_progress():
    """The last quarter of the terminal-peak sawtooth's refined 202-interval solve's first
    100 iterations (measured): the objective 6 % lower, the infeasibility from 1.2e-5 to
    3.5e-5.  Cut as stalled there, the refinement was lost; going on, it converged in
    206.  An infeasibility 20 x higher is not progress, whatever the objective does."""
    wander = trend([0.0915055, 0.0857181], [1.2079e-5, 3.4686e-5])
    assert DEFAULT.progress("Maximum_Iterations_Exceeded", wander) == "progressing"
    away = trend([0.0915055, 0.0857181], [1.2079e-5, 2.4e-4])
    assert DEFAULT.progress("Maximum_Iterations_Exceeded", away) == "stalled"


# ------------------------------------------------------------- the one ordering rule
def candidate(fit, limits_ok=True, end=0.001, status="converged", met=True):
    """A verified candidate as the policy reads it."""
    return SimpleNamespace(
        status=status,
        verified_nrmse=fit,
        verified_limits_ok=limits_ok,
        verified_end=end,
        verified_criteria_met=met,
    )


@given(
    fits=st.lists(st.floats(0.01, 0.5), min_size=2, max_size=6),
    ok=st.lists(st.booleans(), min_size=6, max_size=6),
    met=st.lists(st.sampled_from([True, False, None]), min_size=6, max_size=6),
    ends=st.lists(st.sampled_from([None, 0.001, 0.05]), min_size=6, max_size=6),
)
def test_candidates_are_ranked_by_the_verdict_then_end_condition_then_fit(fits, ok, met, ends):
    """The best of any candidates holds every limit if one does, meets every acceptance
    criterion if one of those does (not judged counts as met), meets the end condition
    if one of those does, and fits best among those."""
    cs = [candidate(f, k, e, met=m) for f, k, m, e in zip(fits, ok, met, ends, strict=False)]
    best = min(cs, key=DEFAULT.rank)
    held = [c for c in cs if c.verified_limits_ok] or cs
    meeting = [c for c in held if c.verified_criteria_met is not False] or held
    ended = [c for c in meeting if DEFAULT.meets_end(c)] or meeting
    assert best.verified_nrmse == min(c.verified_nrmse for c in ended)
    assert best.verified_limits_ok == ended[0].verified_limits_ok
    assert DEFAULT.meets_criteria(best) == DEFAULT.meets_criteria(ended[0])
    assert DEFAULT.meets_end(best) == DEFAULT.meets_end(ended[0])


@given(df=st.floats(-0.05, 0.05), slack=st.sampled_from([0.0, 1e-3, 1e-2]))
def test_a_candidate_is_worse_by_the_policy_margin_only(df, slack):
    """``worse_reason``: a fit worse by more than ``worse_than_coarse`` is worse; a part
    that breaks a limit the other held, misses an acceptance criterion or an end
    condition it met, is worse whatever its fit; coming nearer an end condition both
    miss, or meeting the criteria the other missed, is better."""
    p = DEFAULT.replace(worse_than_coarse=slack)
    old = candidate(0.1)
    fit = 0.1 + df  # as the candidate holds it
    assert (p.worse_reason(candidate(fit), old) is None) == (fit <= 0.1 + slack)
    assert p.worse_reason(candidate(0.01, limits_ok=False), old) is not None
    assert p.worse_reason(candidate(0.01, end=0.5), old) is not None
    missed = candidate(0.1, end=0.5)
    assert p.worse_reason(candidate(0.3, end=0.2), missed) is None
    # the verdict before the fit: a better fit that misses a criterion is worse, a worse
    # fit that meets the criteria the other missed is better
    assert "criterion" in p.worse_reason(candidate(0.01, met=False), old)
    assert p.worse_reason(candidate(0.3), candidate(0.1, met=False)) is None
    assert p.good_enough(candidate(fit), old) == (fit <= 0.1 + slack)
    assert p.good_enough(candidate(0.9), None) and p.good_enough(candidate(0.9), missed)


def plan_of(*starts):
    retry = [s == "coarse solution" and i == 1 for i, s in enumerate(starts)]
    return [Planned(s, "", lambda tr: None, r) for s, r in zip(starts, retry, strict=True)]


def test_the_plan_after_a_candidate():
    """A failure from the coarse solution leaves its curvature retry and every start; a
    good-enough best within explore_above ends the plan; a good-enough poor fit drops
    only the start the coarse solution came from (the other starts are explored)."""
    plan = plan_of("coarse solution", "coarse solution", "guess", "reverse")
    coarse, failed = candidate(0.05), candidate(None, status="failed")
    after = _after(plan[1:], failed, None, coarse, DEFAULT, plan[2])
    assert [p.start for p in after] == ["coarse solution", "guess", "reverse"]
    good = candidate(0.05)
    assert _after(plan[1:], good, good, coarse, DEFAULT, plan[2]) == []
    poor_coarse, poor = candidate(0.3), candidate(0.3)
    after = _after(plan[1:], poor, poor, poor_coarse, DEFAULT, plan[2])
    assert [p.start for p in after] == ["reverse"]
    worse = candidate(0.4)  # worse than the coarse part: every start is still tried
    after = _after(plan[2:], worse, worse, poor_coarse, DEFAULT, plan[2])
    assert [p.start for p in after] == ["guess", "reverse"]


def test_when_every_fine_optimum_verifies_worse_the_coarse_part_is_the_design():
    """The reference at 150 MPa with no tolerance, with a policy that asks a fine part to
    verify 1 point better than the coarse one's (worse_than_coarse -1 %; the real rule
    is 'no more than 0.1 point worse'): no start of the 100-interval mesh does (4.22 %
    against 4.21 %), every start is tried, and the design is the coarse solution, said
    so as the fallback, not the best fine one.  That 40-interval part goes above 150 MPa
    between its points: it is backed off on its own mesh (it was returned above the
    limit), and holds it.  (That part keeps 3.7 % of the peak at T, simulated: the
    policy's end_slack is raised so that it counts as meeting the end condition, else
    it is no reference to compare the fine parts with.)"""
    # without the taper limit, as it was measured (with 0.5 mm/mm its third fine start,
    # the reverse method's, runs to 500 iterations)
    tight = Problem(design={"pressure_limit": "150 MPa", "limit_tolerance": 0, "taper_limit": None})
    policy = SolvePolicy.of(tight.solver).replace(worse_than_coarse=-0.01, end_slack=50)
    r = design(tight, baseline=False, policy=policy)
    coarse, stages = r.log.stages[0], r.log.stages
    fine = [s for s in stages if s.phase == "full"]
    assert coarse.phase == "coarse" and coarse.converged and coarse.intervals == 40
    assert [s.start for s in fine] == ["coarse solution", "guess", "reverse"]
    assert all(s.converged for s in fine)
    assert r.log.fallback is not None and r.log.mesh is None
    assert coarse.verified_limits_ok is False
    backed = [s for s in stages if s.phase == "backoff"]
    assert backed and backed[-1].converged and backed[-1].intervals == 40
    assert backed[-1].verified_limits_ok and r.log.backoff.factors == backed[-1].factors
    assert r.status == "converged" and r.verified.limit_violations == []
    assert r.verified.trajectory.summary["limits"]["chamber_pressure"]["value"] <= 150e6


def test_a_solve_stopped_while_progressing_goes_on_from_where_it_stopped():
    """The reference's 100-interval mesh from the initial guess, first uncut (n
    iterations), then with a policy that cuts IPOPT into runs of n - 5 iterations: the
    first run is stopped while it still converges, and goes on from its iterate,
    multipliers and barrier parameter (a warm start), so the two runs together take the
    uncut run's iterations, give or take two, to its optimum.  (With a fresh barrier
    parameter instead, a restart cost from 11 to 58 more iterations, or stalled, by where
    the cut fell.  The cut is relative because n is the machine's: 63 on an AMD EPYC.)"""
    pr = Problem().to_domain()
    tr = transcribe(pr)
    guess = tr.guess_from(pr, first_start(pr))
    at = At("a start", "gap", "full", "guess")
    uncut = attempt(Run(pr, DEFAULT, SolveLog()), tr, guess, at)
    assert uncut.status == "converged" and uncut.iterations > 20
    log = SolveLog()
    cut = attempt(Run(pr, DEFAULT.replace(restart_iter=uncut.iterations - 5), log), tr, guess, at)
    assert log.stages[0].restarts == 1 and cut.status == "converged"
    assert abs(cut.iterations - uncut.iterations) <= 2
    assert cut.objective == pytest.approx(uncut.objective, rel=1e-6)


@pytest.mark.slow
def test_a_fine_mesh_that_fails_keeps_the_converged_coarse_design():
    """The half sine at 100 intervals with a budget a start that the coarse mesh's
    solve fits in and the fine mesh's does not (measured first, uncut: 32 and 35
    iterations on this session's VM; 34 and 54 at 160 and 400 intervals of the
    reference before MUMPS's diagonal scaling, which made the reference's fine stage
    cheaper than its coarse one).  Every 100-interval start then fails; the design is
    the converged coarse part, backed off on its own mesh, and says so; its verification
    is that stage's."""
    pr = load_problem(TARGETS / "half_sine.yaml")
    uncut = design(pr, baseline=False).log.stages
    coarse = next(s.iterations for s in uncut if s.phase == "coarse")
    fine = next(s.iterations for s in uncut if s.phase == "full" and s.converged)
    if fine <= coarse:
        pytest.skip(f"the fine stage ({fine}) is no harder than the coarse one ({coarse})")
    starved = pr.model_copy(update={"solver": pr.solver.model_copy(update={"max_iter": coarse})})
    r = design(starved, baseline=False)
    stages = r.log.stages
    assert r.ocp.status == "converged" and r.status != "failed"
    assert r.log.fallback is not None
    assert not any(s.converged for s in stages if s.phase == "full")
    assert {s.start for s in stages if s.phase == "full"} >= {"coarse solution", "guess", "reverse"}
    done = [s for s in stages if s.converged]
    assert (done[0].phase, done[0].intervals) == ("coarse", 40)
    assert all(s.phase == "backoff" and s.intervals == 40 for s in done[1:])
    assert abs(r.verified.metrics["nrmse"] - done[-1].verified_nrmse) < 1e-9


def test_a_failure_names_every_stage_and_how_the_last_one_ended():
    """Five iterations a solve: nothing converges.  The result is a failure whose message
    names the solver's status, whether the last solve stalled or was still progressing
    (with its objective and infeasibility trend), and every stage tried."""
    r = design(Problem(solver={"max_iter": 5}), baseline=False)
    assert r.status == "failed" and r.ocp.status == "failed"
    assert r.ocp.progress in ("stalled", "progressing")
    text = r.message
    assert "Maximum_Iterations_Exceeded" in text and f", {r.ocp.progress}: from iteration" in text
    stages = r.log.stages
    assert [s.phase for s in stages][:1] == ["coarse"] and stages[-1].start == "reverse"
    assert not any(s.converged for s in stages)
    assert all(f"{s.label}: failed" in text for s in stages)
    assert r.message == diagnosis(r.ocp, r.log)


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


# the sawtooth's multi-start takes 20 s: slow (the half sine takes the same path, the
# poor fit's starts with the reverse method's among them, in the default suite)
DEFAULT_MESH_KINDS = [
    pytest.param(k, marks=pytest.mark.slow) if k == "sawtooth" else k for k in KINDS
]


@pytest.mark.parametrize("kind", DEFAULT_MESH_KINDS)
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
    tol = SolvePolicy.of(r.problem.solver).end_tolerance()
    summary = design_summary(r)
    end = summary["end_condition"]
    assert r.ocp.verified_end <= tol and end["met"]
    # the one verdict: the reference meets the default criteria; the half sine, which no
    # gap law of this pad can shape (29 % nrmse), converges but does not meet them
    if kind in ("breech", "half_sine"):
        v = summary["verdict"]
        assert v["met"] is (kind == "breech") and r.met is (kind == "breech")
        nrmse = next(j for j in v["criteria"] if j["key"] == "nrmse")
        assert nrmse["ok"] is (r.ocp.verified_nrmse <= 0.08)
    assert end["verified_fraction_of_peak"] == pytest.approx(r.ocp.verified_end, rel=1e-9)
    fine = [s for s in r.log.stages if s.phase == "full"]
    if r.ocp.verified_nrmse > r.problem.solver.explore_above:
        assert any(s.start == "reverse" for s in fine)
        # said in summary.json and the report (when the poor fit alone asked for it)
        said = r.log.explored
        assert said is not None or not r.log.stages[1].converged
        if said:
            assert design_summary(r)["explored"] == said and said in report_for(r)
        done = [s for s in fine if s.converged]
        ranked = min(
            done,
            key=lambda s: (not s.verified_limits_ok, s.verified_end_force > tol, s.verified_nrmse),
        )
        # that start's part, backed off where it breaks a limit (within 0.1 point)
        assert abs(r.ocp.verified_nrmse - ranked.verified_nrmse) <= 1e-3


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
    assert fine.verified.limit_violations == [] and fine.log.backoff.factors
    assert fine.ocp.verified_end <= SolvePolicy.of(fine.problem.solver).end_tolerance()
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
    pr = Problem().to_domain()
    tr = transcribe(pr)
    res = tr.solve(tr.guess_from(pr, first_start(pr)), max_iter=0)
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
    """The collocation holds 150 MPa and 5 mm/ms at its points; its part, as machined (linear
    between the points) and judged on the continuous run, goes above both between them:
    at 40 intervals the pressure by 0.14 % and the gap rate by 4 % (the piston meets a
    chord at the speed it had at its start, where the speed falls steeply; 29 % with the
    1 nm stations of before, whose last micrometre kept a step). Solved again with each
    limit scaled, warm, the part holds both with no tolerance. The first pass scales by
    limit / verified value; the next ones, where needed, on the secant through the passes
    (the gap rate once went 5.17 -> 5.04 -> 5.006 mm/ms over three proportional passes
    and stayed 0.12 % above; on the secant it held after three); here one pass holds
    both. The fit moves by 0.008 point: the gap rate backed off to 0.96 of its limit at
    the points (0.06 point and 0.74 with the 1 nm stations)."""
    plain, backed = design(_tight(0), baseline=False), design(_tight(3), baseline=False)
    rows = plain.verified.trajectory.summary["limits"]
    peak, rate = rows["chamber_pressure"]["value"], rows["gap_rate"]["value"]
    assert plain.status == "limit_violated" and peak > 150e6 and rate > 1.03 * 5.0
    assert backed.status == "converged" and backed.verified.limit_violations == []
    assert backed.verified.trajectory.summary["limits"]["chamber_pressure"]["value"] <= 150e6
    assert backed.verified.trajectory.summary["limits"]["gap_rate"]["value"] <= 5.0
    passes = [s for s in backed.log.stages if s.phase == "backoff"]
    assert 1 <= len(passes) <= 3 and all(p.converged for p in passes)
    margin = SolvePolicy.of(backed.problem.solver).backoff_margins[0]
    assert passes[0].factors["pressure"] == pytest.approx(150e6 / peak * (1 - margin), rel=1e-9)
    assert backed.log.backoff.factors == passes[-1].factors
    nrmse = (plain.verified.metrics["nrmse"], backed.verified.metrics["nrmse"])
    assert abs(nrmse[1] - nrmse[0]) <= 1e-3, nrmse


def test_the_half_sine_part_holds_its_limits_after_the_back_off():
    """The half sine at the default mesh: the collocation's optimum maps to a part above
    the pressure and gap-rate limits between the points; backed off (default settings),
    the part holds every limit, within 0.1 point of that optimum's fit."""
    r = designed("half_sine")
    assert r.status == "converged" and r.verified.limit_violations == [], r.message
    stages = r.log.stages
    backed = [i for i, s in enumerate(stages) if s.phase == "backoff"]
    assert backed and stages[backed[-1]].verified_limits_ok
    # the part it backed off: the last converged stage before it (another start may have
    # been tried and failed in between)
    before = [st for st in stages[: backed[0]] if st.converged][-1]
    assert before.verified_limits_ok is False
    assert abs(r.verified.metrics["nrmse"] - before.verified_nrmse) <= 1e-3
    # the time transcription's path limits (the part's taper too: 0.5 mm/mm by default)
    assert set(r.log.backoff.factors) <= {"pressure", "gap_rate", "taper"}


def _limits(**rows):
    """Verified limit rows as simulation.limits gives them, from (value, limit) pairs."""
    out = {}
    for name, (value, limit, ok) in rows.items():
        out[name] = {"value": value, "limit": limit, "kind": "max",
                     "margin": (limit - value) / limit, "ok": ok}  # fmt: skip
    return SimpleNamespace(verified_limits_ok=all(r["ok"] for r in out.values()),
                           verified_limits=out)  # fmt: skip


def test_the_back_off_scales_every_exceeded_path_limit_once():
    m = DEFAULT.backoff_margins[0]
    res = _limits(
        chamber_pressure=(255e6, 250e6, False),
        damper_force=(18.87e6, 18.5e6, False),  # the same excursion: not counted twice
        gap_rate=(5.002, 5.0, True),  # above, within the tolerance: backed off too
        stroke=(0.05, 0.1, True),
    )
    f = tightened(res, {"pressure": 0.99}, m)
    assert f["pressure"] == pytest.approx(0.99 * min(250 / 255, 18.5 / 18.87) * (1 - m))
    assert f["gap_rate"] == pytest.approx(5.0 / 5.002 * (1 - m))
    assert "stroke" not in f
    assert tightened(_limits(chamber_pressure=(249e6, 250e6, True)), {}, m) is None
    # a broken limit that no back-off of a collocated path limit moves
    gap = _limits(chamber_pressure=(255e6, 250e6, False), min_gap=(1e-4, 2e-4, False))
    assert tightened(gap, {}, m) is None
    bottoming = _limits(stroke=(0.1, 0.1, False))  # reached, not exceeded
    assert tightened(bottoming, {}, m) is None
