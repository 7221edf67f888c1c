"""The oil's consistency against its temperature (``model.oil_temperature``).

Walther's equation as standardised in ASTM D341 ("Standard Practice for Viscosity-
Temperature Equations and Charts for Liquid Petroleum or Hydrocarbon Products"):

    log10(log10(nu + 0.7)) = A - B log10(T),   nu in mm^2/s (cSt), T in K,

with A and B from two datasheet viscosities (``model.oil``: at 40 and 100 deg C, as
an oil's datasheet gives them; D341's constant 0.7 holds for nu >= 2 mm^2/s).

The power-law consistency K of the damping law is taken to scale with the kinematic
viscosity at a constant flow index n and density (assumption: the datasheet gives the
Newtonian viscosity only, and the density changes by about 0.07 %/K):

    K(T) = K_ref nu(T) / nu(T_ref),

K_ref being ``model.consistency`` at ``model.oil.reference_temperature``.
"""

from __future__ import annotations

import numpy as np

WALTHER_C = 0.7  # mm^2/s, ASTM D341 for nu >= 2 mm^2/s
T40, T100 = 313.15, 373.15  # K: the datasheet temperatures


def walther_coefficients(nu40: float, nu100: float) -> tuple[float, float]:
    """(A, B) of log10 log10(nu + 0.7) = A - B log10 T from the viscosities [m^2/s]
    at 40 and 100 deg C."""
    w40, w100 = (np.log10(np.log10(nu * 1e6 + WALTHER_C)) for nu in (nu40, nu100))
    B = (w40 - w100) / (np.log10(T100) - np.log10(T40))
    return float(w40 + B * np.log10(T40)), float(B)


def walther(T, A, B, log10=np.log10):
    """nu(T) [mm^2/s] of Walther's equation with the coefficients (A, B); ``log10``:
    casadi.log10 for a CasADi temperature (the heating submodel's)."""
    return 10.0 ** (10.0 ** (A - B * log10(T))) - WALTHER_C


def kinematic_viscosity(T, nu40: float, nu100: float):
    """nu(T) [m^2/s] by Walther's equation through the two datasheet points."""
    return walther(T, *walther_coefficients(nu40, nu100)) * 1e-6


def consistency_at(T, K_ref: float, T_ref: float, nu40: float, nu100: float):
    """K(T) = K_ref nu(T) / nu(T_ref) [Pa s^n]."""
    return K_ref * kinematic_viscosity(T, nu40, nu100) / kinematic_viscosity(T_ref, nu40, nu100)
