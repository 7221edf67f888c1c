"""Channel frequency class (CFC) filters of SAE J211-1 / ISO 6487 for measured shots.

The standards' phaseless 4-pole Butterworth: a 2-pole Butterworth low-pass with the
coefficients of SAE J211-1 (Appendix C) run forward and backward over the record
(scipy.signal.filtfilt), so that the filtered pulse is not shifted in time.  With the
sample period T and the class CFC [Hz]:

    wd = 2 pi CFC 2.0775,  wa = tan(wd T / 2)
    a0 = wa^2 / (1 + sqrt(2) wa + wa^2),  a1 = 2 a0,  a2 = a0
    b1 = -2 (wa^2 - 1) / (1 + sqrt(2) wa + wa^2)
    b2 = (-1 + sqrt(2) wa - wa^2) / (1 + sqrt(2) wa + wa^2)
    y[k] = a0 x[k] + a1 x[k-1] + a2 x[k-2] + b1 y[k-1] + b2 y[k-2]

The classes in use: CFC1000 (forces, 3 dB at 1650 Hz), CFC600, CFC180, CFC60.  The
record must be sampled evenly, and at least 10 CFC (the standard asks for more).
"""

from __future__ import annotations

import numpy as np

CLASSES = {"CFC1000": 1000.0, "CFC600": 600.0, "CFC180": 180.0, "CFC60": 60.0}


def coefficients(cfc: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the 2-pole pass in scipy's convention (a[0] = 1)."""
    wd = 2 * np.pi * cfc * 2.0775
    wa = np.tan(wd * dt / 2)
    den = 1 + np.sqrt(2) * wa + wa**2
    a0 = wa**2 / den
    b1 = -2 * (wa**2 - 1) / den
    b2 = (-1 + np.sqrt(2) * wa - wa**2) / den
    return np.array([a0, 2 * a0, a0]), np.array([1.0, -b1, -b2])


def cfc_filter(t, x, name: str) -> np.ndarray:
    """The record x(t) filtered by the class ``name`` (a key of CLASSES).  ValueError
    (what is wrong) for an unknown class, an uneven or too coarse sampling."""
    from scipy.signal import filtfilt

    if name not in CLASSES:
        raise ValueError(f"filter: must be one of {', '.join(CLASSES)}, got {name!r}")
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    dt = np.diff(t)
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-3 * step:
        raise ValueError("filter: the samples must be evenly spaced in time_s")
    cfc = CLASSES[name]
    if 1 / step < 10 * cfc:
        raise ValueError(
            f"filter: {name} needs at least {10 * cfc:g} samples/s, the file has {1 / step:.4g}"
        )
    b, a = coefficients(cfc, step)
    return filtfilt(b, a, x, padtype="odd", padlen=min(len(x) - 1, 3 * 50))
