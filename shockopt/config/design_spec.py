"""``design:``: the gap's bounds, the limits, the objective, free parameters, end time."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    Strict,
    ValidationInfo,
    field_validator,
    model_validator,
)

from shockopt.config.basics import _short, _table
from shockopt.config.fields import MIN_GAP, Q
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.target_spec import _wrap
from shockopt.config.units import to_si
from shockopt.physics.parameters import FREEABLE


# -------------------------------------------------------------------------- design
class Bounds(_Strict):
    min: float
    max: float


class DesignSpec(_Strict):
    """What the design must satisfy (bounds and constraints) and what it may change."""

    gap_min: Q("m", ge=MIN_GAP) = 0.2e-3
    gap_max: Q("m", gt=0) = 12e-3
    gap_rate_limit: Q("m/s", gt=0) = 5.0  # |dh/dt|; 5 m/s = 5 mm/ms
    stroke_limit: Q("m", gt=0) = 0.1  # 120 mm fixed block - 80 mm moving block... assumed
    pressure_limit: Q("Pa", gt=0) = 250e6  # chamber pressure limit, assumption
    final_cannon_velocity: Q("m/s") | None = None  # optional terminal constraint
    impulse_tolerance: Q("", gt=0, le=1) = 0.1  # attainability: target vs momentum impulse
    # a verified run may exceed a limit by this fraction of it (solver and mesh tolerance)
    limit_tolerance: Q("", ge=0, le=0.1) = 1e-3
    objective: Literal["muzzle_force", "damper_force"] = "muzzle_force"
    regularization: Q("", ge=0) = 1e-6  # weight of the gap-variation term (ocp.py)
    # machining limits on the part h(s): the taper |dh/ds| (both transcriptions; a
    # turned shaft's flank; null: none; by default 0.5 mm/mm = 27 degrees from the axis
    # with the time transcription, none with the profile transcription: see
    # Problem._default_taper), and the curvature (the profile transcription; none)
    taper_limit: Q("", gt=0) | None = None
    curvature_limit: Q("1/m", gt=0) | None = None  # |d2h/ds2|
    # the second cut of a shot part (CSV stroke_m, gap_m, relative to the problem file):
    # a lathe only removes material, the gap designed is at least that part's everywhere
    recut_of: str | None = None
    recut_table: Any = None  # filled on load: (stroke_m, gap_m) rows of that part
    # several scenarios: the worst scenario's fit (epigraph) or their weighted mean; or
    # "yield": the share of the tolerances' scatter that meets the acceptance criteria,
    # as a smooth estimate on the nominal values and ``yield_samples`` seeded samples of
    # the tolerances: block (optimal/yield_surrogate.py)
    robust: Literal["worst", "mean", "yield"] = "worst"
    yield_samples: Annotated[int, Strict(), Field(ge=4, le=49)] = 24
    # the fraction of each acceptance band kept in reserve where the design holds it as
    # rows: the peak band of every scenario of a shared part, and of a one-scenario
    # design whose fit's part misses it (the acceptance aim); 0.1 aims at |peak error|
    # <= 9 % for a bound of 10 %
    margin: Q("", ge=0, lt=1) = 0.1
    end_time: Literal["target", "free"] = "target"
    end_time_bounds: tuple[Q("s", gt=0), Q("s", gt=0)] | None = None
    free: dict[str, Any] = Field(default_factory=dict)
    # with design.free.oil_column: the stroke the event may use is the column less this
    # (the piston must not reach the chamber's end); the stroke limit as well
    column_margin: Q("m", ge=0) = 0.01
    # free parameters set anew for every scenario (the impact velocity is set per shot on
    # the stand); the others in ``free`` are one value shared by all scenarios
    per_shot: list[Literal["impact_velocity"]] = Field(default_factory=list)

    @model_validator(mode="after")
    def _recut(self, info: ValidationInfo):
        if self.recut_of is not None and self.recut_table is None:
            try:
                columns, optional = ("stroke_m", "gap_m"), ("shaft_diameter_m",)
                tab, _ = _table(info, self.recut_of, columns, "gap", optional)
            except ValueError as e:
                raise ValueError(f"recut_of: {e}") from None
            object.__setattr__(self, "recut_table", tab)
        return self

    @field_validator("free", mode="before")
    @classmethod
    def _free(cls, v):
        if not isinstance(v, dict):
            raise ValueError("must be a mapping parameter: {min: ..., max: ...}")
        out = {}
        for name, b in v.items():
            if name not in FREEABLE:
                raise ValueError(f"{name}: cannot be freed; allowed: {', '.join(FREEABLE)}")
            if not isinstance(b, dict) or set(b) != {"min", "max"}:
                raise ValueError(f"{name}: expected {{min: ..., max: ...}}, got {_short(b)}")
            unit = FREEABLE[name]
            lo, hi = (
                _wrap(f"{name}.{k}", lambda k=k, b=b, unit=unit: to_si(b[k], unit))
                for k in ("min", "max")
            )
            if not lo < hi:
                raise ValueError(f"{name}: need min < max, got {lo:g} .. {hi:g} {unit}")
            out[name] = Bounds(min=lo, max=hi)
        return out

    @model_validator(mode="after")
    def _order(self):
        if self.gap_min >= self.gap_max:
            raise ValueError(
                f"gap_min: must be smaller than gap_max ({self.gap_max:g} m), "
                f"got {self.gap_min:g} m"
            )
        if self.end_time == "free" and self.end_time_bounds is None:
            raise ValueError("end_time_bounds: required when end_time is 'free'")
        if self.end_time_bounds is not None:
            lo, hi = self.end_time_bounds
            if not lo < hi:
                raise ValueError(
                    f"end_time_bounds: need [shortest, longest] with shortest < longest, "
                    f"got [{lo * 1e3:g} ms, {hi * 1e3:g} ms]"
                )
        return self
