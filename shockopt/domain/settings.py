"""The design's, the solver's and the simulation's settings (``design:``, ``solver:``,
``simulation:``), frozen and SI.  Their fields are those of the file grammar's sections
(:mod:`shockopt.config.design_spec`, :mod:`~shockopt.config.solver_spec`), which keep the
units, the defaults and the allowed values; a test keeps the two in step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np


class Bounds(NamedTuple):
    """A free parameter's bounds (SI)."""

    min: float
    max: float


@dataclass(frozen=True, eq=False)
class DesignSettings:
    """What the design must satisfy and what it may change: the gap's bounds [m], the
    limits, the objective, the free parameters (name -> :class:`Bounds`), the end time,
    the scenarios' robustness and the part a recut starts from."""

    gap_min: float
    gap_max: float
    gap_rate_limit: float
    stroke_limit: float
    pressure_limit: float
    final_cannon_velocity: float | None
    impulse_tolerance: float
    limit_tolerance: float
    objective: str
    regularization: float
    taper_limit: float | None
    curvature_limit: float | None
    recut_of: str | None
    recut_table: Any  # (stroke_m, gap_m) rows of the part a recut starts from, or None
    robust: str
    yield_samples: int
    margin: float
    end_time: str
    end_time_bounds: tuple[float, float] | None
    free: dict[str, Bounds]
    column_margin: float  # a free column's stroke: the column less this [m]
    per_shot: tuple[str, ...]

    def recut_gap(self, s):
        """The shot part's gap at the strokes s (its end values held beyond it)."""
        tab = np.asarray(self.recut_table)
        return np.interp(s, tab[:, 0], tab[:, 1])


@dataclass(frozen=True, eq=False)
class SolverSettings:
    """How the NLP is transcribed and solved (the policy's knobs: optimal.policy)."""

    transcription: str
    profile_knots: int
    horizon: float
    scheme: str
    degree: int
    intervals: int
    max_iter: int
    tol: float
    initial_guess: str
    continuation: bool
    coarse_fraction: float
    initial_gap: float | None
    mesh_tolerance: float
    refine_passes: int
    max_intervals: int
    backoff_passes: int
    explore_above: float
    ipopt: dict[str, Any]


@dataclass(frozen=True, eq=False)
class SimulationSettings:
    """The forward simulation: CVODES' tolerances, the output step [s], the time limit
    [s] and how the event ends; the pulse duration's threshold."""

    rtol: float
    atol: float
    output_step: float
    max_time: float
    end_speed: float
    unload_fraction: float
    pulse_threshold: float
