"""How the design NLP is solved: starts, mesh continuation, passes, staging.

Every knob is a field of :class:`~shockopt.optimal.policy.SolvePolicy` (why each has
its value: docs/solver-decisions.md); every candidate is ordered and accepted by the
policy's one rule (:meth:`~shockopt.optimal.policy.SolvePolicy.rank`,
:meth:`~shockopt.optimal.policy.SolvePolicy.worse_reason`); what was done is a
:class:`~shockopt.optimal.solve_log.SolveLog`.  The transcription is used through its
contract (:mod:`shockopt.optimal.base`) and its capabilities only.

1. Starts: a forward simulation with the constant gap whose damper stroke lasts as long
   as the target (or ``solver.initial_gap``), or the reverse method's design
   (``solver.initial_guess: reverse``), placed on its grid by the transcription
   (``guess_from``); the reverse method's start is the second start.
2. Mesh continuation (a ``meshed`` transcription): first on ``coarse_fraction`` of the
   intervals (a coarse mesh above ``direct_intervals`` by continuation itself), then
   the full mesh by a plan of stages (:func:`_fine_plan`, :func:`_after`): from the
   coarse solution (``refine_from``), with the inertia-free curvature test when that
   failed (``curvature_retry``), then from each start.  The plan ends when the best
   candidate is good enough (not worse than the coarse one's) and fits within
   ``explore_above``; a poor fit drops only the start the coarse solution came from.
   IPOPT runs at most ``restart_iter`` iterations at a time and goes on warm while
   progressing (:mod:`shockopt.optimal.attempts`).
3. Passes (:mod:`shockopt.optimal.passes`): the best full-mesh candidate is refined
   (``refinable``), solved again with the peak band as rows when its part's peak is
   outside it (``aimable``, the design's last step), then backed off where its part
   breaks a path limit (``tightenable``).  When it is worse than the coarse one, or
   none converged, the converged coarse candidate is the design (``log.fallback``),
   backed off too; never a failure when a stage converged.
4. Staging: with free static parameters, first with them fixed at the problem's
   values (clipped into their bounds), then free from that solution.
5. Scenarios: the part for the problem's own values alone (1.-4., the free static
   parameters then freed by shooting that event), then the part shared by every
   scenario from it by the ``shooting`` transcription.

``solve_optimal(problem, policy=None) -> (OcpResult, SolveLog)``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shockopt import progress
from shockopt.config.transcription_kinds import kind_of
from shockopt.domain.problem import DesignProblem
from shockopt.optimal.attempts import At, Run, attempt, record, stage_of
from shockopt.optimal.base import Guess, OcpResult, Transcription
from shockopt.optimal.base import Start as GuessStart
from shockopt.optimal.candidates import with_params
from shockopt.optimal.passes import AcceptanceAim, LimitsBackoff, MeshRefinement
from shockopt.optimal.policy import SolvePolicy
from shockopt.optimal.solve_log import SolveLog
from shockopt.optimal.solve_log import StartKind as Start
from shockopt.optimal.transcriptions import transcribe
from shockopt.physics.shaft import machined_profile
from shockopt.simulation.simulate import Gap, SimulationError, simulate

#: the label of the retry from the coarse solution with the curvature test
CURVATURE_TEST = "inertia-free curvature test"


def duration_matched_gap(problem: DesignProblem) -> float:
    """The constant gap whose damper stroke (until the closing speed is back to ~0)
    lasts as long as the target."""
    d, D = problem.design, problem.curve.duration
    lo, hi = np.log(d.gap_min), np.log(d.gap_max)
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        try:
            s = simulate(problem, Gap.constant(np.exp(mid))).summary
        except SimulationError:
            hi = mid
            continue
        end = s["closing_speed_zero_s"]
        too_long = s["ended_by"] in ("stroke_limit", "time_limit") or end is None or end > D
        lo, hi = (lo, mid) if too_long else (mid, hi)
    return float(np.exp(0.5 * (lo + hi)))


def first_start(problem: DesignProblem) -> GuessStart:
    """The problem's start (``solver.initial_guess``), as a gap to simulate and as a
    part; ``how`` says what each transcription takes, by what it designs."""
    s, lim = problem.solver, problem.design.stroke_limit
    params = {k: getattr(problem.model, k) for k in problem.design.free}
    if s.initial_guess == "reverse":
        from shockopt.reverse import reverse_design

        rd = reverse_design(problem.nominal())
        prof = machined_profile(rd.stroke, rd.h, lim).as_table()
        how = {
            "h(t)": "forward simulation of the reverse method's schedule h(t)",
            "h(s)": "the reverse method's profile",
        }
        return GuessStart(Gap.schedule(rd.t, rd.h), prof, params, how)
    h0 = s.initial_gap or duration_matched_gap(problem.nominal())
    text = f"forward simulation with a constant gap of {h0 * 1e3:.4g} mm"
    if s.initial_gap is None:
        text += " (the event then lasts as long as the target)"
    prof = (np.array([0.0, lim]), np.array([h0, h0]))
    return GuessStart(Gap.constant(h0), prof, params, {"h(t)": text, "h(s)": text})


def held_at_start(problem: DesignProblem) -> tuple[DesignProblem, dict]:
    """(the problem with its free static parameters fixed at their values clipped into
    their bounds, those values); the problem itself without free parameters."""
    free = problem.design.free
    if not free:
        return problem, {}
    start = {k: float(np.clip(getattr(problem.model, k), b.min, b.max)) for k, b in free.items()}
    fixed = with_params(problem, start)
    return fixed.with_design(free={}), start


@dataclass(frozen=True)
class Planned:
    """A stage the plan may still run: what it starts from and how its guess is made."""

    start: Start
    label: str  # appended to the stage's label
    guess: Callable[[Transcription], Guess]
    curvature_test: bool = False


def _guess_from(problem: DesignProblem):
    """The guess function of the problem's own start (made when first asked)."""
    return lambda tr: tr.guess_from(problem, first_start(problem))


def solve_optimal(
    problem: DesignProblem, verbose: bool = False, policy: SolvePolicy | None = None
) -> tuple[OcpResult, SolveLog]:
    """Solve, in stages when static parameters are free, and with scenarios first for the
    problem's own values alone.  Returns (result, log)."""
    policy = SolvePolicy.of(problem.solver) if policy is None else policy
    if problem.shared:
        return _solve_scenarios(problem, verbose, policy)
    log = SolveLog()
    free = problem.design.free
    staged, start = held_at_start(problem)  # stage 1 when parameters are free
    first = first_start(staged)
    starts = [Planned("guess", "", lambda tr: tr.guess_from(staged, first))]
    if problem.solver.initial_guess != "reverse":
        reverse = staged.with_solver(initial_guess="reverse")
        label = " from the reverse method's start"
        starts.append(Planned("reverse", label, _guess_from(reverse)))
    step = "gap only" if free else "gap"
    run = Run(staged, policy, log, verbose, step)
    res = solve_on_mesh(run, starts, not free, aim=not free)
    log.initial_guess = first.how[kind_of(staged.solver.transcription).designs]
    if free and res.status == "converged":
        prev = res
        again = [Planned("previous solution", "", lambda tr: tr.continue_from(prev, start))]
        run = run.but(problem=with_params(problem, start), step="gap and static parameters")
        res = solve_on_mesh(run, again, True, aim=True)
    return _with_totals(res, log)


def _with_totals(res: OcpResult, log: SolveLog) -> tuple[OcpResult, SolveLog]:
    """The result with the time and iterations of all its stages."""
    res.solve_time_s, res.iterations = log.solve_time_s, log.iterations
    return res, log


def solve_on_mesh(run: Run, starts, limits_backoff=False, aim=False) -> OcpResult:
    """Solve on the run's problem's mesh, first on a coarser one (mesh continuation),
    keeping the best candidate (see the module docstring, 2.-3.).  ``starts``: [Planned];
    ``aim``: the acceptance pass too (the design's last step)."""
    problem, policy, log, step = run.problem, run.policy, run.log, run.step
    s, tr, rc, trc = problem.solver, transcribe(problem), None, None
    coarse_n = max(10, round(policy.coarse_fraction * s.intervals))
    coarse = problem.with_solver(intervals=coarse_n)
    if tr.meshed and policy.continuation and coarse_n < s.intervals:
        if coarse_n > policy.direct_intervals:  # the coarse mesh by continuation too
            rc = solve_on_mesh(run.but(problem=coarse), starts[:1], limits_backoff)
        else:
            trc = transcribe(coarse)
            at = At(f"{step}, coarse mesh ({coarse_n} intervals)", step, "coarse", starts[0].start)
            rc = attempt(run, trc, starts[0].guess(trc), at)
    plan = _fine_plan(problem, tr, rc, starts)
    best, last = _full_mesh(run, tr, plan, starts[0], rc)
    refine, backoff = MeshRefinement(policy, run.verbose), LimitsBackoff(policy, run.verbose)
    tr, best = (tr, None) if best is None else refine.run(run, tr, best)
    if best is not None and policy.good_enough(best, rc):
        if aim:
            tr, best = AcceptanceAim(policy, run.verbose).run(run, tr, best)
        return backoff.run(run, tr, best)[1] if limits_backoff else best
    if best is not None and limits_backoff and best.verified_limits_ok is False:
        # a fine part above a path limit may hold it backed off and still fit better: the
        # co-design's 100-interval part verified at 3.51 % above the gap-rate limit,
        # against the coarse part's 3.59 %; backed off it holds them at 3.52 %
        before = log.backoff
        best = backoff.run(run, tr, best)[1]
        if policy.good_enough(best, rc):
            return best
        log.backoff = before
    log.mesh = None
    if rc is not None and rc.status == "converged":
        why = _why_fallback(s, policy, best, rc)
        log.fallback = f"{step}: the {coarse_n}-interval solution is the design ({why})"
        if limits_backoff and trc is not None:  # (a continued coarse mesh was backed off)
            return backoff.run(run, trc, rc, f"{step}, {coarse_n} intervals")[1]
        return rc
    return best or last


def _fine_plan(problem, tr: Transcription, rc: OcpResult | None, starts) -> list[Planned]:
    """The full mesh's plan: from the coarse solution (and again with the curvature test,
    for a transcription with ``curvature_retry``), then from each start."""
    plan = []
    if rc is not None and rc.status == "converged":
        label = " from the coarse solution"
        again = lambda tr: tr.refine_from(problem, rc)  # noqa: E731
        plan.append(Planned("coarse solution", label, again))
        if tr.curvature_retry:
            plan.append(Planned("coarse solution", f"{label}, {CURVATURE_TEST}", again, True))
    return plan + list(starts)


def _after(plan, last: OcpResult, best, rc, policy: SolvePolicy, own: Planned) -> list[Planned]:
    """The plan after a candidate: nothing more when the best is good enough and fits
    within ``explore_above``; a good-enough best that fits worse (a poor fit) has the
    other starts tried, but not ``own``, the start the coarse solution came from; the
    retry with the curvature test only after a failure."""
    if best is not None and policy.good_enough(best, rc):
        if policy.fit(best) <= policy.explore_above:
            return []
        plan = [p for p in plan if p is not own]
    if last.status == "converged":
        plan = [p for p in plan if not p.curvature_test]
    return plan


def _full_mesh(run: Run, tr, plan, own, rc) -> tuple:
    """The plan run on the full mesh: (the best converged candidate by policy.rank or
    None, the last candidate).  ``own``: the start the coarse solution came from."""
    policy, log, step = run.policy, run.log, run.step
    best, last, n = None, None, run.problem.solver.intervals
    while plan:
        item, plan = plan[0], plan[1:]
        exploring = best is not None and policy.good_enough(best, rc)  # a poor fit asks
        if exploring and log.explored is None:
            log.explored = (
                f"{step}: the best {n}-interval part verified at {policy.fit(best):.2%}, above "
                f"solver.explore_above ({policy.explore_above:.0%}), so also{item.label}"
            )
        at = At(f"{step}, {n} intervals{item.label}", step, "full", item.start, item.curvature_test)
        last = attempt(run, tr, item.guess(tr), at)
        if last.status == "converged" and (best is None or policy.rank(last) < policy.rank(best)):
            best = last
        plan = _after(plan, last, best, rc, policy, own)
    return best, last


def _why_fallback(s, policy: SolvePolicy, best, rc) -> str:
    if best is None:
        return f"on {s.intervals} intervals no start converged"
    worse = "breaks a limit" if best.verified_limits_ok is False else "verifies worse"
    fits = f"{policy.fit(best):.2%} at best, against {policy.fit(rc):.2%}"
    return f"every {s.intervals}-interval optimum {worse} ({fits})"


def _solve_scenarios(problem: DesignProblem, verbose: bool, policy) -> tuple[OcpResult, SolveLog]:
    """The part for the nominal values alone, then shared by every scenario from it by
    the shooting transcription.  The nominal part is the profile transcription's with the
    free parameters fixed (1.-4.); with free ones, they are then freed by shooting that
    one event (4.2 s of collocation stages on robust.yaml, against under a second).
    ``log.nominal_only`` keeps the nominal part (the comparison of the report)."""
    nominal = problem.nominal()
    fixed, start = held_at_start(nominal)
    res0, log = solve_optimal(fixed, verbose, policy)
    log.stages[:] = [_nominal(st) for st in log.stages]
    if start and res0.status == "converged":
        tr0 = transcribe(nominal, "shooting")
        res0 = tr0.solve(tr0.continue_from(res0, start), verbose)
        label = "nominal values only: with the static parameters, single shooting"
        record(log, stage_of(At(label, "nominal values only", "shooting", "nominal part"), res0))
    log.nominal_only = res0
    tr = transcribe(problem, "shooting")
    f = tr.formulation
    if res0.status != "converged" or (len(f.scenarios) == 1 and f.nominal_index() == 0):
        return _with_totals(res0, log)  # one scenario with the problem's own values
    n, how = len(f.scenarios), problem.design.robust
    label = f"one part for {n} scenarios ({how}), single shooting"
    progress.say(f"{label}: solving ...")
    res = tr.solve(tr.continue_from(res0, dict(res0.params)), verbose)
    record(log, stage_of(At(label, "scenarios", "shooting", "nominal part"), res, scenarios=n))
    if res.status != "converged" and tr.aimed:  # the criteria cannot hold as rows
        label += ", without the acceptance rows"
        progress.say(f"{label}: solving ...")
        tr = tr.unaimed()
        res = tr.solve(tr.continue_from(res0, dict(res0.params)), verbose)
        record(log, stage_of(At(label, "scenarios", "shooting", "nominal part"), res, scenarios=n))
        log.fallback = (
            "the part shared by the scenarios did not converge with each scenario's peak "
            "held in the acceptance band (less design.margin): designed without those rows"
        )
    return _with_totals(res, log)


def _nominal(st):
    """A stage of the nominal values' solve, so labelled."""
    head = "nominal values only: "
    return dataclasses.replace(st, label=head + st.label, step=head + st.step)
