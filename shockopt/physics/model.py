"""The shock-event model, written once as CasADi expressions.

Everything that moves in shockopt (the forward simulator, the optimal-control
transcriptions, the reverse method, the sweeps and the tests) evaluates the
functions of this module; no other module writes an equation of motion or a
damping law.  Sign convention, states and reference values: ``docs/model.md``.
Positive is the direction of impact.

Entry points
------------
:class:`ShockModel` -- the damping law and the active submodels
    (:mod:`shockopt.physics.submodels`: the kinetic loss, turbulent friction, the
    compressible column, the heating), its ``states`` (the bodies', then each
    submodel's, :mod:`shockopt.physics.states`) and their ``index``,
    ``initial_state(p)``, and ``function(pad)``, a cached :class:`casadi.Function`
    ``(x[nx], h, p[NP]) -> (xdot, F_n, F_DM, dp, F_res, V)``, and ``flow_function(pad)``
    (the gap flow and the energy terms).
:func:`state`, :func:`stroke`, :func:`closing_speed`, :func:`pad_compression` read
    the bodies' states from any array or CasADi vector (a field state:
    ``ShockModel.state``).
``DAMPING_LAWS`` (:mod:`shockopt.physics.damper`) -- name -> C(h, p) of eq. (45) or of
    the annular law; the gap's pressure drop and its inverse are written there.
``PAD_MODELS`` -- how the elastic pad is modelled: ``unilateral`` (simulation),
    ``contact`` and ``smooth`` (the two transcriptions), ``rigid`` (the reverse
    method's idealization).
The parameter vector ``p`` is :data:`shockopt.physics.parameters.PARAM_NAMES`.

A new effect is a submodel: its file in ``physics/`` (as :mod:`.heating`), its entry in
:func:`shockopt.physics.submodels.registered`, and its keys in the file grammar
(docs/development.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from shockopt.physics.column import incompressible_outputs
from shockopt.physics.damper import (  # noqa: F401  (the model's public names)
    DAMPING_LAWS,
    KINETIC_LOSS,
    ViscousLaw,
    annulus_area,
    damping_coefficient,
    gap_flow,
    gap_speed,
    mean_gap_radius,
    piston_area,
    pressure_drop,
    reynolds,
    shaft_diameter,
    shaft_radius,
    speed_power,
    total_drop,
    viscous_drop,
)
from shockopt.physics.parameters import NP, PARAM_NAMES
from shockopt.physics.states import BODIES, BODY_STATES, INDEX, State  # noqa: F401
from shockopt.physics.submodel import Submodel
from shockopt.physics.submodels import registered


def _overrides(sub: Submodel, hook: str) -> bool:
    return getattr(type(sub), hook) is not getattr(Submodel, hook)


@dataclass(frozen=True)
class ShockModel:
    """The damping law and the active submodels, in the registry's order (``of`` a
    machine picks them; by default the kinetic loss alone, which every machine has and
    which is the paper's damper at zeta = 0).  Hashable: the cache key of every CasADi
    function built for it.  Its state vector is the bodies' states, then each
    submodel's own."""

    law: str = "paper"
    submodels: tuple[Submodel, ...] = (KINETIC_LOSS,)

    @classmethod
    def of(cls, machine) -> ShockModel:
        """The model of a machine's values: every registered submodel it activates."""
        return cls(machine.damping_law, tuple(s for s in registered() if s.active(machine)))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.submodels)

    def has(self, name: str) -> bool:
        return name in self.names

    @property
    def field_states(self) -> tuple[State, ...]:
        return tuple(st for s in self.submodels for st in s.states)

    @property
    def states(self) -> tuple[State, ...]:
        return BODY_STATES + self.field_states

    @property
    def index(self) -> dict[str, int]:
        return {s.name: i for i, s in enumerate(self.states)}

    @property
    def nx(self) -> int:
        return len(self.states)

    @property
    def scales(self) -> np.ndarray:
        return np.array([s.scale for s in self.states])

    def state(self, x, name: str):
        """One named state of x (a body's or a submodel's), as :func:`state` reads."""
        return _entry(x, self.index[name])

    @property
    def terms(self) -> tuple:
        """The gap's pressure-drop terms: the viscous law, then each submodel's."""
        return (ViscousLaw(self.law), *(s for s in self.submodels if _overrides(s, "drop")))

    @property
    def pressure_source(self) -> Submodel | None:
        """The submodel whose states give the chamber pressure (the column), if any."""
        return next((s for s in self.submodels if _overrides(s, "pressure")), None)

    def initial_state(self, p):
        """At impact: the cannon at rest, both blocks at V0 (of the parameter vector
        ``p``), the pad just touching, each submodel's states at their initial values
        (the column at rest, the oil at its temperature).  A numpy vector for a numeric
        ``p``, a CasADi vector for a symbolic one."""
        symbolic = isinstance(p, ca.SX | ca.MX)
        if not symbolic:
            p = np.asarray(p, dtype=float).ravel()
        par = unpack(p)
        moving = {b.velocity for b in BODIES if b.moves_at_impact}
        start = {k: v for s in self.submodels for k, v in s.initial(par).items()}
        values = [par["V0"] if st.name in moving else 0.0 for st in BODY_STATES]
        values += [start.get(st.name, 0.0) for st in self.field_states]
        return ca.vertcat(*values) if symbolic else np.array(values, dtype=float)

    def function(self, pad: str = "unilateral") -> ca.Function:
        """The model as a CasADi Function (x, h, p) -> MODEL_OUTPUTS."""
        return _model_function(self, pad)

    def flow_function(self, pad: str = "unilateral") -> ca.Function:
        """(x, h, p) -> FLOW_OUTPUTS: the gap flow and the energy terms."""
        return _flow_function(self, pad)

    def dissipation_function(self, pad: str = "unilateral") -> ca.Function:
        """(x, h, p) -> the power the gap dissipates [W] (the energy balance's quadrature:
        the damper alone, not the flow function's every output)."""
        return _dissipation_function(self, pad)

    def describe(self) -> str:
        fields = ", ".join(s.name for s in self.submodels if s.states) or "no field states"
        return f"damping law {self.law}, submodels {', '.join(self.names) or 'none'} ({fields})"


#: the paper's model: the three bodies, incompressible oil, no kinetic loss
PAPER = ShockModel()


def _entry(x, i: int):
    if isinstance(x, np.ndarray):
        return x[..., i]
    return x[i, :]


def state(x, name: str):
    """One body state of x: a column of an (N, nx) array, an entry of a CasADi vector,
    or a row of a CasADi (nx, N) matrix (the states of a chunk's samples)."""
    return _entry(x, INDEX[name])


def stroke(x):
    """Damper stroke s = x3 - x2 [m] (starts at 0)."""
    return state(x, "x3") - state(x, "x2")


def closing_speed(x):
    """Closing speed V = v3 - v2 [m/s]: the speed through the throttle."""
    return state(x, "v3") - state(x, "v2")


def pad_compression(x):
    """Pad compression d = x2 - x1 [m]: the pad is in contact while d > 0."""
    return state(x, "x2") - state(x, "x1")


# Smoothing of the cannon's stick/slip in the optimizer (pad "contact"): the
# resistance blends from min(F_n, F_r) at rest to F_r when recoiling, over
# these scales.  They only act in the first microseconds of the event.
_STICK_SPEED = 1e-3  # [m/s]
_STICK_FORCE = 1e3  # [N]


def unpack(p) -> dict:
    """Name the entries of a parameter vector (CasADi or numpy)."""
    return {name: p[i] for i, name in enumerate(PARAM_NAMES)}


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


def _variables(model: ShockModel, x, h, p: dict) -> tuple[dict, dict]:
    """What the submodels see at the states x and the gap h: the field states by name,
    the gap, the stroke, the closing speed and the law (``v``), and the values ``p`` as
    the submodels' properties change them (the heating's K at the oil's temperature)."""
    v = {st.name: model.state(x, st.name) for st in model.field_states}
    v.update(h=h, s=stroke(x), V=closing_speed(x), law=model.law)
    for sub in model.submodels:
        p = {**p, **sub.properties(v, p)}
    return v, p


def damper_model(x, h, p: dict, model: ShockModel, pad: str) -> dict:
    """The damper assembled from the submodels: its force, the chamber pressure, the
    gap flow q (volume flow over A_p), the rates of the field states, the power the gap
    dissipates, and the variables ``v`` and values ``p`` the submodels saw.

    Incompressible (the paper's assumption): q = V and the pressure is the gap's drop
    dp(V, h), the sum of its terms (eq. 46 and the submodels'); with a pressure source
    (the compressible column, :mod:`shockopt.physics.column`) the pressure comes from
    its states and the flow from inverting dp(q, h) = p.  F_DM = A_p p."""
    V = closing_speed(x)
    v, p = _variables(model, x, h, p)
    source = model.pressure_source
    if source is None:
        q, P = V, total_drop(V, v, p, model.terms)
    else:
        P = source.pressure(v, p, unilateral=pad == "unilateral")
        q = gap_flow(P, h, p, model.law, v, model.terms)
    F_DM = piston_area(p) * P
    v.update(q=q, P=P, F_DM=F_DM)
    v["dissipation"] = F_DM * V if source is None else source.dissipation(v, p)
    rates = {k: r for sub in model.submodels for k, r in sub.rates(v, p).items()}
    return {
        "F_DM": F_DM,
        "dp": P,
        "q": q,
        "V": V,
        "rates": [rates.get(st.name, 0 * V) for st in model.field_states],
        "dissipation": v["dissipation"],
        "v": v,
        "p": p,
    }


def dynamics(x, h, p: dict, model: ShockModel, pad: str):
    """The model with the throttle gap h: forces and xdot, as a dict of expressions."""
    damper = damper_model(x, h, p, model, pad)
    F_n, F_res, xdot = forces_and_motion(x, damper["F_DM"], p, pad)
    return {
        "xdot": ca.vertcat(xdot, *damper["rates"]),
        "F_n": F_n,
        "F_DM": damper["F_DM"],
        "dp": damper["dp"],
        "F_res": F_res,
        "V": damper["V"],
    }


MODEL_OUTPUTS = ("xdot", "F_n", "F_DM", "dp", "F_res", "V")
#: the gap flow q [m/s], the oil's speed in the gap u [m/s], its Reynolds number, the
#: viscous and the kinetic pressure rho0 u^2 / 2 [Pa], the local damping dF_DM/dq
#: [N s/m], the power the gap dissipates [W], the energy the oil stores [J], the column's
#: stiffness [N/m], the stroke its compression takes up [m] (with the model's modulus;
#: for incompressible oil the quasi-static estimate at TEXTBOOK_BULK_MODULUS) and the
#: jet's throttling temperature rise p / (rho0 c_p) [K]
FLOW_OUTPUTS = (
    "q",
    "u",
    "reynolds",
    "viscous",
    "kinetic",
    "damping",
    "dissipation",
    "stored",
    "stiffness",
    "compression",
    "jet_heating",
)


def _symbols(model: ShockModel, pad: str):
    """(x, h, p) symbols of a model function, once the pad and the law are checked."""
    if pad not in PAD_MODELS:
        raise ValueError(f"pad must be one of {PAD_MODELS}, got {pad!r}")
    if model.law not in DAMPING_LAWS:
        raise ValueError(f"damping law must be one of {tuple(DAMPING_LAWS)}, got {model.law!r}")
    return ca.SX.sym("x", model.nx), ca.SX.sym("h"), ca.SX.sym("p", NP)


@cache
def _model_function(model: ShockModel, pad: str) -> ca.Function:
    x, h, p = _symbols(model, pad)
    out = dynamics(x, h, unpack(p), model, pad)
    return ca.Function(
        "_".join(("shock", model.law, pad, *model.names)),
        [x, h, p],
        [out[k] for k in MODEL_OUTPUTS],
        ["x", "h", "p"],
        list(MODEL_OUTPUTS),
    )


def model_function(law: str | ShockModel, pad: str = "unilateral") -> ca.Function:
    """The model as a CasADi Function (x, h, p) -> MODEL_OUTPUTS (given a law's name:
    the paper's incompressible oil)."""
    return _model_function(_model_of(law), pad)


@cache
def _dissipation_function(model: ShockModel, pad: str) -> ca.Function:
    x, h, p = _symbols(model, pad)
    power = damper_model(x, h, unpack(p), model, pad)["dissipation"]
    return ca.Function("dissipation", [x, h, p], [power], ["x", "h", "p"], ["dissipation"])


def _local_damping(q, v: dict, p: dict, model: ShockModel):
    """d F_DM / d q = A_p d dp / d q [N s/m]: the derivative of the gap's drop."""
    qs = ca.SX.sym("q")
    slope = ca.jacobian(total_drop(qs, v, p, model.terms), qs)
    return piston_area(p) * ca.substitute(slope, qs, q)


@cache
def _flow_function(model: ShockModel, pad: str) -> ca.Function:
    x, h, p = _symbols(model, pad)
    d = damper_model(x, h, unpack(p), model, pad)
    q, P, v, par = d["q"], d["dp"], d["v"], d["p"]  # par: as the submodels set it
    source = model.pressure_source
    column = incompressible_outputs(v, par) | (source.outputs(v, par) if source else {})
    friction = tuple(t for t in model.terms if t is not KINETIC_LOSS)  # the jet's own figure
    u = gap_speed(q, h, par)
    out = [q, u, reynolds(u, h, par), total_drop(q, v, par, friction)]
    out += [par["rho0"] * u**2 / 2, _local_damping(q, v, par, model), d["dissipation"]]
    out += [column["stored"], column["stiffness"], column["compression"]]
    out += [ca.fmax(P, 0) / (par["rho0"] * par["c_oil"])]
    return ca.Function("flow", [x, h, p], out, ["x", "h", "p"], list(FLOW_OUTPUTS))


@cache
def rigid_pad_function() -> ca.Function:
    """The rigid-pad model driven by a prescribed damper force (the reverse method):
    (x, F_DM, p) -> (xdot, F_res)."""
    x = ca.SX.sym("x", PAPER.nx)
    F_DM = ca.SX.sym("F_DM")
    p = ca.SX.sym("p", NP)
    _, F_res, xdot = forces_and_motion(x, F_DM, unpack(p), "rigid")
    return ca.Function(
        "rigid_pad", [x, F_DM, p], [xdot, F_res], ["x", "F_DM", "p"], ["xdot", "F_res"]
    )


def _model_of(model: str | ShockModel) -> ShockModel:
    return model if isinstance(model, ShockModel) else ShockModel(model)


@cache
def gap_law_function(model: str | ShockModel) -> ca.Function:
    """The gap's quasi-static law, incompressible, the field states at their initial
    values: (q, P, h, p) -> (dp(q, h) [Pa], the flow q(P, h) [m/s] a pressure P drives),
    with the model's terms (a law's name: the viscous law and the kinetic loss)."""
    model = _model_of(model)
    q, P, h = ca.SX.sym("q"), ca.SX.sym("P"), ca.SX.sym("h")
    p = ca.SX.sym("p", NP)
    v, par = _variables(model, model.initial_state(p), h, unpack(p))
    out = [total_drop(q, v, par, model.terms), gap_flow(P, h, par, model.law, v, model.terms)]
    name = "_".join(("gap_law", model.law, *model.names))
    return ca.Function(name, [q, P, h, p], out, ["q", "P", "h", "p"], ["dp", "flow"])


def quasi_static_pressure(V, h, p_vec, model: str | ShockModel) -> float:
    """The chamber pressure [Pa] of a closing speed V through the gap h, incompressible."""
    return float(gap_law_function(model)(V, 0.0, h, p_vec)[0])


def gap_holding(P, V, p_vec, model: str | ShockModel, h_min: float, h_max: float) -> float:
    """The widest gap [m] in [h_min, h_max] whose quasi-static pressure at the closing
    speed V is still at least P (the pressure falls as the gap widens): bisection of
    ln h, 60 steps (to round-off over any range of gaps)."""
    lo, hi = np.log(h_min), np.log(h_max)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if quasi_static_pressure(V, np.exp(mid), p_vec, model) > P else (lo, mid)
    return float(np.exp(lo))


def pressure_speed(P, h, p_vec, model: str | ShockModel) -> float:
    """The closing speed [m/s] at which the gap h holds the pressure P, incompressible."""
    return float(gap_law_function(model)(0.0, P, h, p_vec)[1])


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
