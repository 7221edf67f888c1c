"""The passes that improve a converged candidate on its own transcription: the
error-controlled mesh refinement, the acceptance aim and the limits back-off, behind
one interface.

A pass ``applies(tr, res)`` when the transcription has the capability it needs
(``refinable``, ``aimable``, ``tightenable``) and the candidate asks for it;
``run(run, tr, res)`` (a :class:`~shockopt.optimal.attempts.Run`: the problem, the
log, the step's name) returns the (transcription, candidate) it ends with
and logs how it ended (``log.mesh``, ``log.aim``, ``log.backoff``).  Each pass's
solve is a stage of the log.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from shockopt.optimal.attempts import At, Run, attempt
from shockopt.optimal.backoff import describe, tightened
from shockopt.optimal.base import OcpResult, Transcription
from shockopt.optimal.candidates import part_of
from shockopt.optimal.mesh import interval_errors, refined_mesh
from shockopt.optimal.policy import SolvePolicy
from shockopt.optimal.solve_log import AimLog, BackoffLog, MeshLog


@dataclass(frozen=True)
class _Pass:
    """A pass with its own policy (and whether IPOPT prints), for the run it is given."""

    policy: SolvePolicy
    verbose: bool = False

    def _run(self, run: Run) -> Run:
        return run.but(policy=self.policy, verbose=self.verbose)


@dataclass(frozen=True)
class MeshRefinement(_Pass):
    """Error-controlled mesh refinement (:mod:`shockopt.optimal.mesh`) of a converged
    solution, pass by pass, until its part's predicted-vs-verified difference is within
    ``policy.mesh_tolerance`` and the part meets the end condition.  A pass's solution is
    kept only when the policy does not find it worse (:meth:`SolvePolicy.worse_reason`)
    and it predicts better, or comes nearer the end condition the previous one missed;
    else the refinement stops there."""

    def applies(self, tr: Transcription, res: OcpResult) -> bool:
        return tr.refinable and res.status == "converged"

    def run(self, run: Run, tr, res: OcpResult):
        p, problem, log, name = self.policy, run.problem, run.log, run.step
        if not self.applies(tr, res):
            return tr, res
        initial, ended = tr.N, "no refinement"
        for k in range(1, p.refine_passes + 1):
            pv = res.verified_pv
            if pv is None or (pv <= p.mesh_tolerance and p.meets_end(res)):
                ended = "within the tolerance" if pv is not None else "not verified"
                break
            part = part_of(problem, res)
            errors = interval_errors(tr, res, part, damper=not p.meets_end(res))
            local = errors.max() * min(p.refine_fraction, p.mesh_tolerance / pv)
            new = refined_mesh(tr.mesh, errors, local, tr.deg)
            if len(new) - 1 > p.max_intervals:
                ended = f"{len(new) - 1} intervals would exceed solver.max_intervals"
                break
            trk = tr.on_mesh(new)
            at = At(
                f"{name}, refined mesh {k} ({trk.N} intervals)",
                name,
                "refined",
                "previous solution",
            )
            rk = attempt(self._run(run), trk, trk.refine_from(problem, res), at)
            why = self.rejected(rk, res)
            if why:
                ended = f"refinement {k} {why}; the previous mesh's design is kept"
                break
            tr, res = trk, rk
        else:
            ended = "solver.refine_passes reached" if p.refine_passes else ended
        log.mesh = MeshLog(
            tolerance=p.mesh_tolerance,
            initial_intervals=initial,
            ended=ended,
            final_intervals=tr.N,
            predicted_vs_verified=res.verified_pv,
            end_force=res.verified_end,
            end_tolerance=p.end_tolerance(),
        )
        return tr, res

    def rejected(self, new: OcpResult, old: OcpResult) -> str | None:
        """Why a refined solution does not replace the previous one; None when it does."""
        if new.status != "converged" or new.verified_pv is None:
            return "did not converge" if new.status != "converged" else "could not be verified"
        why = self.policy.worse_reason(new, old)
        if why or self.policy.nearer_end(new, old):
            return why
        return "did not predict better" if new.verified_pv >= old.verified_pv else None


@dataclass(frozen=True)
class AcceptanceAim(_Pass):
    """A one-scenario design whose verified part has its peak outside the acceptance band
    less ``design.margin`` (the fit's optimum need not meet the verdict: machine.yaml's
    was 18.6 % low against +-10 %) is solved again on the same mesh with that band as
    rows (``Transcription.aiming``), from its own solution.  The aimed part replaces it
    only when the policy ranks it better (:meth:`SolvePolicy.rank`: the limits, then the
    criteria): a part that still misses a criterion keeps the better fit.  One solve of
    at most ``policy.restart_iter`` iterations, not a plan: when the band cannot hold,
    the fit's part stays, the log saying why."""

    def aim_of(self, tr: Transcription, res: OcpResult) -> dict:
        """The aimed bounds, and where the peak's lower bound sits (``at_s``): at the
        part's own peak time, moved into the target's peak time +- the aimed
        time-to-peak bound when the acceptance has one (anywhere without: the peak's
        criterion has no time), and the end time that time is of (``end_s``)."""
        bounds = tr.formulation.aimed_bounds()
        forces = res.F_n if tr.formulation.tracked == "F_n" else res.F_DM
        t_peak = tr.formulation.problem.curve.time_to_peak
        window = bounds.get("time_to_peak_error", np.inf)
        at = float(np.clip(res.t[int(np.argmax(forces))], t_peak - window, t_peak + window))
        return {**bounds, "at_s": at, "end_s": float(res.t[-1])}

    def applies(self, tr: Transcription, res: OcpResult) -> bool:
        """A converged part whose peak is outside the aimed band, and whose fit meets the
        nrmse bound: the aimed NLP is the same objective under more rows, so its fit is
        no better, and a part that misses the nrmse already would miss it again (the half
        sine at 32 %: the aim was a wasted solve)."""
        peak, nrmse = res.verified_peak_error, res.verified_nrmse
        bound = tr.formulation.acceptance_bounds().get("nrmse", np.inf)
        return (
            tr.aimable
            and tr.aimed is None
            and res.status == "converged"
            and peak is not None
            and abs(peak) > tr.formulation.aimed_bounds()["peak_error"]
            and nrmse is not None
            and nrmse <= bound
        )

    def unreachable(self, tr: Transcription, res: OcpResult) -> str | None:
        """Why the aimed band cannot hold, before a solve: a peak below the band that the
        machine's own bound (:func:`~shockopt.optimal.peak_bound.highest_peak_error`, the
        gap at its minimum, every free value at its most favourable bound) keeps below it
        too.  machine.yaml: bound -16.1 % against -9 %; its aim ran 100 iterations, 4.2 s
        of the design's 5.5 s of solve, and failed.  None: the band may hold."""
        from shockopt.optimal.peak_bound import highest_peak_error

        band = tr.formulation.aimed_bounds()["peak_error"]
        if res.verified_peak_error >= -band:
            return None
        best = highest_peak_error(tr.formulation.problem)
        if best is None or best >= -band:
            return None
        return (
            f"the machine as modelled peaks at most {best * 100:+.1f} % with the "
            "gap at its minimum (shockopt check's peak: line)"
        )

    def run(self, run: Run, tr, res: OcpResult):
        log, name = run.log, run.step
        if not self.applies(tr, res):
            return tr, res
        bounds, before = self.aim_of(tr, res), res.verified_peak_error
        why = self.unreachable(tr, res)
        if why is not None:
            log.aim = AimLog(bounds["peak_error"], before, None, False, why, solved=False)
            return tr, res
        tra, band = tr.aiming(bounds), bounds["peak_error"] * 100
        at = At(
            f"{name}, the peak held within +-{band:.3g} % ({tra.N} intervals)",
            name,
            "aimed",
            "previous solution",
        )
        # one restart's iterations (policy.restart_iter), not a start's budget: from the
        # fit's optimum a band that holds took 22-26 (the reference at 5 %, the noisy
        # CSV); one that does not ran the whole 500 while "progressing" (the calibrated
        # machine's design in tests/test_calibrate.py: 36 s instead of 5)
        budget = dataclasses.replace(self.policy, max_iter=self.policy.restart_iter)
        ra = attempt(self._run(run).but(policy=budget), tra, tra.continue_from(res), at)
        kept = ra.status == "converged" and self.policy.rank(ra) < self.policy.rank(res)
        if ra.status != "converged":
            why = f"did not converge ({ra.return_status})"
        elif kept:
            why = "meets more of the verdict"
        else:
            why = self.policy.worse_reason(ra, res) or "the fit's part ranks first"
        log.aim = AimLog(
            band=bounds["peak_error"],
            peak_before=before,
            peak_after=ra.verified_peak_error,
            kept=kept,
            ended=why,
        )
        return (tra, ra) if kept else (tr, res)


@dataclass(frozen=True)
class LimitsBackoff(_Pass):
    """Where the verified part of a converged solution breaks a path limit that the
    collocation holds at its points (the excursion between them), solve again on the
    same mesh with that limit tightened by the excursion (:mod:`shockopt.optimal.backoff`),
    warm, pass by pass (``policy.backoff_passes``).  Each pass starts from the previous
    one, also when that one was no better (its part broke the limits by more): the
    trapezoid's part on its refined 104-interval mesh was 0.10 % above the pressure
    limit; backed off, it held the pressure but went 0.35 % above the gap rate, which the
    next pass backs off too.  The result is the pass whose part holds the limits or
    breaks them by least (:meth:`SolvePolicy.holds_better`).  A pass that does not
    converge is tried once more with the next of ``policy.backoff_margins``."""

    def applies(self, tr: Transcription, res: OcpResult) -> bool:
        return (
            tr.tightenable
            and res.status == "converged"
            and res.warm is not None
            and res.verified_limits_ok is False
        )

    def run(self, run: Run, tr, res: OcpResult, name: str = ""):
        p, log, name = self.policy, run.log, name or run.step
        if not self.applies(tr, res):
            return tr, res
        best, kept, factors, previous = res, {}, {}, None
        ended = (
            "solver.backoff_passes used up" if p.backoff_passes else "solver.backoff_passes is 0"
        )
        for k in range(1, p.backoff_passes + 1):
            tries = [tightened(res, factors, margin, previous) for margin in p.backoff_margins]
            if tries[0] is None:
                ended = "a limit that no back-off moves is broken"
                break
            for new in tries:
                rk = self._solve(run, tr, res, new, f"{name}, limits backed off {k}")
                if rk.status == "converged" and p.holds_better(rk, res):
                    break  # else the wider margin
            if rk.status != "converged":
                ended = f"pass {k} did not converge"
                break
            previous = (factors, res.verified_limits)
            res, factors = rk, new
            if p.holds_better(res, best):
                best, kept = res, factors
            if best.verified_limits_ok:
                ended = "the part holds the path limits"
                break
        tr.tighten(kept)
        log.backoff = BackoffLog(factors=kept, ended=ended)
        return tr, best

    def _solve(self, run: Run, tr, res, factors, label) -> OcpResult:
        """One back-off solve with the path limits x ``factors``, warm from ``res``, going
        on while it progresses.  Most take tens of iterations (at 100 intervals the half
        sine's 19, the trapezoid's 10); the terminal-peak sawtooth's at 100 intervals
        (pressure x0.973, gap rate x0.979) 110, with one warm restart (352 in one run):
        cut at 100 while progressing, it left the part above both limits."""
        tr.tighten(factors)
        what = f"{label} ({describe(factors)})"
        at = At(what, run.step, "backoff", "previous solution", factors=factors)
        return attempt(self._run(run), tr, None, at, warm=res.warm)
