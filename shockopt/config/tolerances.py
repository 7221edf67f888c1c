"""The ``tolerances:`` block: the scatter a machined part meets, and what is accepted.

Example::

    tolerances:
      samples: 2000
      seed: 1
      inputs:
        consistency: {distribution: normal, rel_std: 5 %}     # oil batch / temperature
        pad_stiffness: {distribution: uniform, rel_half_width: 10 %}
        impact_velocity: {distribution: normal, std: 0.1 m/s}
        gap_offset: {distribution: normal, std: 5 um}          # machining: the whole shaft
        gap_waviness: {distribution: normal, std: 3 um, wavelength: 20 mm}
      acceptance:                   # shockopt.criteria.CRITERIA, one row each
        nrmse: 8 %
        peak_error: 10 %            # |peak force / target peak - 1|
        time_to_peak_error: 0.2 ms  # optional, as the ones below
        impulse_error: 5 %          # |impulse / target impulse - 1|
        pulse_duration_error: 0.5 ms
        centroid_time_error: 0.1 ms # temporal moments of F^2: central time, RMS duration
        rms_duration_error: 0.1 ms

Every input is a model value (``model:`` key; ``oil_temperature`` needs the model's own
nominal one and an absolute spread, e.g. ``std: 3 K``) or ``gap_offset`` (added to h(s)) or
``gap_waviness`` (amplitude of a sine along the stroke of the given wavelength, its
phase uniform).  A spread is absolute (``std``, ``half_width``, in the input's unit)
or relative to the nominal value (``rel_std``, ``rel_half_width``, a fraction or %);
the consistency K is relative only (its unit depends on n).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    Field,
    PrivateAttr,
    Strict,
    create_model,
    field_validator,
    model_validator,
)

from shockopt.config.fields import Q, Temperature
from shockopt.config.fields import StrictModel as _Strict
from shockopt.config.units import short, to_si
from shockopt.criteria import CRITERIA, met
from shockopt.physics.parameters import BY_KEY, PARAMETERS

GAP_INPUTS = ("gap_offset", "gap_waviness")
#: absolute spreads only (a temperature is a point on a scale, not a magnitude)
ABSOLUTE_INPUTS = (*GAP_INPUTS, "oil_temperature")
TOLERANCE_INPUTS = (*(p.key for p in PARAMETERS), *ABSOLUTE_INPUTS)


class Spread(_Strict):
    """One input's distribution; after validation ``std``/``half_width`` are SI and
    ``relative`` says whether they are fractions of the nominal value."""

    distribution: Literal["normal", "uniform"] = "normal"
    std: Any = None
    rel_std: Any = None
    half_width: Any = None
    rel_half_width: Any = None
    wavelength: Q("m", gt=0) | None = None  # gap_waviness only
    # set by TolerancesSpec's validator (a file cannot set them): whether the width is a
    # fraction of the nominal value, and the width (std or half width), SI or fraction
    _relative: bool = PrivateAttr(False)
    _width: float = PrivateAttr(0.0)

    @property
    def relative(self) -> bool:
        return self._relative

    @property
    def width(self) -> float:
        return self._width


class SrsBand(_Strict):
    """``tolerances.acceptance.srs``: the force's shock response spectrum (maximax, Q =
    ``quality_factor``)
    against the target's at 1/``per_octave``-octave points over ``frequencies``: within
    ``inner_db`` on at least ``inner_share`` of the points and within ``outer_db`` at
    every one (MIL-STD-810H Method 516.8's kind of tolerance: -1.5/+3 dB on 90 %,
    -3/+6 dB everywhere)."""

    inner_db: tuple[float, float] = (-1.5, 3.0)
    outer_db: tuple[float, float] = (-3.0, 6.0)
    inner_share: Annotated[float, Field(gt=0, le=1)] = 0.9
    frequencies: tuple[Q("Hz", gt=0), Q("Hz", gt=0)] = (100.0, 10e3)
    per_octave: Annotated[int, Strict(), Field(ge=1, le=48)] = 12
    quality_factor: Annotated[float, Field(gt=0.5, le=100)] = 10.0  # Q
    dt: Q("s", gt=0, le=1e-4) = 1e-5  # the histories resampled to this step

    @model_validator(mode="after")
    def _bands(self):
        (ilo, ihi), (olo, ohi) = self.inner_db, self.outer_db
        if not (olo <= ilo < 0 < ihi <= ohi):
            raise ValueError("need outer_db[0] <= inner_db[0] < 0 < inner_db[1] <= outer_db[1]")
        if not self.frequencies[0] < self.frequencies[1]:
            raise ValueError("frequencies: [lowest, highest], the lowest first")
        return self


class _AcceptanceRules(_Strict):
    def met_by(self, m: dict) -> bool:
        """A run's metrics (simulation_metrics keys) within the criteria, and inside the
        target's corridor when they hold its excursion (:func:`shockopt.criteria.met`)."""
        return met(self.model_dump(), m)


#: ``tolerances.acceptance``: one bound per :data:`shockopt.criteria.CRITERIA` row (a
#: number in SI or a quantity, e.g. ``8 %``, ``0.2 ms``), the row's default when absent
Acceptance = create_model(
    "Acceptance",
    __base__=_AcceptanceRules,
    **{c.key: (Q(c.unit, gt=0) | None, c.default) for c in CRITERIA},
    srs=(SrsBand | None, None),  # shockopt.criteria.SRS: judged only when given
)


class VelocityRange(_Strict):
    min: Q("m/s", gt=0) = 12.0
    max: Q("m/s", gt=0) = 18.0


class OperatingChart(_Strict):
    """For each oil temperature, the impact velocity that best restores the target with
    the same part, searched in ``impact_velocity``."""

    oil_temperatures: list[Temperature] = Field(min_length=1, max_length=50)
    impact_velocity: VelocityRange = VelocityRange()


class Allocation(_Strict):
    """``tolerances.allocate``: for each named input, the widest band that keeps the
    part's yield (its one-sided 95 % lower confidence bound) at or above ``yield``, the
    other inputs at their declared spreads (shockopt.jobs.allocation)."""

    yield_: Annotated[Q("", gt=0, lt=1), Field(alias="yield")] = 0.95  # fraction or %
    inputs: list[str] = Field(min_length=1)


class TolerancesSpec(_Strict):
    samples: Annotated[int, Strict(), Field(ge=1, le=1_000_000)] = 2000
    seed: Annotated[int, Strict(), Field(ge=0)] = 0
    # CVODES tolerances of the samples (and of the nominal run they are compared with).
    # Measured on 40 samples of problems/tolerance.yaml against the verification's 1e-8:
    # 1e-5 moves the nrmse by at most 2.8e-5, the peak error by 7e-5, the duration by
    # 1 us, at 6.3 ms a sample (1e-6: 3.6e-6, 12.9 ms; 1e-8: 20 ms)
    rtol: Annotated[float, Field(ge=1e-12, lt=1e-2)] = 1e-5
    atol: Annotated[float, Field(ge=1e-14, le=1e-2)] = 1e-7
    inputs: dict[str, Spread] = Field(default_factory=dict)
    acceptance: Acceptance = Acceptance()
    operating_chart: OperatingChart | None = None
    allocate: Allocation | None = None

    def draw(self, model, n: int | None = None, spread: bool = False) -> dict[str, np.ndarray]:
        """Every input's values (SI) for ``n`` samples (``samples`` by default) around the
        nominal values of ``model`` (a ModelSpec), input by input in the order of their
        names; ``gap_waviness_phase`` [rad] with ``gap_waviness``.  Pseudo-random from
        ``numpy.random.default_rng(seed)`` (the tolerance analysis: the same seed, the
        same samples), or (``spread``) a scrambled Halton sequence seeded by ``seed``, whose
        few points cover the scatter evenly (a yield design's samples)."""
        n, out = self.samples if n is None else n, {}
        keys = sorted(self.inputs)
        dims = len(keys) + ("gap_waviness" in self.inputs)
        if spread:
            from scipy.stats import norm, qmc

            u = iter(qmc.Halton(dims, scramble=True, seed=self.seed).random(n).T)
            normal, uniform = (lambda: norm.ppf(next(u))), (lambda: 2.0 * next(u) - 1.0)
            phase = lambda: 2 * np.pi * next(u)  # noqa: E731
        else:
            rng = np.random.default_rng(self.seed)
            normal, uniform = (lambda: rng.standard_normal(n)), (lambda: rng.uniform(-1, 1, n))
            phase = lambda: rng.uniform(0.0, 2 * np.pi, n)  # noqa: E731
        for key in keys:
            s = self.inputs[key]
            z = normal() if s.distribution == "normal" else uniform()
            if key in GAP_INPUTS:
                out[key] = s.width * z
                if key == "gap_waviness":
                    out["gap_waviness_phase"] = phase()
                continue
            nominal = getattr(model, key)
            out[key] = nominal * (1 + s.width * z) if s.relative else nominal + s.width * z
        return out

    @property
    def wavelength(self) -> float | None:
        """The machining waviness's wavelength [m] (None without ``gap_waviness``)."""
        w = self.inputs.get("gap_waviness")
        return None if w is None else w.wavelength

    def split(self, values: dict) -> tuple[dict, tuple]:
        """One sample's values (:meth:`draw`) as (model values, machining error): the
        error is (offset [m], waviness amplitude [m], wavenumber [1/m], phase [rad]) of
        :class:`~shockopt.simulation.simulate.Gap`."""
        model = {k: v for k, v in values.items() if k not in (*GAP_INPUTS, "gap_waviness_phase")}
        k = 2 * np.pi / self.wavelength if self.wavelength else 0.0
        amp = values.get("gap_waviness", 0.0)
        error = (values.get("gap_offset", 0.0), amp, k, values.get("gap_waviness_phase", 0.0))
        return model, tuple(float(e) for e in error)

    @model_validator(mode="after")
    def _allocated_are_declared(self):
        if self.allocate is not None:
            for key in self.allocate.inputs:
                if key not in self.inputs:
                    raise ValueError(
                        f"allocate.inputs: {key} has no declared spread in tolerances.inputs "
                        f"(declared: {', '.join(sorted(self.inputs)) or 'none'}); the band is "
                        "searched around the declared one"
                    )
        return self

    @field_validator("inputs")
    @classmethod
    def _inputs(cls, v: dict[str, Spread]):
        out = {}
        for key, spread in v.items():
            if key not in TOLERANCE_INPUTS:
                raise ValueError(f"{key}: not an input; allowed: {', '.join(TOLERANCE_INPUTS)}")
            try:
                out[key] = _resolved(key, spread)
            except ValueError as e:
                raise ValueError(f"{key}: {e}") from None
        return out


def _resolved(key: str, s: Spread) -> Spread:
    """The spread with its width in SI (or as a fraction) and ``relative`` set."""
    names = ("std", "rel_std") if s.distribution == "normal" else ("half_width", "rel_half_width")
    other = ("half_width", "rel_half_width") if s.distribution == "normal" else ("std", "rel_std")
    given = [n for n in names if getattr(s, n) is not None]
    wrong = [n for n in other if getattr(s, n) is not None]
    if wrong:
        raise ValueError(
            f"{wrong[0]} is not a width of a {s.distribution} distribution "
            f"(use {' or '.join(names)})"
        )
    if len(given) != 1:
        raise ValueError(f"give exactly one of {', '.join(names)}")
    name = given[0]
    relative = name.startswith("rel_")
    if relative and key in ABSOLUTE_INPUTS:
        raise ValueError(f"{name}: this spread is absolute (use {names[0]}, e.g. 5 um, 3 K)")
    if not relative and key == "consistency":
        raise ValueError(f"{name}: K's unit depends on n; give {names[1]} (e.g. 5 %)")
    if (key == "gap_waviness") != (s.wavelength is not None):
        raise ValueError("wavelength: needed by gap_waviness, and only by it")
    units = {"gap_offset": "m", "gap_waviness": "m", "oil_temperature": "K"}
    unit = "" if relative else units.get(key) or BY_KEY[key].si
    width = to_si(getattr(s, name), unit)
    if width < 0:
        raise ValueError(f"{name}: must be >= 0, got {short(getattr(s, name))}")
    out = s.model_copy()
    out._relative, out._width = relative, width
    return out
