"""The machine's values (``model:``, SI): one field per row of the parameter table
(:data:`~shockopt.physics.parameters.PARAMETERS`), the damping law and the oil."""

from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass

import numpy as np

from shockopt.physics.parameters import PARAM_NAMES, PARAMETERS
from shockopt.physics.submodels import registered, switches


@dataclass(frozen=True)
class Oil:
    """The oil's datasheet: kinematic viscosities at 40 and 100 deg C [m^2/s] and the
    temperature [K] at which the consistency holds (physics/oil.py, ASTM D341)."""

    viscosity_40C: float
    viscosity_100C: float
    reference_temperature: float


class MachineValues:
    """What follows from the machine's values; shared by the domain's :class:`Machine`
    and the file grammar's ``ModelSpec``, which read the same names."""

    def param_vector(self, **override) -> np.ndarray:
        """The parameter vector p (SI), in :data:`PARAM_NAMES` order; ``override`` by
        symbol, e.g. ``param_vector(m_v=119.0, m_f=6781.0)``."""
        v = {p.symbol: getattr(self, p.key) for p in PARAMETERS if p.symbol is not None}
        v["K"] = self.effective_consistency
        v["beta0"] = self.bulk_modulus or 0.0  # unused by an incompressible model
        for sub in registered():  # what the submodels derive (the oil's Walther law)
            v.update(sub.derived(self))
        unknown = set(override) - set(v)
        if unknown:
            raise KeyError(f"not parameter symbols: {sorted(unknown)}; see PARAM_NAMES")
        v.update(override)
        return np.array([v[k] for k in PARAM_NAMES], dtype=float)

    @property
    def shock(self):
        """The submodels (:class:`shockopt.physics.model.ShockModel`) these values use."""
        from shockopt.physics.model import ShockModel

        return ShockModel.of(self)

    @property
    def idealized(self) -> bool:
        """The paper's idealized damper: each active submodel is the paper's with these
        values (no kinetic loss, incompressible oil, no heating, laminar)."""
        return all(s.idealized(self) for s in self.shock.submodels)

    def describe_submodels(self) -> str:
        """One line: which effects beyond the paper the model has, with their values."""
        if self.idealized:
            return (
                "the paper's idealized damper (laminar, viscous, incompressible oil; no "
                "kinetic loss)"
            )
        parts = [s.describe(self) for s in self.shock.submodels]
        if not self.shock.pressure_source:
            parts.append("incompressible oil")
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


Machine = make_dataclass(
    "Machine",
    [(p.key, float | None) for p in PARAMETERS]
    + [("damping_law", str), ("oil_temperature", float | None), ("oil", Oil)]
    # the submodels' switches (model.heating, model.turbulent_gap)
    + [(name, bool, field(default=False)) for name in switches()]
    # the keys the problem file gave (problem.json marks them), not a value of the machine
    + [("given", frozenset, field(default=frozenset(), compare=False, repr=False))],
    bases=(MachineValues,),
    frozen=True,
)
Machine.__module__ = __name__
Machine.__doc__ = """The machine's values, SI: one field per parameter-table row (``None``:
the bulk modulus of an incompressible oil), the damping law, the oil's temperature [K]
(``None``: the consistency as given) and its datasheet (:class:`Oil`), and the submodels'
switches (:func:`shockopt.physics.submodels.switches`)."""
