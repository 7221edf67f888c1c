"""The workshop's machining table, written once: report.md, report.html (and so the
PDF) and the drawing show these rows and nothing else.

Stations every :data:`STATION` of stroke from datum A over the exercised profile, the
profile's turning points there (where the diameter turns, so no dip falls between
rows), the end of the exercised profile, and the stroke limit: from the end of the
exercised profile to the stroke limit the shaft is the cylindrical land the last row
says.  Stations, gaps and diameters at shop precision (:data:`SHOP`, 1 um); the
diameter's tolerance band from the part's tolerance analysis when there is one.
"""

from __future__ import annotations

import numpy as np

from shockopt.physics.model import shaft_diameter
from shockopt.physics.shaft import SHOP

STATION = 1e-3  # [m]
HEADER = ("station s [mm]", "gap h [mm]", "diameter d [mm]", "tolerance on d [mm]", "note")


def stations(s, h, reached: float, step: float = STATION) -> np.ndarray:
    """Stroke positions [m] to machine at, to 1 um, each once."""
    turns = s[np.flatnonzero(np.diff(np.sign(np.diff(h))) != 0) + 1]
    pos = np.concatenate([np.arange(0.0, reached, step), turns[turns < reached], [reached, s[-1]]])
    return np.unique(np.round(pos / SHOP) * SHOP)


#: a turn of the diameter a lathe program needs is at least this deep (its prominence):
#: set by the robust part, whose gap rests on its lower bound over 1.7-6 mm with wiggles
#: of at most 5 um (the shipped parts' diameter tolerances are -63 to +138 um)
TURN_DEPTH = 10e-6


def key_stations(s, h, reached: float) -> np.ndarray:
    """The stations [m] a lathe program needs, to 1 um: the entry, every turn of the
    diameter at least TURN_DEPTH deep, the start of the land, the stroke limit."""
    from scipy.signal import find_peaks

    s, h = np.asarray(s, dtype=float), np.asarray(h, dtype=float)
    d = 2 * h  # the diameter's turns are the gap's (d = 2 (R_p - h))
    peaks = [find_peaks(sign * d, prominence=TURN_DEPTH)[0] for sign in (1, -1)]
    turns = s[np.sort(np.concatenate(peaks))]
    pos = np.concatenate([[s[0]], turns[turns < reached], [reached, s[-1]]])
    return np.unique(np.round(pos / SHOP) * SHOP)


def machining_rows(s, h, gap_radius: float, reached: float, band=None, old=None) -> list[list[str]]:
    """The table's rows (strings, in HEADER's order).  ``band``: the diameter's tolerance
    (lower, upper) [m], or None.  ``old``: a second cut's shot part ((stroke, gap) rows),
    whose diameter to remove each row's note gives."""
    s, h = np.asarray(s, dtype=float), np.asarray(h, dtype=float)
    old = None if old is None else np.asarray(old, dtype=float)
    reached = min(float(reached), float(s[-1]))
    pos = stations(s, h, reached)
    gap = np.interp(pos, s, h)
    dia = np.round(shaft_diameter(gap, gap_radius) / SHOP) * SHOP
    tol = "-" if band is None else f"{band[0] * 1e3:+.3f} / {band[1] * 1e3:+.3f}"
    rows = []
    for x, g, d in zip(pos, gap, dia, strict=True):
        note = ""
        if abs(x - reached) < SHOP / 2 and reached < s[-1] - SHOP:
            note = "end of the exercised profile; the land begins"
        elif abs(x - s[-1]) < SHOP / 2:
            note = "stroke limit" if reached >= s[-1] - SHOP else "stroke limit: end of the land"
        if old is not None:
            was = shaft_diameter(np.interp(x, old[:, 0], old[:, 1]), gap_radius)
            cut = f"remove {max(was - d, 0.0) * 1e3:.3f} mm of the shot part's diameter"
            note = f"{cut}; {note}" if note else cut
        rows.append([f"{x * 1e3:.3f}", f"{g * 1e3:.3f}", f"{d * 1e3:.3f}", tol, note])
    return rows


def land_sentence(s, h, gap_radius: float, reached: float) -> str:
    """Where the land is held, in words."""
    s, h = np.asarray(s, dtype=float), np.asarray(h, dtype=float)
    if reached >= s[-1] - SHOP:
        return "The exercised profile runs to the stroke limit: the part has no land."
    g = float(np.interp(reached, s, h))
    d = float(shaft_diameter(g, gap_radius))
    return (
        f"From {reached * 1e3:.3f} mm to the stroke limit {s[-1] * 1e3:.3f} mm the shaft is a "
        f"cylindrical land of diameter {d * 1e3:.3f} mm (gap {g * 1e3:.3f} mm): the gap the "
        "exercised profile ends on, held."
    )


def markdown(rows) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|---:|---:|---:|---:|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
