"""Shock response spectrum of a force history (the report's SRS page).

The maximax SRS as shock testing practice defines it (MIL-STD-810 Method 516, ISO
18431-4): the history is the base acceleration of a single-degree-of-freedom system of
natural frequency f and quality factor Q (damping ratio 1/(2Q), Q = 10 by default); the
spectrum is the largest absolute response acceleration over the pulse and the free
vibration after it (over ``residual_periods`` periods of each frequency, in closed
form).  The response is computed by Smallwood's ramp-invariant digital
filter (D. O. Smallwood, "An improved recursive formula for calculating shock response
spectra", Shock and Vibration Bulletin 51, 1981), the algorithm ISO 18431-4 specifies,
for all frequencies at once.

Applied to the muzzle force F(t), the spectrum is in newtons: the peak acceleration of
each oscillator per unit of F, so the target's and a shot's spectra compare directly.
The history must be sampled uniformly (the simulation's output grid)."""

from __future__ import annotations

import numpy as np


def frequencies(f_min: float = 10.0, f_max: float = 10e3, per_octave: int = 6) -> np.ndarray:
    """Log-spaced natural frequencies [Hz], ``per_octave`` a doubling."""
    n = int(np.floor(np.log2(f_max / f_min) * per_octave)) + 1
    return f_min * 2.0 ** (np.arange(n) / per_octave)


def srs(t, y, freqs, Q: float = 10.0, residual_periods: float = 2.0) -> np.ndarray:
    """Maximax absolute-acceleration SRS of the uniformly sampled history (t, y) at
    ``freqs`` [Hz], in the unit of y."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12):
        raise ValueError("the SRS needs a uniformly sampled history")
    if 1.0 / (2 * dt) <= np.max(freqs):
        raise ValueError("the sampling is too coarse for the highest frequency")
    y = np.concatenate([y, np.zeros(2)])  # the input's last terms leave the recursion
    w = 2 * np.pi * np.asarray(freqs, float)
    z = 1.0 / (2 * Q)
    wd = w * np.sqrt(1 - z * z)
    E = np.exp(-z * w * dt)
    K = wd * dt
    C, S = E * np.cos(K), E * np.sin(K)
    Sp = S / K
    b0 = 1 - Sp
    b1 = 2 * (Sp - C)
    b2 = E * E - Sp
    a1, a2 = 2 * C, -(E * E)
    r1 = r2 = np.zeros_like(w)
    x1 = x2 = 0.0
    peak = np.zeros_like(w)
    for x0 in y:  # r_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} + a1 r_{k-1} + a2 r_{k-2}
        r0 = b0 * x0 + b1 * x1 + b2 * x2 + a1 * r1 + a2 * r2
        np.maximum(peak, np.abs(r0), out=peak)
        r2, r1, x2, x1 = r1, r0, x1, x0
    return np.maximum(peak, _residual_peak(r2, r1, E, K, residual_periods))


def _residual_peak(s0, s1, E, K, periods: float) -> np.ndarray:
    """The largest |r| of the free vibration after the record, over ``periods`` periods
    of each frequency.  With no input the recursion is homogeneous, a1 = 2 E cos K and
    a2 = -E^2, so from r_0 = s0, r_1 = s1 its solution is r_m = E^m (s0 cos Km + beta
    sin Km): the same values as running it on zeros (the 20 000 samples of two periods
    of 10 Hz took 0.3 s a history), evaluated at once."""
    beta = (s1 / E - s0 * np.cos(K)) / np.sin(K)
    out = np.empty_like(s0)
    for i in range(len(s0)):
        m = np.arange(int(np.ceil(periods * 2 * np.pi / K[i])) + 1)
        r = E[i] ** m * (s0[i] * np.cos(K[i] * m) + beta[i] * np.sin(K[i] * m))
        out[i] = np.abs(r).max()
    return out


def history_metrics(problem, run) -> dict:
    """The metrics a criterion reads from a run's force history (``run.t``, ``run.F_n``)
    rather than from its match metrics: the SRS band's (``tolerances.acceptance.srs``),
    {} without one."""
    band = problem.acceptance.get("srs")
    return {} if band is None else criterion_metrics(problem, run.t, run.F_n, band)


def criterion_metrics(problem, t, F, band: dict) -> dict:
    """:func:`band_metrics` of a run (t, F) against its problem's target curve."""
    tt = np.arange(0.0, problem.curve.duration + band["dt"] / 2, band["dt"])
    return band_metrics(t, F, tt, problem.curve.force(tt), band)


def band_metrics(t, F, t_target, F_target, band: dict) -> dict:
    """A run's SRS against the target's, as an acceptance criterion reads it (``band``:
    ``tolerances.acceptance.srs``): the dB difference at 1/``per_octave``-octave points
    over ``frequencies``; the share of points inside ``inner_db``, the margin of that
    share over ``inner_share``, and the smallest distance (dB) of any point to the
    ``outer_db`` band (negative: outside).  Both histories are resampled on one uniform
    grid (``dt``) over the longer of the two, the force 0 after its end."""
    f = frequencies(*band["frequencies"], band["per_octave"])
    end = max(float(t[-1]), float(t_target[-1]))
    tu = np.arange(0.0, end + band["dt"] / 2, band["dt"])
    run = srs(tu, np.interp(tu, t, F, right=0.0), f, band["quality_factor"])
    ref = srs(tu, np.interp(tu, t_target, F_target, right=0.0), f, band["quality_factor"])
    db = 20.0 * np.log10(run / ref)
    (ilo, ihi), (olo, ohi) = band["inner_db"], band["outer_db"]
    share = float(np.mean((db >= ilo) & (db <= ihi)))
    return {
        "srs_inner_share": share,
        "srs_share_margin": share - band["inner_share"],
        "srs_outer_margin_db": float(np.min(np.minimum(db - olo, ohi - db))),
        "srs_worst_db": float(db[np.argmax(np.abs(db))]),
    }
