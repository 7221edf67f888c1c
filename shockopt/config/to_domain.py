"""A validated problem file (:class:`~shockopt.config.schema.Problem`) as the design
problem the inner layers read (:class:`~shockopt.domain.problem.DesignProblem`): the one
place the file grammar turns into frozen SI values."""

from __future__ import annotations

from pathlib import Path

from shockopt.config.tolerances import Acceptance
from shockopt.domain.machine import Machine, Oil
from shockopt.domain.problem import DesignProblem, GivenGap, Scenario
from shockopt.domain.settings import Bounds, DesignSettings, SimulationSettings, SolverSettings
from shockopt.physics.parameters import PARAMETERS
from shockopt.physics.submodels import switches


def machine_of(m) -> Machine:
    """``model:`` (a ModelSpec) as the machine's values."""
    return Machine(
        **{p.key: getattr(m, p.key) for p in PARAMETERS},
        damping_law=m.damping_law,
        oil_temperature=m.oil_temperature,
        oil=Oil(**m.oil.model_dump()),
        **{name: getattr(m, name) for name in switches()},
        given=frozenset(m.model_fields_set),
    )


def _settings(cls, spec, **override):
    return cls(**{k: getattr(spec, k) for k in type(spec).model_fields} | override)


def domain_of(problem) -> DesignProblem:
    """The design problem of a validated problem file."""
    p, d = problem, problem.design
    design = _settings(
        DesignSettings,
        d,
        free={k: Bounds(b.min, b.max) for k, b in d.free.items()},
        per_shot=tuple(d.per_shot),
    )
    t = p.tolerances
    return DesignProblem(
        name=p.name,
        model=machine_of(p.model),
        curve=p.target.target_curve(),
        target=p.target.model_dump(exclude={"data"}),
        design=design,
        solver=_settings(SolverSettings, p.solver, ipopt=dict(p.solver.ipopt)),
        simulation=_settings(SimulationSettings, p.simulation),
        gap=_gap(p.gap),
        scenarios=scenarios_of(p),
        acceptance=(Acceptance() if t is None else t.acceptance).model_dump(),
        acceptance_given=t is not None,
        scatter=None if t is None else {"seed": t.seed, "inputs": sorted(t.inputs)},
        description=p.description,
        source=p.source,
        files=tuple(str(f) for f in _files(p)),
    )


def scenarios_of(p) -> tuple[Scenario, ...]:
    """The shared part's scenarios: a yield design's nominal values and samples of its
    tolerances (with their machining errors), or the ``scenarios:`` block's."""
    if p.design.robust == "yield":
        samples = [
            Scenario(f"sample {i + 1}", 1.0, {}, model, error=error)
            for i, (model, error) in enumerate(p._yield_samples())
        ]
        return (Scenario("nominal", 1.0, {}, {}), *samples)
    if p.scenarios is None:
        return ()
    out = []
    for name, weight, factors, values, target in p.scenarios.recipes():
        own = (
            {}
            if target is None
            else {
                "curve": target.target_curve(),
                "target": target.model_dump(exclude={"data"}),
            }
        )
        out.append(Scenario(name, weight, factors, values, **own))
    return tuple(out)


def _gap(spec) -> GivenGap | None:
    return None if spec is None else GivenGap(spec.mode, spec.constant, spec.table)


def _files(p) -> list[Path]:
    """The problem file and the files it names (a target CSV, a gap schedule or profile)
    that exist, for the provenance; none for the built-in reference problem."""
    src = p.source
    if not (src and Path(src).is_file()):
        return []
    base = Path(src).parent
    named = [getattr(p.target, "file", None)]
    if p.gap is not None:
        named += [p.gap.schedule, p.gap.profile]
    return [Path(src)] + [base / f for f in named if f and (base / f).is_file()]
