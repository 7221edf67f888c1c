"""The shock-event model, written once as CasADi expressions.

Everything that moves in shockopt (the forward simulator, the optimal-control
transcription, the reverse method, the sweeps and the tests) evaluates the
functions of this module; no other module writes an equation of motion or a
damping law.  Sign convention, states and reference values: see
``docs/model.md``.  Positive is the direction of impact.

Entry points
------------
``STATES`` -- the named states (unit, scale); :func:`state`, :func:`stroke`,
    :func:`closing_speed`, :func:`pad_compression` read them from any array or
    CasADi vector, :func:`initial_state` is the state at impact.
``model_function(law, pad)`` -- a cached :class:`casadi.Function`
    ``(x[NX], h, p[NP]) -> (xdot[NX], F_n, F_DM, dp, F_res, V)``.
``DAMPING_LAWS`` -- name -> C(h, p) of eq. (45) or of the annular law; a new law
    is one function and one entry here.
``PAD_MODELS`` -- how the elastic pad is modelled: ``unilateral`` (simulation),
    ``contact`` and ``smooth`` (the two transcriptions), ``rigid`` (the reverse
    method's idealization).
The parameter vector ``p`` is :data:`shockopt.physics.parameters.PARAM_NAMES`.

Adding a state (oil compressibility, a gas spring) is one row of ``STATES``,
its equation in :func:`motion`, and its parameters in the parameter table.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from shockopt.physics.parameters import NP, PARAM_NAMES


@dataclass(frozen=True)
class State:
    name: str
    label: str
    unit: str
    scale: float  # typical magnitude: the optimizer scales by it


#: cannon (x1, v1), moving block with the pad (x2, v2), fixed block (x3, v3), SI
STATES = (
    State("x1", "cannon position", "m", 0.1),
    State("v1", "cannon velocity", "m/s", 15.0),
    State("x2", "moving block position", "m", 0.1),
    State("v2", "moving block velocity", "m/s", 15.0),
    State("x3", "fixed block position", "m", 0.1),
    State("v3", "fixed block velocity", "m/s", 15.0),
)
NX = len(STATES)
INDEX = {s.name: i for i, s in enumerate(STATES)}
SCALES = np.array([s.scale for s in STATES])


def state(x, name: str):
    """One named state of x: a column of an (N, NX) array, or an entry of a vector."""
    i = INDEX[name]
    if isinstance(x, np.ndarray):
        return x[..., i]
    return x[i]


def stroke(x):
    """Damper stroke s = x3 - x2 [m] (starts at 0)."""
    return state(x, "x3") - state(x, "x2")


def closing_speed(x):
    """Closing speed V = v3 - v2 [m/s]: the speed through the throttle."""
    return state(x, "v3") - state(x, "v2")


def pad_compression(x):
    """Pad compression d = x2 - x1 [m]: the pad is in contact while d > 0."""
    return state(x, "x2") - state(x, "x1")


def initial_state(V0):
    """At impact: the cannon at rest, both blocks at V0, the pad just touching.

    A numpy vector for a number V0, a CasADi vector for a symbolic one."""
    values = [V0 if s.name in ("v2", "v3") else 0.0 for s in STATES]
    if isinstance(V0, int | float | np.floating):
        return np.array(values, dtype=float)
    return ca.vertcat(*values)


# Smoothing of the cannon's stick/slip in the optimizer (pad "contact"): the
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


def damper_force(h, V, p: dict, law: str):
    """F_DM = C(h) V^n, eq. (46), V = v3 - v2 the closing speed."""
    return damping_coefficient(h, p, law) * speed_power(V, p["n"], p["v_eps"])


def chamber_pressure(F_DM, p: dict):
    """Pressure difference across the throttle [Pa]: F_DM / (pi A)."""
    return F_DM / (ca.pi * annulus_area(p))


PAD_MODELS = ("unilateral", "contact", "smooth", "rigid")
# The profile transcription's pad: max(0, k d + c d') rounded over this force [N]
# (0.05 % of the reference peak), so that a scenario whose pad separates before
# the horizon ends stays a smooth NLP (robust-notes.md, pitfall 4).
_PAD_ROUNDING = 5e3


def pad_force(d, d_dot, p: dict, pad: str):
    """Force of the elastic pad on the muzzle, F_n [N] (not for the rigid pad).

    ``unilateral`` (simulation): max(0, k d + c d') while d > 0, else 0.
    ``contact`` (time transcription): the linear law k d + c d'; the transcription
    then constrains it to be >= 0, so both agree wherever the NLP is feasible.
    ``smooth`` (profile transcription): the smooth max(0, k d + c d'),
    (L + sqrt(L^2 + eps^2)) / 2: within eps / 2 of the unilateral law, exact as
    |L| grows (separated or pressed).
    """
    linear = p["k_p"] * d + p["c_p"] * d_dot
    if pad == "contact":
        return linear
    if pad == "smooth":
        return (linear + ca.sqrt(linear**2 + _PAD_ROUNDING**2)) / 2
    return ca.if_else(d > 0, ca.fmax(linear, 0), 0)


def recoil_resistance(x1, v1, p: dict):
    """Recoil resistance while recoiling, eqs. (5) + (8) + (9) at 0 deg [N]."""
    recuperator = p["F_rec"] * (p["l_rec"] / (p["l_rec"] - x1)) ** p["g_rec"]  # eq. (5)
    return recuperator + p["c_brk"] * v1 + p["F_fr"]  # eqs. (8), (9)


def applied_resistance(F_n, x1, v1, p: dict, pad: str):
    """Resistance that actually acts on the cannon [N].

    The cannon does not move until F_n exceeds the resistance at rest and never
    moves backward: at rest the resistance is min(F_n, F_r) (static), while
    recoiling it is F_r.  The optimizer's ``contact`` pad uses a smooth blend.
    """
    F_r = recoil_resistance(x1, v1, p)
    if pad == "unilateral":
        return ca.if_else(ca.logic_or(v1 > 0, F_n > F_r), F_r, ca.fmin(F_n, F_r))
    w = v1 / ca.sqrt(v1**2 + _STICK_SPEED**2)
    smin = (F_n + F_r - ca.sqrt((F_n - F_r) ** 2 + _STICK_FORCE**2)) / 2
    return w * F_r + (1 - w) * smin


def motion(x, F_n, F_DM, F_res, p: dict):
    """Equations of motion (12)-(14) under the pad, damper and recoil forces."""
    return ca.vertcat(
        state(x, "v1"),
        (F_n - F_res) / p["m_C"],  # eq. (12)
        state(x, "v2"),
        (-F_n + F_DM) / p["m_v"],  # eq. (13)
        state(x, "v3"),
        -F_DM / p["m_f"],  # eq. (14)
    )


def rigid_pad_force(F_DM, F_res, p: dict):
    """The rigid pad's (constraint) force: the cannon and the moving block move as one
    body, (m_C + m_v) v' = F_DM - F_res (the idealization of eqs. 47-48)."""
    return F_res + p["m_C"] * (F_DM - F_res) / (p["m_C"] + p["m_v"])


def forces_and_motion(x, F_DM, p: dict, pad: str):
    """Pad force, resistance and xdot for a given damper force F_DM."""
    x1, v1 = state(x, "x1"), state(x, "v1")
    if pad == "rigid":  # recoiling from the first instant (the momentum is shared)
        F_res = recoil_resistance(x1, v1, p)
        F_n = rigid_pad_force(F_DM, F_res, p)
    else:
        F_n = pad_force(pad_compression(x), state(x, "v2") - v1, p, pad)
        F_res = applied_resistance(F_n, x1, v1, p, pad)
    return F_n, F_res, motion(x, F_n, F_DM, F_res, p)


def dynamics(x, h, p: dict, law: str, pad: str):
    """The model with the throttle gap h: forces and xdot, as a dict of expressions."""
    V = closing_speed(x)
    F_DM = damper_force(h, V, p, law)
    F_n, F_res, xdot = forces_and_motion(x, F_DM, p, pad)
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
def model_function(law: str, pad: str = "unilateral") -> ca.Function:
    """The model as a CasADi Function (x, h, p) -> MODEL_OUTPUTS."""
    if pad not in PAD_MODELS:
        raise ValueError(f"pad must be one of {PAD_MODELS}, got {pad!r}")
    x = ca.SX.sym("x", NX)
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", NP)
    out = dynamics(x, h, unpack(p), law, pad)
    return ca.Function(
        f"shock_{law}_{pad}",
        [x, h, p],
        [out[k] for k in MODEL_OUTPUTS],
        ["x", "h", "p"],
        list(MODEL_OUTPUTS),
    )


@cache
def rigid_pad_function() -> ca.Function:
    """The rigid-pad model driven by a prescribed damper force (the reverse method):
    (x, F_DM, p) -> (xdot, F_res)."""
    x = ca.SX.sym("x", NX)
    F_DM = ca.SX.sym("F_DM")
    p = ca.SX.sym("p", NP)
    _, F_res, xdot = forces_and_motion(x, F_DM, unpack(p), "rigid")
    return ca.Function(
        "rigid_pad", [x, F_DM, p], [xdot, F_res], ["x", "F_DM", "p"], ["xdot", "F_res"]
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

    Regula falsi (Illinois) on ln C against ln h, bracketed, on arrays: C is close to
    a power of h, so it converges in a few evaluations of C (60 bisection steps cost
    0.3 s of every reference design).  A target outside [C(h_max), C(h_min)] returns
    the bound it lies beyond.
    """
    C_target = np.atleast_1d(np.asarray(C_target, dtype=float))
    lo, hi = np.log(h_min), np.log(h_max)
    c_lo, c_hi = (np.log(coefficient(np.exp(u), p_vec, law))[0] for u in (lo, hi))
    with np.errstate(divide="ignore"):
        target = np.log(C_target)
    inside = (target < c_lo) & (target > c_hi)
    out = np.where(target >= c_lo, h_min, h_max)
    if not inside.any():
        return out
    y = target[inside]
    a, b = np.full(y.shape, lo), np.full(y.shape, hi)
    fa, fb = np.full(y.shape, c_lo) - y, np.full(y.shape, c_hi) - y  # fa > 0 > fb
    side = np.zeros(y.shape)
    for _ in range(60):
        u = (a * fb - b * fa) / (fb - fa)
        f = np.log(coefficient(np.exp(u), p_vec, law)) - y
        left = f > 0  # the root is above u
        a, fa = np.where(left, u, a), np.where(left, f, fa)
        b, fb = np.where(left, b, u), np.where(left, fb, f)
        # Illinois: halve the value at the end that stayed twice in a row
        fb = np.where(left & (side > 0), fb / 2, fb)
        fa = np.where(~left & (side < 0), fa / 2, fa)
        side = np.where(left, 1.0, -1.0)
        if np.all(np.abs(f) < 1e-13) or np.all(b - a < 1e-15):
            break
    out[inside] = np.exp(u)
    return out


def velocity_profile(z, h, dp, K, L, n):
    """Power-law velocity profile across the gap, eq. (35) [m/s].

    z in [-h/2, h/2] from the gap's mid-plane, dp the pressure drop over L.
    """
    z = np.asarray(z, dtype=float)
    g = (dp / (K * L)) ** (1 / n)
    e = (n + 1) / n
    return n / (n + 1) * h**e * g * (0.5**e - (np.abs(z) / h) ** e)
