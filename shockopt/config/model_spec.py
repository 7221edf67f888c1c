"""``model:``: the machine's values (masses, pad, fluid, geometry, recoil resistance, the
submodels beyond the paper), SI."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import (
    StrictBool,
    field_validator,
    model_validator,
)

from shockopt.config.basics import _short
from shockopt.config.fields import MAX_IMPACT_VELOCITY, Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.units import to_si
from shockopt.domain.machine import MachineValues
from shockopt.physics.damper import DAMPING_LAWS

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


class ModelSpec(MachineValues, _Strict):
    """Physical parameters; defaults are the reference values of model.md."""

    # V0, paper 5.1; at most MAX_IMPACT_VELOCITY: beyond any launcher of a shock simulator
    impact_velocity: Q("m/s", gt=0, le=MAX_IMPACT_VELOCITY) = 15.0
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
    # the submodels' switches (physics/submodels.py, docs/model.md): the oil's heating
    # within the shot, Blasius' turbulent friction in the gap
    heating: StrictBool = False
    turbulent_gap: StrictBool = False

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
