"""``scenarios:``: operating cases, as a grid of factors or written out."""

from __future__ import annotations

import itertools
from typing import Annotated, Any

from pydantic import (
    Field,
    field_validator,
)

from shockopt.config.basics import Real
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.model_spec import ModelSpec
from shockopt.config.target_spec import TargetSpec
from shockopt.domain.problem import scenario_changes
from shockopt.physics.parameters import BY_KEY, PARAMETERS

# ----------------------------------------------------------------------- scenarios
#: model values a scenario may change (numbers; the damping law is the problem's)
SCENARIO_KEYS = tuple(p.key for p in PARAMETERS)
CASE_KEYS = (*SCENARIO_KEYS, "oil_temperature")  # a case may set a temperature
MAX_SCENARIOS = 50


class ScenarioCase(_Strict):
    """One operating case: model values that differ from the problem's, its own target."""

    name: Annotated[str, Field(min_length=1, max_length=40, pattern=r"^[^\x00-\x1f]+$")]
    weight: Real = Field(1.0, gt=0)  # for design.robust: mean
    model: dict[str, Any] = Field(default_factory=dict)
    target: TargetSpec | None = None

    @field_validator("model", mode="before")
    @classmethod
    def _keys(cls, v):
        if not isinstance(v, dict):
            raise ValueError("must be a mapping of model values, e.g. {consistency: 0.6}")
        for k in v:
            if k not in CASE_KEYS:
                raise ValueError(f"{k}: not a model value; allowed: {', '.join(CASE_KEYS)}")
        return v


class ScenariosSpec(_Strict):
    """``grid``: every combination of factors on the problem's model values, e.g.
    ``{consistency: [0.9, 1.0, 1.1], pad_stiffness: [0.9, 1.0, 1.1]}`` (nine
    scenarios); ``cases``: scenarios written out.  Both may be given."""

    grid: dict[str, list[Annotated[Real, Field(gt=0)]]] = Field(default_factory=dict)
    cases: list[ScenarioCase] = Field(default_factory=list)

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        for k, factors in v.items():
            if k not in SCENARIO_KEYS:
                raise ValueError(f"{k}: not a model value; allowed: {', '.join(SCENARIO_KEYS)}")
            if not factors or len(set(factors)) != len(factors):
                raise ValueError(f"{k}: need a list of distinct factors, got {factors}")
        return v

    def recipes(self) -> list[tuple[str, float, dict, dict, Any]]:
        """(name, weight, factors on the model's values, values set outright, target or
        None) of every scenario: a grid's combinations, then the cases."""
        out = []
        keys = list(self.grid)
        for combo in itertools.product(*(self.grid[k] for k in keys)) if keys else []:
            pairs = list(zip(keys, combo, strict=True))
            name = " ".join(f"{BY_KEY[k].symbol or k} x{f:g}" for k, f in pairs)
            out.append((name, 1.0, dict(pairs), {}, None))
        out += [(c.name, c.weight, {}, dict(c.model), c.target) for c in self.cases]
        return out

    def expand(self, model: ModelSpec) -> list[tuple[str, float, dict, Any]]:
        """(name, weight, model changes, target or None) of every scenario."""
        return [
            (name, weight, scenario_changes(model, factors, values), target)
            for name, weight, factors, values, target in self.recipes()
        ]
