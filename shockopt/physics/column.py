"""The compressible oil column: a spring of oil in series with the gap (model.md,
"Compressible oil column").

``model.bulk_modulus`` beta0 (tangent modulus at zero pressure), ``bulk_modulus_slope``
k (d beta / d p), ``oil_column`` (the column's length at stroke 0) and ``oil_density``
rho0.  One state z (:data:`shockopt.physics.states.COLUMN_STATE`): the chamber holds the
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

import casadi as ca

from shockopt.physics.damper import piston_area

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
