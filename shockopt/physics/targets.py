"""Target shock-force curves F_target(t) [N] on t in [0, duration] [s].

Kinds (the ``target.kind`` of a problem file):
``breech``   haversine rise to the peak, then exponential after-effect decay;
``half_sine``, ``terminal_peak_sawtooth``, ``trapezoid``: classical shock pulses;
``csv``      a table with columns time_s, force_N (linear interpolation).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np


def pulse_window(t, F, threshold: float) -> tuple[float, float]:
    """(start, end) [s]: first and last time F >= threshold * max(F), interpolated.

    The pulse duration a test engineer reads off a shock record (for example at
    10 % of the peak, as the classical-pulse tolerances of MIL-STD-810 do).
    """
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    level = threshold * float(F.max())
    above = np.flatnonzero(F >= level)
    i, j = int(above[0]), int(above[-1])
    start = t[i] if i == 0 else _cross(t[i - 1], t[i], F[i - 1] - level, F[i] - level)
    end = t[j] if j == len(t) - 1 else _cross(t[j], t[j + 1], F[j] - level, F[j + 1] - level)
    return float(start), float(end)


def zero_fraction(a, b) -> float:
    """Fraction along [a, b] where a linear interpolant crosses zero (clipped to [0, 1])."""
    return float(np.clip(a / (a - b), 0.0, 1.0)) if a != b else 1.0


def _cross(ta, tb, a, b):
    return ta + (tb - ta) * zero_fraction(a, b)


@dataclass(frozen=True)
class Corridor:
    """The band a shot's force must stay in: the target +- ``band`` x its peak, widened
    along time by +- ``time_tolerance`` (the upper bound is the target's largest value
    within that time of t plus the band, the lower its smallest minus the band), as
    acceleration corridors of shock test standards are drawn.  After the target's end
    the force must stay below the band."""

    band: float  # fraction of the target's peak
    time_tolerance: float = 0.0  # [s]

    def describe(self) -> str:
        shift = f", +-{self.time_tolerance * 1e3:g} ms" if self.time_tolerance else ""
        return f"+-{self.band * 100:g} % of the peak{shift}"


#: the corridor's bounds are tabulated on about this many points; the time tolerance's
#: window is sampled at WINDOW_POINTS offsets (and the peak, exactly)
CORRIDOR_POINTS, WINDOW_POINTS = 8000, 41


@dataclass(frozen=True)
class TargetCurve:
    """A target force curve: ``force(t)`` is zero outside [0, duration].

    ``samples`` (tabulated targets): the (t, F) table itself; the curve is its linear
    interpolant, so peak and impulse come from the table exactly and fast.
    The derived values (peak, impulse, ...) are computed once per curve: a Monte Carlo
    compares thousands of runs with the same one.
    """

    kind: str
    duration: float  # [s]
    knots_t: np.ndarray  # breakpoints used to integrate and plot accurately [s]
    _f: object  # callable on arrays, valid on [0, duration]
    samples: tuple[np.ndarray, np.ndarray] | None = None
    corridor: Corridor | None = None

    def force(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        inside = (t >= 0) & (t <= self.duration)
        return np.where(inside, self._f(np.clip(t, 0, self.duration)), 0.0)

    @cached_property
    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        if self.samples is not None:
            return self.samples
        t = self.fine_grid()
        return t, self.force(t)

    @cached_property
    def peak(self) -> float:
        return float(np.max(self._points[1]))

    @cached_property
    def time_to_peak(self) -> float:
        t, F = self._points
        return float(t[np.argmax(F)])

    def pulse_window(self, threshold: float) -> tuple[float, float]:
        """The target's pulse (start, end) at ``threshold`` of its peak [s]."""
        return pulse_window(*self._points, threshold)

    @cached_property
    def impulse(self) -> float:
        """Integral of F over [0, duration] [N s]: exact for a table (trapezoids),
        composite 20-point Gauss-Legendre between the knots otherwise."""
        if self.samples is not None:
            return float(np.trapezoid(self.samples[1], self.samples[0]))
        x, w = np.polynomial.legendre.leggauss(20)
        edges = self.fine_grid(400)
        a, b = edges[:-1, None], edges[1:, None]
        t = 0.5 * (b - a) * x[None, :] + 0.5 * (a + b)
        return float(np.sum(0.5 * (b - a)[:, 0] * (self.force(t) @ w)))

    @cached_property
    def corridor_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, lower, upper) [s, N, N] of the corridor on a fine grid over [0, duration +
        time tolerance]; after it the bounds are -+ band x peak."""
        c = self.corridor
        d = c.time_tolerance
        fine = self.fine_grid(CORRIDOR_POINTS)  # and shifted by d: where the bounds kink
        t = np.unique(np.concatenate([fine, fine + d, np.clip(fine - d, 0, None)]))
        off = np.linspace(-d, d, WINDOW_POINTS) if d > 0 else np.zeros(1)
        window = self.force(t[:, None] + off[None, :])
        hi, lo = window.max(axis=1), window.min(axis=1)
        hi = np.where(np.abs(t - self.time_to_peak) <= d, self.peak, hi)
        return t, lo - c.band * self.peak, hi + c.band * self.peak

    def corridor_at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) [N] of the corridor at the times t, -+ band x peak after it."""
        tc, lo, hi = self.corridor_bounds
        band = self.corridor.band * self.peak
        t = np.asarray(t, float)
        return np.interp(t, tc, lo, right=-band), np.interp(t, tc, hi, right=band)

    def corridor_excursion(self, t, F) -> float | None:
        """How far the force history (t, F) leaves the corridor: the largest distance
        outside it at the history's samples and at the corridor's own knots between them
        (the history linear there), as a fraction of the peak (0: inside; None: the
        target has no corridor)."""
        if self.corridor is None:
            return None
        t, F = np.asarray(t, float), np.asarray(F, float)
        tc = self.corridor_bounds[0]
        at = np.union1d(t, tc[(tc > t[0]) & (tc < t[-1])])
        F = np.interp(at, t, F)
        lo, hi = self.corridor_at(at)
        return float(max(0.0, (F - hi).max(), (lo - F).max()) / self.peak)

    def rise_rate(self, window: float) -> tuple[float, float, float]:
        """(initial, steepest, at) [N/s, N/s, s]: the mean slope over the first
        ``window`` and the steepest mean slope over any window of that length (a
        measured curve's noise averages out; the sample-to-sample slope is noise),
        centred at ``at``."""
        t, F = self._grid(8000)
        Fw = self.force(t + window)
        rate = (Fw - F) / window
        k = int(np.argmax(rate))
        return float(rate[0]), float(rate[k]), float(t[k] + window / 2)

    def _grid(self, points):
        t = self.fine_grid(points)
        return t, self.force(t)

    def fine_grid(self, points: int = 4000) -> np.ndarray:
        """About ``points`` times (at least 4 per piece) between the knots."""
        k = self.knots_t
        per_piece = max(4, points // (len(k) - 1))
        frac = np.arange(per_piece) / per_piece
        inner = k[:-1, None] + (k[1:] - k[:-1])[:, None] * frac[None, :]
        return np.append(inner.ravel(), self.duration)


# the curves' force functions: module-level, bound by functools.partial, so that a curve
# (and the design problem holding it) pickles, e.g. to a Dask worker or a process pool
def _breech(t, peak, rise_time, decay_time):
    rise = peak * np.sin(0.5 * np.pi * np.minimum(t, rise_time) / rise_time) ** 2
    decay = peak * np.exp(-(np.maximum(t, rise_time) - rise_time) / decay_time)
    return np.where(t <= rise_time, rise, decay)


def _half_sine(t, peak, duration):
    return peak * np.sin(np.pi * t / duration)


def _sawtooth(t, peak, rise_time, fall_time):
    duration = rise_time + fall_time
    return np.where(t <= rise_time, peak * t / rise_time, peak * (duration - t) / fall_time)


def _trapezoid(t, peak, rise_time, duration, fall_time):
    return peak * np.clip(np.minimum(t / rise_time, (duration - t) / fall_time), 0, 1)


def _table(t, t0, f0):
    return np.interp(t, t0, f0)


def breech(peak: float, rise_time: float, decay_time: float, duration: float) -> TargetCurve:
    """Haversine rise to ``peak`` at ``rise_time``, then peak exp(-(t - rise)/decay)."""
    f = partial(_breech, peak=peak, rise_time=rise_time, decay_time=decay_time)
    return TargetCurve("breech", duration, _knots(duration, rise_time), f)


def half_sine(peak: float, duration: float) -> TargetCurve:
    f = partial(_half_sine, peak=peak, duration=duration)
    return TargetCurve("half_sine", duration, _knots(duration), f)


def terminal_peak_sawtooth(peak: float, rise_time: float, fall_time: float) -> TargetCurve:
    """Linear rise to ``peak`` over ``rise_time``, linear fall to zero over ``fall_time``."""
    duration = rise_time + fall_time
    f = partial(_sawtooth, peak=peak, rise_time=rise_time, fall_time=fall_time)
    return TargetCurve("terminal_peak_sawtooth", duration, _knots(duration, rise_time), f)


def trapezoid(peak: float, rise_time: float, hold_time: float, fall_time: float) -> TargetCurve:
    t1, t2 = rise_time, rise_time + hold_time
    duration = t2 + fall_time
    f = partial(_trapezoid, peak=peak, rise_time=t1, duration=duration, fall_time=fall_time)
    return TargetCurve("trapezoid", duration, _knots(duration, t1, t2), f)


def tabulated(time_s: np.ndarray, force_N: np.ndarray) -> TargetCurve:
    t0 = np.asarray(time_s, dtype=float)
    f0 = np.asarray(force_N, dtype=float)
    if t0[0] > 0:  # the interpolant holds the first value back to t = 0
        t0, f0 = np.insert(t0, 0, 0.0), np.insert(f0, 0, f0[0])
    f = partial(_table, t0=t0, f0=f0)
    return TargetCurve("csv", float(t0[-1]), t0.copy(), f, samples=(t0, f0))


def _knots(duration, *inner):
    return np.array(sorted({0.0, duration, *[float(x) for x in inner if 0 < x < duration]}))
