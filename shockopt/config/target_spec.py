"""``target:`` (the force curve to reproduce) and ``gap:`` (a given gap to simulate)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    Field,
    PrivateAttr,
    ValidationInfo,
    model_validator,
)

from shockopt.config.basics import _table
from shockopt.config.fields import MIN_GAP, Q
from shockopt.config.fields import StrictModel as _Strict
from shockopt.physics import targets


# -------------------------------------------------------------------------- target
class CorridorSpec(_Strict):
    """``target.corridor``: the band a shot must stay in (targets.Corridor), e.g.
    ``{band: 10 %, time_tolerance: 0.2 ms}``; a tolerance analysis accepts a sample only
    inside it, and the plots draw it."""

    band: Q("", gt=0, le=1)  # fraction of the target's peak, above and below
    time_tolerance: Q("s", ge=0) = 0.0


class _Target(_Strict):
    """A target kind: ``curve()`` builds its TargetCurve, ``target_curve()`` builds it
    once (a Monte Carlo compares thousands of runs with one target).  Each kind ends
    with ``corridor`` (its own field, so that its keys are listed in their order)."""

    _curve: Any = PrivateAttr(default=None)

    def target_curve(self) -> targets.TargetCurve:
        if self._curve is None:
            c = self.corridor
            corridor = None if c is None else targets.Corridor(c.band, c.time_tolerance)
            self._curve = dataclasses.replace(self.curve(), corridor=corridor)
        return self._curve

    def __eq__(self, other):  # the values, not whether the curve was built yet
        if not isinstance(other, BaseModel):
            return NotImplemented
        return type(self) is type(other) and self.__dict__ == other.__dict__

    __hash__ = _Strict.__hash__

    def __getstate__(self):  # the curve holds closures: rebuilt after unpickling
        state = super().__getstate__()
        private = {**(state.get("__pydantic_private__") or {}), "_curve": None}
        return {**state, "__pydantic_private__": private}


class BreechTarget(_Target):
    kind: Literal["breech"]
    peak: Q("N", gt=0) = 9.5e6
    rise_time: Q("s", gt=0) = 1.5e-3
    decay_time: Q("s", gt=0) = 2.2e-3
    duration: Q("s", gt=0) = 10e-3
    corridor: CorridorSpec | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.rise_time >= self.duration:
            raise ValueError(f"rise_time: must be smaller than duration ({self.duration:g} s)")
        return self

    def curve(self):
        return targets.breech(self.peak, self.rise_time, self.decay_time, self.duration)


class HalfSineTarget(_Target):
    kind: Literal["half_sine"]
    peak: Q("N", gt=0)
    duration: Q("s", gt=0)

    corridor: CorridorSpec | None = None

    def curve(self):
        return targets.half_sine(self.peak, self.duration)


class SawtoothTarget(_Target):
    kind: Literal["terminal_peak_sawtooth"]
    peak: Q("N", gt=0)
    rise_time: Q("s", gt=0)
    fall_time: Q("s", gt=0)

    corridor: CorridorSpec | None = None

    def curve(self):
        return targets.terminal_peak_sawtooth(self.peak, self.rise_time, self.fall_time)


class TrapezoidTarget(_Target):
    kind: Literal["trapezoid"]
    peak: Q("N", gt=0)
    rise_time: Q("s", gt=0)
    hold_time: Q("s", ge=0)
    fall_time: Q("s", gt=0)

    corridor: CorridorSpec | None = None

    def curve(self):
        return targets.trapezoid(self.peak, self.rise_time, self.hold_time, self.fall_time)


class CsvTarget(_Target):
    """A measured (or tabulated) curve.  ``filter``: a channel frequency class of SAE
    J211 / ISO 6487 (physics/filters.py), applied before anything reads the curve, so
    its peak and time to peak are the filtered curve's.  Noise below zero (a measured
    channel about its zero line) is accepted and clipped to 0 after filtering: the pad
    only pushes; ``treatment`` says what was done."""

    kind: Literal["csv"]
    file: str
    filter: Literal["CFC1000", "CFC600", "CFC180", "CFC60"] | None = None
    data: Any = None  # filled on load: (time_s, force_N) rows, filtered and clipped
    treatment: str | None = None  # filled on load: the filter and the clipping, in words

    corridor: CorridorSpec | None = None

    @model_validator(mode="after")
    def _load(self, info: ValidationInfo):
        from shockopt.physics.filters import cfc_filter

        try:
            data, _ = _table(info, self.file, ("time_s", "force_N"), "force")
        except ValueError as e:
            raise ValueError(f"file: {e}") from None
        where = (Path((info.context or {}).get("base_dir", ".")) / self.file).resolve()
        words = []
        if self.filter is not None:
            try:
                data[:, 1] = cfc_filter(data[:, 0], data[:, 1], self.filter)
            except ValueError as e:
                raise ValueError(f"{e} ({where})") from None
            words.append(f"filtered {self.filter} (SAE J211 / ISO 6487, zero phase)")
        peak = data[:, 1].max()
        if peak <= 0:
            raise ValueError(f"file: {where}: force_N needs a positive peak")
        below = data[:, 1] < 0
        if below.any():
            low = data[:, 1].min()
            words.append(
                f"{int(below.sum())} samples below zero (down to {low / peak * 100:.2f} % of "
                "the peak) clipped to 0"
            )
            data[:, 1] = np.maximum(data[:, 1], 0.0)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "treatment", "; ".join(words) or None)
        return self

    def curve(self):
        return targets.tabulated(self.data[:, 0], self.data[:, 1])


TargetSpec = Annotated[
    BreechTarget | HalfSineTarget | SawtoothTarget | TrapezoidTarget | CsvTarget,
    Field(discriminator="kind"),
]
TARGET_CLASSES = {
    "breech": BreechTarget,
    "half_sine": HalfSineTarget,
    "terminal_peak_sawtooth": SawtoothTarget,
    "trapezoid": TrapezoidTarget,
    "csv": CsvTarget,
}
TARGET_KINDS = tuple(TARGET_CLASSES)


# ----------------------------------------------------------------------------- gap
class GapSpec(_Strict):
    """Exactly one of: a constant gap, a schedule h(t), a core-shaft profile h(s)."""

    constant: Q("m", ge=MIN_GAP) | None = None
    schedule: str | None = None  # CSV: time_s, gap_m
    profile: str | None = None  # CSV: stroke_m, gap_m (and shaft_diameter_m, checked)
    table: Any = None  # filled on load
    diameter: Any = None  # the profile's shaft_diameter_m column, when given

    @model_validator(mode="before")
    @classmethod
    def _scalar(cls, v):
        return {"constant": v} if not isinstance(v, dict) else v

    @model_validator(mode="after")
    def _one(self, info: ValidationInfo):
        given = [k for k in ("constant", "schedule", "profile") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of constant (e.g. '1.5 mm'), schedule (CSV time_s, gap_m) "
                f"or profile (CSV stroke_m, gap_m); got {given or 'none'}"
            )
        if self.schedule is not None:
            tab, _ = _wrap(
                given[0], lambda: _table(info, self.schedule, ("time_s", "gap_m"), "gap")
            )
            object.__setattr__(self, "table", tab)
        if self.profile is not None:
            tab, extra = _wrap(
                given[0],
                lambda: _table(
                    info, self.profile, ("stroke_m", "gap_m"), "gap", ("shaft_diameter_m",)
                ),
            )
            object.__setattr__(self, "table", tab)
            object.__setattr__(self, "diameter", extra.get("shaft_diameter_m"))
        return self

    def check_geometry(self, gap_radius: float) -> None:
        """Every gap fits the bore (h < R_p, shaft diameter > 0); a diameter column
        agrees with 2 (R_p - h) to 1 um.  ValueError naming the key otherwise."""
        from shockopt.physics.model import shaft_diameter

        key = self.mode
        h = np.array([self.constant]) if key == "constant" else self.table[:, 1]
        file = getattr(self, key) if key != "constant" else None
        if np.any(h >= gap_radius):
            i = int(np.argmax(h))
            where = "" if file is None else f" {file}, data row {i + 2}, gap_m:"
            raise ValueError(
                f"{key}:{where} a gap of {h.max() * 1e3:g} mm does not fit the orifice bore "
                f"(gap_radius {gap_radius * 1e3:g} mm): the gap must be smaller than it"
            )
        if self.diameter is not None:
            err = np.abs(self.diameter - shaft_diameter(h, gap_radius))
            if err.max() > 1e-6:
                i = int(np.argmax(err))
                raise ValueError(
                    f"{key}: {file}, data row {i + 2}: shaft_diameter_m "
                    f"{self.diameter[i]:.9g} m "
                    f"disagrees with 2 (gap_radius - gap_m) = "
                    f"{shaft_diameter(h[i], gap_radius):.9g} m of this problem's model"
                )

    @property
    def mode(self) -> str:
        return next(k for k in ("constant", "schedule", "profile") if getattr(self, k) is not None)


def _wrap(key, fn):
    try:
        return fn()
    except ValueError as e:
        raise ValueError(f"{key}: {e}") from None
