"""A machined part h(s) simulated with a problem's values: the verification's run, the
Monte Carlo's samples and the operating chart's velocities all call this one
function (:func:`simulate_part`)."""

from __future__ import annotations

from shockopt.domain.problem import DesignProblem
from shockopt.physics.shaft import Profile
from shockopt.simulation.metrics import simulation_metrics
from shockopt.simulation.simulate import Gap, simulate


def simulate_part(
    problem: DesignProblem,
    prof: Profile,
    error=(0.0, 0.0, 0.0, 0.0),
    balance=True,
    limits=True,
    compiled=False,
):
    """The part h(s) simulated with the problem's values, the whole pulse until the
    muzzle is unloaded; ``sim.metrics`` its match with the target.  ``error``: a
    machining error of the part (:class:`~shockopt.simulation.simulate.Gap`);
    ``balance``, ``limits``: with the momentum and energy balance, with the limits
    checked on the continuous run (see ``simulate``); ``compiled``: one of many runs of
    this part (a Monte Carlo sample), its functions JIT-compiled."""
    gap = Gap.profile(*prof.as_table(), error=error)
    sim = simulate(problem, gap, balance=balance, limits=limits, compiled=compiled)
    sim.metrics = simulation_metrics(problem, sim)
    return sim
