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


def Q(unit: str, **limits):
    """A float field given in SI or as a quantity string convertible to ``unit``."""
    return Annotated[float, BeforeValidator(lambda v: to_si(v, unit)), Field(**limits)]


#: a temperature field: a number (K) or a string with its unit ("40 degC")
Temperature = Annotated[float, BeforeValidator(to_kelvin)]
