"""How the peak of a run moves with the model values and the gap (``shockopt tolerance``).

The derivative of every output sample of the muzzle force with respect to the
parameter vector (the model's ``p`` and the gap parameters ``hp``) comes from CVODES'
forward sensitivities: the same chunked integration as :func:`simulate`, with as many
chunks as the nominal run took, as one CasADi graph that CasADi differentiates through
its integrator.  The peak error's derivative is dF/dq at the peak's sample / the
target's peak.

Only the peak's: towards the end of the event the dynamics switch (the pad separates,
the cannon sticks under its recoil resistance: ``if_else`` in the model) and the
force's derivatives there are not defined.  Measured on the reference part: central
differences of dF/dK (step 1e-3 of K) agree with the sensitivities to 6e-4 of the
largest up to 8 ms, differ by up to 10 % at 8-9.5 ms and by 45 % after (the end is
at 10 ms).  So the metrics that
integrate over the whole event (nrmse, impulse, duration) are differentiated by
secants of whole simulations instead (:func:`shockopt.jobs.tolerance.sensitivities`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from shockopt.domain.problem import DesignProblem
from shockopt.physics.parameters import NP
from shockopt.simulation.simulate import (
    CHUNK_SAMPLES,
    NHP,
    Gap,
    SimulationError,
    _integrator,
    _output_function,
    simulate,
)

#: the signals a graph may give: the model's output row (simulate._output_function), or
#: the stroke from the states
SIGNALS = {"muzzle_force_N": 1, "damper_force_N": 2, "pressure_Pa": 3, "stroke_m": None}


def signal_graph(
    problem: DesignProblem, gap: Gap, samples: int, signals=("muzzle_force_N",), balance=True
):
    """A CasADi Function q -> the ``signals`` (samples, len(signals)) on the output grid
    from t = 0, q = (p, hp): the event's chunks as one graph, whatever ends it (CVODES'
    forward sensitivities give its Jacobian).  ``balance``: with the balance's
    quadratures, so that the graph integrates on the steps of a verified run."""
    from shockopt.physics.model import stroke

    so, model = problem.simulation, problem.model.shock
    tab = gap.key()
    dt = so.output_step
    F = _integrator(model, gap.mode, CHUNK_SAMPLES, dt, so.rtol, so.atol, tab, balance)
    out = _output_function(model, gap.mode, tab, CHUNK_SAMPLES)
    out0 = _output_function(model, gap.mode, tab, 1)
    q = ca.MX.sym("q", NP + NHP)
    p, hp = q[:NP], q[NP:]

    def rows(x, y):
        out = [stroke(x) if SIGNALS[k] is None else y[SIGNALS[k], :] for k in signals]
        return ca.vertcat(*out)

    x = ca.vertcat(model.initial_state(p), 0)
    parts = [rows(x[:-1], out0(x[:-1], x[-1], p, hp))]
    for _ in range(-(-(samples - 1) // CHUNK_SAMPLES)):
        xf = F(x0=x, p=q)["xf"]
        parts.append(rows(xf[:-1, :], out(xf[:-1, :], xf[-1, :], p, hp)))
        x = xf[:, -1]
    return ca.Function("signals", [q], [ca.horzcat(*parts).T[:samples, :]])


def force_samples(problem: DesignProblem, gap: Gap, params=None):
    """(the nominal run, a CasADi Function q -> the muzzle force at the run's samples,
    the nominal q), q = (p, hp): the run's chunks as one graph, its end held."""
    # the same integration as the graph's (the balance, no limits' variations), so that
    # the graph reproduces the run sample by sample; its last sample is the grid's, one
    # step past the run's cut end
    sim = simulate(problem, gap, params, limits=False)
    if sim.summary["ended_by"] == "stroke_limit":
        raise SimulationError("the run bottoms out: its metrics have no derivative there")
    fn = signal_graph(problem, gap, len(sim.t))
    p0 = problem.model.param_vector() if params is None else np.asarray(params, float)
    return sim, fn, np.append(p0, gap.parameters())


def force_jacobian(problem: DesignProblem, gap: Gap, columns=None, params=None):
    """(run, F_n at its samples, dF_n/dq (samples, len(columns))), q = (p, hp); only
    the ``columns`` of q asked for (default all): CVODES carries one sensitivity each."""
    sim, fn, q0 = force_samples(problem, gap, params)
    cols = list(range(len(q0))) if columns is None else list(columns)
    z = ca.MX.sym("z", len(cols))
    E = np.zeros((len(q0), len(cols)))
    E[cols, range(len(cols))] = 1.0
    Fz = fn(q0 + ca.mtimes(ca.DM(E), z))
    Fv, J = ca.Function("dF_dz", [z], [Fz, ca.jacobian(Fz, z)])(np.zeros(len(cols)))
    return sim, np.asarray(Fv).ravel(), np.asarray(J)


def peak_slopes(problem: DesignProblem, gap: Gap, columns=None) -> np.ndarray:
    """d peak error / d q[columns] (see force_jacobian): dF/dq at the peak's sample."""
    sim, F, J = force_jacobian(problem, gap, columns)
    return J[int(np.argmax(F))] / problem.curve.peak
