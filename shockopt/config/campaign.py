"""The campaign file of ``shockopt campaign``: the shots fired so far on one part, and what
is known before the next one.  It extends the shots file of ``shockopt calibrate``
(:mod:`shockopt.config.shots`)::

    problem: machine.yaml            # the machine as known before the campaign
    part: part.csv                   # the part in the machine (a profile.csv)
    fit: [consistency, pad_stiffness, pad_damping]   # optional, see DEFAULT_FIT
    filter: CFC1000                  # optional, as in calibrate
    pad_batches:                     # optional: a batch's spring rate when inspected
      B1: {pad_stiffness: 560 MN/m}  #   (rel_std: the inspection's, default 3 %)
    shots:                           # oldest first; may be empty
      - {file: shot1.csv, impact_velocity: 14.2 m/s, oil_temperature: 41 degC, pad_batch: B1}
    next:                            # what is known before the next shot
      oil_temperature: 43 degC       # default: the last shot's, else the problem's
      pad_batch: B2                  # default: the last shot's (the same pads mounted)
      impact_velocity: {min: 12 m/s, max: 17 m/s}   # default: the operating chart's
    plan_samples: 64                 # optional: the next shot's Monte Carlo draws
    seed: 0

Every path is relative to the campaign file.  A shot's keys are the shots file's
(``part`` defaults to the campaign's), with ``pad_batch``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from shockopt.config.fields import Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.shots import (
    FIT_BOUNDS,
    MAX_SHOTS,
    FitSpec,
    ShotSpec,
    _read_shot,
    read_fit_file,
)
from shockopt.config.textfiles import InputFileError

#: what a campaign fits when its file names nothing: the values a test hall's shots
#: move most (the oil's consistency, the pad's spring rate and damping)
DEFAULT_FIT = ("consistency", "pad_stiffness", "pad_damping")
#: the relative standard deviation of an inspected batch's spring rate (a drop or
#: compression test of a few pads of the batch), unless the file gives its own
INSPECTED_REL_STD = 0.03
#: a shot on no named batch is on this one
UNNAMED_BATCH = "(unnamed)"


class CampaignShot(ShotSpec):
    part: str | None = None  # the campaign's part when not given
    pad_batch: str | None = None


class PadBatch(_Strict):
    pad_stiffness: Q("N/m", gt=0)
    rel_std: Q("", gt=0, lt=1) = INSPECTED_REL_STD  # a fraction or a percentage


class VelocityRange(_Strict):
    min: Q("m/s", gt=0)
    max: Q("m/s", gt=0)

    @model_validator(mode="after")
    def _order(self):
        if not self.min < self.max:
            raise ValueError(f"need min < max, got {self.min:g} and {self.max:g} m/s")
        return self


class NextShot(_Strict):
    oil_temperature: Temperature | None = None
    pad_batch: str | None = None
    impact_velocity: VelocityRange | None = None


class CampaignSpec(FitSpec):
    FITTABLE: ClassVar[tuple[str, ...]] = tuple(k for k in FIT_BOUNDS if k != "impact_velocity")
    FIT_REFUSED: ClassVar[str] = (
        "cannot be learned in a campaign (each shot's impact velocity is measured)"
    )

    part: str
    fit: list[str] = Field(default_factory=lambda: list(DEFAULT_FIT), min_length=1)
    pad_batches: dict[str, PadBatch] = Field(default_factory=dict)
    shots: list[CampaignShot] = Field(default_factory=list, max_length=MAX_SHOTS)
    next: NextShot = NextShot()
    plan_samples: Annotated[int, Field(ge=8, le=4096)] = 64
    seed: Annotated[int, Field(ge=0)] = 0

    def batch_of(self, i: int) -> str:
        return self.shots[i].pad_batch or UNNAMED_BATCH

    @property
    def next_batch(self) -> str:
        """The next shot's batch: the file's, else the last shot's (the same pads)."""
        if self.next.pad_batch is not None:
            return self.next.pad_batch
        return self.batch_of(len(self.shots) - 1) if self.shots else UNNAMED_BATCH

    @property
    def fit_offset(self) -> bool:  # the calibration's residuals read it: delays as given
        return False


class Campaign:
    """A campaign file read and checked: its spec, the problem (the file grammar's), the
    part (a Profile), the shots (each read, filtered as declared) and its path."""

    def __init__(self, path: Path, spec: CampaignSpec, problem, part, shots):
        self.path, self.spec, self.problem, self.part, self.shots = path, spec, problem, part, shots

    @property
    def velocity_range(self) -> tuple[float, float]:
        """The next shot's impact velocities: the file's, else the operating chart's, else
        the problem's velocity +-20 %."""
        r = self.spec.next.impact_velocity
        if r is not None:
            return r.min, r.max
        tol = self.problem.tolerances
        chart = tol.operating_chart if tol is not None else None
        if chart is not None:
            return chart.impact_velocity.min, chart.impact_velocity.max
        v = self.problem.model.impact_velocity
        return 0.8 * v, 1.2 * v

    @property
    def next_temperature(self) -> float:
        """The next shot's oil temperature [K]: the file's, else the last shot's, else the
        problem's (None: the problem's oil has no temperature)."""
        if self.spec.next.oil_temperature is not None:
            return self.spec.next.oil_temperature
        for s in reversed(self.spec.shots):
            if s.oil_temperature is not None:
                return s.oil_temperature
        return self.problem.model.oil_temperature


def load_campaign(path: str | Path) -> Campaign:
    """A campaign file read: every shot and the part read and checked.  Bad input raises
    :class:`~shockopt.config.schema.ProblemError` naming the file, the key path or the
    channel and row, and what is allowed."""
    from shockopt.config.schema import ProblemError

    path = Path(path)
    spec, problem = read_fit_file(path, CampaignSpec, "problem, part, shots, next")
    base = path.parent
    _temperatures_need_an_oil(path, spec, problem)
    part = _read_part(path, base, spec, problem)
    shots = []
    for i, s in enumerate(spec.shots):
        where = f"{path}: shots[{i}]"
        try:
            shot = s.model_copy(update={"part": s.part or spec.part})
            shots.append(_read_shot(base, shot, where, spec.filter))
        except (InputFileError, ValueError) as e:
            raise ProblemError(str(e)) from None
        lo, hi = FIT_BOUNDS["impact_velocity"]
        if not lo <= s.impact_velocity <= hi:
            raise ProblemError(f"{where}.impact_velocity: must be {lo:g}-{hi:g} m/s")
    return Campaign(path, spec, problem, part, shots)


def _temperatures_need_an_oil(path: Path, spec: CampaignSpec, problem) -> None:
    """A shot's or the next shot's oil temperature moves the consistency only through the
    problem's oil (model.oil_temperature and model.oil): refuse one it would ignore."""
    if problem.model.oil_temperature is not None:
        return
    keys = [f"shots[{i}].oil_temperature" for i, s in enumerate(spec.shots) if s.oil_temperature]
    if spec.next.oil_temperature is not None:
        keys.append("next.oil_temperature")
    if keys:
        from shockopt.config.schema import ProblemError

        raise ProblemError(
            f"{path}: {keys[0]}: needs model.oil_temperature in {spec.problem} (the oil's "
            "temperature law, model.oil, moves the consistency with it)"
        )


def _read_part(path: Path, base: Path, spec: CampaignSpec, problem):
    from shockopt.config.schema import checked_gap
    from shockopt.physics.shaft import Profile

    gap = checked_gap({"profile": str(base / spec.part)}, problem.model.gap_radius, f"{path}: part")
    s, h = gap.table[:, 0], gap.table[:, 1]
    return Profile(s, h, reached_m=float(s[-1]))
