"""``design.robust: yield``: a smooth estimate of the share of a scatter that meets.

The scatter is the nominal values and ``design.yield_samples`` samples of the problem's
``tolerances:`` block (:meth:`~shockopt.domain.problem.DesignProblem.scenario_list`).  For each
sample i and criterion k of ``tolerances.acceptance`` the surrogate holds (see
:data:`AIMED`), its margin m_ik = (bound - value) / bound is a smooth function of the
sample's event (one CVODES run, :mod:`shockopt.optimal.shooting`):

- the nrmse: the square root of the event's fit quadrature (nrmse^2);
- the peak and its time, from the force's local quadratic model at the target's peak
  time t_p: with F, F' and F'' there (the time derivatives along the model's own
  dynamics, F' = dF/dx f(x), F'' = dF'/dx f(x)), the peak is F - F'^2 / (2 F'') at
  t_p - F' / F'' (Newton's step from t_p to dF/dt = 0).  Exact for a peak within the
  quadratic's reach of t_p, which is where the margins are small.  F'' is taken as
  -sqrt(F''^2 + kappa^2), kappa = CURVATURE_FLOOR x P / D^2: negative and at least kappa
  in size, so that a run that is not concave at t_p still steps uphill, and smooth.

The share is the kernel estimate of P(every margin > 0) over the samples:

    Y = sum_i w_i prod_k sigma(m_ik / s_k) / sum_i w_i,

sigma the logistic function.  Its bandwidths s_k are Silverman's rule of thumb (0.9
min(std, IQR / 1.34) N^(-1/5)) on criterion k's margins over the samples at the start,
as the logistic kernel's scale (x sqrt 3 / pi), at least BANDWIDTH_FLOOR: the
surrogate smooths the empirical share by the scatter's own spread, not by a width tuned
on one problem.  The objective is 1 - Y plus YIELD_TIEBREAK x the mean fit over the
nrmse bound squared, so that a part every sample passes still improves its fit.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from shockopt.physics.model import stroke
from shockopt.physics.parameters import NP
from shockopt.simulation.simulate import NHP

#: the criteria the surrogate holds; the others of a file's acceptance are judged (by the
#: design's verdict and ``shockopt tolerance``) but not aimed at
AIMED = ("nrmse", "peak_error", "time_to_peak_error")
#: kappa / (P / D^2) (P, D the target's peak and duration; module docstring): 1e-2
#: lets the quadratic's step reach a few D / 10 on the breech curve's rounded peak
CURVATURE_FLOOR = 1e-2
#: the smallest bandwidth, as a fraction of a criterion's bound: the estimates are within
#: 1 % of the bounds of the simulated metrics (0.056 points of 6 % nrmse, the 99th
#: percentile of benchmarks/bench_yield_surrogate.py), a kernel narrower than that would
#: resolve the surrogate's error, not the scatter
BANDWIDTH_FLOOR = 0.02
#: the mean fit's weight beside 1 - Y (over the nrmse bound squared, so that it is about
#: 0.07 x YIELD_TIEBREAK for a nrmse at 0.26 of its bound: small against one sample in 25)
YIELD_TIEBREAK = 0.01
#: the objective is weighted so that the SQP's first step (BFGS from the identity: minus
#: the gradient) changes no coefficient of ln h by more than FIRST_STEP: unweighted, the
#: sigmoids' gradients sent the first steps to parts no sample passes, where every
#: sigmoid is flat (robust problems with 6 samples: the share fell from 0.89 to 0)
FIRST_STEP = 0.05
#: the SQP's tolerance on the weighted objective's gradient, over the weight: 1e-2 of the
#: share per unit of ln h (a 1 % change of one coefficient then moves it by < 1e-4)
YIELD_TOL_DU = 1e-2
#: |error| as sqrt(error^2 + (ABS_SMOOTHING x bound)^2)
ABS_SMOOTHING = 0.05


class YieldSurrogate:
    """The margins of one target's samples and their smooth share (module docstring)."""

    def __init__(self, model, spline, tracked: str, curve, bounds: dict):
        self.keys = [k for k in AIMED if bounds.get(k) is not None]
        self.bounds = np.array([bounds[k] for k in self.keys])
        x, c = ca.SX.sym("x", model.nx), ca.SX.sym("c", spline.n)
        p, hp, fit = ca.SX.sym("p", NP), ca.SX.sym("hp", NHP), ca.SX.sym("fit")
        h = spline.machined_gap(stroke(x), c, hp)
        out = model.function("smooth")(x, h, p)
        force = out[1] if tracked == "F_n" else out[2]
        F1 = ca.jtimes(force, x, out[0])
        F2 = ca.jtimes(F1, x, out[0])
        P, D = curve.peak, curve.duration
        F2 = -ca.sqrt(F2**2 + (CURVATURE_FLOOR * P / D**2) ** 2)
        values = {
            "nrmse": ca.sqrt(fit),
            "peak_error": (force - F1**2 / (2 * F2)) / P - 1.0,
            "time_to_peak_error": -F1 / F2,
        }
        e = [values[k] for k in self.keys]
        m = [
            (b - (v if k == "nrmse" else ca.sqrt(v**2 + (ABS_SMOOTHING * b) ** 2))) / b
            for k, v, b in zip(self.keys, e, self.bounds, strict=True)
        ]
        args = [x, c, p, hp, fit]
        self.estimates = ca.Function("yield_estimates", args, [ca.vertcat(*e)])
        self.margins = ca.Function("yield_margins", args, [ca.vertcat(*m)])
        self.scale = np.ones(len(self.keys))
        self.weight = 1.0  # of the objective (set_weight)

    def set_weight(self, gradient: np.ndarray) -> None:
        """The objective's weight from its unweighted gradient in the coefficients at the
        start (FIRST_STEP)."""
        largest = float(np.max(np.abs(gradient)))
        self.weight = FIRST_STEP / largest if largest > 0 else 1.0

    def set_bandwidths(self, margins: np.ndarray) -> None:
        """The kernel's scales from the margins (samples x criteria) at the start."""
        margins = np.atleast_2d(margins)
        n = margins.shape[0]
        std = margins.std(axis=0, ddof=1)
        iqr = np.subtract(*np.percentile(margins, [75, 25], axis=0)) / 1.34
        spread = np.where(iqr > 0, np.minimum(std, iqr), std)
        h = 0.9 * spread * n ** (-0.2) * np.sqrt(3.0) / np.pi
        self.scale = np.maximum(h, BANDWIDTH_FLOOR)

    def share(self, margins: list, weights) -> ca.MX | ca.DM:
        """The smooth share Y of the samples' margins (one vector each; CasADi symbols
        or numbers)."""
        total = 0.0
        for m, w in zip(margins, weights, strict=True):
            sig = 0.5 * (1.0 + ca.tanh(0.5 * ca.vertcat(m) / self.scale))
            term = sig[0]
            for j in range(1, sig.numel()):
                term = term * sig[j]
            total = total + w * term
        return total / float(np.sum(weights))
