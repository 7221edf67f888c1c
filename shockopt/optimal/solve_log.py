"""What a solve did, typed: every stage, the refinement, the back-off, the fallback.

The strategy (:mod:`shockopt.optimal.strategy`) appends a frozen :class:`Stage` per
IPOPT (or SQP) solve to a :class:`SolveLog`; the jobs, the CLI, summary.json and the
tests read its fields.  ``SolveLog.as_dict()`` is summary.json's form.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

#: which part of the strategy a stage belongs to
Phase = Literal["coarse", "full", "refined", "aimed", "backoff", "shooting"]
#: what a stage started from
StartKind = Literal["guess", "reverse", "coarse solution", "previous solution", "nominal part"]


@dataclass(frozen=True)
class Stage:
    """One solve of the strategy, with its part's verification."""

    label: str  # the line the terminal, the report and summary.json show
    step: str  # "gap", "gap only", "gap and static parameters", "nominal values only: gap", ...
    phase: Phase
    start: StartKind
    intervals: int | None
    status: str
    return_status: str
    progress: str
    iterations: int
    solve_time_s: float
    fit_nrmse: float | None
    verified_nrmse: float | None
    verified_limits_ok: bool | None
    verified_criteria_met: bool | None  # every acceptance criterion (the SRS band aside)
    predicted_vs_verified: float | None
    verified_end_force: float | None
    trend: dict = field(default_factory=dict)
    restarts: int = 0
    curvature_test: bool = False  # retried with IPOPT's inertia-free curvature test
    factors: dict = field(default_factory=dict)  # the back-off's path-limit factors
    scenarios: int = 1

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["stage"] = d.pop("label")
        return d


@dataclass(frozen=True)
class MeshLog:
    """How the error-controlled mesh refinement ended."""

    tolerance: float
    initial_intervals: int
    ended: str
    final_intervals: int
    predicted_vs_verified: float | None
    end_force: float | None
    end_tolerance: float


@dataclass(frozen=True)
class AimLog:
    """The acceptance pass (:class:`~shockopt.optimal.passes.AcceptanceAim`): the peak band
    it held (fraction), the verified peak error before and after, whether its part is
    the design, and why."""

    band: float
    peak_before: float | None
    peak_after: float | None
    kept: bool
    ended: str
    solved: bool = True  # False: recognized as unreachable before a solve (``ended`` why)


@dataclass(frozen=True)
class BackoffLog:
    """The path-limit factors the design was backed off by, and why the passes ended."""

    factors: dict
    ended: str


@dataclass
class SolveLog:
    """Every stage of a design's solve and how it was chosen."""

    stages: list[Stage] = field(default_factory=list)
    initial_guess: str | None = None  # how the first start was made
    fallback: str | None = None  # the coarse solution is the design, and why
    explored: str | None = None  # a poor fit alone asked for another start
    mesh: MeshLog | None = None
    backoff: BackoffLog | None = None
    aim: AimLog | None = None
    nominal_only: object | None = None  # scenarios: the nominal values' part (OcpResult)

    @property
    def iterations(self) -> int:
        return sum(s.iterations for s in self.stages)

    @property
    def solve_time_s(self) -> float:
        return sum(s.solve_time_s for s in self.stages)

    def failed(self) -> list[Stage]:
        return [s for s in self.stages if not s.converged]

    def as_dict(self) -> dict:
        """summary.json's ``solver`` fields of the solve."""
        return {
            "initial_guess": self.initial_guess,
            "stages": [s.as_dict() for s in self.stages],
            "fallback": self.fallback,
            "explored": self.explored,
            "refinement": None if self.mesh is None else dataclasses.asdict(self.mesh),
            "limits_backoff": None if self.backoff is None else dataclasses.asdict(self.backoff),
            "acceptance_aim": None if self.aim is None else dataclasses.asdict(self.aim),
        }
