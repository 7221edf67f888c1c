"""The compressible oil column: a spring of oil in series with the gap (model.md,
"Compressible oil column").

``model.bulk_modulus`` beta0 (tangent modulus at zero pressure), ``bulk_modulus_slope``
k (d beta / d p), ``oil_column`` (the column's length at stroke 0) and ``oil_density``
rho0.  One state z (:data:`COLUMN_STATE`, the submodel :data:`COLUMN`): the chamber holds the
oil mass rho0 A_p (column - z) in the volume A_p (column - s), so that

    rho / rho0 = (column - z) / (column - s) = (1 + k p / beta0)^(1/k)
    p = beta0 / k [((column - z) / (column - s))^k - 1]     (p >= 0; 0 while z >= s)
    dz/dt = rho(p) / rho0 q,   with dp(q, h) = p             (the gap flow, damper.py)
    F_DM = A_p p.

For beta0 -> infinity this is the paper's model (z = s, q = V).  The oil stores the
energy rho0 A_p (column - z) e(r) of its compression, e the work p / rho^2 d rho per mass:

    e(r) = beta0 / (k rho0) [(r^(k-1) - 1) / (k - 1) + 1 / r - 1],   r = rho / rho0,

and the gap dissipates the enthalpy of the oil leaving, A_p q (p + rho e) per second, so
F_DM V = d/dt (stored) + dissipated: the energy balance of the simulator holds both.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from shockopt.physics.damper import piston_area
from shockopt.physics.states import State
from shockopt.physics.submodel import Submodel

#: the oil column's state z: the oil that has left the chamber, as a column length
#: (the chamber holds the mass rho0 A_p (column - z)); model.md, "Compressible oil column"
COLUMN_STATE = State("z", "oil drained from the chamber (column length)", "m", 0.1)

#: the bulk modulus the adequacy figures take for an incompressible model: a mineral
#: hydraulic oil's tangent modulus near 0 bar, 1.4-1.8 GPa (model.md)
TEXTBOOK_BULK_MODULUS = 1.6e9
#: the column's time constant over the target's rise time that matters
TIME_CONSTANT = 0.1

#: the smallest chamber length [m] the pressure law is evaluated at (an optimizer's
#: iterate may pass the column's end; a design's stroke limit keeps it far away)
_MIN_CHAMBER = 1e-4


def density_ratio(z, s, p: dict):
    """rho / rho0 = (column - z) / (column - s): the chamber's oil mass over its volume."""
    col = p["l_oil"]
    return (col - z) / ca.fmax(col - s, _MIN_CHAMBER)


def pressure(z, s, p: dict, unilateral: bool):
    """The chamber pressure [Pa] of the compressed column (Murnaghan's law in p).

    ``unilateral`` (the simulator): never below 0, the oil does not carry tension (it
    cavitates while z >= s); otherwise the smooth law itself (the transcriptions)."""
    k = p["k_beta"]
    P = p["beta0"] / k * (density_ratio(z, s, p) ** k - 1)
    return ca.fmax(P, 0) if unilateral else P


def drain_rate(q, z, s, p: dict):
    """dz/dt = rho(p) / rho0 q: the oil mass leaving through the gap, as column length."""
    return density_ratio(z, s, p) * q


def compression_energy(r, p: dict):
    """e(r) [J/kg]: the work of compressing the oil from rho0 to r rho0 (0 for r <= 1)."""
    k = p["k_beta"]
    r = ca.fmax(r, 1)
    return p["beta0"] / (k * p["rho0"]) * ((r ** (k - 1) - 1) / (k - 1) + 1 / r - 1)


def stored_energy(z, s, p: dict):
    """The energy stored in the compressed chamber oil [J]."""
    mass = p["rho0"] * piston_area(p) * (p["l_oil"] - z)
    return mass * compression_energy(density_ratio(z, s, p), p)


def dissipation(q, P, z, s, p: dict):
    """The power the gap dissipates [W]: the enthalpy flow A_p q (p + rho e) of the oil
    leaving the chamber (throttled to the outlet, where p = 0)."""
    r = density_ratio(z, s, p)
    return piston_area(p) * q * (P + p["rho0"] * r * compression_energy(r, p))


def stiffness(P, s, p: dict):
    """The column's stiffness beta(p) A_p / (column - s) [N/m], beta(p) = beta0 + k p."""
    return (p["beta0"] + p["k_beta"] * P) * piston_area(p) / ca.fmax(p["l_oil"] - s, _MIN_CHAMBER)


def quasi_static_compression(P, s, p: dict):
    """The stroke s - z [m] the column's compression takes up at the pressure P: the
    chamber of length column - s holds the oil of a column r (column - s) long at rest,
    r = rho(P) / rho0 (the state's own s - z when the column is modelled)."""
    k = p["k_beta"]
    r = (1 + k * ca.fmax(P, 0) / p["beta0"]) ** (1 / k)
    return (p["l_oil"] - s) * (r - 1)


@dataclass(frozen=True)
class Column(Submodel):
    """The compressible oil column (``model.bulk_modulus`` given): the chamber pressure
    from its state z and the stroke; the gap passes the flow that pressure drives."""

    name: str = "compressible_column"
    states: tuple = (COLUMN_STATE,)
    keys: tuple = ("bulk_modulus", "bulk_modulus_slope", "oil_column")

    def active(self, machine) -> bool:
        return machine.bulk_modulus is not None

    def describe(self, machine) -> str:
        return (
            f"compressible oil column (beta0 = {machine.bulk_modulus * 1e-9:.4g} GPa, slope "
            f"{machine.bulk_modulus_slope:g}, {machine.oil_column * 1e3:.4g} mm at stroke 0)"
        )

    def how(self) -> str:
        return "give model.bulk_modulus to model the oil column"

    def pressure(self, v: dict, p: dict, unilateral: bool):
        return pressure(v["z"], v["s"], p, unilateral)

    def dissipation(self, v: dict, p: dict):
        return dissipation(v["q"], v["P"], v["z"], v["s"], p)

    def rates(self, v: dict, p: dict) -> dict:
        return {"z": drain_rate(v["q"], v["z"], v["s"], p)}

    def outputs(self, v: dict, p: dict) -> dict:
        z, s = v["z"], v["s"]
        return {
            "stored": stored_energy(z, s, p),
            "stiffness": stiffness(v["P"], s, p),
            "compression": s - z,
        }

    def warnings(self, problem, a: dict) -> list[str]:
        rise = problem.curve.time_to_peak
        tau = a["compressibility_time_constant_s"]
        if problem.model.bulk_modulus is not None or tau <= TIME_CONSTANT * rise:
            return []
        return [
            f"the oil column's time constant {tau * 1e3:.3g} ms is {tau / rise * 100:.3g} % of "
            f"the target's {rise * 1e3:.3g} ms rise (it matters above {TIME_CONSTANT * 100:g} %) "
            f"and its compression takes up about {a['stroke_taken_by_compression_m'] * 1e3:.3g} "
            f"mm of stroke (at {TEXTBOOK_BULK_MODULUS * 1e-9:g} GPa): the model's oil is "
            "incompressible (set model.bulk_modulus and model.oil_column)"
        ]


def incompressible_outputs(v: dict, p: dict) -> dict:
    """The column's figures for an incompressible model: no stored energy, and the
    stiffness and compression the problem's modulus (an estimate), else the
    textbook's, would give."""
    given = ca.if_else(p["beta0"] > 0, p["beta0"], TEXTBOOK_BULK_MODULUS)
    textbook = {**p, "beta0": given}
    return {
        "stored": 0 * v["q"],
        "stiffness": stiffness(v["P"], v["s"], textbook),
        "compression": quasi_static_compression(v["P"], v["s"], textbook),
    }


COLUMN = Column()
