"""One start of a transcription, as the strategy runs it: IPOPT in runs of at most
``policy.restart_iter`` iterations, going on warm while it progresses, the converged
part verified, one :class:`~shockopt.optimal.solve_log.Stage` logged; and the
:class:`Run` that the strategy, its passes and its attempts share."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from shockopt import progress
from shockopt.optimal.base import Guess, OcpResult, Transcription
from shockopt.optimal.candidates import verify
from shockopt.optimal.policy import SolvePolicy
from shockopt.optimal.solve_log import Phase, SolveLog, Stage, StartKind


@dataclass(frozen=True)
class Run:
    """What every solve of one design shares: the problem (of the stage at hand: its
    parameters held or freed, its mesh), the solve policy, the log its stages go to,
    whether IPOPT prints, and the step's name (the stages' label)."""

    problem: object
    policy: SolvePolicy
    log: SolveLog
    verbose: bool = False
    step: str = ""

    def but(self, **changes) -> Run:
        """The run with some of its parts changed (another problem, step or policy)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class At:
    """Where a solve stands in the strategy: its label, step, phase and start."""

    label: str
    step: str
    phase: Phase
    start: StartKind
    curvature_test: bool = False
    factors: dict = field(default_factory=dict)


def attempt(
    run: Run, tr: Transcription, guess: Guess | None, at: At, warm: dict | None = None
) -> OcpResult:
    """One start, one stage of ``run.log``.  ``at.curvature_test``: the guess is a
    converged solution of another mesh (``Transcription.solve(near_solution=True)``);
    ``warm``: a solution's ``warm`` to start from (the guess is then not read).  A
    converged result is verified (its part simulated with ``run.problem``'s values)."""
    policy, verbose = run.policy, run.verbose
    budget, near = policy.max_iter, at.curvature_test
    first = min(budget, policy.restart_iter)
    res = tr.solve(guess, verbose=verbose, max_iter=first, near_solution=near, warm=warm)
    _judge(res, policy)
    used, elapsed, restarts = res.iterations, res.solve_time_s, 0
    while res.progress == "progressing" and used < budget:
        more = min(budget - used, policy.restart_iter)
        # warm: the solve goes on from res.warm and reads no guess (the profile
        # transcription's would cost a simulation of every scenario)
        again = None if res.warm is not None else tr.continue_from(res)
        res = tr.solve(again, verbose=verbose, max_iter=more, near_solution=near, warm=res.warm)
        _judge(res, policy)
        used, elapsed, restarts = used + res.iterations, elapsed + res.solve_time_s, restarts + 1
    res.iterations, res.solve_time_s = used, elapsed
    res.mesh = tr.mesh
    if res.status == "converged":
        verify(run.problem, res)
    record(run.log, stage_of(at, res, restarts, len(tr.formulation.scenarios)))
    return res


def _judge(res: OcpResult, policy: SolvePolicy) -> None:
    """The policy's word on a solve that did not converge (progressing, stalled, failed)."""
    if res.status != "converged":
        res.progress = policy.progress(res.return_status, res.trend)


def stage_of(at: At, r: OcpResult, restarts: int = 0, scenarios: int = 1) -> Stage:
    return Stage(
        label=at.label,
        step=at.step,
        phase=at.phase,
        start=at.start,
        intervals=None if r.mesh is None else len(r.mesh) - 1,
        status=r.status,
        return_status=r.return_status,
        progress=r.progress,
        iterations=r.iterations,
        solve_time_s=r.solve_time_s,
        fit_nrmse=r.fit_nrmse,
        verified_nrmse=r.verified_nrmse,
        verified_limits_ok=r.verified_limits_ok,
        verified_criteria_met=r.verified_criteria_met,
        predicted_vs_verified=r.verified_pv,
        verified_end_force=r.verified_end,
        trend=r.trend,
        restarts=restarts,
        curvature_test=at.curvature_test,
        factors=dict(at.factors),
        scenarios=scenarios,
    )


def record(log: SolveLog, stage: Stage) -> None:
    """A stage into the log, and to the progress display."""
    log.stages.append(stage)
    progress.stage(stage.as_dict())
