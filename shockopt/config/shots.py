"""The shots file of ``shockopt calibrate``: measured shots of known parts, and what to fit.

Example::

    problem: machine.yaml          # geometry, masses, the submodels; the fit starts there
    fit: [consistency, flow_index, pad_stiffness, pad_damping, kinetic_loss, bulk_modulus]
    bounds: {kinetic_loss: [0, 5]} # optional, SI or with units; default: see FIT_BOUNDS
    filter: CFC1000                # optional: SAE J211 / ISO 6487, measured and model alike
    starts: 3                      # optional: the textbook start and 2 more (multi-start)
    shots:
      - file: shot1.csv            # time_s, muzzle_force_N [, pressure_Pa, stroke_m]
        impact_velocity: 12.0 m/s  # light-gate speed of this shot
        part: part_a.csv           # the part it shot: a profile.csv as shockopt writes it
        # optional: oil_temperature, weight, t_offset (the impact's time on the record's
        #           clock: the trigger delay; fitted with fit_offset: true),
        #           channels: {muzzle_force_N: {column: F_muzzle, unit: kN}, ...}
      - file: run7.tdms            # LabVIEW TDMS (npTDMS): a group and its channels
        group: shock
        channels: {time_s: {column: t, unit: ms}, muzzle_force_N: {column: F, unit: kN}}
        impact_velocity: 14 m/s
        part: part_a.csv

Every path is relative to the shots file.  A shot's channels are named by the SI column
names; ``channels`` maps them to the file's own columns and units.  Reading errors name
the file, the channel and the row.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from shockopt.config.fields import Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.textfiles import InputFileError, read_yaml_mapping
from shockopt.config.units import short, to_si

#: what a shot may hold, with its SI unit: time and the muzzle force always
CHANNELS = {"time_s": "s", "muzzle_force_N": "N", "pressure_Pa": "Pa", "stroke_m": "m"}
MEASURED = tuple(k for k in CHANNELS if k != "time_s")
#: the model values a calibration may fit, and their physical bounds (SI) unless the
#: file declares its own
FIT_BOUNDS = {
    "consistency": (1e-4, 100.0),
    "flow_index": (0.2, 2.0),
    "pad_stiffness": (1e6, 1e11),
    "pad_damping": (0.0, 1e7),
    "kinetic_loss": (0.0, 10.0),
    "bulk_modulus": (1e8, 1e11),
    "impact_velocity": (0.1, 100.0),
}
MAX_SHOTS = 50


class Channel(_Strict):
    column: str
    unit: str | None = None  # the column's unit; default: the channel's SI unit


class ShotSpec(_Strict):
    file: str
    impact_velocity: Q("m/s", gt=0)
    part: str
    group: str | None = None  # TDMS: the group holding the channels
    oil_temperature: Temperature | None = None
    weight: Annotated[float, Field(gt=0)] = 1.0
    # the impact's time on the record's clock (the trigger delay); fitted per shot with
    # the file's fit_offset: true, within 1 ms of this
    t_offset: Q("s") = 0.0
    channels: dict[str, Channel] = Field(default_factory=dict)

    @field_validator("channels")
    @classmethod
    def _known(cls, v):
        for key in v:
            if key not in CHANNELS:
                raise ValueError(f"{key}: not a channel; allowed: {', '.join(CHANNELS)}")
        return v


class FitSpec(_Strict):
    """What the shots files of ``calibrate`` and ``campaign`` share: the problem, the
    values to fit (``FITTABLE``, else ``FIT_REFUSED`` says why), their bounds (SI after
    validation) and the records' filter."""

    FITTABLE: ClassVar[tuple[str, ...]] = tuple(FIT_BOUNDS)
    FIT_REFUSED: ClassVar[str] = "cannot be fitted"

    problem: str
    fit: list[str] = Field(min_length=1)
    bounds: dict[str, tuple[Any, Any]] = Field(default_factory=dict)
    filter: str | None = None

    @field_validator("fit")
    @classmethod
    def _fit(cls, v):
        for key in v:
            if key not in cls.FITTABLE:
                raise ValueError(f"{key}: {cls.FIT_REFUSED}; allowed: {', '.join(cls.FITTABLE)}")
        if len(set(v)) != len(v):
            raise ValueError(f"each value once, got {v}")
        return v

    @field_validator("filter")
    @classmethod
    def _filter(cls, v):
        from shockopt.physics.filters import CLASSES

        if v is not None and v not in CLASSES:
            raise ValueError(f"must be one of {', '.join(CLASSES)}, got {v!r}")
        return v

    @model_validator(mode="after")
    def _bounds(self):
        from shockopt.physics.parameters import BY_KEY

        out = {}
        for key, (lo, hi) in self.bounds.items():
            if key not in self.fit:
                raise ValueError(f"bounds.{key}: not in fit ({', '.join(self.fit)})")
            unit = BY_KEY[key].si if key != "consistency" else ""
            try:
                lo, hi = to_si(lo, unit), to_si(hi, unit)
            except ValueError as e:
                raise ValueError(f"bounds.{key}: {e}") from None
            if not lo < hi:
                raise ValueError(f"bounds.{key}: need min < max, got {short(lo)}, {short(hi)}")
            out[key] = (lo, hi)
        object.__setattr__(self, "bounds", out)
        return self

    def bounds_of(self, key: str) -> tuple[float, float]:
        return self.bounds.get(key, FIT_BOUNDS[key])


class ShotsSpec(FitSpec):
    starts: Annotated[int, Field(ge=1, le=20)] = 3
    fit_offset: bool = False  # fit each shot's trigger delay (t_offset) too
    seed: Annotated[int, Field(ge=0)] = 0
    shots: list[ShotSpec] = Field(min_length=1, max_length=MAX_SHOTS)


class Shot:
    """One measured shot: its channels on its time base (SI), and what it shot."""

    def __init__(self, spec: ShotSpec, label: str, t, channels: dict, part):
        self.spec, self.label, self.t, self.channels, self.part = spec, label, t, channels, part
        self.filtered = None  # the CFC class the channels were filtered by
        self.raw = channels  # the channels as recorded (before the filter)

    def __repr__(self) -> str:
        return f"Shot({self.label}, {len(self.t)} samples, {', '.join(self.channels)})"


def read_fit_file(path: Path, spec_class, keys: str):
    """(spec, problem) of a shots or campaign file (a :class:`FitSpec`): the file's
    mapping validated as ``spec_class`` (``keys``: what a mapping there holds, for the
    message), its problem file read, and a fitted bulk modulus checked against it."""
    from shockopt.config.schema import ProblemError, format_error, load_problem

    raw = read_yaml_mapping(path, keys)
    raw.pop("name", None)
    try:
        spec = spec_class.model_validate(raw)
    except ValidationError as e:
        raise ProblemError(format_error(str(path), e)) from None
    problem_path = path.parent / spec.problem
    if not problem_path.is_file():
        raise ProblemError(f"{path}: problem: no problem file at {problem_path}")
    problem = load_problem(problem_path)
    if "bulk_modulus" in spec.fit and problem.model.bulk_modulus is None:
        raise ProblemError(
            f"{path}: fit: bulk_modulus needs model.bulk_modulus in {spec.problem} (the "
            "compressible column and its start)"
        )
    return spec, problem


def load_shots(path: str | Path):
    """(spec, problem, shots) of a shots file, every shot read and checked.

    Bad input raises :class:`~shockopt.config.schema.ProblemError` naming the file, the
    key path or the channel and row, and what is allowed."""
    from shockopt.config.schema import ProblemError

    path = Path(path)
    spec, problem = read_fit_file(path, ShotsSpec, "problem, fit, shots")
    base = path.parent
    shots = []
    for i, s in enumerate(spec.shots):
        where = f"{path}: shots[{i}]"
        try:
            shots.append(_read_shot(base, s, where, spec.filter))
        except (InputFileError, ValueError) as e:
            raise ProblemError(str(e)) from None
    return spec, problem, shots


def _read_shot(base: Path, s: ShotSpec, where: str, filt: str | None) -> Shot:
    from shockopt.config.schema import read_table
    from shockopt.physics.shaft import Profile

    file = (base / s.file).resolve()
    if not file.is_file():
        raise ValueError(f"{where}.file: no such file {file}")
    if file.suffix.lower() == ".tdms":
        columns = _read_tdms(file, s, where)
    else:
        columns = _read_csv(file, s)
    t = columns.pop("time_s")
    if np.any(np.diff(t) <= 0):
        row = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ValueError(f"{file}: time_s must increase (row {row + 2})")
    if "muzzle_force_N" not in columns:
        raise ValueError(f"{file}: no muzzle_force_N channel (map it with channels:)")
    raw = dict(columns)
    if filt is not None:
        from shockopt.physics.filters import cfc_filter

        try:
            columns = {k: cfc_filter(t, v, filt) for k, v in columns.items()}
        except ValueError as e:
            raise ValueError(f"{file}: {e}") from None
    part_file = (base / s.part).resolve()
    try:
        data, _ = read_table(part_file, ("stroke_m", "gap_m"), "gap", ("shaft_diameter_m",))
    except ValueError as e:
        raise ValueError(f"{where}.part: {e}") from None
    part = Profile(data[:, 0], data[:, 1], reached_m=float(data[-1, 0]))
    shot = Shot(s, Path(s.file).name, t - t[0], columns, part)
    shot.filtered, shot.raw = filt, raw
    return shot


def _source_columns(s: ShotSpec) -> dict[str, tuple[str, float]]:
    """channel -> (the file's column, factor to SI) for every channel the shot maps,
    and the SI names themselves for those it does not."""
    out = {}
    for key, unit in CHANNELS.items():
        ch = s.channels.get(key)
        if ch is None:
            out[key] = (key, 1.0)
            continue
        factor = 1.0 if ch.unit is None else to_si(f"1 {ch.unit}", unit)
        out[key] = (ch.column, factor)
    return out


def _read_csv(file: Path, s: ShotSpec) -> dict[str, np.ndarray]:
    from shockopt.config.textfiles import read_table

    src = _source_columns(s)
    header = _csv_header(file)
    _mapped_present(file, s, header, "column")
    wanted = [k for k in CHANNELS if src[k][0] in header]
    if "time_s" not in wanted:
        raise ValueError(
            f"{file}: no time column {src['time_s'][0]!r}; the file has {header} "
            "(map it with channels: {time_s: {column: ..., unit: ...}})"
        )
    names = tuple(src[k][0] for k in wanted)
    others = tuple(c for c in header if c not in names)
    if len(names) < 2:
        raise ValueError(f"{file}: no muzzle_force_N channel; the file has {header}")
    data, extra = read_table(file, names[:2], (*names[2:], *others))
    cols = {names[0]: data[:, 0], names[1]: data[:, 1], **extra}
    return {k: np.asarray(cols[src[k][0]], float) * src[k][1] for k in wanted}


def _mapped_present(file: Path, s: ShotSpec, present: list[str], what: str) -> None:
    """A channel the shot maps must be in the file: a fit without it would be silent."""
    for key, ch in s.channels.items():
        if ch.column not in present:
            raise ValueError(
                f"{file}: no {what} {ch.column!r}, which channels.{key} maps; the file has "
                f"{present}"
            )


def _csv_header(file: Path) -> list[str]:
    from shockopt.config.textfiles import read_text

    for line in read_text(file, "CSV file").splitlines():
        if line.strip():
            return [c.strip() for c in line.split(",")]
    raise InputFileError(f"{file}: CSV file is empty")


def _read_tdms(file: Path, s: ShotSpec, where: str) -> dict[str, np.ndarray]:
    from nptdms import TdmsFile

    try:
        tdms = TdmsFile.read(file)
    except Exception as e:  # npTDMS raises several kinds for a damaged file
        raise ValueError(f"{file}: not a readable TDMS file ({e})") from None
    groups = [g.name for g in tdms.groups()]
    if s.group is None or s.group not in groups:
        raise ValueError(f"{where}.group: give one of the file's groups {groups}")
    group = tdms[s.group]
    present = [c.name for c in group.channels()]
    _mapped_present(file, s, present, f"channel in group {s.group!r}")
    out = {}
    for key, (column, factor) in _source_columns(s).items():
        if column not in present:
            if key == "time_s" and "time_s" not in s.channels:
                continue  # the waveform's own timing, below
            if key in ("time_s", "muzzle_force_N"):
                raise ValueError(
                    f"{file}: group {s.group!r} has no channel {column!r} for {key}; it has "
                    f"{present} (map it with channels:)"
                )
            continue
        values = np.asarray(group[column][:], dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{file}: channel {column!r} row {int(bad[0]) + 1}: not a number")
        out[key] = values * factor
    n = {len(v) for v in out.values()}
    if len(n) != 1:
        raise ValueError(f"{file}: the channels have different lengths {sorted(n)}")
    if "time_s" not in out:
        out = {
            "time_s": _waveform_time(file, group[_source_columns(s)["muzzle_force_N"][0]]),
            **out,
        }
    return out


def _waveform_time(file: Path, channel) -> np.ndarray:
    """A channel's time from LabVIEW's waveform timing (wf_start_offset, wf_increment),
    for a shot that maps no time channel."""
    if "wf_increment" not in channel.properties:
        raise ValueError(
            f"{file}: no time channel 'time_s' and no waveform timing (wf_increment) on "
            f"{channel.name!r} (map one with channels: {{time_s: {{column: ..., unit: ...}}}})"
        )
    t = np.asarray(channel.time_track(), dtype=float)
    if not np.isfinite(t).all() or len(t) > 1 and float(np.diff(t[:2])[0]) <= 0:
        raise ValueError(f"{file}: {channel.name!r}: wf_increment must be > 0")
    return t
