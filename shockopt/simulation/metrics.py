"""How well a muzzle-force history matches the target (the `verified` metrics).

Every metric compares the force with the target over the union of both time
spans, [0, max(target duration, end of the force history)]: the target is zero
after its duration, the force is zero after its history ends.  The normalised
RMS error is

    nrmse = sqrt( integral (F - F_target)^2 dt / T_target ) / F_target,peak,

so an error after the target's end adds to it instead of being cut off, and
a longer history does not dilute it.  The integral is the trapezoidal rule on
the union of a uniform grid, the history's own samples and the target's knots.
"""

from __future__ import annotations

import numpy as np

from shockopt.physics.targets import TargetCurve, pulse_window

GRID = 4001  # uniform samples over the compared span (besides the curves' own points)


def compare_grid(curve: TargetCurve, *times) -> np.ndarray:
    """The union grid over [0, max(target duration, every history's end)]."""
    span = max([curve.duration] + [float(np.asarray(t)[-1]) for t in times])
    parts = [np.linspace(0.0, span, GRID), curve.knots_t, *[np.asarray(t, float) for t in times]]
    return np.unique(np.concatenate(parts))


def _on(tg, t, F):
    """F(t) on the grid tg; zero after its history ends."""
    return np.interp(tg, t, F, right=0.0)


def on_compare_grid(curve: TargetCurve, t, F):
    """(tg, weights, F on tg, F - target on tg): the trapezoidal weights integrate
    over the union span, so shares of the squared error can be read off."""
    tg = compare_grid(curve, t)
    w = np.zeros_like(tg)
    dt = np.diff(tg)
    w[:-1] += dt / 2
    w[1:] += dt / 2
    Fg = _on(tg, t, F)
    return tg, w, Fg, Fg - curve.force(tg)


def nrmse(curve: TargetCurve, t, F) -> float:
    """RMS of F - target over the union span, per target duration, / target peak."""
    tg = compare_grid(curve, t)
    e = _on(tg, t, F) - curve.force(tg)
    return float(np.sqrt(np.trapezoid(e**2, tg) / curve.duration) / curve.peak)


def rms_difference(curve: TargetCurve, a: tuple, b: tuple, span: float | None = None) -> float:
    """RMS difference of two force histories (t, F), normalised as :func:`nrmse`.

    ``span``: compare on [0, span] only (for a prediction that ends there).
    """
    tg = compare_grid(curve, a[0], b[0])
    if span is not None:
        tg = tg[tg <= span]
    e = _on(tg, *a) - _on(tg, *b)
    return float(np.sqrt(np.trapezoid(e**2, tg) / curve.duration) / curve.peak)


def prediction_difference(curve: TargetCurve, t, F, sim) -> float:
    """How far a prediction (t, F) on [0, T] is from the verified run ``sim``: the RMS
    difference over (t_1, T], t_1 the run's first sample after impact.

    At impact the pad force jumps from 0 to c_p V0.  The collocation has the jump at
    t = 0, the simulation's record at its first sample; interpolated from the record's
    0 at t = 0 the verified force lags by one output step, which alone made 0.14 % of
    the peak at every mesh (so no mesh refinement could go below it)."""
    a, b = (np.asarray(t), np.asarray(F)), (np.asarray(sim.t), np.asarray(sim.F_n))
    tg = compare_grid(curve, a[0], b[0])
    tg = tg[(tg >= b[0][1]) & (tg <= a[0][-1])]
    e = _on(tg, *a) - _on(tg, *b)
    return float(np.sqrt(np.trapezoid(e**2, tg) / curve.duration) / curve.peak)


def temporal_moments(tg, F) -> tuple[float, float]:
    """(central time, RMS duration) of a force history on the grid tg: Smallwood's
    temporal moments of F^2, T = m1 / m0 and D = sqrt(m2 / m0 - T^2), m_i the integral
    of t^i F^2 (trapezoidal rule).  Unlike the time of the maximum, both move smoothly
    with the force, a flat peak's included."""
    m0, m1, m2 = (float(np.trapezoid(tg**i * F**2, tg)) for i in range(3))
    T = m1 / m0
    return T, float(np.sqrt(max(m2 / m0 - T * T, 0.0)))


def peak_of(t, F) -> tuple[float, float]:
    """(time, force) of the largest sample's parabola through it and its neighbours: the
    peak between the output samples.  On the 20 us output step the time of the largest
    sample alone is 10 us off at worst, 5 % of a 0.2 ms time-to-peak criterion, and
    flipped the verdict of samples at its bound (benchmarks/bench_yield_surrogate.py)."""
    i = int(np.argmax(F))
    if i == 0 or i == len(F) - 1:
        return float(t[i]), float(F[i])
    (t0, t1, t2), (f0, f1, f2) = t[i - 1 : i + 2], F[i - 1 : i + 2]
    d01, d12 = (f1 - f0) / (t1 - t0), (f2 - f1) / (t2 - t1)
    a = (d12 - d01) / (t2 - t0)  # P(t) = f0 + d01 (t - t0) + a (t - t0) (t - t1)
    if a >= 0:  # not concave (a flat top): the sample itself
        return float(t1), float(f1)
    tv = float(np.clip(0.5 * (t0 + t1) - d01 / (2 * a), t0, t2))
    return tv, float(f0 + d01 * (tv - t0) + a * (tv - t0) * (tv - t1))


def match_metrics(curve: TargetCurve, t, F, threshold: float, max_stroke, min_gap) -> dict:
    """The metrics written under `predicted` and `verified` in summary.json."""
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    t_peak, F_peak = peak_of(t, F)
    tg = compare_grid(curve, t)  # once: the target and the force on it serve every metric
    Fg, target = _on(tg, t, F), curve.force(tg)
    impulse = float(np.trapezoid(Fg, tg))
    start, end = pulse_window(t, F, threshold)
    t_start, t_end = curve.pulse_window(threshold)
    T, D = temporal_moments(tg, Fg)
    T0, D0 = temporal_moments(tg, target)
    fit = float(np.sqrt(np.trapezoid((Fg - target) ** 2, tg) / curve.duration) / curve.peak)
    return {
        "nrmse": fit,  # as nrmse() computes it
        "peak_force_N": F_peak,
        "peak_error": F_peak / curve.peak - 1.0,
        "time_to_peak_s": t_peak,
        "time_to_peak_error_s": t_peak - curve.time_to_peak,
        "impulse_Ns": impulse,
        "impulse_error": float(impulse / curve.impulse - 1.0),
        "duration_s": end - start,
        "duration_error_s": (end - start) - (t_end - t_start),
        "centroid_time_s": T,
        "centroid_time_error_s": T - T0,
        "rms_duration_s": D,
        "rms_duration_error_s": D - D0,
        "pulse_start_s": start,
        "pulse_end_s": end,
        "end_time_s": float(t[-1]),
        "max_stroke_m": float(max_stroke),
        "min_gap_m": float(min_gap),
        # outside the target's corridor, fraction of its peak (0 inside, None: no corridor)
        "corridor_excursion": curve.corridor_excursion(t, F),
    }


def simulation_metrics(problem, sim) -> dict:
    """Match metrics of a simulated run against its problem's target, with its ending."""
    m = match_metrics(
        problem.curve,
        sim.t,
        sim.F_n,
        problem.simulation.pulse_threshold,
        sim.summary.get("max_stroke_m", sim.stroke.max()),  # the continuous run's
        sim.summary.get("min_gap_m", sim.h.min()),
    )
    m["ended_by"] = sim.summary["ended_by"]
    return m
