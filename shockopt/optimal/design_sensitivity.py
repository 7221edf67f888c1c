"""How the optimal design moves with the machine's values (issue 44, "what would help"):
the sensitivity of the optimal fit and of the peak error to each value the design holds
fixed, from the solved NLP's parametric sensitivity, not from re-designs.

At IPOPT's solution w* of the collocation NLP, with its multipliers and its last
barrier parameter, the primal-dual change for a change d(theta) of a value held fixed
solves the barrier KKT system once factorized (Fiacco 1976; sIPOPT: Pirnay,
Lopez-Negrete and Biegler 2012):

    [ H + Sx    J'   ] [dw  ]     [ d/dtheta grad_w L ]
    [ J       -Dg    ] [dlam] = - [ d/dtheta g        ] d(theta)

H the Lagrangian's Hessian, J the rows' Jacobian, Sx = |lam_x| / (distance to the bound)
of each bounded variable, Dg = slack / |lam| of each inequality row (0 for the
equalities): a row far from its bounds drops out, an active one holds, a weakly active
one sits between as the barrier has it.  Then

    d fit  = grad_w fit . dw  + d/dtheta fit
    d peak = grad_w peak . dw + d/dtheta peak

The explicit terms matter: a stiffer pad at the same compression pushes harder.  On
the reference the implicit peak term is -0.75 points per % of pad stiffness, the
explicit +0.92, the sum +0.17 against +0.19 from re-designs at +-0.5 % and +0.18 at
+-5 % (tests/test_design_sensitivities.py does re-designs).  The optimal fit's change is the
envelope theorem's d/dtheta (f + lam' g) less the regularization's share, here from dw.

The d/dtheta terms are forward differences (relative step ``STEP``) of the NLP's
functions rebuilt with the value moved: every dependence on the value (the initial
state, the stroke limit, a submodel's derived values) is in them.  Only the
single-scenario time collocation has a solution to differentiate; other designs get
none (``None``).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from shockopt.optimal.collocation import TimeCollocation
from shockopt.optimal.formulation import Formulation
from shockopt.physics.parameters import BY_KEY, FREEABLE, apply_free

#: the machine's values a design is differentiated by, when its model reads them: the
#: values a design may free (a new simulator's choices), and the oil's consistency
VALUES = (*FREEABLE, "consistency")
#: the relative step of the forward differences in the value (the KKT's right side)
STEP = 1e-4
#: caps that keep the barrier's diagonal finite (an exactly active bound, an inactive
#: row of zero multiplier) and the small regularization of the saddle-point matrix
DIAGONAL_CAP, REGULARIZATION = 1e12, 1e-10


def values_of(problem) -> list[str]:
    """The values of ``VALUES`` the problem's model reads, that are not zero, and that
    the design does not choose itself (``design.free``: its sensitivity is zero)."""
    shock, free = problem.model.shock, problem.design.free
    return [
        k
        for k in VALUES
        if k not in free and BY_KEY[k].used_by(shock) and getattr(problem.model, k, None)
    ]


def moved(problem, key: str, factor: float):
    """The problem with one machine value times ``factor`` (the moving mass moved as
    ``design.free`` moves it: the shock mass kept)."""
    value = getattr(problem.model, key) * factor
    return problem.with_model(**apply_free({key: value}, problem.model.shock_mass))


class _Rebuilt:
    """The final NLP of a design rebuilt for ``problem`` (its mesh, its aim rows, its
    limits as the back-off left them): its Lagrangian's gradient, rows, fit and peak."""

    def __init__(self, problem, state: dict):
        solver = problem.with_solver(intervals=state["intervals"]).solver
        tr = TimeCollocation(Formulation.of(problem), solver, state["mesh"], state["aim"])
        tr.lbg, tr.ubg, tr.taper_factor = state["lbg"], state["ubg"], state["taper_factor"]
        self.tr, self.problem = tr, problem
        self.p = np.append(tr.Ft, tr.taper_factor)
        x, p = tr.nlp["x"], tr.nlp["p"]
        self.lam = ca.MX.sym("lam", tr.g.shape[0])
        self._L = tr.nlp["f"] + ca.dot(self.lam, tr.nlp["g"])  # the Lagrangian
        grad = [ca.gradient(self._L, x), tr.nlp["g"]]
        self._grad = ca.Function("grad_L", [x, p, self.lam], grad)

    def gradient_and_rows(self, w, lam):
        gl, g = self._grad(w, self.p, lam)
        return np.asarray(gl).ravel(), np.asarray(g).ravel()

    def kkt_matrix(self, w, lam, lam_x):
        """The barrier KKT matrix at (w, lam, lam_x) (the module's docstring)."""
        tr = self.tr
        x, p = tr.nlp["x"], tr.nlp["p"]
        H = ca.Function("H", [x, p, self.lam], [ca.hessian(self._L, x)[0]])
        J = ca.Function("J", [x, p], [ca.jacobian(tr.nlp["g"], x)])
        Hs, Js = H(w, self.p, lam).sparse(), J(w, self.p).sparse()
        g = self.gradient_and_rows(w, lam)[1]
        lbg, ubg = tr.lbg, tr.ubg
        slack = np.minimum(np.abs(g - lbg), np.abs(ubg - g))
        Dg = np.where(lbg == ubg, 0.0, slack / np.maximum(np.abs(lam), 1.0 / DIAGONAL_CAP))
        dist = np.minimum(np.abs(w - tr.lbx), np.abs(tr.ubx - w))
        Sx = np.where(np.isfinite(dist), np.abs(lam_x) / np.maximum(dist, 1.0 / DIAGONAL_CAP), 0.0)
        Sx, Dg = np.minimum(Sx, DIAGONAL_CAP), np.minimum(Dg, DIAGONAL_CAP)
        top = sp.csc_matrix(Hs) + sp.diags(Sx + REGULARIZATION)
        bottom = -sp.diags(Dg + REGULARIZATION)
        return sp.bmat([[top, sp.csr_matrix(Js).T], [sp.csr_matrix(Js), bottom]], format="csc")

    def fit(self, w) -> float:
        return self.tr.fit_of(w)

    def peak_error(self, w) -> float:
        """The tracked force's peak over the collocation points, against the target's."""
        F_n, F_DM, *_ = self.tr.signals(w)[-1]
        force = F_n if self.tr.formulation.tracked == "F_n" else F_DM
        return float(np.max(force)) / self.problem.curve.peak - 1.0


def _along(metric, w, dw, eps: float = 1e-6) -> float:
    """The directional derivative of ``metric`` at w along dw (central difference)."""
    return (metric(w + eps * dw) - metric(w - eps * dw)) / (2.0 * eps)


def design_sensitivities(problem, res) -> dict | None:
    """Per machine value (:func:`values_of`): its value (SI), the change of the optimal
    nrmse and of the peak error (fractions) per 1 % of the value, and per unit of its
    report unit.  None when the solve has no collocation solution to differentiate."""
    state = getattr(res, "nlp_state", None)
    if state is None or res.warm is None or res.status != "converged" or problem.shared:
        return None
    w, lam, lam_x = (np.asarray(res.warm[k], float) for k in ("x", "lam_g", "lam_x"))
    base = _Rebuilt(problem, state)
    gl0, g0 = base.gradient_and_rows(w, lam)
    lu = spl.splu(base.kkt_matrix(w, lam, lam_x))
    fit0, peak0 = base.fit(w), base.peak_error(w)
    nrmse0, n = np.sqrt(fit0), len(w)
    out = {}
    for key in values_of(problem):
        up = _Rebuilt(moved(problem, key, 1.0 + STEP), state)
        gl1, g1 = up.gradient_and_rows(w, lam)
        dw = lu.solve(-np.concatenate([gl1 - gl0, g1 - g0]) / STEP)[:n]
        # each metric's change: along dw (a central difference, free of the path's
        # curvature) and with the value at the same solution (the explicit term)
        d_fit = _along(base.fit, w, dw) + (up.fit(w) - fit0) / STEP
        d_peak = _along(base.peak_error, w, dw) + (up.peak_error(w) - peak0) / STEP
        d_nrmse = d_fit / (2.0 * nrmse0)
        spec, value = BY_KEY[key], float(getattr(problem.model, key))
        per_unit = 1.0 / (value * spec.factor)  # d(theta)/theta per report unit
        out[key] = {
            "value": value,
            "unit": spec.display,
            "nrmse_per_percent": d_nrmse / 100.0,
            "peak_error_per_percent": d_peak / 100.0,
            "nrmse_per_unit": d_nrmse * per_unit,
            "peak_error_per_unit": d_peak * per_unit,
        }
    return out


def what_helps(sensitivities: dict, verified: dict, acceptance: dict) -> dict:
    """The machine values ranked by how far 1 % of each, in the direction that helps,
    moves the criterion the verified part misses most against its bound: the peak error
    toward zero, or the nrmse down (with every criterion met: the nrmse, the fit's
    margin).  Each row: the value, ``change`` (higher | lower), the criterion's gain and
    the peak error's and the nrmse's changes, in points per 1 % and per unit of the
    value's report unit (``unit``), in that direction."""
    shares = {"nrmse": verified["nrmse"] / acceptance["nrmse"]} if "nrmse" in acceptance else {}
    if acceptance.get("peak_error"):
        shares["peak_error"] = abs(verified["peak_error"]) / acceptance["peak_error"]
    worst = max(shares, key=shares.get, default="nrmse")
    criterion = worst if shares.get(worst, 0.0) > 1.0 else "nrmse"
    rows = []
    for key, s in sensitivities.items():
        d_nrmse, d_peak = s["nrmse_per_percent"] * 100, s["peak_error_per_percent"] * 100
        if criterion == "peak_error":
            way = -np.sign(verified["peak_error"] * d_peak) or 1.0
            gain = way * d_peak * np.sign(-verified["peak_error"])
        else:
            way = -np.sign(d_nrmse) or 1.0
            gain = -way * d_nrmse
        rows.append(
            {
                "value": key,
                "label": BY_KEY[key].label,
                "change": "higher" if way > 0 else "lower",
                "gain_points_per_percent": float(gain),
                "peak_error_points_per_percent": float(way * d_peak),
                "nrmse_points_per_percent": float(way * d_nrmse),
                "peak_error_points_per_unit": float(way * s["peak_error_per_unit"] * 100),
                "nrmse_points_per_unit": float(way * s["nrmse_per_unit"] * 100),
                "unit": s["unit"],
            }
        )
    rows.sort(key=lambda r: -r["gain_points_per_percent"])
    return {"criterion": criterion.replace("_", " "), "rows": rows}


def help_line(row: dict) -> str:
    """'the impact velocity V0 1 % higher: peak error +0.68 points, nrmse -0.04 points'."""
    return (
        f"the {row['label']} 1 % {row['change']}: peak error "
        f"{row['peak_error_points_per_percent']:+.2f} points, nrmse "
        f"{row['nrmse_points_per_percent']:+.3f} points"
    )
