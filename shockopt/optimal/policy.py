"""The solve policy as data: every knob of the strategy, and the one rule that orders
its candidates.

A :class:`SolvePolicy` is frozen.  :meth:`SolvePolicy.of` builds it from a problem's
``solver:`` block (the knobs a problem file may set) and the strategy's own defaults
(the knobs it may not); a test or a study passes another one with
:meth:`SolvePolicy.replace`.  Each knob carries a one-line description
(:meth:`SolvePolicy.knobs`); why it has its value, and which benchmark case set it, is
in docs/solver-decisions.md, one entry per knob.  (Dymos declares its grid-refinement
options this way.)

The candidates of a solve (a stage's converged solution, its part, the part's verified
run) are ordered by one rule, :meth:`SolvePolicy.rank`: parts that hold every limit
first, then those that meet the end condition at T, then by the verified fit.
:meth:`SolvePolicy.worse_reason` says why one candidate does not replace another (or
None when it does), and every acceptance in the strategy asks it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np


def _knob(default, doc: str, solver_key: str | None = None):
    """A policy field with its description; ``solver_key``: the ``solver:`` key that
    sets it from a problem file."""
    return field(default=default, metadata={"doc": doc, "solver": solver_key})


@dataclass(frozen=True)
class SolvePolicy:
    """Every knob of the solve strategy (:mod:`shockopt.optimal.strategy`)."""

    # ------------------------------------------------- set by the problem's solver:
    max_iter: int = _knob(
        500, "IPOPT iterations for one start, its warm restarts included", "max_iter"
    )
    continuation: bool = _knob(
        True, "solve a coarser mesh first, then the full one from it", "continuation"
    )
    coarse_fraction: float = _knob(
        0.4, "the coarse mesh's intervals / the full mesh's", "coarse_fraction"
    )
    mesh_tolerance: float = _knob(
        1e-3,
        "refine until predicted and verified force differ by at most this (RMS, fraction of peak)",
        "mesh_tolerance",
    )
    refine_passes: int = _knob(4, "at most this many mesh-refinement passes", "refine_passes")
    max_intervals: int = _knob(1600, "no refined mesh beyond this many intervals", "max_intervals")
    backoff_passes: int = _knob(3, "at most this many limit back-off passes", "backoff_passes")
    explore_above: float = _knob(
        0.1,
        "a best part fitting worse than this (nrmse) has the other starts tried too",
        "explore_above",
    )
    # ------------------------------------------------------- the strategy's own
    restart_iter: int = _knob(
        100,
        "IPOPT runs at most this many iterations at a time, then goes on warm while progressing",
    )
    direct_intervals: int = _knob(200, "a coarse mesh above this is itself solved by continuation")
    worse_than_coarse: float = _knob(
        1e-3, "a part fitting worse than another by more than this (nrmse) is worse"
    )
    refine_fraction: float = _knob(
        0.25, "a refinement splits the intervals whose error is within this factor of the largest"
    )
    end_slack: float = _knob(
        20.0,
        "a part meets the end condition when its verified "
        "damper force at T is at most this x mesh_tolerance of peak",
    )
    backoff_margins: tuple = _knob(
        (2e-4, 1e-3), "a back-off aims this far inside the limit; a pass that fails tries the next"
    )
    progress_infeasibility: float = _knob(
        2.0,
        "a cut solve progresses when its infeasibility fell by this factor over its last quarter",
    )
    progress_objective: float = _knob(
        1e-3, "... or its objective by this (relative) with the infeasibility not grown"
    )
    infeasibility_growth: float = _knob(
        10.0, "the infeasibility has grown when it rose by more than this factor"
    )
    feasible: float = _knob(
        1e-6, "an infeasibility below this is feasible: its falling further is no progress"
    )

    @classmethod
    def of(cls, solver) -> SolvePolicy:
        """The policy of a ``solver:`` block (:class:`~shockopt.config.schema.SolverSpec`)."""
        keys = {f.name: f.metadata["solver"] for f in dataclasses.fields(cls)}
        return cls(**{name: getattr(solver, key) for name, key in keys.items() if key})

    def replace(self, **changes) -> SolvePolicy:
        return dataclasses.replace(self, **changes)

    @classmethod
    def knobs(cls) -> list[tuple[str, object, str, str | None]]:
        """(name, default, description, solver key or None) of every knob."""
        return [
            (f.name, f.default, f.metadata["doc"], f.metadata["solver"])
            for f in dataclasses.fields(cls)
        ]

    # --------------------------------------------------- the candidates' one rule
    def end_tolerance(self) -> float:
        """The verified damper force at T (/ the target's peak) a part may keep."""
        return self.end_slack * self.mesh_tolerance

    def end_met(self, share: float | None) -> bool:
        """A verified damper force at T of ``share`` of the peak meets the end condition;
        None: the NLP has none (the profile transcription)."""
        return share is None or share <= self.end_tolerance()

    def meets_end(self, res) -> bool:
        return self.end_met(res.verified_end)

    @staticmethod
    def fit(res) -> float:
        return np.inf if res.verified_nrmse is None else res.verified_nrmse

    @staticmethod
    def meets_criteria(res) -> bool:
        """The part's run meets every acceptance criterion (None: not judged, as met)."""
        return res.verified_criteria_met is not False

    def rank(self, res) -> tuple:
        """The order of candidates: the verdict first (every limit held, then every
        acceptance criterion met by the simulated part), then the end condition, then
        the verified fit (smaller is better)."""
        return (
            not res.verified_limits_ok,
            not self.meets_criteria(res),
            not self.meets_end(res),
            self.fit(res),
        )

    def nearer_end(self, new, old) -> bool:
        """Neither meets the end condition and ``new`` comes nearer it."""
        return (
            not self.meets_end(old)
            and not self.meets_end(new)
            and new.verified_end is not None
            and new.verified_end < old.verified_end
        )

    def worse_reason(self, new, old) -> str | None:
        """Why the candidate ``new`` does not replace ``old`` (None: it does): it breaks
        a limit ``old`` held, misses an acceptance criterion ``old`` met, misses the end
        condition ``old`` met, or fits worse by more than ``worse_than_coarse`` (unless
        it comes nearer an end condition both miss, or meets the criteria ``old``
        missed)."""
        if old.verified_limits_ok and not new.verified_limits_ok:
            return "breaks a limit the previous part held"
        if self.meets_criteria(old) and not self.meets_criteria(new):
            return "misses an acceptance criterion the previous part met"
        if self.meets_criteria(new) and not self.meets_criteria(old):
            return None  # the verdict before the fit
        if self.meets_end(old) and not self.meets_end(new):
            return "misses the end condition the previous part met"
        if self.nearer_end(new, old):
            return None  # nearer the event the problem asks for, even when it fits worse
        if self.fit(new) > self.fit(old) + self.worse_than_coarse:
            return (
                f"verified worse ({self.fit(new):.2%} against {self.fit(old):.2%}: another "
                "local optimum)"
            )
        return None

    def good_enough(self, best, coarse) -> bool:
        """No other start is needed for ``best``: there is no converged coarse candidate
        that meets the end condition to compare with, or ``best`` is not worse than it."""
        if coarse is None or coarse.status != "converged" or not self.meets_end(coarse):
            return True
        return self.worse_reason(best, coarse) is None

    @staticmethod
    def limit_excess(res) -> float:
        """The largest fraction by which the verified part exceeds a limit (0 if none)."""
        rows = res.verified_limits or {}
        margins = [-r["margin"] for r in rows.values() if r["margin"] is not None]
        return max(margins, default=0.0)

    def holds_better(self, new, old) -> bool:
        """A backed-off candidate replaces the previous one when its part holds the
        limits, or exceeds them by less."""
        return bool(new.verified_limits_ok) or self.limit_excess(new) < self.limit_excess(old)

    def progress(self, return_status: str, trend: dict) -> str:
        """'converged' | 'progressing' | 'stalled' | 'failed' of a solve: a solve its
        iteration limit stopped progresses when over its last quarter the
        infeasibility fell by ``progress_infeasibility`` from above ``feasible``, or the
        objective by ``progress_objective`` with the infeasibility not grown by
        ``infeasibility_growth``; any other stop failed."""
        if not return_status.startswith("Maximum_") or len(trend.get("objective", [])) < 2:
            return "failed"
        o0, o1 = trend["objective"][-2:]
        i0, i1 = trend["inf_pr"][-2:]
        grew = i1 > self.infeasibility_growth * max(i0, self.feasible)
        lower = o0 - o1 >= self.progress_objective * abs(o0) and not grew
        if (i0 > self.feasible and i1 * self.progress_infeasibility <= i0) or lower:
            return "progressing"
        return "stalled"


#: the policy of a problem file that sets nothing in ``solver:``
DEFAULT = SolvePolicy()
