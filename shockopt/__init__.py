"""shockopt: optimal-control design of the throttle core shaft of a hydraulic shock
wave simulator.

The Python interface (:mod:`shockopt.api`, loaded on first use so that the command
line starts fast)::

    problem = shockopt.load_problem("problems/reference.yaml")
    result = shockopt.design(problem)          # DesignResult
    result.verified.metrics["nrmse"], result.profile.stroke_m
    traj = shockopt.simulate(problem, profile=result.profile)   # Trajectory
    result.save("shockopt-runs/my-design")

Packages by role: ``physics`` (the model, once, in CasADi; the parameter table;
target kinds; the machined part), ``domain`` (the design problem the inner layers
read), ``config`` (problem files, and their design problem), ``simulation``
(CVODES, trajectories, metrics, limits), ``optimal`` (formulation, transcriptions,
solve strategy) beside ``reverse`` (the paper's method), ``output`` (summaries,
report, result folders), ``jobs`` (``design`` and ``sweep``), ``api`` and ``cli``
(the ``shockopt`` command).  Imports go one way, in that order (a test checks it).
"""

__version__ = "0.1.0"

_API = (
    "CalibrationResult",
    "DesignProblem",
    "DesignResult",
    "Problem",
    "ProblemError",
    "Profile",
    "SweepResult",
    "ToleranceResult",
    "Trajectory",
    "calibrate",
    "design",
    "load_problem",
    "reference_problem",
    "simulate",
    "sweep",
    "tolerance",
)
__all__ = [*_API, "__version__"]


def __getattr__(name):
    if name in _API:
        from shockopt import api

        return getattr(api, name)
    raise AttributeError(f"module 'shockopt' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
