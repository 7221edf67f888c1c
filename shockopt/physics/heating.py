"""The oil's heating within a shot (``model.heating: true``): the oil temperature T as a
state of the column, adiabatic within the shot (docs/model.md, "Heating").

The power the gap dissipates (A_p q dp, or the column's enthalpy flow) heats the
column's oil, of mass rho0 A_p ``oil_column`` and specific heat ``oil_specific_heat``:

    dT/dt = dissipation / (rho0 A_p column c_p),    T(0) = model.oil_temperature

(the oil's reference temperature without one), so that the heat in the oil is the
energy the gap dissipated, exactly.  The gap's consistency follows T by the oil's
Walther law (:mod:`shockopt.physics.oil`, ASTM D341) at the mixed column's value:

    K(T) = K(T0) nu(T) / nu(T0),   log10 log10(nu + 0.7) = A - B log10 T.

The mixed column's T, not the column's T plus the jet's throttling rise p / (rho0
c_p): the oil enters the land at the column's temperature and heats along it, and
the viscous drop is set by the whole land; the jet's value would over-correct at the
land's entry and make the pressure an implicit function of itself.  The adequacy
figures still report the jet's rise, and warn when half of it changes K by over 10 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from shockopt.physics.damper import piston_area
from shockopt.physics.oil import kinematic_viscosity, walther, walther_coefficients
from shockopt.physics.states import State
from shockopt.physics.submodel import Submodel

OIL_TEMPERATURE = State("oil_temperature", "oil temperature of the column", "K", 100.0)
#: a change of the consistency that heating may make unnoticed (the adequacy warning)
CONSISTENCY_CHANGE = 0.1


def heat_capacity(p: dict):
    """rho0 A_p column c_p [J/K]: the oil column that takes up a shot's heat."""
    return p["rho0"] * piston_area(p) * p["l_oil"] * p["c_oil"]


def walther_viscosity(T, p: dict):
    """nu(T) [mm^2/s] by the Walther coefficients of the parameter vector."""
    return walther(T, p["W_A"], p["W_B"], ca.log10)


def start_temperature(machine) -> float:
    """T0 [K]: model.oil_temperature, else the temperature the consistency holds at."""
    t = machine.oil_temperature
    return t if t is not None else machine.oil.reference_temperature


def consistency_drop(machine, rise: float) -> float:
    """The fraction by which the oil's consistency falls when it warms by ``rise`` K
    from its starting temperature."""
    o, T0 = machine.oil, start_temperature(machine)
    nu = [kinematic_viscosity(T, o.viscosity_40C, o.viscosity_100C) for T in (T0, T0 + rise)]
    return float(1 - nu[1] / nu[0])


@dataclass(frozen=True)
class Heating(Submodel):
    """The column's oil temperature, heated by the gap, lowering the consistency."""

    name: str = "heating"
    states: tuple = (OIL_TEMPERATURE,)
    keys: tuple = ("oil_column", "oil_specific_heat")
    switch: str = "heating"
    derived_symbols: tuple = ("T_oil", "W_A", "W_B")

    def describe(self, machine) -> str:
        return (
            f"oil heating (adiabatic column from {start_temperature(machine) - 273.15:.4g} "
            "degC, consistency by the Walther law)"
        )

    def derived(self, machine) -> dict:
        o = machine.oil
        A, B = walther_coefficients(o.viscosity_40C, o.viscosity_100C)
        return {"T_oil": start_temperature(machine), "W_A": A, "W_B": B}

    def initial(self, p: dict) -> dict:
        return {"oil_temperature": p["T_oil"]}

    def properties(self, v: dict, p: dict) -> dict:
        ratio = walther_viscosity(v["oil_temperature"], p) / walther_viscosity(p["T_oil"], p)
        return {"K": p["K"] * ratio}

    def rates(self, v: dict, p: dict) -> dict:
        return {"oil_temperature": v["dissipation"] / heat_capacity(p)}

    def end_figures(self, x, model, p) -> dict:
        T = np.asarray(x)[:, model.index["oil_temperature"]]
        return {"oil_temperature_rise_K": float(T[-1] - T[0])}

    def warnings(self, problem, a: dict) -> list[str]:
        m, out = problem.model, []
        jet = consistency_drop(m, a["max_throttling_temperature_rise_K"] / 2)
        if jet > CONSISTENCY_CHANGE:
            held = (
                "the model heats the mixed column, not the oil along the land"
                if self.active(m)
                else "the model keeps the oil's viscosity at its temperature "
                "(model.heating: true heats the column)"
            )
            out.append(
                f"throttling heats the oil by up to {a['max_throttling_temperature_rise_K']:.3g}"
                f" K as it passes the gap (p / rho c_p); halfway along the land its consistency "
                f"would be {jet * 100:.3g} % lower (over {CONSISTENCY_CHANGE * 100:g} %): {held}"
            )
        shot = consistency_drop(m, a["mean_temperature_rise_K"])
        if shot > CONSISTENCY_CHANGE:
            out.append(
                f"each shot heats the oil column by {a['mean_temperature_rise_K']:.3g} K on "
                f"average ({a['dissipated_energy_J'] * 1e-3:.4g} kJ dissipated): without "
                f"cooling, the next shot's consistency is {shot * 100:.3g} % lower (over "
                f"{CONSISTENCY_CHANGE * 100:g} %; give each shot's model.oil_temperature)"
            )
        return out


HEATING = Heating()
