"""The Python interface: the same jobs as the command line, as result objects.

Example
-------
>>> import shockopt
>>> problem = shockopt.load_problem("problems/reference.yaml")
>>> result = shockopt.design(problem)
>>> result.status, round(result.verified.metrics["nrmse"], 3)
('converged', 0.042)
>>> result.profile.stroke_m[-1]            # the part, to the stroke limit [m]
0.1
>>> traj = shockopt.simulate(problem, profile=result.profile)
>>> traj.metrics["nrmse"] == result.verified.metrics["nrmse"]
True
>>> result.save("my-design")               # the folder the command line writes

Everything is SI.  Bad input raises :class:`shockopt.ProblemError` (its text names
the file, the key and what is allowed); the optimizer not converging is a result
with ``status == 'failed'``, not an exception.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shockopt import _API
from shockopt.config.schema import Problem as Problem
from shockopt.config.schema import ProblemError as ProblemError
from shockopt.config.schema import load_problem as load_problem
from shockopt.config.schema import reference_problem as reference_problem
from shockopt.domain.problem import DesignProblem as DesignProblem
from shockopt.domain.problem import as_domain
from shockopt.jobs.design import DesignResult as DesignResult
from shockopt.jobs.design import design as design
from shockopt.jobs.sweep import SweepResult as SweepResult
from shockopt.jobs.sweep import load_study, run_sweep
from shockopt.physics.shaft import Profile as Profile
from shockopt.simulation.metrics import simulation_metrics
from shockopt.simulation.simulate import Gap
from shockopt.simulation.simulate import simulate as _simulate
from shockopt.simulation.trajectory import Trajectory as Trajectory


def _length(value, name: str) -> float:
    """A length [m] from a quantity string ('1.2 mm') or a pint quantity; a bare
    number is refused, as on the command line (1.2 would be 1.2 m)."""
    import re

    from shockopt.config.units import NUMBER, to_si

    hint = f"give e.g. {name}='1.2 mm', a pint quantity, or {name}_m=0.0012 in metres"
    if isinstance(value, str) and re.fullmatch(rf"\s*{NUMBER}\s*", value) is None:
        try:
            return to_si(value, "m")
        except ValueError as e:
            raise ProblemError(f"{name}: {e}") from None
    if hasattr(value, "to") and hasattr(value, "magnitude"):  # a pint quantity
        try:
            return float(value.to("m").magnitude)
        except Exception:  # noqa: BLE001 - pint's dimensionality error, of any registry
            raise ProblemError(f"{name}: {value} is not a length; {hint}") from None
    raise ProblemError(f"{name}: {value!r} has no unit (it would be metres); {hint}")


def simulate(
    problem: Problem | DesignProblem, gap=None, *, gap_m=None, profile=None, schedule=None
) -> Trajectory:
    """Simulate the shock event with CVODES, the whole pulse until the muzzle unloads.

    Parameters
    ----------
    problem : Problem
        From :func:`load_problem` or :func:`reference_problem`.
    gap : str or pint quantity, optional
        A constant throttle gap with its unit, e.g. ``"1.2 mm"``; a bare number is
        refused (it would be metres), as on the command line.
    gap_m : float, optional
        The same in metres.
    profile : Profile or (array, array), optional
        The core-shaft profile h(s): a design's ``result.profile`` or (stroke_m, gap_m).
    schedule : (array, array), optional
        A gap schedule h(t): (time_s, gap_m).
        Give at most one of the three; without any, the problem file's ``gap:``.

    Returns
    -------
    Trajectory
        ``summary``: how it ended, the pulse, the balance checks, every limit with
        its margin; ``metrics``: the match with the problem's target.

    Examples
    --------
    >>> traj = shockopt.simulate(shockopt.reference_problem(), gap="1.2 mm")
    >>> traj.summary["ended_by"], traj["muzzle_force_N"].max() > 9e6
    ('pad_separation', True)
    >>> shockopt.simulate(shockopt.reference_problem(), gap_m=1.2e-3).metrics["nrmse"] < 0.3
    True
    """
    problem = as_domain(problem)
    given = [g for g in (gap, gap_m, profile, schedule) if g is not None]
    if len(given) > 1:
        raise ValueError("give at most one of gap, gap_m, profile, schedule")
    if gap_m is not None:
        g = Gap.constant(float(gap_m))
    elif gap is not None:
        g = gap if isinstance(gap, Gap) else Gap.constant(_length(gap, "gap"))
    elif profile is not None:
        table = profile.as_table() if isinstance(profile, Profile) else profile
        g = Gap.profile(*map(np.asarray, table))
    elif schedule is not None:
        g = Gap.schedule(*map(np.asarray, schedule))
    elif problem.gap is not None:
        g = Gap.from_spec(problem.gap)
    else:
        raise ValueError(f"{problem.source}: no gap given and the problem has no 'gap:'")
    traj = _simulate(problem, g)
    traj.metrics = simulation_metrics(problem, traj)
    return traj


def sweep(study: str | Path, jobs: int = 1) -> SweepResult:
    """Run a parameter study at constant gap (paper Sec. 5).

    Parameters
    ----------
    study : path
        A study file, e.g. ``problems/studies/gap_width.yaml``.
    jobs : int
        Points simulated in parallel (processes).

    Returns
    -------
    SweepResult
        ``rows`` (one per point, SI), ``plot(path)``, ``save(folder)``.

    Examples
    --------
    >>> res = shockopt.sweep("problems/studies/gap_width.yaml", jobs=2)
    >>> [round(r["peak_force_N"] / 1e6, 1) for r in res.rows]
    [12.0, 10.6, 9.3, 8.4, 7.8]
    """
    spec, base = load_study(study)
    return run_sweep(spec, base, study, jobs=jobs)


__all__ = list(_API)  # the names the package exports (shockopt/__init__.py)
