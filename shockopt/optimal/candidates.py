"""A stage's solution as the part that would be machined, and what that part does.

The solve strategy compares its stages (coarse and fine meshes, other starts) by the
verified fit of their parts -- an independent simulation of h(s) -- and not by the
collocation's own prediction, which on a coarse mesh is off by its discretization
error (issue 10: keep the best converged stage, detect a poor local optimum).
"""

from __future__ import annotations

import numpy as np

from shockopt.criteria import criteria_met
from shockopt.domain.problem import DesignProblem
from shockopt.optimal.base import OcpResult, Verification
from shockopt.physics.model import stroke
from shockopt.physics.parameters import apply_free
from shockopt.physics.shaft import Profile, machined_profile, recut
from shockopt.simulation.metrics import prediction_difference
from shockopt.simulation.part import simulate_part
from shockopt.simulation.simulate import SimulationError
from shockopt.simulation.srs import history_metrics


def end_force(problem: DesignProblem, res: OcpResult, sim) -> float | None:
    """The verified damper force at the solution's end time T / the target's peak, for a
    time-transcription solution (``res.profile`` None).  The profile transcription's
    horizon ends 0.2 x the target's duration after it, with the closing speed bounded
    but not the damper force (one part cannot stop nine events at one instant): its
    trapezoid's part keeps 5 % of the peak there, and that is no discretization error."""
    if res.profile is not None:
        return None
    return float(np.interp(res.t[-1], sim.t, sim.F_DM)) / problem.curve.peak


def part_of(problem: DesignProblem, res: OcpResult) -> Profile:
    """The part of a solution: the optimized spline itself (profile transcription, reached
    as deep as its deepest scenario) or h(t) mapped through s(t) and completed."""
    lim, old = problem.design.stroke_limit, problem.design.recut_table
    part = _designed_part(res, lim)
    return part if old is None else recut(part, old)  # the second cut: only removes


def _designed_part(res: OcpResult, lim: float) -> Profile:
    if res.profile is None:
        return machined_profile(stroke(res.x), res.h, lim)
    reached = min(max(float(stroke(sc["x"]).max()) for sc in res.scenarios), lim)
    s, h = res.profile
    # beyond every designed event the spline only follows the smoothing term (on
    # robust.yaml it fell to 0.25 mm, which a shot stroking further would meet): the
    # completion rule of the h(t) designs, the gap reached held to the stroke limit
    held = np.where(s > reached, np.interp(reached, s, h), h)
    return Profile(s, held, reached_m=reached)


def with_params(problem: DesignProblem, params: dict) -> DesignProblem:
    """The problem with the free parameters' values (SI) set in its model."""
    return problem.with_model(**apply_free(params, problem.model.shock_mass))


def verify(problem: DesignProblem, res: OcpResult) -> Profile | None:
    """Simulate the solution's part with the problem's values and the solution's free
    parameters, and set its frozen :class:`Verification`: the fit, whether every limit
    holds, the RMS difference of the predicted and the verified force over the predicted
    span, and the verified damper force at T (none when it cannot be simulated).
    Returns the part."""
    try:
        part = part_of(problem, res)
        sim = simulate_part(with_params(problem, res.params), part)
    except (SimulationError, ValueError):
        return None
    res.verification = Verification(
        nrmse=float(sim.metrics["nrmse"]),
        limits_ok=not sim.summary["limit_violations"],
        pv=prediction_difference(problem.curve, res.t, res.F_n, sim),
        end=end_force(problem, res, sim),
        limits=sim.summary["limits"],
        # the one verdict's criteria, the SRS band's included (the run's spectra)
        criteria_met=criteria_met(problem, {**sim.metrics, **history_metrics(problem, sim)}, True),
        peak_error=float(sim.metrics["peak_error"]),
    )
    return part
