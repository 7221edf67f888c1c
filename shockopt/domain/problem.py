"""The design problem: the machine, the target curve, the design's bounds and limits, the
solver's and the simulation's settings, the scenarios a shared part must hold and the
acceptance it is judged by; frozen, SI.  Built from a problem file by
:meth:`Problem.to_domain <shockopt.config.schema.Problem.to_domain>`."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

from shockopt.domain.machine import Machine
from shockopt.domain.settings import DesignSettings, SimulationSettings, SolverSettings
from shockopt.physics.targets import TargetCurve

#: a part as machined, without an error (offset, waviness amplitude, wavenumber, phase)
NO_ERROR = (0.0, 0.0, 0.0, 0.0)


class Scenario(NamedTuple):
    """One scenario of a shared part, as the file gives it: factors on the problem's model
    values (a grid's), values set outright (a case's, or a yield design's sample), its own
    target curve and record (or None), and the part's machining error in it."""

    name: str
    weight: float
    factors: dict
    values: dict
    curve: TargetCurve | None = None
    target: dict | None = None
    error: tuple = NO_ERROR


class GivenGap(NamedTuple):
    """The problem file's ``gap:`` (for ``shockopt simulate``): its mode (constant,
    schedule h(t) or profile h(s)), the constant gap [m] or the table's rows (SI)."""

    mode: str
    constant: float | None
    table: Any


class Case(NamedTuple):
    """One scenario of a part: its name, weight and problem (with the scenario's values),
    and the part's machining error in it (:class:`~shockopt.simulation.simulate.Gap`)."""

    name: str
    weight: float
    problem: Any
    error: tuple = NO_ERROR


def scenario_changes(model, factors: dict, values: dict) -> dict:
    """A scenario's model values (SI) that differ from ``model``'s: ``factors`` on its
    values (a grid's), ``values`` set outright (a case's, a sample's)."""
    return {k: getattr(model, k) * f for k, f in factors.items()} | values


def as_domain(problem) -> DesignProblem:
    """The design problem of a validated problem file (``Problem.to_domain()``), or the
    design problem itself: what ``api`` and ``jobs`` hand to the inner layers."""
    return problem if isinstance(problem, DesignProblem) else problem.to_domain()


@dataclass(frozen=True, eq=False)
class DesignProblem:
    """One design problem, SI.  ``target`` is the target's record (its kind and values,
    problem.json); ``gap`` the file's :class:`GivenGap` or None;
    ``scenarios`` the shared part's (empty: one operating point); ``acceptance`` the
    criteria's bounds (``tolerances.acceptance``, else its defaults) and
    ``acceptance_given`` whether the file gave them; ``scatter``
    the tolerances' seed and inputs a yield design sampled; ``files`` the problem file
    and the files it names."""

    name: str
    model: Machine
    curve: TargetCurve
    target: dict
    design: DesignSettings
    solver: SolverSettings
    simulation: SimulationSettings
    gap: GivenGap | None = None
    scenarios: tuple[Scenario, ...] = ()
    acceptance: dict = field(default_factory=dict)
    acceptance_given: bool = False
    scatter: dict | None = None
    description: str = ""
    source: str = "<built-in reference problem>"
    files: tuple[str, ...] = field(default=())

    @property
    def shared(self) -> bool:
        """One part for several scenarios: a ``scenarios:`` block, or a yield design's
        samples of the tolerances (``design.robust: yield``)."""
        return bool(self.scenarios)

    def scenario_list(self) -> list[Case]:
        """Every scenario as a :class:`Case` whose problem has its values (grid factors on
        this problem's values, a case's or a sample's set outright); without scenarios,
        the problem itself as 'nominal'."""
        if not self.scenarios:
            return [Case("nominal", 1.0, self)]
        out = []
        for sc in self.scenarios:
            pr = self.with_model(**self.changes_of(sc)).nominal()
            if sc.curve is not None:
                pr = replace(pr, curve=sc.curve, target=sc.target)
            out.append(Case(sc.name, sc.weight, pr, sc.error))
        return out

    def changes_of(self, sc: Scenario) -> dict:
        """A scenario's model values (SI) that differ from this problem's."""
        return scenario_changes(self.model, sc.factors, sc.values)

    def nominal(self) -> DesignProblem:
        """The problem with its own values alone (without its scenarios)."""
        robust = "worst" if self.design.robust == "yield" else self.design.robust
        return replace(self, scenarios=(), design=replace(self.design, per_shot=(), robust=robust))

    def with_model(self, **changes) -> DesignProblem:
        """A copy with some model values replaced (SI)."""
        return replace(self, model=replace(self.model, **changes)) if changes else self

    def with_design(self, **changes) -> DesignProblem:
        return replace(self, design=replace(self.design, **changes))

    def with_solver(self, **changes) -> DesignProblem:
        return replace(self, solver=replace(self.solver, **changes))

    def with_simulation(self, **changes) -> DesignProblem:
        return replace(self, simulation=replace(self.simulation, **changes))
