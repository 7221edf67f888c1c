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
>>> result.save("shockopt-runs/my-design")  # the folder the command line writes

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
from shockopt.jobs.tolerance import ToleranceResult as ToleranceResult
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


def _within_gap_bounds(problem: DesignProblem, h: float, name: str) -> float:
    """A constant gap [m] inside the problem's gap bounds (design.gap_min, gap_max), as
    the command line's --gap; else ProblemError naming them."""
    lo, hi = problem.design.gap_min, problem.design.gap_max
    if not lo <= h <= hi:
        raise ProblemError(
            f"{name}: {h * 1e3:.6g} mm is outside the problem's gap bounds "
            f"{lo * 1e3:g}-{hi * 1e3:g} mm (design.gap_min, design.gap_max)"
        )
    return h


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
        g = Gap.constant(_within_gap_bounds(problem, float(gap_m), "gap_m"))
    elif gap is not None:
        g = (
            gap
            if isinstance(gap, Gap)
            else Gap.constant(_within_gap_bounds(problem, _length(gap, "gap"), "gap"))
        )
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


def _profile(part, problem: Problem) -> Profile:
    """A Profile from a Profile, a (stroke_m, gap_m) pair or a profile CSV's path (read
    and checked against the problem's bore as the command line's --profile is)."""
    if isinstance(part, Profile):
        return part
    if isinstance(part, str | Path):
        from shockopt.config.schema import checked_gap

        spec = checked_gap({"profile": str(part)}, problem.model.gap_radius, "profile")
        s, h = spec.table[:, 0], spec.table[:, 1]
    else:
        s, h = (np.asarray(v, dtype=float) for v in part)
    return Profile(s, h, reached_m=float(s[-1]))


def tolerance(problem: Problem, profile, *, samples=None, seed=None, workers=None):
    """The tolerance analysis of a machined part under the problem's ``tolerances:``
    (the command ``shockopt tolerance``).

    Parameters
    ----------
    problem : Problem
        With a ``tolerances:`` block (inputs, acceptance, samples, seed).
    profile : Profile, (stroke_m, gap_m) or path
        The part: a design's ``result.profile``, arrays, or a profile.csv.
    samples, seed : int, optional
        Replace the file's.
    workers : int, optional
        Dask workers of the local cluster (default: the machine's cores).

    Returns
    -------
    ToleranceResult
        ``yield_fraction``, ``rows`` (one per sample, SI), ``summary()``, ``save(folder)``.
    """
    from shockopt.jobs.tolerance import run_tolerance

    if problem.tolerances is None:
        raise ProblemError(f"{problem.source}: tolerances: no tolerances: block")
    problem = problem.with_tolerances(samples=samples, seed=seed)
    return run_tolerance(problem, _profile(profile, problem), workers)


class CalibrationResult:
    """A calibration (``shockopt.calibrate``): ``values`` and ``ci95`` by name (SI),
    ``fit`` (the full :class:`~shockopt.jobs.calibrate.Calibration`), ``summary()``,
    ``save(folder)`` (the folder the command line writes, written whole)."""

    def __init__(self, fit, spec, problem, shots_file: Path):
        self.fit, self.spec, self.problem, self.shots_file = fit, spec, problem, shots_file
        self.values = dict(zip(fit.fit, (float(v) for v in fit.values), strict=False))
        self.ci95 = {k: tuple(map(float, fit.ci95[i])) for i, k in enumerate(fit.fit)}
        self.identified = dict(zip(fit.fit, fit.identified, strict=True))

    def __repr__(self) -> str:
        return f"CalibrationResult({', '.join(f'{k}={v:.5g}' for k, v in self.values.items())})"

    def summary(self) -> dict:
        from shockopt.output.calibration import summary

        base = self.shots_file.parent
        files = sorted({str(base / f) for sh in self.spec.shots for f in (sh.file, sh.part)})
        return summary(self.fit, self.spec, self.problem.to_domain(), str(self.shots_file), files)

    def save(self, folder) -> Path:
        from shockopt.folders import atomic_dir
        from shockopt.output import calibration

        with atomic_dir(Path(folder)) as tmp:
            problem_path = self.shots_file.parent / self.spec.problem
            dom = self.problem.to_domain()
            calibration.write(tmp, self.fit, self.spec, dom, str(self.shots_file), problem_path)
        return Path(folder)


def calibrate(shots: str | Path) -> CalibrationResult:
    """Fit model values to measured shots of known parts (the command ``shockopt
    calibrate``; docs/calibrate.md): the values, their intervals on filtered, coloured
    records, what the shots determine and whether the residual is the noise.

    >>> cal = shockopt.calibrate("results/calibration/shots/shots.yaml")   # doctest: +SKIP
    >>> cal.values["pad_stiffness"], cal.ci95["pad_stiffness"]              # doctest: +SKIP
    """
    from shockopt.config.shots import load_shots
    from shockopt.jobs.calibrate import calibrate as fit

    spec, problem, records = load_shots(shots)
    return CalibrationResult(fit(spec, problem, records), spec, problem, Path(shots))


__all__ = list(_API)  # the names the package exports (shockopt/__init__.py)
