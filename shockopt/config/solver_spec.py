"""``solver:`` (how the NLP is transcribed and solved) and ``simulation:`` (CVODES)."""

from __future__ import annotations

from typing import Literal

from pydantic import (
    Field,
    field_validator,
)

from shockopt.config.basics import Bool, Int, Real, _short
from shockopt.config.fields import Q
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.transcription_kinds import SELECTABLE


class SolverSpec(_Strict):
    """How the optimal-control problem is transcribed and solved."""

    transcription: Literal[SELECTABLE] = "time"  # config/transcription_kinds.py
    # profile transcription: B-spline coefficients of ln h(s), time horizon / target duration
    profile_knots: Int = Field(40, ge=8, le=200)
    horizon: Real = Field(1.2, ge=1.0, le=3.0)
    scheme: Literal["radau", "legendre"] = "radau"
    degree: Int = Field(3, ge=1, le=9)
    intervals: Int = Field(100, ge=10, le=5000)
    max_iter: Int = Field(500, ge=1, le=100000)
    tol: Real = Field(1e-8, gt=0, lt=1)
    initial_guess: Literal["simulation", "reverse"] = "simulation"
    # mesh continuation: solve first on coarse_fraction * intervals, then refine
    continuation: Bool = True
    coarse_fraction: Real = Field(0.4, gt=0, lt=1)
    initial_gap: Q("m", gt=0) | None = None  # constant start; default: match the duration
    # error-controlled mesh refinement (time transcription, shockopt.optimal.mesh): from
    # the intervals above, refine until the part's predicted and verified force differ by
    # at most mesh_tolerance (RMS over the predicted span, fraction of the target's peak)
    # and its verified damper force at T is at most 20 x mesh_tolerance of the peak (the
    # end condition, the damper stopped: optimal.candidates.END_SLACK)
    mesh_tolerance: Q("", gt=0, lt=0.1) = 1e-3
    refine_passes: Int = Field(4, ge=0, le=20)  # 0: no refinement
    max_intervals: Int = Field(1600, ge=10, le=20000)
    # a verified part above a path limit the collocation holds at its points (pressure,
    # gap rate, stroke: the excursion between them) is solved again with that limit
    # tightened by the excursion, at most this often (0: never; optimal.strategy.back_off)
    backoff_passes: Int = Field(3, ge=0, le=10)
    # when the best full-mesh part verifies worse than this (nrmse), the other starts (the
    # reverse method's) are tried on the full mesh too, not only until one is as good as
    # the coarse part: a target the simulator cannot follow closely has several local
    # optima (optimal.strategy)
    explore_above: Q("", gt=0) = 0.1
    # any IPOPT option; checked against IPOPT itself when the file is read
    ipopt: dict[str, Int | Real | str] = Field(default_factory=dict)

    @field_validator("ipopt", mode="before")
    @classmethod
    def _ipopt_values(cls, v):
        if isinstance(v, dict):
            for k, x in v.items():
                if not isinstance(k, str):
                    raise ValueError(f"option names are text, got {_short(k)}")
                if isinstance(x, bool):
                    raise ValueError(f"{k}: IPOPT takes 'yes'/'no' strings, not {x!r}")
        return v

    @field_validator("ipopt")
    @classmethod
    def _ipopt_known(cls, v):
        from shockopt.config.ipopt_options import check_ipopt_options

        check_ipopt_options(v)
        return v


class SimulationSpec(_Strict):
    """Forward simulation: CVODES tolerances and event settings."""

    rtol: Real = Field(1e-8, ge=1e-14, lt=1e-2)
    atol: Real = Field(1e-10, ge=1e-16, le=1e-2)
    # CVODES steps as it needs; these are only the samples written (and searched for events)
    output_step: Q("s", ge=1e-6, le=1e-3) = 2e-5
    max_time: Q("s", gt=0, le=1.0) = 0.1
    # the event ends after the target's duration, once the muzzle force is below
    # unload_fraction of the target's peak while the closing speed is <= end_speed
    end_speed: Q("m/s", gt=0) = 0.1
    unload_fraction: Q("", gt=0, lt=0.5) = 0.01
    # the pulse duration: first to last time the force is >= pulse_threshold x its peak
    pulse_threshold: Q("", gt=0, lt=1) = 0.1
