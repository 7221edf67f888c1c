"""Error-controlled mesh refinement of the time transcription (``solver.mesh_tolerance``).

The error of an interval is estimated as Dymos and GPOPS-II do, by re-integrating it:
CVODES (tight tolerances) from the interval's collocation start state, with the
part that would be machined (h(s) of the solution, interpolated as the verification
does) and the verification's unilateral pad.  So the estimate holds the collocation
error and the part's own (its table between the collocation points).  The interval's
error is the largest difference of the tracked force between the re-integration and
the collocation at its collocation points, as a fraction of the target's peak (the
unit of the nrmse); with ``damper``, of the damper force too.  That is for a part that
misses the end condition at T (the damper stopped, optimal.formulation.END_FORCE),
which the collocation can meet by the discretization error of its last interval
alone: the terminal-peak sawtooth's best part at 100 intervals stopped its damper from
40 % of the peak to 0.1 % within the last 25 us, a drop the muzzle force barely
showed (its re-integration kept 20 % of the peak at T).  Not always: on the
reference's 40 intervals the damper force's largest errors (2.4 % of the peak) are
just after impact, where the muzzle force's are 100 x smaller and the fit does not
need the mesh.

The verified run accumulates these local errors through the stroke (the part is a
function of it): on the double exponential at 40 intervals the largest local error
is 0.056 % and the predicted-vs-verified difference 0.45 %.  So the local errors say
where to refine and the predicted-vs-verified difference when to stop: each pass
splits the intervals within a factor (predicted-vs-verified / tolerance) of the
largest error, into as many equal parts as error ~ width^(degree + 1) needs (two to
MAX_SPLIT).  :func:`shockopt.optimal.strategy.refine` runs the passes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from shockopt.optimal.base import OcpResult
from shockopt.physics.model import MODEL_OUTPUTS, ShockModel
from shockopt.physics.parameters import NP
from shockopt.physics.shaft import Profile
from shockopt.simulation.simulate import gap_expression

#: an interval is split into at most this many
MAX_SPLIT = 4
#: CVODES tolerances of the re-integration, on the scaled states (x / the states' scales)
RTOL, ATOL = 1e-10, 1e-12


def _reintegration(sm: ShockModel, forces, part: Profile, tau, n: int) -> ca.Function:
    """n intervals at once: (scaled start states (nx, n), rows (duration [s], the model
    parameters) (1 + NP, n)) -> the ``forces`` (MODEL_OUTPUTS names) at the collocation
    points (len(forces), n * deg)."""
    model, nx, scales = sm.function("unilateral"), sm.nx, sm.scales
    z, sigma, q = ca.SX.sym("z", nx), ca.SX.sym("sigma"), ca.SX.sym("q", 1 + NP)
    h = gap_expression("profile", np.column_stack(part.as_table()), z * scales, None, None)
    out = model(z * scales, h, q[1:])
    dae = {"x": z, "p": q, "t": sigma, "ode": out[0] * q[0] / scales}  # sigma: 0-1
    opts = {"reltol": RTOL, "abstol": ATOL, "max_num_steps": 100000}
    one = ca.integrator("reintegrate", "cvodes", dae, 0.0, list(tau), opts)
    force = ca.Function(
        "force", [z, q], [ca.vertcat(*(out[MODEL_OUTPUTS.index(k)] for k in forces))]
    )
    Z0, Q = ca.MX.sym("Z0", nx, n), ca.MX.sym("Q", 1 + NP, n)
    zf = one.map(n)(x0=Z0, p=Q)["xf"]  # (nx, n * deg)
    deg = len(tau)
    Qr = ca.repmat(Q, deg, 1).reshape((1 + NP, n * deg))
    return ca.Function("reintegrate_all", [Z0, Q], [force.map(n * deg)(zf, Qr)])


def interval_errors(tr, res: OcpResult, part: Profile, damper: bool = False) -> np.ndarray:
    """Per interval of ``tr`` (a :class:`~shockopt.optimal.collocation.TimeCollocation`)
    and its solution ``res``: the largest difference of the tracked force (and with
    ``damper`` of the damper force) between the re-integration with ``part`` and the
    collocation, at the collocation points, / the target's peak."""
    f, N, deg = tr.formulation, tr.N, tr.deg
    T = float(res.t[-1])
    full = tr.grid_tau * T  # every interval's start and points, then T
    unique = np.concatenate([[True], np.diff(full) > 0])
    at = np.cumsum(unique) - 1  # the full grid's points in res
    starts = np.arange(N) * (deg + 1)
    points = (starts[:, None] + np.arange(1, deg + 1)[None, :]).ravel()
    Q = np.vstack([tr.dtau * T, np.tile(res.param_vector[:, None], N)])
    forces = (f.tracked, "F_DM") if damper else (f.tracked,)
    sm = f.problem.model.shock
    run = _reintegration(sm, forces, part, tr.tau[1:], N)
    F_int = np.asarray(run(res.x[at][starts].T / sm.scales[:, None], Q))  # (forces, N * deg)
    F_col = np.vstack([getattr(res, k)[at][points] for k in forces])
    return np.abs(F_int - F_col).max(axis=0).reshape(N, deg).max(axis=1) / f.F_ref


def refined_mesh(mesh: np.ndarray, errors: np.ndarray, tol: float, degree: int):
    """The mesh with every interval whose error is above ``tol`` split into equal parts
    (as many as error ~ width^(degree + 1) needs, 2 to MAX_SPLIT); None when none is."""
    need = np.ones(len(errors), dtype=int)
    above = errors > tol
    if not above.any():
        return None
    ratio = np.maximum(errors[above] / tol, 1.0)
    need[above] = np.clip(np.ceil(ratio ** (1.0 / (degree + 1))), 2, MAX_SPLIT).astype(int)
    parts = [
        np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(mesh[:-1], mesh[1:], need, strict=True)
    ]
    return np.append(np.concatenate(parts), 1.0)
