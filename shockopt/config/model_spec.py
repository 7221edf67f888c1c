"""``model:``: the machine's values (masses, pad, fluid, geometry, recoil resistance, the
submodels beyond the paper), SI."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import (
    field_validator,
    model_validator,
)

from shockopt.config.basics import _short
from shockopt.config.fields import Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.units import to_si
from shockopt.physics.damper import DAMPING_LAWS
from shockopt.physics.parameters import PARAM_NAMES, PARAMETERS

#: the damping laws a problem may name (physics.damper.DAMPING_LAWS)
LAW_NAMES = tuple(DAMPING_LAWS)


# --------------------------------------------------------------------------- model
class OilSpec(_Strict):
    """The oil's datasheet (``model.oil``): kinematic viscosities at 40 and 100 deg C and
    the temperature at which ``model.consistency`` holds (physics/oil.py, ASTM D341).
    Default: an ISO VG 46 hydraulic oil (HM 46 datasheets: 46 and 6.8 mm^2/s)."""

    viscosity_40C: Q("m**2/s", gt=0) = 46e-6
    viscosity_100C: Q("m**2/s", gt=0) = 6.8e-6
    reference_temperature: Temperature = 313.15

    @model_validator(mode="after")
    def _falls_with_temperature(self):
        if not self.viscosity_40C > self.viscosity_100C >= 2e-6:
            raise ValueError(
                "viscosity_100C: must be below viscosity_40C and at least 2 mm^2/s (the "
                f"range of ASTM D341's equation), got {self.viscosity_40C * 1e6:g} and "
                f"{self.viscosity_100C * 1e6:g} mm^2/s"
            )
        return self


class ModelSpec(_Strict):
    """Physical parameters; defaults are the reference values of model.md."""

    impact_velocity: Q("m/s", gt=0) = 15.0  # V0, paper 5.1
    recoil_mass: Q("kg", gt=0) = 2500.0  # m_C, assumption
    moving_mass: Q("kg", gt=0) = 500.0  # m_v, assumption (split of 6900 kg)
    fixed_mass: Q("kg", gt=0) = 6400.0  # m_f, assumption
    pad_stiffness: Q("N/m", gt=0) = 5e8  # k_p, assumption
    pad_damping: Q("N*s/m", ge=0) = 2e4  # c_p, assumption
    consistency: Any = 0.55  # K [Pa s^n] (the paper's eta), paper 5.5
    flow_index: Q("", gt=0, le=2) = 0.9  # n, paper 5.5
    land_length: Q("m", gt=0) = 0.1  # L, paper 5.5
    cylinder_radius: Q("m", gt=0) = 0.218  # R_c, paper 2.2 (436 mm bore)
    rod_radius: Q("m", gt=0) = 0.155  # r_rod, assumption (310 mm moving block)
    gap_radius: Q("m", gt=0) = 0.155  # R_p, assumption
    damping_law: Literal[LAW_NAMES] = "paper"  # paper: eq. (45) as printed
    recuperator_force: Q("N", ge=0) = 5e4  # eq. (5)
    recuperator_length: Q("m", gt=0) = 2.15  # eq. (5)
    recuperator_exponent: Q("", ge=0) = 1.3  # eq. (5)
    brake_coefficient: Q("N*s/m", ge=0) = 1580.0  # eq. (8)
    friction: Q("N", ge=0) = 10500.0  # eq. (9), firing angle 0
    recoil_length: Q("m", gt=0) = 1.0  # admissible recoil travel, assumption
    speed_smoothing: Q("m/s", gt=0, le=0.1) = 1e-3  # v_eps of the smooth V^n
    # beyond the paper (docs/model.md, "Beyond the paper"): the gap jet's kinetic loss
    # (entrance ~0.5 + exit ~1.0; 0 = the paper), the compressible oil column (no bulk
    # modulus: incompressible, the paper), the oil's density and heat for the heating
    kinetic_loss: Q("", ge=0, le=10) = 0.0  # zeta
    bulk_modulus: Q("Pa", gt=0) | None = None  # beta0, the tangent modulus at 0 bar
    bulk_modulus_slope: Q("", gt=1, le=20) = 7.0  # k = d beta / d p
    oil_column: Q("m", gt=0) = 0.12  # the oil column's length at stroke 0
    oil_density: Q("kg/m^3", gt=0) = 870.0  # rho0
    oil_specific_heat: Q("J/(kg*K)", gt=0) = 1900.0  # c_p
    # the oil's temperature: with it, K follows the oil law (physics/oil.py) from
    # consistency at oil.reference_temperature; without it, K is consistency
    oil_temperature: Temperature | None = None
    oil: OilSpec = OilSpec()

    @field_validator("consistency", mode="before")
    @classmethod
    def _consistency_number(cls, v):
        if isinstance(v, bool) or not isinstance(v, int | float | str):
            raise ValueError(f"expected a number (Pa*s^n) or a quantity string, got {_short(v)}")
        return v

    @model_validator(mode="after")
    def _physical(self):
        n = self.flow_index
        try:
            K = to_si(self.consistency, f"Pa*s**{n:g}")
        except ValueError as e:
            raise ValueError(f"consistency: {e} (flow_index n = {n:g})") from None
        if K <= 0:
            raise ValueError(f"consistency: must be > 0 Pa*s^n, got {K:g}")
        object.__setattr__(self, "consistency", K)
        if self.rod_radius >= self.cylinder_radius:
            raise ValueError(
                f"rod_radius: must be smaller than cylinder_radius "
                f"({self.cylinder_radius:g} m), got {self.rod_radius:g} m"
            )
        if self.gap_radius >= self.cylinder_radius:
            raise ValueError(
                f"gap_radius: the orifice bore must lie inside the cylinder: smaller than "
                f"cylinder_radius ({self.cylinder_radius:g} m), got {self.gap_radius:g} m"
            )
        if self.recoil_length >= self.recuperator_length:
            raise ValueError(
                f"recoil_length: must be smaller than recuperator_length "
                f"({self.recuperator_length:g} m), got {self.recoil_length:g} m"
            )
        return self

    def param_vector(self, **override) -> np.ndarray:
        """The parameter vector p (SI), in :data:`PARAM_NAMES` order; ``override`` by
        symbol, e.g. ``param_vector(m_v=119.0, m_f=6781.0)``."""
        v = {p.symbol: getattr(self, p.key) for p in PARAMETERS if p.symbol is not None}
        v["K"] = self.effective_consistency
        v["beta0"] = self.bulk_modulus or 0.0  # unused by an incompressible model
        unknown = set(override) - set(v)
        if unknown:
            raise KeyError(f"not parameter symbols: {sorted(unknown)}; see PARAM_NAMES")
        v.update(override)
        return np.array([v[k] for k in PARAM_NAMES], dtype=float)

    @property
    def shock(self):
        """The submodels (:class:`shockopt.physics.model.ShockModel`) these values use."""
        from shockopt.physics.model import ShockModel

        return ShockModel(self.damping_law, self.bulk_modulus is not None)

    @property
    def is_paper(self) -> bool:
        """The paper's idealized damper: no kinetic loss, incompressible oil."""
        return self.kinetic_loss == 0 and self.bulk_modulus is None

    def describe_submodels(self) -> str:
        """One line: which effects beyond the paper the model has, with their values."""
        if self.is_paper:
            return (
                "the paper's idealized damper (laminar, viscous, incompressible oil; no "
                "kinetic loss)"
            )
        zeta = self.kinetic_loss
        parts = [f"kinetic loss zeta = {zeta:g}" if zeta else "no kinetic loss"]
        if self.bulk_modulus is None:
            parts.append("incompressible oil")
        else:
            parts.append(
                f"compressible oil column (beta0 = {self.bulk_modulus * 1e-9:.4g} GPa, slope "
                f"{self.bulk_modulus_slope:g}, {self.oil_column * 1e3:.4g} mm at stroke 0)"
            )
        return "beyond the paper: " + ", ".join(parts)

    @property
    def shock_mass(self) -> float:
        return self.moving_mass + self.fixed_mass

    @property
    def effective_consistency(self) -> float:
        """K [Pa s^n] at the oil's temperature (``consistency`` without one)."""
        if self.oil_temperature is None:
            return self.consistency
        from shockopt.physics.oil import consistency_at

        o = self.oil
        return float(
            consistency_at(
                self.oil_temperature,
                self.consistency,
                o.reference_temperature,
                o.viscosity_40C,
                o.viscosity_100C,
            )
        )
