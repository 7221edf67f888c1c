"""The machined core shaft: a complete profile h(s) over the whole usable stroke.

A designed gap history is turned into a part by :func:`machined_profile`:

- the stroke starts at exactly 0 (the land entry) and rises strictly: points closer
  than ``MIN_STEP``, the shop's precision, are merged into the first of them (the shaft
  cannot be machined finer).  Where the stroke has all but stopped (the end of the
  event, V -> 0) a designed h(t) may still move, which along the stroke is a step: at
  1 nm stations a part kept tapers of 1900 mm/mm in its last micrometre, its verified run
  crossed them at 28.9 mm/ms against a 5 mm/ms gap-rate limit, and the back-off held the
  whole event's gap rate at 17 % of its limit (an untuned breech target with the taper
  limit lifted: 10.54 % instead of 9.98 % at 1 um; the reference part's nrmse moved by
  7e-9);
- **completion rule**: beyond the deepest stroke the nominal event reaches, the
  shaft continues at the gap reached there, a cylindrical land, up to the
  stroke limit.  That part is not exercised by the nominal event; the report
  says where it starts.

The diameter follows the one geometry of :func:`shockopt.physics.model.shaft_diameter`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shockopt.physics.model import shaft_diameter

#: the shop's precision [m]: the machining table's stations, gaps and diameters, and the
#: closest stations a part keeps (``MIN_STEP``)
SHOP = 1e-6
MIN_STEP = SHOP


@dataclass(frozen=True)
class Profile:
    """A core-shaft profile: stroke [m] -> gap [m], from 0 to the stroke limit."""

    stroke_m: np.ndarray
    gap_m: np.ndarray
    reached_m: float  # deepest stroke of the nominal event; beyond it the gap is held

    def __repr__(self) -> str:
        h = self.gap_m * 1e3
        return (
            f"Profile({len(self.stroke_m)} points to {self.stroke_m[-1] * 1e3:.1f} mm, gap "
            f"{h.min():.3f}-{h.max():.3f} mm, held from {self.reached_m * 1e3:.2f} mm)"
        )

    def diameter_m(self, gap_radius: float) -> np.ndarray:
        return shaft_diameter(self.gap_m, gap_radius)

    def columns(self, gap_radius: float) -> dict[str, np.ndarray]:
        """profile.csv: stroke_m, gap_m, shaft_diameter_m."""
        return {
            "stroke_m": self.stroke_m,
            "gap_m": self.gap_m,
            "shaft_diameter_m": self.diameter_m(gap_radius),
        }

    def as_table(self) -> tuple[np.ndarray, np.ndarray]:
        return self.stroke_m, self.gap_m


def strictly_increasing(s, h, min_step: float = MIN_STEP):
    """Keep the points where s has advanced by at least ``min_step`` past the last kept."""
    s = np.asarray(s, dtype=float)
    keep = [0]
    for i in range(1, len(s)):
        if s[i] - s[keep[-1]] >= min_step:
            keep.append(i)
    keep = np.asarray(keep)
    return s[keep], np.asarray(h, dtype=float)[keep]


def machined_profile(s, h, stroke_limit: float) -> Profile:
    """The part for a gap history along the stroke s(t), completed to the stroke limit."""
    s = np.maximum.accumulate(np.clip(np.asarray(s, dtype=float), 0.0, stroke_limit))
    s, h = strictly_increasing(s, h)
    s[0] = 0.0
    reached = float(s[-1])
    if stroke_limit - reached >= MIN_STEP:
        s, h = np.append(s, stroke_limit), np.append(h, h[-1])
    return Profile(s, h, reached)


def _on_both(profile: Profile, old):
    """(strokes, new gap, old gap) on both profiles' stations over the new one's stroke."""
    s_new, h_new = profile.as_table()
    old = np.asarray(old, dtype=float)
    inside = (old[:, 0] >= 0) & (old[:, 0] <= s_new[-1])
    grid = np.union1d(s_new, old[inside, 0])
    return grid, np.interp(grid, s_new, h_new), np.interp(grid, old[:, 0], old[:, 1])


def recut(profile: Profile, old) -> Profile:
    """The second cut of a shot part (``old``: its (stroke, gap) rows): the designed gap
    where it is wider, the shot part's where that is wider (a lathe only removes
    material), exactly: on both profiles' stations and where they cross."""
    grid, a, b = _on_both(profile, old)
    d = a - b
    cross = np.flatnonzero(d[:-1] * d[1:] < 0)
    at = grid[cross] + (grid[cross + 1] - grid[cross]) * d[cross] / (d[cross] - d[cross + 1])
    grid = np.union1d(grid, at)
    s_new, h_new = profile.as_table()
    old = np.asarray(old, dtype=float)
    h = np.maximum(np.interp(grid, s_new, h_new), np.interp(grid, old[:, 0], old[:, 1]))
    return Profile(grid, h, profile.reached_m)


def material_left(profile: Profile, old) -> tuple[float, float]:
    """(smallest h_new - h_old [m], smallest h_new / h_old) over both profiles' stations:
    below 0, the new part would need material the shot part no longer has."""
    _, a, b = _on_both(profile, old)
    return float(np.min(a - b)), float(np.min(a / b))
