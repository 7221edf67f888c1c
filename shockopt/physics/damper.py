"""The throttle: its geometry, the damping laws C(h) and the pressure drop of the gap flow.

The paper's damper (eq. 46) is F_DM = C(h) V^n: laminar, viscous, inertia-free.  This
module writes, once, the pressure drop across the gap for a flow q (the volume flow over
the piston area A_p, so q = V when the oil is incompressible):

    dp(q, h) = C(h) q^n / A_p + zeta rho0 / 2 (A_p q / a(h))^2,   a(h) = 2 pi R_m h,

the viscous law of either damping law plus the kinetic (jet) loss of the oil leaving the
gap at u = A_p q / a(h) (``model.kinetic_loss`` zeta, 0 = the paper); and its inverse
q(dp, h), which the compressible oil column needs (:mod:`shockopt.physics.column`).
Also the quantities that say how far the paper's assumptions hold (gap speed, Reynolds
number, kinetic over viscous pressure: :mod:`shockopt.physics.adequacy`).
Equations and figures: docs/model.md, "Beyond the paper".
"""

from __future__ import annotations

import functools
import operator
from dataclasses import dataclass

import casadi as ca

from shockopt.physics.submodel import Submodel


def annulus_area(p: dict):
    """A = R_c^2 - r_rod^2 [m^2]; the piston area is pi A (eq. 42)."""
    return p["R_c"] ** 2 - p["r_rod"] ** 2


def piston_area(p: dict):
    """The annular piston area A_p = pi (R_c^2 - r_rod^2) [m^2]."""
    return ca.pi * annulus_area(p)


def shaft_radius(h, R_p):
    """Core-shaft radius [m] where the gap is h: the fixed orifice bore R_p less h.

    The one geometry of the throttle (model.md, decided 2026-12-13): the bore of
    radius R_p (``gap_radius``) is fixed, the shaft passing through it has radius
    R_p - h(s), the annulus is r in [R_p - h, R_p].
    """
    return R_p - h


def shaft_diameter(h, R_p):
    """Machined core-shaft diameter [m]: 2 (R_p - h)."""
    return 2 * shaft_radius(h, R_p)


def mean_gap_radius(h, R_p):
    """Mean radius of the annulus, R_m = R_p - h/2 [m]."""
    return R_p - h / 2


def flow_area(h, p: dict):
    """The gap's flow area a(h) = 2 pi R_m h [m^2]."""
    return 2 * ca.pi * mean_gap_radius(h, p["R_p"]) * h


def _paper_law(h, p: dict):
    """C(h) of eq. (45), as published (leading factor 2 pi, see model.md)."""
    K, n, L, R_p = p["K"], p["n"], p["L"], p["R_p"]
    A = annulus_area(p)
    b = h / 2
    den = (
        2
        * n
        * (
            (2 * n + 2) / (2 * n + 1) * R_p * b ** (1 / n + 2)
            + b ** (1 / n + 3) * (11 * n**2 + 12 * n + 3) / ((2 * n + 1) * (3 * n + 1))
        )
    )
    return 2 * ca.pi * K * L * A * (A * (n + 1)) ** n / den**n


def _annular_law(h, p: dict):
    """C(h) from profile (35) integrated over the annulus r in [R_p - h, R_p] between
    the core shaft and the fixed bore, with Q = pi A V (42):
    F = pi A K L [A V (2n+1) / (4 n R_m b^(2+1/n))]^n, R_m = R_p - b, b = h/2."""
    K, n, L = p["K"], p["n"], p["L"]
    A = annulus_area(p)
    b = h / 2
    R_m = mean_gap_radius(h, p["R_p"])
    return ca.pi * A * K * L * (A * (2 * n + 1) / (4 * n * R_m * b ** (2 + 1 / n))) ** n


#: damping law name (``model.damping_law``) -> C(h, p) [N (s/m)^n]
DAMPING_LAWS = {"paper": _paper_law, "annular": _annular_law}


def damping_coefficient(h, p: dict, law: str):
    """Damping coefficient C(h) [N (s/m)^n] of F_DM = C V^n (eq. 46)."""
    try:
        return DAMPING_LAWS[law](h, p)
    except KeyError:
        raise ValueError(f"damping law must be one of {tuple(DAMPING_LAWS)}, got {law!r}") from None


def speed_power(V, n, v_eps):
    """Smooth odd form of V^n: V (V^2 + v_eps^2)^((n-1)/2).

    Equal to V^n to relative (1-n)/2 (v_eps/V)^2 for V >> v_eps, zero at
    V = 0 with the finite slope v_eps^(n-1) there, so neither CVODES nor IPOPT
    meets the unbounded derivative of V^n at V = 0.
    """
    return V * (V**2 + v_eps**2) ** ((n - 1) / 2)


def kinetic_coefficient(h, p: dict):
    """b(h) of the kinetic loss zeta rho0 u^2 / 2 = b(h) q^2 [Pa s^2/m^2]."""
    return p["zeta"] * p["rho0"] / 2 * (piston_area(p) / flow_area(h, p)) ** 2


def viscous_drop(q, h, p: dict, law: str):
    """The viscous part of the pressure drop, C(h) q^n / A_p [Pa] (smooth odd in q)."""
    return damping_coefficient(h, p, law) * speed_power(q, p["n"], p["v_eps"]) / piston_area(p)


def kinetic_drop(q, h, p: dict):
    """The jet's kinetic loss zeta rho0 / 2 (A_p q / a(h))^2 [Pa], smooth and odd in q
    (as q sqrt(q^2 + v_eps^2))."""
    return kinetic_coefficient(h, p) * q * ca.sqrt(q**2 + p["v_eps"] ** 2)


#: kinetic over viscous pressure above which the jet loss matters (the adequacy warning)
KINETIC_RATIO = 0.1


@dataclass(frozen=True)
class ViscousLaw:
    """The paper's term of the gap's pressure drop: the damping law's C(h) q^n / A_p
    (eq. 46); always the first of the gap's terms."""

    law: str = "paper"

    def drop(self, q, v: dict, p: dict):
        return viscous_drop(q, v["h"], p, self.law)

    def coefficients(self, v: dict, p: dict):
        return damping_coefficient(v["h"], p, self.law) / piston_area(p)  # a = C(h) / A_p

    def newton(self, w, a, p: dict):
        visc = a * ca.exp(p["n"] * w)
        return visc, p["n"] * visc

    def asymptote(self, a, p: dict):
        return a, p["n"]


@dataclass(frozen=True)
class KineticLoss(Submodel):
    """The jet's kinetic (entrance and exit) loss, zeta rho0 u^2 / 2 (model.md); in
    every model, the paper's damper when zeta = 0 (a value, not a structure: a
    calibration may fit it from 0)."""

    name: str = "kinetic_loss"
    keys: tuple = ("kinetic_loss",)

    def active(self, machine) -> bool:
        return True

    def idealized(self, machine) -> bool:
        return machine.kinetic_loss == 0

    def describe(self, machine) -> str:
        zeta = machine.kinetic_loss
        return f"kinetic loss zeta = {zeta:g}" if zeta else "no kinetic loss"

    def drop(self, q, v: dict, p: dict):
        return kinetic_drop(q, v["h"], p)

    def coefficients(self, v: dict, p: dict):
        return kinetic_coefficient(v["h"], p)  # b

    def newton(self, w, b, p: dict):
        kin = b * ca.exp(2 * w)
        return kin, 2 * kin

    def asymptote(self, b, p: dict):
        return b, 2

    def warnings(self, problem, a: dict) -> list[str]:
        ratio, at_peak = a["max_kinetic_pressure_ratio"], a["kinetic_pressure_ratio_at_peak"]
        if problem.model.kinetic_loss > 0 or ratio <= KINETIC_RATIO:
            return []
        return [
            f"the gap jet's kinetic pressure rho u^2/2 reaches {ratio:.3g} "
            f"times the viscous pressure drop ({at_peak:.3g} at the "
            f"damper's peak force; it matters above {KINETIC_RATIO:g}): the model has no "
            "kinetic loss (set model.kinetic_loss, about 1.5 for entrance and exit)"
        ]


KINETIC_LOSS = KineticLoss()


def pressure_drop(q, h, p: dict, law: str):
    """dp(q, h) = C(h) q^n / A_p + zeta rho0 / 2 (A_p q / a(h))^2 [Pa] (model.md): the
    viscous law and the kinetic loss, without the submodels' other terms (the model's
    own drop is :func:`total_drop`).

    Smooth and odd in q, so that the incompressible damper force A_p dp(V, h) is the
    paper's C(h) V^n when zeta = 0."""
    return total_drop(q, {"h": h}, p, (ViscousLaw(law), KINETIC_LOSS))


def total_drop(q, v: dict, p: dict, terms):
    """The gap's pressure drop at the flow q [Pa]: the sum of ``terms`` (the viscous law
    first, then each active submodel's term), at the states and gap of ``v``."""
    return _sum(term.drop(q, v, p) for term in terms)


def _power(x, k):
    """x^k, x itself for a number k = 1 (the jet loss's square: no pow node)."""
    return x if isinstance(k, int | float) and k == 1 else x**k


def _sum(items):
    """The sum from the first item on (no 0 + node in a CasADi graph)."""
    return functools.reduce(operator.add, items)


#: Newton steps of :func:`gap_flow`: from its start the residual of ln dp is at most
#: 0.47, 0.055, 1.3e-3, 8.7e-7 and 3.6e-13 after 0-4 steps over n 0.3-2, a and b over
#: 15 and 18 decades, P over 13 (2e5 random cases; tests/test_fidelity.py checks the
#: closed form of n = 1).  Each step costs the NLP's derivatives: 6 made the machine
#: problem's IPOPT iterations 2.2 times the paper model's.  A term may ask for more
#: (``newton_steps``: turbulent friction's)
FLOW_NEWTON_STEPS = 4


def gap_flow(P, h, p: dict, law: str, v: dict | None = None, terms=None):
    """The flow q [m/s] (volume flow / A_p) that a pressure P across the gap drives:
    the inverse of the sum of the gap's terms (by default the viscous law and the
    kinetic loss: a q^n + b q^2 = P, a = C(h) / A_p).

    Each term gives its coefficients at the gap once (``coefficients``), its value and
    slope d/d ln q at q = e^w from them (``newton``) and a power c q^e it approaches
    (``asymptote``).  Newton on ln q, from 1/q0 = sqrt(sum_i (c_i / P)^(2 / e_i)), each
    term's power asymptote c_i q^e_i (a q^n, b q^2), which lies below every one-term
    solution:
    ln dp is convex in ln q when each term's logarithm is (slopes between n and 2).
    P is rounded at the viscous drop of the smoothing speed v_eps, P_eps = a v_eps^n,
    as :func:`speed_power` rounds V^n: q = P / sqrt(P^2 + P_eps^2) q(sqrt(P^2 +
    P_eps^2)), odd and smooth through P = 0."""
    v = {"h": h} if v is None else v
    terms = (ViscousLaw(law), KINETIC_LOSS) if terms is None else terms
    coefs = [t.coefficients(v, p) for t in terms]  # once: every step reuses them
    n, asymptotes = p["n"], [t.asymptote(c, p) for t, c in zip(terms, coefs, strict=True)]
    P_eps = asymptotes[0][0] * p["v_eps"] ** n  # the viscous law's a v_eps^n
    Ps = ca.sqrt(P**2 + P_eps**2)
    w = -0.5 * ca.log(_sum(_power(c / Ps, 2 / e) for c, e in asymptotes))
    steps = FLOW_NEWTON_STEPS + max(getattr(t, "newton_steps", 0) for t in terms)
    for _ in range(steps):
        parts = [t.newton(w, c, p) for t, c in zip(terms, coefs, strict=True)]
        value, slope = _sum(val for val, _ in parts), _sum(d for _, d in parts)
        w = w - (ca.log(value) - ca.log(Ps)) * value / slope
    return P / Ps * ca.exp(w)


def local_damping(q, h, p: dict, law: str):
    """d F_DM / d q = A_p d dp / d q [N s/m], the derivative of :func:`pressure_drop`."""
    qs = ca.SX.sym("q")
    slope = ca.jacobian(pressure_drop(qs, h, p, law), qs)
    return piston_area(p) * ca.substitute(slope, qs, q)


def gap_speed(q, h, p: dict):
    """Mean speed of the oil in the gap, u = A_p q / a(h) [m/s]."""
    return piston_area(p) * q / flow_area(h, p)


def reynolds_squared(u, h, p: dict):
    """Re^2 on the hydraulic diameter 2 h with the power law's apparent viscosity
    mu_app = K gamma_w^(n-1) at the wall shear rate gamma_w = (2n+1)/n 2u/h (model.md):
    4 rho0^2 h^2 (u^2)^(2-n) / (K^2 c^(2n-2)), c = (2n+1)/n 2/h; smooth through u = 0
    for n <= 5/3 (as u^2, not |u|), which turbulent friction needs."""
    n = p["n"]
    c = (2 * n + 1) / n * 2 / h
    return 4 * p["rho0"] ** 2 * h**2 * (u**2) ** (2 - n) / (p["K"] ** 2 * c ** (2 * n - 2))


def reynolds(u, h, p: dict):
    """Gap Reynolds number rho0 u h / mu_app on the gap h (the adequacy figure): half
    the square root of :func:`reynolds_squared`."""
    return ca.sqrt(reynolds_squared(u, h, p)) / 2
