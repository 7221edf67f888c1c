"""The shock-event model, written once as CasADi expressions.

Everything that moves in shockopt (the forward simulator, the optimal-control
transcription, the reverse method, the sweeps and the tests) evaluates the
functions of this module; no other module writes an equation of motion or a
damping law.  Sign convention, states and reference values: see
``../shared/design/model.md``.  Positive is the direction of impact.

Entry points
------------
``model_function(law, contact)`` -- a cached :class:`casadi.Function`
    ``(x[6], h, p[NP]) -> (xdot[6], F_n, F_DM, dp, F_res, V)``.
``damping_coefficient(h, p, law)`` -- C(h) of eq. (45) or of the annular law.
``PARAM_NAMES`` -- the order of the parameter vector ``p``.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

#: States: cannon (x1, v1), moving block (x2, v2), fixed block (x3, v3), SI.
STATE_NAMES = ("x1", "v1", "x2", "v2", "x3", "v3")
STATE_UNITS = ("m", "m/s", "m", "m/s", "m", "m/s")

#: Parameter vector order (all SI).  ``v_eps`` is the speed [m/s] below which
#: V**n is replaced by its smooth odd form (see :func:`speed_power`).
PARAM_NAMES = (
    "m_C",  # recoil mass [kg]
    "m_v",  # moving cylinder block [kg]
    "m_f",  # fixed cylinder block [kg]
    "k_p",  # pad stiffness [N/m]
    "c_p",  # pad damping [N s/m]
    "K",  # power-law consistency (the paper's eta) [Pa s^n]
    "n",  # flow index [-]
    "L",  # core-shaft land (throttle) length [m]
    "R_c",  # cylinder radius [m]
    "r_rod",  # rod radius [m]
    "R_p",  # fixed orifice bore radius; the annulus is r in [R_p - h, R_p] [m]
    "F_rec",  # recuperator force at x1 = 0, eq. (5) [N]
    "l_rec",  # recuperator length, eq. (5) [m]
    "g_rec",  # recuperator exponent, eq. (5) [-]
    "c_brk",  # recoil-brake coefficient, eq. (8) [N s/m]
    "F_fr",  # constant friction, eq. (9) [N]
    "v_eps",  # smoothing speed of V**n [m/s]
)
NP = len(PARAM_NAMES)
DAMPING_LAWS = ("paper", "annular")

# Smoothing of the cannon's stick/slip in the optimizer (contact=True): the
# resistance blends from min(F_n, F_r) at rest to F_r when recoiling, over
# these scales.  They only act in the first microseconds of the event.
_STICK_SPEED = 1e-3  # [m/s]
_STICK_FORCE = 1e3  # [N]


def unpack(p) -> dict:
    """Name the entries of a parameter vector (CasADi or numpy)."""
    return {name: p[i] for i, name in enumerate(PARAM_NAMES)}


def annulus_area(p: dict):
    """A = R_c^2 - r_rod^2 [m^2]; the piston area is pi A (eq. 42)."""
    return p["R_c"] ** 2 - p["r_rod"] ** 2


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


def damping_coefficient(h, p: dict, law: str):
    """Damping coefficient C(h) [N (s/m)^n] of F_DM = C V^n (eq. 46)."""
    K, n, L, R_p = p["K"], p["n"], p["L"], p["R_p"]
    A = annulus_area(p)
    b = h / 2
    if law == "paper":
        # eq. (45), as published (leading factor 2 pi, see model.md).
        den = (
            2
            * n
            * (
                (2 * n + 2) / (2 * n + 1) * R_p * b ** (1 / n + 2)
                + b ** (1 / n + 3) * (11 * n**2 + 12 * n + 3) / ((2 * n + 1) * (3 * n + 1))
            )
        )
        return 2 * ca.pi * K * L * A * (A * (n + 1)) ** n / den**n
    if law == "annular":
        # Profile (35) integrated over the annulus r in [R_p - h, R_p] between the
        # core shaft and the fixed bore, with Q = pi A V (42):
        # F = pi A K L [A V (2n+1) / (4 n R_m b^(2+1/n))]^n, R_m = R_p - b.
        R_m = mean_gap_radius(h, R_p)
        return ca.pi * A * K * L * (A * (2 * n + 1) / (4 * n * R_m * b ** (2 + 1 / n))) ** n
    raise ValueError(f"damping law must be one of {DAMPING_LAWS}, got {law!r}")


def speed_power(V, n, v_eps):
    """Smooth odd form of V^n: V (V^2 + v_eps^2)^((n-1)/2).

    Equal to V^n to relative (1-n)/2 (v_eps/V)^2 for V >> v_eps, zero at
    V = 0 with the finite slope v_eps^(n-1) there, so neither CVODES nor IPOPT
    meets the unbounded derivative of V^n at V = 0.
    """
    return V * (V**2 + v_eps**2) ** ((n - 1) / 2)


def damper_force(h, V, p: dict, law: str):
    """F_DM = C(h) V^n, eq. (46), V = v3 - v2 the closing speed."""
    return damping_coefficient(h, p, law) * speed_power(V, p["n"], p["v_eps"])


def chamber_pressure(F_DM, p: dict):
    """Pressure difference across the throttle [Pa]: F_DM / (pi A)."""
    return F_DM / (ca.pi * annulus_area(p))


def pad_force(d, d_dot, p: dict, contact: bool):
    """Force of the elastic pad on the muzzle, F_n [N].

    ``contact=False`` (simulation): unilateral, max(0, k d + c d') while d > 0.
    ``contact=True`` (optimizer): the linear law k d + c d'; the transcription
    then constrains it to be >= 0, so both agree wherever the NLP is feasible.
    """
    linear = p["k_p"] * d + p["c_p"] * d_dot
    if contact:
        return linear
    return ca.if_else(d > 0, ca.fmax(linear, 0), 0)


def recoil_resistance(x1, v1, p: dict):
    """Recoil resistance while recoiling, eqs. (5) + (8) + (9) at 0 deg [N]."""
    recuperator = p["F_rec"] * (p["l_rec"] / (p["l_rec"] - x1)) ** p["g_rec"]  # eq. (5)
    return recuperator + p["c_brk"] * v1 + p["F_fr"]  # eqs. (8), (9)


def applied_resistance(F_n, x1, v1, p: dict, contact: bool):
    """Resistance that actually acts on the cannon [N].

    The cannon does not move until F_n exceeds the resistance at rest and never
    moves backward: at rest the resistance is min(F_n, F_r) (static), while
    recoiling it is F_r.  ``contact=True`` uses a smooth blend of the two.
    """
    F_r = recoil_resistance(x1, v1, p)
    if not contact:
        return ca.if_else(ca.logic_or(v1 > 0, F_n > F_r), F_r, ca.fmin(F_n, F_r))
    w = v1 / ca.sqrt(v1**2 + _STICK_SPEED**2)
    smin = (F_n + F_r - ca.sqrt((F_n - F_r) ** 2 + _STICK_FORCE**2)) / 2
    return w * F_r + (1 - w) * smin


def dynamics(x, h, p: dict, law: str, contact: bool):
    """Equations of motion (12)-(14) and the forces, as a dict of expressions."""
    x1, v1, x2, v2, x3, v3 = (x[i] for i in range(6))
    F_n = pad_force(x2 - x1, v2 - v1, p, contact)
    V = v3 - v2
    F_DM = damper_force(h, V, p, law)
    F_res = applied_resistance(F_n, x1, v1, p, contact)
    xdot = ca.vertcat(
        v1,
        (F_n - F_res) / p["m_C"],  # eq. (12)
        v2,
        (-F_n + F_DM) / p["m_v"],  # eq. (13)
        v3,
        -F_DM / p["m_f"],  # eq. (14)
    )
    return {
        "xdot": xdot,
        "F_n": F_n,
        "F_DM": F_DM,
        "dp": chamber_pressure(F_DM, p),
        "F_res": F_res,
        "V": V,
    }


MODEL_OUTPUTS = ("xdot", "F_n", "F_DM", "dp", "F_res", "V")


@cache
def model_function(law: str, contact: bool) -> ca.Function:
    """The model as a CasADi Function (x, h, p) -> MODEL_OUTPUTS."""
    x = ca.SX.sym("x", 6)
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", NP)
    out = dynamics(x, h, unpack(p), law, contact)
    return ca.Function(
        f"shock_{law}_{'contact' if contact else 'unilateral'}",
        [x, h, p],
        [out[k] for k in MODEL_OUTPUTS],
        ["x", "h", "p"],
        list(MODEL_OUTPUTS),
    )


@cache
def coefficient_function(law: str) -> ca.Function:
    """C(h) as a CasADi Function (h, p) -> C, for numeric use (vectorizable)."""
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", NP)
    return ca.Function(f"C_{law}", [h, p], [damping_coefficient(h, unpack(p), law)])


@cache
def _coefficient_map(law: str, size: int) -> ca.Function:
    return coefficient_function(law).map(size)


def coefficient(h, p_vec, law: str) -> np.ndarray:
    """C(h) [N (s/m)^n] for an array of gaps h [m]."""
    h = np.atleast_1d(np.asarray(h, dtype=float))
    f = _coefficient_map(law, h.size)
    return np.asarray(f(h[None, :], np.repeat(np.asarray(p_vec)[:, None], h.size, 1))).ravel()


def gap_for_coefficient(C_target, p_vec, law: str, h_min: float, h_max: float) -> np.ndarray:
    """Invert C(h) = C_target for h in [h_min, h_max] (C falls monotonically in h).

    Bisection in log h on arrays; a target outside [C(h_max), C(h_min)] returns
    the bound it lies beyond.
    """
    C_target = np.atleast_1d(np.asarray(C_target, dtype=float))
    lo = np.full(C_target.shape, np.log(h_min))
    hi = np.full(C_target.shape, np.log(h_max))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        too_stiff = coefficient(np.exp(mid), p_vec, law) > C_target  # gap too small
        lo = np.where(too_stiff, mid, lo)
        hi = np.where(too_stiff, hi, mid)
    return np.exp(0.5 * (lo + hi))


def velocity_profile(z, h, dp, K, L, n):
    """Power-law velocity profile across the gap, eq. (35) [m/s].

    z in [-h/2, h/2] from the gap's mid-plane, dp the pressure drop over L.
    """
    z = np.asarray(z, dtype=float)
    g = (dp / (K * L)) ** (1 / n)
    e = (n + 1) / n
    return n / (n + 1) * h**e * g * (0.5**e - (np.abs(z) / h) ** e)
