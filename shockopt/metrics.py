"""How well a muzzle-force history matches the target (the `verified` metrics)."""

from __future__ import annotations

import numpy as np

from .targets import TargetCurve

GRID = 4001  # uniform samples over the target's duration


def on_target_grid(curve: TargetCurve, t, F) -> tuple[np.ndarray, np.ndarray]:
    """F(t) resampled on a uniform grid over [0, duration]; zero after the event ends."""
    tg = np.linspace(0.0, curve.duration, GRID)
    Fg = np.interp(tg, t, F, right=0.0)
    return tg, Fg


def nrmse(curve: TargetCurve, t, F) -> float:
    """RMS of F - target over the target's duration, divided by the target's peak."""
    tg, Fg = on_target_grid(curve, t, F)
    return float(np.sqrt(np.mean((Fg - curve.force(tg)) ** 2)) / curve.peak)


def rms_difference(curve: TargetCurve, a: tuple, b: tuple) -> float:
    """RMS of two force histories' difference over the target's duration / target peak."""
    _, Fa = on_target_grid(curve, *a)
    _, Fb = on_target_grid(curve, *b)
    return float(np.sqrt(np.mean((Fa - Fb) ** 2)) / curve.peak)


def match_metrics(curve: TargetCurve, t, F, duration, max_stroke, min_gap) -> dict:
    """The metrics written under `predicted` and `verified` in summary.json."""
    t = np.asarray(t)
    F = np.asarray(F)
    i = int(np.argmax(F))
    tg = np.linspace(0.0, t[-1], 20001)
    impulse = float(np.trapezoid(np.interp(tg, t, F), tg))
    return {
        "nrmse": nrmse(curve, t, F),
        "peak_force_N": float(F[i]),
        "peak_error": float(F[i] / curve.peak - 1.0),
        "time_to_peak_s": float(t[i]),
        "time_to_peak_error_s": float(t[i] - curve.time_to_peak),
        "impulse_Ns": impulse,
        "impulse_error": float(impulse / curve.impulse - 1.0),
        "duration_s": float(duration),
        "duration_error_s": float(duration - curve.duration),
        "max_stroke_m": float(max_stroke),
        "min_gap_m": float(min_gap),
    }
