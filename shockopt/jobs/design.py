"""``design(problem) -> DesignResult``: optimal control (default) or the paper's reverse method.

Optimal design, step by step:

1. attainability checks (:mod:`shockopt.optimal.attainability`): a target out of
   reach gives status ``unattainable`` with the numbers, before any solve;
2. the collocation NLP solved by :func:`shockopt.optimal.strategy.solve_optimal`
   (initial guess, mesh continuation, staging); not converged: ``failed``, with
   IPOPT's status, the iterations and the largest violations by name;
3. verification (:meth:`DesignResult.verify`): h(t) -> the machined profile h(s)
   through the optimized stroke s(t), completed to the stroke limit, then the full
   model simulated with h(s) by CVODES over the whole pulse, and every limit
   checked on that run; a limit broken beyond ``design.limit_tolerance`` gives
   ``limit_violated`` unless allowed;
4. the reverse method on the same problem, verified the same way, as baseline.

Nothing here prints or writes files: :meth:`DesignResult.save` writes a result
folder (a result that is not a design goes to ``<folder>-failed``) and
:meth:`DesignResult.report` gives the Markdown report.

>>> result = shockopt.design(shockopt.load_problem("problems/reference.yaml"))
>>> result.status, result.verified.metrics["nrmse"], result.profile.stroke_m[-1]
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from pathlib import Path

from shockopt.config.schema import Problem
from shockopt.criteria import Verdict, judged_rows, verdict_of
from shockopt.domain.problem import NO_ERROR, DesignProblem, as_domain
from shockopt.errors import Failure
from shockopt.optimal.attainability import Check, check_target
from shockopt.optimal.base import OcpResult
from shockopt.optimal.candidates import part_of, with_params
from shockopt.optimal.policy import SolvePolicy
from shockopt.optimal.solve_log import SolveLog
from shockopt.optimal.strategy import solve_optimal
from shockopt.physics.parameters import free_key
from shockopt.physics.shaft import Profile, machined_profile
from shockopt.provenance import shown_path
from shockopt.reverse import ReverseDesign, reverse_design
from shockopt.simulation.part import simulate_part
from shockopt.simulation.simulate import SimulationError
from shockopt.simulation.trajectory import Trajectory


@dataclass
class Verified:
    """The machined profile simulated over the whole pulse, and its match with the target."""

    trajectory: Trajectory
    profile: Profile
    metrics: dict

    @property
    def limit_violations(self) -> list[str]:
        return self.trajectory.summary["limit_violations"]


@dataclass
class DesignResult:
    """One design: status, statistics, the predicted and the verified event, the part.

    ``status``: ``converged`` (a design), ``failed`` (the optimizer did not converge),
    ``unattainable`` (the target is out of reach), ``limit_violated`` (converged, but
    the verified run breaks a limit).  Only ``converged`` is a design to machine.
    """

    problem: DesignProblem
    method: str  # optimal | reverse
    status: str
    message: str = ""
    checks: list[Check] = field(default_factory=list)
    ocp: OcpResult | None = None
    log: SolveLog = field(default_factory=SolveLog)  # every stage of the solve, how it was chosen
    verified: Verified | None = None
    reverse: ReverseDesign | None = None
    baseline: Verified | None = None  # the reverse method's profile, verified
    scenarios: list = field(default_factory=list)  # the part verified per scenario
    nominal_only: list = field(default_factory=list)  # the nominal-only part, per scenario
    elapsed_s: float = 0.0
    document: dict | None = None  # what save() wrote of the report document (its PDF)
    compared: dict | None = None  # a user's part verified beside the design (compare_profile)
    folder: Path | None = None  # where save() wrote it

    def __repr__(self) -> str:
        head = f"DesignResult({self.problem.name!r}, {self.method}, {self.status}"
        if self.verified is None:
            return head + (f": {self.message[:80]}" if self.message else "") + ")"
        m = self.verified.metrics
        broken = len(self.verified.limit_violations)
        limits = "limits hold" if not broken else f"{broken} limit(s) broken"
        where = f", folder {self.folder}" if self.folder else ""
        return (
            f"{head}, verified nrmse {m['nrmse'] * 100:.2f} %, peak error "
            f"{m['peak_error'] * 100:+.2f} %, {limits}, "
            f"{'MEETS' if self.met else 'does not meet'} the acceptance criteria{where})"
        )

    @property
    def verdict(self) -> Verdict:
        """The one verdict (:mod:`shockopt.criteria`): the verified run against every
        acceptance criterion (the problem's ``tolerances.acceptance``, else the
        defaults; the target's corridor), every design limit and, for a part shared by
        scenarios, every scenario.  A yield design's samples are not scenarios the part
        must meet: their share is summary.json's ``yield`` (and ``shockopt tolerance``
        measures it on the whole scatter).  Not met without a verified run."""
        if self.verified is None:
            return Verdict(reason=f"no verified part ({self.status})")
        from shockopt.output.record import acceptance_of

        acc = acceptance_of(self.problem)
        samples = self.problem.design.robust == "yield"  # their share is the yield's
        scenarios = [] if samples else judged_rows(self.scenarios)
        limits = self.verified.trajectory.summary["limits"]
        from shockopt.simulation.srs import history_metrics

        metrics = {
            **self.verified.metrics,
            **history_metrics(self.problem, self.verified.trajectory),
        }
        return verdict_of(acc, metrics, limits, scenarios, acc["corridor"])

    @property
    def criteria(self) -> list[dict]:
        """The report's first page as rows: every acceptance criterion and design limit
        (what, required, value, margin, ok) on the verified run ([] without one)."""
        from shockopt.output.document import verdict

        return verdict(self.summary())[1] if self.verified is not None else []

    @property
    def met(self) -> bool:
        """A design whose verified run meets every criterion and limit (:attr:`verdict`)."""
        return self.ok and self.verdict.met

    def compare_profile(self, path, part) -> None:
        """Verify a user's part (a Profile read from ``path``) with the same values as the
        design's verified run (its free parameters included), for the report."""
        from shockopt.optimal.candidates import with_params
        from shockopt.provenance import sha256
        from shockopt.simulation.part import simulate_part
        from shockopt.simulation.simulate import SimulationError

        params = self.ocp.params if self.ocp is not None else {}
        try:
            sim = simulate_part(with_params(self.problem, params), part)
        except SimulationError as e:
            self.compared = {"file": str(path), "error": str(e)}
            return
        self.compared = {
            "file": shown_path(path),
            "sha256": sha256(Path(path)),
            "label": f"{path}, verified",
            "verified": sim.metrics,
            "limit_violations": sim.summary["limit_violations"],
            "trajectory": sim,
        }

    @property
    def ok(self) -> bool:
        return self.status == "converged"

    @functools.cached_property
    def sensitivities(self) -> dict | None:
        """How the optimal nrmse and peak error move per 1 % of each machine value the
        design holds fixed (:func:`shockopt.optimal.design_sensitivity.design_sensitivities`,
        from the solved NLP, not from re-designs); None for a design without one
        collocation solution (the reverse method, scenarios, a failed solve)."""
        if self.method != "optimal" or self.ocp is None or self.verified is None:
            return None
        from shockopt.optimal.design_sensitivity import design_sensitivities

        return design_sensitivities(self.problem, self.ocp)

    @property
    def profile(self) -> Profile | None:
        return None if self.verified is None else self.verified.profile

    @property
    def params(self) -> dict:
        """The free parameters' values (SI), or the reverse method's mass split."""
        if self.method == "reverse" and self.reverse is not None:
            return {"moving_mass": self.reverse.moving_mass}
        return {} if self.ocp is None else dict(self.ocp.params)

    @property
    def predicted(self) -> Trajectory | None:
        """The collocation solution as a trajectory (what the optimizer predicts)."""
        r = self.ocp
        if r is None:
            return None
        states = self.problem.model.shock.states
        return Trajectory(
            r.t, r.x, r.h, r.F_n, r.F_DM, r.dp, r.F_res, kind="predicted", states=states
        )

    def verify(self) -> Verified:
        """Simulate the machined profile h(s) (not h(t)) with the full model."""
        if self.method == "reverse":
            self.verified = verify_reverse(self.problem, self.reverse)
        else:
            self.verified = verify(self.problem, self.ocp)
            if self.problem.shared:
                shots = [sc.get("params", self.params) for sc in self.ocp.scenarios]
                self.scenarios = verify_scenarios(self.problem, self.profile, shots)
                first = self.log.nominal_only
                if first is not None and first.profile is not None:
                    prof = part_of(self.problem, first)
                    self.nominal_only = verify_scenarios(self.problem, prof, first.params)
        return self.verified

    def summary(self) -> dict:
        """summary.json: everything the writers and the report show (SI)."""
        from shockopt.output.summaries import design_summary

        return design_summary(self)

    def save(self, folder, pdf: bool = True) -> Path:
        """Write the result folder (or ``<folder>-failed``); returns where it went.
        ``pdf=False``: report.html without report.pdf."""
        from shockopt.output.writers import save_design

        self.folder = save_design(self, Path(folder), pdf)
        return self.folder

    def report(self) -> str:
        """The Markdown report (what ``report.md`` holds)."""
        from shockopt.output.report import report_for

        return report_for(self)


def design(
    problem: Problem | DesignProblem,
    method: str = "optimal",
    allow_violations: bool = False,
    baseline=True,
    policy: SolvePolicy | None = None,
) -> DesignResult:
    """Design the core shaft for ``problem`` and verify it by simulation.

    Parameters
    ----------
    problem : Problem or DesignProblem
        From :func:`shockopt.load_problem` or :func:`shockopt.reference_problem` (the
        result's ``problem`` is its :class:`~shockopt.domain.problem.DesignProblem`).
    method : {'optimal', 'reverse'}
        Optimal control (direct collocation, IPOPT) or the paper's reverse method.
    allow_violations : bool
        Accept a verified run that breaks a design limit (flagged in the summary).
    baseline : bool
        Also verify the reverse method's profile, for comparison (optimal only).
    policy : SolvePolicy, optional
        The solve strategy's knobs (default: ``SolvePolicy.of(problem.solver)``).

    Returns
    -------
    DesignResult
        ``status`` says whether it is a design; ``verified.metrics``, ``profile``.

    Examples
    --------
    >>> result = shockopt.design(shockopt.reference_problem())
    >>> result.status, round(result.verified.metrics["nrmse"], 4)
    ('converged', 0.0469)
    """
    t0 = time.perf_counter()
    problem = as_domain(problem)
    if method == "reverse":
        result = DesignResult(problem, "reverse", "converged", reverse=reverse_design(problem))
    elif method == "optimal":
        result = _optimal(problem, baseline, policy)
    else:
        raise ValueError(f"method must be 'optimal' or 'reverse', got {method!r}")
    if result.status == "converged":
        _verify_or_fail(result)
        if result.verified.limit_violations and not allow_violations:
            result.status = "limit_violated"
            result.message = "the verified run breaks a limit: " + "; ".join(
                result.verified.limit_violations
            )
    result.elapsed_s = time.perf_counter() - t0
    return result


def _optimal(problem: DesignProblem, baseline: bool, policy=None) -> DesignResult:
    checks = check_target(problem)
    bad = [c for c in checks if not c.ok]
    if bad:
        msg = "; ".join(f"{c.name}: {c.detail}. To change: {c.fix}" for c in bad)
        return DesignResult(problem, "optimal", "unattainable", msg, checks)
    res, log = solve_optimal(problem, policy=policy)
    if res.status != "converged":
        return DesignResult(problem, "optimal", "failed", diagnosis(res, log), checks, res, log)
    result = DesignResult(problem, "optimal", "converged", "", checks, res, log)
    if baseline:
        result.reverse = reverse_design(problem)
        try:
            result.baseline = verify_reverse(problem, result.reverse)
        except SimulationError:
            result.baseline = None
    return result


def _verify_or_fail(result: DesignResult) -> None:
    try:
        result.verify()
    except SimulationError as e:
        raise Failure(
            f"{result.problem.source}: the verification could not be simulated: {e}"
        ) from None


def verify(problem: DesignProblem, res: OcpResult) -> Verified:
    """Simulate the full model with the machined core-shaft profile h(s) (not h(t))."""
    return verify_profile(with_params(problem, res.params), part_of(problem, res))


def verify_scenarios(problem: DesignProblem, prof: Profile, params) -> list[dict]:
    """The part simulated with every scenario's values and free parameters (one dict
    for all, or one per scenario: ``design.per_shot``): name, weight, verified metrics."""
    out, cases = [], problem.scenario_list()
    shots = [params] * len(cases) if isinstance(params, dict) else params
    for (name, weight, pr, error), shot in zip(cases, shots, strict=True):
        v = verify_profile(with_params(pr, shot), prof, error)
        out.append(
            {
                "name": name,
                "weight": weight,
                "metrics": v.metrics,
                "params": shot,
                "limit_violations": v.limit_violations,
                "verified": v,
            }
        )
    return out


def verify_reverse(problem: DesignProblem, rd: ReverseDesign) -> Verified:
    prof = machined_profile(rd.stroke, rd.h, problem.design.stroke_limit)
    return verify_profile(with_params(problem, {"moving_mass": rd.moving_mass}), prof)


def verify_profile(problem: DesignProblem, prof: Profile, error=NO_ERROR) -> Verified:
    """Simulate the profile h(s) with the problem's values (and the machining ``error``
    of a yield design's sample), the whole pulse until the muzzle is unloaded; metrics
    against its target."""
    sim = simulate_part(problem, prof, error)
    return Verified(sim, prof, sim.metrics)


def diagnosis(res: OcpResult, log: SolveLog | None = None) -> str:
    """Why a solve is not a result: the solver, its status and iterations, whether it
    stalled (with the objective and infeasibility over its last iterations), the
    largest violations, and every other stage of ``log`` that was tried."""
    worst = ", ".join(f"{n} by {v:.3g}" for n, v in res.violations[:4]) or "none"
    dual = ""
    if res.dual_infeasibility is not None:
        dual = f"; optimality (dual infeasibility) {res.dual_infeasibility:.3g}"
    text = (
        f"{res.solver} did not converge: {res.return_status} after {res.iterations} iterations "
        f"({res.solve_time_s:.2f} s){_trend_text(res.progress, res.trend)}; largest "
        f"constraint violations (scaled): {worst}{dual}"
    )
    stages = [] if log is None else log.stages
    if len(stages) > 1:
        tried = "; ".join(_tried(st) for st in stages)
        text += f". Stages tried: {tried}"
    return text


def _tried(st) -> str:
    fit = f" (verified {st.verified_nrmse:.2%})" if st.verified_nrmse else ""
    how = f", {st.progress}" if not st.converged and st.progress else ""
    return f"{st.label}: {st.status}{fit}{how}"


def _trend_text(progress: str, trend: dict) -> str:
    if progress not in ("stalled", "progressing") or not trend:
        return ""
    (i0, i1), (o0, o1), (p0, p1) = (v[-2:] for v in trend.values())
    return (
        f", {progress}: from iteration {i0} to {i1} the objective went {o0:.4g} -> "
        f"{o1:.4g} and the infeasibility {p0:.3g} -> {p1:.3g}"
    )


__all__ = ["DesignResult", "Verified", "design", "free_key"]
