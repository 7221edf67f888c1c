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

import casadi as ca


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


def pressure_drop(q, h, p: dict, law: str):
    """dp(q, h) = C(h) q^n / A_p + zeta rho0 / 2 (A_p q / a(h))^2 [Pa] (model.md).

    Smooth and odd in q (the kinetic term as q sqrt(q^2 + v_eps^2)), so that the
    incompressible damper force A_p dp(V, h) is the paper's C(h) V^n when zeta = 0."""
    kinetic = kinetic_coefficient(h, p) * q * ca.sqrt(q**2 + p["v_eps"] ** 2)
    return viscous_drop(q, h, p, law) + kinetic


#: Newton steps of :func:`gap_flow`: from its start the residual of ln dp is at most
#: 0.47, 0.055, 1.3e-3, 8.7e-7 and 3.6e-13 after 0-4 steps over n 0.3-2, a and b over
#: 15 and 18 decades, P over 13 (2e5 random cases; tests/test_fidelity.py checks the
#: closed form of n = 1).  Each step costs the NLP's derivatives: 6 made the machine
#: problem's IPOPT iterations 2.2 times the paper model's
FLOW_NEWTON_STEPS = 4


def gap_flow(P, h, p: dict, law: str):
    """The flow q [m/s] (volume flow / A_p) that a pressure P across the gap drives:
    the inverse of :func:`pressure_drop`, a q^n + b q^2 = P, a = C(h) / A_p.

    Newton on ln q, from 1/q0 = sqrt((a/P)^(2/n) + b/P), which lies below both one-term
    solutions: ln(a q^n + b q^2) is convex in ln q with slope between n and 2.  P is
    rounded at the viscous drop of the smoothing speed v_eps, P_eps = a v_eps^n, as
    :func:`speed_power` rounds V^n: q = P / sqrt(P^2 + P_eps^2) q(sqrt(P^2 + P_eps^2)),
    odd and smooth through P = 0."""
    n = p["n"]
    a = damping_coefficient(h, p, law) / piston_area(p)
    b = kinetic_coefficient(h, p)
    P_eps = a * p["v_eps"] ** n
    Ps = ca.sqrt(P**2 + P_eps**2)
    w = -0.5 * ca.log((a / Ps) ** (2 / n) + b / Ps)
    for _ in range(FLOW_NEWTON_STEPS):
        visc, kin = a * ca.exp(n * w), b * ca.exp(2 * w)
        w = w - (ca.log(visc + kin) - ca.log(Ps)) * (visc + kin) / (n * visc + 2 * kin)
    return P / Ps * ca.exp(w)


def local_damping(q, h, p: dict, law: str):
    """d F_DM / d q = A_p d dp / d q [N s/m], the derivative of :func:`pressure_drop`."""
    qs = ca.SX.sym("q")
    slope = ca.jacobian(pressure_drop(qs, h, p, law), qs)
    return piston_area(p) * ca.substitute(slope, qs, q)


def gap_speed(q, h, p: dict):
    """Mean speed of the oil in the gap, u = A_p q / a(h) [m/s]."""
    return piston_area(p) * q / flow_area(h, p)


def reynolds(u, h, p: dict):
    """Gap Reynolds number rho0 u h / mu_app with the power law's apparent viscosity
    mu_app = K gamma_w^(n-1) at the wall shear rate gamma_w = (2n+1)/n 2u/h (model.md)."""
    n = p["n"]
    gamma_w = (2 * n + 1) / n * 2 * ca.fabs(u) / h
    mu = p["K"] * (gamma_w + 1e-30) ** (n - 1)
    return p["rho0"] * ca.fabs(u) * h / mu
