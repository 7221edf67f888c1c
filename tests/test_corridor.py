"""The target's tolerance corridor (target.corridor): its bounds, how far a force
history leaves it, and the tolerance analysis' acceptance with it."""

from __future__ import annotations

import numpy as np
import pytest

from shockopt.config.schema import Problem


def curve(band, time_tolerance=0.0):
    corridor = {"band": band, "time_tolerance": time_tolerance}
    return Problem(target={"kind": "breech", "corridor": corridor}).to_domain().curve


T = np.linspace(0.0, 0.012, 601)  # the simulation's output grid, past the target's end
# off the 20 us grid: the target drops to 0 at its end, and a window's edge exactly there
# is on the jump (either value is right)
TS = T + 3e-6


@pytest.mark.parametrize("scale,excursion", [(1.15, 0.05), (1.10, 0.0), (0.95, 0.0), (1.3, 0.2)])
def test_a_scaled_target_leaves_the_band_by_its_excess_at_the_peak(scale, excursion):
    """band 10 %, no time tolerance: s x target is inside for |s - 1| <= 0.1 and
    otherwise outside by (s - 1.1) x peak at the peak (the largest excess)."""
    c = curve(0.10)
    assert c.corridor_excursion(T, scale * c.force(T)) == pytest.approx(excursion, abs=1e-12)


def test_the_time_tolerance_is_the_largest_and_smallest_value_within_it():
    """The upper bound at t is the target's largest value on [t - d, t + d] plus the
    band, the lower its smallest minus the band: against brute force on a dense window
    (2001 offsets) at every sample; a target delayed by less than d is inside with a
    band of 0.1 %, by more it is outside by the brute force's excess."""
    d = 2e-4
    c = curve(1e-3, d)
    dense = c.force(TS[:, None] + np.linspace(-d, d, 2001)[None, :])
    band = 1e-3 * c.peak
    tc, lo, hi = c.corridor_bounds
    assert np.interp(TS, tc, hi, right=band) == pytest.approx(dense.max(1) + band, rel=1e-6)
    assert np.interp(TS, tc, lo, right=-band) == pytest.approx(dense.min(1) - band, rel=1e-6,
                                                                 abs=1e-6 * c.peak)  # fmt: skip
    assert c.corridor_excursion(T, c.force(T - 1.5e-4)) == 0.0
    late = c.force(TS - 3e-4)
    brute = max(0.0, (late - dense.max(1) - band).max(), (dense.min(1) - band - late).max())
    assert brute > 0.01 * c.peak
    assert c.corridor_excursion(TS, late) == pytest.approx(brute / c.peak, rel=1e-6)


def test_after_the_target_the_force_must_stay_below_the_band():
    c = curve(0.05)
    F = c.force(T)
    F[T > 0.0105] = 0.06 * c.peak  # a late rebound of 6 % of the peak
    assert c.corridor_excursion(T, F) == pytest.approx(0.01, abs=1e-12)


def test_no_corridor_no_excursion():
    assert Problem().to_domain().curve.corridor_excursion(T, np.zeros_like(T)) is None
