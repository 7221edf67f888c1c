"""The building blocks of the problem-file schema (config/schema.py) and of its
``tolerances:`` block (config/tolerances.py): a strict, frozen model, a quantity field
and a temperature field."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from shockopt.config.units import to_kelvin, to_si


class StrictModel(BaseModel):
    """Unknown keys are refused; validated values do not change."""

    model_config = ConfigDict(extra="forbid", frozen=True)


#: the largest impact velocity a problem may give [m/s]: a drop or gas-gun launcher of a
#: multi-tonne impactor reaches tens of m/s (the paper's 15 m/s)
MAX_IMPACT_VELOCITY = 100.0
#: the smallest gap a problem may give [m]: below a lathe's micrometre the damper is
#: locked and the event cannot be simulated in any time
MIN_GAP = 1e-6


def Q(unit: str, **limits):
    """A float field given in SI or as a quantity string convertible to ``unit``."""
    return Annotated[float, BeforeValidator(lambda v: to_si(v, unit)), Field(**limits)]


#: a temperature field: a number (K) or a string with its unit ("40 degC")
Temperature = Annotated[float, BeforeValidator(to_kelvin)]
