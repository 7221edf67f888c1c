"""``shockopt design``: optimal control (default) or the paper's reverse method.

Optimal design, step by step:
1. attainability checks (:mod:`shockopt.attainability`); exit 3 if one fails;
2. initial guess: a forward simulation with the constant gap whose event lasts
   as long as the target (or ``solver.initial_gap``), or the reverse method's
   schedule (``solver.initial_guess: reverse``);
3. IPOPT on the collocation NLP (:mod:`shockopt.ocp`), first on a coarse mesh
   (``solver.coarse_fraction`` of the intervals), then on the full mesh from
   the coarse gap schedule re-simulated (a dynamically consistent start); with
   free static parameters, first with them fixed at the problem's values
   (clipped into their bounds), then free;
4. verification: h(t) -> h(s) through the optimized stroke s(t), then the full
   model is simulated with h(s) by CVODES (:mod:`shockopt.simulate`);
5. the reverse method on the same problem, verified the same way, as baseline.
A failed or unattainable design is written to ``<out>-failed`` with its
diagnosis, never over an earlier result, and the command exits with 3.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

from shockopt.config.schema import Problem
from shockopt.errors import Failure
from shockopt.optimal.attainability import check_target
from shockopt.optimal.base import OcpResult
from shockopt.optimal.strategy import solve_optimal
from shockopt.physics.model import stroke
from shockopt.physics.parameters import apply_free, free_key
from shockopt.physics.shaft import Profile, machined_profile
from shockopt.reverse import ReverseDesign, reverse_design
from shockopt.simulation.metrics import match_metrics, rms_difference, simulation_metrics
from shockopt.simulation.simulate import Gap, Simulation, SimulationError, simulate

EXIT_OK, EXIT_FAILED, EXIT_LIMITS = 0, 3, 4


@dataclass
class Verified:
    sim: Simulation
    profile: Profile
    metrics: dict


def model_changes(problem: Problem, params: dict) -> dict:
    """Model-field changes (SI) for the free parameters' values."""
    return apply_free(params, problem.model.shock_mass)


def verify(problem: Problem, res: OcpResult) -> Verified:
    """Simulate the full model with the machined core-shaft profile h(s) (not h(t))."""
    prof = machined_profile(stroke(res.x), res.h, problem.design.stroke_limit)
    return verify_profile(problem, model_changes(problem, res.params), prof)


def verify_reverse(problem: Problem, rd: ReverseDesign) -> Verified:
    changes = {"moving_mass": rd.moving_mass, "fixed_mass": rd.fixed_mass}
    prof = machined_profile(rd.stroke, rd.h, problem.design.stroke_limit)
    return verify_profile(problem, changes, prof)


def verify_profile(problem: Problem, changes: dict, prof: Profile) -> Verified:
    """Simulate ``problem`` with the model ``changes`` and the profile h(s), the whole
    pulse until the muzzle is unloaded; metrics against the problem's target."""
    sim = simulate(problem.with_model(**changes), Gap.profile(*prof.as_table()))
    return Verified(sim, prof, simulation_metrics(problem, sim))


def run_design(
    problem: Problem, method: str = "optimal", out=None, quiet=False, allow_violations=False
) -> int:
    from shockopt.output import writers

    out = Path(out) if out else default_out(problem, method)
    if method == "reverse":
        t0 = time.perf_counter()
        rd = reverse_design(problem)
        ver = _verify_or_fail(problem, lambda: verify_reverse(problem, rd), out)
        broken = ver.sim.summary["limit_violations"]
        target = writers.failed_dir(out) if broken and not allow_violations else out
        writers.write_reverse(target, problem, rd, ver, time.perf_counter() - t0)
        _print_metrics("reverse method", ver.metrics, target)
        for note in rd.notes:
            print(f"note: {note}")
        return limits_verdict(broken, allow_violations, "not accepted, written to <out>-failed")

    checks = check_target(problem)
    bad = [c for c in checks if not c.ok]
    if bad:
        msg = "; ".join(f"{c.name}: {c.detail}. To change: {c.fix}" for c in bad)
        failed = writers.write_failure(out, problem, "unattainable", {"checks": checks}, msg)
        print(f"unattainable: {problem.source}: {msg}\nwrote {failed}/", flush=True)
        return EXIT_FAILED
    if not quiet:
        print(
            f"{problem.name}: solving the collocation NLP "
            f"({problem.solver.intervals} intervals, degree {problem.solver.degree})...",
            flush=True,
        )
    res, info = solve_optimal(problem, verbose=False)
    if res.status != "converged":
        diag = _diagnosis(res)
        failed = writers.write_failure(
            out, problem, "failed", {"checks": checks, "ocp": res, "info": info}, diag
        )
        print(f"failed: {problem.source}: {diag}\nwrote {failed}/", flush=True)
        return EXIT_FAILED
    ver = _verify_or_fail(problem, lambda: verify(problem, res), out)
    rd = reverse_design(problem)
    try:
        rev = verify_reverse(problem, rd)
    except SimulationError:
        rev = None
    summary = design_summary(problem, res, info, ver, rd, rev, checks)
    broken = summary["limit_violations"]
    target = out
    if broken and not allow_violations:
        summary["status"] = "limit_violated"
        target = writers.failed_dir(out)
    writers.write_design(target, problem, summary, res, ver, rd, rev)
    print(
        f"{problem.name}: converged in {res.iterations} IPOPT iterations, "
        f"{res.solve_time_s:.2f} s; predicted nrmse {res.fit_nrmse * 100:.2f} %"
    )
    _print_metrics("verified (h(s) simulated)", ver.metrics, target)
    if rev is not None:
        print(f"reverse method, verified: nrmse {rev.metrics['nrmse'] * 100:.2f} %")
    return limits_verdict(broken, allow_violations, "not accepted, written to <out>-failed")


def limits_verdict(broken: list[str], allowed: bool, what: str = "not accepted") -> int:
    """Exit code for the verified run's limits: 4 when one is broken and not allowed."""
    for line in broken:
        print(f"limit broken{' (allowed)' if allowed else ''}: {line}", file=sys.stderr)
    if broken and not allowed:
        print(
            f"the run breaks a limit: {what}; exit 4 (accept with --allow-limit-violations)",
            file=sys.stderr,
        )
        return EXIT_LIMITS
    return EXIT_OK


def default_out(problem: Problem, method: str) -> Path:
    """User runs go to ``shockopt-runs/<problem>/<design|reverse>`` in the working
    folder; only ``benchmarks/regenerate_results.py`` writes the tracked ``results/``."""
    return Path("shockopt-runs") / problem.name / ("design" if method == "optimal" else "reverse")


def design_summary(problem, res, info, ver, rd, rev, checks) -> dict:
    """summary.json of a converged design (the writers only write it)."""
    limits = ver.sim.summary["limits"]
    return {
        "status": "converged",
        "problem": problem.name,
        "method": "optimal control (direct collocation, IPOPT)",
        "solve_time_s": res.solve_time_s,
        "iterations": res.iterations,
        "return_status": res.return_status,
        "damping_law": problem.model.damping_law,
        "objective": problem.design.objective,
        "mesh": {
            "scheme": problem.solver.scheme,
            "degree": problem.solver.degree,
            "intervals": problem.solver.intervals,
        },
        "initial_guess": info["initial_guess"],
        "stages": info["stages"],
        "free_parameters": {free_key(k): v for k, v in res.params.items()},
        "predicted": predicted_metrics(problem, res),
        "verified": ver.metrics,
        "predicted_vs_verified_nrmse": predicted_vs_verified(problem, res, ver),
        "verified_event": {
            k: ver.sim.summary[k]
            for k in (
                "ended_by",
                "end_time_s",
                "closing_speed_zero_s",
                "pad_separation_s",
                "final_muzzle_force_N",
            )
        },
        "limits": limits,
        "limit_violations": ver.sim.summary["limit_violations"],
        "profile_reached_stroke_m": ver.profile.reached_m,
        "reverse_method": None
        if rev is None
        else {
            "moving_mass_kg": rd.moving_mass,
            "verified": rev.metrics,
            "notes": rd.notes,
        },
        "attainability": [c.__dict__ for c in checks],
        "max_constraint_violation": res.violations[0][1] if res.violations else 0.0,
    }


def predicted_metrics(problem: Problem, res: OcpResult) -> dict:
    s = stroke(res.x)
    thr = problem.simulation.pulse_threshold
    return match_metrics(problem.curve, res.t, res.F_n, thr, s.max(), res.h.min())


def predicted_vs_verified(problem, res: OcpResult, ver: Verified) -> float:
    """RMS difference over the predicted span [0, T]: the collocation knows nothing after
    its end time (the verified tail after T is in the verified nrmse)."""
    return rms_difference(
        problem.curve, (res.t, res.F_n), (ver.sim.t, ver.sim.F_n), span=float(res.t[-1])
    )


def _verify_or_fail(problem, fn, out):
    try:
        return fn()
    except SimulationError as e:
        raise Failure(f"{problem.source}: the verification could not be simulated: {e}") from None


def _diagnosis(res: OcpResult) -> str:
    worst = ", ".join(f"{n} by {v:.3g}" for n, v in res.violations[:4]) or "none"
    return (
        f"IPOPT did not converge: {res.return_status} after {res.iterations} iterations "
        f"({res.solve_time_s:.2f} s); largest constraint violations (scaled): {worst}"
    )


def _print_metrics(label, m, out):
    print(
        f"{label}: nrmse {m['nrmse'] * 100:.2f} %, peak error {m['peak_error'] * 100:+.2f} %, "
        f"time to peak error {m['time_to_peak_error_s'] * 1e3:+.3f} ms, impulse error "
        f"{m['impulse_error'] * 100:+.2f} %, max stroke {m['max_stroke_m'] * 1e3:.2f} mm, "
        f"ended by {m['ended_by']}"
    )
    print(f"wrote {out}/")
