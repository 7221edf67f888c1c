"""Problem files: one YAML file declares one whole design problem.

``load_problem(path)`` validates a file and returns a :class:`Problem` whose
values are all SI; ``reference_problem()`` is the built-in reference problem of
model.md (every default below is its value).  Any bad input raises
:class:`ProblemError`, whose text names the file, the key path and what is
allowed.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    Field,
    PrivateAttr,
    Strict,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from shockopt.config.fields import Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.textfiles import InputFileError
from shockopt.config.textfiles import read_table as read_csv
from shockopt.config.textfiles import read_yaml_mapping as _read_yaml
from shockopt.config.tolerances import TolerancesSpec
from shockopt.config.transcription_kinds import SELECTABLE, TRANSCRIPTION_KINDS, kind_of
from shockopt.config.units import to_si
from shockopt.physics import targets
from shockopt.physics.damper import DAMPING_LAWS
from shockopt.physics.parameters import BY_KEY, FREEABLE, PARAM_NAMES, PARAMETERS, apply_free

#: the damping laws a problem may name (physics.damper.DAMPING_LAWS)
LAW_NAMES = tuple(DAMPING_LAWS)


class ProblemError(ValueError):
    """Bad input: ``str(err)`` is the one message shown to the user."""


def _plain_number(v):
    """A real number for a unitless solver setting: no booleans, no strings."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"expected a number, got {_short(v)}")
    try:
        out = float(v)
    except OverflowError:
        raise ValueError("number too large") from None
    if not np.isfinite(out):
        raise ValueError(f"must be finite, got {_short(v)}")
    return out


def _short(v, width: int = 60) -> str:
    """repr(v), cut to ``width`` characters (error messages stay one short line)."""
    r = repr(v)
    return r if len(r) <= width else r[: width - 3] + "..."


Int = Annotated[int, Strict()]  # YAML's true/false are not 1/0
Bool = Annotated[bool, Strict()]  # and 1/0 or "yes" are not true/false
Real = Annotated[float, BeforeValidator(_plain_number)]


# --------------------------------------------------------------------------- model
class OilSpec(_Strict):
    """The oil's datasheet (``model.oil``): kinematic viscosities at 40 and 100 deg C and
    the temperature at which ``model.consistency`` holds (physics/oil.py, ASTM D341).
    Default: an ISO VG 46 hydraulic oil (HM 46 datasheets: 46 and 6.8 mm^2/s)."""

    viscosity_40C: Q("m**2/s", gt=0) = 46e-6
    viscosity_100C: Q("m**2/s", gt=0) = 6.8e-6
    reference_temperature: Temperature = 313.15

    @model_validator(mode="after")
    def _falls_with_temperature(self):
        if not self.viscosity_40C > self.viscosity_100C >= 2e-6:
            raise ValueError(
                "viscosity_100C: must be below viscosity_40C and at least 2 mm^2/s (the "
                f"range of ASTM D341's equation), got {self.viscosity_40C * 1e6:g} and "
                f"{self.viscosity_100C * 1e6:g} mm^2/s"
            )
        return self


class ModelSpec(_Strict):
    """Physical parameters; defaults are the reference values of model.md."""

    impact_velocity: Q("m/s", gt=0) = 15.0  # V0, paper 5.1
    recoil_mass: Q("kg", gt=0) = 2500.0  # m_C, assumption
    moving_mass: Q("kg", gt=0) = 500.0  # m_v, assumption (split of 6900 kg)
    fixed_mass: Q("kg", gt=0) = 6400.0  # m_f, assumption
    pad_stiffness: Q("N/m", gt=0) = 5e8  # k_p, assumption
    pad_damping: Q("N*s/m", ge=0) = 2e4  # c_p, assumption
    consistency: Any = 0.55  # K [Pa s^n] (the paper's eta), paper 5.5
    flow_index: Q("", gt=0, le=2) = 0.9  # n, paper 5.5
    land_length: Q("m", gt=0) = 0.1  # L, paper 5.5
    cylinder_radius: Q("m", gt=0) = 0.218  # R_c, paper 2.2 (436 mm bore)
    rod_radius: Q("m", gt=0) = 0.155  # r_rod, assumption (310 mm moving block)
    gap_radius: Q("m", gt=0) = 0.155  # R_p, assumption
    damping_law: Literal[LAW_NAMES] = "paper"  # paper: eq. (45) as printed
    recuperator_force: Q("N", ge=0) = 5e4  # eq. (5)
    recuperator_length: Q("m", gt=0) = 2.15  # eq. (5)
    recuperator_exponent: Q("", ge=0) = 1.3  # eq. (5)
    brake_coefficient: Q("N*s/m", ge=0) = 1580.0  # eq. (8)
    friction: Q("N", ge=0) = 10500.0  # eq. (9), firing angle 0
    recoil_length: Q("m", gt=0) = 1.0  # admissible recoil travel, assumption
    speed_smoothing: Q("m/s", gt=0, le=0.1) = 1e-3  # v_eps of the smooth V^n
    # beyond the paper (docs/model.md, "Beyond the paper"): the gap jet's kinetic loss
    # (entrance ~0.5 + exit ~1.0; 0 = the paper), the compressible oil column (no bulk
    # modulus: incompressible, the paper), the oil's density and heat for the heating
    kinetic_loss: Q("", ge=0, le=10) = 0.0  # zeta
    bulk_modulus: Q("Pa", gt=0) | None = None  # beta0, the tangent modulus at 0 bar
    bulk_modulus_slope: Q("", gt=1, le=20) = 7.0  # k = d beta / d p
    oil_column: Q("m", gt=0) = 0.12  # the oil column's length at stroke 0
    oil_density: Q("kg/m^3", gt=0) = 870.0  # rho0
    oil_specific_heat: Q("J/(kg*K)", gt=0) = 1900.0  # c_p
    # the oil's temperature: with it, K follows the oil law (physics/oil.py) from
    # consistency at oil.reference_temperature; without it, K is consistency
    oil_temperature: Temperature | None = None
    oil: OilSpec = OilSpec()

    @field_validator("consistency", mode="before")
    @classmethod
    def _consistency_number(cls, v):
        if isinstance(v, bool) or not isinstance(v, int | float | str):
            raise ValueError(f"expected a number (Pa*s^n) or a quantity string, got {_short(v)}")
        return v

    @model_validator(mode="after")
    def _physical(self):
        n = self.flow_index
        try:
            K = to_si(self.consistency, f"Pa*s**{n:g}")
        except ValueError as e:
            raise ValueError(f"consistency: {e} (flow_index n = {n:g})") from None
        if K <= 0:
            raise ValueError(f"consistency: must be > 0 Pa*s^n, got {K:g}")
        object.__setattr__(self, "consistency", K)
        if self.rod_radius >= self.cylinder_radius:
            raise ValueError(
                f"rod_radius: must be smaller than cylinder_radius "
                f"({self.cylinder_radius:g} m), got {self.rod_radius:g} m"
            )
        if self.gap_radius >= self.cylinder_radius:
            raise ValueError(
                f"gap_radius: the orifice bore must lie inside the cylinder: smaller than "
                f"cylinder_radius ({self.cylinder_radius:g} m), got {self.gap_radius:g} m"
            )
        if self.recoil_length >= self.recuperator_length:
            raise ValueError(
                f"recoil_length: must be smaller than recuperator_length "
                f"({self.recuperator_length:g} m), got {self.recoil_length:g} m"
            )
        return self

    def param_vector(self, **override) -> np.ndarray:
        """The parameter vector p (SI), in :data:`PARAM_NAMES` order; ``override`` by
        symbol, e.g. ``param_vector(m_v=119.0, m_f=6781.0)``."""
        v = {p.symbol: getattr(self, p.key) for p in PARAMETERS if p.symbol is not None}
        v["K"] = self.effective_consistency
        v["beta0"] = self.bulk_modulus or 0.0  # unused by an incompressible model
        unknown = set(override) - set(v)
        if unknown:
            raise KeyError(f"not parameter symbols: {sorted(unknown)}; see PARAM_NAMES")
        v.update(override)
        return np.array([v[k] for k in PARAM_NAMES], dtype=float)

    @property
    def shock(self):
        """The submodels (:class:`shockopt.physics.model.ShockModel`) these values use."""
        from shockopt.physics.model import ShockModel

        return ShockModel(self.damping_law, self.bulk_modulus is not None)

    @property
    def is_paper(self) -> bool:
        """The paper's idealized damper: no kinetic loss, incompressible oil."""
        return self.kinetic_loss == 0 and self.bulk_modulus is None

    def describe_submodels(self) -> str:
        """One line: which effects beyond the paper the model has, with their values."""
        if self.is_paper:
            return (
                "the paper's idealized damper (laminar, viscous, incompressible oil; no "
                "kinetic loss)"
            )
        zeta = self.kinetic_loss
        parts = [f"kinetic loss zeta = {zeta:g}" if zeta else "no kinetic loss"]
        if self.bulk_modulus is None:
            parts.append("incompressible oil")
        else:
            parts.append(
                f"compressible oil column (beta0 = {self.bulk_modulus * 1e-9:.4g} GPa, slope "
                f"{self.bulk_modulus_slope:g}, {self.oil_column * 1e3:.4g} mm at stroke 0)"
            )
        return "beyond the paper: " + ", ".join(parts)

    @property
    def shock_mass(self) -> float:
        return self.moving_mass + self.fixed_mass

    @property
    def effective_consistency(self) -> float:
        """K [Pa s^n] at the oil's temperature (``consistency`` without one)."""
        if self.oil_temperature is None:
            return self.consistency
        from shockopt.physics.oil import consistency_at

        o = self.oil
        return float(
            consistency_at(
                self.oil_temperature,
                self.consistency,
                o.reference_temperature,
                o.viscosity_40C,
                o.viscosity_100C,
            )
        )


# -------------------------------------------------------------------------- tables
def read_table(path: Path, columns: tuple[str, str], kind: str, optional=()) -> tuple:
    """A 2-column CSV (header, finite numbers), first column strictly increasing from >= 0.

    ``kind`` 'gap': gaps > 0; a profile's stroke starts at 0 (the land entry).
    Returns (data, optional columns).
    """
    label = str(path)
    try:
        data, extra = read_csv(path, columns, optional)
    except InputFileError as e:
        raise ValueError(str(e)) from None
    x = data[:, 0]
    if np.any(np.diff(x) <= 0):
        i = int(np.flatnonzero(np.diff(x) <= 0)[0])
        raise ValueError(f"{label}: {columns[0]} must be strictly increasing (data row {i + 2})")
    if x[0] < 0:
        raise ValueError(f"{label}: {columns[0]} must start at >= 0, got {x[0]:g}")
    if columns[0] == "stroke_m":
        if x[0] > 1e-9:
            raise ValueError(f"{label}: stroke_m must start at 0 (the land entry), got {x[0]:g} m")
        data[0, 0] = 0.0
    if kind == "gap" and np.any(data[:, 1] <= 0):
        raise ValueError(f"{label}: gap_m must be > 0")
    return data, extra


def _table(info: ValidationInfo, name: str, columns, kind, optional=()):
    base = (info.context or {}).get("base_dir", Path("."))
    return read_table((Path(base) / name).resolve(), columns, kind, optional)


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

    constant: Q("m", gt=0) | None = None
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


# -------------------------------------------------------------------------- design
class Bounds(_Strict):
    min: float
    max: float


class DesignSpec(_Strict):
    """What the design must satisfy (bounds and constraints) and what it may change."""

    gap_min: Q("m", gt=0) = 0.2e-3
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
    # several scenarios: the worst scenario's fit (epigraph) or their weighted mean
    robust: Literal["worst", "mean"] = "worst"
    end_time: Literal["target", "free"] = "target"
    end_time_bounds: tuple[Q("s", gt=0), Q("s", gt=0)] | None = None
    free: dict[str, Any] = Field(default_factory=dict)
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

    def recut_gap(self, s):
        """The shot part's gap at the strokes s (its end values held beyond it)."""
        tab = np.asarray(self.recut_table)
        return np.interp(s, tab[:, 0], tab[:, 1])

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


#: a problem's name becomes its folder name: letters of any script, digits, '_', '.', '-'
#: (no path separator, no space), starting with a letter or digit; NFC-normalized
NAME_PATTERN = r"^[^\W_][\w.-]{0,63}$"


# ----------------------------------------------------------------------- scenarios
#: model values a scenario may change (numbers; the damping law is the problem's)
SCENARIO_KEYS = tuple(p.key for p in PARAMETERS)
CASE_KEYS = (*SCENARIO_KEYS, "oil_temperature")  # a case may set a temperature
MAX_SCENARIOS = 50


class ScenarioCase(_Strict):
    """One operating case: model values that differ from the problem's, its own target."""

    name: Annotated[str, Field(min_length=1, max_length=40, pattern=r"^[^\x00-\x1f]+$")]
    weight: Real = Field(1.0, gt=0)  # for design.robust: mean
    model: dict[str, Any] = Field(default_factory=dict)
    target: TargetSpec | None = None

    @field_validator("model", mode="before")
    @classmethod
    def _keys(cls, v):
        if not isinstance(v, dict):
            raise ValueError("must be a mapping of model values, e.g. {consistency: 0.6}")
        for k in v:
            if k not in CASE_KEYS:
                raise ValueError(f"{k}: not a model value; allowed: {', '.join(CASE_KEYS)}")
        return v


class ScenariosSpec(_Strict):
    """``grid``: every combination of factors on the problem's model values, e.g.
    ``{consistency: [0.9, 1.0, 1.1], pad_stiffness: [0.9, 1.0, 1.1]}`` (nine
    scenarios); ``cases``: scenarios written out.  Both may be given."""

    grid: dict[str, list[Annotated[Real, Field(gt=0)]]] = Field(default_factory=dict)
    cases: list[ScenarioCase] = Field(default_factory=list)

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        for k, factors in v.items():
            if k not in SCENARIO_KEYS:
                raise ValueError(f"{k}: not a model value; allowed: {', '.join(SCENARIO_KEYS)}")
            if not factors or len(set(factors)) != len(factors):
                raise ValueError(f"{k}: need a list of distinct factors, got {factors}")
        return v

    def expand(self, model: ModelSpec) -> list[tuple[str, float, dict, Any]]:
        """(name, weight, model changes, target or None) of every scenario."""
        out = []
        keys = list(self.grid)
        for combo in itertools.product(*(self.grid[k] for k in keys)) if keys else []:
            pairs = list(zip(keys, combo, strict=True))
            name = " ".join(f"{BY_KEY[k].symbol or k} x{f:g}" for k, f in pairs)
            changes = {k: getattr(model, k) * f for k, f in pairs}
            out.append((name, 1.0, changes, None))
        out += [(c.name, c.weight, dict(c.model), c.target) for c in self.cases]
        return out


#: the time transcription's taper limit |dh/ds| when the file gives none (Problem._default_taper)
DEFAULT_TAPER = 0.5


class Problem(_Strict):
    # the name becomes a folder name: no path separators, no '..'
    name: str = "reference"
    description: str = ""
    model: ModelSpec = ModelSpec()
    target: TargetSpec = BreechTarget(kind="breech")
    gap: GapSpec | None = None
    design: DesignSpec = DesignSpec()
    solver: SolverSpec = SolverSpec()
    simulation: SimulationSpec = SimulationSpec()
    scenarios: ScenariosSpec | None = None
    tolerances: TolerancesSpec | None = None  # shockopt tolerance (config/tolerances.py)
    source: str = "<built-in reference problem>"

    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, v):
        import re
        import unicodedata

        if not isinstance(v, str):
            raise ValueError("expected a text")
        v = unicodedata.normalize("NFC", v)
        if not re.fullmatch(NAME_PATTERN, v):
            raise ValueError(
                "it names the output folder: letters (any script), digits, '_', '.' and "
                "'-', starting with a letter or digit, at most 64 characters"
            )
        return v

    @model_validator(mode="after")
    def _default_taper(self):
        """design.taper_limit when the file does not give it: 0.5 mm/mm (DEFAULT_TAPER)
        with the time transcription, none with the profile transcription, whose shared
        part of several scenarios (single shooting) does not converge with the taper
        rows active (0.5 and 1.0 mm/mm on robust.yaml, 2 and 3 pad batches: CasADi's SQP
        stops, 'search direction too small', 1e-6 to 4e-3 over the limit)."""
        d = self.design
        designs_schedule = kind_of(self.solver.transcription).designs == "h(t)"
        if "taper_limit" not in d.model_fields_set and designs_schedule:
            object.__setattr__(self, "design", d.model_copy(update={"taper_limit": DEFAULT_TAPER}))
        return self

    @model_validator(mode="after")
    def _consistent(self):
        m, d = self.model, self.design
        if ".." in self.name:
            raise ValueError("name: must not contain '..' (it names the output folder)")
        if d.gap_max >= m.gap_radius:
            raise ValueError(
                f"design.gap_max: {d.gap_max * 1e3:g} mm does not fit the orifice bore "
                f"(model.gap_radius {m.gap_radius * 1e3:g} mm); it must be smaller"
            )
        if self.gap is not None:
            try:
                self.gap.check_geometry(m.gap_radius)
            except ValueError as e:
                raise ValueError(f"gap.{e}") from None
        for name, b in d.free.items():
            for end in ("min", "max"):
                value = getattr(b, end)
                try:
                    ModelSpec(**{**m.model_dump(), **apply_free({name: value}, m.shock_mass)})
                except ValidationError as e:
                    why = e.errors()[0]["msg"].removeprefix("Value error, ")
                    where = ".".join(str(x) for x in e.errors()[0]["loc"])
                    raise ValueError(
                        f"design.free.{name}.{end}: {value:g} {FREEABLE[name]} is not a "
                        f"valid model value ({where or 'model'}: {why})"
                    ) from None
        self._check_column()
        self._check_scenarios()
        t = self.tolerances
        if t is not None and "oil_temperature" in t.inputs and m.oil_temperature is None:
            raise ValueError(
                "tolerances.inputs.oil_temperature: needs model.oil_temperature (the "
                "nominal temperature the spread is around)"
            )
        steps = self.simulation.max_time / self.simulation.output_step
        if steps > 1e6:
            raise ValueError(
                f"simulation.output_step: {steps:.3g} samples up to max_time; at most 1e6 "
                "(raise output_step or lower max_time)"
            )
        return self

    def _check_column(self):
        """The compressible column's values: a column longer than the stroke, and no
        scenario, tolerance or free parameter on a column the model does not have."""
        m = self.model
        if m.bulk_modulus is not None and m.oil_column <= self.design.stroke_limit:
            raise ValueError(
                f"model.oil_column: {m.oil_column * 1e3:g} mm of oil must be longer than "
                f"design.stroke_limit ({self.design.stroke_limit * 1e3:g} mm): the piston "
                "would reach the end of the chamber"
            )
        if m.bulk_modulus is not None:
            return
        column = [p.key for p in PARAMETERS if p.submodel == "column"]
        uses = [("design.free", self.design.free)]
        if self.scenarios is not None:
            uses.append(("scenarios.grid", self.scenarios.grid))
            for i, case in enumerate(self.scenarios.cases):
                uses.append((f"scenarios.cases[{i}].model", case.model))
        if self.tolerances is not None:
            uses.append(("tolerances.inputs", self.tolerances.inputs))
        for where, keys in uses:
            for key in set(keys) & set(column):
                raise ValueError(
                    f"{where}.{key}: the model's oil is incompressible (no "
                    "model.bulk_modulus); give model.bulk_modulus to model the oil column"
                )

    def _check_scenarios(self):
        kind = kind_of(self.solver.transcription)
        if not kind.free_end_time and self.design.end_time == "free":
            free = [k.name for k in TRANSCRIPTION_KINDS.values() if k.free_end_time]
            raise ValueError(
                f"design.end_time: 'free' needs solver.transcription: {' or '.join(free)} "
                f"(the {kind.name} transcription runs over a fixed horizon)"
            )
        for name in self.design.per_shot:
            if name not in self.design.free:
                raise ValueError(
                    f"design.per_shot: {name} must also be in design.free (with its bounds)"
                )
        if self.scenarios is None:
            if self.design.per_shot:
                raise ValueError("design.per_shot: needs a scenarios: block")
            return
        cases = self.scenarios.expand(self.model)
        if not 1 <= len(cases) <= MAX_SCENARIOS:
            raise ValueError(f"scenarios: need 1 to {MAX_SCENARIOS} scenarios, got {len(cases)}")
        names = [c[0] for c in cases]
        if len(set(names)) != len(names):
            raise ValueError(f"scenarios: names must differ, got {names}")
        if not kind.scenarios:
            shared = [k.name for k in TRANSCRIPTION_KINDS.values() if k.scenarios and k.selectable]
            raise ValueError(
                f"scenarios: need solver.transcription: {' or '.join(shared)} (one machined "
                f"profile h(s) shared by the scenarios; the {kind.name} transcription designs "
                f"{kind.designs} for one)"
            )
        for i, (name, _, changes, _) in enumerate(cases):
            try:
                ModelSpec(**{**self.model.model_dump(), **changes})
            except ValidationError as e:
                err = e.errors()[0]
                where = ".".join(str(x) for x in err["loc"])
                why = err["msg"].removeprefix("Value error, ")
                raise ValueError(f"scenarios: {name!r} ({i + 1}): model.{where}: {why}") from None

    def nominal(self) -> Problem:
        """The problem with its own values alone (without its scenarios)."""
        design = self.design.model_copy(update={"per_shot": []})
        return self.model_copy(update={"scenarios": None, "design": design})

    def scenario_list(self) -> list[tuple[str, float, Problem]]:
        """(name, weight, problem with the scenario's values) of every scenario; without
        a ``scenarios:`` block, the problem itself as 'nominal'."""
        if self.scenarios is None:
            return [("nominal", 1.0, self)]
        out = []
        for name, weight, changes, target in self.scenarios.expand(self.model):
            pr = self.with_model(**changes).nominal()
            if target is not None:
                pr = pr.model_copy(update={"target": target})
            out.append((name, weight, pr))
        return out

    @property
    def curve(self) -> targets.TargetCurve:
        return self.target.target_curve()

    def with_model(self, **changes) -> Problem:
        """A copy with some model values replaced (SI), re-validated."""
        model = ModelSpec(**{**self.model.model_dump(), **changes})
        return self.model_copy(update={"model": model})


# --------------------------------------------------------------------------- load
def reference_problem() -> Problem:
    """The reference problem of the model notes (docs/model.md): every default.

    >>> p = shockopt.reference_problem()
    >>> p.name, p.model.impact_velocity, p.design.gap_rate_limit   # SI: m/s, m/s
    ('reference', 15.0, 5.0)
    """
    return Problem()


def read_yaml_mapping(path: Path, keys: str) -> dict:
    """The YAML file as a dict; ProblemError (file, line) if it cannot be one."""
    try:
        raw = _read_yaml(path, keys)
    except InputFileError as e:
        raise ProblemError(str(e)) from None
    raw.setdefault("name", path.stem)
    return raw


def load_problem(path: str | Path) -> Problem:
    """A problem file (YAML), validated, every value in SI.

    Values may carry units (``impact_velocity: 15 m/s``, ``gap_min: 0.2 mm``); a key
    left out takes the reference value.  Bad input raises :class:`ProblemError`, whose
    text names the file, the key path and what is allowed.

    >>> p = shockopt.load_problem("problems/reference.yaml")
    >>> p.design.gap_min                  # 0.2 mm in the file
    0.0002
    >>> shockopt.load_problem("missing.yaml")
    Traceback (most recent call last):
    shockopt.config.schema.ProblemError: missing.yaml: ...
    """
    path = Path(path)
    label = str(path)
    raw = read_yaml_mapping(path, "name, model, target, ...")
    raw["source"] = label
    return validate(raw, label, path.parent)


def validate(raw: dict, label: str, base_dir: Path) -> Problem:
    try:
        return Problem.model_validate(raw, context={"base_dir": base_dir})
    except ValidationError as e:
        raise ProblemError(format_error(label, e)) from None


def format_error(label: str, err: ValidationError) -> str:
    """One message: file, key path, what is wrong and what is allowed."""
    first = err.errors()[0]
    loc = [_key(p) for p in first["loc"]]
    kind = None
    if len(loc) >= 2 and loc[0] == "target" and loc[1] in TARGET_KINDS:
        kind = loc.pop(1)  # pydantic adds the union tag to the path
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = f"unknown key; allowed here: {', '.join(_allowed(loc[:-1], kind))}"
    elif first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        loc.append("kind")
        given = first["input"].get("kind") if isinstance(first["input"], dict) else None
        msg = f"must be one of {', '.join(TARGET_KINDS)} (got {_short(given)})"
    elif "input" in first and first["type"] != "missing" and not isinstance(first["input"], dict):
        msg = f"{msg} (got {_short(first['input'])})"
    if ": " in msg and msg.split(": ")[0].replace(".", "").isidentifier():
        head, msg = msg.split(": ", 1)  # a model validator names its own key
        loc.append(head)
    extra = len(err.errors()) - 1
    more = f" (and {extra} more problem{'s' * (extra > 1)})" if extra else ""
    if len(msg) > 400:  # one readable line, whatever the input
        msg = msg[:397] + "..."
    return f"{label}: {'.'.join(loc) or '(top level)'}: {msg}{more}"


def _key(part) -> str:
    """A key of the path as written, quoted when it is not a plain name."""
    text = str(part)
    return text if re.fullmatch(r"[A-Za-z0-9_\-]+", text) else repr(text)


def _allowed(loc: list[str], kind: str | None = None) -> list[str]:
    cls: type[BaseModel] = Problem
    if loc == ["target"] and kind is not None:
        cls = TARGET_CLASSES[kind]
        loc = []
    for part in loc:
        field = cls.model_fields.get(part)
        ann = getattr(field, "annotation", None)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            cls = ann
        else:
            return ["see docs/problem-files.md"]
    return [k for k in cls.model_fields if k not in ("source", "data", "table", "diameter")]
