"""Target shock-force curves F_target(t) [N] on t in [0, duration] [s].

Kinds (the ``target.kind`` of a problem file):
``breech``   haversine rise to the peak, then exponential after-effect decay;
``half_sine``, ``terminal_peak_sawtooth``, ``trapezoid``: classical shock pulses;
``csv``      a table with columns time_s, force_N (linear interpolation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TargetCurve:
    """A target force curve: ``force(t)`` is zero outside [0, duration]."""

    kind: str
    duration: float  # [s]
    knots_t: np.ndarray  # breakpoints used to integrate and plot accurately [s]
    _f: object  # callable on arrays, valid on [0, duration]

    def force(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        inside = (t >= 0) & (t <= self.duration)
        return np.where(inside, self._f(np.clip(t, 0, self.duration)), 0.0)

    @property
    def peak(self) -> float:
        t = self.fine_grid()
        return float(np.max(self.force(t)))

    @property
    def time_to_peak(self) -> float:
        t = self.fine_grid()
        return float(t[np.argmax(self.force(t))])

    @property
    def impulse(self) -> float:
        """Integral of F over [0, duration] [N s] (composite Gauss-Legendre)."""
        x, w = np.polynomial.legendre.leggauss(20)
        total = 0.0
        edges = self.fine_grid(400)
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            t = 0.5 * (b - a) * x + 0.5 * (a + b)
            total += 0.5 * (b - a) * float(np.dot(w, self.force(t)))
        return total

    @property
    def max_slope(self) -> float:
        """Steepest rise dF/dt [N/s] (finite differences on a fine grid)."""
        t = self.fine_grid(8000)
        return float(np.max(np.diff(self.force(t)) / np.diff(t)))

    def fine_grid(self, points: int = 4000) -> np.ndarray:
        """About ``points`` times, spread over the pieces between the knots."""
        per_piece = max(4, points // (len(self.knots_t) - 1))
        pieces = [
            np.linspace(a, b, per_piece + 1)[:-1]
            for a, b in zip(self.knots_t[:-1], self.knots_t[1:], strict=True)
        ]
        return np.concatenate([*pieces, [self.duration]])


def breech(peak: float, rise_time: float, decay_time: float, duration: float) -> TargetCurve:
    """Haversine rise to ``peak`` at ``rise_time``, then peak exp(-(t - rise)/decay)."""

    def f(t):
        rise = peak * np.sin(0.5 * np.pi * np.minimum(t, rise_time) / rise_time) ** 2
        decay = peak * np.exp(-(np.maximum(t, rise_time) - rise_time) / decay_time)
        return np.where(t <= rise_time, rise, decay)

    return TargetCurve("breech", duration, _knots(duration, rise_time), f)


def half_sine(peak: float, duration: float) -> TargetCurve:
    return TargetCurve(
        "half_sine", duration, _knots(duration), lambda t: peak * np.sin(np.pi * t / duration)
    )


def terminal_peak_sawtooth(peak: float, rise_time: float, fall_time: float) -> TargetCurve:
    """Linear rise to ``peak`` over ``rise_time``, linear fall to zero over ``fall_time``."""
    duration = rise_time + fall_time

    def f(t):
        return np.where(t <= rise_time, peak * t / rise_time, peak * (duration - t) / fall_time)

    return TargetCurve("terminal_peak_sawtooth", duration, _knots(duration, rise_time), f)


def trapezoid(peak: float, rise_time: float, hold_time: float, fall_time: float) -> TargetCurve:
    t1, t2 = rise_time, rise_time + hold_time
    duration = t2 + fall_time

    def f(t):
        return peak * np.clip(np.minimum(t / t1, (duration - t) / fall_time), 0, 1)

    return TargetCurve("trapezoid", duration, _knots(duration, t1, t2), f)


def tabulated(time_s: np.ndarray, force_N: np.ndarray) -> TargetCurve:
    t0 = np.asarray(time_s, dtype=float)
    f0 = np.asarray(force_N, dtype=float)
    return TargetCurve("csv", float(t0[-1]), t0.copy(), lambda t: np.interp(t, t0, f0))


def _knots(duration, *inner):
    return np.array(sorted({0.0, duration, *[float(x) for x in inner if 0 < x < duration]}))
